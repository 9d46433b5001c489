//! Adaptive hemisphere sampling for the soft light (bounces and skylight): every texel starts
//! with [`BakeOptions::indirect_samples`] cosine-weighted rays, then doubles them until the
//! relative standard error of its estimate reaches [`BakeOptions::target_error`] or it has
//! [`BakeOptions::max_indirect_samples`].
//!
//! Directions come from a scrambled (0,2)-sequence per surface point (van der Corput and
//! Sobol's second dimension, each XOR-scrambled by the texel's random numbers): every prefix
//! is well stratified, so a texel can stop after any doubling, and its samples never depend
//! on another texel's. The error measure's floor (texels darker than a fifth of the mean are
//! judged by an absolute error, or the darkest corners would take every ray) comes from the
//! first pass over all texels, summed in texel order. So the result does not depend on the
//! thread count.
//!
//! [`BakeOptions::indirect_samples`]: super::BakeOptions::indirect_samples
//! [`BakeOptions::target_error`]: super::BakeOptions::target_error
//! [`BakeOptions::max_indirect_samples`]: super::BakeOptions::max_indirect_samples

use super::denoise::Guides;
use super::jobs::TexelJob;
use super::{BakeCtx, BakeError};
use crate::light::{cosine_direction, luminance};
use crate::rng::Rng;
use glam::Vec3;
use rayon::prelude::*;

/// A texel's estimate of the light its hemisphere brings.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Estimate {
    /// The mean (irradiance, or whatever the sampled function gives, averaged over the texel).
    pub mean: Vec3,
    /// The variance of the mean's luminance (the sample variance over the sample count).
    pub var: f32,
    /// Rays the texel cast.
    pub samples: u32,
}

/// A texel's running sums while it samples.
#[derive(Clone, Copy, Default)]
struct Sums {
    sum: Vec3,
    lum: f64,
    lum2: f64,
    /// Samples taken per surface point.
    per_point: u32,
}

impl Sums {
    fn estimate(&self, points: usize) -> Estimate {
        let n = (self.per_point as usize * points).max(1) as f64;
        let mean_l = self.lum / n;
        let var = if n > 1.0 { ((self.lum2 / n - mean_l * mean_l).max(0.0) / (n - 1.0)) as f32 } else { f32::INFINITY };
        Estimate { mean: self.sum / n as f32, var, samples: n as u32 }
    }
}

/// How many rays each texel may take, and when it may stop.
#[derive(Clone, Copy, Debug)]
pub(super) struct Budget {
    pub min: u32,
    pub max: u32,
    /// Relative standard error at which a texel stops (0: every texel takes `min`).
    pub target: f32,
}

impl Budget {
    /// Whether texels sample adaptively.
    pub fn adaptive(&self) -> bool {
        self.target > 0.0 && self.max > self.min
    }

    /// Passes over the texels (for progress totals).
    pub fn passes(&self) -> u64 {
        if self.adaptive() {
            2
        } else {
            1
        }
    }

    pub fn of(o: &super::BakeOptions) -> Self {
        let min = o.indirect_samples.max(1);
        Budget { min, max: o.max_indirect_samples.max(min), target: o.target_error.max(0.0) }
    }
}

/// Texels darker than this fraction of the mean luminance are judged by the absolute error
/// this fraction of the mean allows.
const DARK_FLOOR: f32 = 0.2;

