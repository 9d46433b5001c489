//! Mutations of the repository's real assets: truncations, flipped buffer bytes and edits of
//! their JSON, each chosen by a fixed rule.

use super::build::*;
use super::Expect::{Accept, MayAccept, Reject};
use super::{Corpus, Expect};
use crate::GltfBuilder;
use serde_json::{json, Value};

/// A real asset as a document: its JSON, its binary buffer, and the files beside it.
pub(super) fn real(rel: &str, texels_per_unit: f32) -> Doc {
    let path = crate::asset(rel);
    let bytes = std::fs::read(&path).unwrap();
    let (json, bin, files) = if bytes.starts_with(b"glTF") {
        let (j, b) = split_glb(&bytes);
        (j, b, Vec::new())
    } else {
        let json: Value = serde_json::from_slice(&bytes).unwrap();
        let dir = path.parent().unwrap();
        let mut files = Vec::new();
        let mut uris: Vec<String> = Vec::new();
        for key in ["buffers", "images"] {
            for item in json[key].as_array().into_iter().flatten() {
                if let Some(u) = item["uri"].as_str().filter(|u| !u.starts_with("data:")) {
                    uris.push(u.to_string());
                }
            }
        }
        for u in uris {
            let name = percent_decoded(&u);
            files.push((name.clone(), std::fs::read(dir.join(&name)).unwrap()));
        }
        (json, Vec::new(), files)
    };
    Doc { gltf: GltfBuilder { json, bin, files }, extra: Extra { symlinks: Vec::new(), texels_per_unit } }
}

fn percent_decoded(s: &str) -> String {
    s.replace("%20", " ")
}

pub(super) fn write_real(c: &mut Corpus, name: String, category: &'static str, expect: Expect, d: &Doc, glb_form: bool) {
    if glb_form {
        let bytes = glb(&d.json, &d.bin);
        c.push(name, category, expect, "scene.glb", vec![("scene.glb".into(), bytes)], d);
    } else {
        let bytes = serde_json::to_vec_pretty(&d.json).unwrap();
        c.push(name, category, expect, "scene.gltf", vec![("scene.gltf".into(), bytes)], d);
    }
}

