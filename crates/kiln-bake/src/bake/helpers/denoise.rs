//! The denoiser of the soft light (each bounce's gathered light and the sky's direct light):
//! an edge-aware à-trous wavelet filter (as SVGF filters a path tracer's frames) over the
//! lightmap, guided by each texel's world position, normal and own variance. Direct light of
//! punctual lights and emitters never goes through it, so their shadows stay sharp.
//!
//! Each of [`BakeOptions::indirect_filter`] levels averages a texel with its eight neighbours
//! `2^level` texels away (a 3x3 B-spline kernel with holes), so two levels (the default) reach
//! 3 texels each way, five 31 across, at the cost of 8 taps each. A neighbour takes part only where it is the same
//! surface seen from the texel:
//!
//! - on the page, a texel of some chart (never padding);
//! - in the world, no farther than its distance on the page allows (twice that, in texels of
//!   the local density): charts that are neighbours on the page but not on the surface never
//!   mix;
//! - visible: nothing lies on the segment between the two texels lifted half a texel off
//!   their surfaces, so light never crosses a wall, however thin, nor reaches under it;
//!
//! and its weight falls with the angle between the normals, the distance off the texel's
//! tangent plane (steps, creases), and the difference of luminance in units of its standard
//! error (from the texels' sample variances, pooled over their neighbours, propagated from
//! level to level): differences that noise cannot explain (the darkening into a corner, a
//! penumbra of skylight, the light a sunlit patch throws on the wall beside it) survive, those
//! it can are smoothed. The weights are symmetric and what a texel refuses of a neighbour it
//! keeps, so light is only moved between texels, never lost: a normalised bilateral filter
//! darkens where the noise is skewed (a few rays that found a bright patch; 2.7% of the
//! window room's light at draft quality), this one keeps the total. The hard tests are cast once, before the bounces, as one bit per
//! texel, level and neighbour.
//!
//! [`BakeOptions::indirect_filter`]: crate::BakeOptions::indirect_filter

use crate::bake::ctx::{BakeCtx, TexelJob};
use crate::light::luminance;
use glam::Vec3;
use rayon::prelude::*;

/// The eight neighbours of a level, in bit order.
const TAPS: [(i32, i32); 8] = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)];

/// Scale of the luminance difference, in standard errors of the difference (SVGF's sigma_l;
/// measured on the window room of `tests/denoise.rs`: 1 to 4 over 2 to 5 levels, 2 over 2
/// levels the least error per texel, the block error hardly above no filter at all).
const SIGMA_LUMINANCE: f32 = 2.0;
/// Exponent of the normals' cosine.
const NORMAL_POWER: i32 = 64;

/// What the filter needs of the texels, fixed for the whole bake.
pub(crate) struct Guides {
    /// Per page, the job at each texel (`u32::MAX`: none).
    at: Vec<Vec<u32>>,
    sizes: Vec<(u32, u32)>,
    /// Per job: its page and texel.
    cell: Vec<(usize, u32, u32)>,
    /// Per job: a surface point of the texel (the one nearest its centre, out of geometry).
    pos: Vec<Vec3>,
    /// Per job: its mean normal.
    normal: Vec<Vec3>,
    /// Per job: the world size of a texel there.
    texel: Vec<f32>,
    /// Per level, per job: bit `t` when neighbour `TAPS[t]` passes the hard tests.
    open: Vec<Vec<u8>>,
}

