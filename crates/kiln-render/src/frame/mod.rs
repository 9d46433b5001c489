//! The renderer, the frame's back end: the front end plans each frame with no GL
//! ([`FramePlan`]) and the renderer walks the planned steps (`execute`). Its passes own their
//! programs; its targets, the GL state cache and each scene's shadow casters live as long as
//! it does.

mod execute;
/// Automatic exposure: the meter and its rule (public so other renderers, such as kiln web's
/// page, meter by the same constants).
pub mod exposure;
mod metered;

pub use exposure::{decode_rgbe, default_ambient, light_level, luminance, LinearImage, PHOTOMETRIC_LEVEL};

use crate::front::plan::{self, PlanInput, Step};
use crate::front::{FrameCtx, FramePlan, PlannedStep};
use crate::gpu_scene::GpuScene;
use crate::limits::{base_lights_fit_per_pixel, palette_joints_for};
use crate::passes::fullscreen::FullscreenPass;
use crate::passes::shadow_volume::{SceneCasters, ShadowVolumePass};
use crate::passes::surface::SurfacePass;
use crate::settings::FrameSettings;
use crate::stats::FrameStats;
use crate::RenderError;
use kiln_gl::{Capabilities, ColorFormat, Gl, HeadlessContext, RenderTarget, StateCache};
use kiln_scene::Scene;

/// Scenes whose shadow casters a renderer keeps (a bench alternates a few scenes; a viewer
/// draws one).
const SCENES_KEPT: usize = 4;

/// Programs built on the first frame (they need the context the renderer was made on).
struct Passes {
    volumes: ShadowVolumePass,
    fullscreen: FullscreenPass,
}

/// The offscreen targets, made at the frame's size on first use.
#[derive(Default)]
struct Targets {
    output: Option<RenderTarget>,
    accumulation: Option<RenderTarget>,
}

/// Draws scenes. Owns the programs, the offscreen targets and the GL state cache; one per GL
/// context.
pub struct Renderer {
    gl: Gl,
    /// The context's limits and extensions (forced down to the GLES2 minimums on request).
    pub caps: Capabilities,
    /// Joints per palette batch, from the queried vertex uniform budget.
    pub palette_joints: u16,
    /// Skin with the talk's textbook loop instead of the unrolled shaders (for comparison).
    pub skinning_textbook: bool,
    /// Evaluate the single-pass lights per vertex even where the budget allows per pixel.
    pub force_vertex_lighting: bool,
    /// Time every step (`glFinish` before and after: the frame gets slower, the breakdown
    /// honest) into [`FrameStats::step_ms`].
    pub profile: bool,
    surface: SurfacePass,
    passes: Option<Passes>,
    /// The probes view's pass, made the first time that view is drawn.
    probes: Option<crate::passes::probes::ProbesPass>,
    targets: Targets,
    state: StateCache,
    /// The shadow casters of the scenes drawn last, most recent first, by `GpuScene::id`.
    casters: Vec<(u64, SceneCasters)>,
    /// Warnings met while drawing (once each), for the CLI to print.
    pub warnings: Vec<String>,
    /// What the last frame did.
    pub stats: FrameStats,
    /// The context's KHR_debug message log, where it has one: read after every step of a
    /// frame with `gl_debug` (enabled on the first such frame).
    pub debug_output: Option<kiln_gl::DebugOutput>,
}

impl Renderer {
    /// How reflection probes' mip levels follow roughness: the best the context offers
    /// ([`EnvironmentLod::of`](crate::passes::surface::EnvironmentLod::of)) unless set lower here, e.g. to `Bias`, the path kiln web's page
    /// takes on WebGL1, to compare the two.
    pub fn set_environment_lod(&mut self, lod: crate::passes::surface::EnvironmentLod) {
        self.surface.environment_lod = lod.min(crate::passes::surface::EnvironmentLod::of(&self.caps));
    }

    /// A renderer for the context `gl` with its queried capabilities.
    pub fn new(gl: Gl, caps: Capabilities) -> Self {
        let palette_joints = palette_joints_for(caps.max_vertex_uniform_vectors);
        let mut surface = SurfacePass::new(palette_joints);
        surface.texture_units = caps.max_texture_image_units;
        surface.environment_lod = crate::passes::surface::EnvironmentLod::of(&caps);
        Self {
            state: StateCache::new(&gl),
            gl,
            caps,
            palette_joints,
            skinning_textbook: false,
            force_vertex_lighting: false,
            profile: false,
            surface,
            passes: None,
            probes: None,
            targets: Targets::default(),
            casters: Vec::new(),
            warnings: Vec::new(),
            stats: FrameStats::default(),
            debug_output: None,
        }
    }

