//! Walks a frame's planned steps: binds targets and hands each step, with the scissor and
//! volumes the front end resolved for it, to the pass that draws it. All decisions were made
//! by the front end; this only issues GL and counts what it drew.

use super::{Renderer, Targets};
use crate::front::plan::{Step, Target};
use crate::front::{FrameCtx, PlannedStep};
use crate::gpu_scene::GpuScene;
use crate::passes::fullscreen::{ResolveParams, SkyView};
use crate::passes::probes::ProbesPass;
use crate::passes::shadow_volume::{SceneCasters, VolumeTarget};
use crate::passes::surface::{SurfaceJob, SurfaceTarget};
use crate::settings::View;
use crate::RenderError;
use kiln_gl::{RenderState, RenderTarget};

impl Renderer {
    /// Runs one step.
    pub(super) fn run(
        &mut self,
        gpu: &GpuScene,
        ctx: &FrameCtx,
        planned: &PlannedStep,
        casters: &mut SceneCasters,
    ) -> Result<(), RenderError> {
        let passes = self.passes.as_ref().expect("prepare built the passes");
        let volumes = || planned.volumes.as_ref().expect("the front end gives each volume step its volumes");
        match &planned.step {
            Step::Begin { target, clear } => {
                self.targets.get(*target).bind();
                // Clears obey masks and the scissor: state them (all on, no scissor) first.
                self.state.clear(&RenderState::OPAQUE, Some(*clear), true, true);
            }
            Step::Surfaces { draws, shading, mode, .. } => {
                self.stats.scissor_pixels += planned.scissor.map_or(0, |r| r.area());
                let job = SurfaceJob { shading, mode: *mode, scissor: planned.scissor };
                let t = SurfaceTarget { gl: &self.gl, state: &mut self.state, gpu, warnings: &mut self.warnings };
                self.surface.draw(t, ctx, job, &ctx.draws(*draws))?;
            }
            Step::Volumes { clear_stencil, .. } => {
                let set = volumes();
                if !set.drawn {
                    return Ok(());
                }
                if *clear_stencil {
                    self.state.clear(&RenderState { scissor: set.light_rect, ..RenderState::OPAQUE }, None, false, true);
                }
                self.stats.shadowed_lights += 1;
                self.stats.scissor_pixels += set.light_rect.map_or(0, |l| l.area());
                self.stats.culled_casters += set.culled;
                let t = VolumeTarget { gl: &self.gl, caps: &self.caps, state: &mut self.state, stats: &mut self.stats };
                passes.volumes.count(t, ctx, set, casters)?;
            }
            Step::ClearStencil => self.state.clear(&RenderState::OPAQUE, None, false, true),
            Step::ShowVolumes { .. } => {
                let t = VolumeTarget { gl: &self.gl, caps: &self.caps, state: &mut self.state, stats: &mut self.stats };
                passes.volumes.show(t, ctx, volumes(), casters)?;
            }
            Step::StencilCounts => passes.fullscreen.stencil_counts(&self.gl, &mut self.state),
            Step::ShowProbes => {
                let field = ctx.facts.and_then(|f| f.probes.as_deref()).ok_or(RenderError::ViewNeedsProbes)?;
                if self.probes.is_none() {
                    self.probes = Some(ProbesPass::new(&self.gl)?);
                }
                let pass = self.probes.as_mut().expect("made above");
                pass.draw(&self.gl, &mut self.state, field, &ctx.constants.view_proj)?;
            }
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
                        .filter(|_| matches!(s.view, View::Final | View::Probes))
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
