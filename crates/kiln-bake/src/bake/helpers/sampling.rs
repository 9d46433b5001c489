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
//! With [`BakeOptions::guided`] (`--quality default` and `final`), passes after the first are guided
//! ([`Guide`]) where a texel's light is concentrated: the first pass notes which bins of the
//! square the directions are drawn from brought each texel's light, averaged over its near
//! neighbours, and later rays are drawn mostly in proportion to that (each divided by the
//! density it was drawn from, so the estimates stay unbiased). A small bright secondary
//! source that a texel's own rays rarely hit (the inside of a lamp shade, lit by its bulb and
//! seen through the opening) is found by some of its neighbours' rays, and then sampled
//! where it lies instead of by chance.
//!
//! [`BakeOptions::guided`]: crate::BakeOptions::guided
//! [`BakeOptions::indirect_samples`]: crate::BakeOptions::indirect_samples
//! [`BakeOptions::target_error`]: crate::BakeOptions::target_error
//! [`BakeOptions::max_indirect_samples`]: crate::BakeOptions::max_indirect_samples

use super::denoise::Guides;
use super::work::Record;
use crate::bake::ctx::{BakeCtx, TexelJob};
use crate::bake::options::BakeOptions;
use crate::error::BakeError;
use crate::light::{cosine_direction, luminance};
use crate::rng::Rng;
use glam::Vec3;
use rayon::prelude::*;

/// A texel's estimate of the light its hemisphere brings.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Estimate {
    /// The mean (irradiance, or whatever the sampled function gives, averaged over the texel).
    pub mean: Vec3,
    /// The variance of the mean's luminance (the sample variance over the sample count).
    pub var: f32,
    /// Rays the texel cast.
    pub samples: u32,
}

/// A texel's running sums while it samples (the emitters' sampler keeps them too).
#[derive(Clone, Copy, Default)]
pub(crate) struct Sums {
    sum: Vec3,
    lum: f64,
    lum2: f64,
    /// Samples taken per surface point.
    pub per_point: u32,
}

impl Sums {
    /// Adds one sample; returns its luminance.
    pub fn add(&mut self, v: Vec3) -> f64 {
        let l = luminance(v) as f64;
        self.sum += v;
        self.lum += l;
        self.lum2 += l * l;
        l
    }

    /// The estimate of a texel with `points` surface points.
    pub fn estimate(&self, points: usize) -> Estimate {
        let n = (self.per_point as usize * points).max(1) as f64;
        let mean_l = self.lum / n;
        let var = if n > 1.0 { ((self.lum2 / n - mean_l * mean_l).max(0.0) / (n - 1.0)) as f32 } else { f32::INFINITY };
        Estimate { mean: self.sum / n as f32, var, samples: n as u32 }
    }
}

impl Record for Sums {
    fn put(&self, out: &mut Vec<u8>) {
        self.sum.put(out);
        self.lum.put(out);
        self.lum2.put(out);
        self.per_point.put(out);
    }
    fn get(bytes: &mut &[u8]) -> Option<Self> {
        Some(Sums { sum: Vec3::get(bytes)?, lum: f64::get(bytes)?, lum2: f64::get(bytes)?, per_point: u32::get(bytes)? })
    }
}

/// How many rays each texel may take, and when it may stop.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Budget {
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

    pub fn of(o: &BakeOptions) -> Self {
        let min = o.indirect_samples.max(1);
        Budget { min, max: o.max_indirect_samples.max(min), target: o.target_error.max(0.0) }
    }
}

/// The estimates' means, through the edge-aware filter over `levels` levels when there are
/// guides (each texel's variance guiding it), and the samples per texel on average.
pub(crate) fn filtered(estimates: &[Estimate], guides: Option<&Guides>, levels: u32) -> (Vec<Vec3>, f64) {
    let samples = estimates.iter().map(|e| e.samples as f64).sum::<f64>() / estimates.len().max(1) as f64;
    let means: Vec<Vec3> = estimates.iter().map(|e| e.mean).collect();
    let means = match guides {
        Some(g) => g.denoise(&means, &estimates.iter().map(|e| e.var).collect::<Vec<_>>(), levels),
        None => means,
    };
    (means, samples)
}

