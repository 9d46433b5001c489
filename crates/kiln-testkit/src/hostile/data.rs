//! The data: references between objects, accessors, sparse accessors, indices and primitive
//! modes, the values in the buffer and the JSON, and buffers.

use super::build::*;
use super::Corpus;
use super::Expect::{MayAccept, Reject};
use serde_json::{json, Value};

pub(super) fn references(c: &mut Corpus) {
    let tri: &[(&str, &str, Value)] = &[
        ("scene", "/scene", json!(1)),
        ("scene_node", "/scenes/0/nodes/0", json!(9)),
        ("node_mesh", "/nodes/0/mesh", json!(9)),
        ("node_child", "/nodes/0/children", json!([9])),
        ("node_skin", "/nodes/0/skin", json!(0)),
        ("node_camera", "/nodes/0/camera", json!(0)),
        ("position", "/meshes/0/primitives/0/attributes/POSITION", json!(9)),
        ("texcoord", "/meshes/0/primitives/0/attributes/TEXCOORD_0", json!(9)),
        ("normal", "/meshes/0/primitives/0/attributes/NORMAL", json!(9)),
        ("indices", "/meshes/0/primitives/0/indices", json!(9)),
        ("material", "/meshes/0/primitives/0/material", json!(0)),
        ("morph_target", "/meshes/0/primitives/0/targets", json!([{"POSITION": 9}])),
        ("accessor_view", "/accessors/0/bufferView", json!(9)),
        ("view_buffer", "/bufferViews/0/buffer", json!(9)),
        ("node_light", "/nodes/0/extensions", json!({"KHR_lights_punctual": {"light": 0}})),
        ("texture_in_material", "/materials", json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 3}}}])),
        ("normal_texture", "/materials", json!([{"normalTexture": {"index": 3}}])),
        ("emissive_texture", "/materials", json!([{"emissiveTexture": {"index": 3}}])),
        ("occlusion_texture", "/materials", json!([{"occlusionTexture": {"index": 3}}])),
        ("texture_source", "/textures", json!([{"source": 4}])),
        ("texture_sampler", "/textures", json!([{"source": 0, "sampler": 4}])),
        ("image_view", "/images", json!([{"bufferView": 9, "mimeType": "image/png"}])),
    ];
    for (name, pointer, value) in tri {
        c.tri(&format!("ref_{name}"), "references", Reject(""), |d| {
            if name.starts_with("texture_source") || name.starts_with("texture_sampler") {
                textured_view(d, &png(2, 2, &[255; 16]), "image/png");
            }
            if *name == "node_light" {
                d.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
            }
            set(&mut d.json, pointer, value.clone());
            if name.contains("texture") && !name.starts_with("texture_") {
                d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
            }
        });
    }
    let skin: &[(&str, &str, Value)] = &[
        ("skin_joint", "/skins/0/joints/1", json!(99)),
        ("skin_ibm", "/skins/0/inverseBindMatrices", json!(99)),
        ("skin_skeleton", "/skins/0/skeleton", json!(99)),
        ("joints_attribute", "/meshes/0/primitives/0/attributes/JOINTS_0", json!(99)),
        ("weights_attribute", "/meshes/0/primitives/0/attributes/WEIGHTS_0", json!(99)),
        ("channel_sampler", "/animations/0/channels/0/sampler", json!(5)),
        ("channel_node", "/animations/0/channels/0/target/node", json!(57)),
        ("sampler_input", "/animations/0/samplers/0/input", json!(99)),
        ("sampler_output", "/animations/0/samplers/0/output", json!(99)),
    ];
    for (name, pointer, value) in skin {
        c.skin(&format!("ref_{name}"), "references", Reject(""), |d| set(&mut d.json, pointer, value.clone()));
    }
    // Index fields holding the largest numbers JSON can: no index arithmetic may overflow.
    for (name, v) in [("u32_max", json!(u32::MAX)), ("u64_max", json!(u64::MAX)), ("i64_min", json!(i64::MIN))] {
        c.tri(&format!("ref_accessor_{name}"), "references", Reject(""), |d| {
            set(&mut d.json, "/meshes/0/primitives/0/attributes/POSITION", v.clone())
        });
        c.tri(&format!("ref_view_{name}"), "references", Reject(""), |d| set(&mut d.json, "/accessors/0/bufferView", v.clone()));
    }
}

