//! The baked file against the Khronos glTF validator, and back through kiln's importer.
//!
//! A small .gltf (floor, box, light, camera, textures from a file and a data: URI, external
//! .bin) is written, imported, given a hand-made bake (one 16x16 page, a baked and a light layer
//! of gradients, the box rewritten with TEXCOORD_1, one world map) and written as a baked GLB.
//! The validator (`kiln_testkit::validate_gltf`: `tools/validate-gltf.mjs`, npm package gltf-validator)
//! must report no errors; the re-imported `scene.baked` must hold what was written, texel for
//! texel within RGBM precision.

use base64::Engine;
use glam::{Mat4, Vec3, Vec4};
use kiln_bake::output::{write_baked_glb, BakeOutput, WorldMapData};
use kiln_scene::procedural::{box_primitive, plane_primitive};
use kiln_scene::rgbm::{decode as rgbm_decode, encode as rgbm_encode};
use kiln_scene::{LayerKind, LightMode, LightmappedInstance, Primitive, Scene};
use kiln_testkit::{validate_gltf, validator_counts};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

const RANGE: f32 = 8.0;
const PAGE: (u32, u32) = (16, 16);
const MAP: (u32, u32) = (8, 4);

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kiln-validator-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn png(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 4]) -> Vec<u8> {
    let img = image::RgbaImage::from_fn(w, h, |x, y| image::Rgba(f(x, y)));
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png).unwrap();
    out
}

/// Appends a primitive's attributes to `bin` and returns its glTF JSON. `odd` puts the index
/// view at an offset of 2 modulo 4 (valid for u16), which the writer must keep aligned.
fn primitive_json(
    p: &Primitive,
    material: usize,
    bin: &mut Vec<u8>,
    views: &mut Vec<Value>,
    accessors: &mut Vec<Value>,
    odd: bool,
) -> Value {
    let mut view = |bin: &mut Vec<u8>, bytes: Vec<u8>, target: u32, pad: usize| {
        while bin.len() % 4 != pad {
            bin.push(0);
        }
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len(), "target": target}));
        bin.extend_from_slice(&bytes);
        views.len() - 1
    };
    let floats = |v: &mut dyn Iterator<Item = f32>| v.flat_map(f32::to_le_bytes).collect::<Vec<u8>>();
    let n = p.positions.len();
    let mut attributes = serde_json::Map::new();
    let (min, max) = p.positions.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(a, b), &v| (a.min(v), b.max(v)));
    let v = view(bin, floats(&mut p.positions.iter().flat_map(|v| v.to_array())), 34962, 0);
    accessors.push(json!({"bufferView": v, "componentType": 5126, "count": n, "type": "VEC3",
        "min": min.to_array().map(f64::from), "max": max.to_array().map(f64::from)}));
    attributes.insert("POSITION".into(), (accessors.len() - 1).into());
    let v = view(bin, floats(&mut p.normals.iter().flat_map(|v| v.to_array())), 34962, 0);
    accessors.push(json!({"bufferView": v, "componentType": 5126, "count": n, "type": "VEC3"}));
    attributes.insert("NORMAL".into(), (accessors.len() - 1).into());
    for (set, uv) in [(0, &p.uv0), (1, &p.uv1)] {
        if let Some(uv) = uv {
            let v = view(bin, floats(&mut uv.iter().flat_map(|v| v.to_array())), 34962, 0);
            accessors.push(json!({"bufferView": v, "componentType": 5126, "count": n, "type": "VEC2"}));
            attributes.insert(format!("TEXCOORD_{set}"), (accessors.len() - 1).into());
        }
    }
    let idx: Vec<u8> = p.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect();
    let v = view(bin, idx, 34963, if odd { 2 } else { 0 });
    accessors.push(json!({"bufferView": v, "componentType": 5123, "count": p.indices.len(), "type": "SCALAR"}));
    json!({"attributes": attributes, "indices": accessors.len() - 1, "material": material})
}

