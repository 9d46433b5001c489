//! The surface pass: draws a set of surfaces with one shading (view, lights, prebaked light)
//! and one state (how depth, stencil and blending are used). Every lit, baked, light and
//! debug pass of the frame is this pass with other settings; it owns its programs.

mod source;
mod variant;

pub use variant::SurfaceVariant;

use crate::attributes;
use crate::front::{AlphaKind, Draw, FogMode, FrameCtx, Placement, Prebaked, Shading, SourceSpec, SurfaceMode, SurfaceView};
use crate::gpu_scene::{GpuPrimitive, GpuScene};
use crate::limits::MAX_EXTRA_LAYERS;
use crate::passes::warn_once;
use crate::settings::Fog;
use glam::{Mat3, Mat4};
use kiln_gl::{glow, Cull, Gl, GlError, Program, Rect, RenderState, StateCache};
use kiln_scene::{AlphaMode, Material};
use source::surface_source;
use std::collections::HashMap;

/// The sampler uniforms of the extra lightmap layers (texture units 3 and up).
const LAYER_SAMPLERS: [&str; MAX_EXTRA_LAYERS] = ["u_layer1", "u_layer2", "u_layer3", "u_layer4"];

/// What a surface step draws with: the context, its state cache, the scene's GPU resources
/// and the frame's warnings.
pub struct SurfaceTarget<'t> {
    /// The context.
    pub gl: &'t Gl,
    /// The state cache.
    pub state: &'t mut StateCache,
    /// The scene's buffers, textures and lightmaps.
    pub gpu: &'t GpuScene,
    /// Warnings met while drawing (once each).
    pub warnings: &'t mut Vec<String>,
}

/// One surface step, as the executor hands it to the pass.
pub struct SurfaceJob<'j> {
    /// How to shade.
    pub shading: &'j Shading,
    /// How depth, stencil and blending are used.
    pub mode: SurfaceMode,
    /// The scissor.
    pub scissor: Option<Rect>,
}

/// The surface pass's programs (built on first use) and the choices that select them.
pub struct SurfacePass {
    programs: HashMap<SurfaceVariant, Program>,
    /// Joints per palette batch, from the queried vertex uniform budget.
    pub palette_joints: u16,
    /// Skin with the talk's textbook loop instead of the unrolled shaders (for comparison).
    pub skinning_textbook: bool,
    /// The eight-light base pass evaluates lights per pixel (else per vertex).
    pub base_lights_per_pixel: bool,
}

impl SurfacePass {
    /// A pass with no programs built yet.
    pub fn new(palette_joints: u16) -> Self {
        Self { programs: HashMap::new(), palette_joints, skinning_textbook: false, base_lights_per_pixel: true }
    }