pub(super) fn accessors(c: &mut Corpus) {
    let cases: &[(&str, &str, Value)] = &[
        ("offset_past_view", "/accessors/0/byteOffset", json!(4)),
        ("offset_far_past_view", "/accessors/0/byteOffset", json!(1_000_000)),
        ("offset_misaligned", "/accessors/0/byteOffset", json!(2)),
        ("offset_u64_max", "/accessors/0/byteOffset", json!(u64::MAX)),
        ("count_past_view", "/accessors/1/count", json!(4)),
        ("count_zero", "/accessors/0/count", json!(0)),
        ("count_billions", "/accessors/0/count", json!(3_000_000_000u64)),
        ("count_u64_max", "/accessors/0/count", json!(u64::MAX)),
        ("index_count_billions", "/accessors/2/count", json!(3_000_000_000u64)),
        ("view_past_buffer", "/bufferViews/2/byteLength", json!(1000)),
        ("view_into_glb_padding", "/bufferViews/2/byteLength", json!(8)),
        ("view_offset_huge", "/bufferViews/0/byteOffset", json!(u64::MAX - 8)),
        ("view_offset_past_buffer", "/bufferViews/0/byteOffset", json!(64)),
        ("view_length_zero", "/bufferViews/0/byteLength", json!(0)),
        ("view_length_u64_max", "/bufferViews/0/byteLength", json!(u64::MAX)),
        ("stride_smaller_than_element", "/bufferViews/0/byteStride", json!(8)),
        ("stride_below_minimum", "/bufferViews/0/byteStride", json!(2)),
        ("stride_zero", "/bufferViews/0/byteStride", json!(0)),
        ("stride_above_maximum", "/bufferViews/0/byteStride", json!(256)),
        ("stride_not_multiple_of_4", "/bufferViews/0/byteStride", json!(13)),
        ("stride_huge", "/bufferViews/0/byteStride", json!(u32::MAX)),
        ("position_mat2", "/accessors/0/type", json!("MAT2")),
        ("position_scalar", "/accessors/0/type", json!("SCALAR")),
        ("position_vec2", "/accessors/0/type", json!("VEC2")),
        ("uv_vec3", "/accessors/1/type", json!("VEC3")),
        ("position_is_the_index_accessor", "/meshes/0/primitives/0/attributes/POSITION", json!(2)),
        ("indices_are_positions", "/meshes/0/primitives/0/indices", json!(0)),
    ];
    for (name, pointer, value) in cases {
        c.tri(&format!("accessor_{name}"), "accessors", Reject(""), |d| set(&mut d.json, pointer, value.clone()));
    }
    // Both offsets misaligned together: the accessor's and the view's sum must be a multiple
    // of the component size.
    c.tri("accessor_view_offset_misaligned", "accessors", Reject(""), |d| {
        d.bin.insert(0, 0);
        d.bin.truncate(66);
        d.json["bufferViews"][0]["byteOffset"] = json!(1);
        d.json["bufferViews"][0]["byteLength"] = json!(35);
        d.json["accessors"][0]["count"] = json!(2);
    });
    c.tri("accessor_offset_inside_view", "accessors", MayAccept, |d| {
        // The positions at offset 12 of a longer view: valid.
        let mut p = f32s(&[9.0, 9.0, 9.0]);
        p.extend(f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]));
        let v = d.view(&p);
        d.json["accessors"][0]["bufferView"] = json!(v);
        d.json["accessors"][0]["byteOffset"] = json!(12);
    });
    c.tri("accessor_stride_interleaved", "accessors", MayAccept, |d| {
        let mut p = Vec::new();
        for v in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            p.extend(f32s(&v));
            p.extend([0u8; 4]);
        }
        let v = d.view(&p);
        d.json["bufferViews"][v]["byteStride"] = json!(16);
        d.json["accessors"][0]["bufferView"] = json!(v);
    });
    c.tri("accessor_stride_last_element_short", "accessors", Reject(""), |d| {
        // Stride 16 over 3 elements needs 44 bytes; the view holds 40.
        let v = d.view(&[0u8; 40]);
        d.json["bufferViews"][v]["byteStride"] = json!(16);
        d.json["accessors"][0]["bufferView"] = json!(v);
        d.json["accessors"][0]["byteOffset"] = json!(0);
        d.json["bufferViews"][v]["byteLength"] = json!(40);
        d.json["accessors"][0]["count"] = json!(3);
        d.json["accessors"][0]["byteOffset"] = json!(4);
    });
    c.tri("accessor_min_max_wrong", "accessors", MayAccept, |d| {
        d.json["accessors"][0]["min"] = json!([5, 5, 5]);
        d.json["accessors"][0]["max"] = json!([-5, -5, -5]);
    });
    c.tri("accessor_min_max_wrong_length", "accessors", MayAccept, |d| d.json["accessors"][0]["max"] = json!([1]));
    c.tri("accessor_normalized_float", "accessors", MayAccept, |d| d.json["accessors"][0]["normalized"] = json!(true));
    c.tri("accessor_viewless_without_sparse", "accessors", Reject(""), |d| remove(&mut d.json, "/accessors/0/bufferView"));
    c.tri("accessor_viewless_huge_count", "accessors", Reject(""), |d| {
        remove(&mut d.json, "/accessors/0/bufferView");
        d.json["accessors"][0]["count"] = json!(3_000_000_000u64);
        d.json["accessors"][0]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}});
    });
    c.tri("accessor_positions_u16_unnormalized", "accessors", MayAccept, |d| {
        let v = d.view(&[0u16, 0, 0, 1, 0, 0, 0, 1, 0].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        d.json["accessors"][0] =
            json!({"bufferView": v, "componentType": 5123, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]});
    });
    c.tri("accessor_positions_i8_normalized_quantized", "accessors", MayAccept, |d| {
        d.json["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
        d.json["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
        let v = d.view(&[0u8, 0, 0, 0, 127, 0, 0, 0, 0, 127, 0, 0]);
        d.json["bufferViews"][v]["byteStride"] = json!(4);
        d.json["accessors"][0] = json!({"bufferView": v, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]});
    });
    c.tri("accessor_mat4_positions", "accessors", Reject(""), |d| {
        let v = d.view(&[0u8; 64 * 3]);
        d.json["accessors"][0] = json!({"bufferView": v, "componentType": 5126, "count": 3, "type": "MAT4"});
    });
    // What nothing reads must still be valid.
    c.tri("accessor_unused_past_its_view", "accessors", Reject("buffer view holds"), |d| {
        d.json["accessors"].as_array_mut().unwrap().push(json!({"bufferView": 0, "componentType": 5126, "count": 100, "type": "VEC3"}));
    });
    c.tri("accessor_unused_sparse_past_its_view", "accessors", Reject("sparse"), |d| {
        d.json["accessors"].as_array_mut().unwrap().push(json!({"componentType": 5126, "count": 100, "type": "VEC3",
            "sparse": {"count": 50, "indices": {"bufferView": 2, "componentType": 5121}, "values": {"bufferView": 0}}}));
    });
    c.tri("view_unused_past_its_buffer", "accessors", Reject("past the end of buffer"), |d| {
        d.json["bufferViews"].as_array_mut().unwrap().push(json!({"buffer": 0, "byteOffset": 60, "byteLength": 100}));
    });
    c.tri("attribute_counts_differ", "accessors", Reject("same count"), |d| {
        d.json["accessors"][1]["count"] = json!(2);
    });
    c.tri("attribute_unknown_semantic_count_differs", "accessors", Reject("same count"), |d| {
        d.json["accessors"].as_array_mut().unwrap().push(json!({"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC2"}));
        d.json["meshes"][0]["primitives"][0]["attributes"]["_CUSTOM"] = json!(3);
    });
    c.tri("morph_target_count_differs", "accessors", Reject("targets[0]"), |d| {
        d.json["accessors"].as_array_mut().unwrap().push(json!({"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC3"}));
        d.json["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": 3}]);
    });
    c.tri("morph_target_valid", "accessors", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": 0}]);
        d.json["meshes"][0]["weights"] = json!([0.5]);
    });
    c.tri("accessor_shared_by_everything", "accessors", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(0);
        d.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(0);
    });
}