    /// A renderer on a new headless context, with the GLES2 minimums forced when the
    /// environment asks (`KILN_GLES2_MINIMUMS=1`). Keep the context alive as long as the renderer.
    pub fn headless() -> Result<(HeadlessContext, Self), RenderError> {
        let ctx = HeadlessContext::new()?;
        let caps = Capabilities::query(ctx.gl(), Capabilities::minimums_requested());
        let mut r = Self::new(ctx.gl().clone(), caps);
        // SAFETY: the loader is this context's own eglGetProcAddress.
        r.debug_output = unsafe { kiln_gl::DebugOutput::load(&r.caps.extensions, |name| ctx.proc_address(name)) };
        Ok((ctx, r))
    }

    /// The GL context.
    pub fn gl(&self) -> &Gl {
        &self.gl
    }

    /// Puts a scene's meshes, textures and lightmaps on the GPU.
    pub fn upload(&self, scene: &Scene) -> Result<GpuScene, RenderError> {
        GpuScene::upload(&self.gl, &self.caps, scene, self.palette_joints).map_err(RenderError::Upload)
    }

    /// Whether the eight-light base pass runs its lights per pixel (see
    /// [`crate::limits::base_lights_fit_per_pixel`]).
    pub fn lights_per_pixel(&self) -> bool {
        !self.force_vertex_lighting && base_lights_fit_per_pixel(&self.caps)
    }

    /// The format light accumulates in: half float where the GPU renders to it, else RGBA8
    /// (linear, so dark gradients band; the GLES2 minimum has nothing better).
    pub fn accumulation_format(&self) -> ColorFormat {
        if self.caps.half_float_target() {
            ColorFormat::Rgba16F
        } else {
            ColorFormat::Rgba8
        }
    }

    /// Renders one frame and returns RGBA8 pixels, row 0 at the top.
    pub fn render(&mut self, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings) -> Result<Vec<u8>, RenderError> {
        self.render_frame(scene, gpu, frame)?;
        Ok(self.targets.output.as_ref().expect("render_frame made the output").read_rgba8())
    }

    /// Draws the last rendered frame into the default framebuffer (a window), `width` x
    /// `height` pixels.
    pub fn present(&mut self, width: u32, height: u32) {
        let (Some(output), Some(passes)) = (self.targets.output.as_ref(), self.passes.as_ref()) else { return };
        kiln_gl::bind_default_framebuffer(&self.gl, width, height);
        passes.fullscreen.copy(&self.gl, &mut self.state, &output.color, [width as f32, height as f32]);
    }

    /// The steps the renderer would run for this frame, without drawing (for tests and
    /// `--stats`).
    pub fn plan(&self, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings) -> Result<Vec<Step>, RenderError> {
        let ctx = FrameCtx::new(scene, gpu.baked_facts(), frame)?;
        Ok(plan::plan(&PlanInput::of(&ctx)))
    }

    /// The shadow casters kept for `gpu`, taken out of the cache (put back by
    /// [`Renderer::keep_casters`]).
    fn take_casters(&mut self, gpu: &GpuScene) -> SceneCasters {
        match self.casters.iter().position(|(id, _)| *id == gpu.id) {
            Some(i) => self.casters.remove(i).1,
            None => SceneCasters::new(self.caps.element_index_uint()),
        }
    }

    fn keep_casters(&mut self, gpu: &GpuScene, casters: SceneCasters) {
        self.casters.insert(0, (gpu.id, casters));
        self.casters.truncate(SCENES_KEPT);
    }

    /// Renders one frame into the offscreen output target, without reading it back.
    pub fn render_frame(&mut self, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings) -> Result<(), RenderError> {
        self.stats = FrameStats::default();
        let mut casters = self.take_casters(gpu);
        let result = self.draw_frame(scene, gpu, frame, &mut casters);
        self.keep_casters(gpu, casters);
        result
    }

