//! The scene as the page's data: programs as kiln-render's recipes over its own shader chunks,
//! geometry in u16 batches, textures and lightmap pages as PNGs, and the first frame's camera
//! and exposure. Everything goes into one JSON object that `data.js` assigns, since a page
//! opened from `file://` may run scripts but not fetch files.
//!
//! What the page draws is the baked frame of `kiln render` for static, lightmapped worlds: the
//! base pass of `kiln_render::frame::plan` (the baked layer plus the layers of the first mixed
//! lights, into a linear accumulation target) and the resolve. Anything that frame would need
//! more passes for is refused here with its reason, rather than drawn differently.

use anyhow::{bail, Context};
use base64::Engine;
use glam::{Mat3, Vec3};
use kiln_gl::{upload_plan, Capabilities, MinFilter, SamplerState, WrapMode};
use kiln_render::limits::MAX_EXTRA_LAYERS;
use kiln_render::passes::surface::{FogMode, Prebaked, SurfaceVariant, SurfaceView};
use kiln_render::passes::{fullscreen, ProgramRecipe};
use kiln_render::{AlphaKind, FrameSettings};
use kiln_scene::{AlphaMode, Camera, Filter, LayerKind, LightMode, Material, Primitive, Projection, Scene, Wrap};
use serde_json::{json, Value};
use std::collections::HashMap;

/// What the page needs besides the scene: the first frame as `kiln render` would draw it.
pub struct FirstFrame<'a> {
    /// The frame settings (size, camera, exposure, tone curve, background).
    pub frame: &'a FrameSettings,
    /// The point orbit controls turn about.
    pub target: Vec3,
}

/// WebGL1 at its guaranteed minimum: no NPOT extension, so textures that repeat or mipmap are
/// resampled to powers of two here, as kiln-gl's upload plan does for such GPUs.
fn webgl1_minimums() -> Capabilities {
    Capabilities {
        version: "WebGL 1.0".into(),
        renderer: String::new(),
        vendor: String::new(),
        shading_language: "WebGL GLSL ES 1.0".into(),
        extensions: Default::default(),
        max_vertex_uniform_vectors: 128,
        max_fragment_uniform_vectors: 16,
        max_vertex_attribs: 8,
        max_texture_image_units: 8,
        max_varying_vectors: 8,
        // The page checks the real limit; this only keeps upload_plan from shrinking.
        max_texture_size: 1 << 14,
        max_renderbuffer_size: 1 << 14,
        max_viewport_dims: [1 << 14; 2],
        forced_minimums: true,
    }
}

fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn f32s(v: impl IntoIterator<Item = f32>) -> String {
    b64(&v.into_iter().flat_map(f32::to_le_bytes).collect::<Vec<u8>>())
}

fn png(width: u32, height: u32, rgba8: &[u8]) -> anyhow::Result<String> {
    let mut bytes = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut bytes);
    image::ImageEncoder::write_image(encoder, rgba8, width, height, image::ExtendedColorType::Rgba8)?;
    Ok(b64(&bytes))
}

/// The GL enums of a sampler, as the page passes them to `texParameteri`.
fn sampler_json(s: SamplerState, mipmaps: bool) -> Value {
    let wrap = |w| match w {
        WrapMode::Repeat => 0x2901,
        WrapMode::MirroredRepeat => 0x8370,
        WrapMode::ClampToEdge => 0x812F,
    };
    let min = match s.min {
        MinFilter::Nearest => 0x2600,
        MinFilter::Linear => 0x2601,
        MinFilter::Mipmap { linear: false, between_levels_linear: false } => 0x2700,
        MinFilter::Mipmap { linear: true, between_levels_linear: false } => 0x2701,
        MinFilter::Mipmap { linear: false, between_levels_linear: true } => 0x2702,
        MinFilter::Mipmap { linear: true, between_levels_linear: true } => 0x2703,
    };
    json!({"min": min, "mag": if s.mag_linear { 0x2601 } else { 0x2600 }, "wrapS": wrap(s.wrap_s), "wrapT": wrap(s.wrap_t), "mipmaps": mipmaps})
}

/// The glTF sampler as kiln-gl states it (the same mapping as kiln-render's GPU scene).
fn sampler_state(s: &kiln_scene::Sampler) -> SamplerState {
    let wrap = |w| match w {
        Wrap::Repeat => WrapMode::Repeat,
        Wrap::MirroredRepeat => WrapMode::MirroredRepeat,
        Wrap::ClampToEdge => WrapMode::ClampToEdge,
    };
    let min = match s.mipmap {
        None if s.min == Filter::Linear => MinFilter::Linear,
        None => MinFilter::Nearest,
        Some(between) => MinFilter::Mipmap { linear: s.min == Filter::Linear, between_levels_linear: between == Filter::Linear },
    };
    SamplerState { mag_linear: s.mag == Filter::Linear, min, wrap_s: wrap(s.wrap_s), wrap_t: wrap(s.wrap_t) }
}

