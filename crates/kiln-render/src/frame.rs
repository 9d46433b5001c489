//! The frame: what the renderer draws, in which order, into which target.

use crate::gpu_scene::{GpuPrimitive, GpuScene};
use crate::passes::base::{AlphaKind, BasePass, BaseVariant, FogMode};
use crate::passes::attributes;
use glam::{Mat3, Mat4, Vec3};
use kiln_gl::glow::{self, HasContext};
use kiln_gl::{Capabilities, Gl, GlError, HeadlessContext, RenderTarget};
use kiln_scene::{AlphaMode, Camera, LightKind, Scene};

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
    /// The lit, shaded image (sRGB-encoded, exposure applied).
    Final,
    /// Base colour times vertex colour and texture (sRGB-encoded).
    Albedo,
    /// World-space shading normal as n * 0.5 + 0.5, not sRGB-encoded.
    Normals,
    /// View-axis depth mapped linearly over the depth range, not sRGB-encoded.
    Depth,
}

impl View {
    pub const BASE_VIEWS: [View; 4] = [View::Final, View::Albedo, View::Normals, View::Depth];

    pub(crate) fn shader_value(self) -> &'static str {
        match self {
            View::Final => "VIEW_FINAL",
            View::Albedo => "VIEW_ALBEDO",
            View::Normals => "VIEW_NORMALS",
            View::Depth => "VIEW_DEPTH",
        }
    }

    /// Views that carry data rather than colour: no blending, no sRGB.
    pub fn is_data(self) -> bool {
        matches!(self, View::Normals | View::Depth)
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
            _ => return Err(format!("unknown view {s:?} (expected final, albedo, normals or depth)")),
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
        }
    }
}

/// Draws scenes. Owns the programs and the offscreen target; one per GL context.
pub struct Renderer {
    gl: Gl,
    pub caps: Capabilities,
    /// Joints per palette batch, from the queried vertex uniform budget.
    pub palette_joints: u16,
    /// Skin with the talk's textbook loop instead of the unrolled shaders (for comparison).
    pub skinning_textbook: bool,
    base: BasePass,
    target: Option<RenderTarget>,
    pub warnings: Vec<String>,
}

struct Draw<'a> {
    prim: &'a GpuPrimitive,
    world: Mat4,
    /// Mesh-space joint matrices of the instance's skin (empty when not skinned).
    joints: std::rc::Rc<Vec<Mat4>>,
    depth: f32,
    alpha: AlphaKind,
}

