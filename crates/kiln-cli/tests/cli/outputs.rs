//! Output names mean what they say: `-o x.gltf` writes a real .gltf (JSON, its buffer in a
//! .bin beside it), and an extension kiln does not write is refused, naming the ones it does,
//! before any work and without leaving a file.

use crate::common::{kiln, run_ok, scratch};
use kiln_testkit::{asset, validate_gltf, validator_counts};
use std::path::Path;

/// `kiln ARGS` must fail with one `error:` line that names every one of `names`, and
/// leave `out` unwritten.
fn refused(args: &[&str], out: &Path, names: &[&str]) {
    let o = kiln().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "kiln {} succeeded", args.join(" "));
    assert!(names.iter().all(|n| err.contains(n)), "kiln {}: the error does not name {names:?}:\n{err}", args.join(" "));
    assert!(!out.exists(), "kiln {} wrote {}", args.join(" "), out.display());
}

#[test]
fn image_and_scene_extensions_kiln_does_not_write_are_refused() {
    let dir = scratch("outputs-refused");
    let file = asset("BoxTextured/glTF-Binary/BoxTextured.glb");
    let file = file.to_str().unwrap();
    for name in ["out.jpg", "out.jpeg", "out", "out.exr"] {
        let out = dir.join(name);
        refused(&["render", file, "-o", out.to_str().unwrap()], &out, &[".png", ".pfm"]);
    }
    for name in ["baked.obj", "baked", "baked.png"] {
        let out = dir.join(name);
        refused(&["bake", file, "-o", out.to_str().unwrap()], &out, &[".glb", ".gltf"]);
    }
    let shot = dir.join("shot.jpg");
    refused(&["view", file, "--screenshot", shot.to_str().unwrap()], &shot, &[".png"]);
}

#[test]
fn bake_to_gltf_writes_json_with_its_buffer_beside_it() {
    let dir = scratch("outputs-gltf");
    let input = asset("BlenderScenes/Porch.glb");
    let (glb, gltf) = (dir.join("baked.glb"), dir.join("baked.gltf"));
    let cheap = ["--quality", "draft", "--texels-per-unit", "6", "-q"];
    for out in [&glb, &gltf] {
        run_ok(&[&["bake", input.to_str().unwrap(), "-o", out.to_str().unwrap()][..], &cheap[..]].concat(), &[]);
    }
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&gltf).unwrap()).expect("baked.gltf is JSON");
    assert_eq!(json["buffers"][0]["uri"], "baked.bin", "the buffer names the .bin beside it");
    let bin = std::fs::metadata(dir.join("baked.bin")).unwrap().len();
    assert_eq!(json["buffers"][0]["byteLength"].as_u64(), Some(bin), "the .bin holds the buffer's bytes exactly");
    assert!(json["extensions"]["KILN_lightmaps"].is_object(), "the lightmaps are described");
    // The same bake in either form: the pictures drawn from them are the same bytes.
    let picture = |scene: &Path, png: &str| {
        let png = dir.join(png);
        run_ok(&["render", scene.to_str().unwrap(), "-o", png.to_str().unwrap(), "--size", "96x72", "--exposure", "-10", "-q"], &[]);
        std::fs::read(png).unwrap()
    };
    assert!(picture(&glb, "from-glb.png") == picture(&gltf, "from-gltf.png"), "the .gltf draws otherwise than the .glb");
    if let Some(report) = validate_gltf(&[gltf.as_path()]) {
        assert_eq!(validator_counts(&report, &gltf).0, 0, "baked.gltf has validator errors:\n{report}");
    }
}
