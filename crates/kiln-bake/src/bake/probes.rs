//! Stage "probes": light probes for dynamic geometry (issue 28), after the bounces, from the
//! finished layers. Self-contained: it reads the context, the finished light and the emitters, and
//! hands back a checked [`ProbeField`]; nothing else depends on it.
//!
//! 1. **Placement.** A grid over the static bounds ([`kiln_probes::place`]: `--probe-spacing`
//!    metres apart, or the longest side over 8), refined near the static triangles to half
//!    and a quarter of that, plus one probe per node marked `"kiln_probe": true`.
//! 2. **Validity.** The buried-texel test, for a point: [`TEST_RAYS`] rays over the sphere; a
//!    probe whose rays meet the back of closed geometry (no back twin) at least half the
//!    time is inside a solid. It moves just past the nearest such back face (out of the
//!    solid, the way the ray left it) and is tested again; one still inside, or moved further
//!    than half its cell's side, is dropped.
//! 3. **Light.** The lightmaps' own estimator, for every direction instead of a hemisphere:
//!    [`GATHER_RAYS`] directions (a spherical Fibonacci set turned per probe) that see the sky
//!    where they escape, emitters where they meet them, and elsewhere the finished light of
//!    the surface they meet (every layer, baked and mixed, times its albedo: all bounces and
//!    the tail, as the bounces stage reads them); plus each fully baked punctual light as a
//!    delta, shadowed by a ray. Mixed lights' direct light is not in the probes: dynamic
//!    objects take it from the light model with stencil shadows, as today. Projected to L2
//!    and deringed ([`Sh9::from_radiance`]).
//! 4. **Mesh.** Delaunay over the probes; each tetrahedron edge is tested with a ray, and
//!    a tetrahedron with edges through geometry gets its cut plane (what stops light leaking
//!    through walls: `kiln_probes::field`).

use super::bounce::Lookup;
use super::ctx::{BakeCtx, Pages};
use super::helpers::emitters::Emitters;
use crate::error::BakeError;
use crate::rng::Rng;
use glam::{Mat3, Quat, Vec3};
use kiln_probes::{place, sh, ProbeField, Radiance, Sh9};
use kiln_scene::LightMode;
use rayon::prelude::*;

/// Validity rays per probe.
const TEST_RAYS: usize = 32;
/// Gathering directions per probe.
pub const GATHER_RAYS: usize = 1024;
/// Directions the deringing checks.
const CHECK_DIRECTIONS: usize = 512;

/// The probes [`super::BakeOptions::probes`] asks for, lit, and how many were placed before
/// those inside solids went (none when it is `None`, or when no probe is left).
pub(super) fn stage(ctx: &BakeCtx, finished: &Pages, emitters: &Emitters) -> Result<Option<(ProbeField, usize)>, BakeError> {
    let Some(spacing) = ctx.o.probes else { return Ok(None) };
    let b = ctx.ray_scene.bounds();
    if b.is_empty() {
        return Ok(None);
    }
    let spacing = spacing.filter(|s| *s > 0.0).unwrap_or_else(|| place::auto_spacing(b.extent()));
    let triangles: Vec<[Vec3; 3]> = ctx.rs.triangles().iter().filter(|t| t.included).map(|t| t.positions).collect();
    let mut wanted = place::refined_grid(b.min, b.max, spacing, &triangles);
    wanted.extend(
        ctx.scene
            .nodes
            .iter()
            .filter(|n| n.marked_probe && n.in_scene)
            .map(|n| place::Placed { at: n.world.w_axis.truncate(), cell: spacing }),
    );
    ctx.progress.stage("probes", wanted.len() as u64 * 2);
    let positions: Vec<Vec3> = wanted
        .par_iter()
        .filter_map(|p| {
            let kept = valid_place(ctx, p.at, p.cell);
            ctx.progress.advance(1);
            kept
        })
        .collect();
    if positions.is_empty() {
        return Ok(None);
    }
    let lookup = Lookup::new(ctx);
    let directions = sh::sphere_directions(GATHER_RAYS);
    let check = sh::sphere_directions(CHECK_DIRECTIONS);
    let shs: Vec<Sh9> = positions
        .par_iter()
        .enumerate()
        .map(|(i, &p)| {
            let r = gather(ctx, &lookup, finished, emitters, p, &directions, i as u64);
            ctx.progress.advance(1);
            Sh9::from_radiance(&r, &check)
        })
        .collect();
    let (tets, neighbors, cuts) = kiln_probes::mesh(&positions, |a, b| crossing(ctx, a, b));
    // Never hand the writer a field the reader would refuse.
    let field =
        ProbeField::new(positions, shs, tets, neighbors, cuts).map_err(|e| BakeError::Inconsistent(format!("the light probes: {e}")))?;
    Ok(Some((field, wanted.len())))
}

