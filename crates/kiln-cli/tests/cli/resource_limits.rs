//! Resource limits (README, "Bad input"): a bake that would light more texels than
//! `--max-texels`, or make more pages than kiln allows, and a render larger than the GPU's
//! render target limit are refused up front: exit status 1, one `kiln: error:` line naming the
//! flag that lowers them, quickly, and no output file.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use crate::common::{kiln_capped, Scratch, FAIL_FAST};

/// One triangle (0,0,0) (1,0,0) (0,1,0) on each of `instances` nodes, as a .gltf with its
/// buffer in a data: URI.
fn triangles(instances: usize) -> Value {
    let mut bin: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|x| x.to_le_bytes()).collect();
    bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    use base64::Engine;
    let uri = format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bin));
    let nodes: Vec<Value> = (0..instances).map(|i| json!({"mesh": 0, "translation": [2.0 * i as f32, 0, 0]})).collect();
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": (0..instances).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "buffers": [{"byteLength": 42, "uri": uri}]
    })
}

fn write(dir: &Path, doc: &Value) -> PathBuf {
    let path = dir.join("scene.gltf");
    std::fs::write(&path, serde_json::to_vec(doc).unwrap()).unwrap();
    path
}

fn run(args: &[&str], env: &[(&str, &str)]) -> (Output, Duration) {
    let mut c = kiln_capped(true);
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    let start = Instant::now();
    let out = c.output().expect("cannot run kiln");
    (out, start.elapsed())
}

/// Exit 1 (not a signal), one line, no panic, every one of `words` in it, quick, and nothing
/// in `out_dir`. Returns the line.
fn assert_refused(case: &str, (out, took): (Output, Duration), words: &[&str], out_dir: &Path) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let errors: Vec<&str> = err.lines().filter(|l| !l.starts_with("kiln: bake:") && !l.starts_with("kiln: camera:")).collect();
    assert_eq!(out.status.code(), Some(1), "{case}: expected exit status 1, got {:?}; stderr:\n{err}", out.status);
    assert!(!err.contains("panicked"), "{case}: kiln panicked; stderr:\n{err}");
    assert_eq!(errors.len(), 1, "{case}: expected one error line; stderr:\n{err}");
    let line = errors[0];
    assert!(line.starts_with("kiln: error:"), "{case}: {line}");
    for w in words {
        assert!(line.contains(w), "{case}: the error line does not say {w:?}: {line}");
    }
    assert!(took < FAIL_FAST, "{case}: took {took:?} to refuse; stderr:\n{err}");
    let left: Vec<_> = std::fs::read_dir(out_dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "{case}: files left in the output folder: {left:?}");
    eprintln!("{case} ({took:.2?}): {line}");
    line.to_string()
}

fn bake(input: &Path, output: &Path, extra: &[&str]) -> (Output, Duration) {
    // A sky, so the scene has light to bake and the refusal is the only line besides progress.
    let mut args =
        vec!["bake", input.to_str().unwrap(), "-o", output.to_str().unwrap(), "--samples", "1", "--bounces", "0", "--sky", "0.5,0.5,0.5"];
    args.extend(extra);
    run(&args, &[])
}

#[test]
fn bake_past_max_texels_is_refused_before_it_starts() {
    let s = Scratch::new("limits", "max_texels");
    let input = write(&s.0, &triangles(1));
    let output = s.out().join("baked.glb");
    // The estimate, before any layout: a density no machine holds.
    let line = assert_refused(
        "--texels-per-unit 1e6",
        bake(&input, &output, &["--texels-per-unit", "1000000", "--max-page", "16384"]),
        &[&input.display().to_string(), "--texels-per-unit", "--max-texels", "1500000 texels"],
        &s.out(),
    );
    assert!(line.contains("GB"), "the limit is not put in memory terms: {line}");
    // A lowered limit.
    assert_refused(
        "--max-texels 100",
        bake(&input, &output, &["--texels-per-unit", "64", "--max-texels", "100"]),
        &["limit of 100 texels (about 0.1 MB; --max-texels)", "--texels-per-unit"],
        &s.out(),
    );
    // Past the estimate (the triangle's area times the density squared, 2048 texels) the
    // layout's exact count is checked too: the texels the edges cut light as well (2209).
    assert_refused(
        "--max-texels 2100",
        bake(&input, &output, &["--texels-per-unit", "64", "--max-texels", "2100", "--no-world-maps"]),
        &["lit texels on 1 page(s)", "limit of 2100 texels", "--texels-per-unit"],
        &s.out(),
    );
    // Under the limit the same bake runs.
    let (out, _) = bake(&input, &output, &["--texels-per-unit", "16", "--max-texels", "100000", "--no-world-maps"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(output.is_file());
}

#[test]
fn bake_with_too_many_pages_is_refused() {
    let s = Scratch::new("limits", "max_pages");
    // 300 instances, each filling a 16x16 page of its own.
    let input = write(&s.0, &triangles(300));
    let output = s.out().join("baked.glb");
    assert_refused(
        "300 pages",
        bake(&input, &output, &["--texels-per-unit", "18", "--max-page", "16", "--no-world-maps"]),
        &["pages", &format!("limit of {}", kiln_bake::MAX_PAGES), "--max-page"],
        &s.out(),
    );
}

#[test]
fn max_texels_must_be_positive() {
    let (out, _) = run(&["bake", "x.gltf", "-o", "y.glb", "--max-texels", "0"], &[]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn render_larger_than_the_gpu_allows_is_refused() {
    let s = Scratch::new("limits", "render_size");
    let input = write(&s.0, &triangles(1));
    let png = s.out().join("out.png");
    // KILN_MAX_TEXTURE_SIZE lowers the GPU's texture limit (kiln-gl's Capabilities::query).
    let args = ["render", input.to_str().unwrap(), "-o", png.to_str().unwrap(), "--size", "128x96"];
    let line = assert_refused(
        "--size 128x96 under a 64 limit",
        run(&args, &[("KILN_MAX_TEXTURE_SIZE", "64")]),
        &["--size 128x96", "64x64", "GL_MAX_TEXTURE_SIZE 64", "lower --size"],
        &s.out(),
    );
    assert!(!line.contains("exposure"), "the refusal blames another step: {line}");
    // At the limit it renders.
    let args = ["render", input.to_str().unwrap(), "-o", png.to_str().unwrap(), "--size", "64x48"];
    let (out, _) = run(&args, &[("KILN_MAX_TEXTURE_SIZE", "64")]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(png.is_file());
}
