// What each fuzz target does with one input, shared (by `include!`) between the libFuzzer
// targets in fuzz/fuzz_targets/ and the stable replay test crates/kiln-cli/tests/cli/fuzz_replay.rs,
// so a crash file replays exactly what found it. Every function may return early on input it
// refuses (an `Err` is fine); it panics only where kiln broke a promise.

use std::path::{Path, PathBuf};

/// A folder of this process with nothing in it: relative URIs of a file imported from bytes
/// resolve there and find no file, so the fuzzer never reads the machine's files.
pub fn empty_dir() -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("kiln-fuzz-{}", std::process::id())).join("empty");
        std::fs::create_dir_all(&dir).expect("cannot make the fuzzer's empty folder");
        dir
    })
    .clone()
}

/// The `import` target: GLB or glTF JSON bytes through `kiln_scene::load_from_bytes`, then
/// what `kiln info` and the renderer's upload read from a scene. Errors must be one line.
pub fn import(bytes: &[u8]) -> Option<kiln_scene::Scene> {
    let options = kiln_scene::ImportOptions::default();
    let scene = match kiln_scene::load_from_bytes(bytes, &empty_dir(), Path::new("fuzz.glb"), &options) {
        Ok(scene) => scene,
        Err(e) => {
            let line = e.to_string();
            assert!(!line.contains('\n'), "an import error is more than one line: {line:?}");
            return None;
        }
    };
    let _ = scene.bounds();
    let _ = scene.dynamic_nodes();
    let _ = scene.triangle_count();
    let _ = scene.camera_instances();
    for l in scene.light_instances() {
        assert!(l.light < scene.lights.len(), "a light instance names light {} of {}", l.light, scene.lights.len());
    }
    for i in scene.mesh_instances() {
        for p in &scene.meshes[i.mesh].primitives {
            let _ = scene.material_of(p);
            assert!(p.indices.iter().all(|&v| (v as usize) < p.positions.len()), "an index past the vertex count was accepted");
        }
    }
    Some(scene)
}

/// The base document of the `baked` target: one triangle with TEXCOORD_1 on node 0, a point
/// light on node 1, three 2x2 PNG images (data URIs), as in kiln-scene's baked.rs tests.
fn baked_base() -> serde_json::Value {
    // A 2x2 RGBA PNG (every pixel 10, 20, 30, 40), as base64.
    const PNG_2X2: &str = "iVBORw0KGgoAAAANSUhEUgAAAAIAAAACCAYAAABytg0kAAAAEUlEQVR4nGPgEpHTAGEGGAMADVoBkVUZntoAAAAASUVORK5CYII=";
    let png = format!("data:image/png;base64,{PNG_2X2}");
    // Positions (0,0,0) (1,0,0) (0,1,0), then uvs (0,0) (1,0) (0,1), little-endian f32.
    const BIN: &str = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/";
    serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual", "KILN_lightmaps"],
        "buffers": [{"byteLength": 60, "uri": format!("data:application/octet-stream;base64,{BIN}")}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_1": 1}}]}],
        "images": [{"uri": png}, {"uri": png}, {"uri": png}],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5.0}]}},
        "nodes": [{"mesh": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}}],
        "scenes": [{"nodes": [0, 1]}],
        "scene": 0
    })
}

/// The `baked` target's document: the input is JSON `{"root": R, "nodes": [N0, N1, ...]}`;
/// R becomes the root `KILN_lightmaps` object of [`baked_base`] and each non-null Ni node i's
/// (nodes past the base's two are added, empty). `None` when the input is not such JSON.
pub fn baked_document(bytes: &[u8]) -> Option<Vec<u8>> {
    let input: serde_json::Value = serde_json::from_slice(bytes).ok()?;
    let mut doc = baked_base();
    if let Some(root) = input.get("root") {
        doc["extensions"]["KILN_lightmaps"] = root.clone();
    }
    if let Some(nodes) = input.get("nodes").and_then(serde_json::Value::as_array) {
        let doc_nodes = doc["nodes"].as_array_mut().unwrap();
        for (i, ext) in nodes.iter().enumerate().take(64) {
            if i >= doc_nodes.len() {
                doc_nodes.push(serde_json::json!({}));
            }
            if !ext.is_null() {
                doc_nodes[i]["extensions"]["KILN_lightmaps"] = ext.clone();
            }
        }
    }
    Some(serde_json::to_vec(&doc).unwrap())
}

