//! Automatic exposure and linear output, both read back through 8-bit targets so they work
//! on every GLES2 GPU: the resolve writes a 16-bit log-luminance meter or RGBE colour
//! (`passes/fullscreen/resolve.frag`) and the CPU decodes it.

use glam::Vec3;
use kiln_scene::{LightKind, Scene};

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

/// Above this light level (see [`light_level`]) a scene's lights look photometric: candela
/// and lux as Blender and other DCC tools export them, hundreds of times unit examples.
pub const PHOTOMETRIC_LEVEL: f32 = 100.0;

/// A linear image: RGB radiance before exposure and tone mapping, and coverage; row 0 at
/// the top.
pub struct LinearImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Per pixel linear RGB and coverage (0 where nothing was drawn).
    pub pixels: Vec<[f32; 4]>,
}

/// Eye adaptation (kiln view, kiln web's page): the time constant with which the exposure
/// follows the meter, in seconds.
pub const ADAPTATION_SECONDS: f32 = 0.5;
/// The most the adapting exposure may move per second, in EV.
pub const MAX_EV_PER_SECOND: f32 = 3.0;
/// How often an adapting viewer reads the meter, in seconds.
pub const METER_INTERVAL_SECONDS: f32 = 0.25;

/// Moves `ev` towards `target` by `dt` seconds of adaptation: exponential with
/// [`ADAPTATION_SECONDS`], and never faster than [`MAX_EV_PER_SECOND`], so camera moves cannot
/// make the picture flicker. kiln web's page evaluates the same rule from these constants.
pub fn adapt(ev: f32, target: f32, dt: f32) -> f32 {
    let step = (target - ev) * (1.0 - (-dt / ADAPTATION_SECONDS).exp());
    let limit = MAX_EV_PER_SECOND * dt;
    ev + step.clamp(-limit, limit)
}

/// One meter pixel's log2 luminance.
pub(super) fn decode_meter(hi: u8, lo: u8) -> f32 {
    let t = (hi as f32 * 256.0 + lo as f32) / 65535.0;
    METER_RANGE.0 + t * (METER_RANGE.1 - METER_RANGE.0)
}

/// One RGBE pixel as linear RGB and coverage.
pub fn decode_rgbe(p: [u8; 4]) -> [f32; 4] {
    if p[3] == 0 {
        return [0.0; 4];
    }
    let scale = 2f32.powi(p[3] as i32 - 128) / 255.0;
    [p[0] as f32 * scale, p[1] as f32 * scale, p[2] as f32 * scale, 1.0]
}

/// Where metering starts: the exposure that brings a mid-albedo surface under the scene's
/// light level to grey (the headlight's level without lights).
pub(super) fn exposure_guess(scene: &Scene) -> f32 {
    let e = light_level(scene);
    // Lambertian radiance of a mid-albedo surface: E / pi * 0.5; the headlight gives ~0.3.
    let l = if e > 0.0 { e / std::f32::consts::PI * 0.5 } else { 0.3 };
    (MID_GREY_LOG2 - l.max(1e-6).log2()).clamp(EV_LIMITS.0, EV_LIMITS.1)
}

/// The constant ambient (E/pi) of unbaked frames: 0.03, or for photometric scenes 3% of the
/// light level over pi, so that shadowed surfaces keep the same share of the light whatever
/// units the file uses.
pub fn default_ambient(scene: &Scene) -> Vec3 {
    let level = light_level(scene);
    Vec3::splat(if level > PHOTOMETRIC_LEVEL { 0.03 * level / std::f32::consts::PI } else { 0.03 })
}

/// The scene's light level: the largest of a directional light's irradiance, a point or
/// spot light's irradiance at a quarter of the scene's size, and an emitter's exitance.
pub fn light_level(scene: &Scene) -> f32 {
    let b = scene.bounds();
    let d = if b.is_empty() { 1.0 } else { (b.radius() * 0.5).max(0.1) };
    let lights = scene.lights.iter().map(|l| {
        let i = l.intensity * l.color.max_element();
        match l.kind {
            LightKind::Directional => i,
            _ => i / (d * d),
        }
    });
    let emitters = scene.materials.iter().map(|m| m.emissive.max_element() * std::f32::consts::PI);
    lights.chain(emitters).filter(|v| v.is_finite()).fold(0.0f32, f32::max)
}

/// Luminance of linear Rec. 709 / sRGB primaries.
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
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
}
