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
}
