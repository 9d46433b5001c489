//! Compressed and newer files: EXT_meshopt_compression streams corrupted, cut short or
//! described wrongly (on gltfpack's real output), quantized attributes without
//! KHR_mesh_quantization, Draco, KTX2-only textures, broken WebP, glTF 1.0, and the newer
//! things kiln must accept (textures on TEXCOORD_2, KTX2 with a PNG fallback).

use super::build::*;
use super::real::{real, write_real};
use super::Corpus;
use super::Expect::{self, Accept, MayAccept, Reject};
use serde_json::json;

const EXT: &str = "EXT_meshopt_compression";

pub(super) fn meshopt(c: &mut Corpus) {
    let base = real("Compressed/LampTable.meshopt.glb", 4.0);
    let views: Vec<usize> = (0..base.json["bufferViews"].as_array().map_or(0, Vec::len))
        .filter(|&v| base.json["bufferViews"][v].pointer(&format!("/extensions/{EXT}")).is_some())
        .collect();
    assert!(views.len() >= 2, "the meshopt asset has {} compressed views", views.len());
    let mut mutate = |name: &str, expect: Expect, f: &dyn Fn(&mut Doc)| {
        let mut d = base.clone();
        f(&mut d);
        write_real(c, format!("meshopt_{name}"), "compressed", expect, &d, true);
    };
    for (k, &v) in views.iter().enumerate() {
        let span = |d: &Doc| {
            let e = &d.json["bufferViews"][v]["extensions"][EXT];
            let at = e["byteOffset"].as_u64().unwrap_or(0) as usize;
            (at, at + e["byteLength"].as_u64().unwrap() as usize)
        };
        // The stream's header byte (0xa0 for attributes, 0xe0 for triangles) wrong: the
        // decoder refuses it.
        mutate(&format!("view{k}_header_zeroed"), Reject("meshoptimizer error"), &|d| {
            let (at, _) = span(d);
            d.bin[at] = 0;
        });
        // Cut short: the stream ends before its data does.
        mutate(&format!("view{k}_stream_cut"), Reject("meshoptimizer error"), &|d| {
            let (at, end) = span(d);
            set(&mut d.json, &format!("/bufferViews/{v}/extensions/{EXT}/byteLength"), json!((end - at) / 3));
        });
        // Every byte after the header flipped: garbage that decodes or not, never a crash.
        mutate(&format!("view{k}_stream_flipped"), MayAccept, &|d| {
            let (at, end) = span(d);
            for b in &mut d.bin[at + 1..end] {
                *b ^= 0x5A;
            }
        });
        mutate(&format!("view{k}_source_past_buffer"), Reject("past the end"), &|d| {
            set(&mut d.json, &format!("/bufferViews/{v}/extensions/{EXT}/byteOffset"), json!(4_000_000_000u64));
        });
        mutate(&format!("view{k}_count_huge"), Reject(""), &|d| {
            set(&mut d.json, &format!("/bufferViews/{v}/extensions/{EXT}/count"), json!(u32::MAX));
        });
        mutate(&format!("view{k}_mode_bogus"), Reject("mode"), &|d| {
            set(&mut d.json, &format!("/bufferViews/{v}/extensions/{EXT}/mode"), json!("LINES"));
        });
        mutate(&format!("view{k}_stride_3"), Reject("byteStride"), &|d| {
            set(&mut d.json, &format!("/bufferViews/{v}/extensions/{EXT}/byteStride"), json!(3));
        });
        mutate(&format!("view{k}_filter_bogus"), Reject("filter"), &|d| {
            set(&mut d.json, &format!("/bufferViews/{v}/extensions/{EXT}/filter"), json!("WAVELET"));
        });
        mutate(&format!("view{k}_source_buffer_missing"), Reject("does not exist"), &|d| {
            set(&mut d.json, &format!("/bufferViews/{v}/extensions/{EXT}/buffer"), json!(7));
        });
        mutate(&format!("view{k}_decodes_past_view"), Reject("byteLength"), &|d| {
            let count = d.json["bufferViews"][v]["extensions"][EXT]["count"].as_u64().unwrap();
            set(&mut d.json, &format!("/bufferViews/{v}/extensions/{EXT}/count"), json!(count * 2 + 3));
        });
    }
    // The quaternion filter on a stride it cannot take; a filter on indices.
    let stream = |v: usize| &base.json["bufferViews"][v]["extensions"][EXT];
    let attr = views.iter().copied().find(|&v| stream(v)["mode"] == "ATTRIBUTES" && stream(v)["byteStride"] == 4).unwrap();
    let tris = views.iter().copied().find(|&v| stream(v)["mode"] == "TRIANGLES").unwrap();
    mutate("quaternion_on_stride_4", Reject("filter QUATERNION"), &|d| {
        set(&mut d.json, &format!("/bufferViews/{attr}/extensions/{EXT}/filter"), json!("QUATERNION"));
    });
    mutate("filter_on_triangles", Reject("only allowed with mode ATTRIBUTES"), &|d| {
        set(&mut d.json, &format!("/bufferViews/{tris}/extensions/{EXT}/filter"), json!("OCTAHEDRAL"));
    });
    mutate("triangles_count_not_3n", Reject("multiple of 3"), &|d| {
        let n = d.json["bufferViews"][tris]["extensions"][EXT]["count"].as_u64().unwrap();
        set(&mut d.json, &format!("/bufferViews/{tris}/extensions/{EXT}/count"), json!(n - 1));
    });
    mutate("fallback_flag_removed", Reject("no uri"), &|d| remove(&mut d.json, "/buffers/1/extensions"));
    mutate("extension_dropped_from_lists", Reject(""), &|d| {
        for list in ["extensionsUsed", "extensionsRequired"] {
            d.json[list].as_array_mut().unwrap().retain(|e| e != EXT);
        }
    });
    // Quantized attributes need KHR_mesh_quantization.
    mutate("quantization_undeclared", Reject("which glTF does not allow"), &|d| {
        for list in ["extensionsUsed", "extensionsRequired"] {
            d.json[list].as_array_mut().unwrap().retain(|e| e != "KHR_mesh_quantization");
        }
    });
}