    fn program(&mut self, gl: &Gl, variant: SurfaceVariant) -> Result<&Program, GlError> {
        Ok(match self.programs.entry(variant) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => {
                let src = variant.source();
                e.insert(Program::new(gl, &src.name, &src.vertex, &src.fragment, src.attributes)?)
            }
        })
    }

    /// Draws `draws` as `job` says. Draws whose light this step does not carry are skipped.
    pub fn draw(&mut self, t: SurfaceTarget, ctx: &FrameCtx, job: SurfaceJob, draws: &[&Draw]) -> Result<(), GlError> {
        let mode_state = job.mode.state(job.scissor);
        let packed: Vec<f32> = job.shading.lights.iter().flat_map(|&i| ctx.lights[i].packed).collect();
        let choice = self.choice(ctx);
        for d in draws {
            let Some(source) = surface_source(t.gpu, ctx, job.shading, d) else { continue };
            let prim = &t.gpu.meshes[d.mesh][d.primitive];
            let material = ctx.scene.material_of(&ctx.scene.meshes[d.mesh].primitives[d.primitive]);
            if !takes_light_pass(job.shading, &material) {
                continue;
            }
            let skin_influences = if d.joints.is_empty() { 0 } else { prim.skin_influences };
            let traits = DrawTraits { alpha: d.alpha, skin_influences, tangents: prim.tangents };
            let bits = SourceBits {
                prebaked: source.prebaked,
                direction: source.direction.is_some(),
                extra_layers: source.extra.len() as u8,
                light_model: source.light_model,
                per_pixel: source.per_pixel,
            };
            let variant = choice.variant(job.shading, &bits, traits, &material, t.warnings);
            let program = self.program(t.gl, variant)?;
            program.use_program();
            set_uniforms(ctx, job.shading, program, d, &material);
            if variant.lights {
                program.set_i32("u_lightCount", (packed.len() / 16) as i32);
                program.set_vec4_array("u_lights", &packed);
            }
            bind_textures(t.gpu, program, &material, variant, &source);
            if variant.prebaked == Prebaked::Probes {
                let sh = ctx.probe_light.get(&d.node).copied().unwrap_or_default();
                let flat: Vec<f32> = sh.0.iter().flat_map(|c| c.to_array()).collect();
                program.set_vec3_array("u_sh", &flat);
            }
            t.state.apply(&RenderState {
                cull: if material.double_sided { Cull::Off } else { Cull::Back },
                // A mirroring transform turns counter-clockwise faces clockwise (glTF 3.7.4).
                front_ccw: d.world.determinant() >= 0.0,
                ..mode_state
            });
            draw_primitive(t.gl, d, prim, program);
        }
        Ok(())
    }

    /// The frame-wide choices that, with a draw and its light source, select its program.
    fn choice(&self, ctx: &FrameCtx) -> VariantChoice {
        VariantChoice {
            fog: match ctx.constants.fog {
                None => FogMode::Off,
                Some(Fog::Linear { .. }) => FogMode::Linear,
                Some(Fog::Exponential { .. }) => FogMode::Exponential,
            },
            base_lights_per_pixel: self.base_lights_per_pixel,
            skinning_textbook: self.skinning_textbook,
            palette_joints: self.palette_joints,
        }
    }
}

/// Whether a step draws a material: a light pass adds one light's share, and an unlit
/// material (KHR_materials_unlit) takes none.
pub fn takes_light_pass(shading: &Shading, material: &Material) -> bool {
    !(material.unlit && shading.light_pass && shading.view == SurfaceView::Final)
}

/// What of a draw's light source selects its program.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SourceBits {
    /// The prebaked light it reads.
    pub prebaked: Prebaked,
    /// Times one light's direction factor.
    pub direction: bool,
    /// Layers summed on top of the first.
    pub extra_layers: u8,
    /// The light model evaluates the step's lights.
    pub light_model: bool,
    /// The light model may run per pixel.
    pub per_pixel: bool,
}

impl SourceBits {
    /// The bits of a GL-free source description.
    pub fn of(spec: &SourceSpec) -> Self {
        Self {
            prebaked: spec.prebaked,
            direction: spec.direction.is_some(),
            extra_layers: spec.extra.len() as u8,
            light_model: spec.light_model,
            per_pixel: spec.per_pixel,
        }
    }
}

/// The frame-wide choices that, with a draw and its light source, select its program.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VariantChoice {
    /// The frame's fog.
    pub fog: FogMode,
    /// The eight-light base pass evaluates lights per pixel (the fragment budget holds them).
    pub base_lights_per_pixel: bool,
    /// The textbook skinning loop.
    pub skinning_textbook: bool,
    /// Joints per palette batch.
    pub palette_joints: u16,
}