pub(super) fn sparse(c: &mut Corpus) {
    // Sparse substitution of the positions: indices (u16) and values (vec3 f32) in new views.
    fn sparse_doc(d: &mut Doc, indices: &[u16], values: &[f32], count: Value, index_type: u32) {
        let iv = d.view(&indices.iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        let vv = d.view(&f32s(values));
        d.json["accessors"][0]["sparse"] = json!({"count": count,
            "indices": {"bufferView": iv, "componentType": index_type}, "values": {"bufferView": vv}});
    }
    c.tri("sparse_valid", "sparse", MayAccept, |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_viewless_valid", "sparse", MayAccept, |d| {
        remove(&mut d.json, "/accessors/0/bufferView");
        sparse_doc(d, &[1, 2], &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0], json!(2), 5123);
    });
    c.tri("sparse_count_zero", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(0), 5123));
    c.tri("sparse_count_above_accessor_count", "sparse", Reject(""), |d| sparse_doc(d, &[0, 1, 2, 2], &[0.0; 12], json!(4), 5123));
    c.tri("sparse_count_past_views", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(3), 5123));
    c.tri("sparse_count_billions", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(3_000_000_000u64), 5123));
    c.tri("sparse_index_out_of_range", "sparse", Reject(""), |d| sparse_doc(d, &[7], &[2.0, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_index_u16_max", "sparse", Reject(""), |d| sparse_doc(d, &[u16::MAX], &[2.0, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_indices_decreasing", "sparse", Reject("increasing"), |d| sparse_doc(d, &[2, 1], &[0.0; 6], json!(2), 5123));
    c.tri("sparse_indices_repeated", "sparse", Reject("increasing"), |d| sparse_doc(d, &[1, 1], &[0.0; 6], json!(2), 5123));
    c.tri("sparse_index_type_float", "sparse", Reject(""), |d| sparse_doc(d, &[1, 0], &[2.0, 0.0, 0.0], json!(1), 5126));
    c.tri("sparse_index_type_signed", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5122));
    c.tri("sparse_values_nan", "sparse", Reject("NaN"), |d| sparse_doc(d, &[1], &[f32::NAN, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_values_huge", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[1e30, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_indices_view_missing", "sparse", Reject(""), |d| {
        sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123);
        d.json["accessors"][0]["sparse"]["indices"]["bufferView"] = json!(99);
    });
    c.tri("sparse_values_view_missing", "sparse", Reject(""), |d| {
        sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123);
        d.json["accessors"][0]["sparse"]["values"]["bufferView"] = json!(99);
    });
    c.tri("sparse_indices_offset_past_view", "sparse", Reject(""), |d| {
        sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123);
        d.json["accessors"][0]["sparse"]["indices"]["byteOffset"] = json!(8);
    });
    c.tri("sparse_values_offset_huge", "sparse", Reject(""), |d| {
        sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123);
        d.json["accessors"][0]["sparse"]["values"]["byteOffset"] = json!(u64::MAX - 3);
    });
    c.tri("sparse_on_indices", "sparse", MayAccept, |d| {
        let iv = d.view(&1u16.to_le_bytes());
        let vv = d.view(&2u16.to_le_bytes());
        d.json["accessors"][2]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": iv, "componentType": 5123}, "values": {"bufferView": vv}});
    });
    c.tri("sparse_not_an_object", "sparse", Reject(""), |d| d.json["accessors"][0]["sparse"] = json!([1]));
}

