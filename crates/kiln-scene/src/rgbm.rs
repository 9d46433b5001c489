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
//! * The multiplier is the smallest that holds the largest channel,
//!   `m = ceil(max / range * 255)`, at least 1 so that alpha is never 0 (some tools zero the
//!   colour of fully transparent texels).
//! * Each channel is rounded to the nearest step of `m / 255 * range / 255`.
//!
//! The decoded value is therefore within `0.5 * (m / 255) * range / 255` of the clamped input
//! in every channel; for the largest channel that is a relative error of at most
//! `(0.5 / 255) * (1 + range / (255 * max))`: under 0.22% for `max >= 0.05 * range`.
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
    let c = value.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, range) });
    let max = c[0].max(c[1]).max(c[2]);
    let m = (max / range * 255.0).ceil().clamp(1.0, 255.0);
    // v / (m/255 * range) * 255
    let scale = 255.0 * 255.0 / (m * range);
    let q = |v: f32| (v * scale).round().clamp(0.0, 255.0) as u8;
    [q(c[0]), q(c[1]), q(c[2]), m as u8]
}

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
        // Within one multiplier the decode never decreases; where the multiplier steps up, the
        // coarser grid can put the decode below the last one by at most the encoding's bound.
        let range = 8.0;
        let (mut last, mut last_texel) = (0.0f32, encode([0.0; 3], range));
        for i in 0..=100_000 {
            let v = i as f32 / 100_000.0 * range;
            let texel = encode([v; 3], range);
            let d = decode(texel, range)[0];
            if texel[3] == last_texel[3] {
                assert!(d >= last, "value {v}: decoded {d} after {last} at the same multiplier");
            } else {
                assert!(texel[3] > last_texel[3]);
                assert!(d >= last - bound([v; 3], range), "value {v}: decoded {d} after {last}");
            }
            (last, last_texel) = (d, texel);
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
