//! The surface pass: draws a set of surfaces with one shading (view, lights, prebaked light)
//! and one state (how depth, stencil and blending are used). Every lit, baked, light and
//! debug pass of the frame is this pass with other settings; it owns its programs.

mod morph;
mod source;
mod units;
mod variant;

pub use units::{texture_units, SurfaceTexture, GLES2_FRAGMENT_UNITS, NORMAL_TEXTURE_UNIT};
pub use variant::{EnvironmentLod, OcclusionMap, SurfaceVariant};

use crate::attributes::{self, MorphLayout};
use crate::front::{AlphaKind, Draw, FogMode, FrameCtx, Placement, Prebaked, Shading, SourceSpec, SurfaceMode, SurfaceView};
use crate::gpu_scene::{GpuPrimitive, GpuScene};
use crate::passes::warn_once;
use crate::settings::Fog;
use glam::{Mat3, Mat4};
use kiln_gl::{glow, Cull, Gl, GlError, Program, Rect, RenderState, StateCache};
use kiln_scene::{AlphaMode, Material, TextureRef};
use source::surface_source;
use std::collections::HashMap;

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
    /// Morphed instances' CPU-rebuilt base streams.
    morph: morph::MorphStreams,
    /// Joints per palette batch, from the queried vertex uniform budget.
    pub palette_joints: u16,
    /// Skin with the talk's textbook loop instead of the unrolled shaders (for comparison).
    pub skinning_textbook: bool,
    /// The eight-light base pass evaluates lights per pixel (else per vertex).
    pub base_lights_per_pixel: bool,
    /// The context's fragment texture units.
    pub texture_units: u32,
    /// How the context lets a reflection probe's level follow roughness.
    pub environment_lod: EnvironmentLod,
}

impl SurfacePass {
    /// A pass with no programs built yet.
    pub fn new(palette_joints: u16) -> Self {
        Self {
            programs: HashMap::new(),
            morph: Default::default(),
            palette_joints,
            skinning_textbook: false,
            base_lights_per_pixel: true,
            texture_units: units::GLES2_FRAGMENT_UNITS,
            environment_lod: EnvironmentLod::Bias,
        }
    }