/// A scene texture, resampled as a WebGL1 GPU without NPOT support needs.
fn texture_json(scene: &Scene, index: usize) -> anyhow::Result<Value> {
    let t = &scene.textures[index];
    let img = &scene.images[t.image];
    let plan = upload_plan(img.width, img.height, sampler_state(&t.sampler), &webgl1_minimums());
    let (w, h, pixels) = match plan.resize_to {
        None => (img.width, img.height, img.rgba8.clone()),
        Some((w, h)) => {
            let src = image::RgbaImage::from_raw(img.width, img.height, img.rgba8.clone())
                .with_context(|| format!("{}: pixel data does not match its size", img.name))?;
            (w, h, image::imageops::resize(&src, w, h, image::imageops::FilterType::Triangle).into_raw())
        }
    };
    Ok(json!({"png": png(w, h, &pixels)?, "width": w, "height": h, "sampler": sampler_json(plan.sampler, plan.mipmaps)}))
}

/// The lights in `--light N` order with their modes (the baked file's record wins, as in
/// kiln-render's frame lights).
fn light_modes(scene: &Scene) -> Vec<LightMode> {
    let recorded = scene.baked.as_ref().map(|b| &b.light_modes);
    scene
        .light_instances()
        .iter()
        .enumerate()
        .map(|(i, li)| recorded.and_then(|m| m.get(i).copied()).unwrap_or(scene.lights[li.light].mode))
        .collect()
}

/// Refuses what the baked base pass alone does not draw as `kiln render` would.
fn check_drawable(scene: &Scene) -> anyhow::Result<()> {
    if scene.baked.is_none() {
        bail!("kiln web draws baked worlds only for now: bake the file first (kiln bake IN -o OUT.glb)");
    }
    let dynamic = scene.dynamic_nodes();
    if let Some(inst) = scene.mesh_instances().iter().find(|i| dynamic[i.node]) {
        bail!("node {} is dynamic (skinned, animated or marked so): kiln web does not draw dynamic geometry yet", inst.node);
    }
    for inst in scene.mesh_instances() {
        for p in &scene.meshes[inst.mesh].primitives {
            if scene.material_of(p).alpha_mode == AlphaMode::Blend {
                bail!("mesh {} has a blended material: kiln web does not draw blended surfaces yet", inst.mesh);
            }
        }
    }
    for (i, mode) in light_modes(scene).iter().enumerate() {
        if *mode == LightMode::Dynamic {
            bail!("light {i} is dynamic: kiln web draws baked and mixed lights (from their lightmaps) only for now");
        }
    }
    Ok(())
}

/// The lightmap layers the base pass sums: the baked layer, then the first mixed lights'.
/// Each entry is (the layer's page images, its RGBM range).
fn base_layers(scene: &Scene) -> anyhow::Result<Vec<(Vec<usize>, f32)>> {
    let b = scene.baked.as_ref().expect("checked");
    let baked = b.layers.iter().find(|l| l.kind == LayerKind::Baked).context("the baked file has no baked layer")?;
    let mut layers = vec![(baked.pages.clone(), baked.range)];
    let mixed: Vec<usize> = light_modes(scene).iter().enumerate().filter(|(_, m)| **m == LightMode::Mixed).map(|(i, _)| i).collect();
    for light in mixed {
        match b.layers.iter().find(|l| l.kind == LayerKind::Light { light }) {
            Some(l) if layers.len() <= MAX_EXTRA_LAYERS => layers.push((l.pages.clone(), l.range)),
            Some(_) => bail!("more than {MAX_EXTRA_LAYERS} mixed lights: kiln web does not draw additive light passes yet"),
            // A mixed light without a layer of its own is drawn by a light pass in kiln render.
            None => bail!("mixed light {light} has no lightmap layer: kiln web does not draw additive light passes yet"),
        }
    }
    Ok(layers)
}

/// Lightmap pages, every layer in one RGBM range (the largest), as kiln-render uploads them.
fn lightmap_textures(scene: &Scene, layers: &[(Vec<usize>, f32)]) -> anyhow::Result<(Vec<Value>, f32)> {
    let range = layers.iter().map(|l| l.1).fold(0.0f32, f32::max);
    let clamped = json!({"min": 0x2601, "mag": 0x2601, "wrapS": 0x812F, "wrapT": 0x812F, "mipmaps": false});
    let mut out = Vec::new();
    for (pages, own) in layers {
        for &image in pages {
            let img = &scene.images[image];
            let bytes: Vec<u8> = if *own == range {
                img.rgba8.clone()
            } else {
                let decode = |px: &[u8]| kiln_scene::rgbm::decode([px[0], px[1], px[2], px[3]], *own);
                img.rgba8.chunks_exact(4).flat_map(|px| kiln_scene::rgbm::encode(decode(px), range)).collect()
            };
            out.push(json!({"png": png(img.width, img.height, &bytes)?, "width": img.width, "height": img.height, "sampler": clamped}));
        }
    }
    Ok((out, range))
}

