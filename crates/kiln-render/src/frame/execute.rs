//! Walks a frame's steps: binds targets, resolves each step's scissor and hands it to the
//! pass that draws it. All decisions were made by the plan; this only issues GL.

use super::plan::{Clip, Step, Target};
use super::{FrameStats, Renderer, Targets};
use crate::context::FrameCtx;
use crate::passes::fullscreen::{ResolveParams, SkyView};
use crate::passes::shadow_volume::{ShadowVolumePass, VolumeTarget};
use crate::passes::surface::SurfaceJob;
use crate::settings::{Casters, View};
use crate::RenderError;
use kiln_gl::{Rect, RenderState, RenderTarget};

impl Renderer {
    /// Runs one step.
    pub(super) fn run(&mut self, ctx: &FrameCtx, step: &Step) -> Result<(), RenderError> {
        let passes = self.passes.as_ref().expect("prepare built the passes");
        match step {
            Step::Begin { target, clear } => {
                self.targets.get(*target).bind();
                // Clears obey masks and the scissor: state them (all on, no scissor) first.
                self.state.clear(&RenderState::OPAQUE, Some(*clear), true, true);
            }
            Step::Surfaces { draws, shading, mode, clip } => {
                let scissor = clip_rect(ctx, *clip, &mut self.stats);
                let job = SurfaceJob { shading, mode: *mode, scissor };
                self.surface.draw(&self.gl, &mut self.state, ctx, job, &ctx.draws(*draws), &mut self.warnings)?;
            }
            Step::Volumes { light, casters, clear_stencil } => {
                let t = VolumeTarget { gl: &self.gl, caps: &self.caps, state: &mut self.state, stats: &mut self.stats };
                volumes(t, &passes.volumes, ctx, *light, *casters, *clear_stencil)?;
            }
            Step::ClearStencil => self.state.clear(&RenderState::OPAQUE, None, false, true),
            Step::ShowVolumes { light } => {
                let t = VolumeTarget { gl: &self.gl, caps: &self.caps, state: &mut self.state, stats: &mut self.stats };
                passes.volumes.show(t, ctx, *light)?;
            }
            Step::StencilCounts => passes.fullscreen.stencil_counts(&self.gl, &mut self.state),
            Step::Resolve => {
                self.targets.get(Target::Output).bind();
                let accumulation = &self.targets.get(Target::Accumulation).color;
                let s = ctx.settings;
                let params = ResolveParams {
                    size: [s.width as f32, s.height as f32],
                    exposure_ev: s.exposure_ev,
                    tone_map: ctx.constants.tone_map,
                    output: s.output,
                    background: s.background,
                    sky: s
                        .sky
                        .filter(|_| s.view == View::Final)
                        .map(|sky| SkyView::new(&sky, &s.camera, s.width as f32 / s.height.max(1) as f32, s.exposure_ev)),
                };
                passes.fullscreen.resolve(&self.gl, &mut self.state, accumulation, &params);
            }
        }
        Ok(())
    }
}

impl Targets {
    fn get(&self, target: Target) -> &RenderTarget {
        let t = match target {
            Target::Output => &self.output,
            Target::Accumulation => &self.accumulation,
        };
        t.as_ref().expect("prepare made the frame's targets")
    }
}

/// The rectangle a clip stands for, counted into the stats.
fn clip_rect(ctx: &FrameCtx, clip: Clip, stats: &mut FrameStats) -> Option<Rect> {
    let rect = match clip {
        Clip::None => None,
        Clip::Light(light) => ctx.lights[light].scissor,
        Clip::Volumes { light, casters } => ctx.volume_rect(light, casters).or(ctx.lights[light].scissor),
    };
    stats.scissor_pixels += rect.map_or(0, |r| r.area());
    rect
}

/// Clears the stencil over the light's bounds (when asked) and counts the light's volumes
/// into it, rasterised only where they can shadow something on screen. With the scissor on,
/// a light entirely off screen, or whose volumes shadow nothing on screen, counts nothing.
fn volumes(
    t: VolumeTarget,
    pass: &ShadowVolumePass,
    ctx: &FrameCtx,
    light: usize,
    casters: Casters,
    clear: bool,
) -> Result<(), RenderError> {
    let scissoring = ctx.settings.scissor;
    let light_rect = ctx.lights[light].scissor;
    if scissoring && light_rect.is_none() {
        return Ok(());
    }
    let light_rect = if scissoring { light_rect } else { None };
    if clear {
        t.state.clear(&RenderState { scissor: light_rect, ..RenderState::OPAQUE }, None, false, true);
    }
    t.stats.shadowed_lights += 1;
    t.stats.scissor_pixels += light_rect.map_or(0, |l| l.area());
    let rect = match scissoring {
        true => match ctx.volume_rect(light, casters) {
            Some(rect) => Some(rect),
            None => return Ok(()),
        },
        false => None,
    };
    Ok(pass.count(t, ctx, light, casters, rect)?)
}