pub(super) fn indices_and_modes(c: &mut Corpus) {
    let put = |d: &mut Doc, at: usize, b: &[u8]| d.bin[at..at + b.len()].copy_from_slice(b);
    c.tri("index_past_vertex_count", "indices", Reject("past the vertex count"), |d| put(d, INDICES + 4, &3u16.to_le_bytes()));
    c.tri("index_u16_max", "indices", Reject(""), |d| put(d, INDICES + 2, &u16::MAX.to_le_bytes()));
    c.tri("index_u32_max", "indices", Reject(""), |d| {
        let v = d.view(&[0u32, 1, u32::MAX].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        d.json["accessors"][2] = json!({"bufferView": v, "componentType": 5125, "count": 3, "type": "SCALAR"});
    });
    c.tri("index_u8_valid", "indices", MayAccept, |d| {
        let v = d.view(&[0u8, 1, 2]);
        d.json["accessors"][2] = json!({"bufferView": v, "componentType": 5121, "count": 3, "type": "SCALAR"});
    });
    c.tri("indices_float", "indices", Reject(""), |d| d.json["accessors"][2]["componentType"] = json!(5126));
    c.tri("indices_signed_short", "indices", Reject(""), |d| d.json["accessors"][2]["componentType"] = json!(5122));
    c.tri("indices_vec3", "indices", Reject(""), |d| {
        d.json["accessors"][2]["type"] = json!("VEC3");
        d.json["accessors"][2]["count"] = json!(1);
    });
    c.tri("indices_not_multiple_of_3", "indices", MayAccept, |d| d.json["accessors"][2]["count"] = json!(2));
    c.tri("indices_count_one", "indices", MayAccept, |d| d.json["accessors"][2]["count"] = json!(1));
    c.tri("indices_with_stride", "indices", MayAccept, |d| {
        let v = d.view(&[0u16, 9, 1, 9, 2, 9].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        d.json["bufferViews"][v]["byteStride"] = json!(4);
        d.json["accessors"][2]["bufferView"] = json!(v);
    });
    c.tri("indices_normalized", "indices", MayAccept, |d| d.json["accessors"][2]["normalized"] = json!(true));
    c.tri("indices_sharing_the_position_view", "indices", MayAccept, |d| d.json["accessors"][2]["bufferView"] = json!(0));
    // Tiny files that decode to millions of zero-area triangles (the baker once charted each).
    c.tri("indices_500000_all_zero", "indices", MayAccept, |d| {
        let v = d.view(&vec![0u8; 1_000_000]);
        d.json["accessors"][2] = json!({"bufferView": v, "componentType": 5123, "count": 500_000, "type": "SCALAR"});
    });
    c.tri("positions_viewless_4194304_no_indices", "indices", MayAccept, |d| {
        remove(&mut d.json, "/accessors/0/bufferView");
        remove(&mut d.json, "/meshes/0/primitives/0/indices");
        remove(&mut d.json, "/meshes/0/primitives/0/attributes/TEXCOORD_0");
        d.json["accessors"][0]["count"] = json!(1 << 22);
        d.json["accessors"][0]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}});
    });
    c.tri("positions_viewless_past_the_cap", "indices", Reject("implausibly large"), |d| {
        remove(&mut d.json, "/accessors/0/bufferView");
        remove(&mut d.json, "/meshes/0/primitives/0/attributes/TEXCOORD_0");
        d.json["accessors"][0]["count"] = json!((1 << 22) + 1);
        d.json["accessors"][0]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}});
    });
    c.tri("indices_many_degenerate", "indices", MayAccept, |d| {
        let v = d.view(&[0u16; 3000].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        d.json["accessors"][2] = json!({"bufferView": v, "componentType": 5123, "count": 3000, "type": "SCALAR"});
    });
    for mode in 0..=6 {
        c.tri(&format!("mode_{mode}"), "modes", MayAccept, |d| d.json["meshes"][0]["primitives"][0]["mode"] = json!(mode));
        c.tri(&format!("mode_{mode}_two_indices"), "modes", MayAccept, |d| {
            d.json["meshes"][0]["primitives"][0]["mode"] = json!(mode);
            d.json["accessors"][2]["count"] = json!(2);
        });
    }
    for mode in [7i64, 8, 255, -1, 0x1_0000_0004] {
        c.tri(&format!("mode_invalid_{}", mode.unsigned_abs()), "modes", Reject(""), |d| {
            d.json["meshes"][0]["primitives"][0]["mode"] = json!(mode)
        });
    }
    c.tri("mode_strip_without_indices", "modes", MayAccept, |d| {
        remove(&mut d.json, "/meshes/0/primitives/0/indices");
        d.json["meshes"][0]["primitives"][0]["mode"] = json!(5);
    });
    c.tri("mode_points_only_mesh", "modes", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["mode"] = json!(0);
        d.json["meshes"][0]["primitives"].as_array_mut().unwrap().push(json!({"attributes": {"POSITION": 0}, "mode": 1}));
    });
}

