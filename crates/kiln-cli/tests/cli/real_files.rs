//! Files as real tools write them: meshopt-compressed and quantized (gltfpack, glTF-Transform),
//! WebP textures, Blender files whose generator string a tool replaced, and unlit materials.
//! Each compressed file is held to its original's image (assets/models/Compressed/SOURCE.md
//! says how each was made).

use crate::common::{scratch, srgb, GltfBuilder, KilnRun, GL_CONFIGS};
use kiln_testkit::{asset, validate_gltf, validator_counts};
use serde_json::json;
use std::path::Path;

/// The share of pixels whose largest channel difference is over `tolerance` (of 255), and
/// the largest difference.
fn differing(a: &[u8], b: &[u8], tolerance: u8) -> (f64, u8) {
    assert_eq!(a.len(), b.len());
    let mut over = 0usize;
    let mut worst = 0u8;
    for (p, q) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let d = (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0);
        worst = worst.max(d);
        over += (d > tolerance) as usize;
    }
    (over as f64 / (a.len() / 4) as f64, worst)
}

fn render(file: &Path, out: &Path, extra: &[&str]) -> Vec<u8> {
    KilnRun::render(file, out).size(320, 240).args(extra).rgba()
}

/// Quantized positions (14 bits) move silhouettes by a fraction of a pixel: the few pixels
/// along edges that flip are allowed, a shift in light anywhere else is not.
const EDGE_PIXELS: f64 = 0.001;

