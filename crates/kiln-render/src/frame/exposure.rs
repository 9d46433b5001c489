//! Automatic exposure and linear output, both read back through 8-bit targets so they work
//! on every GLES2 GPU: the resolve writes a 16-bit log-luminance meter or RGBE colour
//! (`passes/fullscreen/resolve.frag`) and the CPU decodes it.

use glam::Vec3;
use kiln_scene::{LightKind, Scene};

// The rules (meter encoding, the EV choice, eye adaptation) are kiln-exposure's, GL-free, so
// that the web page's WebAssembly rules by the same code.
pub use kiln_exposure::{
    adapt, decode_meter, ev_from_meter, ADAPTATION_SECONDS, DARKEST_MEDIAN, EV_LIMITS, HIGHLIGHT, LINEAR_HIGHLIGHT, MAX_EV_PER_SECOND,
    METER_INTERVAL_SECONDS, METER_RANGE, METER_WIDTH, MID_GREY_LOG2, UNLIT_EXPOSED_LOG2,
};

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