/// The `baked` target: the KILN_lightmaps reader on [`baked_document`]; what it accepts must
/// hold together (every index it hands on in range).
pub fn baked(bytes: &[u8]) {
    let Some(doc) = baked_document(bytes) else { return };
    let Some(scene) = import(&doc) else { return };
    let Some(baked) = &scene.baked else { return };
    let images = scene.images.len();
    for layer in &baked.layers {
        assert_eq!(layer.pages.len(), baked.page_sizes.len(), "a layer's page count differs from the file's");
        assert!(layer.pages.iter().all(|&p| p < images), "a layer names an image that does not exist");
        assert!(layer.range > 0.0 && layer.range.is_finite(), "a layer's RGBM range is {}", layer.range);
    }
    for inst in &baked.instances {
        assert!(inst.page < baked.page_sizes.len(), "an instance names page {} of {}", inst.page, baked.page_sizes.len());
        assert!(scene.nodes[inst.node].mesh.is_some(), "a lightmapped node has no mesh");
    }
    for map in &baked.world_maps {
        assert!(map.image < images, "a world map names an image that does not exist");
    }
}

/// Scenes the `bake` target bakes: few triangles and instances, so each run stays fast.
const BAKE_MAX_TRIANGLES: usize = 256;
const BAKE_MAX_INSTANCES: usize = 16;
const BAKE_MAX_LIGHTS: usize = 8;

/// The `bake` target: a tiny bake (1 thread, 32-texel pages, a couple of samples) of what
/// imports, then the baked file's writer on the input as a file, whose output kiln's importer
/// must accept (the writer checks this itself: `BakeError::WroteInvalid` is a bug). Returns
/// whether a baked file came out.
pub fn bake(bytes: &[u8]) -> bool {
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).build_global();
    let Some(scene) = import(bytes) else { return false };
    let instances = scene.mesh_instances();
    let triangles: usize =
        instances.iter().map(|i| scene.meshes[i.mesh].primitives.iter().map(|p| p.triangle_count()).sum::<usize>()).sum();
    if instances.is_empty()
        || instances.len() > BAKE_MAX_INSTANCES
        || triangles > BAKE_MAX_TRIANGLES
        || scene.light_instances().len() > BAKE_MAX_LIGHTS
    {
        return false;
    }
    let radius = scene.bounds().radius();
    if !(radius.is_finite() && radius > 1e-6) {
        return false;
    }
    let options = kiln_bake::BakeOptions {
        texels_per_unit: Some(8.0 / radius),
        max_page: 32,
        padding: 1,
        supersample: 1,
        bounces: 1,
        indirect_samples: 2,
        area_samples: 1,
        indirect_filter: 1,
        world_map: Some((Some(8.0 / radius), 1.0)),
        ..Default::default()
    };
    let baked = match kiln_bake::bake(&scene, &options, &kiln_bake::Silent) {
        Ok(b) => b,
        Err(e) => {
            let line = e.to_string();
            assert!(!line.contains('\n'), "a bake error is more than one line: {line:?}");
            return false;
        }
    };
    let dir = empty_dir().parent().unwrap().join("bake");
    std::fs::create_dir_all(&dir).unwrap();
    // Only the input in its folder: the writer reads it again, and nothing else is there.
    let _ = std::fs::remove_file(dir.join("input.glb"));
    let _ = std::fs::remove_file(dir.join("input.gltf"));
    let input = dir.join(if bytes.starts_with(b"glTF") { "input.glb" } else { "input.gltf" });
    std::fs::write(&input, bytes).unwrap();
    match kiln_bake::output::write_baked_glb(&input, &baked.output) {
        Ok(_) => true,
        Err(e @ (kiln_bake::BakeError::WroteInvalid(_) | kiln_bake::BakeError::Inconsistent(_))) => {
            panic!("the writer broke its own output on an input the importer accepted: {e}")
        }
        Err(e) => {
            assert!(!e.to_string().contains('\n'), "a writer error is more than one line: {e}");
            false
        }
    }
}