#[test]
fn a_gltfpack_compressed_blender_file_renders_as_its_original_does() {
    let dir = scratch("real-lamptable");
    let original = render(&asset("BlenderScenes/LampTable.glb"), &dir.join("original.png"), &[]);
    // gltfpack replaced the generator string: Blender's units are told from the content.
    let packed = asset("Compressed/LampTable.meshopt.glb");
    let compressed = render(&packed, &dir.join("compressed.png"), &[]);
    let (share, worst) = differing(&original, &compressed, 13);
    assert!(share <= EDGE_PIXELS, "{:.3}% of pixels differ by more than 13/255 (worst {worst})", share * 100.0);
    // The same file read with glTF's units loses the bulb's emission (and the exposure metered
    // on it): the comparison above can fail.
    let gltf_units = render(&packed, &dir.join("gltf-units.png"), &["--units", "gltf"]);
    let (share, _) = differing(&original, &gltf_units, 13);
    assert!(share > 0.01, "--units gltf changed only {:.3}% of pixels", share * 100.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn meshopt_filters_decode_as_the_originals_do() {
    let dir = scratch("real-filters");
    // Fox: EXPONENTIAL positions, QUATERNION rotations, a skin mid-clip. BoxTextured:
    // OCTAHEDRAL normals (glTF-Transform).
    for (original, compressed, extra) in [
        ("Fox/Fox.glb", "Compressed/Fox.meshopt.glb", &["--time", "0.7"][..]),
        ("BoxTextured/glTF-Binary/BoxTextured.glb", "Compressed/BoxTextured.meshopt.glb", &[][..]),
    ] {
        let a = render(&asset(original), &dir.join("a.png"), extra);
        let b = render(&asset(compressed), &dir.join("b.png"), extra);
        let (share, worst) = differing(&a, &b, 13);
        assert!(share <= EDGE_PIXELS, "{compressed}: {:.3}% of pixels off by over 13/255 (worst {worst})", share * 100.0);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_webp_only_texture_draws_as_its_png_does() {
    let dir = scratch("real-webp");
    let png = render(&asset("BoxTextured/glTF/BoxTextured.gltf"), &dir.join("png.png"), &[]);
    let webp = render(&asset("Compressed/BoxTextured-WebP/BoxTextured.gltf"), &dir.join("webp.png"), &[]);
    // Lossless WebP: the same texels, the same picture.
    assert_eq!(differing(&png, &webp, 0), (0.0, 0));
    // Baked, the texture stays WebP-only as the file had it, and the file valid.
    let baked = dir.join("baked.glb");
    KilnRun::bake(&asset("Compressed/BoxTextured-WebP/BoxTextured.gltf"), &baked)
        .args(["--texels-per-unit", "8", "--samples", "8", "--bounces", "1", "--no-world-maps"])
        .run_ok();
    if let Some(report) = validate_gltf(&[&baked]) {
        assert_eq!(validator_counts(&report, &baked).0, 0, "{report}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_compressed_file_bakes_into_a_valid_uncompressed_one() {
    let dir = scratch("real-bake");
    let out = dir.join("baked.glb");
    let small = ["--texels-per-unit", "4", "--samples", "8", "--area-samples", "8", "--bounces", "1", "--no-world-maps"];
    KilnRun::bake(&asset("Compressed/LampTable.meshopt.glb"), &out).args(small).run_ok();
    let scene = kiln_scene::load(&out, &Default::default()).unwrap();
    assert!(scene.baked.is_some());
    // The writer copied the decoded views: the baked file no longer needs meshopt.
    assert!(!scene.extensions_used.iter().any(|e| e.contains("meshopt")), "{:?}", scene.extensions_used);
    // 404 triangles, and the single-sided copies the bake may add for double-sided ones.
    assert!(scene.triangle_count() >= 404, "{} triangles", scene.triangle_count());
    if let Some(report) = validate_gltf(&[&out]) {
        assert_eq!(validator_counts(&report, &out).0, 0, "{report}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A grey floor lit by a point light, and in front of it an unlit quad (with an emissive
/// factor, which unlit ignores) of base colour `UNLIT`.
fn unlit_scene(dir: &Path) -> std::path::PathBuf {
    let mut g = GltfBuilder::default();
    let quad = |g: &mut GltfBuilder, h: f32, z: f32, material: usize| {
        let pos = g.floats(&[-h, -h, z, h, -h, z, h, h, z, -h, h, z], 3);
        let normal = g.floats(&[0.0, 0.0, 1.0].repeat(4), 3);
        let idx = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
        let mesh = g.push(
            "meshes",
            json!({"primitives": [{"attributes": {"POSITION": pos, "NORMAL": normal}, "indices": idx, "material": material}]}),
        );
        g.push("nodes", json!({"mesh": mesh}));
    };
    let floor = g.push("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0]}}));
    let unlit = g.push(
        "materials",
        json!({
            "pbrMetallicRoughness": {"baseColorFactor": [UNLIT[0], UNLIT[1], UNLIT[2], 1.0]},
            "emissiveFactor": [1.0, 1.0, 1.0],
            "extensions": {"KHR_materials_unlit": {}}
        }),
    );
    quad(&mut g, 2.0, 0.0, floor);
    quad(&mut g, 0.5, 0.5, unlit);
    g.push("nodes", json!({"translation": [0.0, 0.0, 3.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}));
    g.json["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_materials_unlit"]);
    g.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 6.0}]}});
    g.write(dir, "unlit")
}

const UNLIT: [f32; 3] = [0.9, 0.3, 0.1];

fn px(rgba: &[u8], x: usize, y: usize) -> [u8; 3] {
    let i = (y * 64 + x) * 4;
    [rgba[i], rgba[i + 1], rgba[i + 2]]
}

#[test]
fn unlit_materials_draw_their_base_colour_under_any_light() {
    let dir = scratch("real-unlit");
    let file = unlit_scene(&dir);
    let view = ["--size", "64x64", "--eye", "0,0,5", "--target", "0,0,0", "--fov-y", "40"];
    let want = UNLIT.map(|c| srgb(c) * 255.0);
    let baked = dir.join("baked.glb");
    let small = ["--texels-per-unit", "8", "--samples", "16", "--area-samples", "8", "--bounces", "1", "--no-world-maps"];
    KilnRun::bake(&file, &baked).args(small).run_ok();
    let runs = [("dynamic lights", &file, &["--no-bake"][..]), ("baked", &baked, &[][..])];
    for ((what, input, extra), (config, env)) in runs.into_iter().flat_map(|r| GL_CONFIGS.iter().map(move |c| (r, *c))) {
        let what = format!("{what} [{config}]");
        let rgba = KilnRun::render(input, &dir.join("out.png")).linear().args(view).args(extra).env(env).rgba();
        // The centre is the unlit quad: its base colour, exactly, however it is lit.
        let got = px(&rgba, 32, 32);
        for c in 0..3 {
            assert!((got[c] as f32 - want[c]).abs() <= 1.0, "{what}: unlit centre {got:?}, expected {want:?}");
        }
        // The floor beside it is lit, grey but for the unlit quad's glow in the bake.
        let floor = px(&rgba, 32, 8);
        assert!(floor[2] > 20 && floor[1].abs_diff(floor[2]) <= 2, "{what}: lit floor {floor:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn info_lists_what_is_not_drawn_once_each_and_units_can_be_forced() {
    let file = asset("Compressed/LampTable.meshopt.glb");
    let info = |extra: &[&str]| {
        let out = crate::common::run_ok(&[&["info", file.to_str().unwrap()][..], extra].concat(), &[]);
        (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (stdout, stderr) = info(&[]);
    // Blender's Principled defaults, on all four materials: one line each, not four.
    let specular =
        "KHR_materials_specular (material 0 \"CheckerFloor\", material 1 \"Wood\", material 2 \"Shade\", material 3 \"BulbGlow\")";
    // KHR_materials_specular and KHR_materials_ior (metal and roughness are drawn).
    assert!(stdout.contains("not drawn: 2\n") && stdout.contains(&format!("\n  {specular}; ")), "{stdout}");
    assert_eq!(stderr.matches("not drawn: KHR_materials_specular").count(), 1, "{stderr}");
    assert!(!stderr.contains("ignoring the optional glTF extension KHR_materials_specular"), "said twice: {stderr}");
    // The bulb's strength-10 emission in Blender's units (times 683), unless told otherwise.
    assert!(stdout.contains("emissive [6830.0, 6147.0, 4781.0]"), "{stdout}");
    let (gltf, _) = info(&["--units", "gltf"]);
    assert!(gltf.contains("emissive [10.0, 9.0, 7.0]"), "{gltf}");
    let (blender, _) = info(&["--units", "blender"]);
    assert!(blender.contains("emissive [6830.0, 6147.0, 4781.0]"), "{blender}");
}
