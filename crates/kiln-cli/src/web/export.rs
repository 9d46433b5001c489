//! The scene as the page's data: kiln render's frame plan for the scene, each surface step's
//! draws with the program and prebaked textures kiln-render picks for them, programs as
//! kiln-render's recipes over its own shader chunks, geometry in kiln-render's u16 and
//! palette batches, shadow casters with kiln-shadow's adjacency, the node hierarchy, skins
//! and the clips that play, textures and lightmap pages as PNGs, and the first frame's
//! camera and exposure. Everything goes into one JSON object that `data.js` assigns, since a
//! page opened from `file://` may run scripts but not fetch files.
//!
//! The decisions are kiln-render's, taken here once for every mode the page's keys choose
//! (each dynamic-lighting mode with shadows on and off, and the albedo, normals, lightmap
//! and shadow-mask views): the steps come from `kiln_render::front::plan::plan`, each draw's light source from
//! `kiln_render::passes::surface::source_spec`, its program from `VariantChoice::variant`,
//! the GL state of each step from `SurfaceMode::state` and `Counting::state`. The plan is
//! made for the page's whole life, not one frame: no light scissors (kiln render's only skip
//! pixels a light adds nothing to), and stencil passes for every light some caster could
//! shadow from (counting no volume leaves the stencil at zero, which draws what a pass
//! without stencil draws). What moves (nodes, joints, silhouettes, bounds) the page
//! computes each frame. Anything the frame would draw that the page does not is refused here.

use anyhow::{bail, Context};
use base64::Engine;
use glam::Vec3;
use kiln_gl::{upload_plan, Capabilities, MinFilter, RenderState, SamplerState, WrapMode};
use kiln_render::front::plan::{self, PlanInput, Step};
use kiln_render::front::shadows::Counting;
use kiln_render::front::{source_spec, BakedFacts, FogMode, FrameCtx, Placement, PrebakedTexture};
use kiln_render::limits::{palette_joints_for, BASE_LIGHTS_FRAGMENT_VECTORS, EXTRUSION_MARGIN};
use kiln_render::passes::shadow_volume;
use kiln_render::passes::surface::{emissive_map, SourceBits, VariantChoice};
use kiln_render::passes::{fullscreen, ProgramRecipe};
use kiln_render::{Casters, DrawSet, DynamicLighting, FrameSettings, ToneMap, View};
use kiln_scene::{AlphaMode, AnimatedPath, Camera, Filter, Interpolation, LayerKind, Projection, Scene, Wrap, MAX_INFLUENCES};
use serde_json::{json, Value};
use std::collections::HashMap;

/// What the page needs besides the scene: the first frame as `kiln render` would draw it.
pub struct FirstFrame<'a> {
    /// The frame settings (size, camera, exposure, tone curve, background, shadows,
    /// dynamic lighting).
    pub frame: &'a FrameSettings,
    /// The point orbit controls turn about.
    pub target: Vec3,
    /// The clips that pose the scene: (animation, time), in the order they are applied.
    pub playing: &'a [(usize, f32)],
    /// Times past a clip's end wrap to its start.
    pub looping: bool,
    /// `--exposure auto`: the page adapts the exposure from the first frame's EV on (else the
    /// EV stays as given until X unlocks it, as in kiln view).
    pub auto_exposure: bool,
}

/// The GLES2 minimum of vertex uniform vectors, which WebGL1 guarantees too: the batches are
/// cut for its palette, as kiln-render cuts them on such a GPU.
const MIN_VERTEX_VECTORS: u32 = 128;
/// WebGL1 guarantees no 32-bit indices: batches of at most 65,536 vertices.
const MAX_BATCH_VERTICES: usize = 1 << 16;