pub(super) fn newer(c: &mut Corpus) {
    c.tri_gltf("gltf_1_0", "compressed", Reject("glTF 1.0"), |d| {
        d.json = json!({"asset": {"version": "1.0"}, "accessors": {"a": {"bufferView": "v"}}, "meshes": {"m": {}}});
    });
    // Left out with a warning where the primitive has the set; refused where it lacks it.
    for (name, expect) in [("texture_on_texcoord_2", Accept), ("texture_on_texcoord_2_missing", Reject("TEXCOORD_2"))] {
        c.tri(name, "compressed", expect, |d| {
            textured_view(d, &png(2, 2, &[255; 16]), "image/png");
            set(&mut d.json, "/materials/0/pbrMetallicRoughness/baseColorTexture/texCoord", json!(2));
            if name == "texture_on_texcoord_2" {
                let uv = d.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"].clone();
                d.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_2"] = uv;
            }
        });
    }
    c.tri("basisu_only_texture", "compressed", Reject("KHR_texture_basisu"), |d| {
        textured_view(d, b"\xabKTX 20\xbb\r\n\x1a\n not really", "image/ktx2");
        d.json["textures"][0] = json!({"extensions": {"KHR_texture_basisu": {"source": 0}}});
        d.json["extensionsUsed"] = json!(["KHR_texture_basisu"]);
        d.json["extensionsRequired"] = json!(["KHR_texture_basisu"]);
    });
    c.tri("basisu_with_png_fallback", "compressed", Accept, |d| {
        textured_view(d, &png(2, 2, &[255; 16]), "image/png");
        d.json["textures"][0]["extensions"] = json!({"KHR_texture_basisu": {"source": 0}});
        d.json["extensionsUsed"] = json!(["KHR_texture_basisu"]);
    });
    c.tri("webp_corrupt", "compressed", Reject("cannot decode"), |d| {
        textured_view(d, b"RIFF\x20\x00\x00\x00WEBPVP8L\x10\x00\x00\x00\x2f\x01garbage", "image/webp");
        d.json["textures"][0] = json!({"extensions": {"EXT_texture_webp": {"source": 0}}});
        d.json["extensionsUsed"] = json!(["EXT_texture_webp"]);
        d.json["extensionsRequired"] = json!(["EXT_texture_webp"]);
    });
    c.tri("webp_source_missing", "compressed", Reject(""), |d| {
        textured_view(d, &png(2, 2, &[255; 16]), "image/png");
        d.json["textures"][0] = json!({"extensions": {"EXT_texture_webp": {"source": 5}}});
        d.json["extensionsUsed"] = json!(["EXT_texture_webp"]);
    });
}
