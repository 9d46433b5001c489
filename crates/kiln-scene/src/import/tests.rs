//! The importer's refusals and repairs on small documents built here.

use super::*;
use base64::Engine;
use serde_json::{json, Value};
use std::time::{Duration, Instant};

/// One triangle, its buffer in a data: URI.
fn triangle() -> Value {
    let mut bin: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|f| f.to_le_bytes()).collect();
    bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    let uri = format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bin));
    json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "buffers": [{"byteLength": 42, "uri": uri}]
    })
}

fn import(doc: &Value) -> Result<Scene, String> {
    let bytes = serde_json::to_vec(doc).unwrap();
    load_from_bytes(&bytes, Path::new("."), Path::new("test.gltf"), &ImportOptions::default()).map_err(|e| e.to_string())
}

#[track_caller]
fn refused(doc: &Value, needle: &str) {
    match import(doc) {
        Ok(_) => panic!("accepted; expected an error holding {needle:?}"),
        Err(e) => assert!(e.contains(needle) && !e.contains('\n'), "{e}"),
    }
}

#[test]
fn the_triangle_imports() {
    let s = import(&triangle()).unwrap();
    assert_eq!(s.triangle_count(), 1);
}

#[test]
fn versions_other_than_2_x_are_refused() {
    let mut d = triangle();
    for (version, min, needle) in
        [("1.0", None, "asset.version \"1.0\""), ("3.0", None, "2.x only"), ("2.0", Some("2.1"), "asset.minVersion")]
    {
        d["asset"] = json!({"version": version});
        if let Some(m) = min {
            d["asset"]["minVersion"] = json!(m);
        }
        refused(&d, needle);
    }
    d["asset"] = json!({"version": "2.1", "minVersion": "2.0"});
    import(&d).unwrap();
}

#[test]
fn what_the_gltf_crate_would_panic_on_is_refused() {
    let mut d = triangle();
    d["meshes"][0]["primitives"] = json!([]);
    refused(&d, "meshes[0].primitives");

    let mut d = triangle();
    d["images"] = json!([{}]);
    refused(&d, "images[0]: it has neither a uri nor a bufferView");

    let mut d = triangle();
    d["accessors"].as_array_mut().unwrap().push(json!({"bufferView": 1, "componentType": 5126, "count": 1, "type": "SCALAR"}));
    d["animations"] =
        json!([{"samplers": [{"input": 2, "output": 2}], "channels": [{"sampler": 0, "target": {"node": 57, "path": "translation"}}]}]);
    refused(&d, "animations[0].channels[0].target.node: node 57 does not exist (the file has 1 nodes)");
    d["animations"][0]["channels"][0]["target"] = json!({"node": 0, "path": "colour"});
    refused(&d, "animations[0].channels[0].target.path");

    let mut d = triangle();
    d["cameras"] = json!([{"type": "orthographic"}]);
    refused(&d, "cameras[0].orthographic: missing");
}

