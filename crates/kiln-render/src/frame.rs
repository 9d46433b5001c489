//! The frame: what the renderer draws, in which order, into which target.

use crate::gpu_scene::{GpuPrimitive, GpuScene};
use crate::passes::attributes;
use crate::passes::base::{AlphaKind, BasePass, BaseVariant, BaseView, FogMode, Prebaked};
use crate::passes::fullscreen::FullscreenPass;
use crate::passes::shadow_volume::{Counting, ShadowVolumePass};
use glam::{Mat3, Mat4, Vec3, Vec4};
use kiln_gl::glow::{self, HasContext};
use kiln_gl::{Capabilities, ColorFormat, Gl, GlError, HeadlessContext, RenderTarget};
use kiln_scene::{AlphaMode, Camera, LightKind, Scene};
use kiln_shadow::{eye_may_be_in_shadow, light_cutoff_distance, light_scissor, ScissorRect, Sphere};

/// Lights the base pass evaluates in one go (four vec4 uniforms each).
pub const MAX_BASE_LIGHTS: usize = 8;

/// Vertex uniform vectors the base pass needs besides the joint palette: matrices (15), eye
/// and view axis (2), UV transform (3) and per-vertex lights (4 per light + 1), with slack
/// for drivers that pack less tightly.
const RESERVED_VERTEX_VECTORS: u32 = 52;

/// The most joints a palette holds: enough for every test asset in one batch where the GPU
/// allows, small enough to keep uniform uploads cheap.
const MAX_PALETTE_JOINTS: u32 = 64;

/// Joints that fit the palette for a vertex uniform budget (25 at the GLES2 minimum of 128).
/// Never below 24, the most one triangle can name (three vertices, eight influences each).
pub fn palette_joints_for(max_vertex_uniform_vectors: u32) -> u16 {
    (max_vertex_uniform_vectors.saturating_sub(RESERVED_VERTEX_VECTORS) / 3).clamp(24, MAX_PALETTE_JOINTS) as u16
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Gl(#[from] GlError),
    #[error("{0}")]
    Other(String),
}

/// What the image shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum View {
    /// The lit, shaded, shadowed image (sRGB-encoded, exposure applied).
    Final,
    /// Base colour times vertex colour and texture (sRGB-encoded).
    Albedo,
    /// World-space shading normal as n * 0.5 + 0.5, not sRGB-encoded.
    Normals,
    /// View-axis depth mapped linearly over the depth range, not sRGB-encoded.
    Depth,
    /// White where `FrameSettings::light` reaches the surface as the stencil test decides,
    /// black where it is shadowed, alpha 0 where nothing was drawn.
    ShadowMask,
    /// The final image with every light's shadow volumes drawn translucent in its colour.
    ShadowVolumes,
    /// Stencil counts (all lights' volumes summed) as colours over the albedo.
    Stencil,
    /// One light's contribution only (`FrameSettings::light`), shadowed, exposed and encoded.
    Light,
    /// The decoded lightmaps of a baked file (all layers summed; world-space map on dynamic
    /// geometry), E/pi then exposure and sRGB.
    Lightmap,
}

impl View {
    /// Views that carry data rather than colour: no blending, no sRGB.
    pub fn is_data(self) -> bool {
        matches!(self, View::Normals | View::Depth | View::ShadowMask)
    }

    /// Views that need `FrameSettings::light`.
    pub fn needs_light(self) -> bool {
        matches!(self, View::ShadowMask | View::Light)
    }
}

impl std::str::FromStr for View {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "final" => View::Final,
            "albedo" => View::Albedo,
            "normals" => View::Normals,
            "depth" => View::Depth,
            "shadow-mask" => View::ShadowMask,
            "shadow-volumes" => View::ShadowVolumes,
            "stencil" => View::Stencil,
            "light" => View::Light,
            "lightmap" => View::Lightmap,
            _ => {
                return Err(format!(
                    "unknown view {s:?} (expected final, albedo, normals, depth, shadow-mask, shadow-volumes, stencil, light or lightmap)"
                ))
            }
        })
    }
}

/// The talk's fog. Colours are linear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fog {
    Linear { start: f32, end: f32, color: Vec3 },
    Exponential { density: f32, color: Vec3 },
}

#[derive(Clone, Debug)]
pub struct FrameSettings {
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub view: View,
    /// Written as is where nothing is drawn (already-encoded 0..1 values; alpha 0 = transparent).
    pub background: [f32; 4],
    /// Linear colour is multiplied by 2^exposure_ev before sRGB encoding.
    pub exposure_ev: f32,
    pub fog: Option<Fog>,
    /// View-axis distances mapped to black and white in the depth view; `None` uses the
    /// nearest and farthest corner of the scene bounds (the first clamped to the near plane).
    pub depth_range: Option<(f32, f32)>,
    /// Constant linear ambient term (E/pi units) added to every surface in the final view.
    pub ambient: Vec3,
    /// Stencil shadow volumes for the lights (else every light is unshadowed).
    pub shadows: bool,
    /// Scissor each light's stencil clear, volumes and light pass to its screen bounds.
    pub scissor: bool,
    /// Force z-fail for every caster (else z-pass wherever the conservative test allows).
    pub force_zfail: bool,
    /// The light a per-light view shows, numbered as `kiln info` lists them.
    pub light: Option<usize>,
    /// Which instances cast shadow volumes (for lights that are not mixed; a baked file's
    /// mixed lights always take volumes from dynamic casters only).
    pub casters: Casters,
    /// How dynamic geometry is lit in a baked file.
    pub dynamic_lighting: DynamicLighting,
    /// Use a baked file's lightmaps (else light it all dynamically, as an unbaked file).
    pub use_bake: bool,
}

/// How dynamic geometry (skinned, animated) is lit in a baked file (the talk's choices).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DynamicLighting {
    /// The single world-space lightmap: distance and occlusion, no direction.
    World,
    /// One world-space map per light times the per-vertex direction factor.
    #[default]
    WorldDirectional,
    /// The OpenGL light model per vertex.
    Vertex,
    /// The OpenGL light model per pixel.
    Pixel,
}

impl std::str::FromStr for DynamicLighting {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "world" => DynamicLighting::World,
            "world-directional" => DynamicLighting::WorldDirectional,
            "vertex" => DynamicLighting::Vertex,
            "pixel" => DynamicLighting::Pixel,
            _ => return Err(format!("unknown dynamic lighting {s:?} (expected world, world-directional, vertex or pixel)")),
        })
    }
}

/// Which instances cast shadow volumes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Casters {
    /// Every opaque instance (no bake: all shadows are dynamic).
    #[default]
    All,
    /// Only dynamic ones (skinned, animated, or marked): static shadows come from the bake.
    Dynamic,
}

impl FrameSettings {
    pub fn new(width: u32, height: u32, camera: Camera) -> Self {
        Self {
            width,
            height,
            camera,
            view: View::Final,
            background: [0.0, 0.0, 0.0, 0.0],
            exposure_ev: 0.0,
            fog: None,
            depth_range: None,
            ambient: Vec3::splat(0.03),
            shadows: true,
            scissor: true,
            force_zfail: false,
            light: None,
            casters: Casters::All,
            dynamic_lighting: DynamicLighting::default(),
            use_bake: true,
        }
    }
}

/// What the last frame did, for tests and `kiln bench`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Lights drawn with stencil shadows, and the casters drawn into their volumes.
    pub shadowed_lights: usize,
    pub volume_casters: usize,
    pub zfail_casters: usize,
    pub silhouette_quads: usize,
    /// Pixels covered by the light scissors, summed over lights.
    pub scissor_pixels: u64,
}

