//! The RGBM codec of baked lightmaps and world maps (docs/FORMAT.md, `encoding.type` "RGBM").
//!
//! A texel holds linear E/pi (irradiance over pi, the value that multiplies albedo to give
//! outgoing radiance) as four bytes `(r, g, b, m)` and the file's `encoding.range`:
//! `value = (r, g, b) / 255 * (m / 255) * range`. The baker writes with [`encode`]; the
//! importer, the renderer and the tests read with [`decode`]. There is one codec so that
//! writers and readers cannot drift apart.
//!
//! # Encoding
//!
//! * Range: channels are clamped to `[0, range]`; `range` must be positive and finite.
//! * NaN and negative channels encode as 0 (so `+inf` encodes as `range`).
//! * The multiplier is searched from the smallest that holds the largest channel,
//!   `m0 = ceil(max / range * 255)` (at least 1, so that alpha is never 0: some tools zero the
//!   colour of fully transparent texels), up to `m0 + m0 / 4` ([`MULTIPLIER_SEARCH`]), and
//!   each channel rounded to the nearest step of `m / 255 * range / 255`; of those texels the
//!   one whose largest channel error is least is written (the smallest `m` of equals).
//!
//! Every candidate holds the largest channel, and `m0`'s is among them, so the decoded value is
//! within `0.5 * (m0 / 255) * range / 255` of the clamped input in every channel, as with `m0`
//! alone; for the largest channel that is a relative error of at most
//! `(0.5 / 255) * (1 + range / (255 * max))`: under 0.22% for `max >= 0.05 * range`. The
//! search lowers the typical error, not that bound: `r * m` of two bytes lands nearer the
//! value than the steps of one multiplier do (on grey light from 2% to 30% of the range, RMS
//! 0.116% of the value with `m0` alone, 0.056% with the search; `encode`'s tests measure it).
//! Why not every multiplier: neighbouring texels of the same light would then take multipliers
//! far apart, and a reader that filters the bytes before decoding (which is inexact anyway,
//! below) would be off by up to `(dm / m)² / 4` between them; within `m0 / 4` that is 1.6%.
//!
//! # The cubed form, for the GPU
//!
//! A GPU filters a texture's bytes before the shader decodes them, and `(r, g, b) * m` of
//! interpolated bytes is not the interpolation of the decoded texels: where the multiplier
//! steps from `m` to `m + 1` between neighbours, the colour bytes step the other way by a
//! factor `m / (m + 1)`, and the filtered value between them is off by about `1 / (4 m²)`
//! (more where the GPU filters with fewer bits). Dim light far below the range has a small
//! `m` (3 at 1% of it: 2%), so a smooth wall of noisy dim light shows thin contour lines
//! where its texels' multipliers differ. [`encode_cubed`] stores the multiplier as a cube,
//! `value = (r, g, b) / 255 * (m / 255)³ * range`: the same light gets `m ≈ 255 * (max /
//! range)^(1/3)` (55 at 1% of the range, 12 at 0.01%), so neighbouring multipliers differ by
//! a far smaller fraction (0.05% off at 1% of the range), and the 8-bit colour keeps its
//! relative precision over six decades instead of two. Files keep the plain form
//! (docs/FORMAT.md); kiln's renderers re-encode each page to the cubed form when they upload
//! it.

/// Encodes linear E/pi `value` (RGB) as an RGBM texel for `range` (> 0); see the module docs
/// for clamping, rounding and NaN handling.
pub fn encode(value: [f32; 3], range: f32) -> [u8; 4] {
    encode_searching(value, range, MULTIPLIER_SEARCH)
}

