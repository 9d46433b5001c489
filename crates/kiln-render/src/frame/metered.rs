//! The renderer's metered frames: automatic exposure (a meter frame read back and ruled on
//! by [`super::exposure`]) and linear output decoded from RGBE.

use super::exposure::{decode_rgbe, ev_from_meter, exposure_guess, LinearImage, METER_WIDTH};
use super::Renderer;
use crate::gpu_scene::GpuScene;
use crate::settings::{FrameOutput, FrameSettings};
use crate::RenderError;
use kiln_gl::ColorFormat;
use kiln_scene::Scene;

impl Renderer {
    /// The exposure (EV: light is multiplied by 2^EV) for the frame, or `None` when nothing is
    /// drawn, by [`ev_from_meter`]'s rule. Metering starts from a guess made from the scene's lights and repeats while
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
            let Some(ev) = ev_from_meter(&pixels, f.exposure_ev, frame.view.shows_picture()) else { return Ok(None) };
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
