//! Stage 2: the scene rays see, and the texels to light with their surface points in world
//! space, moved out of any geometry they lie inside.

use super::layout::MeshLayout;
use super::BakeCtx;
use glam::{Mat3, Vec3};
use kiln_scene::Scene;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// One texel to light: its atlas position and its surface points in world space.
pub(super) struct TexelJob {
    pub page: usize,
    pub x: u32,
    pub y: u32,
    /// (position, unit normal, weight); the weights sum to 1.
    pub points: Vec<(Vec3, Vec3, f32)>,
    /// How far along the surface the texel's points see before geometry blocks them.
    pub clearance: f32,
}

/// The scene rays see: static geometry only, with the layouts' primitives (the same
/// triangles as the scene's, so the hits name layout primitives).
pub(super) fn ray_scene(scene: &Scene, dynamic: &[bool], layouts: &BTreeMap<usize, MeshLayout>) -> Scene {
    let mut ray_scene = scene.clone();
    for (n, node) in ray_scene.nodes.iter_mut().enumerate() {
        if dynamic[n] {
            node.mesh = None;
        }
    }
    for (&mesh, l) in layouts {
        ray_scene.meshes[mesh].primitives = l.primitives.clone();
    }
    ray_scene
}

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
                let points = samples
                    .iter()
                    .map(|s| (p.world.transform_point3(s.position), (normal_matrix * s.normal).normalize_or_zero(), s.weight))
                    .collect();
                jobs.push(TexelJob { page: p.page, x: p.x + tx, y: p.y + ty, points, clearance: f32::INFINITY });
            }
        }
    }
    let texel_size = 1.0 / ctx.texels_per_unit;
    // Far enough for the indirect filter's widest reach.
    let clearance_reach = texel_size * (ctx.o.indirect_filter as f32 + 1.5) * 2.0;
    jobs.par_iter_mut().for_each(|job| {
        let mut n = 0;
        for pt in &mut job.points {
            let (q, c) = push_out_of_geometry(ctx, pt.0, pt.1, texel_size, clearance_reach, &mut n);
            pt.0 = q;
            job.clearance = job.clearance.min(c);
        }
        ctx.count_rays(n);
    });
    jobs
}

/// A surface point that lies inside geometry (its tangent-plane neighbourhood meets a back
/// face within `reach`, a texel) moves just past that face, to the side it can see from:
/// this keeps light from leaking under walls one texel thick.
///
/// The same rays, cast up to `clearance_reach`, also give the point's clearance: how far it
/// can look along its surface before geometry stands in the way. The indirect filter never
/// averages across more than that, so it does not smear light under walls either.
fn push_out_of_geometry(ctx: &BakeCtx, p: Vec3, n: Vec3, reach: f32, clearance_reach: f32, rays: &mut u64) -> (Vec3, f32) {
    let eps = ctx.eps;
    let (t, b) = n.any_orthonormal_pair();
    let origin = p + n * eps;
    let mut best: Option<(f32, Vec3)> = None;
    let mut clearance = clearance_reach;
    for dir in [t, -t, b, -b] {
        *rays += 1;
        if let Some(hit) = ctx.rs.intersect(origin, dir, 0.0, clearance_reach.max(reach)) {
            clearance = clearance.min(hit.t);
            // A back face seen from the point within a texel: the point is behind it.
            if hit.t <= reach && hit.geometric_normal.dot(dir) > 0.0 && best.is_none_or(|(d, _)| hit.t < d) {
                best = Some((hit.t, hit.position + dir * (2.0 * eps)));
            }
        }
    }
    (best.map_or(p, |(_, q)| q), clearance)
}
