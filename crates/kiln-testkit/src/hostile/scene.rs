//! The scene: the node hierarchy, skins, animations, lights and cameras.

use super::build::*;
use super::Expect::{MayAccept, Reject};
use super::{Corpus, Expect};
use serde_json::{json, Value};

pub(super) fn hierarchy(c: &mut Corpus) {
    c.tri("node_own_child", "hierarchy", Reject("cycle"), |d| d.json["nodes"][0]["children"] = json!([0]));
    c.tri("cycle_of_two", "hierarchy", Reject("cycle"), |d| {
        d.json["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
        d.json["scenes"][0]["nodes"] = json!([]);
    });
    c.tri("cycle_below_a_root", "hierarchy", Reject(""), |d| {
        d.json["nodes"] = json!([{"children": [1]}, {"mesh": 0, "children": [2]}, {"children": [1]}]);
    });
    c.tri("two_parents", "hierarchy", Reject("both"), |d| {
        d.json["nodes"] = json!([{"mesh": 0}, {"children": [0]}, {"children": [0]}]);
        d.json["scenes"][0]["nodes"] = json!([1, 2]);
    });
    c.tri("child_listed_twice", "hierarchy", Reject(""), |d| {
        d.json["nodes"] = json!([{"children": [1, 1]}, {"mesh": 0}]);
    });
    c.tri("root_is_a_child", "hierarchy", Reject(""), |d| {
        d.json["nodes"] = json!([{"children": [1]}, {"mesh": 0}]);
        d.json["scenes"][0]["nodes"] = json!([0, 1]);
    });
    c.tri("root_listed_twice", "hierarchy", Reject(""), |d| d.json["scenes"][0]["nodes"] = json!([0, 0]));
    c.tri("node_in_two_scenes", "hierarchy", MayAccept, |d| d.json["scenes"] = json!([{"nodes": [0]}, {"nodes": [0]}]));
    c.tri("mesh_on_many_nodes", "hierarchy", MayAccept, |d| {
        d.json["nodes"] = Value::Array((0..2000).map(|i| json!({"mesh": 0, "translation": [i as f32 * 0.001, 0, 0]})).collect());
        d.json["scenes"][0]["nodes"] = Value::Array((0..2000).map(|i| json!(i)).collect());
    });
    for (name, depth, cycle) in
        [("chain_100000_deep", 100_000usize, false), ("cycle_100000_long", 100_000, true), ("chain_5000_deep", 5000, false)]
    {
        c.tri(name, "hierarchy", if cycle { Reject("cycle") } else { MayAccept }, |d| {
            let mut nodes: Vec<Value> = (0..depth).map(|i| json!({"children": [i + 1]})).collect();
            nodes[depth - 1] = if cycle { json!({"mesh": 0, "children": [0]}) } else { json!({"mesh": 0}) };
            d.json["nodes"] = Value::Array(nodes);
            d.json["scenes"][0]["nodes"] = if cycle { json!([]) } else { json!([0]) };
        });
    }
    c.tri("chain_scales_overflow", "hierarchy", Reject(""), |d| {
        let depth = 64;
        let mut nodes: Vec<Value> = (0..depth).map(|i| json!({"children": [i + 1], "scale": [10, 10, 10]})).collect();
        nodes[depth - 1] = json!({"mesh": 0});
        d.json["nodes"] = Value::Array(nodes);
    });
    c.tri("chain_100000_deep_wide_scene", "hierarchy", MayAccept, |d| {
        // 100,000 roots.
        d.json["nodes"] = Value::Array((0..100_000).map(|i| if i == 0 { json!({"mesh": 0}) } else { json!({}) }).collect());
        d.json["scenes"][0]["nodes"] = Value::Array((0..100_000).map(|i| json!(i)).collect());
    });
    c.skin("skinned_chain_deep", "hierarchy", MayAccept, |d| {
        // Joint 1 at the bottom of a 20,000-deep chain.
        let depth = 20_000;
        let base = d.json["nodes"].as_array().unwrap().len();
        let nodes = d.json["nodes"].as_array_mut().unwrap();
        for i in 0..depth {
            nodes.push(if i + 1 < depth { json!({"children": [base + i + 1]}) } else { json!({"children": [1]}) });
        }
        let roots: Vec<Value> =
            d.json["scenes"][0]["nodes"].as_array().unwrap().iter().filter(|v| **v != json!(1)).cloned().chain([json!(base)]).collect();
        d.json["scenes"][0]["nodes"] = Value::Array(roots);
    });
}

pub(super) fn skins(c: &mut Corpus) {
    let put = |d: &mut Doc, accessor: usize, at: usize, b: &[u8]| {
        let view = d.json["accessors"][accessor]["bufferView"].as_u64().unwrap() as usize;
        let off = d.json["bufferViews"][view]["byteOffset"].as_u64().unwrap() as usize + at;
        d.bin[off..off + b.len()].copy_from_slice(b);
    };
    c.skin("skin_joints_empty", "skins", Reject(""), |d| d.json["skins"][0]["joints"] = json!([]));
    c.skin("skin_joint_index_in_vertex_past_joints", "skins", Reject("joint"), |d| put(d, 3, 8, &[7]));
    c.skin("skin_joint_index_255", "skins", Reject(""), |d| put(d, 3, 0, &[255]));
    c.skin("skin_joint_with_zero_weight_past_joints", "skins", MayAccept, |d| put(d, 3, 1, &[200]));
    c.skin("skin_ibm_too_few", "skins", Reject("inverse bind"), |d| d.json["skins"][0]["joints"] = json!([1, 2, 0]));
    c.skin("skin_ibm_vec4", "skins", Reject(""), |d| {
        d.json["accessors"][5]["type"] = json!("VEC4");
        d.json["accessors"][5]["count"] = json!(8);
    });
    c.skin("skin_ibm_u8", "skins", Reject(""), |d| d.json["accessors"][5]["componentType"] = json!(5121));
    c.skin("skin_ibm_nan", "skins", Reject("NaN"), |d| put(d, 5, 4, &f32::NAN.to_le_bytes()));
    c.skin("skin_ibm_singular", "skins", MayAccept, |d| {
        for i in 0..16 {
            put(d, 5, 4 * i, &0f32.to_le_bytes());
        }
    });
    c.skin("skin_ibm_huge", "skins", MayAccept, |d| put(d, 5, 0, &1e30f32.to_le_bytes()));
    c.skin("skin_ibm_more_than_joints", "skins", MayAccept, |d| d.json["skins"][0]["joints"] = json!([1]));
    c.skin("skin_joints_duplicated", "skins", MayAccept, |d| d.json["skins"][0]["joints"] = json!([1, 1]));
    c.skin("skin_joint_is_the_mesh_node", "skins", MayAccept, |d| d.json["skins"][0]["joints"] = json!([0, 2]));
    c.skin("skin_without_ibm", "skins", MayAccept, |d| remove(&mut d.json, "/skins/0/inverseBindMatrices"));
    c.skin("skin_skeleton_not_an_ancestor", "skins", MayAccept, |d| d.json["skins"][0]["skeleton"] = json!(0));
    c.skin("skin_on_node_without_mesh", "skins", MayAccept, |d| {
        remove(&mut d.json, "/nodes/0/skin");
        d.json["nodes"][2]["skin"] = json!(0);
    });
    c.skin("skin_mesh_without_joints", "skins", MayAccept, |d| {
        let a = &mut d.json["meshes"][0]["primitives"][0]["attributes"];
        a.as_object_mut().unwrap().remove("JOINTS_0");
        a.as_object_mut().unwrap().remove("WEIGHTS_0");
    });
    c.skin("skin_joints_without_skin", "skins", MayAccept, |d| remove(&mut d.json, "/nodes/0/skin"));
    c.skin("skin_weights_without_joints", "skins", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["attributes"].as_object_mut().unwrap().remove("JOINTS_0");
    });
    c.skin("skin_weights_nan", "skins", Reject("NaN"), |d| put(d, 4, 0, &f32::NAN.to_le_bytes()));
    c.skin("skin_weights_negative", "skins", MayAccept, |d| put(d, 4, 0, &(-1f32).to_le_bytes()));
    c.skin("skin_weights_zero", "skins", MayAccept, |d| {
        for i in 0..12 {
            put(d, 4, 4 * i, &0f32.to_le_bytes());
        }
    });
    c.skin("skin_weights_sum_ten", "skins", MayAccept, |d| put(d, 4, 0, &10f32.to_le_bytes()));
    c.skin("skin_weights_huge", "skins", MayAccept, |d| put(d, 4, 0, &1e38f32.to_le_bytes()));
    c.skin("skin_joints_float", "skins", Reject("does not allow"), |d| {
        let a = d.accessor(
            &f32s(&[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            json!({"componentType": 5126, "count": 3, "type": "VEC4"}),
        );
        d.json["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(a);
    });
    c.skin("skin_joints_float_huge", "skins", Reject("does not allow"), |d| {
        let a = d.accessor(
            &f32s(&[1e30, 0.0, 0.0, 0.0, -5.0, 1.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0]),
            json!({"componentType": 5126, "count": 3, "type": "VEC4"}),
        );
        d.json["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(a);
    });
    c.skin("skin_joints_count_short", "skins", Reject(""), |d| d.json["accessors"][3]["count"] = json!(2));
    c.skin("skin_joints_vec2", "skins", Reject(""), |d| d.json["accessors"][3]["type"] = json!("VEC2"));
    c.skin("skin_joints_normalized", "skins", Reject("does not allow"), |d| d.json["accessors"][3]["normalized"] = json!(true));
    c.skin("skin_weights_as_unnormalized_bytes", "skins", Reject("does not allow"), |d| {
        let a = d.accessor(&[255, 0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0], json!({"componentType": 5121, "count": 3, "type": "VEC4"}));
        d.json["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = json!(a);
    });
    c.skin("skin_second_influence_set", "skins", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["attributes"]["JOINTS_1"] = json!(3);
        d.json["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_1"] = json!(4);
    });
    c.skin("skin_many_joints", "skins", MayAccept, |d| {
        let base = d.json["nodes"].as_array().unwrap().len();
        let n = 600;
        let nodes = d.json["nodes"].as_array_mut().unwrap();
        for i in 0..n {
            nodes.push(json!({"translation": [0, i as f32 * 0.001, 0]}));
        }
        d.json["skins"][0]["joints"] = Value::Array((0..n).map(|i| json!(base + i)).collect());
        remove(&mut d.json, "/skins/0/inverseBindMatrices");
        remove(&mut d.json, "/skins/0/skeleton");
        d.json["scenes"][0]["nodes"].as_array_mut().unwrap().extend((0..n).map(|i| json!(base + i)));
    });
    c.skin("skin_shared_joint_cycle", "skins", Reject("cycle"), |d| d.json["nodes"][2]["children"] = json!([1]));
}

pub(super) fn animations(c: &mut Corpus) {
    let put = |d: &mut Doc, accessor: usize, at: usize, b: &[u8]| {
        let view = d.json["accessors"][accessor]["bufferView"].as_u64().unwrap() as usize;
        let off = d.json["bufferViews"][view]["byteOffset"].as_u64().unwrap() as usize + at;
        d.bin[off..off + b.len()].copy_from_slice(b);
    };
    let ch = "/animations/0/channels/0";
    let sm = "/animations/0/samplers/0";
    c.skin("anim_target_node_missing", "animations", Reject("target.node"), |d| set(&mut d.json, &format!("{ch}/target/node"), json!(57)));
    for (name, path) in [("colour", json!("colour")), ("empty", json!("")), ("number", json!(5)), ("uppercase", json!("ROTATION"))] {
        c.skin(&format!("anim_path_{name}"), "animations", Reject(""), |d| set(&mut d.json, &format!("{ch}/target/path"), path.clone()));
    }
    c.skin("anim_path_weights", "animations", MayAccept, |d| set(&mut d.json, &format!("{ch}/target/path"), json!("weights")));
    c.skin("anim_target_without_node", "animations", MayAccept, |d| remove(&mut d.json, &format!("{ch}/target/node")));
    c.skin("anim_channel_sampler_missing", "animations", Reject(""), |d| set(&mut d.json, &format!("{ch}/sampler"), json!(3)));
    c.skin("anim_channels_empty", "animations", Reject("channels"), |d| set(&mut d.json, "/animations/0/channels", json!([])));
    c.skin("anim_samplers_empty", "animations", Reject(""), |d| set(&mut d.json, "/animations/0/samplers", json!([])));
    c.skin("anim_interpolation_unknown", "animations", Reject(""), |d| set(&mut d.json, &format!("{sm}/interpolation"), json!("CUBIC")));
    c.skin("anim_interpolation_step", "animations", MayAccept, |d| set(&mut d.json, &format!("{sm}/interpolation"), json!("STEP")));
    c.skin("anim_cubicspline_untripled", "animations", Reject(""), |d| {
        set(&mut d.json, &format!("{sm}/interpolation"), json!("CUBICSPLINE"))
    });
    c.skin("anim_input_is_output", "animations", Reject(""), |d| set(&mut d.json, &format!("{sm}/input"), json!(7)));
    c.skin("anim_output_is_input", "animations", Reject(""), |d| set(&mut d.json, &format!("{sm}/output"), json!(6)));
    c.skin("anim_output_count_short", "animations", Reject(""), |d| set(&mut d.json, "/accessors/7/count", json!(1)));
    c.skin("anim_input_count_short", "animations", Reject(""), |d| set(&mut d.json, "/accessors/6/count", json!(1)));
    c.skin("anim_output_vec3_for_rotation", "animations", Reject(""), |d| {
        set(&mut d.json, "/accessors/7/type", json!("VEC3"));
    });
    c.skin("anim_translation_of_vec4", "animations", Reject(""), |d| set(&mut d.json, &format!("{ch}/target/path"), json!("translation")));
    c.skin("anim_times_decreasing", "animations", Reject("increas"), |d| {
        put(d, 6, 0, &1f32.to_le_bytes());
        put(d, 6, 4, &0f32.to_le_bytes());
    });
    c.skin("anim_times_equal", "animations", Reject("increas"), |d| put(d, 6, 4, &0f32.to_le_bytes()));
    c.skin("anim_times_negative", "animations", Reject(""), |d| put(d, 6, 0, &(-1f32).to_le_bytes()));
    c.skin("anim_times_nan", "animations", Reject(""), |d| put(d, 6, 4, &f32::NAN.to_le_bytes()));
    c.skin("anim_times_inf", "animations", Reject(""), |d| put(d, 6, 4, &f32::INFINITY.to_le_bytes()));
    c.skin("anim_times_huge", "animations", MayAccept, |d| put(d, 6, 4, &1e30f32.to_le_bytes()));
    c.skin("anim_values_nan", "animations", Reject(""), |d| put(d, 7, 0, &f32::NAN.to_le_bytes()));
    c.skin("anim_rotation_zero", "animations", Reject("rotation"), |d| {
        for i in 0..4 {
            put(d, 7, 4 * i, &0f32.to_le_bytes());
        }
    });
    c.skin("anim_rotation_normalized_shorts", "animations", MayAccept, |d| {
        let a = d.accessor(
            &[0i16, 0, 0, 32767, 0, 0, 23170, 23170].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>(),
            json!({"componentType": 5122, "normalized": true, "count": 2, "type": "VEC4"}),
        );
        set(&mut d.json, &format!("{sm}/output"), json!(a));
    });
    c.skin("anim_translation_huge", "animations", MayAccept, |d| {
        let a = d.accessor(&f32s(&[0.0, 0.0, 0.0, 1e30, 0.0, 0.0]), json!({"componentType": 5126, "count": 2, "type": "VEC3"}));
        set(&mut d.json, &format!("{sm}/output"), json!(a));
        set(&mut d.json, &format!("{ch}/target/path"), json!("translation"));
    });
    c.skin("anim_scale_zero", "animations", MayAccept, |d| {
        let a = d.accessor(&f32s(&[0.0; 6]), json!({"componentType": 5126, "count": 2, "type": "VEC3"}));
        set(&mut d.json, &format!("{sm}/output"), json!(a));
        set(&mut d.json, &format!("{ch}/target/path"), json!("scale"));
    });
    c.skin("anim_two_channels_same_target", "animations", MayAccept, |d| {
        let extra = d.json["animations"][0]["channels"][0].clone();
        d.json["animations"][0]["channels"].as_array_mut().unwrap().push(extra);
    });
    c.skin("anim_targets_the_mesh_node", "animations", MayAccept, |d| set(&mut d.json, &format!("{ch}/target/node"), json!(0)));
    c.skin("anim_targets_node_outside_scene", "animations", MayAccept, |d| {
        d.json["nodes"].as_array_mut().unwrap().push(json!({}));
        let n = d.json["nodes"].as_array().unwrap().len() - 1;
        set(&mut d.json, &format!("{ch}/target/node"), json!(n));
    });
    c.skin("anim_single_keyframe", "animations", MayAccept, |d| {
        set(&mut d.json, "/accessors/6/count", json!(1));
        set(&mut d.json, "/accessors/7/count", json!(1));
    });
    c.skin("anim_many_keyframes_step", "animations", MayAccept, |d| {
        let n = 20_000;
        let t: Vec<f32> = (0..n).map(|i| i as f32 * 0.001).collect();
        let r: Vec<f32> = (0..n).flat_map(|_| [0.0, 0.0, 0.0, 1.0]).collect();
        let ta = d.accessor(&f32s(&t), json!({"componentType": 5126, "count": n, "type": "SCALAR", "min": [0], "max": [t[n - 1]]}));
        let ra = d.accessor(&f32s(&r), json!({"componentType": 5126, "count": n, "type": "VEC4"}));
        set(&mut d.json, &format!("{sm}/input"), json!(ta));
        set(&mut d.json, &format!("{sm}/output"), json!(ra));
    });
}

pub(super) fn lights(c: &mut Corpus) {
    let cases: Vec<(&str, Value, Expect)> = vec![
        ("type_area", json!({"type": "area"}), Reject("type")),
        ("type_missing", json!({"intensity": 1}), Reject("")),
        ("type_number", json!({"type": 1}), Reject("")),
        ("spot_object_missing", json!({"type": "spot"}), Reject("spot")),
        ("spot_inner_above_outer", json!({"type": "spot", "spot": {"innerConeAngle": 0.6, "outerConeAngle": 0.5}}), Reject("spot")),
        ("spot_inner_equals_outer", json!({"type": "spot", "spot": {"innerConeAngle": 0.5, "outerConeAngle": 0.5}}), Reject("spot")),
        ("spot_inner_negative", json!({"type": "spot", "spot": {"innerConeAngle": -0.1, "outerConeAngle": 0.5}}), Reject("spot")),
        ("spot_outer_past_half_pi", json!({"type": "spot", "spot": {"innerConeAngle": 0.1, "outerConeAngle": 1.6}}), Reject("spot")),
        ("spot_outer_zero", json!({"type": "spot", "spot": {"innerConeAngle": 0, "outerConeAngle": 0}}), Reject("spot")),
        ("spot_outer_negative", json!({"type": "spot", "spot": {"outerConeAngle": -1}}), Reject("spot")),
        ("spot_angles_strings", json!({"type": "spot", "spot": {"outerConeAngle": "wide"}}), Reject("")),
        ("spot_edges", json!({"type": "spot", "spot": {"innerConeAngle": 0, "outerConeAngle": std::f32::consts::FRAC_PI_2}}), MayAccept),
        ("range_zero", json!({"type": "point", "range": 0}), Reject("range")),
        ("range_negative", json!({"type": "point", "range": -2}), Reject("range")),
        ("range_tiny", json!({"type": "point", "range": 1e-30}), MayAccept),
        ("range_on_directional", json!({"type": "directional", "range": 5}), MayAccept),
        ("intensity_negative", json!({"type": "point", "intensity": -5}), Reject("intensity")),
        ("intensity_zero", json!({"type": "point", "intensity": 0}), MayAccept),
        ("intensity_huge", json!({"type": "point", "intensity": 1e30}), MayAccept),
        ("intensity_string", json!({"type": "point", "intensity": "bright"}), Reject("")),
        ("color_negative", json!({"type": "point", "color": [-1, 0, 0]}), Reject("color")),
        ("color_short", json!({"type": "point", "color": [1, 1]}), Reject("")),
        ("color_above_one", json!({"type": "point", "color": [3, 1, 1]}), Reject("color")),
        (
            "attenuation_extras_nan_like",
            json!({"type": "point", "extras": {"constant_attenuation": -1, "linear_attenuation": 0, "quadratic_attenuation": 0}}),
            MayAccept,
        ),
        (
            "attenuation_extras_zero",
            json!({"type": "point", "extras": {"constant_attenuation": 0, "linear_attenuation": 0, "quadratic_attenuation": 0}}),
            MayAccept,
        ),
        ("light_mode_unknown", json!({"type": "point", "extras": {"light_mode": "sometimes"}}), Reject("light_mode")),
    ];
    for (name, light, expect) in cases {
        c.tri(&format!("light_{name}"), "lights", expect, |d| with_light(d, light.clone()));
    }
    c.tri("light_index_out_of_range", "lights", Reject(""), |d| {
        with_light(d, json!({"type": "point"}));
        let n = d.json["nodes"].as_array().unwrap().len() - 1;
        d.json["nodes"][n]["extensions"]["KHR_lights_punctual"]["light"] = json!(5);
    });
    c.tri("light_on_the_mesh_node", "lights", MayAccept, |d| {
        with_light(d, json!({"type": "point", "intensity": 3}));
        d.json["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    });
    c.tri("light_many", "lights", MayAccept, |d| {
        with_light(d, json!({"type": "point", "intensity": 1}));
        let lights: Vec<Value> = (0..300).map(|_| json!({"type": "point", "intensity": 0.1})).collect();
        d.json["extensions"]["KHR_lights_punctual"]["lights"] = Value::Array(lights);
        let nodes = d.json["nodes"].as_array_mut().unwrap();
        let base = nodes.len();
        for i in 0..300 {
            nodes.push(json!({"translation": [i as f32 * 0.01, 0.5, 1], "extensions": {"KHR_lights_punctual": {"light": i}}}));
        }
        d.json["scenes"][0]["nodes"].as_array_mut().unwrap().extend((0..300).map(|i| json!(base + i)));
    });
}

pub(super) fn cameras(c: &mut Corpus) {
    let ortho = |xmag: f32, ymag: f32, znear: f32, zfar: f32| json!({"type": "orthographic", "orthographic": {"xmag": xmag, "ymag": ymag, "znear": znear, "zfar": zfar}});
    let persp = |p: Value| json!({"type": "perspective", "perspective": p});
    let cases: Vec<(&str, Value, Expect)> = vec![
        ("ortho_xmag_zero", ortho(0.0, 1.0, 0.1, 10.0), Reject("xmag")),
        ("ortho_ymag_zero", ortho(1.0, 0.0, 0.1, 10.0), Reject("ymag")),
        ("ortho_negative_mags", ortho(-1.0, -1.0, 0.1, 10.0), MayAccept),
        ("ortho_zfar_zero", ortho(1.0, 1.0, 0.0, 0.0), Reject("zfar")),
        ("ortho_zfar_below_znear", ortho(1.0, 1.0, 5.0, 1.0), Reject("zfar")),
        ("ortho_znear_negative", ortho(1.0, 1.0, -1.0, 10.0), Reject("znear")),
        ("ortho_object_missing", json!({"type": "orthographic"}), Reject("orthographic")),
        ("ortho_fields_missing", json!({"type": "orthographic", "orthographic": {}}), Reject("")),
        ("ortho_huge", ortho(1e30, 1e30, 0.0, 1e30), MayAccept),
        ("persp_object_missing", json!({"type": "perspective"}), Reject("perspective")),
        ("persp_yfov_zero", persp(json!({"yfov": 0, "znear": 0.1})), Reject("yfov")),
        ("persp_yfov_negative", persp(json!({"yfov": -1, "znear": 0.1})), Reject("yfov")),
        ("persp_yfov_pi", persp(json!({"yfov": std::f32::consts::PI, "znear": 0.1})), Reject("yfov")),
        ("persp_yfov_huge", persp(json!({"yfov": 1e30, "znear": 0.1})), Reject("yfov")),
        ("persp_yfov_tiny", persp(json!({"yfov": 1e-30, "znear": 0.1})), MayAccept),
        ("persp_znear_zero", persp(json!({"yfov": 1, "znear": 0})), Reject("znear")),
        ("persp_znear_negative", persp(json!({"yfov": 1, "znear": -1})), Reject("znear")),
        ("persp_zfar_below_znear", persp(json!({"yfov": 1, "znear": 1, "zfar": 0.5})), Reject("zfar")),
        ("persp_zfar_equals_znear", persp(json!({"yfov": 1, "znear": 1, "zfar": 1})), Reject("zfar")),
        ("persp_aspect_zero", persp(json!({"yfov": 1, "znear": 1, "aspectRatio": 0})), Reject("aspectRatio")),
        ("persp_aspect_negative", persp(json!({"yfov": 1, "znear": 1, "aspectRatio": -1})), Reject("aspectRatio")),
        ("persp_znear_huge", persp(json!({"yfov": 1, "znear": 1e30})), MayAccept),
        ("persp_fields_missing", persp(json!({})), Reject("")),
        ("type_unknown", json!({"type": "fisheye", "perspective": {"yfov": 1, "znear": 0.1}}), Reject("type")),
        ("type_missing", json!({"perspective": {"yfov": 1, "znear": 0.1}}), Reject("")),
        (
            "both_projections",
            json!({"type": "perspective", "perspective": {"yfov": 1, "znear": 0.1}, "orthographic": {"xmag": 1, "ymag": 1, "znear": 0, "zfar": 1}}),
            MayAccept,
        ),
    ];
    for (name, cam, expect) in cases {
        c.tri(&format!("camera_{name}"), "cameras", expect, |d| with_camera(d, cam.clone()));
    }
    c.tri("camera_node_scaled_zero", "cameras", MayAccept, |d| {
        with_camera(d, persp(json!({"yfov": 1, "znear": 0.1})));
        let n = d.json["nodes"].as_array().unwrap().len() - 1;
        d.json["nodes"][n]["scale"] = json!([0, 0, 0]);
    });
    c.tri("camera_inside_the_triangle", "cameras", MayAccept, |d| {
        with_camera(d, persp(json!({"yfov": 1, "znear": 0.1})));
        let n = d.json["nodes"].as_array().unwrap().len() - 1;
        d.json["nodes"][n]["translation"] = json!([0.2, 0.2, 0]);
    });
}