/// [`encode`] with the multiplier searched from `m0` to `m0 + m0 / search` (0: `m0` alone, the
/// encoder kiln wrote with until the search, which the benchmarks measure beside it).
pub fn encode_searching(value: [f32; 3], range: f32, search: u32) -> [u8; 4] {
    let c = value.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, range) });
    let max = c[0].max(c[1]).max(c[2]);
    let m0 = (max / range * 255.0).ceil().clamp(1.0, 255.0) as u32;
    let last = (m0 + m0.checked_div(search).unwrap_or(0)).min(255);
    // The largest channel's error bounds the texel's from below: most candidates are
    // refused on it alone, before their other channels are rounded.
    let top = (0..3).fold(0, |a, i| if c[i] > c[a] { i } else { a });
    let mut best = ([0u8; 4], f64::INFINITY);
    for m in m0..=last {
        let scale = scale_at(range, m);
        let error = |i: usize| (decoded(quantise(c[i], scale), m, range) as f64 - c[i] as f64).abs();
        if error(top) >= best.1 {
            continue;
        }
        let err = error(0).max(error(1)).max(error(2));
        if err < best.1 {
            best = ([quantise(c[0], scale), quantise(c[1], scale), quantise(c[2], scale), m as u8], err);
        }
    }
    best.0
}

/// The factor that takes a channel to its byte at multiplier byte `m`: `255 / (m/255 * range)`.
fn scale_at(range: f32, m: u32) -> f32 {
    255.0 * 255.0 / (m as f32 * range)
}

/// A channel (in `[0, range]`) rounded to the nearest step of `scale`.
fn quantise(v: f32, scale: f32) -> u8 {
    (v * scale).round().clamp(0.0, 255.0) as u8
}

/// One channel byte at multiplier byte `m` as [`decode`] reads it (the same f32 arithmetic,
/// so that the encoder measures the error readers see).
fn decoded(byte: u8, m: u32, range: f32) -> f32 {
    byte as f32 / 255.0 * (m as f32 / 255.0 * range)
}

/// How far [`encode`] searches the multiplier: from the smallest that holds the texel, `m0`,
/// to `m0 + m0 / MULTIPLIER_SEARCH` (see the module docs for why no farther).
pub const MULTIPLIER_SEARCH: u32 = 4;

/// Decodes an RGBM texel to linear E/pi RGB: `(r, g, b) / 255 * (a / 255) * range`. Every
/// byte pattern decodes (alpha 0 gives black).
pub fn decode(texel: [u8; 4], range: f32) -> [f32; 3] {
    let m = texel[3] as f32 / 255.0 * range;
    [texel[0] as f32 / 255.0 * m, texel[1] as f32 / 255.0 * m, texel[2] as f32 / 255.0 * m]
}

/// The cubed form's multiplier byte for a texel whose largest channel is `max` (clamped to
/// `[0, range]`): the smallest `m >= 1` with `(m / 255)³ * range >= max`.
fn cubed_multiplier(max: f32, range: f32) -> f32 {
    let m = ((max / range).cbrt() * 255.0).ceil().clamp(1.0, 255.0);
    // The cube root may round below the exact root; the multiplier must hold the channel.
    if m < 255.0 && (m / 255.0).powi(3) * range < max {
        m + 1.0
    } else {
        m
    }
}

/// Encodes linear E/pi `value` in the cubed form for `range` (> 0), for a texture the GPU
/// filters (see "The cubed form" above): clamping and NaN as [`encode`]; the multiplier is
/// the smallest whose cube holds the largest channel, each channel rounded to the nearest
/// step of `(m / 255)³ * range / 255`.
pub fn encode_cubed(value: [f32; 3], range: f32) -> [u8; 4] {
    let c = value.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, range) });
    let max = c[0].max(c[1]).max(c[2]);
    let m = cubed_multiplier(max, range);
    let scale = 255.0 / ((m / 255.0).powi(3) * range);
    let q = |v: f32| (v * scale).round().clamp(0.0, 255.0) as u8;
    [q(c[0]), q(c[1]), q(c[2]), m as u8]
}

/// Decodes a texel of the cubed form: `(r, g, b) / 255 * (a / 255)³ * range`.
pub fn decode_cubed(texel: [u8; 4], range: f32) -> [f32; 3] {
    let a = texel[3] as f32 / 255.0;
    let m = a * a * a * range;
    [texel[0] as f32 / 255.0 * m, texel[1] as f32 / 255.0 * m, texel[2] as f32 / 255.0 * m]
}

