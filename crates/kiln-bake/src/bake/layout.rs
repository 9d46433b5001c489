//! Stage 1, layout: lightmap layouts per mesh, dense enough for its largest instance, and the
//! instances packed into power-of-two pages.

use super::ctx::{Atlas, MeshLayout, Placed};
use super::helpers::limits;
use super::helpers::sides::{self, Sides};
use super::options::{BakeOptions, Progress};
use crate::error::BakeError;
use crate::raster::{rasterize_texels, SurfaceSample, TexelSamples};
use crate::uv::{lightmap_layout, Layout};
use glam::{Mat3, Vec2};
use kiln_scene::{MeshInstance, Primitive, Scene};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Lays out every mesh the static instances use and packs the instances into pages.
pub(super) fn lay_out(scene: &Scene, statics: &[MeshInstance], o: &BakeOptions, progress: &dyn Progress) -> Result<Atlas, BakeError> {
    let max_page = o.max_page.max(16).next_power_of_two();
    let tpu = o.texels_per_unit.unwrap_or_else(|| auto_density(scene, statics, o.auto_texels));

    // Layouts per mesh, dense enough for its largest instance.
    progress.stage("lightmap UVs", statics.len() as u64);
    let mut meshes: BTreeMap<usize, f32> = BTreeMap::new();
    for inst in statics {
        let m3 = Mat3::from_mat4(inst.world);
        let scale = m3.x_axis.length().max(m3.y_axis.length()).max(m3.z_axis.length());
        let e = meshes.entry(inst.mesh).or_insert(0.0);
        *e = e.max(scale);
    }
    limits::check_estimate(scene, statics, &meshes, tpu, max_page, o)?;
    let layouts: BTreeMap<usize, MeshLayout> = meshes
        .par_iter()
        .map(|(&mesh, &scale)| Ok((mesh, mesh_layout(&scene.meshes[mesh].primitives, &scene.materials, tpu * scale, o, max_page)?)))
        .collect::<Result<_, BakeError>>()?;
    progress.advance(statics.len() as u64);

    // Instances into pages.
    let rects: Vec<kiln_atlas::PackRequest> =
        statics.iter().map(|i| kiln_atlas::PackRequest { width: layouts[&i.mesh].width, height: layouts[&i.mesh].height }).collect();
    let packed = kiln_atlas::pack(&rects, 0, max_page).map_err(BakeError::Atlas)?;
    let placed: Vec<Placed> = statics
        .iter()
        .zip(&packed.placements)
        .map(|(i, p)| Placed { node: i.node, mesh: i.mesh, world: i.world, page: p.page, x: p.x, y: p.y })
        .collect();
    limits::check_atlas(scene, &layouts, &placed, &packed.page_sizes, o)?;
    Ok(Atlas { texels_per_unit: tpu, layouts, placed, page_sizes: packed.page_sizes })
}

/// The density that gives the static surfaces about `texels` texels in all
/// ([`BakeOptions::auto_texels`]).
fn auto_density(scene: &Scene, statics: &[MeshInstance], texels: f32) -> f32 {
    // World-space area of every static triangle.
    let area: f32 = statics
        .iter()
        .flat_map(|i| scene.meshes[i.mesh].primitives.iter().map(move |p| (i, p)))
        .map(|(i, p)| {
            p.indices
                .chunks_exact(3)
                .map(|t| {
                    let v = [0, 1, 2].map(|k| i.world.transform_point3(p.positions[t[k] as usize]));
                    0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length()
                })
                .sum::<f32>()
        })
        .sum();
    (texels / area.max(1e-12)).sqrt()
}