/// Writes scene.gltf + scene.bin + checker.png into `dir`: node 0 a 4 m floor with TEXCOORD_1,
/// node 1 a box without it, node 2 a mixed point light with attenuation extras, node 3 a camera
/// marked dynamic.
fn write_input(dir: &Path) -> PathBuf {
    let mut floor = plane_primitive(4.0, 2, None);
    floor.uv1 = floor.uv0.clone();
    let cube = box_primitive(Vec3::splat(0.5), None);
    let (mut bin, mut views, mut accessors) = (Vec::new(), Vec::new(), Vec::new());
    let floor_json = primitive_json(&floor, 0, &mut bin, &mut views, &mut accessors, true);
    let cube_json = primitive_json(&cube, 1, &mut bin, &mut views, &mut accessors, false);
    std::fs::write(dir.join("scene.bin"), &bin).unwrap();
    std::fs::write(dir.join("checker.png"), png(4, 4, |x, y| if (x + y) % 2 == 0 { [200, 200, 200, 255] } else { [40, 40, 40, 255] }))
        .unwrap();
    let data_png = base64::engine::general_purpose::STANDARD.encode(png(2, 2, |x, _| [255, 64 * x as u8, 0, 255]));
    let doc = json!({
        "asset": {"version": "2.0", "generator": "kiln validator test"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2, 3], "name": "level"}],
        "nodes": [
            {"name": "floor", "mesh": 0},
            {"name": "box", "mesh": 1, "translation": [0.0, 0.5, 0.0]},
            {"name": "lamp", "translation": [0.0, 2.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "cam", "camera": 0, "translation": [0.0, 1.5, 5.0], "extras": {"dynamic": true}}
        ],
        "meshes": [{"name": "floor", "primitives": [floor_json]}, {"name": "box", "primitives": [cube_json]}],
        "materials": [
            {"name": "floor", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}},
            {"name": "box", "pbrMetallicRoughness": {"baseColorTexture": {"index": 1}, "metallicFactor": 0.0}}
        ],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1}],
        "samplers": [{"magFilter": 9728, "minFilter": 9728}],
        "images": [{"uri": "checker.png"}, {"uri": format!("data:image/png;base64,{data_png}")}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
        "buffers": [{"uri": "scene.bin", "byteLength": bin.len()}],
        "bufferViews": views,
        "accessors": accessors,
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "color": [1.0, 0.9, 0.8], "intensity": 20.0,
            "extras": {"light_mode": "mixed", "constant_attenuation": 1.0, "linear_attenuation": 0.5, "quadratic_attenuation": 0.25}}]}},
        "extras": {"level": "validator test"}
    });
    let path = dir.join("scene.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
    path
}

/// A gradient over the page, per layer a different one, with zeros, tiny values and values up
/// to the range.
fn gradient(layer: u32, w: u32, h: u32) -> Vec<[f32; 3]> {
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (u, v) = (x as f32 / (w - 1) as f32, y as f32 / (h - 1) as f32);
            match layer {
                0 => [u * RANGE, v * 0.5 * RANGE, 0.02 * RANGE * (1.0 - u)],
                1 => [(u * v) * 3.0, 0.001 * (x + y) as f32, if x == y { 0.0 } else { 1.5 }],
                _ => [v * 0.25 * RANGE, u * v * RANGE, 0.7],
            }
        })
        .collect()
}

fn bake_output(scene: &Scene) -> BakeOutput {
    let mut cube = scene.meshes[1].primitives[0].clone();
    cube.uv1 = Some(cube.uv0.as_ref().unwrap().iter().map(|&uv| uv * 0.5).collect());
    // Top-down: u = (x + 2) / 4, v = (z + 2) / 4 over the 4 m floor.
    let projection = Mat4::from_cols(
        Vec4::new(0.25, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 0.25, 0.0, 0.0),
        Vec4::new(0.5, 0.5, 0.0, 1.0),
    );
    BakeOutput {
        page_sizes: vec![PAGE],
        layers: vec![
            (LayerKind::Baked, vec![gradient(0, PAGE.0, PAGE.1)]),
            (LayerKind::Light { light: 0 }, vec![gradient(1, PAGE.0, PAGE.1)]),
        ],
        instances: vec![
            LightmappedInstance { node: 0, page: 0, scale_offset: Vec4::new(0.5, 0.5, 0.0, 0.0) },
            LightmappedInstance { node: 1, page: 0, scale_offset: Vec4::new(0.5, 0.25, 0.5, 0.125) },
        ],
        primitives: [((1, 0), cube)].into_iter().collect(),
        sides_baked_apart: Default::default(),
        world_maps: vec![WorldMapData {
            light: None,
            width: MAP.0,
            height: MAP.1,
            texels: gradient(2, MAP.0, MAP.1),
            projection,
            height_above_floor: 1.0,
        }],
        light_modes: Vec::new(),
        sky: Some(kiln_scene::Sky { horizon: Vec3::new(0.5, 0.6, 0.8), zenith: Vec3::new(0.2, 0.3, 1.2) }),
        probes: None,
        direction: None,
        soft_direction: None,
        reflections: Vec::new(),
    }
}

/// The bound `rgbm_encode` promises for `value` at `range`: half a step of m * range / 255.
fn bound(value: [f32; 3], range: f32) -> f32 {
    let max = value.iter().fold(0.0f32, |a, &v| a.max(v.clamp(0.0, range)));
    let m = (max / range * 255.0).ceil().clamp(1.0, 255.0) / 255.0;
    0.5 * m * range / 255.0 * 1.0001 + 1e-6
}