/// A primitive's vertex streams and u16 index batches (WebGL1 guarantees no 32-bit indices).
fn primitive_json(p: &Primitive) -> Value {
    let n = p.positions.len();
    let plans = kiln_render::plan_batches(&p.indices, n, 1 << 16, None, usize::MAX);
    let batches: Vec<Value> = plans
        .iter()
        .map(|plan| {
            let v = &plan.vertices;
            let mut attributes = vec![
                json!([0, 3, f32s(v.iter().flat_map(|&i| p.positions[i as usize].to_array()))]),
                json!([1, 3, f32s(v.iter().flat_map(|&i| p.normals[i as usize].to_array()))]),
            ];
            if let Some(uv) = &p.uv0 {
                attributes.push(json!([2, 2, f32s(v.iter().flat_map(|&i| uv[i as usize].to_array()))]));
            }
            if let Some(uv) = &p.uv1 {
                attributes.push(json!([3, 2, f32s(v.iter().flat_map(|&i| uv[i as usize].to_array()))]));
            }
            if let Some(c) = &p.colors {
                attributes.push(json!([4, 4, f32s(v.iter().flat_map(|&i| c[i as usize].to_array()))]));
            }
            let indices: Vec<u8> = plan.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect();
            json!({"attributes": attributes, "indices": b64(&indices), "count": plan.indices.len()})
        })
        .collect();
    json!({"batches": batches})
}

/// The emissive texture the surface pass binds: only when it shares the base colour's UVs.
fn emissive_map(m: &Material) -> Option<usize> {
    let e = m.emissive_texture?;
    let base = m.base_color_texture.map(|b| (b.tex_coord, b.transform)).unwrap_or((0, None));
    ((e.tex_coord, e.transform) == base).then_some(e.texture)
}

/// The base pass's program for one draw of a baked frame, as the surface pass picks it.
fn base_variant(m: &Material, lightmapped: bool, extra_layers: u8) -> SurfaceVariant {
    SurfaceVariant {
        view: SurfaceView::Final,
        alpha: if matches!(m.alpha_mode, AlphaMode::Mask(_)) { AlphaKind::Mask } else { AlphaKind::Opaque },
        fog: FogMode::Off,
        lights: false,
        light_pass: false,
        output_linear: true,
        lights_per_pixel: true,
        base_texture: m.base_color_texture.is_some(),
        base_uv1: m.base_color_texture.is_some_and(|t| t.tex_coord == 1),
        base_uv_transform: m.base_color_texture.is_some_and(|t| t.transform.is_some()),
        emissive_texture: emissive_map(m).is_some(),
        skin_influences: 0,
        skin_textbook: false,
        palette_joints: 0,
        prebaked: if lightmapped { Prebaked::Lightmap } else { Prebaked::None },
        prebaked_direction: false,
        extra_layers: if lightmapped { extra_layers } else { 0 },
    }
}

fn recipe_json(r: &ProgramRecipe) -> Value {
    let names = |chunks: &[kiln_render::shaders::Chunk]| chunks.iter().map(|c| c.name).collect::<Vec<_>>();
    json!({"name": r.name, "defines": r.defines, "vertex": names(&r.vertex), "fragment": names(&r.fragment), "attributes": r.attributes})
}

/// Programs and the chunks they use, each stored once.
#[derive(Default)]
struct Programs {
    variants: Vec<SurfaceVariant>,
    recipes: Vec<Value>,
    chunks: serde_json::Map<String, Value>,
}

impl Programs {
    fn add(&mut self, r: &ProgramRecipe) -> usize {
        for c in r.vertex.iter().chain(&r.fragment) {
            self.chunks.insert(c.name.into(), c.source.into());
        }
        self.recipes.push(recipe_json(r));
        self.recipes.len() - 1
    }

    fn surface(&mut self, v: SurfaceVariant) -> usize {
        match self.variants.iter().position(|&u| u == v) {
            // The resolve is program 0.
            Some(i) => i + 1,
            None => {
                self.variants.push(v);
                self.add(&v.recipe())
            }
        }
    }
}