/// Lays out every primitive of a mesh (and the back twins of double-sided open pieces, in
/// charts of their own) and packs them into one rectangle, so that one scale-offset per
/// instance addresses all of them. The density drops (by 0.7 at a time) until they fit one
/// page.
fn mesh_layout(
    primitives: &[Primitive],
    materials: &[kiln_scene::Material],
    texels_per_unit: f32,
    o: &BakeOptions,
    max_page: u32,
) -> Result<MeshLayout, BakeError> {
    // A primitive that already has usable lightmap UVs keeps them, and its one side.
    let backs: Vec<Option<(Primitive, Vec<u32>)>> =
        primitives.iter().map(|p| if p.uv1.is_some() { None } else { sides::back_faces(p, materials) }).collect();
    // What gets laid out: the primitives, then the back twins; `owner[k]` is the primitive
    // entry `k` belongs to.
    let mut parts: Vec<&Primitive> = primitives.iter().collect();
    let mut owner: Vec<usize> = (0..primitives.len()).collect();
    for (i, b) in backs.iter().enumerate() {
        if let Some((back, _)) = b {
            parts.push(back);
            owner.push(i);
        }
    }
    let sides = Sides {
        per_primitive: primitives
            .iter()
            .zip(&backs)
            .map(|(p, b)| match b {
                Some((_, twins)) => {
                    (p.triangle_count(), twins.iter().map(|&t| if t == u32::MAX { t } else { t + p.triangle_count() as u32 }).collect())
                }
                None => (p.triangle_count(), Vec::new()),
            })
            .collect(),
    };
    let mut density = texels_per_unit;
    for _ in 0..12 {
        let layouts: Vec<Layout> = parts.iter().map(|p| lightmap_layout(p, density, o.padding, max_page)).collect();
        let rects: Vec<kiln_atlas::PackRequest> =
            layouts.iter().map(|l| kiln_atlas::PackRequest { width: l.width, height: l.height }).collect();
        let packed = match kiln_atlas::pack(&rects, 0, max_page) {
            Ok(p) if p.page_sizes.len() == 1 => p,
            _ => {
                density *= 0.7;
                continue;
            }
        };
        // The tight box around the primitives' layouts, not the packer's power-of-two page:
        // instances are packed into pages next, so rounding up here would only waste texels.
        let extent = |f: &dyn Fn(&Layout, &kiln_atlas::Placement) -> u32| {
            layouts.iter().zip(&packed.placements).map(|(l, at)| f(l, at)).max().unwrap_or(1).max(1)
        };
        let (w, h) = (extent(&|l, at| at.x + l.width), extent(&|l, at| at.y + l.height));
        let mut composed: Vec<Primitive> = Vec::with_capacity(primitives.len());
        for ((l, at), &i) in layouts.iter().zip(&packed.placements).zip(&owner) {
            let mut p = l.primitive.clone();
            if let Some(uv) = &mut p.uv1 {
                for t in uv.iter_mut() {
                    *t = (*t * Vec2::new(l.width as f32, l.height as f32) + Vec2::new(at.x as f32, at.y as f32))
                        / Vec2::new(w as f32, h as f32);
                }
            }
            if i < composed.len() {
                composed[i] = sides::append(&composed[i], &p);
            } else {
                composed.push(p);
            }
        }
        let texels = rasterize_composed(&composed, w, h, o.supersample.max(1));
        return Ok(MeshLayout { primitives: composed, sides, width: w, height: h, texels });
    }
    Err(BakeError::MeshTooLarge { max_page })
}

/// One raster of a mesh's whole rectangle: each primitive covers its own charts; texels
/// touched by two primitives get their weights renormalised.
fn rasterize_composed(composed: &[Primitive], w: u32, h: u32, supersample: u32) -> TexelSamples {
    let mut texels = TexelSamples { width: w, height: h, texels: vec![Vec::new(); (w * h) as usize] };
    for (pi, p) in composed.iter().enumerate() {
        let t = rasterize_texels(&Layout { primitive: p.clone(), width: w, height: h, generated: true }, supersample);
        for (dst, src) in texels.texels.iter_mut().zip(t.texels) {
            dst.extend(src.into_iter().map(|s| SurfaceSample { primitive: pi as u32, ..s }));
        }
    }
    for t in &mut texels.texels {
        let sum: f32 = t.iter().map(|s| s.weight).sum();
        if sum > 0.0 && (sum - 1.0).abs() > 1e-6 {
            t.iter_mut().for_each(|s| s.weight /= sum);
        }
    }
    texels
}
