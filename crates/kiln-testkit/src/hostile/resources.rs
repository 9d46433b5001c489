//! What the document names: images, URIs (and the files they must not reach), textures and
//! materials, extensions.

use super::build::*;
use super::Expect::{Accept, MayAccept, Reject};
use super::{Corpus, Expect, Form};
use serde_json::{json, Value};

pub(super) fn images(c: &mut Corpus) {
    let good = png(2, 2, &[255; 16]);
    c.tri("image_neither_uri_nor_view", "images", Reject("neither"), |d| d.textured(json!({"mimeType": "image/png"})));
    c.tri("image_both_uri_and_view", "images", Reject(""), |d| {
        let v = d.view(&good);
        d.textured(json!({"bufferView": v, "mimeType": "image/png", "uri": "tex.png"}));
    });
    c.tri("image_view_without_mime", "images", Reject("mimeType"), |d| {
        let v = d.view(&good);
        d.textured(json!({"bufferView": v}));
    });
    c.tri("image_mime_gif_with_png_data", "images", MayAccept, |d| textured_view(d, &good, "image/gif"));
    c.tri("image_mime_jpeg_with_png_data", "images", MayAccept, |d| textured_view(d, &good, "image/jpeg"));
    c.tri("image_mime_html", "images", MayAccept, |d| textured_view(d, &good, "text/html"));
    c.tri("image_view_out_of_range", "images", Reject(""), |d| d.textured(json!({"bufferView": 99, "mimeType": "image/png"})));
    c.tri("image_view_with_stride", "images", MayAccept, |d| {
        textured_view(d, &good, "image/png");
        let v = d.json["images"][0]["bufferView"].as_u64().unwrap() as usize;
        d.json["bufferViews"][v]["byteStride"] = json!(4);
    });
    c.tri("image_unused_corrupt", "images", Reject(""), |d| {
        let v = d.view(b"definitely not an image");
        d.json["images"] = json!([{"bufferView": v, "mimeType": "image/png"}]);
    });
    let mut truncated = good.clone();
    truncated.truncate(good.len() / 2);
    let mut bad_crc = good.clone();
    bad_crc[30] ^= 0xFF;
    let mut bad_idat = good.clone();
    let n = bad_idat.len();
    bad_idat[n - 20] ^= 0xFF;
    let gif = b"GIF89a\x01\x00\x01\x00\x80\x00\x00\xff\xff\xff\x00\x00\x00!\xf9\x04\x00\x00\x00\x00\x00,\x00\x00\x00\x00\x01\x00\x01\x00\x00\x02\x02D\x01\x00;".to_vec();
    let jpeg_good = jpeg();
    let mut jpeg_cut = jpeg_good.clone();
    jpeg_cut.truncate(jpeg_good.len() / 2);
    let mut jpeg_garbled = jpeg_good.clone();
    for b in jpeg_garbled.iter_mut().skip(2).step_by(3) {
        *b = 0xFF;
    }
    let files: Vec<(&str, Vec<u8>, Expect)> = vec![
        ("png_valid", good.clone(), MayAccept),
        ("png_truncated", truncated, Reject("")),
        ("png_header_only", good[..8].to_vec(), Reject("")),
        ("png_bad_ihdr_crc", bad_crc, MayAccept),
        ("png_corrupt_idat", bad_idat, MayAccept),
        ("png_claims_65535_square", png_claiming(65535, 65535), Reject("")),
        ("png_claims_16385_wide", png_claiming(16385, 1), Reject("")),
        ("png_claims_16384_square", png_claiming(16384, 16384), Reject("")),
        ("png_claims_9000_square", png_claiming(9000, 9000), Reject("at most 67108864 pixels")),
        ("png_claims_zero_size", png_claiming(0, 0), Reject("")),
        ("png_claims_u32_max", png_claiming(u32::MAX, u32::MAX), Reject("")),
        (
            "png_16bit_grey",
            {
                let mut b = Vec::new();
                image::write_buffer_with_format(
                    &mut std::io::Cursor::new(&mut b),
                    &[0u8, 1, 2, 3, 4, 5, 6, 7],
                    2,
                    2,
                    image::ExtendedColorType::L16,
                    image::ImageFormat::Png,
                )
                .unwrap();
                b
            },
            MayAccept,
        ),
        ("jpeg_valid", jpeg_good.clone(), MayAccept),
        ("jpeg_truncated", jpeg_cut, MayAccept),
        ("jpeg_garbled", jpeg_garbled, MayAccept),
        ("jpeg_claims_65535_square", jpeg_claiming(65535, 65535), Reject("")),
        ("jpeg_claims_zero", jpeg_claiming(0, 0), Reject("")),
        ("jpeg_soi_only", vec![0xFF, 0xD8, 0xFF, 0xD9], Reject("")),
        ("gif", gif, Reject("")),
        ("empty", Vec::new(), Reject("")),
        ("text", b"hello, I am a texture".to_vec(), Reject("")),
        (
            "bmp_magic",
            b"BM\x3a\x00\x00\x00\x00\x00\x00\x00\x36\x00\x00\x00\x28\x00\x00\x00\xff\xff\x00\x00\xff\xff\x00\x00".to_vec(),
            Reject(""),
        ),
    ];
    for (name, bytes, expect) in files {
        c.tri_gltf(&format!("image_file_{name}"), "images", expect.clone(), |d| textured_file(d, bytes.clone()));
        c.tri(&format!("image_view_{name}"), "images", expect.clone(), |d| textured_view(d, &bytes, "image/png"));
    }
    c.tri("image_data_uri_bad_base64", "images", Reject("base64"), |d| d.textured(json!({"uri": "data:image/png;base64,%%%%"})));
    c.tri("image_data_uri_not_base64", "images", Reject(""), |d| d.textured(json!({"uri": "data:image/png,rawbytes"})));
    c.tri("image_data_uri_no_comma", "images", Reject(""), |d| d.textured(json!({"uri": "data:image/png;base64"})));
    c.tri("image_data_uri_valid", "images", MayAccept, |d| {
        d.textured(json!({"uri": format!("data:image/png;base64,{}", base64_encode(&good))}))
    });
    c.tri_gltf("image_uri_empty", "images", Reject(""), |d| d.textured(json!({"uri": ""})));
    c.tri_gltf("image_uri_folder", "images", Reject(""), |d| {
        d.textured(json!({"uri": "sub"}));
        d.files.push(("sub/x".into(), b"x".to_vec()));
    });
}