#[test]
fn cameras_and_lights_outside_the_spec_are_refused() {
    let ortho =
        |x: f32, y: f32, n: f32, f: f32| json!({"type": "orthographic", "orthographic": {"xmag": x, "ymag": y, "znear": n, "zfar": f}});
    let cases = [
        (ortho(0.0, 1.0, 0.0, 1.0), "xmag"),
        (ortho(1.0, 0.0, 0.0, 1.0), "ymag"),
        (ortho(1.0, 1.0, 2.0, 1.0), "zfar"),
        (ortho(1.0, 1.0, -1.0, 1.0), "znear"),
        (json!({"type": "perspective", "perspective": {"yfov": 0, "znear": 0.1}}), "yfov"),
    ];
    for (camera, needle) in cases {
        let mut d = triangle();
        d["cameras"] = json!([camera]);
        refused(&d, &format!("cameras[0].{}", camera["type"].as_str().unwrap()));
        refused(&d, needle);
    }
    let spot = |i: f32, o: f32| json!({"type": "spot", "spot": {"innerConeAngle": i, "outerConeAngle": o}});
    for light in [spot(0.5, 0.4), spot(-0.1, 0.4), spot(0.1, 2.0), json!({"type": "point", "range": 0})] {
        let mut d = triangle();
        d["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        d["extensions"] = json!({"KHR_lights_punctual": {"lights": [light]}});
        refused(&d, "extensions.KHR_lights_punctual.lights[0].");
    }
}

#[test]
fn coordinates_too_large_to_frame_are_refused() {
    let mut d = triangle();
    d["nodes"][0]["scale"] = json!([1e20, 1e20, 1e20]);
    refused(&d, "world-space bounds reach 1e20");
    d["nodes"][0]["scale"] = json!([1e12, 1e12, 1e12]);
    import(&d).unwrap();
}

/// A chain of `depth` nodes, the triangle on the last.
fn chain(depth: usize) -> Value {
    let mut d = triangle();
    let mut nodes: Vec<Value> = (0..depth).map(|i| json!({"children": [i + 1], "translation": [0, 0.001, 0]})).collect();
    nodes[depth - 1] = json!({"mesh": 0});
    d["nodes"] = Value::Array(nodes);
    d
}

#[test]
fn a_100000_deep_hierarchy_imports_in_linear_time_without_recursion() {
    // A test thread's stack is 2 MiB: recursion 100,000 deep would overflow it.
    let depth = 100_000;
    let d = chain(depth);
    let start = Instant::now();
    let mut s = import(&d).unwrap();
    let took = start.elapsed();
    assert!(took < Duration::from_secs(5), "{took:?}");
    let last = &s.nodes[depth - 1];
    assert!(last.in_scene);
    assert!((last.world.w_axis.y - 0.001 * (depth - 1) as f32).abs() < 0.5, "{}", last.world.w_axis.y);
    s.nodes[0].marked_dynamic = true;
    assert!(s.dynamic_nodes()[depth - 1], "dynamic does not reach down the chain");
    let world = s.clone();
    s.append(world, Mat4::IDENTITY, "again");
    assert!(s.nodes[2 * depth - 1].in_scene);

    let mut cyclic = d;
    cyclic["nodes"][depth - 1]["children"] = json!([0]);
    cyclic["scenes"][0]["nodes"] = json!([]);
    let start = Instant::now();
    refused(&cyclic, "cycle");
    assert!(start.elapsed() < Duration::from_secs(5), "{:?}", start.elapsed());
}

#[test]
fn append_with_many_roots_is_linear() {
    let mut many = triangle();
    many["nodes"] = Value::Array((0..100_000).map(|_| json!({})).collect());
    many["scenes"][0]["nodes"] = Value::Array((0..100_000).map(|i| json!(i)).collect());
    let other = import(&many).unwrap();
    let mut s = import(&triangle()).unwrap();
    let start = Instant::now();
    let at = s.append(other, Mat4::IDENTITY, "many");
    assert!(start.elapsed() < Duration::from_secs(2), "{:?}", start.elapsed());
    assert_eq!(s.nodes[at.nodes].parent, Some(at.root));
}

#[test]
fn a_node_is_marked_dynamic_by_true_or_by_1_as_blender_writes_it() {
    for (value, dynamic) in
        [(json!(true), true), (json!(1), true), (json!(false), false), (json!(0), false), (json!("yes"), false), (json!(2), false)]
    {
        let mut d = triangle();
        d["nodes"][0]["extras"] = json!({ "dynamic": value.clone() });
        assert_eq!(import(&d).unwrap().nodes[0].marked_dynamic, dynamic, "extras.dynamic = {value}");
    }
}

/// The triangle's positions and indices as EXT_meshopt_compression streams (meshoptimizer's
/// encoder, which gltfpack uses), decoded into a fallback buffer with no bytes of its own.
fn meshopt_triangle() -> Value {
    let positions: [[f32; 3]; 3] = [[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]];
    let vertices = ::meshopt::encoding::encode_vertex_buffer(&positions).unwrap();
    let indices = ::meshopt::encoding::encode_index_buffer(&[0, 1, 2], 3).unwrap();
    let mut bin = vertices.clone();
    let index_at = bin.len();
    bin.extend(&indices);
    let uri = format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bin));
    let mut d = triangle();
    d["extensionsUsed"] = json!(["EXT_meshopt_compression"]);
    d["extensionsRequired"] = json!(["EXT_meshopt_compression"]);
    d["buffers"] = json!([
        {"byteLength": bin.len(), "uri": uri},
        {"byteLength": 44, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}
    ]);
    let ext = |offset: usize, length: usize, stride: usize, count: usize, mode: &str| json!({"EXT_meshopt_compression": {"buffer": 0, "byteOffset": offset, "byteLength": length, "byteStride": stride, "count": count, "mode": mode}});
    d["bufferViews"] = json!([
        {"buffer": 1, "byteOffset": 0, "byteLength": 36, "byteStride": 12, "extensions": ext(0, vertices.len(), 12, 3, "ATTRIBUTES")},
        {"buffer": 1, "byteOffset": 36, "byteLength": 8, "extensions": ext(index_at, indices.len(), 2, 3, "TRIANGLES")}
    ]);
    // Index stride 2: the index accessor is u16.
    d
}

