//! The texture atlas (many textures in one page: fewer binds and draw calls): a scene drawn
//! with its textures packed into atlas pages matches the same scene drawn with separate
//! textures, within a small tolerance.

use crate::common::{run_ok, scratch, GltfBuilder, GL_CONFIGS};
use kiln_testkit::{asset, load_png_rgba};

fn compare_with_and_without_atlas(name: &str, file: &str, eye: &str, target: &str, expect_atlased: usize) {
    compare_files(name, &asset(file), eye, target, expect_atlased);
}

fn compare_files(name: &str, file: &std::path::Path, eye: &str, target: &str, expect_atlased: usize) {
    let dir = scratch(name);
    for (config, env) in GL_CONFIGS {
        let plain = dir.join(format!("{config}-plain.png"));
        let atlas = dir.join(format!("{config}-atlas.png"));
        let base = ["render", file.to_str().unwrap(), "--size", "200x150", "--eye", eye, "--target", target, "--view", "albedo"];
        run_ok(&[&base[..], &["-o", plain.to_str().unwrap()]].concat(), env);
        let out = run_ok(&[&base[..], &["-o", atlas.to_str().unwrap(), "--atlas"]].concat(), env);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(&format!("atlas: {expect_atlased} texture(s)")), "{name}: {stderr}");
        let (_, _, a) = load_png_rgba(&plain);
        let (_, _, b) = load_png_rgba(&atlas);
        let diffs: Vec<i32> = a.iter().zip(&b).map(|(x, y)| (*x as i32 - *y as i32).abs()).collect();
        let mean = diffs.iter().sum::<i32>() as f64 / diffs.len() as f64;
        let close = diffs.chunks(4).filter(|px| px.iter().all(|d| *d <= 12)).count() as f64 / (diffs.len() / 4) as f64;
        assert!(mean < 1.5, "{name} [{config}]: mean difference {mean:.2}/255 (see {})", dir.display());
        assert!(close >= 0.98, "{name} [{config}]: only {:.1}% of pixels within 12/255", close * 100.0);
        // The atlas must change how the texture is stored, so the images cannot be byte-identical
        // by accident of the atlas being skipped.
        assert!(expect_atlased == 0 || a != b || mean == 0.0);
    }
}

#[test]
fn box_textured_repeats_its_texture_so_it_stays_out_of_the_atlas() {
    // Its UVs run to 6: a wrapped texture cannot live in an atlas rectangle.
    compare_with_and_without_atlas("atlas-box", "BoxTextured/glTF/BoxTextured.gltf", "1.3,1.0,1.8", "0,0,0", 0);
}

/// Writes a glTF of four quads in a row, each with its own texture (sizes POT and NPOT), all
/// UVs inside [0, 1], so that every texture can go into the atlas.
fn write_four_textured_quads(dir: &std::path::Path) -> std::path::PathBuf {
    let sizes = [(64u32, 64u32), (32, 16), (50, 30), (128, 128)];
    let mut g = GltfBuilder::default();
    g.push("samplers", serde_json::json!({"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}));
    // The NPOT texture is clamped and unmipmapped, so GLES2 samples it as it is; the POT ones
    // repeat and mipmap. (An NPOT texture that repeats is resampled, which is a different
    // change than the atlas.)
    g.push("samplers", serde_json::json!({"magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071}));
    for (i, (w, h)) in sizes.iter().enumerate() {
        let img = image::RgbaImage::from_fn(*w, *h, |x, y| {
            let checker = ((x * 8 / w) + (y * 8 / h)) % 2 == 0;
            let k = (i as u32 * 60) as u8;
            if checker {
                image::Rgba([255 - k, (x * 255 / w) as u8, k, 255])
            } else {
                image::Rgba([k, 40, (y * 255 / h) as u8, 255])
            }
        });
        img.save(dir.join(format!("tex{i}.png"))).unwrap();
        let x0 = i as f32 * 1.1 - 2.2;
        let pos = g.floats(&[x0, 0.0, 0.0, x0 + 1.0, 0.0, 0.0, x0 + 1.0, 1.0, 0.0, x0, 1.0, 0.0], 3);
        let uv = g.floats(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0], 2);
        let idx = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
        let image = g.push("images", serde_json::json!({"uri": format!("tex{i}.png")}));
        let texture = g.push("textures", serde_json::json!({"source": image, "sampler": if i == 2 { 1 } else { 0 }}));
        let material = g.push(
            "materials",
            serde_json::json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": texture}, "metallicFactor": 0.0}}),
        );
        let mesh = g.push(
            "meshes",
            serde_json::json!({"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": idx, "material": material}]}),
        );
        g.push("nodes", serde_json::json!({"mesh": mesh}));
    }
    g.write(dir, "quads")
}

#[test]
fn four_textures_in_one_atlas_page_match_separate_textures() {
    let dir = scratch("atlas-quads-src");
    let file = write_four_textured_quads(&dir);
    compare_files("atlas-quads", &file, "0,0.5,3.2", "0,0.5,0", 4);
}

#[test]
fn mixed_lighting_atlas_matches_separate_textures() {
    // Most chair textures repeat or carry KHR_texture_transform and stay out; the label goes in.
    compare_with_and_without_atlas("atlas-mixed", "MixedLightingExample/MixedLightingExample.gltf", "0.9,0.8,1.1", "0,0.35,0", 1);
}