/// The `frame` target: an imported scene through the CPU side of drawing it, no GL needed:
/// animation poses and CPU skinning, camera framing, light cut-off distances and scissors,
/// shadow casters and their volumes, the u16 and joint-palette batching of every primitive,
/// and the frame plan for every view and light. Scenes past 20,000 triangles are skipped
/// (bounded work per input).
pub fn frame(bytes: &[u8]) -> bool {
    use kiln_render::front::plan::{plan, LightFacts, PlanInput};
    use kiln_render::{Casters, DynamicLighting, FrameOutput, View};
    let Some(mut scene) = import(bytes) else { return false };
    if scene.triangle_count() > 20_000 {
        return false;
    }
    let (w, h) = (16u32, 12u32);
    let aspect = w as f32 / h as f32;
    for a in 0..scene.animations.len().min(4) {
        let (s, e) = (scene.animations[a].start, scene.animations[a].end);
        for t in [s, 0.5 * (s + e), e, e + 1.0] {
            kiln_anim::apply_animation(&mut scene, a, t, kiln_anim::TimeMode::Loop);
        }
    }
    let posed = kiln_anim::skinned_snapshot(&scene);
    let _ = kiln_anim::skinned_bounds(&scene);
    let bounds = posed.bounds();
    let camera = match scene.camera_instances().first() {
        Some(&(node, cam)) => kiln_scene::Camera::from_world_transform(scene.nodes[node].world, scene.cameras[cam].projection),
        None => kiln_scene::Camera::frame_bounds(&bounds, 0.8, aspect, None),
    };
    let view = camera.view;
    let view_proj = camera.projection.matrix(aspect) * view;
    let lights = posed.light_instances();
    let mut facts = Vec::new();
    for l in &lights {
        let def = &posed.lights[l.light];
        let reach = kiln_shadow::light_cutoff_distance(def.intensity, def.range, def.attenuation, 1.0 / 256.0);
        let rect = if reach.is_finite() && reach > 0.0 {
            kiln_shadow::light_scissor(&view_proj, &view, l.position, reach, w, h)
        } else {
            None
        };
        if let Some(r) = rect {
            assert!(r.width > 0 && r.height > 0 && r.x >= 0 && r.y >= 0, "a light scissor {r:?} is empty or off the frame");
            assert!(r.x + r.width <= w as i32 && r.y + r.height <= h as i32, "a light scissor {r:?} runs past the {w}x{h} frame");
        }
        facts.push(LightFacts { mode: def.mode, on_screen: rect.is_some(), casters_all: true, casters_dynamic: false, layered: false });
    }
    for i in posed.mesh_instances() {
        for p in &posed.meshes[i.mesh].primitives {
            let triangles = p.indices.len() / 3;
            for max_vertices in [65_536usize, 300] {
                let joints_of = p.influences.as_ref().map(|inf| {
                    move |v: u32| -> Vec<u16> {
                        let at = v as usize * kiln_scene::MAX_INFLUENCES;
                        (0..kiln_scene::MAX_INFLUENCES).filter(|k| inf.weights[at + k] > 0.0).map(|k| inf.joints[at + k]).collect()
                    }
                });
                let joints_of = joints_of.as_ref().map(|f| f as &dyn Fn(u32) -> Vec<u16>);
                let batches = kiln_render::plan_batches(&p.indices, p.positions.len(), max_vertices, joints_of, 24);
                let planned: usize = batches.iter().map(|b| b.indices.len() / 3).sum();
                assert_eq!(planned, triangles, "the batches hold {planned} of {triangles} triangles");
                for b in &batches {
                    assert!(b.vertices.len() <= max_vertices && b.indices.iter().all(|&v| (v as usize) < b.vertices.len()));
                }
            }
            let caster = kiln_shadow::CasterMesh::new(&p.positions, &p.indices);
            let mut out = Vec::new();
            for l in lights.iter().take(2) {
                let at = glam::Vec4::new(l.position.x, l.position.y, l.position.z, 1.0);
                caster.volume_indices(at, false, kiln_shadow::VolumeParts { caps: true, finite: false }, &mut out);
                assert!(out.iter().all(|&v| (v as usize) < caster.vertex_count() * 2 + 2), "a volume index past its vertices");
            }
        }
    }
    for view in [View::Final, View::Albedo, View::Normals, View::Depth, View::ShadowMask, View::ShadowVolumes, View::Stencil, View::Light, View::Lightmap] {
        for light in [None, Some(0)] {
            // What FrameCtx::new refuses before planning: a per-light view without a light,
            // the lightmap view of an unbaked file.
            if light.is_some_and(|l| l >= facts.len()) || (view.needs_light() && light.is_none()) || (view == View::Lightmap && posed.baked.is_none()) {
                continue;
            }
            let input = PlanInput {
                view,
                baked: posed.baked.is_some(),
                shadows: true,
                scissor: true,
                light,
                casters: Casters::All,
                dynamic_lighting: DynamicLighting::World,
                background: [0.0; 4],
                output: FrameOutput::Picture,
                any_dynamic: !posed.dynamic_nodes().is_empty(),
                lights: facts.clone(),
            };
            let _ = plan(&input);
        }
    }
    true
}