pub(super) fn real_assets(c: &mut Corpus) {
    let assets: &[(&str, &str, f32)] = &[
        ("box", "BoxTextured/glTF-Binary/BoxTextured.glb", 16.0),
        ("boxgltf", "BoxTextured/glTF/BoxTextured.gltf", 16.0),
        ("cornell", "CornellBox/CornellBox.glb", 0.03),
        ("rigged", "RiggedSimple/RiggedSimple.glb", 4.0),
        ("simpleskin", "SimpleSkin/SimpleSkin.gltf", 8.0),
        ("fox", "Fox/Fox.glb", 0.05),
        ("lamptable", "BlenderScenes/LampTable.glb", 4.0),
    ];
    for &(short, rel, tpu) in assets {
        let base = real(rel, tpu);
        let is_glb = rel.ends_with(".glb");
        let cat = "real";
        write_real(c, format!("real_{short}_as_is"), cat, Accept, &base, is_glb);
        if is_glb {
            // Truncations of the file.
            let full = glb(&base.json, &base.bin);
            for (i, cut) in [11, 19, full.len() / 4, full.len() / 2, full.len() * 3 / 4, full.len() - 1].into_iter().enumerate() {
                c.bytes(&format!("real_{short}_cut_{i}"), "truncation", Reject(""), "scene.glb", full[..cut].to_vec());
            }
            // Bytes of the BIN chunk overwritten, at fixed strides: values change (NaN,
            // huge, indices out of range), never the container.
            for (i, stride) in [97usize, 251, 1021, 4099].into_iter().enumerate() {
                let mut d = base.clone();
                let n = d.bin.len();
                for at in (i * 7..n).step_by(stride) {
                    d.bin[at] ^= 0xA5;
                }
                write_real(c, format!("real_{short}_bin_flips_{i}"), cat, MayAccept, &d, true);
            }
            let mut d = base.clone();
            for b in d.bin.iter_mut() {
                *b = 0xFF;
            }
            write_real(c, format!("real_{short}_bin_all_ff"), cat, Reject(""), &d, true);
        } else if !base.files.is_empty() {
            // The external files cut short.
            let mut d = base.clone();
            for (_, bytes) in d.files.iter_mut() {
                let n = bytes.len() / 2;
                bytes.truncate(n);
            }
            write_real(c, format!("real_{short}_files_cut"), cat, Reject(""), &d, false);
        }
        let j = &base.json;
        let count = |k: &str| j[k].as_array().map_or(0, Vec::len);
        let mut mutate = |name: String, expect: Expect, f: &dyn Fn(&mut Value)| {
            let mut d = base.clone();
            f(&mut d.json);
            write_real(c, format!("real_{short}_{name}"), cat, expect, &d, is_glb);
        };
        for a in 0..count("accessors").min(4) {
            mutate(format!("accessor{a}_count_x1000"), Reject(""), &|j| {
                let n = j["accessors"][a]["count"].as_u64().unwrap();
                j["accessors"][a]["count"] = json!(n * 1000 + 1000);
            });
            mutate(format!("accessor{a}_offset_past"), Reject(""), &|j| j["accessors"][a]["byteOffset"] = json!(1u64 << 40));
            mutate(format!("accessor{a}_component_double"), Reject(""), &|j| j["accessors"][a]["componentType"] = json!(5130));
            mutate(format!("accessor{a}_view_missing"), Reject(""), &|j| j["accessors"][a]["bufferView"] = json!(9999));
        }
        for v in 0..count("bufferViews").min(3) {
            mutate(format!("view{v}_past_buffer"), Reject(""), &|j| {
                let b = j["bufferViews"][v]["buffer"].as_u64().unwrap() as usize;
                let n = j["buffers"][b]["byteLength"].as_u64().unwrap();
                j["bufferViews"][v]["byteLength"] = json!(n + 4);
            });
            mutate(format!("view{v}_offset_huge"), Reject(""), &|j| j["bufferViews"][v]["byteOffset"] = json!(u64::MAX - 2));
        }
        mutate("buffer_length_doubled".into(), Reject(""), &|j| {
            let n = j["buffers"][0]["byteLength"].as_u64().unwrap();
            j["buffers"][0]["byteLength"] = json!(n * 2 + 8);
        });
        for key in ["accessors", "bufferViews", "buffers", "meshes"] {
            if count(key) > 0 {
                mutate(format!("no_{key}"), Reject(""), &|j| j[key] = json!([]));
            }
        }
        mutate("no_nodes".into(), MayAccept, &|j| {
            j.as_object_mut().unwrap().remove("nodes");
            j.as_object_mut().unwrap().remove("scenes");
            j.as_object_mut().unwrap().remove("scene");
            j.as_object_mut().unwrap().remove("skins");
            j.as_object_mut().unwrap().remove("animations");
        });
        mutate("node0_own_child".into(), Reject("cycle"), &|j| {
            let kids = j["nodes"][0]["children"].as_array().cloned().unwrap_or_default();
            j["nodes"][0]["children"] = Value::Array(kids.into_iter().chain([json!(0)]).collect());
        });
        let last = count("nodes").saturating_sub(1);
        mutate("last_node_parents_root".into(), Reject(""), &|j| {
            let root = j["scenes"][0]["nodes"][0].clone();
            let kids = j["nodes"][last]["children"].as_array().cloned().unwrap_or_default();
            j["nodes"][last]["children"] = Value::Array(kids.into_iter().chain([root]).collect());
        });
        mutate("version_3".into(), Reject("version"), &|j| j["asset"]["version"] = json!("3.0"));
        mutate("required_draco".into(), Reject("KHR_draco"), &|j| {
            j["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
            j["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
        });
        mutate("primitive_mode_9".into(), Reject(""), &|j| j["meshes"][0]["primitives"][0]["mode"] = json!(9));
        mutate("primitive_indices_missing".into(), Reject(""), &|j| j["meshes"][0]["primitives"][0]["indices"] = json!(99_999));
        mutate("primitives_empty".into(), Reject("primitives"), &|j| j["meshes"][0]["primitives"] = json!([]));
        mutate("node_translation_1e30".into(), Reject(""), &|j| {
            let root = j["scenes"][0]["nodes"][0].as_u64().unwrap() as usize;
            j["nodes"][root].as_object_mut().unwrap().remove("matrix");
            j["nodes"][root]["translation"] = json!([1e30, 0, 0]);
        });
        if count("skins") > 0 {
            mutate("skin_joint_missing".into(), Reject(""), &|j| j["skins"][0]["joints"].as_array_mut().unwrap().push(json!(99_999)));
            mutate("skin_joints_empty".into(), Reject(""), &|j| j["skins"][0]["joints"] = json!([]));
            mutate("skin_one_joint".into(), MayAccept, &|j| {
                j["skins"][0]["joints"].as_array_mut().unwrap().truncate(1);
            });
        }
        if count("animations") > 0 {
            mutate("anim_path_bogus".into(), Reject(""), &|j| j["animations"][0]["channels"][0]["target"]["path"] = json!("bogus"));
            mutate("anim_node_missing".into(), Reject(""), &|j| j["animations"][0]["channels"][0]["target"]["node"] = json!(99_999));
            mutate("anim_sampler_missing".into(), Reject(""), &|j| j["animations"][0]["channels"][0]["sampler"] = json!(99_999));
            mutate("anim_input_output_swapped".into(), Reject(""), &|j| {
                let s = &mut j["animations"][0]["samplers"][0];
                let (i, o) = (s["input"].clone(), s["output"].clone());
                s["input"] = o;
                s["output"] = i;
            });
            mutate("anim_cubicspline".into(), Reject(""), &|j| {
                for s in j["animations"][0]["samplers"].as_array_mut().unwrap() {
                    s["interpolation"] = json!("CUBICSPLINE");
                }
            });
        }
        if count("images") > 0 {
            mutate("image_no_source".into(), Reject("neither"), &|j| {
                let img = j["images"][0].as_object_mut().unwrap();
                img.remove("uri");
                img.remove("bufferView");
            });
            mutate("image_mime_gif".into(), MayAccept, &|j| j["images"][0]["mimeType"] = json!("image/gif"));
            mutate("image_escapes".into(), Reject("outside"), &|j| {
                let img = j["images"][0].as_object_mut().unwrap();
                img.remove("bufferView");
                img.remove("mimeType");
                img.insert("uri".into(), json!("../secret.png"));
            });
        }
        if count("textures") > 0 {
            mutate("texture_source_missing".into(), Reject(""), &|j| j["textures"][0]["source"] = json!(99_999));
        }
        if count("materials") > 0 {
            mutate("material_texcoord_7".into(), Reject(""), &|j| {
                j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({"index": 0, "texCoord": 7});
                if j["textures"].as_array().is_none_or(Vec::is_empty) {
                    j["textures"] = json!([{"source": 0}]);
                    j["images"] = json!([{"uri": "data:image/png;base64,"}]);
                }
            });
        }
        if !is_glb {
            mutate("buffer_escapes".into(), Reject("outside"), &|j| j["buffers"][0]["uri"] = json!("../secret.bin"));
            mutate("buffer_absolute".into(), Reject("absolute"), &|j| j["buffers"][0]["uri"] = json!("/etc/passwd"));
        }
        if j.pointer("/extensions/KHR_lights_punctual/lights/0").is_some() {
            mutate("light_type_bogus".into(), Reject(""), &|j| {
                j["extensions"]["KHR_lights_punctual"]["lights"][0]["type"] = json!("laser")
            });
            mutate("light_intensity_negative".into(), Reject("intensity"), &|j| {
                j["extensions"]["KHR_lights_punctual"]["lights"][0]["intensity"] = json!(-10)
            });
            mutate("light_range_zero".into(), Reject("range"), &|j| {
                j["extensions"]["KHR_lights_punctual"]["lights"][0]["range"] = json!(0)
            });
        }
        if count("cameras") > 0 {
            mutate("camera_yfov_zero".into(), Reject(""), &|j| {
                j["cameras"][0] = json!({"type": "perspective", "perspective": {"yfov": 0, "znear": 0.1}})
            });
        }
    }
}
