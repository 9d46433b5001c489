//! Resource limits: a bake that would need more memory than [`BakeOptions::max_texels`]
//! allows is refused before it allocates, with the flag that brings it down.
//!
//! Memory follows the lit texels: each holds its surface points (layout raster and texel job),
//! its light per layer and its gathering state, about [`BYTES_PER_TEXEL`] in all (measured:
//! `kiln bake` of CornellBox.glb peaked at 3.1 GB for 3.3 M lit texels, 430 MB for 0.55 M). The
//! pages' empty texels cost only their layers' arrays (12 bytes per texel per layer).

use crate::bake::ctx::{MeshLayout, Placed};
use crate::bake::options::BakeOptions;
use crate::error::BakeError;
use crate::light::BakeLight;
use kiln_scene::{LightMode, MeshInstance, Primitive, Scene};
use std::collections::BTreeMap;

/// Peak bytes of a bake per lit texel, rounded up from the measurements above.
pub const BYTES_PER_TEXEL: u64 = 1000;

/// Lightmap pages a bake may make: each is a PNG per layer in the file and a texture per layer
/// in the renderer.
pub const MAX_PAGES: usize = 256;

/// Page texels times layers (the arrays every page texel has, lit or not) may be this many
/// times [`BakeOptions::max_texels`]: 12 bytes each, against [`BYTES_PER_TEXEL`] for a lit one.
const PAGE_TEXELS_PER_LIT: u64 = 16;

/// `1.5 GB`-style size of `texels` lit texels.
fn gigabytes(texels: u64) -> String {
    let bytes = texels.saturating_mul(BYTES_PER_TEXEL) as f64;
    if bytes >= 1e9 {
        format!("{:.1} GB", bytes / 1e9)
    } else {
        format!("{:.1} MB", bytes / 1e6)
    }
}

fn too_many(what: String, limit: u64, lower: &'static str) -> BakeError {
    BakeError::ExceedsLimit { what, limit: format!("the limit of {limit} texels (about {}; --max-texels)", gigabytes(limit)), lower }
}

/// The area of a primitive's triangles, in its own space.
fn local_area(p: &Primitive) -> f64 {
    p.indices
        .chunks_exact(3)
        .map(|t| {
            let v = [0, 1, 2].map(|k| p.positions[t[k] as usize].as_dvec3());
            0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length()
        })
        .sum()
}

/// Before any layout: the static instances light about their area times the density squared
/// (`scales`: each mesh's largest instance scale, which its layout is made for), at most a
/// page each (the layout lowers a mesh's density until it fits one).
pub(crate) fn check_estimate(
    scene: &Scene,
    statics: &[MeshInstance],
    scales: &BTreeMap<usize, f32>,
    texels_per_unit: f32,
    max_page: u32,
    o: &BakeOptions,
) -> Result<(), BakeError> {
    let area: BTreeMap<usize, f64> = scales.keys().map(|&m| (m, scene.meshes[m].primitives.iter().map(local_area).sum())).collect();
    let page = f64::from(max_page).powi(2);
    let estimate: f64 = statics.iter().map(|i| (area[&i.mesh] * f64::from(texels_per_unit * scales[&i.mesh]).powi(2)).min(page)).sum();
    if estimate > o.max_texels as f64 {
        let what = format!("at {texels_per_unit} texels per unit the static surfaces need about {:.0} lightmap texels", estimate);
        return Err(too_many(what, o.max_texels, "lower --texels-per-unit or raise --max-texels"));
    }
    Ok(())
}

/// After the layout, before any light: the exact lit texels, the pages and their arrays.
pub(crate) fn check_atlas(
    scene: &Scene,
    layouts: &BTreeMap<usize, MeshLayout>,
    placed: &[Placed],
    page_sizes: &[(u32, u32)],
    o: &BakeOptions,
) -> Result<(), BakeError> {
    if page_sizes.len() > MAX_PAGES {
        return Err(BakeError::ExceedsLimit {
            what: format!("the lightmaps need {} pages", page_sizes.len()),
            limit: format!("the limit of {MAX_PAGES}"),
            lower: "lower --texels-per-unit or raise --max-page",
        });
    }
    let lit_per_mesh: BTreeMap<usize, u64> =
        layouts.iter().map(|(&m, l)| (m, l.texels.texels.iter().filter(|t| !t.is_empty()).count() as u64)).collect();
    let lit: u64 = placed.iter().map(|p| lit_per_mesh[&p.mesh]).sum();
    if lit > o.max_texels {
        let what = format!("the lightmaps hold {lit} lit texels on {} page(s)", page_sizes.len());
        return Err(too_many(what, o.max_texels, "lower --texels-per-unit or raise --max-texels"));
    }
    // Every page texel has the baked layer, the bounce source, the coverage, and a layer per
    // baked or mixed light.
    let layers = 3 + BakeLight::all(scene, o.light_mode).iter().filter(|l| l.mode != LightMode::Dynamic).count();
    let page_texels: u64 = page_sizes.iter().map(|&(w, h)| u64::from(w) * u64::from(h)).sum();
    let arrays = page_texels * layers as u64;
    let limit = o.max_texels.saturating_mul(PAGE_TEXELS_PER_LIT);
    if arrays > limit {
        return Err(BakeError::ExceedsLimit {
            what: format!("{} page(s) of {page_texels} texels in all, {layers} arrays each, need {arrays} texel slots", page_sizes.len()),
            limit: format!("the limit of {limit} ({PAGE_TEXELS_PER_LIT} x --max-texels)"),
            lower: "lower --max-page or --texels-per-unit, bake lights as baked rather than mixed, or raise --max-texels",
        });
    }
    Ok(())
}
