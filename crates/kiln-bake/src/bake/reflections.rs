//! Stage "reflections": reflection probes (issue 27, cubic environment mapping), after the
//! seams, from the finished lightmaps. Self-contained: it reads the context, the output's
//! layers and the emitters, and hands back the captures the writer stores.
//!
//! 1. **When.** `--reflection-probes auto` (the default) captures only when some material
//!    would show a reflection: one whose roughness can fall below [`GLOSSY`] (its factor,
//!    times the least G of its metallicRoughnessTexture). glTF's default material and
//!    Blender's (roughness 1 and 0.5) do not, so matte scenes bake the bytes they did; points
//!    asked for and marked nodes capture too.
//! 2. **Placement.** Points asked for (`--reflection-probe`, each inside the static bounds)
//!    and nodes marked `"kiln_reflection_probe": true`; without either, one probe per
//!    room-sized cell of the static bounds (one cell when the bounds are at most [`ROOM`]
//!    metres on every side, else a grid of equal cells about that size), at its centre,
//!    moved out of solids by the light probes' buried-texel test (and left out when it cannot
//!    be). A probe's influence is the cell it stands in; its parallax box reaches, along each
//!    axis both ways, the first surface the probe's ray meets there (a room's walls), within
//!    the cell.
//! 3. **Capture.** Each face texel casts one ray from the probe along its centre's direction
//!    ([`CubeFace::texel_direction`]) through the static scene and takes what the renderer
//!    shows there of a diffuse surface: the final lightmaps (every layer: the baked one and
//!    the mixed lights', as drawn where no dynamic caster stands) at the hit's lightmap UV,
//!    bilinear, times the diffuse albedo (base colour factor x texture x vertex colour, times
//!    1 - the metallic factor), plus emission; unlit surfaces their colour (they are
//!    emitters to the bake); misses the sky. Diffuse only: the captured surfaces' own
//!    specular is not in the cube. No randomness, so shards and thread counts agree; like
//!    the light probes it runs once, in the whole bake or the merge's last run.
//! 4. **Mips.** The complete chain, prefiltered by roughness ([`prefilter::mip_chain`]).

use super::bounce::Lookup;
use super::ctx::{BakeCtx, Pages};
use super::helpers::emitters::Emitters;
use super::helpers::prefilter::{self, Faces};
use super::options::Directional;
use crate::error::BakeError;
use crate::output::{rgbm_png, rgbm_range_of, ReflectionCapture};
use glam::Vec3;
use kiln_scene::reflection::FACES;
use kiln_scene::{Aabb, LayerKind, Scene};
use rayon::prelude::*;

/// The side of a room-sized region, in metres.
pub const ROOM: f32 = 8.0;
/// Roughness below which a material shows a reflection (for `--reflection-probes auto`).
pub const GLOSSY: f32 = 0.5;

/// Whether the bake captures reflection probes.
pub(super) fn wanted(ctx: &BakeCtx) -> bool {
    match ctx.o.reflections.mode {
        Directional::On => true,
        Directional::Off => false,
        Directional::Auto => {
            !ctx.o.reflections.points.is_empty()
                || ctx.scene.nodes.iter().any(|n| n.marked_reflection_probe && n.in_scene)
                || ctx.scene.materials.iter().any(|m| least_roughness(ctx.scene, m) < GLOSSY)
        }
    }
}

/// The least roughness `m` reaches: its factor times the least G of its metallicRoughnessTexture.
fn least_roughness(scene: &Scene, m: &kiln_scene::Material) -> f32 {
    let Some(t) = m.metallic_roughness_texture else { return m.roughness };
    let least = scene
        .textures
        .get(t.texture)
        .and_then(|t| scene.images.get(t.image))
        .and_then(|img| img.rgba8.chunks_exact(4).map(|px| px[1]).min())
        .map_or(1.0, |g| g as f32 / 255.0);
    m.roughness * least
}

/// Refuses a `--reflection-probe` point outside the static bounds (before anything is baked).
pub(super) fn check_points(ctx: &BakeCtx) -> Result<(), BakeError> {
    let b = ctx.ray_scene.bounds();
    for p in &ctx.o.reflections.points {
        if b.is_empty() || !(p.cmpge(b.min).all() && p.cmple(b.max).all()) {
            return Err(BakeError::Inconsistent(format!(
                "--reflection-probe {},{},{} lies outside the static scene's bounds ({:?} to {:?}): give a point inside it",
                p.x,
                p.y,
                p.z,
                b.min.to_array(),
                b.max.to_array()
            )));
        }
    }
    Ok(())
}

/// The room-sized cells over `b`.
fn cells(b: &Aabb) -> [u32; 3] {
    let e = b.extent();
    [e.x, e.y, e.z].map(|x| ((x / ROOM).ceil() as u32).max(1))
}

/// Cell (`i`, `j`, `k`) of `b`.
fn cell(b: &Aabb, n: [u32; 3], at: [u32; 3]) -> Aabb {
    let step = b.extent() / Vec3::new(n[0] as f32, n[1] as f32, n[2] as f32);
    let min = b.min + step * Vec3::new(at[0] as f32, at[1] as f32, at[2] as f32);
    Aabb { min, max: min + step }
}

/// The cell of `b` that holds `p` (clamped to the bounds).
fn cell_of(b: &Aabb, n: [u32; 3], p: Vec3) -> Aabb {
    let rel = (p - b.min) / b.extent().max(Vec3::splat(1e-6));
    let at = [rel.x, rel.y, rel.z].map(|r| r.clamp(0.0, 1.0));
    let idx = [0, 1, 2].map(|a| ((at[a] * n[a] as f32) as u32).min(n[a] - 1));
    cell(b, n, idx)
}