/// Draws scenes. Owns the programs and the offscreen targets; one per GL context.
pub struct Renderer {
    gl: Gl,
    pub caps: Capabilities,
    /// Joints per palette batch, from the queried vertex uniform budget.
    pub palette_joints: u16,
    /// Skin with the talk's textbook loop instead of the unrolled shaders (for comparison).
    pub skinning_textbook: bool,
    /// Evaluate the single-pass lights per vertex even where the budget allows per pixel.
    pub force_vertex_lighting: bool,
    base: BasePass,
    volumes: Option<ShadowVolumePass>,
    fullscreen: Option<FullscreenPass>,
    output: Option<RenderTarget>,
    accum: Option<RenderTarget>,
    pub warnings: Vec<String>,
    pub stats: FrameStats,
}

/// One primitive of one instance, ready to draw.
struct Draw<'a> {
    prim: &'a GpuPrimitive,
    world: Mat4,
    /// Mesh-space joint matrices of the instance's skin (empty when not skinned).
    joints: std::rc::Rc<Vec<Mat4>>,
    depth: f32,
    alpha: AlphaKind,
    /// For shadow volumes: which instance and primitive, and its world bounding sphere.
    node: usize,
    mesh: usize,
    primitive: usize,
    sphere: Sphere,
    /// Skinned, animated or marked dynamic (see `Scene::dynamic_nodes`).
    dynamic: bool,
}

/// Per-frame constants every surface pass sets.
#[derive(Clone, Copy)]
struct PassConstants {
    view_proj: Mat4,
    eye: Vec3,
    axis: Vec3,
    depth_range: (f32, f32),
    exposure: f32,
    fog: Option<Fog>,
    ambient: Vec3,
    /// 1 when the scene has no lights at all (the final view then uses a headlight).
    headlight: f32,
    dynamic_lighting: DynamicLighting,
}

/// How one surface pass draws: which program and what fixed state.
#[derive(Clone, Copy)]
struct SurfacePass<'l> {
    view: BaseView,
    /// Packed lights (see `shaders/lights.glsl`), empty for none.
    lights: &'l [f32],
    light_pass: bool,
    output_linear: bool,
    flat_color: [f32; 4],
    /// In a baked file, where each surface's light comes from (`None`: unbaked lighting).
    baked: Option<BakedSource<'l>>,
}

/// The light a surface pass adds in a baked file.
#[derive(Clone, Copy, Debug, PartialEq)]
enum BakedSource<'l> {
    /// The base pass: the baked layer plus the layers of the mixed lights `mixed` on static
    /// surfaces; on dynamic ones the combined world-space map (single-map mode) or nothing.
    Base { mixed: &'l [usize] },
    /// A mixed light's layer on static surfaces, to subtract inside its dynamic shadows.
    Subtract { number: usize },
    /// One light's pass: its lightmap layer on static surfaces, and on dynamic ones its world
    /// map (times the direction factor) or the light model, by `DynamicLighting`. `static`
    /// false skips static surfaces (a fully baked light has them in the baked layer).
    Light { number: usize, world: Vec4, statics: bool },
}

/// A light of the frame, in world space.
#[derive(Clone)]
struct FrameLight {
    /// How it was baked (a baked file's lights take their light from its layers).
    mode: kiln_scene::LightMode,
    /// Position with w = 1, or the direction towards a directional light with w = 0.
    world: Vec4,
    /// Its 16 packed floats for `shaders/lights.glsl`.
    packed: [f32; 16],
    color: Vec3,
    /// The sphere beyond which it adds less than half an 8-bit step (infinite: directional).
    reach: f32,
    scissor: Option<ScissorRect>,
}

impl Renderer {
    pub fn new(gl: Gl, caps: Capabilities) -> Self {
        let palette_joints = palette_joints_for(caps.max_vertex_uniform_vectors);
        Self {
            gl,
            caps,
            palette_joints,
            skinning_textbook: false,
            force_vertex_lighting: false,
            base: BasePass::default(),
            volumes: None,
            fullscreen: None,
            output: None,
            accum: None,
            warnings: Vec::new(),
            stats: FrameStats::default(),
        }
    }

    /// A renderer on a new headless context, with the GLES2 minimums forced when the
    /// environment asks (`KILN_GLES2_MINIMUMS=1`). Keep the context alive as long as the renderer.
    pub fn headless() -> Result<(HeadlessContext, Self), RenderError> {
        let ctx = HeadlessContext::new()?;
        let caps = Capabilities::query(ctx.gl(), Capabilities::minimums_requested());
        let r = Self::new(ctx.gl().clone(), caps);
        Ok((ctx, r))
    }

    pub fn gl(&self) -> &Gl {
        &self.gl
    }

    pub fn upload(&self, scene: &Scene) -> Result<GpuScene, RenderError> {
        GpuScene::upload(&self.gl, &self.caps, scene, self.palette_joints).map_err(RenderError::Other)
    }

