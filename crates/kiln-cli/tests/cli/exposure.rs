//! Exposure and tone mapping: Blender-exported scenes look exposed with no flags (their
//! lightmap view too), the tone curves match their published formulas, `.pfm` output holds
//! linear radiance, and the linear contracts (`--tonemap none --exposure EV`) are what they
//! were.

use crate::common::{kiln, run_ok, scratch, srgb, GltfBuilder};
use kiln_testkit::asset;
use std::path::Path;

fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgba8();
    (img.width(), img.height(), img.into_raw())
}

/// Of the drawn pixels (alpha > 0): the share blown to white (every channel 250 or more) and
/// the median sRGB luma.
fn exposure_figures(rgba: &[u8]) -> (f32, f32) {
    let drawn: Vec<&[u8]> = rgba.chunks_exact(4).filter(|p| p[3] > 0).collect();
    assert!(drawn.len() > 100, "the scene should cover the image, drew {} pixels", drawn.len());
    let blown = drawn.iter().filter(|p| p[..3].iter().all(|&c| c >= 250)).count() as f32 / drawn.len() as f32;
    let mut luma: Vec<f32> = drawn.iter().map(|p| (0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32) / 255.0).collect();
    luma.sort_by(f32::total_cmp);
    (blown, luma[luma.len() / 2])
}

fn assert_exposed(name: &str, png: &Path) {
    let (_, _, rgba) = read_png(png);
    let (blown, median) = exposure_figures(&rgba);
    assert!(blown <= 0.03, "{name}: {:.1}% of the drawn pixels blown to white", blown * 100.0);
    assert!((0.12..=0.85).contains(&median), "{name}: median sRGB luma {median:.3} (want 0.12..0.85)");
}