/// Texels darker than this fraction of the mean luminance are judged by the absolute error
/// this fraction of the mean allows.
pub(crate) const DARK_FLOOR: f32 = 0.2;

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
/// With guiding, the variance a texel stops by is never below what its learnt bins' spread
/// implies, and its later passes are guided by those bins ([`learn`], [`Guide`]).
pub(crate) fn sample_hemispheres<F>(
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
    // With guiding (BakeOptions::guided), the first pass also notes, per texel, which bins
    // of directions brought its light (only when there are later passes to guide).
    let guided = ctx.o.guided && budget.adaptive();
    let run = Run { ctx, stream, f: &f };
    let points = |ji: usize| jobs[ji].points.len() as u64;
    let first_pass = ctx.work.map(&format!("stream {stream}, pass 1"), jobs.len(), points, |ji| {
        let (job, mut s) = (&jobs[ji], Sums::default());
        let mut bins = ([0.0; BINS], [0u32; BINS]);
        if ctx.stopping() {
            return (s, guided.then(|| Bins::new(&[f32::NAN; BINS])));
        }
        let per_point = budget.min.div_ceil(job.points.len() as u32).max(1);
        let directions = if guided { Directions::Learning(&mut bins) } else { Directions::Cosine };
        run.take(job, ji, &mut s, per_point, directions);
        ctx.progress.advance(1);
        let learnt = guided.then(|| {
            let (light, rays) = bins;
            Bins::new(&std::array::from_fn(|b| if rays[b] > 0 { light[b] / rays[b] as f32 } else { f32::NAN }))
        });
        (s, learnt)
    })?;
    let (mut sums, light): (Vec<Sums>, Vec<Option<Bins>>) = first_pass.into_iter().unzip();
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
    // Every job has its bins when guided, none otherwise; what they teach is worked out
    // once per job, and the bins dropped.
    let learnt: Option<Vec<Learnt>> =
        guided.then(|| learn(light.into_iter().flatten().collect(), pool).par_iter().map(Learnt::from).collect());
    let mut current = first;
    let mut done = vec![false; jobs.len()];
    for pass in 2.. {
        let mut any = false;
        for (ji, (e, job)) in current.iter().zip(jobs).enumerate() {
            let max_per_point = budget.max.div_ceil(job.points.len() as u32).max(1);
            let scale = luminance(e.mean).max(floor);
            let within = |var: f32, scale: f32| scale <= 0.0 || var.sqrt() <= budget.target * scale;
            let settled = within(e.var, scale)
                && learnt.as_ref().is_none_or(|l| {
                    let (var, mean) = l[ji].spread;
                    within(var / e.samples.max(1) as f32, mean.max(floor))
                });
            if !done[ji] && (settled || sums[ji].per_point >= max_per_point) {
                done[ji] = true;
                ctx.progress.advance(1);
            }
            any |= !done[ji];
        }
        if !any {
            break;
        }
        // Texels that are done cost nothing: shards divide the others.
        let cost = |ji: usize| if done[ji] { 0 } else { points(ji) };
        sums = ctx.work.map(&format!("stream {stream}, pass {pass}"), jobs.len(), cost, |ji| {
            let (job, mut s) = (&jobs[ji], sums[ji]);
            if done[ji] || ctx.stopping() {
                return s;
            }
            let max_per_point = budget.max.div_ceil(job.points.len() as u32).max(1);
            let more = s.per_point.min(max_per_point - s.per_point);
            let guide = learnt.as_ref().and_then(|l| l[ji].guide.as_deref());
            run.take(job, ji, &mut s, more, guide.map_or(Directions::Cosine, Directions::Guided));
            s
        })?;
        ctx.check_cancelled()?;
        current = estimates(&sums);
    }
    Ok(current)
}

/// How many times the first pass's light per bin is averaged with the near neighbours'
/// (each time reaching two texels further: 9 by 9 texels in all): a source a texel's own rays
/// rarely find (a lamp shade's inside, seen through its opening from across the room) is
/// found by some of the rays of the texels around it, which see it in nearly the same
/// direction. (Measured on Blender's LampTable: 2 to 5 gave the same figures.)
const GUIDE_REACH: u32 = 2;

/// A texel's mean light per ray in each bin, and which bins any ray reached. Means, not
/// sums: with a few dozen rays over 64 bins most bins get none or one, and sums would make a
/// uniform sky look uneven. (Plain floats, 0 where no ray went, so that averaging over
/// neighbours is a run of adds: quantised to 16 bits, half the memory, decoding them made
/// the learning cost as much as a bounce's first pass.)
#[derive(Clone, Copy)]
struct Bins {
    mean: [f32; BINS],
    /// 1 where some ray went into the bin (bytes, not bits, so that the sums vectorise).
    reached: [u8; BINS],
}