/// Estimates, for every job, the mean over its surface points and cosine-weighted directions
/// of `f(origin, normal, direction)` (origin already offset off the surface), sampling
/// adaptively within `budget`. `stream` keys the random numbers (one per stage and bounce).
///
/// Texels sample in passes: all take `budget.min`, then every texel not yet within the target
/// doubles its rays, pass after pass. A texel's error is judged by the variance of one ray's
/// light pooled over its neighbours on the same surface (`pool`), not by its own alone: a
/// texel whose few rays all missed a small bright patch (a sunlit spot seen from afar) has
/// no variance of its own, and would otherwise stop too early, too dark. Progress advances
/// by one per job and pass ([`Budget::passes`]). Each estimate's `var` is the pooled one.
pub(super) fn sample_hemispheres<F>(
    ctx: &BakeCtx,
    jobs: &[TexelJob],
    budget: Budget,
    stream: u64,
    pool: Option<&Guides>,
    f: F,
) -> Result<Vec<Estimate>, BakeError>
where
    F: Fn(Vec3, Vec3, Vec3) -> Vec3 + Sync,
{
    let mut sums: Vec<Sums> = jobs
        .par_iter()
        .enumerate()
        .map(|(ji, job)| {
            let mut s = Sums::default();
            if ctx.stopping() {
                return s;
            }
            let per_point = budget.min.div_ceil(job.points.len() as u32).max(1);
            take(ctx, job, ji, stream, &mut s, per_point, &f);
            ctx.progress.advance(1);
            s
        })
        .collect();
    ctx.check_cancelled()?;
    let estimates = |sums: &[Sums]| -> Vec<Estimate> {
        let e: Vec<Estimate> = sums.iter().zip(jobs).map(|(s, j)| s.estimate(j.points.len())).collect();
        // Per-ray variance, pooled, back to the variance of each texel's mean.
        let per_ray: Vec<f32> = e.iter().map(|e| if e.var.is_finite() { e.var * e.samples as f32 } else { 0.0 }).collect();
        let pooled = match pool {
            Some(g) => g.pool(&per_ray),
            None => per_ray,
        };
        e.into_iter().zip(pooled).map(|(e, v)| Estimate { var: v / e.samples.max(1) as f32, ..e }).collect()
    };
    if !budget.adaptive() {
        return Ok(estimates(&sums));
    }
    // The floor of the relative error: from the first pass, in texel order.
    let first = estimates(&sums);
    let total: f64 = first.iter().map(|e| luminance(e.mean) as f64).sum();
    let floor = (DARK_FLOOR as f64 * total / jobs.len().max(1) as f64) as f32;
    let mut current = first;
    let mut done = vec![false; jobs.len()];
    loop {
        let mut any = false;
        for (ji, (e, job)) in current.iter().zip(jobs).enumerate() {
            let max_per_point = budget.max.div_ceil(job.points.len() as u32).max(1);
            let scale = luminance(e.mean).max(floor);
            if !done[ji] && (scale <= 0.0 || e.var.sqrt() <= budget.target * scale || sums[ji].per_point >= max_per_point) {
                done[ji] = true;
                ctx.progress.advance(1);
            }
            any |= !done[ji];
        }
        if !any {
            break;
        }
        sums.par_iter_mut().zip(jobs.par_iter().enumerate()).zip(done.par_iter()).for_each(|((s, (ji, job)), &done)| {
            if done || ctx.stopping() {
                return;
            }
            let max_per_point = budget.max.div_ceil(job.points.len() as u32).max(1);
            let more = s.per_point.min(max_per_point - s.per_point);
            take(ctx, job, ji, stream, s, more, &f);
        });
        ctx.check_cancelled()?;
        current = estimates(&sums);
    }
    Ok(current)
}

/// Samples `more` further directions at each of the job's points.
fn take<F>(ctx: &BakeCtx, job: &TexelJob, ji: usize, stream: u64, s: &mut Sums, more: u32, f: &F)
where
    F: Fn(Vec3, Vec3, Vec3) -> Vec3,
{
    let mut rng = Rng::new(ctx.o.seed, stream, ji as u64);
    let points = job.points.len() as f32;
    for &(p, n, w) in &job.points {
        // Each point's scrambles: the same for every pass, so passes continue one sequence.
        let (a, b) = {
            let r = rng.next_u64();
            (r as u32, (r >> 32) as u32)
        };
        let origin = p + n * ctx.eps;
        for i in s.per_point..s.per_point + more {
            let u1 = ((i.reverse_bits() ^ a) >> 8) as f32 * (1.0 / (1u32 << 24) as f32);
            let u2 = ((sobol2(i) ^ b) >> 8) as f32 * (1.0 / (1u32 << 24) as f32);
            let dir = cosine_direction(n, u1, u2);
            let v = f(origin, n, dir) * (w * points);
            let l = luminance(v) as f64;
            s.sum += v;
            s.lum += l;
            s.lum2 += l * l;
        }
    }
    ctx.count_rays(more as u64 * job.points.len() as u64);
    s.per_point += more;
}

/// The second dimension of the Sobol sequence (with van der Corput's first, a (0,2)-sequence:
/// every prefix of 2^k points has one point in each of 2^k elementary intervals).
fn sobol2(mut i: u32) -> u32 {
    let (mut v, mut r) = (1u32 << 31, 0u32);
    while i != 0 {
        if i & 1 != 0 {
            r ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::sobol2;

    #[test]
    fn the_first_two_dimensions_stratify_every_power_of_two_prefix() {
        for k in 1..=8u32 {
            let n = 1u32 << k;
            // Every square-ish elementary interval (2^a by 2^(k-a)) holds exactly one point.
            for a in 0..=k {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let x = i.reverse_bits() >> (32 - a.max(1)) & ((1 << a) - 1);
                    let y = if k - a == 0 { 0 } else { sobol2(i) >> (32 - (k - a)) };
                    let cell = (x << (k - a)) | y;
                    assert!(!seen[cell as usize], "prefix {n}, intervals 2^{a} x 2^{}: two points in one", k - a);
                    seen[cell as usize] = true;
                }
            }
        }
    }
}