    /// Per-pixel lights need their uniforms in the fragment shader; GLES2 guarantees only 16
    /// fragment vectors, so the eight-light base pass goes per pixel only where the queried
    /// budget holds them. A single light's pass (four vectors) always fits.
    pub fn lights_per_pixel(&self) -> bool {
        !self.force_vertex_lighting && self.caps.max_fragment_uniform_vectors as usize >= MAX_BASE_LIGHTS * 4 + 12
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

    fn warn(&mut self, w: String) {
        if !self.warnings.contains(&w) {
            self.warnings.push(w);
        }
    }

    /// Renders one frame and returns RGBA8 pixels, row 0 at the top.
    pub fn render(&mut self, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings) -> Result<Vec<u8>, RenderError> {
        self.render_frame(scene, gpu, frame)?;
        Ok(self.output.as_ref().unwrap().read_rgba8())
    }

    /// Draws the last rendered frame into the default framebuffer (a window), `width` x
    /// `height` pixels.
    pub fn present(&mut self, width: u32, height: u32) {
        let (Some(output), Some(fs)) = (self.output.as_ref(), self.fullscreen.as_ref()) else { return };
        let gl = self.gl.clone();
        unsafe {
            gl.bind_framebuffer(glow::FRAMEBUFFER, None);
            gl.viewport(0, 0, width as i32, height as i32);
            gl.disable(glow::DEPTH_TEST);
            gl.disable(glow::STENCIL_TEST);
            gl.disable(glow::SCISSOR_TEST);
            gl.disable(glow::BLEND);
            gl.disable(glow::CULL_FACE);
        }
        fs.copy.use_program();
        output.color.bind(0);
        fs.copy.set_i32("u_image", 0);
        fs.copy.set_vec2("u_size", [width as f32, height as f32]);
        fs.draw(&gl);
        unsafe {
            gl.enable(glow::DEPTH_TEST);
            gl.enable(glow::CULL_FACE);
        }
    }

    /// Renders one frame into the offscreen output target, without reading it back.
    pub fn render_frame(&mut self, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings) -> Result<(), RenderError> {
        self.stats = FrameStats::default();
        gpu.frame.set(gpu.frame.get() + 1);
        let (w, h) = (frame.width, frame.height);
        if self.output.as_ref().is_none_or(|t| t.width != w || t.height != h) {
            self.output = Some(RenderTarget::new(&self.gl, &self.caps, w, h)?);
        }
        if self.volumes.is_none() {
            self.volumes = Some(ShadowVolumePass::new(&self.gl)?);
            self.fullscreen = Some(FullscreenPass::new(&self.gl)?);
        }
        let mut lights = self.frame_lights(scene, frame);
        // A baked file says how its bake treated each light (`--light-mode` may have
        // overridden the lights' own extras).
        if let Some(modes) = scene.baked.as_ref().map(|b| &b.light_modes) {
            for (l, m) in lights.iter_mut().zip(modes) {
                l.mode = *m;
            }
        }
        if frame.view == View::ShadowMask {
            // The mask shows where the light's shadow falls, however faint the light is there:
            // no reach culling, no scissor.
            for l in &mut lights {
                l.reach = f32::INFINITY;
                l.scissor = Some(ScissorRect { x: 0, y: 0, width: frame.width as i32, height: frame.height as i32 });
            }
        }
        if frame.view.needs_light() {
            match frame.light {
                Some(n) if n < lights.len() => {}
                Some(n) => return Err(RenderError::Other(format!("there is no light {n} (the scene has {})", lights.len()))),
                None => return Err(RenderError::Other(format!("the {:?} view needs --light N", frame.view))),
            }
        }
        let aspect = w as f32 / h as f32;
        let eye = frame.camera.eye();
        let axis = frame.camera.forward();
        let depth_range = match (frame.view, frame.depth_range) {
            (_, Some(r)) => r,
            // Only the depth view needs the range; posed bounds cost a CPU skinning pass.
            (View::Depth, None) => scene_depth_range(scene, eye, axis, frame.camera.projection.near()),
            _ => (0.0, 1.0),
        };
        let k = PassConstants {
            view_proj: frame.camera.projection.matrix(aspect) * frame.camera.view,
            eye,
            axis,
            depth_range,
            exposure: 2f32.powf(frame.exposure_ev),
            fog: frame.fog,
            ambient: frame.ambient,
            headlight: if lights.is_empty() { 1.0 } else { 0.0 },
            dynamic_lighting: frame.dynamic_lighting,
        };
        let draws = collect_draws(scene, gpu, frame.view, eye, axis);
        let (opaque, blended): (Vec<&Draw>, Vec<&Draw>) = draws.iter().partition(|d| d.alpha != AlphaKind::Blend);
        let gl = self.gl.clone();
        let bg = frame.background;

        match frame.view {
            View::Albedo | View::Normals | View::Depth | View::Lightmap => {
                if frame.view == View::Lightmap && gpu.lightmaps.is_none() {
                    return Err(RenderError::Other("the lightmap view needs a baked file (kiln bake IN -o OUT.glb)".into()));
                }
                let view = match frame.view {
                    View::Albedo => BaseView::Albedo,
                    View::Normals => BaseView::Normals,
                    View::Lightmap => BaseView::Lightmap,
                    _ => BaseView::Depth,
                };
                self.begin(false, bg);
                let pass = SurfacePass { view, lights: &[], light_pass: false, output_linear: false, flat_color: [0.0; 4], baked: None };
                self.draw_surfaces(scene, gpu, &k, &opaque, pass, DepthMode::Write)?;
                self.draw_surfaces(scene, gpu, &k, &blended, pass, DepthMode::Blend { premultiplied: false })?;
            }
            View::ShadowMask => {
                let n = frame.light.unwrap();
                self.begin(false, [0.0; 4]);
                let black = SurfacePass {
                    view: BaseView::Flat,
                    lights: &[],
                    light_pass: false,
                    output_linear: false,
                    flat_color: [0.0, 0.0, 0.0, 1.0],
                    baked: None,
                };
                self.draw_surfaces(scene, gpu, &k, &opaque, black, DepthMode::Write)?;
                self.shadow_volumes(scene, gpu, &k, frame, &opaque, &lights[n], true)?;
                let white = SurfacePass { flat_color: [1.0; 4], ..black };
                self.draw_surfaces(scene, gpu, &k, &opaque, white, DepthMode::EqualUnshadowed)?;
            }
            View::Stencil => {
                self.begin(false, bg);
                let albedo = SurfacePass {
                    view: BaseView::Albedo,
                    lights: &[],
                    light_pass: false,
                    output_linear: false,
                    flat_color: [0.0; 4],
                    baked: None,
                };
                self.draw_surfaces(scene, gpu, &k, &opaque, albedo, DepthMode::Write)?;
                unsafe { gl.clear(glow::STENCIL_BUFFER_BIT) };
                for light in &lights {
                    self.shadow_volumes(scene, gpu, &k, frame, &opaque, light, false)?;
                }
                self.stencil_counts();
            }
            View::Final if gpu.lightmaps.is_some() && frame.use_bake => {
                self.baked_frame(scene, gpu, &k, frame, &opaque, &blended, &lights)?;
            }
            View::Final | View::ShadowVolumes | View::Light => {
                self.lit_frame(scene, gpu, &k, frame, &opaque, &blended, &lights)?;
            }
        }
        unsafe {
            gl.disable(glow::BLEND);
            gl.disable(glow::STENCIL_TEST);
            gl.disable(glow::SCISSOR_TEST);
            gl.depth_mask(true);
            gl.depth_func(glow::LEQUAL);
        }
        Ok(())
    }

    /// Binds the output target (or the accumulation target) and clears it.
    fn begin(&mut self, accumulate: bool, clear: [f32; 4]) {
        let gl = self.gl.clone();
        let target = if accumulate { self.accum.as_ref().unwrap() } else { self.output.as_ref().unwrap() };
        target.bind();
        unsafe {
            gl.disable(glow::SCISSOR_TEST);
            gl.disable(glow::STENCIL_TEST);
            gl.depth_mask(true);
            gl.color_mask(true, true, true, true);
            gl.stencil_mask(0xFF);
            gl.clear_color(clear[0], clear[1], clear[2], clear[3]);
            gl.clear_depth_f32(1.0);
            gl.clear_stencil(0);
            gl.clear(glow::COLOR_BUFFER_BIT | glow::DEPTH_BUFFER_BIT | glow::STENCIL_BUFFER_BIT);
            gl.enable(glow::DEPTH_TEST);
            // LEQUAL: w = 0 points land exactly on depth 1 with the infinite projection.
            gl.depth_func(glow::LEQUAL);
        }
    }

    /// The frame as the design guide lays it out: a base pass with depth, ambient, emission
    /// and the lights that need no stencil; then per shadowed light a scissored stencil clear,
    /// its casters' volumes and its additive light pass where the count is zero; then
    /// blended surfaces; then the resolve (exposure, sRGB).
    #[allow(clippy::too_many_arguments)]
    fn lit_frame(
        &mut self,
        scene: &Scene,
        gpu: &GpuScene,
        k: &PassConstants,
        frame: &FrameSettings,
        opaque: &[&Draw],
        blended: &[&Draw],
        lights: &[FrameLight],
    ) -> Result<(), RenderError> {
        let only = if frame.view == View::Light { frame.light } else { None };
        // A light is shadowed when shadows are on and some caster lies within its reach.
        let shadowed: Vec<bool> = lights
            .iter()
            .enumerate()
            .map(|(i, l)| frame.shadows && only.is_none_or(|n| n == i) && opaque.iter().any(|d| casts(frame.casters, l, d)))
            .collect();
        let mut base_lights: Vec<usize> = (0..lights.len()).filter(|&i| !shadowed[i] && only.is_none_or(|n| n == i)).collect();
        let extra_lights = base_lights.split_off(base_lights.len().min(MAX_BASE_LIGHTS));
        let additive: Vec<usize> = (0..lights.len()).filter(|&i| shadowed[i]).chain(extra_lights).collect();
        let accumulate = !additive.is_empty() || frame.view != View::Final;
        if accumulate {
            self.ensure_accumulation_target(frame)?;
        }
        self.begin(accumulate, if accumulate { [0.0; 4] } else { frame.background });
        let packed: Vec<f32> = base_lights.iter().flat_map(|&i| lights[i].packed).collect();
        let base = SurfacePass {
            view: if only.is_some() { BaseView::Flat } else { BaseView::Final },
            lights: &packed,
            light_pass: false,
            output_linear: accumulate,
            // The one-light view's base pass lays down depth and coverage only.
            flat_color: [0.0, 0.0, 0.0, 1.0],
            baked: None,
        };
        self.draw_surfaces(scene, gpu, k, opaque, base, DepthMode::Write)?;
        if only.is_some() && !base_lights.is_empty() {
            // The one light needs no stencil: draw it additively.
            let pass = SurfacePass {
                view: BaseView::Final,
                lights: &packed,
                light_pass: true,
                output_linear: true,
                flat_color: [0.0; 4],
                baked: None,
            };
            self.draw_surfaces(scene, gpu, k, opaque, pass, DepthMode::EqualAdditive { stencil: false })?;
        }
        for &i in &additive {
            let light = &lights[i];
            if frame.scissor && light.scissor.is_none() {
                continue; // entirely off screen
            }
            let stencil = shadowed[i];
            if stencil {
                self.shadow_volumes(scene, gpu, k, frame, opaque, light, true)?;
            } else if frame.scissor {
                self.set_scissor(light.scissor);
            }
            let pass = SurfacePass {
                view: BaseView::Final,
                lights: &light.packed,
                light_pass: true,
                output_linear: true,
                flat_color: [0.0; 4],
                baked: None,
            };
            self.draw_surfaces(scene, gpu, k, opaque, pass, DepthMode::EqualAdditive { stencil })?;
            unsafe { self.gl.disable(glow::SCISSOR_TEST) };
        }
        // Blended surfaces: forward, lit by the base pass's lights, not shadowed.
        let blend_lights: Vec<f32> =
            (0..lights.len()).filter(|&i| only.is_none_or(|n| n == i)).take(MAX_BASE_LIGHTS).flat_map(|i| lights[i].packed).collect();
        let pass = SurfacePass {
            view: BaseView::Final,
            lights: &blend_lights,
            light_pass: false,
            output_linear: accumulate,
            flat_color: [0.0; 4],
            baked: None,
        };
        self.draw_surfaces(scene, gpu, k, blended, pass, DepthMode::Blend { premultiplied: accumulate })?;
        if frame.view == View::ShadowVolumes {
            for light in lights {
                self.visualize_volumes(scene, gpu, k, frame, opaque, light)?;
            }
        }
        if accumulate {
            self.resolve(frame, k.exposure);
        }
        Ok(())
    }

    /// The frame of a baked file (design guide, "The frame"): the base pass lays down depth
    /// and the baked layer on static surfaces (the combined world map on dynamic ones in the
    /// single-map mode); each mixed light then carves only dynamic casters' shadows out of its
    /// own layer; fully baked lights cost nothing but, outside the single-map mode, a pass over
    /// dynamic surfaces; dynamic lights are drawn as in an unbaked file.
    #[allow(clippy::too_many_arguments)]
    fn baked_frame(
        &mut self,
        scene: &Scene,
        gpu: &GpuScene,
        k: &PassConstants,
        frame: &FrameSettings,
        opaque: &[&Draw],
        blended: &[&Draw],
        lights: &[FrameLight],
    ) -> Result<(), RenderError> {
        use kiln_scene::LightMode;
        self.ensure_accumulation_target(frame)?;
        self.begin(true, [0.0; 4]);
        // Indirect light is in the bake: no constant ambient.
        let k = PassConstants { ambient: Vec3::ZERO, ..*k };
        // The first mixed lights' layers go straight into the base pass; their passes then
        // only take their light back out of dynamic shadows, which cover few pixels.
        let layered = gpu.lightmaps.as_ref().map(|l| &l.light_pages);
        let in_base: Vec<usize> = lights
            .iter()
            .enumerate()
            .filter(|(i, l)| l.mode == LightMode::Mixed && layered.is_some_and(|p| p.contains_key(i)))
            .map(|(i, _)| i)
            .take(crate::passes::base::MAX_EXTRA_LAYERS)
            .collect();
        let base = SurfacePass {
            view: BaseView::Final,
            lights: &[],
            light_pass: false,
            output_linear: true,
            flat_color: [0.0; 4],
            baked: Some(BakedSource::Base { mixed: &in_base }),
        };
        self.draw_surfaces(scene, gpu, &k, opaque, base, DepthMode::Write)?;
        for (i, light) in lights.iter().enumerate() {
            if frame.scissor && light.scissor.is_none() {
                continue;
            }
            let light_pass = |baked| SurfacePass {
                view: BaseView::Final,
                lights: &light.packed,
                light_pass: true,
                output_linear: true,
                flat_color: [0.0; 4],
                baked,
            };
            match light.mode {
                LightMode::Baked => {
                    if frame.dynamic_lighting == DynamicLighting::World {
                        continue;
                    }
                    let dynamic: Vec<&Draw> = opaque.iter().copied().filter(|d| d.dynamic).collect();
                    if dynamic.is_empty() {
                        continue;
                    }
                    if frame.scissor {
                        self.set_scissor(light.scissor);
                    }
                    let pass = light_pass(Some(BakedSource::Light { number: i, world: light.world, statics: false }));
                    self.draw_surfaces(scene, gpu, &k, &dynamic, pass, DepthMode::EqualAdditive { stencil: false })?;
                }
                LightMode::Mixed if in_base.contains(&i) => {
                    // Static surfaces have this light already; take it out of the dynamic
                    // casters' shadows, then light dynamic surfaces where they are unshadowed.
                    let stencil = frame.shadows && opaque.iter().any(|d| casts(Casters::Dynamic, light, d));
                    if stencil {
                        let rect = self.shadow_volumes_from(scene, gpu, &k, frame, opaque, light, true, Casters::Dynamic)?;
                        // The take-out only where the volumes were drawn.
                        if rect.is_some() {
                            self.set_scissor(rect);
                        }
                        let take_out = light_pass(Some(BakedSource::Subtract { number: i }));
                        let statics: Vec<&Draw> = opaque.iter().copied().filter(|d| !d.dynamic).collect();
                        self.draw_surfaces(scene, gpu, &k, &statics, take_out, DepthMode::EqualSubtractShadowed)?;
                        if frame.scissor {
                            self.set_scissor(light.scissor);
                        }
                    } else if frame.scissor {
                        self.set_scissor(light.scissor);
                    }
                    let dynamic: Vec<&Draw> = opaque.iter().copied().filter(|d| d.dynamic).collect();
                    let pass = light_pass(Some(BakedSource::Light { number: i, world: light.world, statics: false }));
                    self.draw_surfaces(scene, gpu, &k, &dynamic, pass, DepthMode::EqualAdditive { stencil })?;
                }
                LightMode::Mixed => {
                    // Static shadows are in the layer; volumes only from dynamic casters.
                    let pass = light_pass(Some(BakedSource::Light { number: i, world: light.world, statics: true }));
                    self.counted_light_pass(scene, gpu, &k, frame, opaque, light, Casters::Dynamic, pass)?;
                }
                LightMode::Dynamic => {
                    self.counted_light_pass(scene, gpu, &k, frame, opaque, light, Casters::All, light_pass(None))?;
                }
            }
            unsafe { self.gl.disable(glow::SCISSOR_TEST) };
        }
        let blend_lights: Vec<f32> = lights.iter().take(MAX_BASE_LIGHTS).flat_map(|l| l.packed).collect();
        let pass = SurfacePass {
            view: BaseView::Final,
            lights: &blend_lights,
            light_pass: false,
            output_linear: true,
            flat_color: [0.0; 4],
            baked: None,
        };
        self.draw_surfaces(scene, gpu, &k, blended, pass, DepthMode::Blend { premultiplied: true })?;
        self.resolve(frame, k.exposure);
        Ok(())
    }

    /// One light's additive pass over `opaque`, at stencil 0 when shadows are on and some of
    /// `casters` lie within its reach (their volumes counted first), else just scissored.
    #[allow(clippy::too_many_arguments)]
    fn counted_light_pass(
        &mut self,
        scene: &Scene,
        gpu: &GpuScene,
        k: &PassConstants,
        frame: &FrameSettings,
        opaque: &[&Draw],
        light: &FrameLight,
        casters: Casters,
        pass: SurfacePass,
    ) -> Result<(), RenderError> {
        let stencil = frame.shadows && opaque.iter().any(|d| casts(casters, light, d));
        if stencil {
            self.shadow_volumes_from(scene, gpu, k, frame, opaque, light, true, casters)?;
        } else if frame.scissor {
            self.set_scissor(light.scissor);
        }
        self.draw_surfaces(scene, gpu, k, opaque, pass, DepthMode::EqualAdditive { stencil })
    }

    /// The linear accumulation target at the frame's size (made on first use).
    fn ensure_accumulation_target(&mut self, frame: &FrameSettings) -> Result<(), RenderError> {
        let (w, h) = (frame.width, frame.height);
        if self.accum.as_ref().is_none_or(|t| t.width != w || t.height != h) {
            let format = self.accumulation_format();
            self.accum = Some(RenderTarget::with_format(&self.gl, &self.caps, w, h, format, true)?);
        }
        Ok(())
    }

    fn set_scissor(&mut self, rect: Option<ScissorRect>) {
        if let Some(r) = rect {
            unsafe {
                self.gl.enable(glow::SCISSOR_TEST);
                self.gl.scissor(r.x, r.y, r.width, r.height);
            }
            self.stats.scissor_pixels += (r.width as u64) * (r.height as u64);
        }
    }

    /// Clears the stencil (scissored to the light) and counts the volumes of the light's
    /// casters into it. With `clear` false, counts add to what is there (the stencil view).
    #[allow(clippy::too_many_arguments)]
    fn shadow_volumes(
        &mut self,
        scene: &Scene,
        gpu: &GpuScene,
        k: &PassConstants,
        frame: &FrameSettings,
        opaque: &[&Draw],
        light: &FrameLight,
        clear: bool,
    ) -> Result<(), RenderError> {
        self.shadow_volumes_from(scene, gpu, k, frame, opaque, light, clear, frame.casters).map(|_| ())
    }

    #[allow(clippy::too_many_arguments)]
    fn shadow_volumes_from(
        &mut self,
        scene: &Scene,
        gpu: &GpuScene,
        k: &PassConstants,
        frame: &FrameSettings,
        opaque: &[&Draw],
        light: &FrameLight,
        clear: bool,
        casters_filter: Casters,
    ) -> Result<Option<ScissorRect>, RenderError> {
        let gl = self.gl.clone();
        if frame.scissor {
            match light.scissor {
                Some(r) => self.set_scissor(Some(r)),
                None => return Ok(None),
            }
        }
        if clear {
            unsafe {
                gl.stencil_mask(0xFF);
                gl.clear(glow::STENCIL_BUFFER_BIT);
            }
        }
        self.stats.shadowed_lights += 1;
        let eye_sphere = self.eye_sphere(frame);
        // Volumes run to infinity, but they only matter where their shadows can fall on the
        // scene: scissor their rasterisation to that (the stencil is clear elsewhere).
        let mut tight_rect = None;
        if frame.scissor {
            let spheres: Vec<(Vec3, f32)> =
                opaque.iter().filter(|d| casts(casters_filter, light, d)).map(|d| (d.sphere.center, d.sphere.radius)).collect();
            let b = scene.bounds();
            let tight = kiln_shadow::shadow_scissor(&k.view_proj, light.world, &spheres, (b.min, b.max), frame.width, frame.height);
            match tight.and_then(|t| light.scissor.and_then(|l| kiln_shadow::intersect(t, l))) {
                Some(r) => {
                    unsafe { gl.scissor(r.x, r.y, r.width, r.height) };
                    tight_rect = Some(r);
                }
                None => return Ok(None),
            }
        }
        let pass = self.volumes.as_ref().unwrap();
        pass.program.use_program();
        pass.program.set_mat4("u_viewProjection", &k.view_proj.to_cols_array());
        pass.program.set_vec4("u_light", light.world.to_array());
        pass.program.set_vec4("u_color", [0.0; 4]);
        let mut casters = gpu.casters.borrow_mut();
        for d in opaque {
            if !casts(casters_filter, light, d) {
                continue;
            }
            let Some(caster) = gpu.caster(&gl, &self.caps, &mut casters, scene, d.node, d.mesh, d.primitive, &d.joints) else { continue };
            let counting = if frame.force_zfail || eye_may_be_in_shadow(light.world, d.sphere, eye_sphere) {
                Counting::ZFail
            } else {
                Counting::ZPass
            };
            pass.begin_counting(&gl, counting);
            pass.program.set_mat4("u_model", &d.world.to_cols_array());
            let to_mesh = d.world.inverse();
            let light_mesh = to_mesh * light.world;
            self.stats.silhouette_quads += caster.draw(&gl, light_mesh, d.world.determinant() < 0.0, counting);
            self.stats.volume_casters += 1;
            self.stats.zfail_casters += (counting == Counting::ZFail) as usize;
        }
        pass.end_counting(&gl);
        // The light's pass that follows covers the light's own rectangle.
        if let (true, Some(r)) = (frame.scissor, light.scissor) {
            unsafe { gl.scissor(r.x, r.y, r.width, r.height) };
        }
        Ok(tight_rect)
    }

    /// The shadow-volumes view: each light's volumes translucent in its colour, depth-tested
    /// against the scene, both faces.
    #[allow(clippy::too_many_arguments)]
    fn visualize_volumes(
        &mut self,
        scene: &Scene,
        gpu: &GpuScene,
        k: &PassConstants,
        frame: &FrameSettings,
        opaque: &[&Draw],
        light: &FrameLight,
    ) -> Result<(), RenderError> {
        let gl = self.gl.clone();
        let pass = self.volumes.as_ref().unwrap();
        pass.program.use_program();
        pass.program.set_mat4("u_viewProjection", &k.view_proj.to_cols_array());
        pass.program.set_vec4("u_light", light.world.to_array());
        let c = light.color / light.color.max_element().max(1e-6);
        // Premultiplied, into the linear accumulation target.
        let a = 0.18;
        pass.program.set_vec4("u_color", [c.x * a, c.y * a, c.z * a, a]);
        unsafe {
            gl.disable(glow::STENCIL_TEST);
            gl.disable(glow::CULL_FACE);
            gl.depth_mask(false);
            gl.depth_func(glow::LEQUAL);
            gl.enable(glow::BLEND);
            gl.blend_func_separate(glow::ONE, glow::ONE_MINUS_SRC_ALPHA, glow::ZERO, glow::ONE);
        }
        let mut casters = gpu.casters.borrow_mut();
        for d in opaque {
            if !casts(frame.casters, light, d) {
                continue;
            }
            let Some(caster) = gpu.caster(&gl, &self.caps, &mut casters, scene, d.node, d.mesh, d.primitive, &d.joints) else { continue };
            pass.program.set_mat4("u_model", &d.world.to_cols_array());
            caster.draw(&gl, d.world.inverse() * light.world, d.world.determinant() < 0.0, Counting::ZFail);
        }
        unsafe {
            gl.disable(glow::BLEND);
            gl.depth_mask(true);
            gl.enable(glow::CULL_FACE);
        }
        Ok(())
    }

    /// The stencil view: one translucent fill per count, tested with stencil EQUAL.
    fn stencil_counts(&mut self) {
        let gl = self.gl.clone();
        let fs = self.fullscreen.as_ref().unwrap();
        // Counts 1..6 in distinct colours; 7 and more (and wrapped negatives) in white.
        const PALETTE: [[f32; 3]; 7] =
            [[0.2, 0.4, 1.0], [0.1, 0.9, 0.3], [1.0, 0.9, 0.1], [1.0, 0.5, 0.0], [1.0, 0.1, 0.1], [0.9, 0.1, 0.9], [1.0, 1.0, 1.0]];
        unsafe {
            gl.disable(glow::SCISSOR_TEST);
            gl.disable(glow::DEPTH_TEST);
            gl.enable(glow::STENCIL_TEST);
            gl.stencil_op(glow::KEEP, glow::KEEP, glow::KEEP);
            gl.enable(glow::BLEND);
            gl.blend_func_separate(glow::SRC_ALPHA, glow::ONE_MINUS_SRC_ALPHA, glow::ZERO, glow::ONE);
        }
        fs.flat.use_program();
        for (i, c) in PALETTE.iter().enumerate() {
            let count = i as i32 + 1;
            unsafe {
                if count < 7 {
                    gl.stencil_func(glow::EQUAL, count, 0xFF);
                } else {
                    // ref <= stored: 7 and above.
                    gl.stencil_func(glow::LEQUAL, count, 0xFF);
                }
            }
            fs.flat.set_vec4("u_color", [c[0], c[1], c[2], 0.65]);
            fs.draw(&gl);
        }
        unsafe {
            gl.disable(glow::BLEND);
            gl.disable(glow::STENCIL_TEST);
            gl.enable(glow::DEPTH_TEST);
        }
    }

    /// Accumulation target to output: exposure, sRGB, background.
    fn resolve(&mut self, frame: &FrameSettings, exposure: f32) {
        let gl = self.gl.clone();
        self.output.as_ref().unwrap().bind();
        let fs = self.fullscreen.as_ref().unwrap();
        unsafe {
            gl.disable(glow::SCISSOR_TEST);
            gl.disable(glow::STENCIL_TEST);
            gl.disable(glow::DEPTH_TEST);
            gl.disable(glow::BLEND);
            gl.disable(glow::CULL_FACE);
        }
        fs.resolve.use_program();
        self.accum.as_ref().unwrap().color.bind(0);
        fs.resolve.set_i32("u_scene", 0);
        fs.resolve.set_vec2("u_size", [frame.width as f32, frame.height as f32]);
        fs.resolve.set_f32("u_exposure", exposure);
        fs.resolve.set_vec4("u_background", frame.background);
        fs.draw(&gl);
        unsafe {
            gl.enable(glow::DEPTH_TEST);
            gl.enable(glow::CULL_FACE);
        }
    }

    /// The eye and the near-plane rectangle around it, for the z-fail test.
    fn eye_sphere(&self, frame: &FrameSettings) -> Sphere {
        let aspect = frame.width as f32 / frame.height as f32;
        let radius = match frame.camera.projection {
            kiln_scene::Projection::Perspective { fov_y, near } => {
                let h = near * (fov_y * 0.5).tan();
                (near * near + h * h * (1.0 + aspect * aspect)).sqrt()
            }
            kiln_scene::Projection::Orthographic { ymag, near, .. } => (near * near + ymag * ymag * (1.0 + aspect * aspect)).sqrt(),
        };
        Sphere { center: frame.camera.eye(), radius: radius * 1.01 }
    }

    /// The scene's lights in `--light N` order, with their reach and screen scissor.
    fn frame_lights(&mut self, scene: &Scene, frame: &FrameSettings) -> Vec<FrameLight> {
        let aspect = frame.width as f32 / frame.height as f32;
        let view_proj = frame.camera.projection.matrix(aspect) * frame.camera.view;
        // Half an 8-bit step of outgoing radiance at the chosen exposure, as irradiance.
        let threshold = 0.5 / 255.0 * std::f32::consts::PI / 2f32.powf(frame.exposure_ev);
        scene
            .light_instances()
            .iter()
            .map(|li| {
                let l = &scene.lights[li.light];
                let to_light = -li.direction;
                let c = l.color * l.intensity;
                let (world, reach) = match l.kind {
                    LightKind::Directional => (to_light.extend(0.0), f32::INFINITY),
                    _ => (li.position.extend(1.0), light_cutoff_distance(c.max_element(), l.range, l.attenuation, threshold)),
                };
                let (cos_outer, cos_inner) = match l.kind {
                    LightKind::Spot { inner_cone, outer_cone } => (outer_cone.cos(), inner_cone.cos()),
                    _ => (-2.0, 1.0),
                };
                let [kc, kl, kq] = l.attenuation.unwrap_or([0.0; 3]);
                let p = if world.w == 0.0 { to_light } else { li.position };
                let packed = [
                    p.x,
                    p.y,
                    p.z,
                    world.w,
                    c.x,
                    c.y,
                    c.z,
                    l.range.unwrap_or(0.0),
                    to_light.x,
                    to_light.y,
                    to_light.z,
                    cos_outer,
                    kc,
                    kl,
                    kq,
                    cos_inner,
                ];
                let scissor = light_scissor(&view_proj, &frame.camera.view, li.position, reach, frame.width, frame.height);
                FrameLight { mode: l.mode, world, packed, color: l.color, reach, scissor }
            })
            .collect()
    }

    /// Draws surfaces with one pass set-up. `depth` says how depth and stencil are used.
    #[allow(clippy::too_many_arguments)]
    fn draw_surfaces(
        &mut self,
        scene: &Scene,
        gpu: &GpuScene,
        k: &PassConstants,
        draws: &[&Draw],
        pass: SurfacePass,
        depth: DepthMode,
    ) -> Result<(), RenderError> {
        let gl = self.gl.clone();
        unsafe {
            match depth {
                DepthMode::Write => {
                    gl.disable(glow::BLEND);
                    gl.depth_mask(true);
                    gl.depth_func(glow::LEQUAL);
                    gl.disable(glow::STENCIL_TEST);
                }
                DepthMode::EqualAdditive { stencil } => {
                    gl.enable(glow::BLEND);
                    gl.blend_func_separate(glow::ONE, glow::ONE, glow::ZERO, glow::ONE);
                    gl.depth_mask(false);
                    gl.depth_func(glow::EQUAL);
                    if stencil {
                        gl.enable(glow::STENCIL_TEST);
                        gl.stencil_func(glow::EQUAL, 0, 0xFF);
                        gl.stencil_op(glow::KEEP, glow::KEEP, glow::KEEP);
                    } else {
                        gl.disable(glow::STENCIL_TEST);
                    }
                }
                DepthMode::EqualSubtractShadowed => {
                    gl.enable(glow::BLEND);
                    gl.blend_equation(glow::FUNC_REVERSE_SUBTRACT);
                    gl.blend_func_separate(glow::ONE, glow::ONE, glow::ZERO, glow::ONE);
                    gl.depth_mask(false);
                    gl.depth_func(glow::EQUAL);
                    gl.enable(glow::STENCIL_TEST);
                    gl.stencil_func(glow::NOTEQUAL, 0, 0xFF);
                    gl.stencil_op(glow::KEEP, glow::KEEP, glow::KEEP);
                }
                DepthMode::EqualUnshadowed => {
                    gl.disable(glow::BLEND);
                    gl.depth_mask(false);
                    gl.depth_func(glow::EQUAL);
                    gl.enable(glow::STENCIL_TEST);
                    gl.stencil_func(glow::EQUAL, 0, 0xFF);
                    gl.stencil_op(glow::KEEP, glow::KEEP, glow::KEEP);
                }
                DepthMode::Blend { premultiplied } => {
                    gl.enable(glow::BLEND);
                    let src = if premultiplied { glow::ONE } else { glow::SRC_ALPHA };
                    gl.blend_func_separate(src, glow::ONE_MINUS_SRC_ALPHA, glow::ONE, glow::ONE_MINUS_SRC_ALPHA);
                    gl.depth_mask(false);
                    gl.depth_func(glow::LEQUAL);
                    gl.disable(glow::STENCIL_TEST);
                }
            }
        }
        let per_pixel = if pass.light_pass { true } else { self.lights_per_pixel() };
        for d in draws {
            // Where this surface's light comes from in this pass; `None` skips it.
            let Some(source) = self.surface_source(gpu, &pass, d, k.dynamic_lighting) else { continue };
            let material = d.prim.material.map(|m| scene.materials[m].clone()).unwrap_or_default();
            let emissive_map = self.emissive_map(&material);
            let skin_influences = if d.joints.is_empty() { 0 } else { d.prim.skin_influences };
            let mut base_uv1 = material.base_color_texture.is_some_and(|t| t.tex_coord == 1);
            if base_uv1 && skin_influences > 4 {
                // Eight influences use the second UV set's attribute slot.
                self.warn("a skinned primitive with eight influences cannot read TEXCOORD_1; it reads TEXCOORD_0".into());
                base_uv1 = false;
            }
            let variant = BaseVariant {
                view: pass.view,
                alpha: d.alpha,
                fog: match k.fog {
                    None => FogMode::Off,
                    Some(Fog::Linear { .. }) => FogMode::Linear,
                    Some(Fog::Exponential { .. }) => FogMode::Exponential,
                },
                lights: source.light_model && !pass.lights.is_empty() && pass.view == BaseView::Final,
                light_pass: pass.light_pass,
                output_linear: pass.output_linear && pass.view == BaseView::Final,
                lights_per_pixel: per_pixel && source.per_pixel,
                base_texture: material.base_color_texture.is_some(),
                base_uv1,
                base_uv_transform: material.base_color_texture.is_some_and(|t| t.transform.is_some()),
                emissive_texture: emissive_map.is_some() && pass.view == BaseView::Final,
                skin_influences,
                skin_textbook: skin_influences > 1 && self.skinning_textbook,
                palette_joints: if skin_influences > 0 { self.palette_joints } else { 0 },
                prebaked: source.prebaked,
                prebaked_direction: source.direction.is_some(),
                extra_layers: source.extra.len() as u8,
            };
            let program = self.base.program(&gl, variant)?;
            program.use_program();
            program.set_mat4("u_model", &d.world.to_cols_array());
            let normal = Mat3::from_mat4(d.world).inverse().transpose();
            program.set_mat3("u_normalMatrix", &normal.to_cols_array());
            program.set_mat4("u_viewProjection", &k.view_proj.to_cols_array());
            program.set_vec3("u_eye", k.eye.to_array());
            program.set_vec3("u_viewAxis", k.axis.to_array());
            program.set_vec4("u_baseColorFactor", material.base_color.to_array());
            program.set_vec3("u_emissive", material.emissive.to_array());
            program.set_f32("u_alphaCutoff", if let AlphaMode::Mask(c) = material.alpha_mode { c } else { 0.5 });
            program.set_f32("u_exposure", k.exposure);
            program.set_vec2("u_depthRange", [k.depth_range.0, k.depth_range.1]);
            program.set_vec3("u_ambient", k.ambient.to_array());
            program.set_vec4("u_flatColor", pass.flat_color);
            program.set_f32("u_headlight", k.headlight);
            if variant.lights {
                program.set_i32("u_lightCount", (pass.lights.len() / 16) as i32);
                program.set_vec4_array("u_lights", pass.lights);
            }
            match k.fog {
                Some(Fog::Linear { start, end, color }) => {
                    program.set_vec3("u_fogParams", [start, end, 0.0]);
                    program.set_vec3("u_fogColor", color.to_array());
                }
                Some(Fog::Exponential { density, color }) => {
                    program.set_vec3("u_fogParams", [0.0, 0.0, density]);
                    program.set_vec3("u_fogColor", color.to_array());
                }
                None => {}
            }
            match material.base_color_texture {
                Some(t) => gpu.textures[t.texture].bind(0),
                None => gpu.white.bind(0),
            }
            program.set_i32("u_baseColorTexture", 0);
            if let (Some(t), true) = (emissive_map, variant.emissive_texture) {
                gpu.textures[t].bind(1);
                program.set_i32("u_emissiveTexture", 1);
            }
            if let Some((texture, range)) = source.texture {
                texture.bind(2);
                program.set_i32("u_lightmap", 2);
                program.set_f32("u_lightmapRange", range);
                match source.placement {
                    Placement::Lightmap(so) => program.set_vec4("u_lightmapScaleOffset", so.to_array()),
                    Placement::World(projection) => program.set_mat4("u_worldMapProjection", &projection.to_cols_array()),
                }
            }
            if let Some(light) = source.direction {
                program.set_vec4("u_directionLight", light.to_array());
            }
            for (k, texture) in source.extra.iter().enumerate() {
                texture.bind(3 + k as u32);
                program.set_i32(&format!("u_layer{}", k + 1), 3 + k as i32);
            }
            if let Some(m) = material.base_color_texture.and_then(|t| t.transform) {
                program.set_mat3("u_baseUVTransform", &m.to_cols_array());
            }
            unsafe {
                if material.double_sided {
                    gl.disable(glow::CULL_FACE);
                } else {
                    gl.enable(glow::CULL_FACE);
                    gl.cull_face(glow::BACK);
                }
                // A mirroring transform turns counter-clockwise faces clockwise (glTF 3.7.4).
                gl.front_face(if d.world.determinant() < 0.0 { glow::CW } else { glow::CCW });
            }
            draw_primitive(&gl, d.prim, program, &d.joints);
        }
        unsafe {
            gl.front_face(glow::CCW);
            gl.blend_equation(glow::FUNC_ADD);
        }
        Ok(())
    }

    /// How one draw is lit in one pass: its prebaked texture and placement, whether the
    /// light model runs, or `None` to skip it (its light is already in another layer).
    fn surface_source<'g>(&self, gpu: &'g GpuScene, pass: &SurfacePass, d: &Draw, mode: DynamicLighting) -> Option<SurfaceSource<'g>> {
        let plain = SurfaceSource {
            prebaked: Prebaked::None,
            texture: None,
            extra: Vec::new(),
            placement: Placement::Lightmap(Vec4::ZERO),
            direction: None,
            light_model: true,
            per_pixel: true,
        };
        let lm = gpu.lightmaps.as_ref();
        let lightmapped = lm.and_then(|l| if d.joints.is_empty() { l.instances.get(&d.node).copied() } else { None });
        let world = |tex: Option<&'g kiln_gl::Texture2D>| {
            let l = lm?;
            let (_, projection) = l.world_map.as_ref()?;
            Some(SurfaceSource {
                prebaked: Prebaked::WorldMap,
                texture: Some((tex?, l.range)),
                extra: Vec::new(),
                placement: Placement::World(*projection),
                direction: None,
                light_model: false,
                per_pixel: true,
            })
        };
        if pass.view == BaseView::Lightmap {
            let l = lm?;
            return match lightmapped {
                Some((page, so)) => Some(SurfaceSource {
                    prebaked: Prebaked::Lightmap,
                    texture: Some((&l.total[page], l.total_range)),
                    placement: Placement::Lightmap(so),
                    ..plain
                }),
                None => Some(world(l.world_map.as_ref().map(|w| &w.0)).unwrap_or(SurfaceSource { light_model: false, ..plain })),
            };
        }
        match pass.baked {
            None => Some(plain),
            Some(BakedSource::Subtract { number }) => {
                let l = lm?;
                let (page, so) = lightmapped?;
                let pages = l.light_pages.get(&number)?;
                Some(SurfaceSource {
                    prebaked: Prebaked::Lightmap,
                    texture: Some((&pages[page], l.range)),
                    placement: Placement::Lightmap(so),
                    light_model: false,
                    ..plain
                })
            }
            Some(BakedSource::Base { mixed }) => {
                let l = lm?;
                match lightmapped {
                    Some((page, so)) => {
                        let extra = mixed.iter().filter_map(|n| l.light_pages.get(n).map(|p| &p[page])).collect();
                        Some(SurfaceSource {
                            prebaked: Prebaked::Lightmap,
                            texture: Some((&l.baked_pages[page], l.range)),
                            extra,
                            placement: Placement::Lightmap(so),
                            light_model: false,
                            ..plain
                        })
                    }
                    None if mode == DynamicLighting::World => world(l.world_map.as_ref().map(|w| &w.0)),
                    // The other modes light dynamic surfaces light by light.
                    None => Some(SurfaceSource { light_model: false, ..plain }),
                }
            }
            Some(BakedSource::Light { number, world: light, statics }) => {
                let l = lm?;
                match lightmapped {
                    Some((page, so)) if statics => {
                        let pages = l.light_pages.get(&number)?;
                        Some(SurfaceSource {
                            prebaked: Prebaked::Lightmap,
                            texture: Some((&pages[page], l.range)),
                            placement: Placement::Lightmap(so),
                            light_model: false,
                            ..plain
                        })
                    }
                    Some(_) => None,
                    None => match mode {
                        // The single map already holds every baked light.
                        DynamicLighting::World => None,
                        DynamicLighting::WorldDirectional => {
                            let s = world(l.light_world_maps.get(&number))?;
                            Some(SurfaceSource { direction: Some(light), ..s })
                        }
                        DynamicLighting::Vertex => Some(SurfaceSource { per_pixel: false, ..plain }),
                        DynamicLighting::Pixel => Some(plain),
                    },
                }
            }
        }
    }

    /// The emissive texture to bind, if it can share the base colour's UVs (one varying
    /// between them keeps the GLES2 varying budget for later passes).
    fn emissive_map(&mut self, m: &kiln_scene::Material) -> Option<usize> {
        let e = m.emissive_texture?;
        let base = m.base_color_texture.map(|b| (b.tex_coord, b.transform)).unwrap_or((0, None));
        if (e.tex_coord, e.transform) == base {
            Some(e.texture)
        } else {
            self.warn(format!(
                "material {:?}: its emissive texture uses other UVs than its base colour; drawing the emissive factor alone",
                m.name.as_deref().unwrap_or("(unnamed)")
            ));
            None
        }
    }
}