impl Bins {
    /// From the means per bin (NaN: no ray).
    fn new(means: &[f32; BINS]) -> Bins {
        let reached = means.map(|m| m.is_finite() as u8);
        Bins { mean: means.map(|m| if m.is_finite() { m.max(0.0) } else { 0.0 }), reached }
    }

    /// The means per bin (NaN: no ray).
    fn means(&self) -> [f32; BINS] {
        std::array::from_fn(|b| if self.reached[b] != 0 { self.mean[b] } else { f32::NAN })
    }

    /// The means with the bins no ray reached given the mean of the others (`None`: none
    /// reached).
    fn filled(&self) -> Option<[f32; BINS]> {
        let m = self.means();
        let (sum, n) = m.iter().filter(|v| v.is_finite()).fold((0.0f32, 0u32), |(s, n), v| (s + v, n + 1));
        (n > 0).then(|| m.map(|v| if v.is_finite() { v } else { sum / n as f32 }))
    }

    /// The variance of one cosine-weighted ray's light among the bins' means (each bin an equal
    /// share of such rays), and their mean.
    fn spread(&self) -> (f32, f32) {
        let Some(m) = self.filled() else { return (0.0, 0.0) };
        let (sum, sum2) = m.iter().fold((0f64, 0f64), |(a, b), &v| (a + v as f64, b + v as f64 * v as f64));
        let mean = sum / BINS as f64;
        ((sum2 / BINS as f64 - mean * mean).max(0.0) as f32, mean as f32)
    }
}

/// Per job, the mean light per bin of its first pass's rays, averaged over its near neighbours
/// on the same surface [`GUIDE_REACH`] times (neighbours' bins are measured from nearly the
/// same frame; a bin is averaged over those that have it); in job order, so the same whatever
/// the thread count.
fn learn(light: Vec<Bins>, pool: Option<&Guides>) -> Vec<Bins> {
    let Some(g) = pool else { return light };
    let mut current = light;
    for _ in 0..GUIDE_REACH {
        current = (0..current.len())
            .into_par_iter()
            .map(|i| {
                let (mut sum, mut n) = ([0.0f32; BINS], [0u32; BINS]);
                for k in std::iter::once(i).chain(g.near_neighbours(i)) {
                    let Bins { mean, reached } = &current[k];
                    for b in 0..BINS {
                        sum[b] += mean[b];
                        n[b] += reached[b] as u32;
                    }
                }
                Bins::new(&std::array::from_fn(|b| if n[b] > 0 { sum[b] / n[b] as f32 } else { f32::NAN }))
            })
            .collect();
    }
    current
}

impl Record for Bins {
    fn put(&self, out: &mut Vec<u8>) {
        self.mean.put(out);
        self.reached.put(out);
    }
    fn get(bytes: &mut &[u8]) -> Option<Self> {
        Some(Bins { mean: <[f32; BINS]>::get(bytes)?, reached: <[u8; BINS]>::get(bytes)? })
    }
}

/// What a job's learnt bins teach its later passes.
struct Learnt {
    /// The variance of one cosine-weighted ray's light that the bins imply (that of the bins'
    /// means: a floor under the true one), and their mean. The neighbourhood's rays found the
    /// rare bright bins the texel's own few may have missed, so it does not stop before it
    /// has looked there too (and does, guided, far more cheaply than by chance). Judged
    /// against the neighbourhood's mean, not the texel's own: a texel held by a floor under
    /// its variance and judged by its own mean would stop when its rays happened to bring
    /// much and go on when little, which biases it high.
    spread: (f32, f32),
    /// Only where the light comes from a few bins: elsewhere cosine-weighted rays already
    /// sample it well, and guided ones cost more (they go where the geometry is) for no less
    /// noise. (Boxed: most texels have none.)
    guide: Option<Box<Guide>>,
}

impl Learnt {
    fn from(bins: &Bins) -> Learnt {
        let spread = bins.spread();
        let (var, mean) = spread;
        let concentrated = mean > 0.0 && var.sqrt() > CONCENTRATED * mean;
        let guide = concentrated.then(|| bins.filled().and_then(|m| Guide::new(&m)).map(Box::new)).flatten();
        Learnt { spread, guide }
    }
}

