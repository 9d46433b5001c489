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

use crate::encode::{f32s, state_json, u32s, Programs};
use crate::geometry::{animations_json, caster_json, nodes_json, primitive_json};
use crate::textures::{Textures, MIN_VERTEX_VECTORS};
use anyhow::bail;
use glam::Vec3;
use kiln_gl::RenderState;
use kiln_render::front::plan::{self, PlanInput, Step};
use kiln_render::front::shadows::Counting;
use kiln_render::front::{reflection_probe, source_spec, BakedFacts, FogMode, FrameCtx, Placement, PrebakedTexture};
use kiln_render::limits::{palette_joints_for, BASE_LIGHTS_FRAGMENT_VECTORS, EXTRUSION_MARGIN};
use kiln_render::passes::fullscreen;
use kiln_render::passes::shadow_volume;
use kiln_render::passes::surface::{
    emissive_map, surface_uvs, takes_light_pass, texture_units, DrawTraits, SourceBits, SurfaceTexture, SurfaceVariant, VariantChoice,
};
use kiln_render::{Casters, DrawSet, DynamicLighting, FrameSettings, ToneMap, View};
use kiln_scene::{AlphaMode, Camera, Projection, Scene};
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

/// The dynamic lighting modes in the order kiln view's L key cycles them (then the light
/// probes, where the file has them: [`lighting_cycle`]).
pub const LIGHTING_CYCLE: [DynamicLighting; 4] =
    [DynamicLighting::World, DynamicLighting::WorldDirectional, DynamicLighting::Vertex, DynamicLighting::Pixel];

/// The modes the page's L key cycles for `scene`: [`LIGHTING_CYCLE`], and the probes after
/// per-pixel light where its bake has them, as in kiln view.
fn lighting_cycle(scene: &Scene) -> Vec<DynamicLighting> {
    let mut cycle = LIGHTING_CYCLE.to_vec();
    if scene.baked.as_ref().is_some_and(|b| b.probes.is_some()) {
        cycle.push(DynamicLighting::Probes);
    }
    cycle
}