#[test]
fn meshopt_streams_decode_to_the_data_they_encode() {
    let s = import(&meshopt_triangle()).unwrap();
    let p = &s.meshes[0].primitives[0];
    assert_eq!(p.positions, [Vec3::ZERO, Vec3::X, Vec3::Y]);
    assert_eq!(p.indices, [0, 1, 2]);
    assert_eq!(s.extensions_required, ["EXT_meshopt_compression"]);
    // The raw file as the baker's writer reads it: views decoded, the extension gone.
    let dir = std::env::temp_dir().join(format!("kiln-meshopt-raw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("t.gltf");
    std::fs::write(&file, serde_json::to_vec(&meshopt_triangle()).unwrap()).unwrap();
    let raw = load_raw(&file).unwrap();
    assert!(raw.json["bufferViews"][0].get("extensions").is_none() && raw.json["buffers"][1].get("extensions").is_none());
    assert!(raw.json["extensionsRequired"].as_array().unwrap().is_empty());
    assert_eq!(&raw.buffers[1][36..42], [0, 0, 1, 0, 2, 0]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn corrupt_or_misdescribed_meshopt_streams_are_refused_by_name() {
    let at = "/bufferViews/0/extensions/EXT_meshopt_compression";
    let cases: [(&str, Value, &str); 4] = [
        ("byteStride", json!(6), "byteStride: 6 is not allowed for mode ATTRIBUTES"),
        ("mode", json!("POINTS"), "not ATTRIBUTES, TRIANGLES or INDICES"),
        ("filter", json!("QUATERNION"), "not allowed with filter QUATERNION"),
        ("byteLength", json!(2), "meshoptimizer error -2"),
    ];
    for (field, value, needle) in cases {
        let mut d = meshopt_triangle();
        d.pointer_mut(at).unwrap()[field] = value;
        refused(&d, needle);
    }
}

#[test]
fn scenes_without_nodes_and_unlit_materials_import() {
    // assimp's TestNoRootNode/SceneWithoutNodes.gltf, whole.
    let s = import(&json!({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{}]})).unwrap();
    assert!(s.roots.is_empty());
    let mut d = triangle();
    d["scenes"] = json!([{}]);
    assert_eq!(import(&d).unwrap().roots, Vec::<usize>::new(), "a scene without nodes shows nothing");
    d = triangle();
    d["materials"] = json!([{"extensions": {"KHR_materials_unlit": {}}}]);
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    d["extensionsUsed"] = json!(["KHR_materials_unlit"]);
    let s = import(&d).unwrap();
    assert!(s.materials[0].unlit && s.not_drawn.is_empty(), "{:?}", s.warnings);
}

#[test]
fn a_malformed_transform_on_a_normal_map_is_refused_by_its_path() {
    // The gltf crate does not read KHR_texture_transform on normalTexture; kiln does, and a
    // malformed one is an error naming where it is, not a silently ignored map.
    let mut d = triangle();
    let mut png = Vec::new();
    image::RgbaImage::new(1, 1).write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    let uri = format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(&png));
    d["images"] = json!([{ "uri": uri }]);
    d["textures"] = json!([{"source": 0}]);
    d["materials"] = json!([{"normalTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"offset": "left"}}}}]);
    d["meshes"][0]["primitives"][0]["material"] = json!(0);
    d["extensionsUsed"] = json!(["KHR_texture_transform"]);
    refused(&d, "materials[0].normalTexture.extensions.KHR_texture_transform");
}
