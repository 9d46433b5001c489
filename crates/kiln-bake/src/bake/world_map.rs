//! Stage 7, world maps: world-space lightmaps for dynamic geometry, a top-down grid over the
//! static geometry. Each texel looks straight down for the floor and measures, `height` above
//! it, every light's E/pi with distance and occlusion but no direction: a dynamic object's
//! normal is not known when the map is made, so its shader applies the cosine itself. Timed
//! as a stage of its own ("world maps" in [`super::BakeStats::stage_seconds`]).

use super::ctx::{BakeCtx, Pages};
use super::helpers::pages::dilate;
use crate::output::WorldMapData;
use glam::{Mat4, Vec3, Vec4};
use rayon::prelude::*;

/// The grid of a world map: `width` x `height` texels from `(x0, z0)`, each `sx` by `sz`.
struct Grid {
    width: u32,
    height: u32,
    x0: f32,
    z0: f32,
    sx: f32,
    sz: f32,
}

impl Grid {
    /// World to map: u = (x - x0) / width, v = (z - z0) / depth (v = 0 is row 0).
    fn projection(&self) -> Mat4 {
        let (w, h) = (self.width as f32 * self.sx, self.height as f32 * self.sz);
        Mat4::from_cols(
            Vec4::new(1.0 / w, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 0.0, 1.0, 0.0),
            Vec4::new(0.0, 1.0 / h, 0.0, 0.0),
            Vec4::new(-self.x0 / w, -self.z0 / h, 0.0, 1.0),
        )
    }
}

/// The world maps [`super::BakeOptions::world_map`] asks for (none when it is `None`).
pub(super) fn stage(ctx: &BakeCtx) -> Vec<WorldMapData> {
    let Some((tpu, height)) = ctx.o.world_map else { return Vec::new() };
    ctx.progress.stage("world-space maps", 1);
    let maps = world_maps(ctx, tpu, height);
    ctx.progress.advance(1);
    maps
}

/// One map of all lights together, then one per light (`tpu`: texels per unit, `None` for
/// 64 along the longer side; `height`: above the floor, in scene units). Empty for an
/// empty scene.
fn world_maps(ctx: &BakeCtx, tpu: Option<f32>, height: f32) -> Vec<WorldMapData> {
    let b = ctx.ray_scene.bounds();
    if b.is_empty() {
        return Vec::new();
    }
    let tpu = tpu.unwrap_or_else(|| 64.0 / b.extent().x.max(b.extent().z).max(1e-6));
    let w = ((b.extent().x * tpu).ceil() as u32).clamp(1, 1024);
    let h = ((b.extent().z * tpu).ceil() as u32).clamp(1, 1024);
    let grid = Grid {
        width: w,
        height: h,
        x0: b.min.x,
        z0: b.min.z,
        sx: b.extent().x.max(1e-6) / w as f32,
        sz: b.extent().z.max(1e-6) / h as f32,
    };
    let top = b.max.y + 1.0;
    let per_texel: Vec<Option<Vec<Vec3>>> = (0..w * h).into_par_iter().map(|i| sample_texel(ctx, &grid, i, top, height)).collect();
    let covered: Vec<bool> = per_texel.iter().map(Option::is_some).collect();
    let projection = grid.projection();
    let mut maps = Vec::new();
    let sizes = [(w, h)];
    let mut build = |light: Option<usize>, value: &dyn Fn(&[Vec3]) -> Vec3| {
        let mut page: Pages = vec![per_texel.iter().map(|t| t.as_ref().map_or(Vec3::ZERO, |v| value(v))).collect()];
        dilate(&mut page, std::slice::from_ref(&covered), &sizes, 4);
        maps.push(WorldMapData {
            light,
            width: w,
            height: h,
            texels: page.remove(0).into_iter().map(|v| v.to_array()).collect(),
            projection,
            height_above_floor: height,
        });
    };
    build(None, &|v| v.iter().copied().sum());
    for (k, l) in ctx.lights.iter().enumerate() {
        build(Some(l.number), &|v| v[k]);
    }
    maps
}

/// Every light's E/pi at texel `i`, `height` above the floor below it (rays start at `top`);
/// `None` where there is no floor.
fn sample_texel(ctx: &BakeCtx, grid: &Grid, i: u32, top: f32, height: f32) -> Option<Vec<Vec3>> {
    let (tx, ty) = (i % grid.width, i / grid.width);
    let (x, z) = (grid.x0 + (tx as f32 + 0.5) * grid.sx, grid.z0 + (ty as f32 + 0.5) * grid.sz);
    ctx.count_rays(1 + ctx.lights.len() as u64);
    let floor = ctx.intersect(Vec3::new(x, top, z), Vec3::NEG_Y, 0.0, f32::MAX)?;
    let p = floor.position + Vec3::Y * height.max(ctx.eps * 2.0);
    Some(
        ctx.lights
            .iter()
            .map(|l| {
                let (dir, dist) = l.towards(p);
                let e = l.unoccluded(p, 1.0);
                let t_max = if dist.is_finite() { dist - ctx.eps } else { f32::MAX };
                if e != Vec3::ZERO {
                    e * (ctx.transmittance(p, dir, t_max) / std::f32::consts::PI)
                } else {
                    Vec3::ZERO
                }
            })
            .collect(),
    )
}