impl VariantChoice {
    /// The program one draw needs in a step shaded by `shading`.
    pub fn variant(
        &self,
        shading: &Shading,
        source: &SourceBits,
        draw: DrawTraits,
        material: &Material,
        warnings: &mut Vec<String>,
    ) -> SurfaceVariant {
        let skin_influences = draw.skin_influences;
        let mut base_uv1 = material.base_color_texture.is_some_and(|t| t.tex_coord == 1);
        if base_uv1 && skin_influences > 4 {
            // Eight influences use the second UV set's attribute slot.
            warn_once(warnings, "a skinned primitive with eight influences cannot read TEXCOORD_1; it reads TEXCOORD_0".into());
            base_uv1 = false;
        }
        let per_pixel = shading.light_pass || self.base_lights_per_pixel;
        // KHR_materials_unlit: the lit view draws the base colour alone (light passes skip
        // the draw: `takes_light_pass`).
        let unlit = material.unlit && shading.view == SurfaceView::Final;
        let lit = shading.view == SurfaceView::Final && !unlit;
        let source = &if unlit { SourceBits { prebaked: Prebaked::None, direction: false, extra_layers: 0, ..*source } } else { *source };
        let lights = source.light_model && !shading.lights.is_empty() && lit;
        let lights_per_pixel = per_pixel && source.per_pixel && !unlit;
        // The normal map matters where a pixel's own normal is used: the normals view, the
        // per-pixel light model and the headlight (not prebaked light or per-vertex lights).
        let pixel_normal = match shading.view {
            SurfaceView::Normals => true,
            SurfaceView::Final => !unlit && source.prebaked == Prebaked::None && (lights_per_pixel || !lights),
            _ => false,
        };
        let normal_map = pixel_normal && normal_map(material, draw, warnings);
        if normal_map && material.base_color_texture.is_none() {
            // Without a base colour texture the base UVs are the normal map's.
            base_uv1 = material.normal_texture.is_some_and(|t| t.tex_coord == 1);
        }
        SurfaceVariant {
            view: shading.view,
            alpha: draw.alpha,
            fog: self.fog,
            lights,
            light_pass: shading.light_pass,
            output_linear: shading.output_linear && matches!(shading.view, SurfaceView::Final | SurfaceView::Lightmap),
            lights_per_pixel,
            base_texture: material.base_color_texture.is_some(),
            base_uv1,
            base_uv_transform: material.base_color_texture.is_some_and(|t| t.transform.is_some()),
            emissive_texture: emissive_map(material, warnings).is_some() && lit,
            normal_map,
            skin_influences,
            skin_textbook: skin_influences > 1 && self.skinning_textbook,
            palette_joints: if skin_influences > 0 { self.palette_joints } else { 0 },
            prebaked: source.prebaked,
            prebaked_direction: source.direction,
            extra_layers: source.extra_layers,
            unlit,
        }
    }
}

/// What of a draw, besides its material and light, selects its program.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DrawTraits {
    /// Alpha test or blend.
    pub alpha: AlphaKind,
    /// Skinning influences it is drawn with (0: unskinned).
    pub skin_influences: u8,
    /// Its vertex streams carry tangents.
    pub tangents: bool,
}

/// Whether a draw can show its material's normal map, warning once where it has one it
/// cannot show: it reads the base colour's UVs (one varying between them keeps the GLES2
/// budget) and needs tangents, whose attribute eight skinning influences take.
fn normal_map(m: &Material, draw: DrawTraits, warnings: &mut Vec<String>) -> bool {
    let Some(n) = m.normal_texture else { return false };
    let name = m.name.as_deref().unwrap_or("(unnamed)");
    let why = if draw.skin_influences > 4 {
        "its eight skinning influences take the tangents' attribute"
    } else if !draw.tangents {
        "the primitive has no tangents"
    } else if m.base_color_texture.is_some_and(|b| b.tex_coord != n.tex_coord || b.transform.is_some()) {
        "its normal map uses other UVs than its base colour"
    } else {
        return true;
    };
    warn_once(warnings, format!("material {name:?}: {why}; drawing it without the normal map"));
    false
}

/// The per-draw and per-frame uniforms every surface program takes.
fn set_uniforms(ctx: &FrameCtx, shading: &Shading, program: &Program, d: &Draw, material: &Material) {
    let k = &ctx.constants;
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
    program.set_f32("u_toneMap", k.tone_map as u8 as f32);
    program.set_vec2("u_depthRange", [k.depth_range.0, k.depth_range.1]);
    program.set_vec3("u_ambient", k.ambient.to_array());
    program.set_vec4("u_flatColor", shading.flat_color);
    program.set_f32("u_headlight", k.headlight);
    let fog = match k.fog {
        Some(Fog::Linear { start, end, color }) => Some(([start, end, 0.0], color)),
        Some(Fog::Exponential { density, color }) => Some(([0.0, 0.0, density], color)),
        None => None,
    };
    if let Some((params, color)) = fog {
        program.set_vec3("u_fogParams", params);
        program.set_vec3("u_fogColor", color.to_array());
    }
    if let Some(m) = material.base_color_texture.and_then(|t| t.transform) {
        program.set_mat3("u_baseUVTransform", &m.to_cols_array());
    }
}

