//! kiln's exposure rules, GL-free: what a meter pixel holds, how auto exposure picks the EV
//! from a meter frame, and how an adapting viewer's EV follows it. kiln-render's metered
//! frames and `kiln view` rule by these, and so does the `kiln web` page, through
//! kiln-web-wasm: one rule, not a copy per renderer.

#![warn(missing_docs)]

/// log2 of the luminance auto exposure maps the frame's median to (18% grey).
pub const MID_GREY_LOG2: f32 = -2.473_931_2;

/// The meter floors exposed luminance at 1e-6 (log2 -19.9, inside mediump's range): pixels
/// at the floor are unlit, black in any exposure that shows the lit ones.
pub const UNLIT_EXPOSED_LOG2: f32 = -19.0;

/// The meter's range in EV, as the resolve encodes it.
pub const METER_RANGE: (f32, f32) = (-24.0, 24.0);

/// The widest frame the meter renders.
pub const METER_WIDTH: u32 = 256;

/// The exposures auto exposure may pick.
pub const EV_LIMITS: (f32, f32) = (-20.0, 20.0);

/// The brightest pixels auto exposure keeps below white: the 97th percentile is exposed to
/// at most this (the neutral curve reaches 250/255 at about 1.8).
pub const HIGHLIGHT: (f32, f32) = (0.97, 1.5);

/// The linear views (lightmap, one light) have no curve: the 97th percentile is exposed to at
/// most this, just under white.
pub const LINEAR_HIGHLIGHT: f32 = 0.95;

/// The darkest the median may be exposed to when highlights pull the exposure down
/// (sRGB 0.15): past that, highlights blow rather than the picture going black.
pub const DARKEST_MEDIAN: f32 = 0.02;

/// Eye adaptation (kiln view, kiln web's page): the time constant with which the exposure
/// follows the meter, in seconds.
pub const ADAPTATION_SECONDS: f32 = 0.5;
/// The most the adapting exposure may move per second, in EV.
pub const MAX_EV_PER_SECOND: f32 = 3.0;
/// How often an adapting viewer reads the meter, in seconds.
pub const METER_INTERVAL_SECONDS: f32 = 0.25;

/// Moves `ev` towards `target` by `dt` seconds of adaptation: exponential with
/// [`ADAPTATION_SECONDS`], and never faster than [`MAX_EV_PER_SECOND`], so camera moves cannot
/// make the picture flicker.
pub fn adapt(ev: f32, target: f32, dt: f32) -> f32 {
    let step = (target - ev) * (1.0 - (-dt / ADAPTATION_SECONDS).exp());
    let limit = MAX_EV_PER_SECOND * dt;
    ev + step.clamp(-limit, limit)
}

/// One meter pixel's log2 luminance (exposed), from its two high bytes.
pub fn decode_meter(hi: u8, lo: u8) -> f32 {
    let t = (hi as f32 * 256.0 + lo as f32) / 65535.0;
    METER_RANGE.0 + t * (METER_RANGE.1 - METER_RANGE.0)
}

/// The EV for a frame metered at `metered_ev` (RGBA meter pixels, alpha 0 where nothing was
/// drawn), or `None` when nothing lit was drawn: the median luminance of the lit pixels to
/// 18% grey (the median, not the mean, so small bright emitters and the background do not set
/// it), lowered while more than 3% of the pixels would blow to white (`picture`: the tone
/// curve's white, else the linear views'), but never so far that the median falls below sRGB
/// 0.15.
pub fn ev_from_meter(pixels: &[u8], metered_ev: f32, picture: bool) -> Option<f32> {
    // Unlit pixels say nothing about the exposure: only lit ones vote.
    let mut logs: Vec<f32> = pixels
        .chunks_exact(4)
        .filter(|p| p[3] > 0)
        .map(|p| decode_meter(p[0], p[1]))
        .filter(|&l| l > UNLIT_EXPOSED_LOG2 - metered_ev)
        .collect();
    if logs.is_empty() {
        return None;
    }
    logs.sort_unstable_by(f32::total_cmp);
    let at = |q: f32| logs[((logs.len() - 1) as f32 * q).round() as usize];
    let median = at(0.5);
    let ev_grey = MID_GREY_LOG2 - median;
    let white = if picture { HIGHLIGHT.1 } else { LINEAR_HIGHLIGHT };
    let ev_highlights = white.log2() - at(HIGHLIGHT.0);
    let ev_floor = DARKEST_MEDIAN.log2() - median;
    Some(ev_grey.min(ev_highlights).max(ev_floor).clamp(EV_LIMITS.0, EV_LIMITS.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adaptation_is_bounded_per_second_and_converges() {
        // A 10-stop jump in the meter moves at most 3 EV in a second of 60 Hz frames.
        let mut ev = 0.0;
        for _ in 0..60 {
            ev = adapt(ev, 10.0, 1.0 / 60.0);
        }
        assert!(ev > 2.5 && ev <= 3.0 + 1e-4, "{ev}");
        // A small change settles within a few time constants.
        let mut ev = 0.0;
        for _ in 0..180 {
            ev = adapt(ev, 0.5, 1.0 / 60.0);
        }
        assert!((ev - 0.5).abs() < 0.01, "{ev}");
    }

    /// A meter pixel holding exposed log2 luminance `l`.
    fn pixel(l: f32) -> [u8; 4] {
        let t = ((l - METER_RANGE.0) / (METER_RANGE.1 - METER_RANGE.0) * 65535.0).round() as u32;
        [(t >> 8) as u8, (t & 255) as u8, 0, 255]
    }

    #[test]
    fn the_median_goes_to_grey_unless_highlights_would_blow_and_the_unlit_do_not_vote() {
        // A uniform frame at exposed log2 luminance -5: its median goes to mid grey.
        let flat: Vec<u8> = (0..100).flat_map(|_| pixel(-5.0)).collect();
        let ev = ev_from_meter(&flat, 0.0, true).unwrap();
        assert!((ev - (MID_GREY_LOG2 + 5.0)).abs() < 1e-3, "{ev}");
        // Undrawn and unlit pixels change nothing.
        let mut with_unlit = flat.clone();
        with_unlit.extend((0..300).flat_map(|_| [0, 0, 0, 0]));
        with_unlit.extend((0..300).flat_map(|_| pixel(-23.0)));
        assert_eq!(ev_from_meter(&with_unlit, 0.0, true), Some(ev));
        // One pixel in ten at +5 EV over the rest: the 97th percentile caps the exposure.
        let bright: Vec<u8> = (0..100).flat_map(|i| pixel(if i % 10 == 0 { 0.0 } else { -5.0 })).collect();
        let capped = ev_from_meter(&bright, 0.0, true).unwrap();
        assert!((capped - HIGHLIGHT.1.log2()).abs() < 1e-3, "{capped}");
        // The linear views keep it just under their own white.
        let linear = ev_from_meter(&bright, 0.0, false).unwrap();
        assert!((linear - LINEAR_HIGHLIGHT.log2()).abs() < 1e-3, "{linear}");
        assert_eq!(ev_from_meter(&[0, 0, 0, 0], 0.0, true), None);
    }
}
