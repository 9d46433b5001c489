//! Stage 3, buried texels: the texels buried in other geometry, marked (and, in the assemble
//! stage, filled). They lie on faces pressed against or sunk into a closed solid, such as the
//! end of a wall that meets another wall's face, or the bottom of a box on a floor slab. Boxes modelled to overlap at corners are how Blender scenes arrive. Such a texel sees
//! the inside of the solid, so its light is black; nobody sees it either, except where the
//! depth test cannot tell two coincident faces apart: along the corner line, where a
//! rasteriser then shows a dotted black line. Such texels take the light of the nearest
//! texel that is not buried (within a few texels: the corner's own light) in every layer.
//!
//! [`mark`] runs as a stage of its own, after the texels stage and before any light (the test
//! casts rays of its own, and the page report shows what it found); [`fill_layers`] runs in
//! the assemble stage, once every layer has its light.
//!
//! This is not the one-texel push-out of [`super::jobs`]. That moves a surface point lying
//! under a wall to the wall's side, and it keeps light from leaking under thin walls. A
//! buried face has no side to move to.

use super::ctx::{BakeCtx, Pages, TexelJob};
use glam::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// Rays per texel for the test: two rings of four over the hemisphere.
const TEST_RAYS: usize = 8;
/// A texel is buried when at least this many of its rays meet a closed surface from behind.
const BURIED_AT: usize = 6;
/// How far, in texels, a buried texel looks for the light it takes.
const REACH_TEXELS: f32 = 4.0;

/// Marks each job whose surface lies inside a closed solid ([`is_buried`]), in parallel (each
/// job's answer depends on its own points only).
pub(super) fn mark(ctx: &BakeCtx, jobs: &mut [TexelJob]) {
    ctx.progress.stage("buried texels", jobs.len() as u64);
    jobs.par_iter_mut().for_each(|job| {
        let mut n = 0;
        job.buried = is_buried(ctx, job, &mut n);
        ctx.count_rays(n);
        ctx.progress.advance(1);
    });
}

/// Whether the texel's surface lies inside a closed solid: most of the rays from its points
/// over its hemisphere meet the back of a closed piece (a triangle with no back twin: the
/// open double-sided pieces have twins, and their backs are surfaces of their own).
fn is_buried(ctx: &BakeCtx, job: &TexelJob, rays: &mut u64) -> bool {
    let mut inside = 0;
    for k in 0..TEST_RAYS {
        let (p, n, _) = job.points[k % job.points.len()];
        let (t, b) = n.any_orthonormal_pair();
        // Elevations of 30 and 60 degrees, four azimuths each, the second ring turned 45.
        let (ring, step) = (k / 4, k % 4);
        let elevation = if ring == 0 { 30f32 } else { 60f32 }.to_radians();
        let azimuth = (step as f32 * 90.0 + ring as f32 * 45.0).to_radians();
        let dir = (n * elevation.sin() + (t * azimuth.cos() + b * azimuth.sin()) * elevation.cos()).normalize();
        *rays += 1;
        let Some(hit) = ctx.intersect(p + n * ctx.eps, dir, 0.0, f32::MAX) else { continue };
        let tri = ctx.rs.triangle(hit.triangle);
        let behind = tri.front_normal.dot(dir) > 0.0;
        let twin = ctx.layouts.get(&tri.mesh).and_then(|l| l.sides.back_twin(tri.primitive, tri.index)).is_some();
        if behind && !twin {
            inside += 1;
        }
        // Stop as soon as the answer is known either way.
        if inside >= BURIED_AT || inside + (TEST_RAYS - 1 - k) < BURIED_AT {
            break;
        }
    }
    inside >= BURIED_AT
}

/// For each buried job, the nearest job that is not buried within [`REACH_TEXELS`] texels
/// (by the weighted centre of their points; ties go to the lower index, so the answer does
/// not depend on threads).
fn light_sources(ctx: &BakeCtx, jobs: &[TexelJob]) -> Vec<(usize, usize)> {
    if !jobs.iter().any(|j| j.buried) {
        return Vec::new();
    }
    let reach = REACH_TEXELS / ctx.texels_per_unit;
    let centres: Vec<Vec3> = jobs.iter().map(|j| j.points.iter().map(|(p, _, w)| *p * *w).sum()).collect();
    let cell = |p: Vec3| (p / reach).floor().as_ivec3();
    let mut grid: HashMap<glam::IVec3, Vec<usize>> = HashMap::new();
    for (i, _) in jobs.iter().enumerate().filter(|(_, j)| !j.buried) {
        grid.entry(cell(centres[i])).or_default().push(i);
    }
    let mut found = Vec::new();
    for (i, _) in jobs.iter().enumerate().filter(|(_, j)| j.buried) {
        let c = centres[i];
        let home = cell(c);
        let mut best: Option<(f32, usize)> = None;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    for &k in grid.get(&(home + glam::IVec3::new(dx, dy, dz))).into_iter().flatten() {
                        let d = centres[k].distance_squared(c);
                        if d <= reach * reach && best.is_none_or(|(bd, bk)| d < bd || (d == bd && k < bk)) {
                            best = Some((d, k));
                        }
                    }
                }
            }
        }
        if let Some((_, k)) = best {
            found.push((i, k));
        }
    }
    found
}

/// Gives each buried texel the light of its source ([`light_sources`]) in the baked layer and
/// in every light's layer.
pub(super) fn fill_layers(ctx: &BakeCtx, jobs: &[TexelJob], baked: &mut Pages, lights: &mut [Pages]) {
    let sources = light_sources(ctx, jobs);
    fill(ctx, jobs, &sources, baked);
    for layer in lights {
        fill(ctx, jobs, &sources, layer);
    }
}

/// Gives each buried texel of `pages` the light of its source (from [`light_sources`]).
fn fill(ctx: &BakeCtx, jobs: &[TexelJob], sources: &[(usize, usize)], pages: &mut [Vec<Vec3>]) {
    for &(buried, source) in sources {
        let (b, s) = (&jobs[buried], &jobs[source]);
        let value = pages[s.page][ctx.texel_index(s.page, s.x, s.y)];
        pages[b.page][ctx.texel_index(b.page, b.x, b.y)] = value;
    }
}