/// The normal map's texture unit: the last of the eight GLES2 guarantees.
pub const NORMAL_TEXTURE_UNIT: u32 = 3 + MAX_EXTRA_LAYERS as u32;

/// Texture units: 0 base colour, 1 emission, 2 the prebaked light, 3.. its extra layers, then
/// the normal map.
fn bind_textures(gpu: &GpuScene, program: &Program, material: &Material, variant: SurfaceVariant, source: &source::SurfaceSource) {
    let emissive = variant.emissive_texture;
    match material.base_color_texture {
        Some(t) => gpu.textures[t.texture].bind(0),
        None => gpu.white.bind(0),
    }
    program.set_i32("u_baseColorTexture", 0);
    if let (Some(t), true) = (material.emissive_texture, emissive) {
        gpu.textures[t.texture].bind(1);
        program.set_i32("u_emissiveTexture", 1);
    }
    if let Some((texture, range)) = source.texture {
        texture.bind(2);
        program.set_i32("u_lightmap", 2);
        program.set_f32("u_lightmapRange", range);
        match source.placement {
            Placement::Lightmap(so) => program.set_vec4("u_lightmapScaleOffset", so.to_array()),
            Placement::World(projection) => program.set_mat4("u_worldMapProjection", &projection.to_cols_array()),
            Placement::Probes => {}
        }
    }
    if let Some(light) = source.direction {
        program.set_vec4("u_directionLight", light.to_array());
    }
    if let (Some(t), true) = (material.normal_texture, variant.normal_map) {
        gpu.textures[t.texture].bind(NORMAL_TEXTURE_UNIT);
        program.set_i32("u_normalTexture", NORMAL_TEXTURE_UNIT as i32);
        program.set_f32("u_normalScale", material.normal_scale);
    }
    for (k, texture) in source.extra.iter().enumerate() {
        texture.bind(3 + k as u32);
        program.set_i32(LAYER_SAMPLERS[k], 3 + k as i32);
    }
}

/// The emissive texture to bind, if it can share the base colour's UVs (one varying
/// between them keeps the GLES2 varying budget for later passes).
pub fn emissive_map(m: &Material, warnings: &mut Vec<String>) -> Option<usize> {
    let e = m.emissive_texture?;
    let base = m.base_color_texture.map(|b| (b.tex_coord, b.transform)).unwrap_or((0, None));
    if (e.tex_coord, e.transform) == base {
        Some(e.texture)
    } else {
        let name = m.name.as_deref().unwrap_or("(unnamed)");
        warn_once(
            warnings,
            format!("material {name:?}: its emissive texture uses other UVs than its base colour; drawing the emissive factor alone"),
        );
        None
    }
}

/// Binds a primitive's attribute streams (constants for the ones it lacks), each batch's joint
/// palette when skinned, and draws it.
fn draw_primitive(gl: &Gl, d: &Draw, prim: &GpuPrimitive, program: &Program) {
    // Values a missing attribute reads: white vertex colour, zero UVs and tangents.
    let defaults: [(u32, [f32; 4]); 4] = [
        (attributes::UV0, [0.0; 4]),
        (attributes::UV1, [0.0; 4]),
        (attributes::COLOR, [1.0; 4]),
        (attributes::TANGENT, [0.0, 0.0, 0.0, 1.0]),
    ];
    let joints: &[Mat4] = &d.joints;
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
        // SAFETY: the buffers are live GL objects of this context; every attribute pointer
        // reads from offset 0 of a bound buffer holding `n` floats per vertex of the batch,
        // and the index count matches the bound index buffer.
        unsafe {
            use glow::HasContext;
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