/// Every texel of `image` (RGBM with `range`) decodes to `written` within the RGBM bound; the
/// largest channel of texels above 5% of the range within 1%.
fn assert_texels(scene: &Scene, (image, range): (usize, f32), size: (u32, u32), written: &[[f32; 3]], what: &str) {
    let img = &scene.images[image];
    assert_eq!((img.width, img.height), size, "{what}: image size");
    for y in 0..size.1 {
        for x in 0..size.0 {
            let w = written[(y * size.0 + x) as usize];
            let d = rgbm_decode(img.pixel(x, y), range);
            assert_eq!(img.pixel(x, y), rgbm_encode(w, range), "{what} texel ({x}, {y}): stored bytes");
            for c in 0..3 {
                assert!((d[c] - w[c]).abs() <= bound(w, range), "{what} texel ({x}, {y}): wrote {w:?}, decoded {d:?}");
            }
            let max = w[0].max(w[1]).max(w[2]);
            if max > 0.05 * range {
                let c = (0..3).max_by(|&a, &b| w[a].total_cmp(&w[b])).unwrap();
                assert!((d[c] - w[c]).abs() / w[c] < 0.01, "{what} texel ({x}, {y}): wrote {w:?}, decoded {d:?}");
            }
        }
    }
}

#[test]
fn baked_glb_passes_the_validator_and_round_trips() {
    let dir = temp_dir("round-trip");
    let input = write_input(&dir);
    let scene = kiln_scene::load(&input, &Default::default()).expect("import the input");
    assert!(scene.meshes[1].primitives[0].uv1.is_none());
    let out = bake_output(&scene);
    let glb = write_baked_glb(&input, &out).expect("write the baked file");
    let baked_path = dir.join("baked.glb");
    std::fs::write(&baked_path, &glb).unwrap();

    if let Some(report) = validate_gltf(&[&input, &baked_path]) {
        assert_eq!(validator_counts(&report, &input).0, 0, "the input fixture itself is invalid");
        let (errors, warnings) = validator_counts(&report, &baked_path);
        assert_eq!(errors, 0, "the baked file has validator errors:\n{report}");
        eprintln!("baked file: numErrors={errors} numWarnings={warnings}");
    }

    // The JSON says what docs/FORMAT.md says.
    let json: Value = {
        let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&glb[20..20 + len]).unwrap()
    };
    assert!(json["extensionsUsed"].as_array().unwrap().iter().any(|e| e == "KILN_lightmaps"));
    assert!(json.get("extensionsRequired").is_none());
    assert_eq!(json["buffers"].as_array().unwrap().len(), 1);
    assert!(json["buffers"][0].get("uri").is_none());
    assert!(json["images"].as_array().unwrap().iter().all(|i| i.get("uri").is_none() && i.get("mimeType").is_some()));
    assert_eq!(json["extensions"]["KILN_lightmaps"]["version"], 1);
    assert_eq!(json["extensions"]["KILN_lightmaps"]["encoding"]["type"], "RGBM");
    assert_eq!(json["extras"]["level"], "validator test");
    // The floor's u16 indices sat at 2 modulo 4 in the input; they still do.
    let floor_indices = &json["accessors"][json["meshes"][0]["primitives"][0]["indices"].as_u64().unwrap() as usize];
    let view = &json["bufferViews"][floor_indices["bufferView"].as_u64().unwrap() as usize];
    assert_eq!(view["byteOffset"].as_u64().unwrap() % 4, 2, "{view}");

    let back = kiln_scene::load(&baked_path, &Default::default()).expect("re-import the baked file");
    let baked = back.baked.as_ref().expect("scene.baked");
    // Each layer and map has the range of its own brightest texel; the file's is the largest.
    let ranges: Vec<f32> = out.layers.iter().map(|(_, p)| kiln_bake::output::rgbm_range_of(p.iter().flatten())).collect();
    assert_eq!(baked.layers.iter().map(|l| l.range).collect::<Vec<_>>(), ranges);
    assert_eq!((ranges[0], ranges[1]), (RANGE, 3.0));
    assert_eq!(baked.world_maps[0].range, RANGE);
    assert_eq!(baked.rgbm_range, RANGE);
    assert_eq!(baked.sky, out.sky);
    assert_eq!(baked.page_sizes, vec![PAGE]);
    assert_eq!(baked.layers.iter().map(|l| l.kind.clone()).collect::<Vec<_>>(), vec![LayerKind::Baked, LayerKind::Light { light: 0 }]);
    assert_eq!(baked.instances, out.instances);
    assert_eq!(baked.world_maps.len(), 1);
    let map = &baked.world_maps[0];
    assert_eq!(map.light, None);
    assert_eq!(map.projection, out.world_maps[0].projection);
    assert_eq!(map.height, 1.0);
    for (layer, (_, pages)) in baked.layers.iter().zip(&out.layers) {
        assert_texels(&back, (layer.pages[0], layer.range), PAGE, &pages[0], &format!("layer {:?}", layer.kind));
    }
    assert_texels(&back, (map.image, map.range), MAP, &out.world_maps[0].texels, "world map");

    // The rest of the scene came through: the rewritten box, the untouched floor, textures,
    // light extras, node extras.
    let cube = &back.meshes[1].primitives[0];
    assert_eq!(cube.positions, out.primitives[&(1, 0)].positions);
    assert_eq!(cube.uv1, out.primitives[&(1, 0)].uv1);
    assert_eq!(cube.indices, out.primitives[&(1, 0)].indices);
    assert_eq!(back.meshes[0].primitives[0].positions, scene.meshes[0].primitives[0].positions);
    assert_eq!(back.meshes[0].primitives[0].uv1, scene.meshes[0].primitives[0].uv1);
    assert_eq!(&back.images[..2], &scene.images[..2]);
    assert_eq!(back.textures, scene.textures);
    assert_eq!(back.lights, scene.lights);
    assert_eq!(back.lights[0].mode, LightMode::Mixed);
    assert_eq!(back.lights[0].attenuation, Some([1.0, 0.5, 0.25]));
    assert!(back.nodes[3].marked_dynamic);
    assert_eq!(back.cameras, scene.cameras);
    assert!(!back.warnings.iter().any(|w| w.contains("KILN")), "{:?}", back.warnings);

    // Re-baking the baked file replaces the extension and drops the old lightmap images.
    let mut again = bake_output(&back);
    again.layers.truncate(1);
    again.layers[0].1[0] = gradient(2, PAGE.0, PAGE.1);
    again.world_maps.clear();
    again.instances.truncate(1);
    let glb2 = write_baked_glb(&baked_path, &again).expect("re-bake");
    let rebaked_path = dir.join("rebaked.glb");
    std::fs::write(&rebaked_path, &glb2).unwrap();
    if let Some(report) = validate_gltf(&[&rebaked_path]) {
        assert_eq!(validator_counts(&report, &rebaked_path).0, 0, "the re-baked file has validator errors:\n{report}");
    }
    let back2 = kiln_scene::load(&rebaked_path, &Default::default()).expect("re-import the re-baked file");
    let baked2 = back2.baked.as_ref().unwrap();
    assert_eq!(back2.images.len(), 3, "two scene images and one lightmap page");
    assert_eq!(baked2.layers.len(), 1);
    assert_eq!(baked2.instances, again.instances);
    assert!(baked2.world_maps.is_empty());
    assert_texels(&back2, (baked2.layers[0].pages[0], baked2.layers[0].range), PAGE, &again.layers[0].1[0], "re-baked layer");
    assert_eq!(back2.meshes[1].primitives[0].uv1, again.primitives[&(1, 0)].uv1);
    // Rewriting the box twice does not grow the file by the box twice: the first bake's
    // accessors were retired and reused.
    assert!(glb2.len() < glb.len(), "re-baked {} bytes, baked {}", glb2.len(), glb.len());
    // KILN_KEEP=1 keeps the files (scene.gltf, baked.glb, rebaked.glb) to look at.
    if std::env::var_os("KILN_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}

type JsonEdit = fn(&mut Value);
type OutputEdit = fn(&mut BakeOutput);

/// A baked GLB with its JSON replaced.
fn with_json(glb: &[u8], f: impl FnOnce(&mut Value)) -> Vec<u8> {
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let mut json: Value = serde_json::from_slice(&glb[20..20 + len]).unwrap();
    f(&mut json);
    let mut text = serde_json::to_vec(&json).unwrap();
    text.resize(text.len().div_ceil(4) * 4, b' ');
    let rest = &glb[20 + len..];
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((20 + text.len() + rest.len()) as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(rest);
    out
}

#[test]
fn hostile_baked_files_are_refused_with_one_line() {
    let dir = temp_dir("hostile");
    let input = write_input(&dir);
    let scene = kiln_scene::load(&input, &Default::default()).unwrap();
    let glb = write_baked_glb(&input, &bake_output(&scene)).unwrap();
    let cases: Vec<(JsonEdit, &str)> = vec![
        (|j| j["extensions"]["KILN_lightmaps"]["layers"][0]["images"][0] = json!(99), "image 99 does not exist"),
        (|j| j["extensions"]["KILN_lightmaps"]["layers"][1]["images"] = json!([]), "has 0 page images but the file has 1 pages"),
        (|j| j["nodes"][1]["extensions"]["KILN_lightmaps"]["scaleOffset"] = json!([1, 2]), "scaleOffset must be 4 finite numbers"),
        (|j| j["extensions"]["KILN_lightmaps"]["encoding"]["range"] = json!(-2), "range must be a positive number"),
        (
            |j| {
                j["extensions"]["KILN_lightmaps"]["worldMaps"][0].as_object_mut().unwrap().remove("projection");
            },
            "projection is missing",
        ),
        (|j| j["extensions"]["KILN_lightmaps"]["worldMaps"][0]["width"] = json!(9), "is 8x4 texels but its page or map is 9x4"),
        (|j| j["extensions"]["KILN_lightmaps"]["directional"] = json!({"images": []}), "directional has 0 page images but the file has 1"),
        (|j| j["extensions"]["KILN_lightmaps"]["directional"] = json!({"pages": [0]}), "directional.images is missing"),
        (
            // A direction page the size of the world map, not of its page.
            |j| {
                j["extensions"]["KILN_lightmaps"]["directional"] =
                    json!({"images": [j["extensions"]["KILN_lightmaps"]["worldMaps"][0]["image"]]})
            },
            "directional.images[0]",
        ),
        (
            |j| {
                let page = j["extensions"]["KILN_lightmaps"]["layers"][0]["images"][0].clone();
                j["extensions"]["KILN_lightmaps"]["directional"] = json!({"images": [page], "soft": [page, page]})
            },
            "directional.soft has 2 page images but the file has 1 pages",
        ),
        (
            // A soft direction page the size of the world map.
            |j| {
                let page = j["extensions"]["KILN_lightmaps"]["layers"][0]["images"][0].clone();
                let map = j["extensions"]["KILN_lightmaps"]["worldMaps"][0]["image"].clone();
                j["extensions"]["KILN_lightmaps"]["directional"] = json!({"images": [page], "soft": [map]})
            },
            "directional.soft[0]",
        ),
    ];
    for (mutate, needle) in cases {
        let path = dir.join("hostile.glb");
        std::fs::write(&path, with_json(&glb, mutate)).unwrap();
        let e = kiln_scene::load(&path, &Default::default()).expect_err("a hostile file was accepted").to_string();
        assert!(e.contains(needle), "{e:?} does not say {needle:?}");
        assert!(!e.contains('\n') && e.contains("hostile.glb"), "{e:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn inconsistent_bake_outputs_are_refused() {
    let dir = temp_dir("inconsistent");
    let input = write_input(&dir);
    let scene = kiln_scene::load(&input, &Default::default()).unwrap();
    let cases: Vec<(OutputEdit, &str)> = vec![
        (|o| o.sky = Some(kiln_scene::Sky::uniform(Vec3::new(1.0, f32::NAN, 0.0))), "sky's radiance"),
        (|o| o.layers[1].1[0].pop().map(|_| ()).unwrap(), "holds 255 texels"),
        (|o| o.instances[0].page = 3, "page 3"),
        (|o| o.direction = Some(vec![]), "the direction pages are 0, not one per page (1)"),
        (|o| o.direction = Some(vec![vec![[0.0; 3]; 3]]), "direction page 0 holds 3 texels"),
        (|o| o.soft_direction = Some(vec![vec![[0.0; 3]; 256]]), "soft direction pages need direction pages"),
        (
            |o| {
                o.direction = Some(vec![vec![[0.0; 3]; 256]]);
                o.soft_direction = Some(vec![vec![[0.0; 3]; 5]]);
            },
            "soft direction page 0 holds 5 texels",
        ),
        (
            |o| {
                o.primitives.clear();
            },
            "mesh 1 primitive 0 has no TEXCOORD_1",
        ),
        (|o| o.primitives.get_mut(&(1, 0)).unwrap().indices.extend([0, 1, 9999]), "index 9999"),
        (
            |o| {
                o.primitives.insert((5, 0), Primitive::default());
            },
            "rewritten mesh 5 primitive 0",
        ),
        (|o| o.layers[1].0 = LayerKind::Light { light: 4 }, "light 4 does not exist"),
    ];
    for (mutate, needle) in cases {
        let mut out = bake_output(&scene);
        mutate(&mut out);
        let e = write_baked_glb(&input, &out).expect_err("an inconsistent bake was written").to_string();
        assert!(e.contains(needle), "{e:?} does not say {needle:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn glb_json(glb: &[u8]) -> Value {
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&glb[20..20 + len]).unwrap()
}

/// The materials the primitives of `node`'s mesh draw with.
fn node_materials(json: &Value, node: usize) -> Vec<usize> {
    let mesh = json["nodes"][node]["mesh"].as_u64().unwrap() as usize;
    json["meshes"][mesh]["primitives"].as_array().unwrap().iter().map(|p| p["material"].as_u64().unwrap() as usize).collect()
}

/// `--lightmap-format`: `rgbm` is the file kiln always wrote, byte for byte; `both` adds the
/// draft EXT_lightmap (validator-clean) whose bytes times `intensity` are π times every layer
/// summed, within half an 8-bit step of the page's scale (plus the layers' RGBM precision: the
/// sum is of what was written, not decoded); every lightmapped node gets materials of its own
/// with its atlas placement as KHR_texture_transform (a mesh two nodes share is copied for the
/// second), and a dynamic node that shares the box's mesh and material stays unlightmapped;
/// `ext` writes no KILN_lightmaps at all.
#[test]
fn ext_lightmap_holds_every_layer_summed_on_per_node_materials() {
    use kiln_bake::output::{write_baked_glb_as, LightmapFormat};
    let dir = temp_dir("ext-lightmap");
    let input = write_input(&dir);
    // Node 4: a second floor drawing mesh 0 (lightmapped); node 5: a dynamic box drawing mesh 1.
    let mut doc: Value = serde_json::from_slice(&std::fs::read(&input).unwrap()).unwrap();
    doc["nodes"].as_array_mut().unwrap().extend([
        json!({"name": "floor2", "mesh": 0, "translation": [5.0, 0.0, 0.0]}),
        json!({"name": "moving box", "mesh": 1, "translation": [0.0, 0.5, 3.0], "extras": {"dynamic": true}}),
    ]);
    doc["scenes"][0]["nodes"] = json!([0, 1, 2, 3, 4, 5]);
    std::fs::write(&input, serde_json::to_vec(&doc).unwrap()).unwrap();
    let scene = kiln_scene::load(&input, &Default::default()).unwrap();
    let mut out = bake_output(&scene);
    out.instances.push(LightmappedInstance { node: 4, page: 0, scale_offset: Vec4::new(0.5, 0.5, 0.0, 0.5) });
    let options = kiln_scene::ImportOptions::default();

    let rgbm = write_baked_glb_as(&input, &out, &options, LightmapFormat::Rgbm).unwrap();
    assert_eq!(rgbm, write_baked_glb(&input, &out).unwrap(), "rgbm alone is the file kiln wrote before");
    assert!(!String::from_utf8_lossy(&rgbm).contains("EXT_lightmap"));

    let both = write_baked_glb_as(&input, &out, &options, LightmapFormat::Both).unwrap();
    let path = dir.join("both.glb");
    std::fs::write(&path, &both).unwrap();
    if let Some(report) = validate_gltf(&[&path]) {
        assert_eq!(validator_counts(&report, &path).0, 0, "EXT_lightmap file has validator errors:\n{report}");
    }
    let json = glb_json(&both);
    let used: Vec<&str> = json["extensionsUsed"].as_array().unwrap().iter().filter_map(Value::as_str).collect();
    assert!(used.contains(&"EXT_lightmap") && used.contains(&"KHR_texture_transform") && used.contains(&"KILN_lightmaps"), "{used:?}");
    assert!(json.get("extensionsRequired").is_none());
    // kiln's own reading of the file is what it was.
    let back = kiln_scene::load(&path, &Default::default()).unwrap();
    assert_eq!(back.baked.as_ref().unwrap().instances, out.instances);
    assert!(!back.warnings.iter().any(|w| w.contains("EXT_lightmap")), "kiln's own second encoding is no news: {:?}", back.warnings);

    let mut seen = std::collections::BTreeSet::new();
    let mut texture = None;
    for inst in &out.instances {
        for m in node_materials(&json, inst.node) {
            assert!(seen.insert(m), "material {m} carries two nodes' lightmaps");
            let e = &json["materials"][m]["extensions"]["EXT_lightmap"];
            assert_eq!(e["texCoord"], 1, "node {}: {e}", inst.node);
            let so = inst.scale_offset;
            assert_eq!(e["extensions"]["KHR_texture_transform"], json!({"offset": [so.z, so.w], "scale": [so.x, so.y]}));
            texture = Some((e["index"].as_u64().unwrap() as usize, e["intensity"].as_f64().unwrap()));
        }
    }
    assert_ne!(json["nodes"][0]["mesh"], json["nodes"][4]["mesh"], "the shared floor mesh was copied");
    assert_eq!(json["nodes"][5]["mesh"], 1, "the dynamic box keeps the original mesh");
    assert_ne!(json["nodes"][1]["mesh"], 1);
    for m in node_materials(&json, 5) {
        assert!(json["materials"][m].pointer("/extensions/EXT_lightmap").is_none(), "the dynamic box got a lightmap");
    }
    assert_eq!(json["materials"][1]["name"], "box", "the box's own material is the dynamic box's, untouched");

    // The texels: one page, normalised by the brightest summed channel.
    let (texture, intensity) = texture.unwrap();
    let image = json["textures"][texture]["source"].as_u64().unwrap() as usize;
    let (w, h) = PAGE;
    let sum: Vec<[f32; 3]> =
        out.layers[0].1[0].iter().zip(&out.layers[1].1[0]).map(|(a, b)| [a[0] + b[0], a[1] + b[1], a[2] + b[2]]).collect();
    let scale = kiln_bake::output::rgbm_range_of(&sum);
    assert!((intensity - std::f64::consts::PI * scale as f64).abs() < 1e-4, "intensity {intensity}, scale {scale}");
    let img = &back.images[image];
    assert_eq!((img.width, img.height), (w, h));
    let mut worst = 0.0f32;
    for y in 0..h {
        for x in 0..w {
            let px = img.pixel(x, y);
            let want = sum[(y * w + x) as usize];
            for c in 0..3 {
                let got = px[c] as f32 / 255.0 * intensity as f32 / std::f32::consts::PI;
                worst = worst.max((got - want[c]).abs() / (0.5 * scale / 255.0));
            }
            assert_eq!(px[3], 255, "EXT_lightmap data is opaque RGB");
        }
    }
    assert!(worst <= 1.0001, "worst error {worst} half-steps");
    assert!(worst > 0.5, "the bound is near tight ({worst})");

    // ext alone: no KILN_lightmaps, no RGBM images; kiln reads the file as unbaked.
    let ext = write_baked_glb_as(&input, &out, &options, LightmapFormat::Ext).unwrap();
    let path = dir.join("ext.glb");
    std::fs::write(&path, &ext).unwrap();
    if let Some(report) = validate_gltf(&[&path]) {
        assert_eq!(validator_counts(&report, &path).0, 0, "ext-only file has validator errors:\n{report}");
    }
    let json = glb_json(&ext);
    assert!(json["extensions"].get("KILN_lightmaps").is_none() && !json["extensionsUsed"].to_string().contains("KILN"), "{json}");
    assert!(json["nodes"].as_array().unwrap().iter().all(|n| n.pointer("/extensions/KILN_lightmaps").is_none()));
    assert_eq!(json["images"].as_array().unwrap().len(), 3, "the input's two images and one EXT_lightmap page");
    let unbaked = kiln_scene::load(&path, &Default::default()).unwrap();
    assert!(unbaked.baked.is_none());
    // Without kiln's own extension the draft is news: one line names it and its materials.
    assert!(unbaked.warnings.iter().any(|w| w.starts_with("not drawn: EXT_lightmap (material")), "{:?}", unbaked.warnings);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Direction pages decode as FORMAT.md says, without kiln's decoder: d = normalize(2 rgb - 1)
/// is the irradiance vector's direction within the bytes' step, and m = a / (1 - a) its length
/// over the baked texel's luminance within the step of a; texels with no vector hold
/// (128, 128, 128, 0).
#[test]
fn direction_pages_decode_as_the_format_says() {
    let dir = temp_dir("direction-pages");
    let input = write_input(&dir);
    let scene = kiln_scene::load(&input, &Default::default()).unwrap();
    let mut out = bake_output(&scene);
    let (w, h) = PAGE;
    let baked = out.layers[0].1[0].clone();
    let vectors: Vec<[f32; 3]> = (0..w * h)
        .map(|i| match i % 7 {
            0 => [0.0; 3],
            k => {
                let t = i as f32 * 0.37;
                (Vec3::new(t.sin(), t.cos() * 0.8, 0.3 * k as f32).normalize() * 0.2 * k as f32).to_array()
            }
        })
        .collect();
    out.direction = Some(vec![vectors.clone()]);
    let path = dir.join("directional.glb");
    std::fs::write(&path, write_baked_glb(&input, &out).unwrap()).unwrap();
    let back = kiln_scene::load(&path, &Default::default()).unwrap();
    let pages = &back.baked.as_ref().unwrap().directional;
    assert_eq!(pages.len(), 1);
    let img = &back.images[pages[0]];
    assert_eq!((img.width, img.height), PAGE);
    let mut checked = 0;
    for (i, (v, e0)) in vectors.iter().zip(&baked).enumerate() {
        let px = &img.rgba8[i * 4..i * 4 + 4];
        let v = Vec3::from(*v);
        let lum = 0.2126 * e0[0] + 0.7152 * e0[1] + 0.0722 * e0[2];
        if v == Vec3::ZERO || lum <= 0.0 {
            assert_eq!(px, [128, 128, 128, 0], "texel {i}");
            continue;
        }
        let d = (Vec3::new(px[0] as f32, px[1] as f32, px[2] as f32) / 255.0 * 2.0 - Vec3::ONE).normalize();
        assert!(d.dot(v.normalize()) > 0.9998, "texel {i}: direction {d} for {v}");
        let a = px[3] as f32 / 255.0;
        let want = (v.length() / lum).min(254.0);
        let step = 0.5 / 255.0;
        let (lo, hi) = ((a - step) / (1.0 - a + step), (a + step) / (1.0 - a - step));
        assert!((lo..=hi).contains(&want), "texel {i}: m {} from a = {}, want {want}", a / (1.0 - a), px[3]);
        checked += 1;
    }
    assert!(checked > 100, "{checked} texels checked");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Soft direction pages decode as FORMAT.md says, without kiln's decoder: G' = g s with s =
/// normalize(2 rgb - 1) and g = a / (1 - a), within the bytes' steps; G' = 0 is (128, 128,
/// 128, 0); the importer names them beside the direction pages.
#[test]
fn soft_direction_pages_decode_as_the_format_says() {
    let dir = temp_dir("soft-direction-pages");
    let input = write_input(&dir);
    let scene = kiln_scene::load(&input, &Default::default()).unwrap();
    let mut out = bake_output(&scene);
    let (w, h) = PAGE;
    let deviations: Vec<[f32; 3]> = (0..w * h)
        .map(|i| match i % 5 {
            0 => [0.0; 3],
            k => {
                let t = i as f32 * 0.61;
                (Vec3::new(t.cos(), t.sin(), 0.4 - 0.2 * k as f32).normalize() * 0.15 * k as f32).to_array()
            }
        })
        .collect();
    out.direction = Some(vec![vec![[0.0; 3]; (w * h) as usize]]);
    out.soft_direction = Some(vec![deviations.clone()]);
    let path = dir.join("soft.glb");
    std::fs::write(&path, write_baked_glb(&input, &out).unwrap()).unwrap();
    let back = kiln_scene::load(&path, &Default::default()).unwrap();
    let b = back.baked.as_ref().unwrap();
    assert_eq!((b.directional.len(), b.soft_directional.len()), (1, 1));
    let img = &back.images[b.soft_directional[0]];
    assert_eq!((img.width, img.height), PAGE);
    let mut checked = 0;
    for (i, v) in deviations.iter().enumerate() {
        let px = &img.rgba8[i * 4..i * 4 + 4];
        let v = Vec3::from(*v);
        if v == Vec3::ZERO {
            assert_eq!(px, [128, 128, 128, 0], "texel {i}");
            continue;
        }
        let s = (Vec3::new(px[0] as f32, px[1] as f32, px[2] as f32) / 255.0 * 2.0 - Vec3::ONE).normalize();
        assert!(s.dot(v.normalize()) > 0.9998, "texel {i}: direction {s} for {v}");
        let a = px[3] as f32 / 255.0;
        let step = 0.5 / 255.0;
        let (lo, hi) = ((a - step) / (1.0 - a + step), (a + step) / (1.0 - a - step));
        assert!((lo..=hi).contains(&v.length()), "texel {i}: g {} from a = {}, want {}", a / (1.0 - a), px[3], v.length());
        checked += 1;
    }
    assert!(checked > 100, "{checked} texels checked");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reflection_probes_pass_the_validator_and_go_on_a_re_bake() {
    let dir = temp_dir("reflections");
    let input = write_input(&dir);
    let scene = kiln_scene::load(&input, &Default::default()).expect("import the input");
    let mut out = bake_output(&scene);
    let size = 4u32;
    let levels: Vec<[Vec<[f32; 3]>; 6]> = (0..3)
        .map(|k| std::array::from_fn(|f| vec![[0.1 * f as f32, 0.5, 1.0 + k as f32]; ((size >> k) * (size >> k)) as usize]))
        .collect();
    let range = kiln_bake::output::rgbm_range_of(levels[0].iter().flatten());
    let pngs = levels
        .iter()
        .enumerate()
        .map(|(k, faces)| faces.clone().map(|f| kiln_bake::output::rgbm_png(&f, size >> k, size >> k, range).unwrap()))
        .collect();
    let room = kiln_scene::Aabb { min: Vec3::new(-2.0, 0.0, -2.0), max: Vec3::new(2.0, 3.0, 2.0) };
    out.reflections = vec![kiln_bake::output::ReflectionCapture {
        position: Vec3::new(0.0, 1.0, 0.0),
        influence: room,
        parallax: Some(room),
        size,
        range,
        levels,
        pngs,
    }];
    let path = dir.join("baked.glb");
    std::fs::write(&path, write_baked_glb(&input, &out).unwrap()).unwrap();
    if let Some(report) = validate_gltf(&[&path]) {
        assert_eq!(validator_counts(&report, &path).0, 0, "the baked file has validator errors:\n{report}");
    }
    let back = kiln_scene::load(&path, &Default::default()).unwrap();
    let probes = &back.baked.as_ref().unwrap().reflection_probes;
    assert_eq!(probes.len(), 1);
    assert_eq!((probes[0].size, probes[0].levels.len(), probes[0].parallax), (4, 3, Some(room)));
    let with = back.images.len();
    out.reflections.clear();
    let again = dir.join("again.glb");
    std::fs::write(&again, write_baked_glb(&path, &out).unwrap()).unwrap();
    let back2 = kiln_scene::load(&again, &Default::default()).unwrap();
    assert!(back2.baked.as_ref().unwrap().reflection_probes.is_empty());
    assert_eq!(back2.images.len(), with - 18, "the 18 faces of the first bake are gone");
    if std::env::var_os("KILN_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}