    /// Plans the frame with the scene's casters, then walks its steps.
    fn draw_frame(&mut self, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings, casters: &mut SceneCasters) -> Result<(), RenderError> {
        let plan = FramePlan::new(scene, gpu.baked_facts(), frame, &mut casters.meshes)?;
        self.prepare(frame, &plan.steps)?;
        for w in &gpu.warnings {
            crate::passes::warn_once(&mut self.warnings, w.clone());
        }
        self.surface.skinning_textbook = self.skinning_textbook;
        self.surface.base_lights_per_pixel = self.lights_per_pixel();
        // Others (a window's swap, an embedding engine) may have touched GL state.
        self.state.invalidate();
        if frame.gl_debug {
            if let Some(d) = self.debug_output.as_mut().filter(|d| !d.enabled()) {
                d.enable(&self.gl);
            }
            self.check_step(|| "GL calls made before the frame".into())?;
        }
        for planned in &plan.steps {
            let step = &planned.step;
            if self.profile {
                self.finish();
            }
            let started = std::time::Instant::now();
            self.run(gpu, &plan.ctx, planned, casters)?;
            if self.profile {
                self.finish();
                let ms = started.elapsed().as_secs_f64() * 1e3;
                let label = step.label();
                match self.stats.step_ms.iter_mut().find(|(l, _)| *l == label) {
                    Some((_, total)) => *total += ms,
                    None => self.stats.step_ms.push((label, ms)),
                }
            }
            if frame.gl_debug {
                self.check_step(|| format!("the {} pass", step.label()))?;
            }
        }
        self.stats.steps = plan.steps.len();
        self.state.apply(&kiln_gl::RenderState::OPAQUE);
        Ok(())
    }

    /// Renders `frame` `n` times with [`Renderer::profile`] on and returns the median
    /// milliseconds of each step label, in the order the labels first ran: where a frame's
    /// time goes, for `kiln render --stats` and `kiln bench`.
    pub fn profile_passes(
        &mut self,
        scene: &Scene,
        gpu: &GpuScene,
        frame: &FrameSettings,
        n: u32,
    ) -> Result<Vec<(String, f64)>, RenderError> {
        let was = std::mem::replace(&mut self.profile, true);
        let mut per_pass: Vec<(String, Vec<f64>)> = Vec::new();
        let mut result = Ok(());
        for _ in 0..n.max(1) {
            if let Err(e) = self.render_frame(scene, gpu, frame) {
                result = Err(e);
                break;
            }
            for (label, ms) in &self.stats.step_ms {
                match per_pass.iter_mut().find(|(l, _)| l == label) {
                    Some((_, v)) => v.push(*ms),
                    None => per_pass.push((label.clone(), vec![*ms])),
                }
            }
        }
        self.profile = was;
        result?;
        Ok(per_pass
            .into_iter()
            .map(|(l, mut v)| {
                v.sort_by(f64::total_cmp);
                (l, v[v.len() / 2])
            })
            .collect())
    }

    /// `glGetError` and the KHR_debug log after a step: an error fails the frame, naming the
    /// step and quoting the driver; other driver messages become warnings, once each.
    fn check_step(&mut self, during: impl Fn() -> String) -> Result<(), RenderError> {
        for note in kiln_gl::check_step(&self.gl, self.debug_output.as_ref(), during)? {
            crate::passes::warn_once(&mut self.warnings, note);
        }
        Ok(())
    }

    /// Waits for the GPU to finish what it was given.
    fn finish(&self) {
        use kiln_gl::glow::HasContext;
        // SAFETY: glFinish has no preconditions beyond a current context.
        unsafe { self.gl.finish() }
    }

    /// Makes the programs and targets the steps need, and refuses what this GPU cannot draw.
    fn prepare(&mut self, frame: &FrameSettings, planned: &[PlannedStep]) -> Result<(), RenderError> {
        let steps = planned.iter().map(|p| &p.step);
        let (w, h) = (frame.width, frame.height);
        if self.targets.output.as_ref().is_none_or(|t| t.width != w || t.height != h) {
            self.targets.output = Some(RenderTarget::new(&self.gl, &self.caps, w, h)?);
        }
        let accumulates = steps.clone().any(|s| matches!(s, Step::Begin { target: plan::Target::Accumulation, .. }));
        if accumulates && self.targets.accumulation.as_ref().is_none_or(|t| t.width != w || t.height != h) {
            let format = self.accumulation_format();
            self.targets.accumulation = Some(RenderTarget::with_format(&self.gl, &self.caps, w, h, format, true)?);
        }
        if self.passes.is_none() {
            self.passes = Some(Passes { volumes: ShadowVolumePass::new(&self.gl)?, fullscreen: FullscreenPass::new(&self.gl)? });
        }
        if let Some(step) = steps.clone().find(|s| s.uses_stencil()) {
            let target = if accumulates { &self.targets.accumulation } else { &self.targets.output };
            if !target.as_ref().is_some_and(|t| t.has_stencil) {
                let what = if matches!(step, Step::StencilCounts | Step::ClearStencil) { "the stencil view" } else { "shadow volumes" };
                return Err(RenderError::NoStencil(what));
            }
        }
        Ok(())
    }
}