/// How one draw takes its light in one pass (see `Renderer::surface_source`).
struct SurfaceSource<'g> {
    prebaked: Prebaked,
    /// The RGBM texture and its range.
    texture: Option<(&'g kiln_gl::Texture2D, f32)>,
    /// Further layers with the same placement and range, summed with it.
    extra: Vec<&'g kiln_gl::Texture2D>,
    placement: Placement,
    /// The light whose direction factor multiplies the prebaked light.
    direction: Option<Vec4>,
    /// Evaluate the pass's packed lights with the OpenGL light model.
    light_model: bool,
    per_pixel: bool,
}

#[derive(Clone, Copy)]
enum Placement {
    Lightmap(Vec4),
    World(Mat4),
}

/// How a surface pass uses depth, stencil and blending.
#[derive(Clone, Copy, Debug, PartialEq)]
enum DepthMode {
    /// Opaque: depth test and write, no blending.
    Write,
    /// The talk's light pass: depth EQUAL, no depth writes, additive, stencil EQUAL 0 if `stencil`.
    EqualAdditive { stencil: bool },
    /// Depth EQUAL and stencil EQUAL 0, replacing colour (the shadow-mask view).
    EqualUnshadowed,
    /// Depth EQUAL, stencil NOT EQUAL 0, subtracting: a mixed light's layer leaves the
    /// pixels in its dynamic shadows.
    EqualSubtractShadowed,
    /// Blended surfaces over what is there, depth tested, not written.
    Blend { premultiplied: bool },
}

