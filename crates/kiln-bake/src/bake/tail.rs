//! Stage 6b, the bounce tail: the bounces after the last one gathered. In a closed room of pale walls the
//! light keeps bouncing: with albedo 0.8, two bounces leave out about a quarter of the
//! light a path tracer finds (measured on Blender's SunRoom against Cycles). Each further
//! bounce holds, in total, about the same fraction `r` of the one before; that fraction is
//! measured per channel from the bounces gathered (the last one's total over the earlier
//! ones', as a geometric series), and the rest of the series, `r / (1 - r)` times the last
//! bounce, is added where the last bounce lies. The last bounce is already smooth, as the
//! ones after it are, so this costs no rays and adds no noise of its own.

use super::ctx::{BakeCtx, Lighting, Pages, TexelJob};
use glam::Vec3;

/// The largest fraction of a bounce's light the next may keep (a nearly closed white box).
const MAX_RATIO: f32 = 0.95;

/// Per channel, the light of the baked layer over the texels `jobs` light (f64 sums).
pub(super) fn total(ctx: &BakeCtx, jobs: &[TexelJob], pages: &Pages) -> [f64; 3] {
    let mut sum = [0f64; 3];
    for j in jobs {
        let v = pages[j.page][ctx.texel_index(j.page, j.x, j.y)];
        for c in 0..3 {
            sum[c] += v[c] as f64;
        }
    }
    sum
}

/// Adds the remaining bounces' light to `lighting.baked`, given the baked layer's total
/// before the bounces (`before`). Needs two bounces or more (one gives no ratio). Returns the
/// tail's share of the baked layer's light after it (all channels summed), if it added one.
pub(super) fn add_remaining_bounces(ctx: &BakeCtx, jobs: &[TexelJob], lighting: &mut Lighting, before: [f64; 3]) -> Option<f64> {
    let n = ctx.o.bounces;
    if n < 2 || !ctx.o.bounce_tail {
        return None;
    }
    let after = total(ctx, jobs, &lighting.baked);
    let last = total(ctx, jobs, &lighting.bounce_source);
    let mut factor = Vec3::ZERO;
    for c in 0..3 {
        let earlier = after[c] - before[c] - last[c];
        factor[c] = match series_ratio(last[c], earlier, n) {
            Some(r) => r / (1.0 - r),
            None => 0.0,
        };
    }
    if factor == Vec3::ZERO {
        return None;
    }
    for j in jobs {
        let i = ctx.texel_index(j.page, j.x, j.y);
        lighting.baked[j.page][i] += lighting.bounce_source[j.page][i] * factor;
    }
    let tail: f64 = (0..3).map(|c| last[c] * factor[c] as f64).sum();
    let whole: f64 = total(ctx, jobs, &lighting.baked).iter().sum();
    (whole > 0.0).then(|| tail / whole)
}

/// The ratio `r` of a geometric series `a, a r, ..., a r^(n-1)` whose last term is `last` and
/// whose other terms sum to `earlier`, clamped to [`MAX_RATIO`]; `None` without light.
fn series_ratio(last: f64, earlier: f64, n: u32) -> Option<f32> {
    if !(last > 0.0 && earlier > 0.0) {
        return None;
    }
    // last / earlier = r^(n-1) / (1 + r + ... + r^(n-2)) rises with r: bisect.
    let q = |r: f64| r.powi(n as i32 - 1) / (0..n - 1).map(|k| r.powi(k as i32)).sum::<f64>();
    let target = last / earlier;
    let (mut lo, mut hi) = (0f64, MAX_RATIO as f64);
    if q(hi) <= target {
        return Some(MAX_RATIO);
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if q(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some((0.5 * (lo + hi)) as f32)
}

#[cfg(test)]
mod tests {
    use super::series_ratio;

    #[test]
    fn finds_the_ratio_of_a_geometric_series() {
        for n in [2u32, 3, 5] {
            for r in [0.1f64, 0.5, 0.8] {
                let last = r.powi(n as i32 - 1);
                let earlier: f64 = (0..n - 1).map(|k| r.powi(k as i32)).sum();
                let got = series_ratio(last, earlier, n).unwrap() as f64;
                assert!((got - r).abs() < 1e-6, "n {n}, r {r}: got {got}");
            }
        }
        assert_eq!(series_ratio(0.0, 1.0, 2), None);
        assert_eq!(series_ratio(2.0, 1.0, 2), Some(super::MAX_RATIO));
    }
}