pub(super) fn values(c: &mut Corpus) {
    let put = |d: &mut Doc, at: usize, v: f32| d.bin[at..at + 4].copy_from_slice(&v.to_le_bytes());
    for (name, v, expect) in [
        ("nan", f32::NAN, Reject("NaN")),
        ("inf", f32::INFINITY, Reject("")),
        ("neg_inf", f32::NEG_INFINITY, Reject("")),
        ("1e30", 1e30, Reject("")),
        ("neg_1e30", -1e30, Reject("")),
        ("1e16", 1e16, Reject("")),
        ("f32_max", f32::MAX, Reject("")),
        ("1e12", 1e12, MayAccept),
        ("subnormal", 1e-40, MayAccept),
    ] {
        c.tri(&format!("position_{name}"), "values", expect.clone(), |d| put(d, POSITIONS + 4, v));
        let uv_expect = if matches!(name, "nan" | "inf" | "neg_inf") { Reject("") } else { MayAccept };
        c.tri(&format!("uv_{name}"), "values", uv_expect, |d| put(d, UVS + 4, v));
    }
    c.tri("positions_all_equal", "values", MayAccept, |d| {
        for i in 0..9 {
            put(d, POSITIONS + 4 * i, 0.5);
        }
    });
    for (name, v) in [("nan", f32::NAN), ("zero", 0.0), ("huge", 1e30)] {
        let expect = if name == "nan" { Reject("") } else { MayAccept };
        c.tri(&format!("normal_{name}"), "values", expect, |d| {
            let mut n = f32s(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
            n[4..8].copy_from_slice(&v.to_le_bytes());
            let a = d.accessor(&n, json!({"componentType": 5126, "count": 3, "type": "VEC3"}));
            d.json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(a);
        });
    }
    c.tri("color_nan", "values", Reject(""), |d| {
        let a = d.accessor(
            &f32s(&[f32::NAN, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]),
            json!({"componentType": 5126, "count": 3, "type": "VEC4"}),
        );
        d.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(a);
    });
    c.tri("tangent_inf", "values", Reject(""), |d| {
        let a = d.accessor(
            &f32s(&[f32::INFINITY, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0]),
            json!({"componentType": 5126, "count": 3, "type": "VEC4"}),
        );
        d.json["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = json!(a);
    });
    // Numbers in the JSON too large for an f32 read as infinity.
    for (name, pointer, v) in [
        ("translation_overflow", "/nodes/0/translation", "[1e39, 0, 0]"),
        ("translation_1e30", "/nodes/0/translation", "[1e30, 0, 0]"),
        ("scale_1e30", "/nodes/0/scale", "[1e30, 1e30, 1e30]"),
        ("scale_overflow", "/nodes/0/scale", "[1e39, 1, 1]"),
        ("matrix_overflow", "/nodes/0/matrix", "[1e39, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]"),
        ("rotation_overflow", "/nodes/0/rotation", "[1e39, 0, 0, 1]"),
        ("base_color_overflow", "/materials", "[{\"pbrMetallicRoughness\": {\"baseColorFactor\": [1e39, 1, 1, 1]}}]"),
        ("emissive_overflow", "/materials", "[{\"emissiveFactor\": [1e39, 0, 0]}]"),
        ("metallic_overflow", "/materials", "[{\"pbrMetallicRoughness\": {\"metallicFactor\": 1e39}}]"),
        ("alpha_cutoff_overflow", "/materials", "[{\"alphaMode\": \"MASK\", \"alphaCutoff\": 1e39}]"),
        ("emissive_strength_overflow", "/materials", "[{\"emissiveFactor\": [1, 1, 1], \"extensions\": {\"KHR_materials_emissive_strength\": {\"emissiveStrength\": 1e39}}}]"),
        ("texture_transform_overflow", "/materials", "[{\"pbrMetallicRoughness\": {\"baseColorTexture\": {\"index\": 0, \"extensions\": {\"KHR_texture_transform\": {\"offset\": [1e39, 0]}}}}}]"),
    ] {
        let mut d = triangle();
        if pointer == "/materials" {
            d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
            if name.starts_with("texture") {
                textured_view(&mut d, &png(2, 2, &[255; 16]), "image/png");
                d.json["extensionsUsed"] = json!(["KHR_texture_transform"]);
            }
            if name.starts_with("emissive_strength") {
                d.json["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
            }
        }
        set(&mut d.json, pointer, json!("@@"));
        let text = serde_json::to_string(&d.json).unwrap().replace("\"@@\"", v);
        let mut f = d.clone();
        f.json = json!(null);
        let bytes = glb_raw(text.as_bytes(), &d.bin);
        c.push(format!("json_{name}"), "values", Reject(""), "scene.glb", vec![("scene.glb".into(), bytes)], &f);
    }
    c.tri("scale_zero", "values", MayAccept, |d| d.json["nodes"][0]["scale"] = json!([0, 0, 0]));
    c.tri("scale_negative", "values", MayAccept, |d| d.json["nodes"][0]["scale"] = json!([-1, 1, 1]));
    c.tri("rotation_zero", "values", Reject("rotation"), |d| d.json["nodes"][0]["rotation"] = json!([0, 0, 0, 0]));
    c.tri("rotation_not_unit", "values", Reject("rotation"), |d| d.json["nodes"][0]["rotation"] = json!([0, 0, 0, 0.5]));
    c.tri("rotation_component_out_of_range", "values", Reject(""), |d| d.json["nodes"][0]["rotation"] = json!([0, 0, 0, 2]));
    c.tri("matrix_zero", "values", MayAccept, |d| d.json["nodes"][0]["matrix"] = json!(vec![0; 16]));
    c.tri("matrix_projective", "values", MayAccept, |d| {
        d.json["nodes"][0]["matrix"] = json!([1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1])
    });
    c.tri("matrix_and_trs", "values", Reject("matrix"), |d| {
        d.json["nodes"][0]["matrix"] = json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
        d.json["nodes"][0]["translation"] = json!([1, 0, 0]);
    });
    c.tri("material_factors_negative", "values", Reject(""), |d| {
        d.json["materials"] = json!([{"pbrMetallicRoughness": {"baseColorFactor": [-1, 0.5, 0.5, 1]}, "emissiveFactor": [-1, 0, 0]}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("material_factors_above_one", "values", Reject(""), |d| {
        d.json["materials"] = json!([{"pbrMetallicRoughness": {"baseColorFactor": [2, 0.5, 0.5, 1]}, "emissiveFactor": [5, 0, 0]}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("alpha_cutoff_negative", "values", Reject("alphaCutoff"), |d| {
        d.json["materials"] = json!([{"alphaMode": "MASK", "alphaCutoff": -1}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("alpha_mode_unknown", "values", Reject(""), |d| {
        d.json["materials"] = json!([{"alphaMode": "CUTOUT"}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("emissive_strength_negative", "values", Reject("emissiveStrength"), |d| {
        d.json["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
        d.json["materials"] =
            json!([{"emissiveFactor": [1, 1, 1], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": -4}}}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("emissive_strength_huge", "values", MayAccept, |d| {
        d.json["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
        d.json["materials"] =
            json!([{"emissiveFactor": [1, 1, 1], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 1e30}}}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
}

pub(super) fn buffers(c: &mut Corpus) {
    c.tri("buffer_longer_than_bin_chunk", "buffers", Reject("declares 1000 bytes"), |d| d.json["buffers"][0]["byteLength"] = json!(1000));
    c.tri_gltf("buffer_longer_than_file", "buffers", Reject("declares 1000 bytes"), |d| d.json["buffers"][0]["byteLength"] = json!(1000));
    c.tri("buffer_length_zero", "buffers", Reject(""), |d| d.json["buffers"][0]["byteLength"] = json!(0));
    c.tri("buffer_length_u64_max", "buffers", Reject(""), |d| d.json["buffers"][0]["byteLength"] = json!(u64::MAX));
    c.tri("buffer_shorter_than_chunk", "buffers", MayAccept, |d| {
        d.bin.extend([0u8; 16]);
    });
    c.tri_gltf("buffer_shorter_than_file", "buffers", MayAccept, |d| d.bin.extend([7u8; 100]));
    c.tri_gltf("buffer_without_uri_in_gltf", "buffers", Reject("binary chunk"), |d| {
        d.json["buffers"][0]["uri"] = json!("@@remove");
    });
    c.tri("buffer_second_without_uri_in_glb", "buffers", Reject("buffers[1]"), |d| {
        d.json["buffers"].as_array_mut().unwrap().push(json!({"byteLength": 4}));
    });
    c.tri("buffer_second_used_without_uri", "buffers", Reject(""), |d| {
        d.json["buffers"].as_array_mut().unwrap().push(json!({"byteLength": 66}));
        d.json["bufferViews"][0]["buffer"] = json!(1);
    });
    c.tri_gltf("buffer_file_missing", "buffers", Reject("missing.bin"), |d| d.json["buffers"][0]["uri"] = json!("missing.bin"));
    c.tri_gltf("buffer_data_uri_short", "buffers", Reject(""), |d| {
        d.json["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{}", base64_encode(&d.bin[..30])));
    });
    c.tri_gltf("buffer_data_uri_not_base64", "buffers", Reject(""), |d| {
        d.json["buffers"][0]["uri"] = json!("data:application/octet-stream,abc")
    });
    c.tri_gltf("buffer_data_uri_bad_base64", "buffers", Reject("base64"), |d| {
        d.json["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@")
    });
    c.tri_gltf("buffer_data_uri_other_mime", "buffers", MayAccept, |d| {
        d.json["buffers"][0]["uri"] = json!(format!("data:application/gltf-buffer;base64,{}", base64_encode(&triangle_bin())));
    });
    c.tri_gltf("buffer_data_uri_uppercase_scheme", "buffers", MayAccept, |d| {
        d.json["buffers"][0]["uri"] = json!(format!("DATA:application/octet-stream;base64,{}", base64_encode(&triangle_bin())));
    });
    c.tri("buffer_unused_missing_file", "buffers", Reject(""), |d| {
        d.json["buffers"].as_array_mut().unwrap().push(json!({"byteLength": 4, "uri": "nowhere.bin"}));
    });
    c.tri("buffers_none_but_views", "buffers", Reject(""), |d| d.json["buffers"] = json!([]));
    c.tri("views_none_but_accessors", "buffers", Reject(""), |d| d.json["bufferViews"] = json!([]));
    c.tri("accessors_none_but_mesh", "buffers", Reject(""), |d| d.json["accessors"] = json!([]));
}