#[test]
fn blender_scenes_and_real_files_look_exposed_with_no_flags() {
    let dir = scratch("exposure-defaults");
    for rel in ["BlenderScenes/SunRoom.glb", "BlenderScenes/LampTable.glb", "MixedLightingExample/MixedLightingExample.gltf"] {
        let out = dir.join("out.png");
        // Only the background is set: transparent, so the test can tell what was drawn.
        let run = run_ok(&["render", asset(rel).to_str().unwrap(), "-o", out.to_str().unwrap(), "--background", "transparent"], &[]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(stderr.contains("exposure: auto picked EV"), "{rel}: kiln says which exposure it picked:\n{stderr}");
        assert_exposed(rel, &out);
    }
}

#[test]
fn blender_scenes_look_exposed_after_a_bake_too() {
    let dir = scratch("exposure-baked");
    // SunRoom from inside the room, where the bake has light: seen from outside, a baked scene
    // with no sky light is black wherever the sun does not reach, as in a path tracer.
    // LampTable from its default view.
    let cases: [(&str, &[&str]); 2] =
        [("BlenderScenes/SunRoom.glb", &["--eye", "2.6,1.6,2.2", "--target", "-1,0.8,-1"]), ("BlenderScenes/LampTable.glb", &[])];
    // A quick bake: few rays are enough to judge exposure.
    let quick = ["--samples", "16", "--area-samples", "8", "--bounces", "1", "--no-world-maps"];
    for (rel, camera) in cases {
        let baked = dir.join("baked.glb");
        run_ok(&[&["bake", asset(rel).to_str().unwrap(), "-o", baked.to_str().unwrap()][..], &quick[..]].concat(), &[]);
        let out = dir.join("out.png");
        let args = [&["render", baked.to_str().unwrap(), "-o", out.to_str().unwrap(), "--background", "transparent"][..], camera].concat();
        run_ok(&args, &[]);
        assert_exposed(&format!("{rel} baked"), &out);
        // The lightmap view is linear but exposed as the picture is (in the file's physical
        // units 0 EV is white everywhere).
        run_ok(&[&args[..], &["--view", "lightmap"]].concat(), &[]);
        assert_exposed(&format!("{rel} baked, --view lightmap"), &out);
    }
}

#[test]
fn a_scene_without_lights_is_exposed_by_its_headlight() {
    let dir = scratch("exposure-headlight");
    let out = dir.join("out.png");
    let file = asset("BoxTextured/glTF-Binary/BoxTextured.glb");
    run_ok(&["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--background", "transparent"], &[]);
    assert_exposed("BoxTextured (headlight)", &out);
}

/// The Khronos PBR Neutral tone mapper as published (glTF sample renderer / Khronos
/// reference), written independently of kiln's.
fn khronos_neutral(c: [f32; 3]) -> [f32; 3] {
    let start_compression = 0.8 - 0.04;
    let desaturation = 0.15;
    let x = c[0].min(c[1]).min(c[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let mut c = c.map(|v| v - offset);
    let peak = c[0].max(c[1]).max(c[2]);
    if peak < start_compression {
        return c;
    }
    let d = 1.0 - start_compression;
    let new_peak = 1.0 - d * d / (peak + d - start_compression);
    c = c.map(|v| v * new_peak / peak);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    c.map(|v| v * (1.0 - g) + new_peak * g)
}

/// Narkowicz's ACES filmic fit (2015), as published.
fn narkowicz_aces(c: [f32; 3]) -> [f32; 3] {
    c.map(|x| ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0))
}

/// Unlit quads side by side, each emitting one radiance (black base colour, no lights would
/// mean a headlight: a light far away below the quads keeps them unlit instead).
fn emitter_strip(dir: &Path, radiances: &[[f32; 3]]) -> std::path::PathBuf {
    let mut b = GltfBuilder::default();
    let n = radiances.len() as f32;
    for (i, r) in radiances.iter().enumerate() {
        let x0 = -n + 2.0 * i as f32;
        let pos = b.floats(&[x0, -1.0, 0.0, x0 + 2.0, -1.0, 0.0, x0 + 2.0, 1.0, 0.0, x0, 1.0, 0.0], 3);
        let nrm = b.floats(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0], 3);
        let idx = b.indices_u16(&[0, 1, 2, 0, 2, 3]);
        let strength = r.iter().copied().fold(1.0f32, f32::max);
        let m = b.push(
            "materials",
            serde_json::json!({
                "pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, 1.0]},
                "emissiveFactor": r.map(|v| v / strength),
                "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": strength}}
            }),
        );
        let mesh = b.push(
            "meshes",
            serde_json::json!({"primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx, "material": m}]}),
        );
        b.push("nodes", serde_json::json!({"mesh": mesh}));
    }
    // A light of no intensity: the scene has a light, so no headlight is added.
    b.push("nodes", serde_json::json!({"translation": [0.0, 0.0, -5.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}));
    // An orthographic camera that frames the strip exactly, so quad i covers the i-th slice of
    // the image.
    let n = radiances.len() as f32;
    b.push("cameras", serde_json::json!({"type": "orthographic", "orthographic": {"xmag": n, "ymag": 1.0, "znear": 0.1, "zfar": 10.0}}));
    b.push("nodes", serde_json::json!({"translation": [0.0, 0.0, 5.0], "camera": 0}));
    b.json["extensions"] = serde_json::json!({"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 0.0}]}});
    b.json["extensionsUsed"] = serde_json::json!(["KHR_lights_punctual", "KHR_materials_emissive_strength"]);
    let count = radiances.len();
    b.json["scenes"] = serde_json::json!([{"nodes": (0..count + 2).collect::<Vec<_>>()}]);
    b.json["scene"] = serde_json::json!(0);
    b.write(dir, "strip")
}

/// The centre pixel of each quad of a strip rendered at `size` with `flags`.
fn strip_pixels(file: &Path, out: &Path, count: usize, flags: &[&str]) -> Vec<[u8; 4]> {
    let width = 64 * count as u32;
    let size = format!("{width}x64");
    let mut args = vec!["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", &size, "--camera", "0"];
    args.extend_from_slice(flags);
    run_ok(&args, &[]);
    let (w, _, rgba) = read_png(out);
    (0..count)
        .map(|i| {
            // Centre of quad i in screen space: the strip spans the view symmetrically.
            let x = ((i as f32 + 0.5) / count as f32 * w as f32) as usize;
            let at = (32 * w as usize + x) * 4;
            [rgba[at], rgba[at + 1], rgba[at + 2], rgba[at + 3]]
        })
        .collect()
}

const RADIANCES: [[f32; 3]; 6] = [[0.05, 0.05, 0.05], [0.3, 0.2, 0.1], [0.7, 0.7, 0.7], [1.0, 0.5, 0.25], [2.0, 2.0, 2.0], [8.0, 3.0, 1.0]];

#[test]
fn tone_curves_match_their_published_formulas_on_the_gpu() {
    let dir = scratch("exposure-curves");
    let file = emitter_strip(&dir, &RADIANCES);
    let out = dir.join("strip.png");
    for (flag, curve) in [("neutral", khronos_neutral as fn([f32; 3]) -> [f32; 3]), ("aces", narkowicz_aces), ("none", |c| c)] {
        let got = strip_pixels(&file, &out, RADIANCES.len(), &["--tonemap", flag, "--exposure", "0"]);
        for (r, p) in RADIANCES.iter().zip(&got) {
            let want = curve(*r).map(|v| srgb(v.clamp(0.0, 1.0)) * 255.0);
            for c in 0..3 {
                assert!(
                    (p[c] as f32 - want[c]).abs() <= 1.5,
                    "--tonemap {flag}: radiance {r:?} gave {p:?}, the published curve {want:?} (channel {c})"
                );
            }
        }
    }
}

#[test]
fn pfm_output_holds_linear_radiance_before_exposure() {
    let dir = scratch("exposure-pfm");
    let file = emitter_strip(&dir, &RADIANCES);
    let out = dir.join("strip.pfm");
    let count = RADIANCES.len();
    let size = format!("{}x64", 64 * count);
    // Exposure and the tone curve must not change what the float file holds.
    let args = ["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", &size, "--camera", "0", "--exposure", "-3"];
    run_ok(&args, &[]);
    let bytes = std::fs::read(&out).unwrap();
    let header = format!("PF\n{} 64\n-1.0\n", 64 * count);
    assert!(bytes.starts_with(header.as_bytes()), "a little-endian colour PFM header");
    let image = kiln_scene::pfm::decode(&bytes).unwrap();
    assert_eq!((image.width, image.height), (64 * count as u32, 64));
    for (i, r) in RADIANCES.iter().enumerate() {
        let x = (i as f32 + 0.5) / count as f32 * (64 * count) as f32;
        // Row 32 of the file, which holds the rows bottom to top.
        let px = image.pixel(x as u32, 31);
        for c in 0..3 {
            let got = px[c];
            assert!((got - r[c]).abs() <= 0.005 * r.iter().copied().fold(0.0, f32::max) + 1e-4, "radiance {r:?}: channel {c} read {got}");
        }
    }
    // A non-final view cannot be written as .pfm: a clear error and no file.
    let bad = dir.join("bad.pfm");
    let o = kiln().args(["render", file.to_str().unwrap(), "-o", bad.to_str().unwrap(), "--view", "albedo"]).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains(".pfm"));
    assert!(!bad.exists());
}

#[test]
fn a_fixed_exposure_scales_linear_light_by_two_to_the_ev() {
    let dir = scratch("exposure-ev");
    let file = emitter_strip(&dir, &RADIANCES[..3]);
    let out = dir.join("strip.png");
    let got = strip_pixels(&file, &out, 3, &["--tonemap", "none", "--exposure", "1"]);
    for (r, p) in RADIANCES[..3].iter().zip(&got) {
        let want = r.map(|v| srgb((v * 2.0).clamp(0.0, 1.0)) * 255.0);
        assert!((p[0] as f32 - want[0]).abs() <= 1.5, "EV 1 doubles light: {r:?} gave {p:?}, want {want:?}");
    }
    // The physical camera: EV100 0 multiplies by 1 / 1.2.
    let got = strip_pixels(&file, &out, 3, &["--tonemap", "none", "--ev100", "0"]);
    let want = srgb(0.7 / 1.2) * 255.0;
    assert!((got[2][0] as f32 - want).abs() <= 1.5, "EV100 0: {:?}, want {want}", got[2]);
}