/// Where probe `p` may stay: itself, moved out of a solid, or `None` (dropped).
pub(super) fn valid_place(ctx: &BakeCtx, p: Vec3, spacing: f32) -> Option<Vec3> {
    let mut at = p;
    for _ in 0..2 {
        match inside_solid(ctx, at) {
            None => return (at.distance(p) <= 0.5 * spacing).then_some(at),
            Some(exit) => at = exit,
        }
    }
    None
}

/// `None` when `p` is not inside a solid; else the place just past the nearest back face
/// its rays met.
fn inside_solid(ctx: &BakeCtx, p: Vec3) -> Option<Vec3> {
    let mut backs = 0;
    let mut nearest: Option<(f32, Vec3)> = None;
    for d in sh::sphere_directions(TEST_RAYS) {
        let Some(hit) = ctx.intersect(p, d, 0.0, f32::MAX) else { continue };
        let tri = ctx.rs.triangle(hit.triangle);
        let twin = ctx.layouts.get(&tri.mesh).and_then(|l| l.sides.back_twin(tri.primitive, tri.index)).is_some();
        if tri.front_normal.dot(d) > 0.0 && !twin {
            backs += 1;
            if nearest.is_none_or(|(t, _)| hit.t < t) {
                nearest = Some((hit.t, d));
            }
        }
    }
    ctx.count_rays(TEST_RAYS as u64);
    if backs * 2 < TEST_RAYS {
        return None;
    }
    let (t, d) = nearest?;
    Some(p + d * (t + 100.0 * ctx.eps))
}

/// Probe `i` at `p`: its incoming radiance projected onto the SH basis (stage docs).
fn gather(ctx: &BakeCtx, lookup: &Lookup, source: &Pages, emitters: &Emitters, p: Vec3, directions: &[Vec3], i: u64) -> Radiance {
    let mut r = Radiance::default();
    // Each probe's directions turned by its own rotation: no pattern shared between probes.
    let mut rng = Rng::new(ctx.o.seed, 400, i);
    let turn = Mat3::from_quat(
        Quat::from_xyzw(rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5, rng.next_f32() - 0.5).normalize(),
    );
    let w = 4.0 * std::f32::consts::PI / directions.len() as f32;
    for &d0 in directions {
        let d = turn * d0;
        let l = match ctx.nearest(p, d, 0.0, f32::MAX) {
            Some(hit) => lookup.reflected(&hit, source) + emitters.seen(hit.triangle, hit.barycentric, d),
            None => ctx.sky.map_or(Vec3::ZERO, |s| s.radiance(d)),
        };
        r.add(d, l, w);
    }
    let mut rays = directions.len() as u64;
    for light in ctx.lights.iter().filter(|l| l.mode == LightMode::Baked) {
        let (dir, dist) = light.towards(p);
        let e = light.unoccluded(p, 1.0);
        if e == Vec3::ZERO {
            continue;
        }
        rays += 1;
        let t_max = if dist.is_finite() { dist - 2.0 * ctx.eps } else { f32::MAX };
        let through = ctx.transmittance(p, dir, t_max);
        if through > 0.0 {
            r.add_delta(dir, e * through);
        }
    }
    ctx.count_rays(rays);
    r
}

/// Where the segment between probes `a` and `b` first meets geometry, and the surface's
/// normal there.
fn crossing(ctx: &BakeCtx, a: Vec3, b: Vec3) -> Option<(Vec3, Vec3)> {
    let len = a.distance(b);
    if len <= 0.0 {
        return None;
    }
    ctx.count_rays(1);
    let hit = ctx.intersect(a, (b - a) / len, 0.0, len)?;
    Some((hit.position, hit.geometric_normal))
}