/// Does this draw cast a volume for this light in this frame?
fn casts(filter: Casters, light: &FrameLight, d: &Draw) -> bool {
    (filter == Casters::All || d.dynamic) && within_reach(light, &d.sphere)
}

fn within_reach(light: &FrameLight, caster: &Sphere) -> bool {
    light.world.w == 0.0 || (caster.center - light.world.truncate()).length() <= light.reach + caster.radius
}

/// Every primitive of every instance, sorted: opaque front to back (early depth rejection),
/// blended back to front (correct compositing); the sort is stable so ties keep node order.
fn collect_draws<'a>(scene: &Scene, gpu: &'a GpuScene, view: View, eye: Vec3, axis: Vec3) -> Vec<Draw<'a>> {
    let mut draws = Vec::new();
    let dynamic = scene.dynamic_nodes();
    for inst in scene.mesh_instances() {
        let joints = std::rc::Rc::new(if inst.skin.is_some() { kiln_anim::joint_matrices(scene, inst.node) } else { Vec::new() });
        for (pi, prim) in gpu.meshes[inst.mesh].iter().enumerate() {
            let source = &scene.meshes[inst.mesh].primitives[pi];
            let material = scene.material_of(source);
            let alpha = match material.alpha_mode {
                AlphaMode::Opaque => AlphaKind::Opaque,
                AlphaMode::Mask(_) => AlphaKind::Mask,
                AlphaMode::Blend if view.is_data() => AlphaKind::Opaque,
                AlphaMode::Blend => AlphaKind::Blend,
            };
            // Skinned bounds follow the pose (from the joints' reach of the bind bounds).
            let bounds =
                if joints.is_empty() { prim.bounds.transformed(&inst.world) } else { skinned_world_bounds(source, &joints, &inst.world) };
            let center = bounds.center();
            draws.push(Draw {
                prim,
                world: inst.world,
                joints: joints.clone(),
                depth: (center - eye).dot(axis),
                alpha,
                node: inst.node,
                mesh: inst.mesh,
                primitive: pi,
                sphere: Sphere { center, radius: bounds.radius() },
                dynamic: dynamic[inst.node],
            });
        }
    }
    draws.sort_by(|a, b| {
        let (ab, bb) = (a.alpha == AlphaKind::Blend, b.alpha == AlphaKind::Blend);
        ab.cmp(&bb).then_with(|| if ab { b.depth.total_cmp(&a.depth) } else { a.depth.total_cmp(&b.depth) })
    });
    draws
}