impl Renderer {
    pub fn new(gl: Gl, caps: Capabilities) -> Self {
        let palette_joints = palette_joints_for(caps.max_vertex_uniform_vectors);
        Self { gl, caps, palette_joints, skinning_textbook: false, base: BasePass::default(), target: None, warnings: Vec::new() }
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
    /// fragment vectors, so per-pixel is used only where the queried budget holds them.
    pub fn lights_per_pixel(&self) -> bool {
        self.caps.max_fragment_uniform_vectors as usize >= MAX_BASE_LIGHTS * 4 + 12
    }

    /// Renders one frame and returns RGBA8 pixels, row 0 at the top.
    pub fn render(&mut self, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings) -> Result<Vec<u8>, RenderError> {
        let needs_new = self.target.as_ref().is_none_or(|t| t.width != frame.width || t.height != frame.height);
        if needs_new {
            self.target = Some(RenderTarget::new(&self.gl, &self.caps, frame.width, frame.height)?);
        }
        self.target.as_ref().unwrap().bind();
        let lights = self.light_uniforms(scene);
        let gl = self.gl.clone();
        let bg = frame.background;
        unsafe {
            gl.depth_mask(true);
            gl.color_mask(true, true, true, true);
            gl.clear_color(bg[0], bg[1], bg[2], bg[3]);
            gl.clear_depth_f32(1.0);
            gl.clear_stencil(0);
            gl.clear(glow::COLOR_BUFFER_BIT | glow::DEPTH_BUFFER_BIT | glow::STENCIL_BUFFER_BIT);
            gl.enable(glow::DEPTH_TEST);
            // LEQUAL: w = 0 points land exactly on depth 1 with the infinite projection.
            gl.depth_func(glow::LEQUAL);
        }
        let aspect = frame.width as f32 / frame.height as f32;
        let view_proj = frame.camera.projection.matrix(aspect) * frame.camera.view;
        let eye = frame.camera.eye();
        let axis = frame.camera.forward();
        // Only the depth view needs the range; posed bounds cost a CPU skinning pass.
        let depth_range = match (frame.view, frame.depth_range) {
            (_, Some(r)) => r,
            (View::Depth, None) => scene_depth_range(scene, eye, axis, frame.camera.projection.near()),
            _ => (0.0, 1.0),
        };

        let mut draws: Vec<Draw> = Vec::new();
        for inst in scene.mesh_instances() {
            let joints = std::rc::Rc::new(if inst.skin.is_some() { kiln_anim::joint_matrices(scene, inst.node) } else { Vec::new() });
            for (pi, prim) in gpu.meshes[inst.mesh].iter().enumerate() {
                let material = scene.material_of(&scene.meshes[inst.mesh].primitives[pi]);
                let alpha = match material.alpha_mode {
                    AlphaMode::Opaque => AlphaKind::Opaque,
                    AlphaMode::Mask(_) => AlphaKind::Mask,
                    AlphaMode::Blend if frame.view.is_data() => AlphaKind::Opaque,
                    AlphaMode::Blend => AlphaKind::Blend,
                };
                let center = inst.world.transform_point3(prim.bounds.center());
                draws.push(Draw { prim, world: inst.world, joints: joints.clone(), depth: (center - eye).dot(axis), alpha });
            }
        }
        // Opaque front to back (early depth rejection), blended back to front (correct
        // compositing); the sort is stable so equal depths keep node order.
        draws.sort_by(|a, b| {
            let (ab, bb) = (a.alpha == AlphaKind::Blend, b.alpha == AlphaKind::Blend);
            ab.cmp(&bb).then_with(|| {
                if ab { b.depth.total_cmp(&a.depth) } else { a.depth.total_cmp(&b.depth) }
            })
        });

        let per_pixel = self.lights_per_pixel();
        for d in &draws {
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
                view: frame.view,
                alpha: d.alpha,
                fog: match frame.fog {
                    None => FogMode::Off,
                    Some(Fog::Linear { .. }) => FogMode::Linear,
                    Some(Fog::Exponential { .. }) => FogMode::Exponential,
                },
                lights: !lights.is_empty(),
                lights_per_pixel: per_pixel,
                base_uv1,
                base_uv_transform: material.base_color_texture.is_some_and(|t| t.transform.is_some()),
                emissive_texture: emissive_map.is_some(),
                skin_influences,
                skin_textbook: skin_influences > 1 && self.skinning_textbook,
                palette_joints: if skin_influences > 0 { self.palette_joints } else { 0 },
            };
            let program = self.base.program(&gl, variant)?;
            program.use_program();
            program.set_mat4("u_model", &d.world.to_cols_array());
            let normal = Mat3::from_mat4(d.world).inverse().transpose();
            program.set_mat3("u_normalMatrix", &normal.to_cols_array());
            program.set_mat4("u_viewProjection", &view_proj.to_cols_array());
            program.set_vec3("u_eye", eye.to_array());
            program.set_vec3("u_viewAxis", axis.to_array());
            program.set_vec4("u_baseColorFactor", material.base_color.to_array());
            program.set_vec3("u_emissive", material.emissive.to_array());
            program.set_f32("u_alphaCutoff", if let AlphaMode::Mask(c) = material.alpha_mode { c } else { 0.5 });
            program.set_f32("u_exposure", 2f32.powf(frame.exposure_ev));
            program.set_vec2("u_depthRange", [depth_range.0, depth_range.1]);
            program.set_vec3("u_ambient", frame.ambient.to_array());
            if !lights.is_empty() {
                program.set_i32("u_lightCount", (lights.len() / 16) as i32);
                program.set_vec4_array("u_lights", &lights);
            }
            match frame.fog {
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
            if let Some(t) = emissive_map {
                gpu.textures[t].bind(1);
                program.set_i32("u_emissiveTexture", 1);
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
                if d.alpha == AlphaKind::Blend {
                    gl.enable(glow::BLEND);
                    gl.blend_func_separate(glow::SRC_ALPHA, glow::ONE_MINUS_SRC_ALPHA, glow::ONE, glow::ONE_MINUS_SRC_ALPHA);
                    gl.depth_mask(false);
                } else {
                    gl.disable(glow::BLEND);
                    gl.depth_mask(true);
                }
            }
            draw_primitive(&gl, d.prim, program, &d.joints);
        }
        unsafe {
            gl.disable(glow::BLEND);
            gl.depth_mask(true);
        }
        Ok(self.target.as_ref().unwrap().read_rgba8())
    }

    fn warn(&mut self, w: String) {
        if !self.warnings.contains(&w) {
            self.warnings.push(w);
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
            let w = format!(
                "material {:?}: its emissive texture uses other UVs than its base colour; drawing the emissive factor alone",
                m.name.as_deref().unwrap_or("(unnamed)")
            );
            if !self.warnings.contains(&w) {
                self.warnings.push(w);
            }
            None
        }
    }

    /// The scene's lights packed as `shaders/lights.glsl` expects, at most [`MAX_BASE_LIGHTS`].
    fn light_uniforms(&mut self, scene: &Scene) -> Vec<f32> {
        let instances = scene.light_instances();
        if instances.len() > MAX_BASE_LIGHTS {
            let w = format!("the scene has {} lights; the single-pass path draws the first {MAX_BASE_LIGHTS}", instances.len());
            if !self.warnings.contains(&w) {
                self.warnings.push(w);
            }
        }
        let mut out = Vec::new();
        for li in instances.iter().take(MAX_BASE_LIGHTS) {
            let l = &scene.lights[li.light];
            let to_light = -li.direction;
            let (pos, w) = match l.kind {
                LightKind::Directional => (to_light, 0.0),
                _ => (li.position, 1.0),
            };
            let (cos_outer, cos_inner) = match l.kind {
                LightKind::Spot { inner_cone, outer_cone } => (outer_cone.cos(), inner_cone.cos()),
                _ => (-2.0, 1.0),
            };
            let [kc, kl, kq] = l.attenuation.unwrap_or([0.0; 3]);
            let c = l.color * l.intensity;
            out.extend_from_slice(&[pos.x, pos.y, pos.z, w]);
            out.extend_from_slice(&[c.x, c.y, c.z, l.range.unwrap_or(0.0)]);
            out.extend_from_slice(&[to_light.x, to_light.y, to_light.z, cos_outer]);
            out.extend_from_slice(&[kc, kl, kq, cos_inner]);
        }
        out
    }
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