/// The page's data object for `scene` and its first frame.
pub fn page_data(scene: &Scene, first: &FirstFrame) -> anyhow::Result<Value> {
    check_drawable(scene)?;
    let layers = base_layers(scene)?;
    let baked = scene.baked.as_ref().expect("checked");
    let mut programs = Programs::default();
    programs.add(&fullscreen::recipes()[0]);
    let mut textures: Vec<Value> = Vec::new();
    let mut texture_slot: HashMap<usize, usize> = HashMap::new();
    let mut slot = |i: usize, textures: &mut Vec<Value>| -> anyhow::Result<usize> {
        if let Some(&s) = texture_slot.get(&i) {
            return Ok(s);
        }
        textures.push(texture_json(scene, i)?);
        texture_slot.insert(i, textures.len() - 1);
        Ok(textures.len() - 1)
    };
    let mut primitives = Vec::new();
    let mut primitive_slot: HashMap<(usize, usize), usize> = HashMap::new();
    let mut draws = Vec::new();
    for inst in scene.mesh_instances() {
        let lightmap = baked.instances.iter().find(|i| i.node == inst.node);
        for (pi, p) in scene.meshes[inst.mesh].primitives.iter().enumerate() {
            let prim = *primitive_slot.entry((inst.mesh, pi)).or_insert_with(|| {
                primitives.push(primitive_json(p));
                primitives.len() - 1
            });
            let m = scene.material_of(p);
            let base = m.base_color_texture.map(|t| slot(t.texture, &mut textures)).transpose()?;
            let emissive = emissive_map(&m).map(|t| slot(t, &mut textures)).transpose()?;
            let program = programs.surface(base_variant(&m, lightmap.is_some(), layers.len() as u8 - 1));
            draws.push(json!({
                "primitive": prim,
                "program": program,
                "model": inst.world.to_cols_array(),
                "normalMatrix": Mat3::from_mat4(inst.world).inverse().transpose().to_cols_array(),
                "cull": !m.double_sided,
                // A mirroring transform turns counter-clockwise faces clockwise (glTF 3.7.4).
                "frontCCW": inst.world.determinant() >= 0.0,
                "baseColor": m.base_color.to_array(),
                "emissive": m.emissive.to_array(),
                "alphaCutoff": if let AlphaMode::Mask(c) = m.alpha_mode { c } else { 0.5 },
                "baseTexture": base,
                "emissiveTexture": emissive,
                "uvTransform": m.base_color_texture.and_then(|t| t.transform).map(|t| t.to_cols_array()),
                "lightmap": lightmap.map(|l| json!({"page": l.page, "scaleOffset": l.scale_offset.to_array()})),
            }));
        }
    }
    let (pages, range) = lightmap_textures(scene, &layers)?;
    let page_count = baked.page_sizes.len();
    let first_page = textures.len();
    textures.extend(pages);
    // Layer k's page p is texture first_page + k * pages + p.
    let layer_pages: Vec<Vec<usize>> =
        (0..layers.len()).map(|k| (0..page_count).map(|p| first_page + k * page_count + p).collect()).collect();
    Ok(json!({
        "format": 1,
        "chunks": programs.chunks,
        "programs": programs.recipes,
        "textures": textures,
        "primitives": primitives,
        "draws": draws,
        "lightmaps": {"range": range, "layers": layer_pages},
        "camera": camera_json(&first.frame.camera, first.target)?,
        "frame": frame_json(first.frame, light_modes(scene).is_empty()),
    }))
}

fn camera_json(camera: &Camera, target: Vec3) -> anyhow::Result<Value> {
    let Projection::Perspective { fov_y, near } = camera.projection else {
        bail!("the camera is orthographic: kiln web draws perspective cameras only for now");
    };
    let up = camera.view.inverse().transform_vector3(Vec3::Y);
    Ok(json!({
        "view": camera.view.to_cols_array(),
        "eye": camera.eye().to_array(),
        "target": target.to_array(),
        "up": up.to_array(),
        "fovY": fov_y,
        "near": near,
    }))
}

fn frame_json(f: &FrameSettings, headlight: bool) -> Value {
    json!({
        "size": [f.width, f.height],
        "exposureEv": f.exposure_ev,
        "toneMap": f.tone_map as u8,
        "background": f.background,
        "headlight": if headlight { 1.0 } else { 0.0 },
    })
}

/// Where orbit controls turn: the look-at target, else the point of the view axis nearest the
/// scene's centre (a file's camera has no target of its own).
pub fn orbit_target(camera: &Camera, target: Option<Vec3>, scene: &Scene) -> Vec3 {
    if let Some(t) = target {
        return t;
    }
    let centre = scene_centre(scene);
    let (eye, forward) = (camera.eye(), camera.forward());
    let distance = (centre - eye).dot(forward).max(camera.projection.near() * 100.0);
    eye + forward * distance
}

/// The centre of the scene's bounds as kiln render's camera uses it (posed skins included).
pub fn scene_centre(scene: &Scene) -> Vec3 {
    let bounds = kiln_anim::skinned_bounds(scene);
    if bounds.is_empty() {
        Vec3::ZERO
    } else {
        bounds.center()
    }
}
