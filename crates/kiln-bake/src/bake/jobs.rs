//! Stage 2, texels: the texels to light ([`TexelJob`]s), with their surface points in world
//! space, moved out of any geometry they lie inside. (Which of them are buried in a closed
//! solid is the next stage's question: [`super::buried`].)

use super::ctx::{BakeCtx, TexelJob};
use super::helpers::bumps::{mapped_normal, Bump};
use glam::{Mat3, Vec3};
use rayon::prelude::*;

/// Texels to light, in a fixed order: instance, then row, then column. Points inside
/// geometry (a floor texel under a wall) move out before anything is lit.
pub(super) fn texel_jobs(ctx: &BakeCtx) -> Vec<TexelJob> {
    let mut jobs: Vec<TexelJob> = Vec::new();
    for p in &ctx.placed {
        let l = &ctx.layouts[&p.mesh];
        let normal_matrix = Mat3::from_mat4(p.world).inverse().transpose();
        for ty in 0..l.height {
            for tx in 0..l.width {
                let samples = &l.texels.texels[(ty * l.width + tx) as usize];
                if samples.is_empty() {
                    continue;
                }
                let points: Vec<(Vec3, Vec3, f32)> = samples
                    .iter()
                    .map(|s| (p.world.transform_point3(s.position), (normal_matrix * s.normal).normalize_or_zero(), s.weight))
                    .collect();
                // Directional bakes reflect a normal-mapped texel's light at its mapped normals.
                let bumps: Vec<Option<Bump>> = match ctx.directional {
                    true => samples.iter().zip(&points).map(|(s, pt)| mapped_normal(ctx.scene, &l.primitives, &p.world, pt.1, s)).collect(),
                    false => Vec::new(),
                };
                let bumps = bumps
                    .iter()
                    .any(Option::is_some)
                    .then(|| bumps.iter().zip(&points).map(|(b, pt)| b.unwrap_or((pt.1, false))).collect());
                jobs.push(TexelJob { page: p.page, x: p.x + tx, y: p.y + ty, points, bumps, pushed: false, buried: false });
            }
        }
    }
    let texel_size = 1.0 / ctx.texels_per_unit;
    jobs.par_iter_mut().for_each(|job| {
        let mut n = 0;
        for pt in &mut job.points {
            let q = push_out_of_geometry(ctx, pt.0, pt.1, texel_size, &mut n);
            job.pushed |= q != pt.0;
            pt.0 = q;
        }
        ctx.count_rays(n);
    });
    jobs
}

/// A surface point that lies inside geometry (its tangent-plane neighbourhood meets a back
/// face within `reach`, a texel) moves just past that face, to the side it can see from:
/// this keeps light from leaking under walls one texel thick.
fn push_out_of_geometry(ctx: &BakeCtx, p: Vec3, n: Vec3, reach: f32, rays: &mut u64) -> Vec3 {
    let eps = ctx.eps;
    let (t, b) = n.any_orthonormal_pair();
    let origin = p + n * eps;
    let mut best: Option<(f32, Vec3)> = None;
    for dir in [t, -t, b, -b] {
        *rays += 1;
        if let Some(hit) = ctx.rs.intersect(origin, dir, 0.0, reach) {
            // A back face seen from the point within a texel: the point is behind it. Not
            // where the back is a surface of its own (a double-sided open piece, as inside
            // a lamp shade, where a ray along a concave side meets the side itself).
            let twin = {
                let tri = ctx.rs.triangle(hit.triangle);
                ctx.layouts.get(&tri.mesh).and_then(|l| l.sides.back_twin(tri.primitive, tri.index)).is_some()
            };
            if !twin && hit.geometric_normal.dot(dir) > 0.0 && best.is_none_or(|(d, _)| hit.t < d) {
                best = Some((hit.t, hit.position + dir * (2.0 * eps)));
            }
        }
    }
    best.map_or(p, |(_, q)| q)
}