/// World bounds of a skinned primitive in its pose: the bind box through every joint matrix
/// its vertices use (conservative, and cheap next to skinning every vertex).
fn skinned_world_bounds(p: &kiln_scene::Primitive, joints: &[Mat4], world: &Mat4) -> kiln_scene::Aabb {
    let Some(inf) = &p.influences else { return p.bounds.transformed(world) };
    let mut used = vec![false; joints.len()];
    for (j, w) in inf.joints.iter().zip(&inf.weights) {
        if *w > 0.0 && (*j as usize) < used.len() {
            used[*j as usize] = true;
        }
    }
    let mut b = kiln_scene::Aabb::EMPTY;
    for (j, m) in joints.iter().enumerate() {
        if used[j] {
            b = b.union(&p.bounds.transformed(&(*world * *m)));
        }
    }
    b
}

/// Default depth-view range: the scene box's nearest and farthest corner along the view axis.
fn scene_depth_range(scene: &Scene, eye: Vec3, axis: Vec3, near: f32) -> (f32, f32) {
    let b = kiln_anim::skinned_bounds(scene);
    if b.is_empty() {
        return (near, near + 1.0);
    }
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        );
        let d = (c - eye).dot(axis);
        lo = lo.min(d);
        hi = hi.max(d);
    }
    let lo = lo.max(near);
    (lo, hi.max(lo + 1e-6))
}

