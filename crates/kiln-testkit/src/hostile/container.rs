//! The container and the document's text: valid files, truncations, GLB headers, JSON of the
//! wrong type or shape, versions, and scenes with nothing in them.

use super::build::*;
use super::Expect::{Accept, MayAccept, Reject};
use super::{Corpus, Expect, Form};
use serde_json::{json, Value};

pub(super) fn valid(c: &mut Corpus) {
    c.tri("valid_glb", "valid", Accept, |_| {});
    c.tri_gltf("valid_gltf", "valid", Accept, |_| {});
    c.tri_gltf("valid_textured_png", "valid", Accept, |d| textured_file(d, png(2, 2, &[255; 16])));
    c.tri("valid_textured_jpeg_view", "valid", Accept, |d| textured_view(d, &jpeg(), "image/jpeg"));
    c.skin("valid_skinned", "valid", Accept, |_| {});
    c.tri("valid_spot", "valid", Accept, |d| {
        with_light(d, json!({"type": "spot", "intensity": 10, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}}))
    });
    c.tri("valid_ortho", "valid", Accept, |d| {
        with_camera(d, json!({"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0, "zfar": 10}}))
    });
}

pub(super) fn truncation(c: &mut Corpus) {
    let d = triangle();
    let full = glb(&d.json, &d.bin);
    let json_len = u32::from_le_bytes(full[12..16].try_into().unwrap()) as usize;
    let bin = 20 + json_len;
    for cut in [0, 1, 3, 4, 8, 11, 12, 16, 19, 20, 21, 20 + json_len / 2, bin - 1, bin, bin + 4, bin + 8, bin + 40, full.len() - 1] {
        c.bytes(&format!("glb_cut_at_{cut}"), "truncation", Reject(""), "scene.glb", full[..cut].to_vec());
    }
    // Truncated, with the header's length made to agree: the chunks then run short.
    for cut in [bin + 4, bin + 40, full.len() - 4] {
        let mut b = full[..cut].to_vec();
        fix_glb_length(&mut b);
        c.bytes(&format!("glb_cut_at_{cut}_length_fixed"), "truncation", Reject(""), "scene.glb", b);
    }
    let text = serde_json::to_vec(&{
        let mut j = d.json.clone();
        j["buffers"][0]["uri"] = json!("scene.bin");
        j
    })
    .unwrap();
    for (i, cut) in [1, text.len() / 3, text.len() / 2, text.len() - 1].into_iter().enumerate() {
        let mut doc = triangle();
        doc.files.push(("scene.bin".into(), triangle_bin()));
        c.push(
            format!("gltf_cut_{i}"),
            "truncation",
            Reject("JSON"),
            "scene.gltf",
            vec![("scene.gltf".into(), text[..cut].to_vec())],
            &doc,
        );
    }
    for cut in [0, 10, 65] {
        let mut d = triangle();
        d.bin.truncate(cut);
        c.doc(format!("bin_file_cut_at_{cut}"), "truncation", Reject("declares 66 bytes"), Form::Gltf, &d);
    }
}

/// An edit of a GLB file's bytes.
type ByteEdit = dyn Fn(&mut Vec<u8>);

pub(super) fn glb_headers(c: &mut Corpus) {
    let d = triangle();
    let good = glb(&d.json, &d.bin);
    let json_len = u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
    let bin = 20 + json_len;
    let edits: Vec<(&str, Expect, Box<ByteEdit>)> = vec![
        ("magic_lowercase", Reject(""), Box::new(|b| b[..4].copy_from_slice(b"gltf"))),
        ("magic_glTX", Reject("GLB"), Box::new(|b| b[3] = b'X')),
        ("version_0", Reject("version"), Box::new(|b| b[4..8].copy_from_slice(&0u32.to_le_bytes()))),
        ("version_1", Reject("version"), Box::new(|b| b[4..8].copy_from_slice(&1u32.to_le_bytes()))),
        ("version_3", Reject("version"), Box::new(|b| b[4..8].copy_from_slice(&3u32.to_le_bytes()))),
        ("version_max", Reject("version"), Box::new(|b| b[4..8].copy_from_slice(&u32::MAX.to_le_bytes()))),
        ("length_zero", Reject("GLB"), Box::new(|b| b[8..12].copy_from_slice(&0u32.to_le_bytes()))),
        ("length_12", Reject("GLB"), Box::new(|b| b[8..12].copy_from_slice(&12u32.to_le_bytes()))),
        (
            "length_plus_1",
            Reject("GLB"),
            Box::new(|b| {
                let n = b.len() as u32 + 1;
                b[8..12].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        (
            "length_minus_4",
            Reject("GLB"),
            Box::new(|b| {
                let n = b.len() as u32 - 4;
                b[8..12].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        ("length_max", Reject("GLB"), Box::new(|b| b[8..12].copy_from_slice(&u32::MAX.to_le_bytes()))),
        ("json_chunk_length_zero", Reject(""), Box::new(|b| b[12..16].copy_from_slice(&0u32.to_le_bytes()))),
        ("json_chunk_length_max", Reject(""), Box::new(|b| b[12..16].copy_from_slice(&u32::MAX.to_le_bytes()))),
        (
            "json_chunk_length_past_file",
            Reject(""),
            Box::new(|b| {
                let n = b.len() as u32;
                b[12..16].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        (
            "json_chunk_length_short",
            Reject(""),
            Box::new(|b| {
                let n = u32::from_le_bytes(b[12..16].try_into().unwrap()) - 4;
                b[12..16].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        ("json_chunk_type_bin", Reject(""), Box::new(|b| b[16..20].copy_from_slice(&GLB_BIN.to_le_bytes()))),
        ("json_chunk_type_garbage", Reject(""), Box::new(|b| b[16..20].copy_from_slice(b"ABCD"))),
        ("bin_chunk_length_max", Reject(""), Box::new(move |b| b[bin..bin + 4].copy_from_slice(&u32::MAX.to_le_bytes()))),
        (
            "bin_chunk_length_past_file",
            Reject(""),
            Box::new(move |b| {
                let n = (b.len() - bin) as u32;
                b[bin..bin + 4].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        ("bin_chunk_length_short", Reject(""), Box::new(move |b| b[bin..bin + 4].copy_from_slice(&8u32.to_le_bytes()))),
        ("bin_chunk_type_json", Reject(""), Box::new(move |b| b[bin + 4..bin + 8].copy_from_slice(&GLB_JSON.to_le_bytes()))),
        ("bin_chunk_type_garbage", MayAccept, Box::new(move |b| b[bin + 4..bin + 8].copy_from_slice(b"WXYZ"))),
        ("json_has_nul_byte", Reject(""), Box::new(|b| b[25] = 0)),
        (
            "json_invalid_utf8",
            Reject(""),
            Box::new(|b| {
                b[21] = 0xC3;
                b[22] = 0x28
            }),
        ),
        (
            "extra_bytes_after_chunks",
            MayAccept,
            Box::new(|b| {
                b.extend([0u8; 8]);
                fix_glb_length(b)
            }),
        ),
        (
            "unknown_chunk_after_bin",
            MayAccept,
            Box::new(|b| {
                b.extend(glb_chunk(0x1234_5678, &[1, 2, 3, 4]));
                fix_glb_length(b)
            }),
        ),
        (
            "unknown_chunk_huge_length",
            Reject(""),
            Box::new(|b| {
                b.extend(glb_chunk(0x1234_5678, &[1, 2, 3, 4]));
                let n = b.len();
                b[n - 12..n - 8].copy_from_slice(&u32::MAX.to_le_bytes());
                fix_glb_length(b)
            }),
        ),
        (
            "second_json_chunk",
            MayAccept,
            Box::new(|b| {
                b.extend(glb_chunk(GLB_JSON, b"{}  "));
                fix_glb_length(b)
            }),
        ),
    ];
    for (name, expect, edit) in edits {
        let mut b = good.clone();
        edit(&mut b);
        c.bytes(&format!("glb_{name}"), "glb", expect, "scene.glb", b);
    }
    let bin = pad4(d.bin.clone(), 0);
    // The BIN chunk before the JSON chunk.
    let json = pad4(serde_json::to_vec(&d.json).unwrap(), b' ');
    c.bytes("glb_bin_chunk_first", "glb", Reject(""), "scene.glb", glb_of_chunks(&[(GLB_BIN, &bin), (GLB_JSON, &json)]));
    // Header only, and a GLB without any chunk.
    let mut b = good[..12].to_vec();
    fix_glb_length(&mut b);
    c.bytes("glb_header_only", "glb", Reject(""), "scene.glb", b);
    // A JSON chunk padded with NULs instead of spaces (the spec says spaces).
    let mut j = pad4(serde_json::to_vec(&d.json).unwrap(), 0);
    j.extend([0u8; 4]);
    c.bytes("glb_json_nul_padded", "glb", MayAccept, "scene.glb", glb_of_chunks(&[(GLB_JSON, &j), (GLB_BIN, &bin)]));
    // A JSON chunk not a multiple of 4 long.
    let j = serde_json::to_vec(&d.json).unwrap();
    let j = if j.len().is_multiple_of(4) { [j, b" ".to_vec()].concat() } else { j };
    c.bytes("glb_json_chunk_unaligned", "glb", MayAccept, "scene.glb", glb_of_chunks(&[(GLB_JSON, &j), (GLB_BIN, &bin)]));
    c.tri("glb_without_bin_chunk", "glb", Reject("binary chunk"), |d| d.bin.clear());
    // A .glb name on JSON, and a .gltf name on GLB bytes: kiln goes by the bytes.
    let mut text = triangle().gltf.json;
    text["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{}", base64_encode(&triangle_bin())));
    c.bytes("glb_name_on_json", "glb", MayAccept, "scene.glb", serde_json::to_vec(&text).unwrap());
    c.bytes("gltf_name_on_glb", "glb", MayAccept, "scene.gltf", good.clone());
    c.bytes("not_gltf_at_all", "glb", Reject(""), "scene.gltf", b"\x7fELF\x02\x01\x01 this is not a scene".to_vec());
    c.bytes(
        "utf16_json",
        "json",
        Reject(""),
        "scene.gltf",
        "{\"asset\":{\"version\":\"2.0\"}}".encode_utf16().flat_map(|u| u.to_le_bytes()).collect(),
    );
}

pub(super) fn json_types(c: &mut Corpus) {
    // Values of the wrong JSON type, or out of the schema's range, at typed fields.
    let cases: &[(&str, &str, Value)] = &[
        ("asset_number", "/asset", json!(5)),
        ("asset_version_number", "/asset/version", json!(2.0)),
        ("asset_version_null", "/asset/version", Value::Null),
        ("scene_string", "/scene", json!("0")),
        ("scene_negative", "/scene", json!(-1)),
        ("scene_fraction", "/scene", json!(0.5)),
        ("scenes_object", "/scenes", json!({"nodes": [0]})),
        ("scene_nodes_string", "/scenes/0/nodes", json!("0")),
        ("nodes_object", "/nodes", json!({})),
        ("node_array", "/nodes/0", json!([])),
        ("node_mesh_string", "/nodes/0/mesh", json!("0")),
        ("node_mesh_huge", "/nodes/0/mesh", json!(4_294_967_296u64)),
        ("node_children_number", "/nodes/0/children", json!(0)),
        ("node_translation_short", "/nodes/0/translation", json!([1, 2])),
        ("node_translation_string", "/nodes/0/translation", json!("0 0 0")),
        ("node_rotation_short", "/nodes/0/rotation", json!([0, 0, 0])),
        ("node_scale_long", "/nodes/0/scale", json!([1, 1, 1, 1])),
        ("node_matrix_short", "/nodes/0/matrix", json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0])),
        ("node_name_number", "/nodes/0/name", json!(7)),
        ("meshes_null", "/meshes", Value::Null),
        ("primitives_object", "/meshes/0/primitives", json!({})),
        ("attributes_array", "/meshes/0/primitives/0/attributes", json!([0])),
        ("position_string", "/meshes/0/primitives/0/attributes/POSITION", json!("0")),
        ("position_negative", "/meshes/0/primitives/0/attributes/POSITION", json!(-1)),
        ("mode_string", "/meshes/0/primitives/0/mode", json!("TRIANGLES")),
        ("component_type_unknown", "/accessors/0/componentType", json!(5127)),
        ("component_type_double", "/accessors/0/componentType", json!(5130)),
        ("component_type_string", "/accessors/0/componentType", json!("FLOAT")),
        ("accessor_type_vec5", "/accessors/0/type", json!("VEC5")),
        ("accessor_type_lowercase", "/accessors/0/type", json!("vec3")),
        ("accessor_type_number", "/accessors/0/type", json!(3)),
        ("accessor_count_negative", "/accessors/0/count", json!(-3)),
        ("accessor_count_string", "/accessors/0/count", json!("3")),
        ("accessor_count_exponent", "/accessors/0/count", json!(1e300)),
        ("accessor_offset_negative", "/accessors/0/byteOffset", json!(-4)),
        ("accessor_normalized_number", "/accessors/0/normalized", json!(1)),
        ("accessor_min_string", "/accessors/0/min", json!("0")),
        ("view_length_negative", "/bufferViews/0/byteLength", json!(-1)),
        ("view_buffer_string", "/bufferViews/0/buffer", json!("0")),
        ("view_target_unknown", "/bufferViews/0/target", json!(1)),
        ("buffer_length_string", "/buffers/0/byteLength", json!("66")),
        ("buffer_length_negative", "/buffers/0/byteLength", json!(-66)),
        ("buffers_object", "/buffers", json!({"byteLength": 66})),
        ("extensions_used_string", "/extensionsUsed", json!("KHR_lights_punctual")),
        ("extensions_required_object", "/extensionsRequired", json!({})),
    ];
    for (name, pointer, value) in cases {
        c.tri(&format!("json_{name}"), "json", Reject(""), |d| set(&mut d.json, pointer, value.clone()));
    }
    // Whole documents of the wrong shape.
    for (name, text) in [
        ("json_empty_object", "{}"),
        ("json_null", "null"),
        ("json_array", "[1, 2, 3]"),
        ("json_string", "\"glTF\""),
        ("json_trailing_garbage", "{\"asset\": {\"version\": \"2.0\"}} trailing"),
        ("json_unterminated", "{\"asset\": {\"version\": \"2.0\""),
        ("json_bad_escape", "{\"asset\": {\"version\": \"2.\\q\"}}"),
        ("json_lone_surrogate", "{\"asset\": {\"version\": \"2.0\", \"generator\": \"\\ud800\"}}"),
        ("json_whitespace_only", "   \n\t  "),
    ] {
        let expect = if name == "json_lone_surrogate" { MayAccept } else { Reject("") };
        c.bytes(name, "json", expect, "scene.gltf", text.as_bytes().to_vec());
    }
    // Nesting deep enough to overflow a recursive parser's stack.
    let deep = format!("{{\"asset\": {{\"version\": \"2.0\"}}, \"extras\": {}{}}}", "[".repeat(100_000), "]".repeat(100_000));
    c.bytes("json_nested_100000_deep", "json", MayAccept, "scene.gltf", deep.into_bytes());
    let deep_obj = format!("{{\"asset\": {{\"version\": \"2.0\"}}, \"extras\": {}1{}}}", "{\"a\":".repeat(50_000), "}".repeat(50_000));
    c.bytes("json_nested_objects_deep", "json", MayAccept, "scene.gltf", deep_obj.into_bytes());
    // Duplicate keys, and a byte order mark.
    c.bytes(
        "json_duplicate_key",
        "json",
        MayAccept,
        "scene.gltf",
        b"{\"asset\": {\"version\": \"2.0\"}, \"asset\": {\"version\": \"2.0\"}}".to_vec(),
    );
    let mut bom = "\u{feff}".as_bytes().to_vec();
    bom.extend(b"{\"asset\": {\"version\": \"2.0\"}}");
    c.bytes("json_with_bom", "json", MayAccept, "scene.gltf", bom);
    // Unknown properties are allowed (ignored).
    c.tri("json_unknown_properties", "json", MayAccept, |d| {
        d.json["madeUp"] = json!({"x": [1, 2, 3]});
        d.json["nodes"][0]["colour"] = json!("red");
    });
    c.tri("json_extras_anything", "json", MayAccept, |d| d.json["nodes"][0]["extras"] = json!([1, {"dynamic": "yes"}, null]));
    c.tri("json_extras_dynamic_number", "json", MayAccept, |d| d.json["nodes"][0]["extras"] = json!({"dynamic": 5}));
}

pub(super) fn versions(c: &mut Corpus) {
    for (name, asset, expect) in [
        ("version_1_0", json!({"version": "1.0"}), Reject("version")),
        ("version_3_0", json!({"version": "3.0"}), Reject("version")),
        ("version_2", json!({"version": "2"}), Reject("version")),
        ("version_2_0_0", json!({"version": "2.0.0"}), Reject("version")),
        ("version_empty", json!({"version": ""}), Reject("version")),
        ("version_v2", json!({"version": "v2.0"}), Reject("version")),
        ("version_huge", json!({"version": "99999999999999999999.0"}), Reject("version")),
        ("version_missing", json!({}), Reject("")),
        ("version_2_1", json!({"version": "2.1"}), MayAccept),
        ("version_2_99", json!({"version": "2.99"}), MayAccept),
        ("min_version_2_0", json!({"version": "2.0", "minVersion": "2.0"}), MayAccept),
        ("min_version_2_1", json!({"version": "2.1", "minVersion": "2.1"}), Reject("minVersion")),
        ("min_version_3_0", json!({"version": "2.0", "minVersion": "3.0"}), Reject("minVersion")),
        ("min_version_above_version", json!({"version": "2.0", "minVersion": "2.5"}), Reject("minVersion")),
        ("min_version_garbage", json!({"version": "2.0", "minVersion": "latest"}), Reject("minVersion")),
        ("min_version_number", json!({"version": "2.0", "minVersion": 2.0}), Reject("")),
    ] {
        c.tri(&format!("asset_{name}"), "versions", expect, |d| d.json["asset"] = asset.clone());
    }
}

pub(super) fn empty_scenes(c: &mut Corpus) {
    c.bytes("empty_file", "empty", Reject("empty"), "scene.gltf", Vec::new());
    c.bytes("empty_glb", "empty", Reject(""), "scene.glb", Vec::new());
    c.bytes("asset_only", "empty", MayAccept, "scene.gltf", b"{\"asset\": {\"version\": \"2.0\"}}".to_vec());
    c.tri("no_scenes", "empty", MayAccept, |d| {
        remove(&mut d.json, "/scene");
        remove(&mut d.json, "/scenes");
    });
    c.tri("scenes_empty_array", "empty", MayAccept, |d| {
        remove(&mut d.json, "/scene");
        d.json["scenes"] = json!([]);
    });
    // glTF 2.0 allows a scene without `nodes` (gltf-json requires the field; kiln adds it).
    c.tri("scene_without_nodes", "empty", Accept, |d| d.json["scenes"] = json!([{}]));
    c.tri("scene_nodes_empty", "empty", MayAccept, |d| d.json["scenes"] = json!([{"nodes": []}]));
    c.tri("second_scene_default", "empty", MayAccept, |d| {
        d.json["scenes"] = json!([{"nodes": [0]}, {"nodes": []}]);
        d.json["scene"] = json!(1);
    });
    c.tri("nodes_without_meshes", "empty", MayAccept, |d| {
        d.json["nodes"] = json!([{}]);
    });
    c.tri("mesh_primitives_empty", "empty", Reject("primitives"), |d| d.json["meshes"][0]["primitives"] = json!([]));
    c.tri("primitive_attributes_empty", "empty", Reject(""), |d| d.json["meshes"][0]["primitives"][0]["attributes"] = json!({}));
    c.tri("primitive_without_position", "empty", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["attributes"] = json!({"TEXCOORD_0": 1});
    });
    c.tri("scene_only_a_light", "empty", MayAccept, |d| {
        with_light(d, json!({"type": "point"}));
        d.json["scenes"][0]["nodes"] = json!([1]);
    });
    c.tri("scene_only_a_camera", "empty", MayAccept, |d| {
        with_camera(d, json!({"type": "perspective", "perspective": {"yfov": 1, "znear": 0.1}}));
        d.json["scenes"][0]["nodes"] = json!([1]);
    });
}