/// Where the probes go, each with its cell.
fn placement(ctx: &BakeCtx) -> Vec<(Vec3, Aabb)> {
    let b = ctx.ray_scene.bounds();
    if b.is_empty() {
        return Vec::new();
    }
    let n = cells(&b);
    let mut asked: Vec<Vec3> = ctx.o.reflections.points.clone();
    asked.extend(ctx.scene.nodes.iter().filter(|n| n.marked_reflection_probe && n.in_scene).map(|n| n.world.w_axis.truncate()));
    if !asked.is_empty() {
        return asked.into_iter().map(|p| (p, cell_of(&b, n, p))).collect();
    }
    let mut all = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                all.push(cell(&b, n, [i, j, k]));
            }
        }
    }
    all.par_iter()
        .filter_map(|c| {
            let side = c.extent().max_element();
            super::probes::valid_place(ctx, c.center(), side).filter(|p| p.cmpge(c.min).all() && p.cmple(c.max).all()).map(|p| (p, *c))
        })
        .collect()
}

/// The probes the options ask for, captured and prefiltered, from the output's `layers`.
pub(super) fn stage(
    ctx: &BakeCtx,
    layers: &[(LayerKind, Vec<Vec<[f32; 3]>>)],
    emitters: &Emitters,
) -> Result<Vec<ReflectionCapture>, BakeError> {
    let placed = placement(ctx);
    let size = ctx.o.reflections.size;
    ctx.progress.stage("reflections", (placed.len() * 6 * size as usize) as u64);
    // Every layer's light: what the renderer draws on a static surface.
    let mut source: Pages = ctx.page_sizes.iter().map(|&(w, h)| vec![Vec3::ZERO; (w * h) as usize]).collect();
    for (_, pages) in layers {
        for (page, texels) in pages.iter().enumerate() {
            for (t, v) in texels.iter().enumerate() {
                source[page][t] += Vec3::from(*v);
            }
        }
    }
    let lookup = Lookup::new(ctx);
    let mut out = Vec::new();
    for (position, region) in placed {
        ctx.check_cancelled()?;
        let level0 = capture(ctx, &lookup, &source, emitters, position, size);
        let levels: Vec<[Vec<[f32; 3]>; 6]> = prefilter::mip_chain(level0, size)
            .into_iter()
            .map(|faces| faces.map(|f| f.into_iter().map(|v| v.to_array()).collect()))
            .collect();
        let range = rgbm_range_of(levels[0].iter().flatten());
        let pngs = levels
            .iter()
            .enumerate()
            .map(|(k, faces)| {
                let side = size >> k;
                let mut pngs: [Vec<u8>; 6] = Default::default();
                for (f, face) in faces.iter().enumerate() {
                    pngs[f] = rgbm_png(face, side, side, range)?;
                }
                Ok(pngs)
            })
            .collect::<Result<Vec<_>, BakeError>>()?;
        let parallax = parallax_box(ctx, position, &region);
        out.push(ReflectionCapture { position, influence: region, parallax: Some(parallax), size, range, levels, pngs });
    }
    Ok(out)
}

/// The box a probe at `p` in `cell` projects its reflections onto: along each axis both ways,
/// where the ray from the probe first meets geometry (a room's walls), no further than the
/// cell.
fn parallax_box(ctx: &BakeCtx, p: Vec3, cell: &Aabb) -> Aabb {
    let reach = |d: Vec3, bound: f32| {
        let room = bound.max(0.0);
        ctx.count_rays(1);
        ctx.intersect(p, d, 0.0, f32::MAX).map_or(room, |h| h.t.min(room))
    };
    let (lo, hi) = (p - cell.min, cell.max - p);
    Aabb {
        min: p - Vec3::new(reach(-Vec3::X, lo.x), reach(-Vec3::Y, lo.y), reach(-Vec3::Z, lo.z)),
        max: p + Vec3::new(reach(Vec3::X, hi.x), reach(Vec3::Y, hi.y), reach(Vec3::Z, hi.z)),
    }
}

/// Level 0 of the probe at `p`: each texel's radiance towards the probe (stage docs).
pub(crate) fn capture(ctx: &BakeCtx, lookup: &Lookup, source: &Pages, emitters: &Emitters, p: Vec3, size: u32) -> Faces {
    let rows: Vec<Vec<Vec3>> = (0..6 * size)
        .into_par_iter()
        .map(|row| {
            let face = FACES[(row / size) as usize];
            let y = row % size;
            let texels = (0..size).map(|x| radiance(ctx, lookup, source, emitters, p, face.texel_direction(x, y, size))).collect();
            ctx.count_rays(size as u64);
            ctx.progress.advance(1);
            texels
        })
        .collect();
    std::array::from_fn(|f| rows[f * size as usize..(f + 1) * size as usize].concat())
}

/// What a ray from `p` along `d` sees of the baked scene.
fn radiance(ctx: &BakeCtx, lookup: &Lookup, source: &Pages, emitters: &Emitters, p: Vec3, d: Vec3) -> Vec3 {
    match ctx.nearest(p, d, 0.0, f32::MAX) {
        Some(hit) => {
            let tri = ctx.rs.triangle(hit.triangle);
            // A surface without a material is baked as white Lambert: metallic 0.
            let metallic = tri.material.and_then(|m| ctx.scene.materials.get(m)).map_or(0.0, |m| m.metallic.clamp(0.0, 1.0));
            lookup.reflected(&hit, source) * (1.0 - metallic) + emitters.seen(hit.triangle, hit.barycentric, d)
        }
        None => ctx.sky.map_or(Vec3::ZERO, |s| s.radiance(d)),
    }
}