/// Binds a primitive's attribute streams (constants for the ones it lacks), each batch's joint
/// palette when skinned, and draws it.
fn draw_primitive(gl: &Gl, prim: &GpuPrimitive, program: &kiln_gl::Program, joints: &[Mat4]) {
    // Values a missing attribute reads: white vertex colour, zero UVs and tangents.
    let defaults: [(u32, [f32; 4]); 4] = [
        (attributes::UV0, [0.0; 4]),
        (attributes::UV1, [0.0; 4]),
        (attributes::COLOR, [1.0; 4]),
        (attributes::TANGENT, [0.0, 0.0, 0.0, 1.0]),
    ];
    let mut rows: Vec<f32> = Vec::new();
    for batch in &prim.batches {
        if !joints.is_empty() && !batch.palette.is_empty() {
            // Three rows of each joint's affine matrix (the shader's u_joints layout).
            rows.clear();
            for &j in &batch.palette {
                let m = joints[j as usize].transpose();
                rows.extend_from_slice(&m.x_axis.to_array());
                rows.extend_from_slice(&m.y_axis.to_array());
                rows.extend_from_slice(&m.z_axis.to_array());
            }
            program.set_vec4_array("u_joints[0]", &rows);
        }
        unsafe {
            for (loc, value) in defaults {
                gl.disable_vertex_attrib_array(loc);
                gl.vertex_attrib_4_f32(loc, value[0], value[1], value[2], value[3]);
            }
            for (loc, buffer, n) in &batch.attributes {
                buffer.bind();
                gl.enable_vertex_attrib_array(*loc);
                gl.vertex_attrib_pointer_f32(*loc, *n, glow::FLOAT, false, 0, 0);
            }
            batch.indices.bind();
            gl.draw_elements(glow::TRIANGLES, batch.index_count, batch.index_type, 0);
        }
    }
}