impl Guides {
    /// The guides for `levels` levels: positions, normals, local texel sizes and, with rays,
    /// which neighbours each texel sees.
    pub fn new(ctx: &BakeCtx, jobs: &[TexelJob], levels: u32) -> Self {
        let sizes = ctx.page_sizes.clone();
        let mut at: Vec<Vec<u32>> = sizes.iter().map(|&(w, h)| vec![u32::MAX; (w * h) as usize]).collect();
        for (i, j) in jobs.iter().enumerate() {
            at[j.page][(j.y * sizes[j.page].0 + j.x) as usize] = i as u32;
        }
        let (pos, normal): (Vec<Vec3>, Vec<Vec3>) = jobs.par_iter().map(representative).unzip();
        let fallback = 1.0 / ctx.texels_per_unit;
        let cell = jobs.iter().map(|j| (j.page, j.x, j.y)).collect();
        let mut g = Guides { at, sizes, cell, pos, normal, texel: Vec::new(), open: Vec::new() };
        // The local texel size: the mean distance to the four neighbours on the same surface
        // (within four times the nearest, so a chart border does not count).
        g.texel = (0..jobs.len())
            .into_par_iter()
            .map(|i| {
                let d: Vec<f32> = [(-1, 0), (1, 0), (0, -1), (0, 1)]
                    .iter()
                    .filter_map(|&(dx, dy)| g.neighbour(i, dx, dy))
                    .filter(|&k| g.normal[k].dot(g.normal[i]) > 0.9)
                    .map(|k| (g.pos[k] - g.pos[i]).length())
                    .filter(|&d| d > 0.0)
                    .collect();
                let nearest = d.iter().copied().fold(f32::INFINITY, f32::min);
                let near: Vec<f32> = d.into_iter().filter(|&x| x <= 4.0 * nearest).collect();
                if near.is_empty() {
                    fallback
                } else {
                    near.iter().sum::<f32>() / near.len() as f32
                }
            })
            .collect();
        g.open = (0..levels)
            .map(|level| {
                let step = 1i32 << level;
                (0..jobs.len())
                    .into_par_iter()
                    .map(|i| {
                        let mut bits = 0u8;
                        let mut rays = 0;
                        for (t, &(dx, dy)) in TAPS.iter().enumerate() {
                            if let Some(k) = g.neighbour(i, dx * step, dy * step) {
                                if g.same_surface(ctx, i, k, step, &mut rays) {
                                    bits |= 1 << t;
                                }
                            }
                        }
                        ctx.count_rays(rays);
                        bits
                    })
                    .collect()
            })
            .collect();
        g
    }

    /// Per job, the world size of a texel's side there.
    pub fn texel_sizes(&self) -> &[f32] {
        &self.texel
    }

    /// The job at `(dx, dy)` from job `i` on its page.
    fn neighbour(&self, i: usize, dx: i32, dy: i32) -> Option<usize> {
        let (page, jx, jy) = self.cell[i];
        let (w, h) = self.sizes[page];
        let (x, y) = (jx as i32 + dx, jy as i32 + dy);
        if x < 0 || y < 0 || x >= w as i32 || y >= h as i32 {
            return None;
        }
        let k = self.at[page][(y as u32 * w + x as u32) as usize];
        (k != u32::MAX).then_some(k as usize)
    }

    /// The hard tests between job `i` and its neighbour `k`, `step` texels away on the page.
    fn same_surface(&self, ctx: &BakeCtx, i: usize, k: usize, step: i32, rays: &mut u64) -> bool {
        let (p, q) = (self.pos[i], self.pos[k]);
        let (n, m) = (self.normal[i], self.normal[k]);
        if n.dot(m) <= 0.5 {
            return false;
        }
        let texel = self.texel[i].max(self.texel[k]);
        let d = (q - p).length();
        if d > 2.0 * (step as f32 + 0.5) * texel {
            return false;
        }
        // Lifted half a texel: a curved surface's chord stays above it for a few texels.
        let (a, b) = (p + n * (0.5 * texel), q + m * (0.5 * texel));
        let ab = b - a;
        let len = ab.length();
        if len <= 0.0 {
            return true;
        }
        *rays += 1;
        !ctx.occluded(a, ab / len, len)
    }

    /// Each job's `values` averaged with those of its neighbours on the same surface (the open
    /// taps of the first two levels, up to 16): a steadier estimate of a quantity that varies
    /// slowly, such as the variance of each ray's light.
    pub fn pool(&self, values: &[f32]) -> Vec<f32> {
        (0..values.len())
            .into_par_iter()
            .map(|i| {
                let (mut s, mut n) = (values[i], 1.0f32);
                for k in self.pooled_neighbours(i) {
                    s += values[k];
                    n += 1.0;
                }
                s / n
            })
            .collect()
    }