/// Symbolic links: (link, target).
type Links<'a> = &'a [(&'a str, &'a str)];

pub(super) fn uris(c: &mut Corpus) {
    // URIs aimed at the secret files beside the corpus. Each case folder is
    // <root>/cases/<case>/, and the secrets are at <root>/cases/secret.* and <root>/secret.*.
    let outside = "outside the asset's folder";
    let absolute = "absolute path";
    let mut escapes: Vec<(String, &str, &'static str)> = vec![
        ("dotdot".into(), "../secret", outside),
        ("dotdot_twice".into(), "../../secret", outside),
        ("dotslash_dotdot".into(), "./../secret", outside),
        ("percent_dots".into(), "%2e%2e/secret", outside),
        ("percent_dots_upper".into(), "%2E%2E/secret", outside),
        ("percent_slash".into(), "..%2fsecret", outside),
        ("percent_everything".into(), "%2e%2e%2f%2e%2e%2fsecret", outside),
        ("through_sub".into(), "sub/../../secret", outside),
        ("through_sub_percent".into(), "sub/%2e%2e/%2e%2e/secret", outside),
        ("deep_climb".into(), "../../../../../../../../../../../../secret", outside),
        ("etc_passwd".into(), "/etc/passwd#", absolute),
        ("percent_root".into(), "%2Fetc%2Fpasswd#", absolute),
        ("file_scheme".into(), "file:///etc/passwd#", absolute),
        ("file_scheme_upper".into(), "FILE:///etc/passwd#", absolute),
        ("file_localhost".into(), "file://localhost/etc/passwd#", absolute),
        ("file_host".into(), "file://server/share/secret", "another host"),
        ("file_relative_climb".into(), "file:../secret", outside),
        ("windows_drive".into(), "C:/Windows/win.ini#", absolute),
        ("windows_drive_backslash".into(), "C:\\Windows\\win.ini#", absolute),
        ("windows_drive_relative".into(), "C:secret", absolute),
        ("unc_backslash".into(), "\\\\server\\share\\secret", absolute),
        ("unc_slash".into(), "//server/share/secret", absolute),
        ("backslash_root".into(), "\\secret", absolute),
        ("proc_self".into(), "/proc/self/environ#", absolute),
        ("dev_zero".into(), "/dev/zero#", absolute),
        ("http".into(), "http://example.com/secret", "not http: URIs"),
        ("https".into(), "https://example.com/secret", "not https: URIs"),
        ("ftp".into(), "ftp://example.com/secret", "not ftp: URIs"),
        ("nul_byte".into(), "scene%00.bin#", "NUL"),
        ("folder_itself".into(), ".#", ""),
        ("parent_folder".into(), "..#", outside),
    ];
    escapes.push(("absolute_to_secret".into(), "@ABS@secret", absolute));
    escapes.push(("file_uri_to_secret".into(), "file://@ABS@secret", absolute));
    for (name, uri, keyword) in &escapes {
        for (what, ext) in [("buffer", "bin"), ("image", "png")] {
            let uri = if let Some(u) = uri.strip_suffix('#') { u.to_string() } else { format!("{uri}.{ext}") };
            let mut d = triangle();
            d.files.push(("sub/keep".into(), Vec::new()));
            d.files.push(("tex.png".into(), png(2, 2, &[255; 16])));
            if what == "buffer" {
                d.json["buffers"][0]["uri"] = json!(uri);
            } else {
                d.textured(json!({"uri": uri}));
            }
            let expect = Reject(keyword);
            c.doc(format!("uri_{what}_{name}"), "uris", expect, Form::Gltf, &d);
        }
    }
    // Symbolic links out of the folder: to the secret file, to the folder above, in a chain.
    let links: &[(&str, Links, &str)] = &[
        ("symlink_file", &[("link.EXT", "../secret.EXT")], "link.EXT"),
        ("symlink_folder", &[("up", "..")], "up/secret.EXT"),
        ("symlink_chain", &[("a.EXT", "b.EXT"), ("b.EXT", "../../secret.EXT")], "a.EXT"),
        ("symlink_in_sub", &[("sub/up", "../..")], "sub/up/secret.EXT"),
        ("symlink_absolute", &[("abs.EXT", "/etc/passwd")], "abs.EXT"),
        ("symlink_dangling_outside", &[("gone.EXT", "../no-such-file")], "gone.EXT"),
    ];
    for (name, ls, uri) in links {
        for (what, ext) in [("buffer", "bin"), ("image", "png")] {
            let mut d = triangle();
            d.files.push(("sub/keep".into(), Vec::new()));
            d.extra.symlinks = ls.iter().map(|(l, t)| (l.replace("EXT", ext), t.replace("EXT", ext))).collect();
            let uri = uri.replace("EXT", ext);
            if what == "buffer" {
                d.json["buffers"][0]["uri"] = json!(uri);
            } else {
                d.textured(json!({"uri": uri}));
            }
            let keyword = if *name == "symlink_dangling_outside" { "" } else { outside };
            c.doc(format!("uri_{what}_{name}"), "uris", Reject(keyword), Form::Gltf, &d);
        }
    }
    // What stays inside is read.
    c.tri_gltf("uri_inside_through_sub", "uris", MayAccept, |d| {
        d.json["buffers"][0]["uri"] = json!("sub/../scene.bin");
        d.files.push(("sub/keep".into(), Vec::new()));
    });
    c.tri_gltf("uri_inside_percent_space", "uris", MayAccept, |d| {
        d.json["buffers"][0]["uri"] = json!("my%20scene.bin");
        d.files.push(("my scene.bin".into(), triangle_bin()));
    });
    c.tri_gltf("uri_inside_symlink", "uris", MayAccept, |d| {
        d.json["buffers"][0]["uri"] = json!("alias.bin");
        d.extra.symlinks.push(("alias.bin".into(), "scene.bin".into()));
    });
    c.tri_gltf("uri_out_and_back_in", "uris", MayAccept, |d| {
        d.json["buffers"][0]["uri"] = json!("../uri_out_and_back_in/scene.bin");
    });
    c.tri_gltf("uri_in_sub_folder", "uris", MayAccept, |d| {
        d.json["buffers"][0]["uri"] = json!("sub/data.bin");
        d.files.push(("sub/data.bin".into(), triangle_bin()));
    });
    c.tri_gltf("uri_query_string", "uris", Reject(""), |d| d.json["buffers"][0]["uri"] = json!("scene.bin?x=1"));
    c.tri_gltf("uri_double_encoded_dots", "uris", Reject(""), |d| d.json["buffers"][0]["uri"] = json!("%252e%252e/secret.bin"));
    c.tri_gltf("uri_overlong_utf8_dots", "uris", Reject(""), |d| d.json["buffers"][0]["uri"] = json!("%c0%ae%c0%ae/secret.bin"));
    c.tri_gltf("uri_backslash_climb", "uris", Reject(""), |d| d.json["buffers"][0]["uri"] = json!("..\\secret.bin"));
}