/// The file's light probes as the page's module loads them (`probes_load`): flat arrays, a
/// cut as four zeros where a tetrahedron has none; `null` without probes.
fn probes_json(scene: &Scene) -> Value {
    let Some(f) = scene.baked.as_ref().and_then(|b| b.probes.as_deref()) else { return Value::Null };
    json!({
        "positions": f32s(f.positions.iter().flat_map(|p| p.to_array())),
        "sh": f32s(f.sh.iter().flat_map(|s| s.0.iter().flat_map(|c| c.to_array()))),
        "tetrahedra": u32s(f.tets.iter().flatten().copied()),
        // As u32 bits: the page reads them back as i32 (-1 on the hull).
        "neighbors": u32s(f.neighbors.iter().flatten().map(|&n| n as u32)),
        "cuts": f32s(f.cuts.iter().flat_map(|c| c.unwrap_or(glam::Vec4::ZERO).to_array())),
    })
}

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
fn offered_views(lights: usize, reflections: bool) -> Vec<View> {
    let mut views = vec![View::Final, View::Albedo, View::Normals, View::Lightmap, View::DiffuseLight];
    if reflections {
        views.push(View::Reflections);
    }
    if lights > 0 {
        views.push(View::ShadowMask);
    }
    views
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
    let reflections = !facts.reflection_probes.is_empty();
    for view in offered_views(lights.len(), reflections) {
        if view == View::Final {
            for lighting in lighting_cycle(scene) {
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
    let mut textures = Textures::new(scene);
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
        // Morphed wherever the mesh has targets: its weights may change while a clip plays.
        let morphed = !p.targets.is_empty() && !scene.meshes[d.mesh].weights.is_empty();
        let prim = *primitive_slot.entry((d.mesh, d.primitive)).or_insert_with(|| {
            primitives.push(primitive_json(p, palette_joints));
            primitives.len() - 1
        });
        let m = scene.material_of(p);
        let base = m.base_color_texture.map(|t| textures.scene_texture(t.texture)).transpose()?;
        let emissive = emissive_map(&m, &mut warnings).map(|t| textures.scene_texture(t)).transpose()?;
        let normal = m.normal_texture.map(|t| textures.scene_texture(t.texture)).transpose()?;
        let metal_rough = m.metallic_roughness_texture.map(|t| textures.scene_texture(t.texture)).transpose()?;
        let occlusion = m.occlusion_texture.map(|t| textures.scene_texture(t.texture)).transpose()?;
        let caster = (volumes && (d.dynamic || static_casters)).then(|| {
            casters.push(caster_json(p, skinned && p.influences.is_some(), morphed, frame.casts_from_proxy(d.dynamic)));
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
            "normalTexture": normal,
            "normalScale": m.normal_scale,
            "metallic": m.metallic,
            "roughness": m.roughness,
            "metallicRoughnessTexture": metal_rough,
            "occlusionTexture": occlusion,
            "occlusionStrength": m.occlusion_strength,
            "uvTransform": surface_uvs(&m).and_then(|(_, t)| t).map(|t| t.to_cols_array()),
            // The weights it is drawn with until a clip sets the node's (`kiln_scene::node_weights`).
            "weights": morphed.then(|| kiln_scene::node_weights(&scene.nodes[d.node], &scene.meshes[d.mesh])),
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
                        if !takes_light_pass(shading, &m) {
                            continue;
                        }
                        // The probe chosen for the draw at the first frame's pose (static draws
                        // keep it; the page does not choose again as dynamic ones move).
                        let reflection = reflection_probe(Some(&facts), shading, d);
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
                                // WebGL1's eight units, and the LOD as a bias: the page asks for
                                // no extension (`environment.glsl`; SwiftShader's derived levels
                                // do not follow the derivatives' estimate the way llvmpipe's do,
                                // so the derived path stays kiln render's).
                                texture_units: kiln_render::passes::surface::GLES2_FRAGMENT_UNITS,
                                environment_lod: kiln_render::passes::surface::EnvironmentLod::Bias,
                            };
                            // The page sums morph targets on the CPU (`geometry::batch_targets_json`):
                            // no displacement attribute.
                            let traits = DrawTraits {
                                alpha: d.alpha,
                                skin_influences,
                                tangents: kiln_render::tangent_stream(p),
                                morph: Default::default(),
                            };
                            let bits = SourceBits { environment: reflection.is_some(), ..SourceBits::of(&spec) };
                            choice.variant(shading, &bits, traits, &m, warnings)
                        };
                        let pixel = variant(true, &mut warnings);
                        let vertex = if pixel.lights { variant(false, &mut warnings) } else { pixel };
                        let directional = pixel.directional || vertex.directional;
                        let (pixel_variant, vertex_variant) = (pixel, vertex);
                        let (pixel, vertex) = (add_surface_program(&mut programs, &pixel), add_surface_program(&mut programs, &vertex));
                        let texture = spec.texture.map(|t| textures.prebaked(t)).transpose()?;
                        let extra = spec.extra.iter().map(|&t| textures.prebaked(t)).collect::<anyhow::Result<Vec<_>>>()?;
                        let direction_map = match spec.direction_map {
                            Some(t) if directional => Some(textures.prebaked(t)?),
                            _ => None,
                        };
                        let soft_page = pixel_variant.soft_page || vertex_variant.soft_page;
                        let soft_map = match spec.soft_map {
                            Some(t) if soft_page => Some(textures.prebaked(t)?),
                            _ => None,
                        };
                        let (scale_offset, projection) = match spec.placement {
                            Placement::Lightmap(so) => (Some(so.to_array()), None),
                            Placement::World(p) => (None, Some(p.to_cols_array())),
                            // The SH the page's module looks up for the draw's node each frame.
                            Placement::Probes => (None, None),
                        };
                        let mut item = json!({
                            "draw": i,
                            "program": [pixel, vertex],
                            "lightmap": texture,
                            "lightmapRange": spec.texture.map(|t| textures.range_of(t)).transpose()?,
                            "layers": extra,
                            "directionMap": direction_map,
                            // The light of the main texture and each layer, where it is a light's
                            // layer (the directional programs turn those by it).
                            "layerLights": spec.texture.iter().chain(&spec.extra).map(|t| match t {
                                PrebakedTexture::Layer { light, .. } => json!(light),
                                _ => Value::Null,
                            }).collect::<Vec<_>>(),
                            "scaleOffset": scale_offset,
                            "worldMapProjection": projection,
                            "directionLight": spec.direction,
                            "probes": spec.placement == Placement::Probes,
                        });
                        // Only items that read a soft direction page name it, and only items
                        // that read a probe name theirs, so other pages' data stays as it was.
                        if soft_page {
                            item["softDirectionMap"] = json!(soft_map);
                        }
                        if pixel_variant.environment || vertex_variant.environment {
                            item["reflection"] = json!(reflection);
                        }
                        items.push(item);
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
    for w in &warnings {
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
    let mut data = json!({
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
        "probes": probes_json(scene),
        "plans": plan_json,
        "planOfMode": plan_of_mode,
        "modes": {
            "views": offered_views(lights.len(), reflections).into_iter().map(value_name).collect::<Vec<_>>(),
            "lighting": lighting_cycle(scene).into_iter().map(value_name).collect::<Vec<_>>(),
            "first": {"view": "final", "lighting": value_name(frame.dynamic_lighting), "shadows": frame.shadows},
        },
        "volumes": {
            "zpass": cap_state(Counting::ZPass),
            "zfail": cap_state(Counting::ZFail),
            "extrusionMargin": EXTRUSION_MARGIN,
                "casterExtents": frame.caster_extents,
        },
        "limits": {
            "vertexVectors": MIN_VERTEX_VECTORS,
            "paletteJoints": palette_joints,
            "baseLightsFragmentVectors": BASE_LIGHTS_FRAGMENT_VECTORS,
            "textureUnits": kiln_render::passes::surface::NORMAL_TEXTURE_UNIT + 1,
        },
        "camera": camera,
        "frame": frame_json(frame, lights.is_empty()),
        "exposure": exposure_json(first.auto_exposure),
    });
    // The reflection probes' cube maps, where the file has them (other pages stay as they were).
    if reflections {
        data["reflectionProbes"] = crate::textures::reflection_probes_json(scene, &facts.reflection_probes)?.into();
    }
    Ok(data)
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

/// Adds a surface program with the units its material textures are read from (kiln-render's
/// `texture_units`): `[sampler, unit, the draw's field]` each. The page binds the base colour,
/// emission and prebaked light on their fixed units itself.
fn add_surface_program(programs: &mut Programs, v: &SurfaceVariant) -> usize {
    let i = programs.add(&v.recipe());
    let units: Vec<Value> = texture_units(v)
        .into_iter()
        .filter_map(|(t, unit)| {
            let field = match t {
                SurfaceTexture::Normal => "normalTexture",
                SurfaceTexture::MetalRoughness => "metallicRoughnessTexture",
                SurfaceTexture::Occlusion => "occlusionTexture",
                // The draw item's, not the material's.
                SurfaceTexture::Direction => "directionMap",
                SurfaceTexture::SoftDirection => "softDirectionMap",
                // The item's reflection probe's cube map.
                SurfaceTexture::Environment => "environment",
                _ => return None,
            };
            Some(json!([t.sampler(), unit, field]))
        })
        .collect();
    programs.recipes[i]["units"] = units.into();
    i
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

/// When the page reads the meter and how large it renders it; the rules that turn the meter
/// into an EV and adapt towards it are kiln-exposure's, run in the page's WebAssembly.
fn exposure_json(auto: bool) -> Value {
    use kiln_render::frame::exposure as x;
    json!({
        "adapt": auto,
        "meterIntervalSeconds": x::METER_INTERVAL_SECONDS,
        "meter": {"width": x::METER_WIDTH},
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