/// RGBA8 texels of the plain form at `range` re-encoded in the cubed form at `to_range`.
pub fn recode_cubed(rgba8: &[u8], range: f32, to_range: f32) -> Vec<u8> {
    rgba8.chunks_exact(4).flat_map(|px| encode_cubed(decode([px[0], px[1], px[2], px[3]], range), to_range)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound the encoding promises: half a step of m * range / 255.
    fn bound(value: [f32; 3], range: f32) -> f32 {
        let max = value.iter().fold(0.0f32, |a, &v| a.max(v.clamp(0.0, range)));
        let m = (max / range * 255.0).ceil().clamp(1.0, 255.0) / 255.0;
        0.5 * m * range / 255.0 * 1.0001 + 1e-7
    }

    #[test]
    fn round_trips_within_the_bound() {
        for range in [1.0f32, 8.0, 64.0] {
            let mut worst_rel = 0.0f32;
            for i in 0..2000 {
                let t = i as f32 / 1999.0;
                let v = [t * range, (t * 7.3).fract() * t * range, (1.0 - t) * 0.3 * t * range];
                let d = decode(encode(v, range), range);
                let b = bound(v, range);
                for c in 0..3 {
                    assert!((d[c] - v[c]).abs() <= b, "range {range} value {v:?} decoded {d:?} (bound {b})");
                }
                let max = v[0].max(v[1]).max(v[2]);
                if max > 0.05 * range {
                    let c = (0..3).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
                    worst_rel = worst_rel.max((d[c] - v[c]).abs() / v[c]);
                }
            }
            assert!(worst_rel < 0.0022, "range {range}: worst relative error {worst_rel}");
        }
    }

    /// A small deterministic generator for the tests (xorshift64*), so that they need no
    /// crate and draw the same values every run.
    fn next_unit(state: &mut u64) -> f32 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32 / (1u64 << 24) as f32
    }

    /// The least largest-channel error any texel with a multiplier in `ms` can have for `v`,
    /// by brute force: every multiplier, every byte of every channel, through [`decode`].
    fn brute_force_error(v: [f32; 3], range: f32, ms: std::ops::RangeInclusive<u32>) -> f64 {
        let c = v.map(|x| x.clamp(0.0, range) as f64);
        let mut best = f64::INFINITY;
        for m in ms {
            let mut worst = 0.0f64;
            for (i, &ci) in c.iter().enumerate() {
                let mut least = f64::INFINITY;
                for byte in 0..=255u8 {
                    let mut t = [0u8, 0, 0, m as u8];
                    t[i] = byte;
                    least = least.min((decode(t, range)[i] as f64 - ci).abs());
                }
                worst = worst.max(least);
            }
            best = best.min(worst);
        }
        best
    }

    /// The largest channel error of `v` encoded and decoded.
    fn encoded_error(v: [f32; 3], range: f32) -> f64 {
        let d = decode(encode(v, range), range);
        (0..3).map(|i| (d[i] as f64 - v[i].clamp(0.0, range) as f64).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn the_multiplier_search_finds_the_brute_force_optimum() {
        // HDR values over six decades of the range, grey and coloured, against every texel
        // whose multiplier lies in the searched window (and, for comparison, every multiplier
        // at all, which the window trades away for neighbours' multipliers that stay close).
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for k in 0..400 {
            let range = [1.0f32, 37.5, 2174.0][k % 3];
            let top = range * 10f32.powf(-6.0 * next_unit(&mut state));
            let v = if k % 2 == 0 { [top; 3] } else { [top, top * next_unit(&mut state), top * next_unit(&mut state)] };
            let m0 = (v[0] / range * 255.0).ceil().clamp(1.0, 255.0) as u32;
            let window = m0..=(m0 + m0 / MULTIPLIER_SEARCH).min(255);
            let optimum = brute_force_error(v, range, window);
            let got = encoded_error(v, range);
            assert!(got <= optimum * (1.0 + 1e-5) + 1e-12 * range as f64, "{v:?} at {range}: {got} against the optimum {optimum}");
            // The search never does worse than the smallest multiplier alone.
            let at_m0 = brute_force_error(v, range, m0..=m0);
            assert!(got <= at_m0 * (1.0 + 1e-5) + 1e-12 * range as f64, "{v:?}: {got} worse than m0's {at_m0}");
            // And the multiplier stays in the window.
            let m = encode(v, range)[3] as u32;
            assert!(m >= m0 && m <= m0 + m0 / MULTIPLIER_SEARCH, "{v:?}: multiplier {m} from {m0}");
        }
    }

    #[test]
    fn the_multiplier_search_lowers_the_typical_error_of_grey_light() {
        // Grey light from 2% to 30% of the range (a lit floor beside a brighter box top): RMS
        // relative error with the smallest multiplier alone about 0.116%, searched 0.056%.
        let range = 1.0f32;
        let (mut searched, mut alone, n) = (0.0f64, 0.0f64, 20_000);
        let mut state = 7u64;
        for _ in 0..n {
            let x = (0.02f32.ln() + (0.3f32 / 0.02).ln() * next_unit(&mut state)).exp();
            let m0 = (x / range * 255.0).ceil() as u32;
            searched += (encoded_error([x; 3], range) / x as f64).powi(2);
            alone += (brute_force_error([x; 3], range, m0..=m0) / x as f64).powi(2);
        }
        let (searched, alone) = ((searched / n as f64).sqrt(), (alone / n as f64).sqrt());
        assert!((0.0011..0.0012).contains(&alone), "smallest multiplier alone: RMS {alone}");
        assert!(searched < 0.0006, "searched: RMS {searched} (alone {alone})");
    }

    #[test]
    fn zero_and_exact_values() {
        assert_eq!(encode([0.0; 3], 8.0), [0, 0, 0, 1]);
        assert_eq!(decode([0, 0, 0, 1], 8.0), [0.0; 3]);
        assert_eq!(encode([8.0, 8.0, 8.0], 8.0), [255, 255, 255, 255]);
        assert_eq!(decode([255, 255, 255, 255], 8.0), [8.0; 3]);
        // Negative and NaN become 0.
        assert_eq!(decode(encode([-1.0, f32::NAN, 0.0], 8.0), 8.0), [0.0; 3]);
        assert_eq!(encode([f32::NAN; 3], 8.0), [0, 0, 0, 1]);
        // Alpha is never 0 (some tools zero the colour of transparent texels).
        for v in [0.0f32, 1e-9, 0.01, 1.0] {
            assert!(encode([v; 3], 4.0)[3] >= 1);
        }
    }

    #[test]
    fn clamps_values_above_the_range() {
        let v = [20.0, 4.0, 100.0];
        let d = decode(encode(v, 8.0), 8.0);
        assert_eq!((d[0], d[2]), (8.0, 8.0));
        assert!((d[1] - 4.0).abs() <= bound(v, 8.0), "{d:?}");
        assert_eq!(encode([f32::INFINITY, 0.0, 0.0], 2.0), [255, 0, 0, 255]);
    }

    #[test]
    fn is_monotonic_up_to_its_precision() {
        // Each decode is within the bound of its value, whatever multiplier the search picks
        // (it may pick a smaller one for a larger value), so a larger value never decodes
        // below a smaller one by more than twice the bound.
        let range = 8.0;
        let mut last = 0.0f32;
        for i in 0..=100_000 {
            let v = i as f32 / 100_000.0 * range;
            let d = decode(encode([v; 3], range), range)[0];
            assert!(d >= last - 2.0 * bound([v; 3], range), "value {v}: decoded {d} after {last}");
            last = d;
        }
        // Values further apart than twice the bound always decode in order.
        for i in 1..1000 {
            let a = i as f32 / 1000.0 * range;
            let b = (a + 2.0 * bound([range; 3], range)).min(range);
            let (da, db) = (decode(encode([a; 3], range), range)[0], decode(encode([b; 3], range), range)[0]);
            assert!(db > da || b == range && db == da, "{a} -> {da}, {b} -> {db}");
        }
    }

    /// Two neighbouring texels' bytes filtered halfway as a GPU does it (bytes interpolated in
    /// float, then decoded by the same formula), against the mean of their decoded values:
    /// the relative error of the largest channel.
    fn halfway_error(a: [u8; 4], b: [u8; 4], cubed: bool) -> f32 {
        let decoded = |t: [u8; 4]| if cubed { decode_cubed(t, 1.0)[0] } else { decode(t, 1.0)[0] };
        let exact = 0.5 * (decoded(a) + decoded(b));
        let (c, m) = ((a[0] as f32 + b[0] as f32) / 510.0, (a[3] as f32 + b[3] as f32) / 510.0);
        let filtered = if cubed { c * m * m * m } else { c * m };
        (filtered / exact - 1.0).abs()
    }

    #[test]
    fn the_cubed_form_round_trips_over_six_decades() {
        for range in [1.0f32, 2174.0, 65536.0] {
            let mut worst = 0.0f32;
            for i in 0..=3000 {
                // Largest channel from 1e-6 to 1 of the range, the others below it.
                let f = 10f32.powf(-6.0 * i as f32 / 3000.0);
                let v = [f * range, 0.6 * f * range, 0.25 * f * range];
                let d = decode_cubed(encode_cubed(v, range), range);
                let m = encode_cubed(v, range)[3] as f32 / 255.0;
                let step = m * m * m * range / 255.0;
                for c in 0..3 {
                    assert!((d[c] - v[c]).abs() <= 0.5 * step * 1.001 + 1e-12 * range, "range {range}, {v:?} -> {d:?}");
                }
                worst = worst.max((d[0] - v[0]).abs() / v[0]);
            }
            // (0.5 / 255) * (1 + 1 / (255 * f^(1/3)))³ at f = 1e-6: 0.53%.
            assert!(worst < 0.0054, "range {range}: worst relative error {worst}");
        }
        assert_eq!(encode_cubed([0.0; 3], 8.0), [0, 0, 0, 1]);
        assert_eq!(encode_cubed([8.0; 3], 8.0), [255, 255, 255, 255]);
        assert_eq!(encode_cubed([f32::NAN, -1.0, 1e9], 8.0), [0, 0, 255, 255]);
    }

    #[test]
    fn recoding_keeps_the_value_within_both_encodings_steps() {
        let (range, to) = (300.0f32, 1024.0f32);
        for i in 0..500 {
            let v = [i as f32 * 0.6, i as f32 * 0.1, 3.0];
            let plain = encode(v, range);
            let once = decode(plain, range);
            let px = recode_cubed(&plain, range, to);
            let twice = decode_cubed([px[0], px[1], px[2], px[3]], to);
            let m = px[3] as f32 / 255.0;
            for c in 0..3 {
                assert!((twice[c] - once[c]).abs() <= 0.5 * m * m * m * to / 255.0 * 1.001 + 1e-6, "{v:?}: {once:?} -> {twice:?}");
            }
        }
    }

    /// The reason for the cubed form: over dim light (0.3% to 3% of the range, where a
    /// shadowed wall sits beside sunlight), texels whose multipliers differ filter to values
    /// far off their mean in the plain form and close to it in the cubed one.
    #[test]
    fn the_cubed_form_filters_close_to_the_decoded_mean() {
        let (mut plain, mut cubed) = (0.0f32, 0.0f32);
        for i in 0..2000 {
            let f = 0.003 * 10f32.powf(i as f32 / 2000.0);
            let (v, w) = ([f, 0.8 * f, 0.7 * f], [1.03 * f, 0.8 * f, 0.7 * f]);
            plain = plain.max(halfway_error(encode(v, 1.0), encode(w, 1.0), false));
            cubed = cubed.max(halfway_error(encode_cubed(v, 1.0), encode_cubed(w, 1.0), true));
        }
        assert!(plain > 0.02, "plain form: {plain}");
        assert!(cubed < 0.001, "cubed form: {cubed}");
    }
}
