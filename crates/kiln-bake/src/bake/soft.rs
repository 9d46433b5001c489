//! Stage 7, the soft light's direction (directional bakes only): per normal-mapped texel, one
//! final gather of the finished light (every layer, off the surfaces its rays meet, the
//! emitters and the sky) gives the moments of the soft light's radiance over the hemisphere,
//! from which `kiln_scene::directional::soft_deviation` makes what its soft direction page
//! holds. The punctual lights' direct light is not in it (the direction page holds that):
//! what the rays see is light already reflected or emitted.
//!
//! A gather of its own rather than sums kept in the bounces' sampling: the bounces are
//! guided, adaptive and denoised, and what they would need to keep per texel (a vector and
//! a second moment through every pass and shard record) would change every bake's records;
//! this stage is one more loop of its own, deterministic per texel, so shards merge to the
//! same bits as a whole bake.

use super::bounce::Lookup;
use super::ctx::{BakeCtx, Pages, TexelJob};
use super::helpers::emitters::Emitters;
use super::helpers::pages::blank;
use super::helpers::sampling::square_point;
use crate::light::{cosine_direction, luminance};
use crate::rng::Rng;
use glam::Vec3;

/// Rays per texel (spread over its surface points).
pub(super) const RAYS: u32 = 256;

/// Per texel (zero where no point has a normal map): the soft light's gradient deviation
/// (`kiln_scene::directional::soft_deviation`), for its soft direction page.
pub(super) fn stage(ctx: &BakeCtx, jobs: &[TexelJob], finished: &Pages, emitters: &Emitters) -> Result<Pages, super::BakeError> {
    ctx.progress.stage("soft light's direction", jobs.len() as u64);
    let lookup = Lookup::new(ctx);
    let cost = |ji: usize| if jobs[ji].bumps.is_some() { jobs[ji].points.len() as u64 } else { 0 };
    let deviations = ctx.work.map("soft light's direction", jobs.len(), cost, |ji| {
        let job = &jobs[ji];
        let d = match job.bumps.is_some() && !ctx.stopping() {
            true => deviation(ctx, &lookup, finished, emitters, job, ji),
            false => Vec3::ZERO,
        };
        ctx.progress.advance(1);
        d
    })?;
    ctx.check_cancelled()?;
    let mut pages = blank(&ctx.page_sizes);
    for (job, d) in jobs.iter().zip(deviations) {
        pages[job.page][ctx.texel_index(job.page, job.x, job.y)] = d;
    }
    Ok(pages)
}

/// One texel's gather: rays uniform over each point's hemisphere (a scrambled (0,2)-sequence
/// per point, as the bounces' are), whose luminance estimates ∫ L cos θ, ∫ L ω and ∫ L (2π L
/// cos θ, 2π L ω, 2π L): uniform, not cosine-weighted, so that no weight grows without bound
/// at grazing rays (∫ L and ∫ L ω would weigh a cosine-weighted ray by 1 / cos θ).
fn deviation(ctx: &BakeCtx, lookup: &Lookup, source: &Pages, emitters: &Emitters, job: &TexelJob, ji: usize) -> Vec3 {
    let mut rng = Rng::new(ctx.o.seed, 500, ji as u64);
    let per_point = RAYS.div_ceil(job.points.len() as u32).max(1);
    let (mut e, mut vector, mut radiance, mut n0) = (0.0f32, Vec3::ZERO, 0.0f32, Vec3::ZERO);
    for &(p, n, w) in &job.points {
        let origin = p + n * ctx.eps;
        let weight = w * std::f32::consts::TAU / per_point as f32;
        let (a, b) = {
            let r = rng.next_u64();
            (r as u32, (r >> 32) as u32)
        };
        for i in 0..per_point {
            let (u1, u2) = square_point(i, a, b);
            // cos θ = u1, uniform: the cosine-weighted map of 1 - u1².
            let dir = cosine_direction(n, 1.0 - u1 * u1, u2);
            let l = match ctx.nearest(origin, dir, 0.0, f32::MAX) {
                Some(hit) => lookup.reflected(&hit, source) + emitters.seen(hit.triangle, hit.barycentric, dir),
                None => ctx.sky.map_or(Vec3::ZERO, |s| s.radiance(dir)),
            };
            let l = luminance(l) * weight;
            e += l * dir.dot(n).max(0.0);
            vector += dir * l;
            radiance += l;
        }
        n0 += n * w;
    }
    ctx.count_rays(per_point as u64 * job.points.len() as u64);
    kiln_scene::directional::soft_deviation(e, vector, radiance, n0.normalize_or_zero())
}
