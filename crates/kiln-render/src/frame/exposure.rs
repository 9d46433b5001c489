//! Automatic exposure and linear output, both read back through 8-bit targets so they work
//! on every GLES2 GPU: the resolve writes a 16-bit log-luminance meter or RGBE colour
//! (`passes/fullscreen/resolve.frag`) and the CPU decodes it.

use super::Renderer;
use crate::gpu_scene::GpuScene;
use crate::settings::{FrameOutput, FrameSettings};
use crate::RenderError;
use glam::Vec3;
use kiln_gl::ColorFormat;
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

impl Renderer {
    /// The exposure (EV: light is multiplied by 2^EV) for the frame, or `None` when nothing is
    /// drawn: the median luminance of the drawn pixels to 18% grey (the median, not the mean,
    /// so small bright emitters and the background do not set it), lowered while more than
    /// 3% of the pixels would blow to white, but never so far that the median falls below
    /// sRGB 0.15. Metering starts from a guess made from the scene's lights and repeats while
    /// the estimate moves, since an RGBA8 accumulation target clips what it meters.
    pub fn auto_exposure(&mut self, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings) -> Result<Option<f32>, RenderError> {
        let mut f = frame.clone();
        f.output = FrameOutput::Meter;
        f.exposure_ev = exposure_guess(scene);
        // The meter needs a histogram, not every pixel: a frame of at most METER_WIDTH pixels
        // across, same aspect, keeps metering cheap enough to run while a viewer moves.
        if f.width > METER_WIDTH {
            f.height = ((f.height as u64 * METER_WIDTH as u64) / f.width as u64).max(1) as u32;
            f.width = METER_WIDTH;
        }
        for _ in 0..6 {
            let pixels = self.render(scene, gpu, &f)?;
            // Unlit pixels say nothing about the exposure: only lit ones vote.
            let mut logs: Vec<f32> = pixels
                .chunks_exact(4)
                .filter(|p| p[3] > 0)
                .map(|p| decode_meter(p[0], p[1]))
                .filter(|&l| l > UNLIT_EXPOSED_LOG2 - f.exposure_ev)
                .collect();
            if logs.is_empty() {
                return Ok(None);
            }
            logs.sort_unstable_by(f32::total_cmp);
            let at = |q: f32| logs[((logs.len() - 1) as f32 * q).round() as usize];
            let median = at(0.5);
            let ev_grey = MID_GREY_LOG2 - median;
            let white = if frame.view.shows_picture() { HIGHLIGHT.1 } else { LINEAR_HIGHLIGHT };
            let ev_highlights = white.log2() - at(HIGHLIGHT.0);
            let ev_floor = DARKEST_MEDIAN.log2() - median;
            let ev = ev_grey.min(ev_highlights).max(ev_floor).clamp(EV_LIMITS.0, EV_LIMITS.1);
            let settled = (ev - f.exposure_ev).abs() < if self.accumulation_format() == ColorFormat::Rgba16F { 4.0 } else { 0.5 };
            f.exposure_ev = ev;
            if settled {
                break;
            }
        }
        Ok(Some(f.exposure_ev))
    }

    /// Renders the frame's linear colour before exposure and tone mapping (for `.pfm`
    /// output and tests). 8-bit mantissas: each pixel is within 0.4% of its largest channel.
    /// On a GPU without half-float targets the accumulation is 8-bit: light more than 8 times
    /// the metered mid grey clips there.
    pub fn render_linear(&mut self, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings) -> Result<LinearImage, RenderError> {
        let mut f = frame.clone();
        // The light is exposed on the way through the accumulation target (half float, or
        // RGBA8 on the GLES2 minimum): expose it so it fits there, whatever the caller's EV.
        let metered = self.auto_exposure(scene, gpu, frame)?.unwrap_or_else(|| exposure_guess(scene));
        let headroom = if self.accumulation_format() == ColorFormat::Rgba16F { 0.0 } else { 3.0 };
        f.exposure_ev = metered - headroom;
        f.output = FrameOutput::Linear;
        let rgbe = self.render(scene, gpu, &f)?;
        let pixels = rgbe.chunks_exact(4).map(|p| decode_rgbe([p[0], p[1], p[2], p[3]])).collect();
        Ok(LinearImage { width: frame.width, height: frame.height, pixels })
    }
}

/// One meter pixel's log2 luminance.
fn decode_meter(hi: u8, lo: u8) -> f32 {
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
fn exposure_guess(scene: &Scene) -> f32 {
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