/// WebGL1 at its guaranteed minimum: no NPOT extension, so textures that repeat or mipmap are
/// resampled to powers of two here, as kiln-gl's upload plan does for such GPUs.
fn webgl1_minimums() -> Capabilities {
    Capabilities {
        version: "WebGL 1.0".into(),
        renderer: String::new(),
        vendor: String::new(),
        shading_language: "WebGL GLSL ES 1.0".into(),
        extensions: Default::default(),
        max_vertex_uniform_vectors: MIN_VERTEX_VECTORS,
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

fn u32s(v: impl IntoIterator<Item = u32>) -> String {
    b64(&v.into_iter().flat_map(u32::to_le_bytes).collect::<Vec<u8>>())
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

/// A prebaked texture of the file, re-encoded as kiln-render uploads every layer and world
/// map: in the cubed RGBM form, at one range.
fn prebaked_json(scene: &Scene, t: PrebakedTexture, range: f32) -> anyhow::Result<Value> {
    let b = scene.baked.as_ref().expect("checked");
    let (image, own) = match t {
        PrebakedTexture::Baked(page) => {
            let l = b.layers.iter().find(|l| l.kind == LayerKind::Baked).context("the baked file has no baked layer")?;
            (l.pages[page], l.range)
        }
        PrebakedTexture::Layer { light, page } => {
            let l = b.layers.iter().find(|l| l.kind == LayerKind::Light { light }).context("a light's layer is missing")?;
            (l.pages[page], l.range)
        }
        PrebakedTexture::WorldMap => {
            let m = b.world_maps.iter().find(|m| m.light.is_none()).context("the world map is missing")?;
            (m.image, m.range)
        }
        PrebakedTexture::LightWorldMap(light) => {
            let m = b.world_maps.iter().find(|m| m.light == Some(light)).context("a light's world map is missing")?;
            (m.image, m.range)
        }
        PrebakedTexture::Total(_) => unreachable!("Textures::prebaked encodes the summed pages"),
    };
    let img = &scene.images[image];
    // In the cubed form at the page's one range, as kiln-render uploads it.
    let bytes = kiln_scene::rgbm::recode_cubed(&img.rgba8, own, range);
    let clamped = json!({"min": 0x2601, "mag": 0x2601, "wrapS": 0x812F, "wrapT": 0x812F, "mipmaps": false});
    Ok(json!({"png": png(img.width, img.height, &bytes)?, "width": img.width, "height": img.height, "sampler": clamped}))
}

/// Refuses what the page does not draw as `kiln render` would.
fn check_drawable(scene: &Scene, frame: &FrameSettings) -> anyhow::Result<()> {
    if scene.baked.is_none() {
        bail!("kiln web draws baked worlds only for now: bake the file first (kiln bake IN -o OUT.glb)");
    }
    for inst in scene.mesh_instances() {
        for p in &scene.meshes[inst.mesh].primitives {
            if scene.material_of(p).alpha_mode == AlphaMode::Blend {
                bail!("mesh {} has a blended material: kiln web does not draw blended surfaces yet", inst.mesh);
            }
        }
    }
    let dynamic = scene.dynamic_nodes();
    for (i, li) in scene.light_instances().iter().enumerate() {
        if dynamic[li.node] {
            bail!("light {i} is on an animated node: kiln web draws lights where they stand, not moving ones, for now");
        }
    }
    if frame.fog.is_some() {
        bail!("kiln web does not draw fog yet");
    }
    Ok(())
}

/// A mode's frame settings: the first frame's, with the mode's view, dynamic lighting and
/// shadows (per-light views show light 0, as in kiln view).
fn mode_settings(frame: &FrameSettings, mode: &Mode) -> FrameSettings {
    let light = mode.view.needs_light().then_some(0);
    FrameSettings { view: mode.view, dynamic_lighting: mode.lighting, shadows: mode.shadows, light, ..frame.clone() }
}

/// The dynamic lighting modes in the order kiln view's L key cycles them.
pub const LIGHTING_CYCLE: [DynamicLighting; 4] =
    [DynamicLighting::World, DynamicLighting::WorldDirectional, DynamicLighting::Vertex, DynamicLighting::Pixel];

/// One of the page's modes: what kiln view's V, L and H keys choose.
struct Mode {
    view: View,
    lighting: DynamicLighting,
    shadows: bool,
}

/// A mode's name in data.js, as the page builds it: the view, and for the final view the
/// dynamic lighting and shadows (the other views do not depend on them).
fn mode_key(view: View, lighting: DynamicLighting, shadows: bool) -> String {
    let view = value_name(view);
    if view == "final" {
        format!("{view} {} {}", value_name(lighting), if shadows { "on" } else { "off" })
    } else {
        view
    }
}

/// An option value as the CLI spells it (`kiln render --view`, `--dynamic-lighting`).
fn value_name(v: impl clap::ValueEnum) -> String {
    v.to_possible_value().expect("no value is hidden").get_name().to_string()
}

/// The views the page offers, in kiln view's V order: those drawn from the surface
/// programs, the shadow volume program and the resolve (per-light views need a light). Not
/// yet: the stencil view (its counts over the background differ from kiln render's), and the
/// shadow-volumes and light views, which draw a baked file as an unbaked frame.
fn offered_views(lights: usize) -> Vec<View> {
    let mut views = vec![View::Final, View::Albedo, View::Normals, View::Lightmap];
    if lights > 0 {
        views.push(View::ShadowMask);
    }
    views
}

/// A render state as the page applies it: GL enums, `null` for what is off.
fn state_json(s: &RenderState) -> Value {
    let ops = |o: kiln_gl::StencilOps| json!([o.stencil_fail.gl(), o.depth_fail.gl(), o.pass.gl()]);
    json!({
        "depthFunc": s.depth.test.map(|c| c.gl()),
        "depthWrite": s.depth.write,
        "stencil": s.stencil.map(|st| json!({"func": st.compare.gl(), "ref": st.reference, "front": ops(st.front), "back": ops(st.back)})),
        "blend": s.blend.map(|b| json!({
            "equation": if b.reverse_subtract { 0x800B } else { 0x8006 },
            "factors": [b.color.0.gl(), b.color.1.gl(), b.alpha.0.gl(), b.alpha.1.gl()],
        })),
        "colorWrite": s.color_write,
        "cull": s.cull == kiln_gl::Cull::Back,
        "polygonOffset": s.polygon_offset.map(|(f, u)| [f, u]),
    })
}

fn recipe_json(r: &ProgramRecipe) -> Value {
    let names = |chunks: &[kiln_render::shaders::Chunk]| chunks.iter().map(|c| c.name).collect::<Vec<_>>();
    json!({"name": r.name, "defines": r.defines, "vertex": names(&r.vertex), "fragment": names(&r.fragment), "attributes": r.attributes})
}

/// Programs and the chunks they use, each stored once.
#[derive(Default)]
struct Programs {
    names: HashMap<String, usize>,
    recipes: Vec<Value>,
    chunks: serde_json::Map<String, Value>,
}

impl Programs {
    fn add(&mut self, r: &ProgramRecipe) -> usize {
        if let Some(&i) = self.names.get(&r.name) {
            return i;
        }
        for c in r.vertex.iter().chain(&r.fragment) {
            self.chunks.insert(c.name.into(), c.source.into());
        }
        self.recipes.push(recipe_json(r));
        self.names.insert(r.name.clone(), self.recipes.len() - 1);
        self.recipes.len() - 1
    }
}

/// Texture slots: scene textures and prebaked ones, each encoded once.
struct Textures<'s> {
    scene: &'s Scene,
    range: f32,
    /// The lightmap view's summed pages and their range, made when first asked for.
    totals: Option<(Vec<Vec<Vec3>>, f32)>,
    list: Vec<Value>,
    scene_slot: HashMap<usize, usize>,
    prebaked_slot: HashMap<PrebakedTexture, usize>,
}

impl Textures<'_> {
    fn totals(&mut self) -> anyhow::Result<&(Vec<Vec<Vec3>>, f32)> {
        if self.totals.is_none() {
            let b = self.scene.baked.as_ref().expect("checked");
            self.totals = Some(kiln_render::lightmap_totals(self.scene, b).map_err(anyhow::Error::msg)?);
        }
        Ok(self.totals.as_ref().expect("just made"))
    }

    /// The RGBM range the shaders decode texture `t` with.
    fn range_of(&mut self, t: PrebakedTexture) -> anyhow::Result<f32> {
        Ok(if let PrebakedTexture::Total(_) = t { self.totals()?.1 } else { self.range })
    }

    fn scene_texture(&mut self, i: usize) -> anyhow::Result<usize> {
        if let Some(&s) = self.scene_slot.get(&i) {
            return Ok(s);
        }
        self.list.push(texture_json(self.scene, i)?);
        self.scene_slot.insert(i, self.list.len() - 1);
        Ok(self.list.len() - 1)
    }

    fn prebaked(&mut self, t: PrebakedTexture) -> anyhow::Result<usize> {
        if let Some(&s) = self.prebaked_slot.get(&t) {
            return Ok(s);
        }
        let texture = match t {
            // The lightmap view's page: every layer summed, as kiln-render uploads it.
            PrebakedTexture::Total(page) => {
                let scene = self.scene;
                let b = scene.baked.as_ref().expect("checked");
                let (sums, range) = self.totals()?;
                let (w, h) = b.page_sizes[page];
                let bytes: Vec<u8> = sums[page].iter().flat_map(|v| kiln_scene::rgbm::encode_cubed(v.to_array(), *range)).collect();
                let clamped = json!({"min": 0x2601, "mag": 0x2601, "wrapS": 0x812F, "wrapT": 0x812F, "mipmaps": false});
                json!({"png": png(w, h, &bytes)?, "width": w, "height": h, "sampler": clamped})
            }
            _ => prebaked_json(self.scene, t, self.range)?,
        };
        self.list.push(texture);
        self.prebaked_slot.insert(t, self.list.len() - 1);
        Ok(self.list.len() - 1)
    }
}

/// A primitive's batches as kiln-render cuts them for the GLES2 minimums (u16 indices, the
/// palette of 128 vertex uniform vectors), with each batch's palette.
fn primitive_json(p: &kiln_scene::Primitive, palette_joints: u16) -> Value {
    let batches: Vec<Value> = kiln_render::primitive_batches(p, MAX_BATCH_VERTICES, palette_joints)
        .iter()
        .map(|b| {
            let attributes: Vec<Value> = b.streams.iter().map(|(loc, data, n)| json!([loc, n, f32s(data.iter().copied())])).collect();
            let indices: Vec<u8> = b.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect();
            json!({"attributes": attributes, "indices": b64(&indices), "count": b.indices.len(), "palette": b.palette})
        })
        .collect();
    // Joints some vertex uses: a skinned draw's bounds are its bind box through each of them.
    let used: Vec<u16> = match &p.influences {
        Some(inf) => {
            let mut used: Vec<u16> = (0..p.positions.len()).flat_map(|v| inf.vertex(v).map(|(j, _)| j)).collect();
            used.sort_unstable();
            used.dedup();
            used
        }
        None => Vec::new(),
    };
    json!({"batches": batches, "bounds": [p.bounds.min.to_array(), p.bounds.max.to_array()], "usedJoints": used})
}

/// A shadow caster: kiln-shadow's welded mesh and adjacency (the page picks the silhouette
/// per light with the same walk as `CasterMesh::volume_indices`) and, when skinned, the
/// influences of the original vertices (the page skins positions on the CPU each frame, as
/// kiln-render does for its casters). Dynamic casters cast from the same shadow proxy as
/// in kiln render (`proxy`).
fn caster_json(p: &kiln_scene::Primitive, skinned: bool, proxy: bool) -> Value {
    let m = if proxy {
        kiln_shadow::CasterMesh::proxy(&p.positions, &p.indices, kiln_render::SHADOW_PROXY_ERROR)
    } else {
        kiln_shadow::CasterMesh::new(&p.positions, &p.indices)
    };
    let influences = p.influences.as_ref().filter(|_| skinned).map(|inf| {
        json!({
            "joints": u32s(inf.joints.iter().map(|&j| j as u32)),
            "weights": f32s(inf.weights.iter().copied()),
            "perVertex": MAX_INFLUENCES,
        })
    });
    json!({
        "positions": f32s(m.positions.iter().flat_map(|p| p.to_array())),
        "remap": u32s(m.remap.iter().copied()),
        "triangles": u32s(m.triangles.iter().flatten().copied()),
        "closed": m.closed,
        "edges": u32s(m.closed_edges().into_iter().flatten()),
        "openEdges": u32s(m.open_edges().iter().flat_map(|&(a, b, s, e)| [a, b, s, e])),
        "openUses": u32s(m.open_uses().iter().flat_map(|&(t, d)| [t, (d > 0) as u32])),
        "influences": influences,
    })
}

/// The scene's nodes: parent, local matrix and TRS (animated nodes rebuild the matrix from it).
fn nodes_json(scene: &Scene) -> Value {
    let nodes: Vec<Value> = scene
        .nodes
        .iter()
        .map(|n| {
            let t = &n.trs;
            json!({
                "parent": n.parent,
                "local": n.local.to_cols_array(),
                "trs": [t.translation.to_array(), t.rotation.to_array(), t.scale.to_array()],
            })
        })
        .collect();
    Value::Array(nodes)
}

/// The clips that play, each from its first frame's time.
fn animations_json(scene: &Scene, playing: &[(usize, f32)]) -> Value {
    let clips: Vec<Value> = playing
        .iter()
        .map(|&(anim, time)| {
            let a = &scene.animations[anim];
            let channels: Vec<Value> = a
                .channels
                .iter()
                .map(|c| {
                    json!({
                        "node": c.node,
                        "path": match c.path { AnimatedPath::Translation => "t", AnimatedPath::Rotation => "r", AnimatedPath::Scale => "s" },
                        "interpolation": match c.interpolation {
                            Interpolation::Step => "STEP",
                            Interpolation::Linear => "LINEAR",
                            Interpolation::CubicSpline => "CUBICSPLINE",
                        },
                        "times": f32s(c.times.iter().copied()),
                        "values": f32s(c.values.iter().copied()),
                    })
                })
                .collect();
            json!({"name": a.name, "start": a.start, "end": a.end, "time": time, "channels": channels})
        })
        .collect();
    Value::Array(clips)
}

/// The page's data object for `scene` and its first frame.
pub fn page_data(scene: &Scene, first: &FirstFrame) -> anyhow::Result<Value> {
    let frame = first.frame;
    check_drawable(scene, frame)?;
    let camera = camera_json(&frame.camera, first.target)?;
    let baked = scene.baked.as_ref().expect("checked");
    let facts = BakedFacts::of(baked);
    // The draws and lights as kiln-render's front end gathers them for the first frame (the
    // page re-poses what moves each frame; the front-to-back order stays the first frame's).
    let first_ctx = FrameCtx::new(scene, Some(&facts), frame)?;
    let (lights, draws) = (&first_ctx.lights, &first_ctx.draws.opaque);
    // Every mode's plan, made here by kiln-render's planner so the page's keys switch plans
    // without planning anything itself.
    let mut modes = Vec::new();
    for view in offered_views(lights.len()) {
        if view == View::Final {
            for lighting in LIGHTING_CYCLE {
                for shadows in [true, false] {
                    modes.push(Mode { view, lighting, shadows });
                }
            }
        } else {
            modes.push(Mode { view, lighting: frame.dynamic_lighting, shadows: frame.shadows });
        }
    }
    let mut plans: Vec<(&Mode, Vec<Step>)> = Vec::new();
    for mode in &modes {
        let settings = mode_settings(frame, mode);
        let ctx = FrameCtx::new(scene, Some(&facts), &settings)?;
        plans.push((mode, plan::plan(&PlanInput::lifelong(&ctx))));
    }
    let all_steps = || plans.iter().flat_map(|(_, steps)| steps);
    let palette_joints = palette_joints_for(MIN_VERTEX_VECTORS);

    let mut programs = Programs::default();
    // The picture's resolve per tone curve (the page's T cycles them), over the background and
    // (with a sky) over the sky; the meter's; the volumes'.
    let mut pictures = |sky: bool| -> Vec<usize> {
        ToneMap::ALL.iter().map(|&curve| programs.add(&fullscreen::resolve_recipe(fullscreen::Resolve::Picture { curve, sky }))).collect()
    };
    let resolves = pictures(false);
    let resolves_sky = frame.sky.is_some().then(|| pictures(true));
    let meter = programs.add(&fullscreen::resolve_recipe(fullscreen::Resolve::Linear));
    let volume_program = programs.add(&shadow_volume::recipes()[0]);
    let mut textures = Textures {
        scene,
        range: kiln_render::lightmap_range(baked),
        totals: None,
        list: Vec::new(),
        scene_slot: HashMap::new(),
        prebaked_slot: HashMap::new(),
    };
    let mut warnings = Vec::new();

    // Per draw: what stays the same all the page's life (material, geometry, caster).
    let mut primitives = Vec::new();
    let mut primitive_slot: HashMap<(usize, usize), usize> = HashMap::new();
    // Casters the volume steps can count: dynamic draws, and static ones where some light
    // counts every caster's volume.
    let volumes = all_steps().any(|s| matches!(s, Step::Volumes { .. }));
    let static_casters = all_steps().any(|s| matches!(s, Step::Volumes { casters: Casters::All, .. }));
    let mut casters = Vec::new();
    let mut draw_json = Vec::new();
    for d in draws {
        let skinned = !d.joints.is_empty();
        let p = &scene.meshes[d.mesh].primitives[d.primitive];
        let prim = *primitive_slot.entry((d.mesh, d.primitive)).or_insert_with(|| {
            primitives.push(primitive_json(p, palette_joints));
            primitives.len() - 1
        });
        let m = scene.material_of(p);
        let base = m.base_color_texture.map(|t| textures.scene_texture(t.texture)).transpose()?;
        let emissive = emissive_map(&m, &mut warnings).map(|t| textures.scene_texture(t)).transpose()?;
        let caster = (volumes && (d.dynamic || static_casters)).then(|| {
            casters.push(caster_json(p, skinned && p.influences.is_some(), frame.casts_from_proxy(d.dynamic)));
            casters.len() - 1
        });
        draw_json.push(json!({
            "node": d.node,
            "primitive": prim,
            "skin": if skinned { scene.nodes[d.node].skin } else { None },
            "dynamic": d.dynamic,
            "caster": caster,
            "cull": !m.double_sided,
            "baseColor": m.base_color.to_array(),
            "emissive": m.emissive.to_array(),
            "alphaCutoff": if let AlphaMode::Mask(c) = m.alpha_mode { c } else { 0.5 },
            "baseTexture": base,
            "emissiveTexture": emissive,
            "uvTransform": m.base_color_texture.and_then(|t| t.transform).map(|t| t.to_cols_array()),
        }));
    }

    // The steps, each surface step with its draws' programs and prebaked light.
    // Identical plans (modes that draw the same frame) are stored once.
    let mut plan_json: Vec<Value> = Vec::new();
    let mut plan_of_mode = serde_json::Map::new();
    for (mode, steps) in &plans {
        let mut step_json = Vec::new();
        for step in steps {
            step_json.push(match step {
                Step::Begin { clear, target } => {
                    let target = if *target == plan::Target::Output { "output" } else { "accumulation" };
                    json!({"op": "begin", "clear": clear, "target": target})
                }
                Step::Surfaces { draws: set, shading, mode: surface_mode, .. } => {
                    let mut items = Vec::new();
                    // Blended draws were refused above: the blended set is empty, every other
                    // set draws from the opaque list.
                    let from_opaque = *set != DrawSet::Blended;
                    for (i, d) in draws.iter().enumerate().filter(|(_, d)| from_opaque && set.contains(d)) {
                        let skinned = !d.joints.is_empty();
                        let Some(spec) = source_spec(Some(&facts), mode.lighting, shading, d.node, skinned) else { continue };
                        let p = &scene.meshes[d.mesh].primitives[d.primitive];
                        let m = scene.material_of(p);
                        let skin_influences =
                            if skinned { p.influences.as_ref().map_or(0, |i| kiln_render::skin_shader_influences(i.max_used)) } else { 0 };
                        // The page picks per pixel or per vertex for the eight-light base pass by
                        // the fragment budget it queries: both programs where they differ.
                        // (A program without lights is the same program either way.)
                        let variant = |per_pixel: bool, warnings: &mut Vec<String>| {
                            let choice = VariantChoice {
                                fog: FogMode::Off,
                                base_lights_per_pixel: per_pixel,
                                skinning_textbook: false,
                                palette_joints,
                            };
                            choice.variant(shading, &SourceBits::of(&spec), d.alpha, skin_influences, &m, warnings)
                        };
                        let pixel = variant(true, &mut warnings);
                        let vertex = if pixel.lights { variant(false, &mut warnings) } else { pixel };
                        let (pixel, vertex) = (programs.add(&pixel.recipe()), programs.add(&vertex.recipe()));
                        let texture = spec.texture.map(|t| textures.prebaked(t)).transpose()?;
                        let extra = spec.extra.iter().map(|&t| textures.prebaked(t)).collect::<anyhow::Result<Vec<_>>>()?;
                        let (scale_offset, projection) = match spec.placement {
                            Placement::Lightmap(so) => (Some(so.to_array()), None),
                            Placement::World(p) => (None, Some(p.to_cols_array())),
                        };
                        items.push(json!({
                            "draw": i,
                            "program": [pixel, vertex],
                            "lightmap": texture,
                            "lightmapRange": spec.texture.map(|t| textures.range_of(t)).transpose()?,
                            "layers": extra,
                            "scaleOffset": scale_offset,
                            "worldMapProjection": projection,
                            "directionLight": spec.direction,
                        }));
                    }
                    json!({
                        "op": "surfaces",
                        "label": step.label(),
                        "lights": shading.lights,
                        "flatColor": shading.flat_color,
                        "state": state_json(&surface_mode.state(None)),
                        "items": items,
                    })
                }
                Step::Volumes { light, casters, clear_stencil } => json!({
                    "op": "volumes",
                    "light": light,
                    "dynamicOnly": *casters == Casters::Dynamic,
                    "clear": clear_stencil,
                }),
                Step::Resolve => json!({"op": "resolve"}),
                other => bail!("the page does not run the frame step {other:?}"),
            });
        }
        let plan = Value::Array(step_json);
        let index = match plan_json.iter().position(|p| *p == plan) {
            Some(i) => i,
            None => {
                plan_json.push(plan);
                plan_json.len() - 1
            }
        };
        plan_of_mode.insert(mode_key(mode.view, mode.lighting, mode.shadows), index.into());
    }
    for w in warnings {
        eprintln!("kiln: warning: {w}");
    }
    let cap_state = |c: Counting| {
        let sides = c.state(None);
        json!({"sides": state_json(&sides), "caps": state_json(&RenderState { polygon_offset: Some(kiln_render::CAP_OFFSET), ..sides })})
    };
    let skins: Vec<Value> = scene
        .skins
        .iter()
        .map(|s| json!({"joints": s.joints, "inverseBind": f32s(s.inverse_bind.iter().flat_map(|m| m.to_cols_array()))}))
        .collect();
    let light_json: Vec<Value> = lights
        .iter()
        .map(|l| {
            let reach = if l.reach.is_finite() { l.reach } else { -1.0 };
            json!({"packed": l.packed, "world": l.world.to_array(), "reach": reach})
        })
        .collect();
    Ok(json!({
        "format": 3,
        "chunks": programs.chunks,
        "programs": programs.recipes,
        "resolvePrograms": {"picture": resolves, "pictureSky": resolves_sky, "meter": meter},
        "volumeProgram": volume_program,
        "textures": textures.list,
        "lightmapRange": textures.range,
        "primitives": primitives,
        "casters": casters,
        "nodes": nodes_json(scene),
        "roots": scene.roots,
        "skins": skins,
        "animations": animations_json(scene, first.playing),
        "loop": first.looping,
        "draws": draw_json,
        "lights": light_json,
        "plans": plan_json,
        "planOfMode": plan_of_mode,
        "modes": {
            "views": offered_views(lights.len()).into_iter().map(value_name).collect::<Vec<_>>(),
            "lighting": LIGHTING_CYCLE.map(value_name),
            "first": {"view": "final", "lighting": value_name(frame.dynamic_lighting), "shadows": frame.shadows},
        },
        "volumes": {"zpass": cap_state(Counting::ZPass), "zfail": cap_state(Counting::ZFail), "extrusionMargin": EXTRUSION_MARGIN},
        "limits": {
            "vertexVectors": MIN_VERTEX_VECTORS,
            "paletteJoints": palette_joints,
            "baseLightsFragmentVectors": BASE_LIGHTS_FRAGMENT_VECTORS,
            "textureUnits": 3 + kiln_render::limits::MAX_EXTRA_LAYERS,
        },
        "camera": camera,
        "frame": frame_json(frame, lights.is_empty()),
        "exposure": exposure_json(first.auto_exposure),
        "forceZfail": frame.force_zfail,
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
        "sky": f.sky.map(|s| json!({"horizon": s.horizon.to_array(), "zenith": s.zenith.to_array()})),
        "headlight": if headlight { 1.0 } else { 0.0 },
    })
}

/// Eye adaptation as kiln view does it (time constant, the most EV per second, how often
/// the meter is read) and the meter's rule as kiln-render's auto exposure applies it.
fn exposure_json(auto: bool) -> Value {
    use kiln_render::frame::exposure as x;
    json!({
        "adapt": auto,
        "adaptationSeconds": crate::view::ADAPTATION_SECONDS,
        "maxEvPerSecond": crate::view::MAX_EV_PER_SECOND,
        "meterIntervalSeconds": crate::view::METER_INTERVAL_SECONDS,
        "meter": {
            "width": x::METER_WIDTH,
            "range": [x::METER_RANGE.0, x::METER_RANGE.1],
            "midGreyLog2": x::MID_GREY_LOG2,
            "unlitExposedLog2": x::UNLIT_EXPOSED_LOG2,
            "highlight": [x::HIGHLIGHT.0, x::HIGHLIGHT.1],
            "darkestMedian": x::DARKEST_MEDIAN,
            "evLimits": [x::EV_LIMITS.0, x::EV_LIMITS.1],
        },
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