    /// Job `i`'s neighbours that [`Guides::pool`] averages over, in tap order.
    fn pooled_neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        self.open.iter().take(2).enumerate().flat_map(move |(level, open)| {
            let step = 1i32 << level;
            TAPS.iter()
                .enumerate()
                .filter(move |&(t, _)| open[i] & (1 << t) != 0)
                .map(move |(_, &(dx, dy))| self.at_offset(i, dx * step, dy * step))
        })
    }

    /// Job `i`'s neighbours among those [`Guides::pool`] averages over whose normals are
    /// within about 8 degrees of its own (so that directions about either normal are measured
    /// from nearly the same frame), in tap order.
    pub fn near_neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        self.pooled_neighbours(i).filter(move |&k| self.normal[k].dot(self.normal[i]) > 0.99)
    }

    /// Filters `values` (one per job) whose luminance has variance `var` (of each estimate),
    /// over `levels` levels (no more than the guides were made for).
    pub fn denoise(&self, values: &[Vec3], var: &[f32], levels: u32) -> Vec<Vec3> {
        let mut v = values.to_vec();
        let mut var: Vec<f32> = var.iter().map(|&x| if x.is_finite() { x } else { 1e30 }).collect();
        let h = [0.25f32, 0.5, 0.25];
        let weight_of = |dx: i32, dy: i32| h[(dx + 1) as usize] * h[(dy + 1) as usize];
        for level in 0..levels.min(self.open.len() as u32) {
            let open = &self.open[level as usize];
            let step = 1i32 << level;
            // The variance the luminance weight reads: blurred over this level's neighbours,
            // as one texel's estimate of it is itself noisy.
            let smooth_var: Vec<f32> = (0..v.len())
                .into_par_iter()
                .map(|i| {
                    let (mut s, mut w) = (var[i] * 0.25, 0.25);
                    for (t, &(dx, dy)) in TAPS.iter().enumerate() {
                        if open[i] & (1 << t) != 0 {
                            let k = self.at_offset(i, dx * step, dy * step);
                            let wk = weight_of(dx, dy);
                            s += var[k] * wk;
                            w += wk;
                        }
                    }
                    s / w
                })
                .collect();
            // Each texel exchanges light with its neighbours, v_i += sum_k a_ik (v_k - v_i),
            // with weights symmetric in i and k (a tap counts only where it is open both
            // ways): what one texel gives the other receives, so the total is kept exactly,
            // however skewed the noise. The weight a neighbour's light is refused stays
            // with the texel itself (a normalised bilateral filter would hand it to the other
            // neighbours, which darkens: most texels of skewed noise lie below the mean and
            // refuse the few bright ones). With every weight 1 this is the B-spline
            // filter itself.
            let (next_v, next_var): (Vec<Vec3>, Vec<f32>) = (0..v.len())
                .into_par_iter()
                .map(|i| {
                    let (p, n) = (self.pos[i], self.normal[i]);
                    let li = luminance(v[i]);
                    let (mut sum, mut wsum, mut vsum) = (Vec3::ZERO, 0.0f32, 0.0f32);
                    for (t, &(dx, dy)) in TAPS.iter().enumerate() {
                        if open[i] & (1 << t) == 0 {
                            continue;
                        }
                        let k = self.at_offset(i, dx * step, dy * step);
                        // TAPS[7 - t] is the way back from k to i.
                        if open[k] & (1 << (7 - t)) == 0 {
                            continue;
                        }
                        let lk = luminance(v[k]);
                        // The difference in units of its own standard error (that of two
                        // independent estimates), with a floor of 0.1% of their light.
                        let sd = (smooth_var[i] + smooth_var[k]).sqrt() + 1e-3 * (li + lk) + 1e-20;
                        let wl = (-(li - lk).abs() / (SIGMA_LUMINANCE * sd)).exp();
                        let m = self.normal[k];
                        let wn = m.dot(n).max(0.0).powi(NORMAL_POWER);
                        let d = self.pos[k] - p;
                        let off_plane = 0.5 * (n.dot(d).abs() + m.dot(d).abs());
                        let wp = (-off_plane / (0.25 * (self.texel[i] + self.texel[k]))).exp();
                        let w = weight_of(dx, dy) * wl * wn * wp;
                        if w > 0.0 {
                            sum += v[k] * w;
                            wsum += w;
                            vsum += var[k] * w * w;
                        }
                    }
                    let keep = 1.0 - wsum;
                    (v[i] * keep + sum, var[i] * keep * keep + vsum)
                })
                .unzip();
            v = next_v;
            var = next_var;
        }
        v
    }

    /// The job at `(dx, dy)` from job `i`, known to exist (an open tap).
    fn at_offset(&self, i: usize, dx: i32, dy: i32) -> usize {
        let (page, x, y) = self.cell[i];
        let w = self.sizes[page].0;
        self.at[page][((y as i32 + dy) as u32 * w + (x as i32 + dx) as u32) as usize] as usize
    }
}

/// A texel's guide point: of its surface points the one nearest their weighted centre (the
/// centre itself may lie inside a wall the texel straddles), and its mean normal.
fn representative(j: &TexelJob) -> (Vec3, Vec3) {
    let (mut c, mut n) = (Vec3::ZERO, Vec3::ZERO);
    for &(q, m, w) in &j.points {
        c += q * w;
        n += m * w;
    }
    let p = j.points.iter().map(|pt| pt.0).min_by(|a, b| (*a - c).length_squared().total_cmp(&(*b - c).length_squared())).unwrap_or(c);
    (p, n.normalize_or_zero())
}