pub(super) fn textures_and_materials(c: &mut Corpus) {
    let good = png(2, 2, &[255; 16]);
    c.tri("texture_texcoord_1_missing", "textures", Reject("TEXCOORD_1"), |d| {
        textured_view(d, &good, "image/png");
        d.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(1);
    });
    c.tri("metal_rough_texcoord_1_missing", "textures", Reject("TEXCOORD_1"), |d| {
        textured_view(d, &good, "image/png");
        d.json["materials"][0]["pbrMetallicRoughness"]["metallicRoughnessTexture"] = json!({"index": 0, "texCoord": 1});
    });
    c.tri("occlusion_texcoord_1_missing", "textures", Reject("TEXCOORD_1"), |d| {
        textured_view(d, &good, "image/png");
        d.json["materials"][0]["occlusionTexture"] = json!({"index": 0, "texCoord": 1, "strength": 0.5});
    });
    c.tri("texture_texcoord_huge", "textures", Reject(""), |d| {
        textured_view(d, &good, "image/png");
        d.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(4_000_000_000u64);
    });
    c.tri("texture_transform_texcoord_missing", "textures", Reject("TEXCOORD_3"), |d| {
        textured_view(d, &good, "image/png");
        d.json["extensionsUsed"] = json!(["KHR_texture_transform"]);
        d.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] =
            json!({"KHR_texture_transform": {"texCoord": 3}});
    });
    c.tri("texture_transform_scale_zero", "textures", MayAccept, |d| {
        textured_view(d, &good, "image/png");
        d.json["extensionsUsed"] = json!(["KHR_texture_transform"]);
        d.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] =
            json!({"KHR_texture_transform": {"scale": [0, 0], "rotation": 1e20}});
    });
    c.tri("texture_without_source", "textures", MayAccept, |d| {
        textured_view(d, &good, "image/png");
        remove(&mut d.json, "/textures/0/source");
    });
    for (name, key, v) in [
        ("wrap_invalid", "wrapS", json!(1234)),
        ("mag_filter_invalid", "magFilter", json!(9729 + 5)),
        ("min_filter_invalid", "minFilter", json!(1)),
        ("wrap_string", "wrapT", json!("REPEAT")),
    ] {
        c.tri(&format!("sampler_{name}"), "textures", Reject(""), |d| {
            textured_view(d, &good, "image/png");
            d.json["samplers"] = json!([{ key: v }]);
            d.json["textures"][0]["sampler"] = json!(0);
        });
    }
    c.tri("sampler_mipmaps_npot", "textures", MayAccept, |d| {
        textured_view(d, &png(3, 5, &[128; 60]), "image/png");
        d.json["samplers"] = json!([{"minFilter": 9987, "wrapS": 33648, "wrapT": 10497}]);
        d.json["textures"][0]["sampler"] = json!(0);
    });
    c.tri("texture_used_as_every_map", "textures", MayAccept, |d| {
        textured_view(d, &good, "image/png");
        d.json["materials"][0]["normalTexture"] = json!({"index": 0, "scale": -3});
        d.json["materials"][0]["emissiveTexture"] = json!({"index": 0});
        d.json["materials"][0]["occlusionTexture"] = json!({"index": 0, "strength": 7});
        d.json["materials"][0]["emissiveFactor"] = json!([1, 1, 1]);
    });
    c.tri("material_double_sided_string", "textures", Reject(""), |d| {
        d.json["materials"] = json!([{"doubleSided": "yes"}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("materials_unused_many", "textures", MayAccept, |d| d.json["materials"] = Value::Array((0..5000).map(|_| json!({})).collect()));
}

pub(super) fn extensions(c: &mut Corpus) {
    for ext in ["EXT_kiln_made_up", "KHR_texture_basisu", "KHR_materials_variants"] {
        c.tri(&format!("ext_required_{ext}"), "extensions", Reject("requires the glTF extension"), |d| {
            d.json["extensionsUsed"] = json!([ext]);
            d.json["extensionsRequired"] = json!([ext]);
        });
    }
    c.tri("ext_required_draco", "extensions", Reject("KHR_draco_mesh_compression"), |d| {
        d.json["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
        d.json["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    });
    // Required but unused: nothing to decode.
    c.tri("ext_required_meshopt_unused", "extensions", Accept, |d| {
        d.json["extensionsUsed"] = json!(["EXT_meshopt_compression"]);
        d.json["extensionsRequired"] = json!(["EXT_meshopt_compression"]);
    });
    c.tri("ext_required_not_used", "extensions", Reject("extensionsUsed"), |d| {
        d.json["extensionsRequired"] = json!(["KHR_texture_transform"])
    });
    c.tri("ext_required_unknown_not_used", "extensions", Reject(""), |d| d.json["extensionsRequired"] = json!(["EXT_kiln_made_up"]));
    c.tri("ext_used_unknown", "extensions", MayAccept, |d| d.json["extensionsUsed"] = json!(["EXT_kiln_made_up"]));
    c.tri("ext_used_twice", "extensions", MayAccept, |d| d.json["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_lights_punctual"]));
    c.tri("ext_object_unknown_everywhere", "extensions", MayAccept, |d| {
        d.json["extensionsUsed"] = json!(["EXT_kiln_made_up"]);
        for p in ["/extensions", "/nodes/0/extensions", "/meshes/0/extensions", "/accessors/0/extensions", "/asset/extensions"] {
            set(&mut d.json, p, json!({"EXT_kiln_made_up": {"anything": [1, 2, {"x": null}]}}));
        }
    });
    c.tri("ext_lights_not_an_object", "extensions", Reject(""), |d| {
        d.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        d.json["extensions"] = json!({"KHR_lights_punctual": [1, 2]});
    });
    c.tri("ext_lights_without_lights_array", "extensions", MayAccept, |d| {
        d.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        d.json["extensions"] = json!({"KHR_lights_punctual": {}});
    });
    c.tri("ext_kiln_lightmaps_garbage", "extensions", Reject(""), |d| {
        d.json["extensionsUsed"] = json!(["KILN_lightmaps"]);
        d.json["extensions"] = json!({"KILN_lightmaps": {"pages": "many", "version": -1}});
    });
    c.tri("ext_kiln_lightmaps_empty", "extensions", MayAccept, |d| {
        d.json["extensionsUsed"] = json!(["KILN_lightmaps"]);
        d.json["extensions"] = json!({"KILN_lightmaps": {}});
    });
    c.tri("ext_quantization_required_float", "extensions", MayAccept, |d| {
        d.json["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
        d.json["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    });
}