/// One run of [`sample_hemispheres`]: what every texel and pass of it shares. The random
/// numbers' stream and the light a ray brings are fixed for the whole run (a stage, or one
/// bounce), so they travel together rather than as arguments of every [`Run::take`].
struct Run<'r, F> {
    ctx: &'r BakeCtx<'r>,
    /// Keys the random numbers (one stream per stage and bounce).
    stream: u64,
    /// The light a ray brings: `f(origin, normal, direction)`, origin already off the surface.
    f: &'r F,
}

/// How a pass draws its directions. A guided run's first pass learns where the light comes
/// from, and only its later passes draw from what was learnt, so a pass never does both.
enum Directions<'b> {
    /// Cosine-weighted.
    Cosine,
    /// Cosine-weighted, each sample's light (luminance) added to its bin, and the bin's ray
    /// count raised (the first pass of a guided run).
    Learning(&'b mut ([f32; BINS], [u32; BINS])),
    /// From the texel's guide, each sample divided by the guide's density.
    Guided(&'b Guide),
}

impl<F> Run<'_, F>
where
    F: Fn(Vec3, Vec3, Vec3) -> Vec3,
{
    /// Samples `more` further directions at each point of job `ji`, drawn as `directions`
    /// says, into its sums `s`.
    fn take(&self, job: &TexelJob, ji: usize, s: &mut Sums, more: u32, mut directions: Directions) {
        let ctx = self.ctx;
        let mut rng = Rng::new(ctx.o.seed, self.stream, ji as u64);
        let points = job.points.len() as f32;
        for &(p, n, w) in &job.points {
            // Each point's scrambles: the same for every pass, so passes continue one sequence.
            let (a, b) = {
                let r = rng.next_u64();
                (r as u32, (r >> 32) as u32)
            };
            let origin = p + n * ctx.eps;
            for i in s.per_point..s.per_point + more {
                let (u1, u2) = square_point(i, a, b);
                // The cosine-weighted estimate, over the density of the square the direction
                // comes from (1 when cosine-weighted).
                let (u1, u2, density) = match &directions {
                    Directions::Guided(g) => g.warp(u1, u2),
                    _ => (u1, u2, 1.0),
                };
                let dir = cosine_direction(n, u1, u2);
                let l = s.add((self.f)(origin, n, dir) * (w * points / density));
                if let Directions::Learning((light, rays)) = &mut directions {
                    let b = bin_of(u1, u2);
                    light[b] += l as f32;
                    rays[b] += 1;
                }
            }
        }
        ctx.count_rays(more as u64 * job.points.len() as u64);
        s.per_point += more;
    }
}

/// The spread of a texel's learnt bins, over their mean, above which its later rays are
/// guided: about what light from a tenth of the bins gives (a lamp shade's opening seen from
/// the floor); light from a lit wall or the sky spreads less. (On LampTable 1.5, 2 and 3 gave
/// the same p90, 4.95-4.98%; 3 guides fewer texels, whose rays cost more in open scenes.)
const CONCENTRATED: f32 = 3.0;

/// Rows of the guide's bins: the square's first coordinate (the squared sine of the angle
/// off the normal, so each row is an equal share of cosine-weighted rays).
const GUIDE_ROWS: usize = 8;
/// Columns: the second (the azimuth).
const GUIDE_COLUMNS: usize = 8;
const BINS: usize = GUIDE_ROWS * GUIDE_COLUMNS;
/// Of a guided pass's rays, the share drawn cosine-weighted as without a guide, so that no
/// direction the first pass found dark is ever sampled less than this: a ray's weight is at
/// most 1 / DEFENSIVE times what it would have been.
const DEFENSIVE: f32 = 0.3;

/// The bin of the square's point `(u1, u2)`.
fn bin_of(u1: f32, u2: f32) -> usize {
    let row = ((u1 * GUIDE_ROWS as f32) as usize).min(GUIDE_ROWS - 1);
    let col = ((u2 * GUIDE_COLUMNS as f32) as usize).min(GUIDE_COLUMNS - 1);
    row * GUIDE_COLUMNS + col
}

/// Where a texel's light comes from, learnt from the first pass's rays: a piecewise-constant
/// density over the square cosine-weighted directions are drawn from, in proportion to the
/// light each bin brought (the texel's and its near neighbours'), mixed with the uniform one.
/// Drawing from it and dividing by it keeps every estimate unbiased.
struct Guide {
    /// Per bin, its probability.
    p: [f32; BINS],
    /// Per row, the cumulative probability of the rows up to it.
    rows: [f32; GUIDE_ROWS],
}

impl Guide {
    /// The guide for bins whose rays brought `light` (luminance, mean per ray or sum: only
    /// the proportions count); `None` where none did.
    fn new(light: &[f32; BINS]) -> Option<Guide> {
        let total: f32 = light.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return None;
        }
        let mut p = [0.0; BINS];
        for (p, l) in p.iter_mut().zip(light) {
            *p = DEFENSIVE / BINS as f32 + (1.0 - DEFENSIVE) * l.max(0.0) / total;
        }
        let mut rows = [0.0; GUIDE_ROWS];
        let mut acc = 0.0;
        for (r, row) in rows.iter_mut().enumerate() {
            acc += p[r * GUIDE_COLUMNS..(r + 1) * GUIDE_COLUMNS].iter().sum::<f32>();
            *row = acc;
        }
        Some(Guide { p, rows })
    }

    /// The point of the square `(u1, u2)` (uniform) maps to, and the guide's density there:
    /// a row by the rows' probabilities, a bin in it by theirs, each coordinate's remainder
    /// placing the point inside (so a stratified sequence stays stratified bin by bin).
    fn warp(&self, u1: f32, u2: f32) -> (f32, f32, f32) {
        let total = self.rows[GUIDE_ROWS - 1];
        let t = u1 * total;
        let row = self.rows.partition_point(|&c| c <= t).min(GUIDE_ROWS - 1);
        let below = if row == 0 { 0.0 } else { self.rows[row - 1] };
        let row_p = self.rows[row] - below;
        let fr = ((t - below) / row_p).clamp(0.0, 1.0 - f32::EPSILON);
        let bins = &self.p[row * GUIDE_COLUMNS..(row + 1) * GUIDE_COLUMNS];
        let mut t2 = u2 * row_p;
        let mut col = GUIDE_COLUMNS - 1;
        for (c, &p) in bins.iter().enumerate() {
            if t2 < p {
                col = c;
                break;
            }
            t2 -= p;
        }
        let fc = (t2 / bins[col]).clamp(0.0, 1.0 - f32::EPSILON);
        let u1 = (row as f32 + fr) / GUIDE_ROWS as f32;
        let u2 = (col as f32 + fc) / GUIDE_COLUMNS as f32;
        (u1, u2, bins[col] / total * BINS as f32)
    }
}