    fn program<'p>(programs: &'p mut HashMap<SurfaceVariant, Program>, gl: &Gl, variant: SurfaceVariant) -> Result<&'p Program, GlError> {
        Ok(match programs.entry(variant) {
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
            let morphed = self.morph.prepare(t.gl, t.gpu, ctx.scene, d);
            let morph = morphed.as_ref().map_or(MorphLayout::default(), |m| m.layout);
            let traits = DrawTraits { alpha: d.alpha, skin_influences, tangents: prim.tangents, morph };
            let bits = SourceBits {
                prebaked: source.prebaked,
                direction: source.direction.is_some(),
                extra_layers: source.extra.len() as u8,
                fit_layers: source.fit_layers,
                direction_map: source.direction_map.is_some(),
                soft_map: source.soft_map.is_some(),
                directional: source.directional,
                main_layer: source.main_layer,
                light_model: source.light_model,
                per_pixel: source.per_pixel,
                environment: source.reflection.is_some(),
            };
            let variant = choice.variant(job.shading, &bits, traits, &material, t.warnings);
            let program = Self::program(&mut self.programs, t.gl, variant)?;
            program.use_program();
            set_uniforms(ctx, job.shading, program, d, &material);
            if let Some(m) = morphed.as_ref().filter(|m| m.layout.targets > 0) {
                program.set_vec4("u_morphWeights", m.split.uniform());
            }
            if variant.lights {
                program.set_i32("u_lightCount", (packed.len() / 16) as i32);
                program.set_vec4_array("u_lights", &packed);
            }
            bind_textures(t.gpu, program, &material, variant, &source);
            if variant.environment {
                if let Some(r) = &source.reflection {
                    set_environment(program, r);
                }
            }
            if variant.prebaked == Prebaked::Probes {
                let light = ctx.probe_light.get(&d.node).copied().unwrap_or_default();
                let flat = |sh: &kiln_probes::Sh9| sh.0.iter().flat_map(|c| c.to_array()).collect::<Vec<f32>>();
                program.set_vec3_array("u_sh", &flat(&light.a));
                program.set_vec3_array("u_sh2", &flat(&light.b));
                program.set_vec3("u_probeA", light.ends[0].to_array());
                program.set_vec3("u_probeB", light.ends[1].to_array());
            }
            t.state.apply(&RenderState {
                cull: if material.double_sided { Cull::Off } else { Cull::Back },
                // A mirroring transform turns counter-clockwise faces clockwise (glTF 3.7.4).
                front_ccw: d.world.determinant() >= 0.0,
                ..mode_state
            });
            draw_primitive(t.gl, d, prim, program, morphed.as_ref());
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
            texture_units: self.texture_units,
            environment_lod: self.environment_lod,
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
    /// The layers on which the units' fit for a normal map is judged
    /// (`front::SourceSpec::fit_layers`).
    pub fit_layers: u8,
    /// The lightmap has a direction page.
    pub direction_map: bool,
    /// The direction page has a soft direction page beside it.
    pub soft_map: bool,
    /// The lightmap light may turn to a normal map (the file has direction pages).
    pub directional: bool,
    /// The main texture is one light's layer, turned by that light's direction.
    pub main_layer: bool,
    /// The light model evaluates the step's lights.
    pub light_model: bool,
    /// The light model may run per pixel.
    pub per_pixel: bool,
    /// A reflection probe lights its specular (`front::reflection_probe`).
    pub environment: bool,
}

impl SourceBits {
    /// The bits of a GL-free source description.
    pub fn of(spec: &SourceSpec) -> Self {
        Self {
            prebaked: spec.prebaked,
            direction: spec.direction.is_some(),
            extra_layers: spec.extra.len() as u8,
            fit_layers: spec.fit_layers,
            direction_map: spec.direction_map.is_some(),
            soft_map: spec.soft_map.is_some(),
            directional: spec.directional,
            main_layer: matches!(spec.texture, Some(crate::front::PrebakedTexture::Layer { .. })),
            light_model: spec.light_model,
            per_pixel: spec.per_pixel,
            environment: false,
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
    /// The context's fragment texture units (`GL_MAX_TEXTURE_IMAGE_UNITS`): a reflection
    /// probe's cube needs one left free (`units::environment_unit`).
    pub texture_units: u32,
    /// How the cube's level follows roughness ([`EnvironmentLod::of`] the context).
    pub environment_lod: EnvironmentLod,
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
        let per_pixel = shading.light_pass || self.base_lights_per_pixel;
        // KHR_materials_unlit: the lit view draws the base colour alone (light passes skip
        // the draw: `takes_light_pass`).
        let unlit = material.unlit && shading.view == SurfaceView::Final;
        let lit = shading.view == SurfaceView::Final && !unlit;
        // The diffuse-light view reads no emission or metal (its light is the surface's E/pi
        // alone) and no fog.
        let diffuse_light = shading.diffuse_light && shading.view == SurfaceView::Final;
        let source = &if unlit {
            SourceBits {
                prebaked: Prebaked::None,
                direction: false,
                extra_layers: 0,
                fit_layers: 0,
                direction_map: false,
                soft_map: false,
                directional: false,
                main_layer: false,
                environment: false,
                ..*source
            }
        } else {
            *source
        };
        let lights = source.light_model && !shading.lights.is_empty() && lit;
        let lights_per_pixel = per_pixel && source.per_pixel && !unlit;
        // Metal and roughness matter wherever the lit view draws; occlusion only where there
        // is ambient light to darken (unbaked frames' base pass).
        let metal_roughness_texture =
            lit && !diffuse_light && shares_surface_uvs(material, material.metallic_roughness_texture, "metallic-roughness", warnings);
        // The normal map matters where a pixel's own normal is used: the normals view, the
        // per-pixel light model, the headlight, and the lightmaps of a file with direction
        // pages (the baked layer's page, or the light of a light's layer) whose textures fit
        // the eight units (`units::directional_fits`); not per-vertex lights.
        let directional = lit
            && source.prebaked == Prebaked::Lightmap
            && source.directional
            && (source.direction_map || source.main_layer)
            && units::directional_fits(source.fit_layers, metal_roughness_texture);
        let pixel_normal = match shading.view {
            SurfaceView::Normals => true,
            SurfaceView::Final => !unlit && ((source.prebaked == Prebaked::None && (lights_per_pixel || !lights)) || directional),
            _ => false,
        };
        let normal_map = pixel_normal && normal_map(material, draw, warnings);
        let ambient = lit && !shading.light_pass && source.prebaked == Prebaked::None;
        // Environment specular in the lit view and the reflections view, not the diffuse light.
        let environment = source.environment && lit && !diffuse_light;
        let occlusion = match material.occlusion_texture {
            Some(o) if (ambient || environment) && shares_surface_uvs(material, Some(o), "occlusion", warnings) => {
                let packed = material.metallic_roughness_texture.is_some_and(|m| m.texture == o.texture);
                if packed && metal_roughness_texture {
                    OcclusionMap::InMetalRoughness
                } else {
                    OcclusionMap::Texture
                }
            }
            _ => OcclusionMap::Off,
        };
        if material.base_color_texture.is_none() && (normal_map || metal_roughness_texture || occlusion != OcclusionMap::Off) {
            // Without a base colour texture the base UVs are the other textures'.
            base_uv1 = surface_uvs(material).is_some_and(|(set, _)| set == 1);
        }
        if base_uv1 && skin_influences > 4 {
            // Eight influences use the second UV set's attribute slot.
            warn_once(warnings, "a skinned primitive with eight influences cannot read TEXCOORD_1; it reads TEXCOORD_0".into());
            base_uv1 = false;
        }
        let reflections_view = shading.reflections && shading.view == SurfaceView::Final;
        let mut v = SurfaceVariant {
            view: shading.view,
            alpha: draw.alpha,
            fog: if diffuse_light || reflections_view { FogMode::Off } else { self.fog },
            lights,
            light_pass: shading.light_pass,
            output_linear: shading.output_linear && matches!(shading.view, SurfaceView::Final | SurfaceView::Lightmap),
            lights_per_pixel,
            base_texture: material.base_color_texture.is_some(),
            base_uv1,
            base_uv_transform: surface_uvs(material).is_some_and(|(_, transform)| transform.is_some()),
            emissive_texture: emissive_map(material, warnings).is_some() && lit && !diffuse_light && !reflections_view,
            normal_map,
            metal_roughness_texture,
            occlusion,
            skin_influences,
            skin_textbook: skin_influences > 1 && self.skinning_textbook,
            palette_joints: if skin_influences > 0 { self.palette_joints } else { 0 },
            prebaked: source.prebaked,
            prebaked_direction: source.direction,
            extra_layers: source.extra_layers,
            directional: directional && normal_map,
            direction_page: directional && normal_map && source.direction_map,
            // The soft direction page where its unit fits too; else the soft light turns as
            // if even (the direction page's own rule).
            soft_page: directional
                && normal_map
                && source.direction_map
                && source.soft_map
                && units::soft_direction_fits(source.extra_layers, metal_roughness_texture),
            bump_shadowing: false,
            unlit,
            morph: draw.morph,
            diffuse_light,
            environment,
            environment_lod: if environment { self.environment_lod } else { EnvironmentLod::Bias },
            reflections_view,
        };
        // Blender files' normal maps have Cycles' bump shadowing term (docs/DESIGN.md,
        // Surfaces).
        v.bump_shadowing = material.bump_shadowing && v.takes_bump_shadowing();
        if !environment || units::environment_unit(&v, self.texture_units).is_some() {
            return v;
        }
        let name = material.name.as_deref().unwrap_or("(unnamed)");
        warn_once(
            warnings,
            format!("material {name:?}: its textures and lightmaps use every texture unit; drawing it without reflections"),
        );
        let occlusion = if ambient { v.occlusion } else { OcclusionMap::Off };
        SurfaceVariant { environment: false, environment_lod: EnvironmentLod::Bias, occlusion, ..v }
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
    /// The morph targets its program applies on the GPU (none where it is not morphed).
    pub morph: MorphLayout,
}

/// The UVs a material's textures read (one varying between them keeps the GLES2 budget):
/// its base colour texture's TEXCOORD set and transform, else its normal map's, its
/// metallic-roughness texture's or its occlusion texture's, in that order.
pub fn surface_uvs(m: &Material) -> Option<(u32, Option<Mat3>)> {
    let first = m.base_color_texture.or(m.normal_texture).or(m.metallic_roughness_texture).or(m.occlusion_texture)?;
    Some((first.tex_coord, first.transform))
}

/// Whether `texture` (the material's `slot` texture) reads the surface UVs, warning once where
/// it does not (it is then left out).
fn shares_surface_uvs(m: &Material, texture: Option<TextureRef>, slot: &str, warnings: &mut Vec<String>) -> bool {
    let Some(t) = texture else { return false };
    if surface_uvs(m) == Some((t.tex_coord, t.transform)) {
        return true;
    }
    let name = m.name.as_deref().unwrap_or("(unnamed)");
    warn_once(
        warnings,
        format!("material {name:?}: its {slot} texture uses other UVs than its base colour; drawing it without that texture"),
    );
    false
}

/// Whether a draw can show its material's normal map, warning once where it has one it
/// cannot show: it reads the surface UVs ([`surface_uvs`]) and needs tangents, whose
/// attribute eight skinning influences take.
fn normal_map(m: &Material, draw: DrawTraits, warnings: &mut Vec<String>) -> bool {
    let Some(n) = m.normal_texture else { return false };
    let name = m.name.as_deref().unwrap_or("(unnamed)");
    let why = if draw.skin_influences > 4 {
        "its eight skinning influences take the tangents' attribute"
    } else if !draw.tangents {
        "the primitive has no tangents"
    } else if surface_uvs(m) != Some((n.tex_coord, n.transform)) {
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
    if let Some((_, Some(m))) = surface_uvs(material) {
        program.set_mat3("u_baseUVTransform", &m.to_cols_array());
    }
    program.set_f32("u_metallic", material.metallic);
    program.set_f32("u_roughness", material.roughness);
    program.set_f32("u_occlusionStrength", material.occlusion_strength);
}

/// Binds every texture the variant samples on its unit ([`texture_units`]).
fn bind_textures(gpu: &GpuScene, program: &Program, material: &Material, variant: SurfaceVariant, source: &source::SurfaceSource) {
    for (texture, unit) in texture_units(&variant) {
        let scene_texture = |t: Option<TextureRef>| t.and_then(|t| gpu.textures.get(t.texture));
        let bound = match texture {
            SurfaceTexture::BaseColor => Some(scene_texture(material.base_color_texture).unwrap_or(&gpu.white)),
            SurfaceTexture::Emissive => scene_texture(material.emissive_texture),
            SurfaceTexture::Prebaked => source.texture.map(|(t, _)| t),
            SurfaceTexture::Layer(k) => source.extra.get(k as usize).copied(),
            SurfaceTexture::Direction => source.direction_map,
            SurfaceTexture::SoftDirection => source.soft_map,
            SurfaceTexture::Normal => scene_texture(material.normal_texture),
            SurfaceTexture::MetalRoughness => scene_texture(material.metallic_roughness_texture),
            SurfaceTexture::Occlusion => scene_texture(material.occlusion_texture),
            SurfaceTexture::Environment => {
                if let Some(r) = &source.reflection {
                    r.gpu.cube.bind(unit);
                    program.set_i32(texture.sampler(), unit as i32);
                }
                None
            }
        };
        if let Some(t) = bound {
            t.bind(unit);
            program.set_i32(texture.sampler(), unit as i32);
        }
    }
    if let Some((_, range)) = source.texture {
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
    if variant.normal_map {
        program.set_f32("u_normalScale", material.normal_scale);
    }
    if variant.directional {
        let lights: Vec<f32> = source.layer_lights.iter().flat_map(|l| l.to_array()).collect();
        program.set_vec4_array("u_layerLights[0]", &lights);
    }
}

/// A reflection probe's uniforms (`shaders/environment.glsl`).
fn set_environment(program: &Program, r: &source::SurfaceReflection) {
    let p = r.probe;
    program.set_vec4("u_probePosition", p.position.extend(r.gpu.range).to_array());
    let (lo, hi, has_box) = match p.parallax {
        Some(b) => (b.min, b.max, 1.0),
        None => (glam::Vec3::ZERO, glam::Vec3::ZERO, 0.0),
    };
    program.set_vec4("u_probeBoxMin", lo.extend(has_box).to_array());
    program.set_vec4("u_probeBoxMax", hi.extend(p.levels.len().saturating_sub(1) as f32).to_array());
    program.set_f32("u_probeFirstLevel", r.gpu.first_level as f32);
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

/// Binds a primitive's attribute streams (constants for the ones it lacks; a morphed draw's
/// CPU-rebuilt base streams over its own, and its GPU targets' displacements), each batch's
/// joint palette when skinned, and draws it.
fn draw_primitive(gl: &Gl, d: &Draw, prim: &GpuPrimitive, program: &Program, morphed: Option<&morph::MorphDraw>) {
    // Values a missing attribute reads: white vertex colour, zero UVs and tangents.
    let defaults: [(u32, [f32; 4]); 4] = [
        (attributes::UV0, [0.0; 4]),
        (attributes::UV1, [0.0; 4]),
        (attributes::COLOR, [1.0; 4]),
        (attributes::TANGENT, [0.0, 0.0, 0.0, 1.0]),
    ];
    let joints: &[Mat4] = &d.joints;
    let mut rows: Vec<f32> = Vec::new();
    for (b, batch) in prim.batches.iter().enumerate() {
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
            let rebuilt = morphed.and_then(|m| m.streams).map_or(&[][..], |s| s[b].as_slice());
            for (loc, buffer, n) in batch.attributes.iter().filter(|a| !rebuilt.iter().any(|r| r.0 == a.0)).chain(rebuilt) {
                buffer.bind();
                gl.enable_vertex_attrib_array(*loc);
                gl.vertex_attrib_pointer_f32(*loc, *n, glow::FLOAT, false, 0, 0);
            }
            let enabled = morphed.map(|m| morph::bind_targets(gl, batch, m)).unwrap_or_default();
            batch.indices.bind();
            gl.draw_elements(glow::TRIANGLES, batch.index_count, batch.index_type, 0);
            for loc in enabled {
                gl.disable_vertex_attrib_array(loc);
            }
        }
    }
}