/// Point `i` of a point's sequence over the unit square, scrambled by (`a`, `b`): van der
/// Corput's and Sobol's second dimension XOR the scrambles, 24 bits each.
pub(crate) fn square_point(i: u32, a: u32, b: u32) -> (f32, f32) {
    let u1 = ((i.reverse_bits() ^ a) >> 8) as f32 * (1.0 / (1u32 << 24) as f32);
    let u2 = ((sobol2(i) ^ b) >> 8) as f32 * (1.0 / (1u32 << 24) as f32);
    (u1, u2)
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
    use super::{bin_of, sobol2, Guide, BINS, DEFENSIVE};

    #[test]
    fn a_guide_draws_in_proportion_to_its_bins_and_weights_each_draw_back() {
        // One bright bin, a dim one, the rest dark.
        let mut light = [0.0f32; BINS];
        light[13] = 9.0;
        light[50] = 1.0;
        let g = Guide::new(&light).unwrap();
        let n = 1u32 << 16;
        let (mut inverse, mut in_bright) = (0f64, 0u32);
        for i in 0..n {
            let u1 = (i.reverse_bits() >> 8) as f32 / (1u32 << 24) as f32;
            let u2 = (sobol2(i) >> 8) as f32 / (1u32 << 24) as f32;
            let (v1, v2, density) = g.warp(u1, u2);
            assert!((0.0..1.0).contains(&v1) && (0.0..1.0).contains(&v2), "({v1}, {v2})");
            // The density is the guide's in the bin the point landed in.
            assert!((density - g.p[bin_of(v1, v2)] * BINS as f32).abs() < 1e-4 * density);
            inverse += 1.0 / density as f64;
            in_bright += (bin_of(v1, v2) == 13) as u32;
        }
        // E[1 / p] over draws from p is the square's area: what keeps estimates unbiased.
        assert!((inverse / n as f64 - 1.0).abs() < 1e-3, "mean weight {}", inverse / n as f64);
        let want = DEFENSIVE / BINS as f32 + (1.0 - DEFENSIVE) * 0.9;
        assert!((in_bright as f32 / n as f32 - want).abs() < 1e-3, "{in_bright} of {n} in the bright bin");
        assert!(Guide::new(&[0.0; BINS]).is_none(), "no light, no guide");
    }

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
