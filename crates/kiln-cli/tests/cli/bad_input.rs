//! Hostile inputs for `kiln render` (and `kiln info`): every broken file must give exit status 1
//! with one `kiln: error: <file>: <cause>` line, never a panic, a signal, a long wait or a huge
//! allocation, and must leave nothing (neither the PNG nor its temporary file) in the output folder.
//!
//! Each test generates its own files from one small valid document (a textured triangle),
//! mutated per case.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

use crate::common::{kiln_capped, KilnRun, Scratch, FAIL_FAST};
// The triangle and the GLB container, as the hostile corpus writes them.
use kiln_testkit::gltf::{png, GltfWith, SkinParts, TRIANGLE_INDICES as INDICES, TRIANGLE_POSITIONS as POSITIONS};
use kiln_testkit::GltfBuilder;

// ---------------------------------------------------------------------------------------------
// The base document

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// One .glb file, the buffer in its BIN chunk.
    Glb,
    /// A .gltf file with its buffer in `scene.bin` beside it.
    Gltf,
}

/// The document before it is written: JSON, the buffer's bytes, extra files beside the scene,
/// and (`extra`) an edit applied to the scene file's final bytes (to truncate or corrupt the
/// container).
type Doc = GltfWith<Box<ByteEdit>>;

/// An edit of a written file's bytes.
type ByteEdit = dyn Fn(&mut Vec<u8>);

/// A named change to the base document.
type DocCase = (&'static str, fn(&mut Doc));

/// The textured triangle of [`GltfBuilder::triangle`], its buffer in `scene.bin` for a .gltf.
fn base(kind: Kind) -> Doc {
    let mut gltf = GltfBuilder::triangle();
    assert_eq!(gltf.bin.len(), 66);
    if kind == Kind::Gltf {
        gltf.json["buffers"][0]["uri"] = json!("scene.bin");
    }
    Doc { gltf, extra: Box::new(|_| {}) }
}

/// Writes the document into `dir` and returns the scene file's path.
fn write(dir: &Path, kind: Kind, doc: &Doc) -> PathBuf {
    let (path, mut bytes) = match kind {
        Kind::Glb => (dir.join("scene.glb"), doc.glb()),
        Kind::Gltf => {
            std::fs::write(dir.join("scene.bin"), &doc.bin).unwrap();
            (dir.join("scene.gltf"), serde_json::to_vec_pretty(&doc.json).unwrap())
        }
    };
    (doc.extra)(&mut bytes);
    std::fs::write(&path, bytes).unwrap();
    for (name, data) in &doc.files {
        std::fs::write(dir.join(name), data).unwrap();
    }
    path
}

// Mutation helpers.

fn put(bin: &mut [u8], at: usize, bytes: &[u8]) {
    bin[at..at + bytes.len()].copy_from_slice(bytes);
}

/// A real 2x2 PNG, to show that the texture path works when the image is good.
fn tiny_png() -> Vec<u8> {
    png(2, 2, &[255u8; 16])
}

// ---------------------------------------------------------------------------------------------
// Running kiln and checking what it did

fn run(args: &[&std::ffi::OsStr], cap_memory: bool) -> (Output, Duration) {
    let start = Instant::now();
    let out = kiln_capped(cap_memory).args(args).output().expect("cannot run kiln");
    (out, start.elapsed())
}

fn render(input: &Path, output: &Path, cap_memory: bool) -> (Output, Duration) {
    render_with(input, output, &[], cap_memory)
}

/// `render` with extra arguments after the usual ones (`--time 0.5`, ...).
fn render_with(input: &Path, output: &Path, extra: &[&str], cap_memory: bool) -> (Output, Duration) {
    KilnRun::render(input, output).size(32, 24).args(extra).timed(cap_memory)
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect()
}

/// Checks a refused run: exit 1 (not a signal), one error line first that names `names` and
/// holds `keyword`, no panic, quick, nothing left in `out_dir`. Returns the error line.
fn assert_refused(case: &str, out: &Output, took: Duration, names: &Path, keyword: &str, out_dir: &Path) -> String {
    let err = stderr(out);
    let first = err.lines().next().unwrap_or("");
    assert_eq!(out.status.code(), Some(1), "{case}: expected exit status 1, got {:?}; stderr:\n{err}", out.status);
    assert!(!err.contains("panicked"), "{case}: kiln panicked; stderr:\n{err}");
    assert!(first.starts_with("kiln: error:"), "{case}: stderr does not start with `kiln: error:`:\n{err}");
    assert!(first.contains(&names.display().to_string()), "{case}: the error line does not name {}:\n{err}", names.display());
    assert!(first.contains(keyword), "{case}: the error line does not mention {keyword:?}:\n{err}");
    assert!(took < FAIL_FAST, "{case}: took {took:?} to refuse the file; stderr:\n{err}");
    let left = leftovers(out_dir);
    assert!(left.is_empty(), "{case}: files left in the output folder: {left:?}; stderr:\n{err}");
    eprintln!("{case} ({took:.2?}): {first}"); // shown with --nocapture
    first.to_string()
}

/// Writes the base document mutated by `mutate`, renders it, expects a refusal mentioning `keyword`.
fn expect_refused(test: &str, kind: Kind, mutate: impl FnOnce(&mut Doc), keyword: &str) -> String {
    expect_refused_with(test, kind, mutate, &[], keyword)
}

/// [`expect_refused`] with extra `kiln render` arguments.
fn expect_refused_with(test: &str, kind: Kind, mutate: impl FnOnce(&mut Doc), extra: &[&str], keyword: &str) -> String {
    let s = Scratch::new("bad-input", test);
    let mut doc = base(kind);
    mutate(&mut doc);
    let input = write(&s.0, kind, &doc);
    let (out, took) = render_with(&input, &s.out().join("out.png"), extra, true);
    assert_refused(test, &out, took, &input, keyword, &s.out())
}

/// Writes the base document mutated by `mutate` and expects it to render; returns stderr.
fn expect_renders(test: &str, kind: Kind, mutate: impl FnOnce(&mut Doc)) -> String {
    expect_renders_with(test, kind, mutate, &[]).0
}

/// [`expect_renders`] with extra `kiln render` arguments; returns stderr and the PNG's bytes.
fn expect_renders_with(test: &str, kind: Kind, mutate: impl FnOnce(&mut Doc), extra: &[&str]) -> (String, Vec<u8>) {
    let s = Scratch::new("bad-input", test);
    let mut doc = base(kind);
    mutate(&mut doc);
    let input = write(&s.0, kind, &doc);
    let png = s.out().join("out.png");
    let (out, _) = render_with(&input, &png, extra, false);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(0), "{test}: the valid file did not render; stderr:\n{err}");
    let bytes = std::fs::read(&png).unwrap_or_default();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{test}: no PNG written; stderr:\n{err}");
    assert_eq!(leftovers(&s.out()), ["out.png"], "{test}: stray files in the output folder");
    (err, bytes)
}

// ---------------------------------------------------------------------------------------------
// The valid base, and files that are fine

#[test]
fn valid_base_renders_as_glb_and_gltf() {
    for kind in [Kind::Glb, Kind::Gltf] {
        let err = expect_renders("valid_base", kind, |_| {});
        assert!(!err.contains("warning"), "the base document should not warn:\n{err}");
    }
    expect_renders("valid_textured", Kind::Gltf, |d| {
        d.textured(json!({"uri": "tex.png"}));
        d.files.push(("tex.png".into(), tiny_png()));
    });
}

#[test]
fn unknown_optional_extension_is_ignored_with_a_warning() {
    let err = expect_renders("optional_extension", Kind::Glb, |d| d.json["extensionsUsed"] = json!(["EXT_kiln_made_up"]));
    let warning = err.lines().find(|l| l.contains("ignoring")).unwrap_or_else(|| panic!("no warning; stderr:\n{err}"));
    assert!(warning.starts_with("kiln: warning:") && warning.contains("EXT_kiln_made_up"), "{warning}");
}

// ---------------------------------------------------------------------------------------------
// The container

#[test]
fn truncated_glb() {
    let s = Scratch::new("bad-input", "truncated_glb");
    let doc = base(Kind::Glb);
    let full = doc.glb();
    let json_len = u32::from_le_bytes(full[12..16].try_into().unwrap()) as usize;
    let bin_start = 20 + json_len;
    let cuts = [
        (0, "empty"),
        (2, "GLB"),                  // inside the magic
        (7, "GLB"),                  // inside the header
        (12, "GLB"),                 // header only
        (17, "GLB"),                 // inside the JSON chunk's header
        (20 + json_len / 2, "GLB"),  // inside the JSON
        (bin_start, "GLB"),          // JSON only, the buffer is missing
        (bin_start + 4, "GLB"),      // inside the BIN chunk's header
        (bin_start + 8 + 30, "GLB"), // inside the BIN data
        (full.len() - 1, "GLB"),     // one byte short
    ];
    for (cut, keyword) in cuts {
        let input = s.0.join(format!("cut{cut}.glb"));
        std::fs::write(&input, &full[..cut]).unwrap();
        let (out, took) = render(&input, &s.out().join("out.png"), true);
        assert_refused(&format!("GLB cut at {cut} of {} bytes", full.len()), &out, took, &input, keyword, &s.out());
    }
}

/// One #[test] per row: name, kind of file, mutation, a word the error line must hold.
macro_rules! refused {
    ($($name:ident: $kind:expr, $mutate:expr, $keyword:expr;)*) => {$(
        #[test]
        fn $name() {
            expect_refused(stringify!($name), $kind, $mutate, $keyword);
        }
    )*};
}

fn edit(f: impl Fn(&mut Vec<u8>) + 'static) -> impl FnOnce(&mut Doc) {
    move |d: &mut Doc| d.extra = Box::new(f)
}

refused! {
    glb_bad_magic: Kind::Glb, edit(|b| b[3] = b'X'), "GLB";
    glb_version_1: Kind::Glb, edit(|b| b[4] = 1), "version";
    glb_length_too_long: Kind::Glb, edit(|b| { let n = b.len() as u32 + 100; b[8..12].copy_from_slice(&n.to_le_bytes()) }), "GLB";
    glb_length_too_short: Kind::Glb, edit(|b| { let n = b.len() as u32 - 8; b[8..12].copy_from_slice(&n.to_le_bytes()) }), "GLB";
    glb_length_below_header: Kind::Glb, edit(|b| b[8..12].copy_from_slice(&4u32.to_le_bytes())), "GLB";
    glb_json_chunk_too_long: Kind::Glb, edit(|b| b[12..16].copy_from_slice(&100_000u32.to_le_bytes())), "GLB";
    glb_bad_chunk_type: Kind::Glb, edit(|b| b[16] = b'X'), "GLB";
    glb_without_bin_chunk: Kind::Glb, |d| d.bin.clear(), "binary chunk";

    // The JSON
    invalid_json: Kind::Gltf, edit(|b| b.truncate(b.len() / 2)), "JSON";
    json_not_gltf: Kind::Gltf, |d| d.json = json!({"hello": "world"}), "asset";
    json_array: Kind::Gltf, |d| d.json = json!([1, 2, 3]), "JSON";
    out_of_range_position_accessor: Kind::Glb, |d| d.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(7), "POSITION";
    out_of_range_indices_accessor: Kind::Glb, |d| d.json["meshes"][0]["primitives"][0]["indices"] = json!(7), "indices";
    out_of_range_buffer_view: Kind::Glb, |d| d.json["accessors"][0]["bufferView"] = json!(9), "bufferView";
    out_of_range_child: Kind::Glb, |d| d.json["nodes"][0]["children"] = json!([5]), "children";

    // Ranges
    accessor_past_its_view: Kind::Glb, |d| d.json["accessors"][0]["byteOffset"] = json!(4), "buffer view holds";
    accessor_count_past_its_view: Kind::Glb, |d| d.json["accessors"][1]["count"] = json!(4), "buffer view holds";
    view_past_its_buffer: Kind::Glb, |d| d.json["bufferViews"][2]["byteLength"] = json!(1000), "past the end of buffer";
    view_into_glb_padding: Kind::Glb, |d| d.json["bufferViews"][2]["byteLength"] = json!(8), "past the end of buffer";
    view_offset_overflow: Kind::Glb, |d| d.json["bufferViews"][0]["byteOffset"] = json!(u64::MAX - 8), "bufferView";
    buffer_longer_than_bin_chunk: Kind::Glb, |d| d.json["buffers"][0]["byteLength"] = json!(1000), "declares 1000 bytes";
    buffer_longer_than_bin_file: Kind::Gltf, |d| d.json["buffers"][0]["byteLength"] = json!(1000), "declares 1000 bytes";
    stride_smaller_than_element: Kind::Glb, |d| d.json["bufferViews"][0]["byteStride"] = json!(8), "byteStride";
    stride_below_minimum: Kind::Glb, |d| d.json["bufferViews"][0]["byteStride"] = json!(2), "byteStride";

    // Values
    index_past_vertex_count: Kind::Glb, |d| put(&mut d.bin, INDICES + 4, &3u16.to_le_bytes()), "index 3 is past the vertex count 3";
    nan_position: Kind::Glb, |d| put(&mut d.bin, POSITIONS + 4, &f32::NAN.to_le_bytes()), "NaN";
    infinite_position: Kind::Glb, |d| put(&mut d.bin, POSITIONS + 8, &f32::NEG_INFINITY.to_le_bytes()), "infinite";
    float_indices: Kind::Glb, |d| d.json["accessors"][2]["componentType"] = json!(5126), "indices";

    // Counts in the billions: refused before allocating anything
    count_in_the_billions: Kind::Glb, |d| d.json["accessors"][0]["count"] = json!(3_000_000_000u64), "3000000000";
    index_count_in_the_billions: Kind::Glb, |d| d.json["accessors"][2]["count"] = json!(3_000_000_000u64), "3000000000";
    viewless_count_in_the_billions: Kind::Glb, |d| {
        // glTF allows a view-less accessor (all zeros) only with sparse values.
        d.json["accessors"][0].as_object_mut().unwrap().remove("bufferView");
        d.json["accessors"][0]["count"] = json!(3_000_000_000u64);
        d.json["accessors"][0]["sparse"] = json!({"count": 1,
            "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}});
    }, "3000000000";
    viewless_without_sparse: Kind::Glb, |d| {
        d.json["accessors"][0].as_object_mut().unwrap().remove("bufferView");
        d.json["accessors"][0]["count"] = json!(3_000_000_000u64);
    }, "bufferView";
    viewless_sparse_count_in_the_billions: Kind::Glb, |d| {
        d.json["accessors"][1].as_object_mut().unwrap().remove("bufferView");
        d.json["accessors"][1]["sparse"] = json!({"count": 3_000_000_000u64,
            "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 1}});
    }, "sparse";

    // External files
    missing_bin_file: Kind::Gltf, |d| d.json["buffers"][0]["uri"] = json!("missing.bin"), "missing.bin";
    buffer_uri_is_a_folder: Kind::Gltf, |d| d.json["buffers"][0]["uri"] = json!("out"), "cannot read";
    // Absolute: refused by the file-access rule before anything is opened (a device behind an
    // allowed path is tested below).
    buffer_uri_is_a_device: Kind::Gltf, |d| d.json["buffers"][0]["uri"] = json!("/dev/zero"), "absolute path";
    image_uri_is_a_device: Kind::Gltf, |d| d.textured(json!({"uri": "/dev/zero"})), "absolute path";
    bad_data_uri: Kind::Gltf, |d| d.json["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@"), "base64";
    missing_image_file: Kind::Gltf, |d| d.textured(json!({"uri": "missing.png"})), "missing.png";
    corrupt_image_file: Kind::Gltf, |d| {
        d.textured(json!({"uri": "tex.png"}));
        d.files.push(("tex.png".into(), b"this is not a PNG, nor a JPEG".to_vec()));
    }, "not a PNG, JPEG or WebP";
    truncated_png_file: Kind::Gltf, |d| {
        d.textured(json!({"uri": "tex.png"}));
        let png = tiny_png();
        d.files.push(("tex.png".into(), png[..png.len() / 2].to_vec()));
    }, "cannot decode";
    corrupt_image_in_glb: Kind::Glb, |d| {
        let view = d.view(&[0x89, b'P', b'N', b'G', 1, 2, 3, 4, 5, 6, 7, 8]);
        d.textured(json!({"bufferView": view, "mimeType": "image/png"}));
    }, "image 0";

    // Extensions and hierarchy
    unsupported_required_extension: Kind::Glb, |d| {
        d.json["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
        d.json["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    }, "KHR_draco_mesh_compression";
    cyclic_nodes: Kind::Glb, |d| {
        d.json["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
    }, "cycle";
    self_parent_node: Kind::Glb, |d| d.json["nodes"][0]["children"] = json!([0]), "cycle";
    node_with_two_parents: Kind::Glb, |d| {
        d.json["nodes"] = json!([{"mesh": 0}, {"children": [0]}, {"children": [0]}]);
        d.json["scenes"][0]["nodes"] = json!([1, 2]);
    }, "child of both";
}

// ---------------------------------------------------------------------------------------------
// Skins and animation clips

#[test]
fn valid_skinned_base_renders_and_animates() {
    let mut images = Vec::new();
    for (kind, time) in [(Kind::Glb, "0.5"), (Kind::Gltf, "0.5"), (Kind::Glb, "0"), (Kind::Glb, "1")] {
        let (err, png) = expect_renders_with(
            "valid_skinned",
            kind,
            |d| {
                d.skinned();
            },
            &["--time", time],
        );
        assert!(!err.contains("warning"), "the skinned base document should not warn:\n{err}");
        images.push(png);
    }
    // The clip really plays: a quarter turn shows another image than the rest pose.
    assert_ne!(images[2], images[3], "--time 0 and --time 1 render the same");
}

/// An edit of the skinned document, given where its parts lie in the buffer.
type SkinMutation = fn(&mut Doc, SkinParts);

/// Like `refused!`, for the skinned base document and with extra `kiln render` arguments.
macro_rules! skin_refused {
    ($($name:ident: $mutate:expr, $args:expr, $keyword:expr;)*) => {$(
        #[test]
        fn $name() {
            let mutate: SkinMutation = $mutate;
            expect_refused_with(stringify!($name), Kind::Glb, |d| { let p = d.skinned(); mutate(d, p) }, &$args, $keyword);
        }
    )*};
}

skin_refused! {
    joint_index_past_joint_count: |d, p| d.bin[p.joints + 8] = 5, ["--time", "0.5"], "names joint 5, past the 2 joints";
    fewer_inverse_bind_matrices_than_joints: |d, _| d.json["accessors"][5]["count"] = json!(1), ["--time", "0.5"], "only 1 inverse bind matrices";
    skin_without_joints: |d, _| d.json["skins"][0]["joints"] = json!([]), [], "joints";
    keyframe_times_decrease: |d, p| put(&mut d.bin, p.times, &2f32.to_le_bytes()), ["--time", "0.5"], "keyframe times must be strictly increasing";
    nan_keyframe_time: |d, p| put(&mut d.bin, p.times + 4, &f32::NAN.to_le_bytes()), ["--time", "0.5"], "NaN";
    nan_rotation_value: |d, p| put(&mut d.bin, p.rotations + 20, &f32::NAN.to_le_bytes()), ["--time", "0.5"], "NaN";
    too_few_output_values: |d, _| d.json["accessors"][7]["count"] = json!(1), ["--time", "0.5"], "2 keyframes need 2 values";
    unknown_animation_name: |_, _| {}, ["--animation", "Walk"], "(it has: Bend)";
    unknown_animation_index: |_, _| {}, ["--animation", "3"], "there is no animation 3";
}

#[test]
fn time_on_a_file_without_animations() {
    expect_refused_with("time_without_animations", Kind::Glb, |_| {}, &["--time", "0.5"], "no animations");
}

/// Weights that need repair render, with one warning line naming the file and the repair.
#[test]
fn repaired_weights_render_with_a_warning() {
    let cases: [(&str, SkinMutation, &str); 2] = [
        ("weights_not_summing_to_1", |d, p| put(&mut d.bin, p.weights + 20, &0.25f32.to_le_bytes()), "renormalised"),
        ("all_zero_weights", |d, p| put(&mut d.bin, p.weights, &0f32.to_le_bytes()), "no skin weight"),
    ];
    for (case, mutate, keyword) in cases {
        let (err, _) = expect_renders_with(
            case,
            Kind::Glb,
            |d| {
                let p = d.skinned();
                mutate(d, p)
            },
            &["--time", "0.5"],
        );
        let warning = err.lines().find(|l| l.contains(keyword)).unwrap_or_else(|| panic!("{case}: no {keyword:?} warning; stderr:\n{err}"));
        assert!(warning.starts_with("kiln: warning:") && warning.contains("scene.glb"), "{case}: {warning}");
    }
}

// ---------------------------------------------------------------------------------------------
// Paths

#[test]
fn nonexistent_input_file() {
    let s = Scratch::new("bad-input", "nonexistent_input");
    let input = s.0.join("no-such-scene.glb");
    let (out, took) = render(&input, &s.out().join("out.png"), true);
    assert_refused("nonexistent input", &out, took, &input, "cannot read", &s.out());
}

#[test]
fn output_folder_that_does_not_exist() {
    let s = Scratch::new("bad-input", "missing_output_folder");
    let input = write(&s.0, Kind::Glb, &base(Kind::Glb));
    let folder = s.0.join("no-such-folder");
    let (out, took) = render(&input, &folder.join("out.png"), false);
    assert_refused("missing output folder", &out, took, &folder, "does not exist", &s.out());
    assert!(!folder.exists(), "kiln created the output folder");
}

#[test]
fn info_gives_the_same_error_line() {
    let s = Scratch::new("bad-input", "info");
    let cases: [DocCase; 3] = [
        ("info_accessor_past_view", |d| d.json["accessors"][0]["count"] = json!(3_000_000_000u64)),
        ("info_truncated", |d| d.extra = Box::new(|b| b.truncate(b.len() - 10))),
        ("info_cycle", |d| d.json["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}])),
    ];
    for (case, mutate) in cases {
        let mut doc = base(Kind::Glb);
        mutate(&mut doc);
        let dir = s.0.join(case);
        std::fs::create_dir_all(&dir).unwrap();
        let input = write(&dir, Kind::Glb, &doc);
        let (out, took) = render(&input, &s.out().join("out.png"), true);
        let line = assert_refused(case, &out, took, &input, "", &s.out());
        let (info, took) = run(&["info".as_ref(), input.as_os_str()], true);
        let info_line = assert_refused(&format!("{case} (info)"), &info, took, &input, "", &s.out());
        assert_eq!(info_line, line, "{case}: `kiln info` and `kiln render` disagree");
        assert!(info.stdout.is_empty(), "{case}: `kiln info` printed a partial report");
    }
}

// ---------------------------------------------------------------------------------------------
// What the spec forbids, and what the gltf crate would panic on

/// A camera and nothing else added to the base document.
fn with_camera(camera: Value) -> impl FnOnce(&mut Doc) {
    move |d: &mut Doc| d.json["cameras"] = json!([camera])
}

/// One `KHR_lights_punctual` light added to the base document (not placed: every light is checked).
fn with_light(light: Value) -> impl FnOnce(&mut Doc) {
    move |d: &mut Doc| {
        d.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        d.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [light]}});
    }
}

fn spot(inner: f32, outer: f32) -> Value {
    json!({"type": "spot", "spot": {"innerConeAngle": inner, "outerConeAngle": outer}})
}

fn ortho(xmag: f32, ymag: f32, znear: f32, zfar: f32) -> Value {
    json!({"type": "orthographic", "orthographic": {"xmag": xmag, "ymag": ymag, "znear": znear, "zfar": zfar}})
}

fn perspective(yfov: f32, znear: f32) -> Value {
    json!({"type": "perspective", "perspective": {"yfov": yfov, "znear": znear}})
}

refused! {
    asset_version_1: Kind::Glb, |d| d.json["asset"]["version"] = json!("1.0"), "asset.version \"1.0\": a glTF 1.0 file; kiln reads glTF 2.0 only: convert it first";
    asset_version_3: Kind::Gltf, |d| d.json["asset"]["version"] = json!("3.0"), "asset.version \"3.0\"";
    asset_version_not_a_version: Kind::Glb, |d| d.json["asset"]["version"] = json!("two"), "asset.version";
    asset_min_version_above_2_0: Kind::Glb, |d| d.json["asset"]["minVersion"] = json!("2.1"), "asset.minVersion \"2.1\"";
    mesh_without_primitives: Kind::Glb, |d| d.json["meshes"][0]["primitives"] = json!([]), "meshes[0].primitives";

    image_without_uri_or_buffer_view: Kind::Gltf, |d| d.textured(json!({"name": "nothing"})), "images[0]: it has neither a uri nor a bufferView";
    image_with_uri_and_buffer_view: Kind::Glb, |d| d.textured(json!({"uri": "tex.png", "bufferView": 0, "mimeType": "image/png"})), "both";
    image_view_without_mime_type: Kind::Glb, |d| {
        let view = d.view(&tiny_png());
        d.textured(json!({"bufferView": view}));
    }, "images[0].mimeType";

    // Enormous but finite coordinates: framing the scene would overflow to infinity.
    huge_positions: Kind::Glb, |d| {
        put(&mut d.bin, POSITIONS + 12, &1e30f32.to_le_bytes());
        put(&mut d.bin, POSITIONS + 28, &(-1e30f32).to_le_bytes());
    }, "POSITION holds the coordinate 1e30";
    huge_node_scale: Kind::Glb, |d| d.json["nodes"][0]["scale"] = json!([1e20, 1e20, 1e20]), "world-space bounds";
    overflowing_world_transform: Kind::Glb, |d| {
        // Each scale is a finite f32; their product is not.
        d.json["nodes"] = json!([{"children": [1], "scale": [1e30, 1e30, 1e30]}, {"mesh": 0, "scale": [1e30, 1e30, 1e30]}]);
    }, "nodes[1]: its world transform is not finite";

    // Cameras
    orthographic_xmag_zero: Kind::Glb, with_camera(ortho(0.0, 1.0, 0.0, 10.0)), "cameras[0].orthographic.xmag: must not be zero";
    orthographic_ymag_zero: Kind::Glb, with_camera(ortho(1.0, 0.0, 0.0, 10.0)), "cameras[0].orthographic.ymag: must not be zero";
    orthographic_zfar_below_znear: Kind::Glb, with_camera(ortho(1.0, 1.0, 5.0, 1.0)), "cameras[0].orthographic.zfar";
    orthographic_zfar_equals_znear: Kind::Glb, with_camera(ortho(1.0, 1.0, 1.0, 1.0)), "cameras[0].orthographic.zfar";
    orthographic_negative_znear: Kind::Glb, with_camera(ortho(1.0, 1.0, -1.0, 10.0)), "cameras[0].orthographic.znear";
    orthographic_without_its_object: Kind::Glb, with_camera(json!({"type": "orthographic"})), "cameras[0].orthographic: missing";
    perspective_without_its_object: Kind::Glb, with_camera(json!({"type": "perspective"})), "cameras[0].perspective: missing";
    perspective_yfov_zero: Kind::Glb, with_camera(perspective(0.0, 0.1)), "cameras[0].perspective.yfov";
    perspective_yfov_negative: Kind::Glb, with_camera(perspective(-1.0, 0.1)), "cameras[0].perspective.yfov";
    perspective_yfov_past_pi: Kind::Glb, with_camera(perspective(4.0, 0.1)), "cameras[0].perspective.yfov";
    perspective_znear_zero: Kind::Glb, with_camera(perspective(1.0, 0.0)), "cameras[0].perspective.znear";
    perspective_zfar_below_znear: Kind::Glb, with_camera(json!({"type": "perspective", "perspective": {"yfov": 1.0, "znear": 1.0, "zfar": 0.5}})), "cameras[0].perspective.zfar";
    perspective_aspect_zero: Kind::Glb, with_camera(json!({"type": "perspective", "perspective": {"yfov": 1.0, "znear": 1.0, "aspectRatio": 0}})), "aspectRatio";
    perspective_yfov_overflowing: Kind::Gltf, edit(|b| {
        // 1e39 is valid JSON but no f32: it reads as infinity.
        let text = String::from_utf8(b.clone()).unwrap().replace("\"asset\"", "\"cameras\": [{\"type\": \"perspective\", \"perspective\": {\"yfov\": 1e39, \"znear\": 0.1}}], \"asset\"");
        *b = text.into_bytes();
    }), "cameras[0].perspective.yfov: must be a positive finite number, not inf";

    // Lights
    spot_inner_above_outer: Kind::Glb, with_light(spot(0.6, 0.5)), "lights[0].spot: cone angles 0.6 and 0.5";
    spot_inner_equals_outer: Kind::Glb, with_light(spot(0.5, 0.5)), "lights[0].spot";
    spot_inner_negative: Kind::Glb, with_light(spot(-0.1, 0.5)), "lights[0].spot";
    spot_outer_past_half_pi: Kind::Glb, with_light(spot(0.1, 1.6)), "lights[0].spot";
    light_range_zero: Kind::Glb, with_light(json!({"type": "point", "range": 0})), "lights[0].range: must be a positive finite number, not 0";
    light_range_negative: Kind::Glb, with_light(json!({"type": "point", "range": -2})), "lights[0].range";
}

skin_refused! {
    animation_target_node_missing: |d, _| d.json["animations"][0]["channels"][0]["target"]["node"] = json!(57), [],
        "animations[0].channels[0].target.node: node 57 does not exist (the file has 3 nodes)";
    animation_target_path_unknown: |d, _| d.json["animations"][0]["channels"][0]["target"]["path"] = json!("colour"), [],
        "animations[0].channels[0].target.path";
}

/// Values at the edges of what the spec allows are accepted.
#[test]
fn edge_values_the_spec_allows_render() {
    expect_renders("version_2_1", Kind::Glb, |d| d.json["asset"] = json!({"version": "2.1", "minVersion": "2.0"}));
    expect_renders("spot_edges", Kind::Glb, with_light(spot(0.0, std::f32::consts::FRAC_PI_2)));
    expect_renders("ortho_znear_zero", Kind::Glb, with_camera(ortho(-2.0, 1.0, 0.0, 0.5)));
    expect_renders("far_but_representable", Kind::Glb, |d| d.json["nodes"][0]["translation"] = json!([1e12, 0, 0]));
}

// ---------------------------------------------------------------------------------------------
// Deep hierarchies: refused or accepted in linear time, without recursion

/// A chain of `depth` nodes, each the child of the one before, the triangle on the last;
/// `cycle` makes the last node's child the first.
fn deep_chain(d: &mut Doc, depth: usize, cycle: bool) {
    let mut nodes: Vec<Value> = (0..depth).map(|i| json!({"children": [i + 1]})).collect();
    nodes[depth - 1] = if cycle { json!({"mesh": 0, "children": [0]}) } else { json!({"mesh": 0}) };
    d.json["nodes"] = Value::Array(nodes);
    d.json["scenes"][0]["nodes"] = if cycle { json!([]) } else { json!([0]) };
}

const DEEP: usize = 100_000;
/// A linear import of 100,000 nodes takes well under a second, even unoptimised.
const DEEP_LIMIT: Duration = Duration::from_secs(3);

#[test]
fn hierarchy_100000_deep_renders_quickly() {
    let s = Scratch::new("bad-input", "deep_hierarchy");
    let mut doc = base(Kind::Glb);
    deep_chain(&mut doc, DEEP, false);
    let input = write(&s.0, Kind::Glb, &doc);
    let (out, took) = run(&["info".as_ref(), input.as_os_str()], false);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(0), "info on a deep hierarchy failed:\n{err}");
    // The mesh sits on the deepest node: one instance means the whole chain was walked.
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(report.contains("1 instances"), "the deepest node's mesh is not placed:\n{report}");
    eprintln!("kiln info, {DEEP} nodes deep: {took:.2?}");
    assert!(took < DEEP_LIMIT, "kiln info took {took:?} on a {DEEP}-deep hierarchy");
    let png = s.out().join("out.png");
    let (out, took) = render(&input, &png, false);
    assert_eq!(out.status.code(), Some(0), "render of a deep hierarchy failed:\n{}", stderr(&out));
    eprintln!("kiln render, {DEEP} nodes deep: {took:.2?}");
    assert!(took < DEEP_LIMIT, "kiln render took {took:?} on a {DEEP}-deep hierarchy");
}

#[test]
fn cycle_100000_long_is_refused_quickly() {
    let s = Scratch::new("bad-input", "deep_cycle");
    let mut doc = base(Kind::Glb);
    deep_chain(&mut doc, DEEP, true);
    let input = write(&s.0, Kind::Glb, &doc);
    let (out, took) = render(&input, &s.out().join("out.png"), true);
    let line = assert_refused("deep cycle", &out, took, &input, "cycle", &s.out());
    assert!(took < DEEP_LIMIT, "took {took:?} to refuse a {DEEP}-long cycle: {line}");
}

// ---------------------------------------------------------------------------------------------
// The file-access rule: external URIs stay inside the glTF file's folder

/// `<scratch>/asset/scene.gltf` whose buffer (or, with `image`, base colour image) URI is
/// `uri`; `<scratch>/outside.bin` and `<scratch>/outside.png` hold the base buffer and a PNG,
/// as do `<scratch>/allowed/*` and `<scratch>/asset/{scene.bin,tex.png}`. Returns the scene.
fn escape_layout(s: &Scratch, uri: &str, image: bool) -> PathBuf {
    let asset = s.0.join("asset");
    std::fs::create_dir_all(asset.join("sub")).unwrap();
    std::fs::create_dir_all(s.0.join("allowed")).unwrap();
    let mut doc = base(Kind::Gltf);
    for dir in [&s.0, &s.0.join("allowed")] {
        std::fs::write(dir.join("outside.bin"), &doc.bin).unwrap();
        std::fs::write(dir.join("outside.png"), tiny_png()).unwrap();
    }
    doc.files.push(("tex.png".into(), tiny_png()));
    if image {
        doc.textured(json!({"uri": uri}));
    } else {
        doc.json["buffers"][0]["uri"] = json!(uri);
    }
    write(&asset, Kind::Gltf, &doc)
}

/// Renders (and runs `kiln info` on) the layout with `uri`; expects a refusal naming the URI
/// and `keyword`. Returns the error line.
fn expect_escape_refused(test: &str, uri: &str, image: bool, keyword: &str) -> String {
    let s = Scratch::new("bad-input", test);
    let input = escape_layout(&s, uri, image);
    let (out, took) = render(&input, &s.out().join("out.png"), true);
    let line = assert_refused(test, &out, took, &input, keyword, &s.out());
    let field = if image { "images[0].uri" } else { "buffers[0].uri" };
    assert!(line.contains(&format!("{field} {uri:?}")), "{test}: the error does not name {field} {uri:?}: {line}");
    let (info, took) = run(&["info".as_ref(), input.as_os_str()], true);
    assert_refused(&format!("{test} (info)"), &info, took, &input, keyword, &s.out());
    line
}

const OUTSIDE: &str = "resolves outside the asset's folder";

#[test]
fn buffer_uri_escapes_are_refused() {
    expect_escape_refused("escape_dotdot", "../outside.bin", false, OUTSIDE);
    expect_escape_refused("escape_percent", "%2e%2e/outside.bin", false, OUTSIDE);
    expect_escape_refused("escape_percent_slash", "%2E%2E%2Foutside.bin", false, OUTSIDE);
    expect_escape_refused("escape_through_sub", "sub/../../outside.bin", false, OUTSIDE);
    expect_escape_refused("escape_missing_target", "../no-such-file.bin", false, OUTSIDE);
    expect_escape_refused("escape_deep", "../../../../../../../../../../etc/passwd", false, OUTSIDE);
    expect_escape_refused("escape_etc_passwd", "/etc/passwd", false, "is an absolute path");
    expect_escape_refused("escape_file_uri", "file:///etc/passwd", false, "is an absolute path");
    expect_escape_refused("escape_windows_drive", "C:/Windows/win.ini", false, "is an absolute path");
    expect_escape_refused("escape_unc", "\\\\server\\share\\scene.bin", false, "is an absolute path");
    expect_escape_refused("escape_http", "http://example.com/scene.bin", false, "not http: URIs");
    let line = expect_escape_refused("escape_message", "../outside.bin", false, "pass --allow-path DIR");
    assert!(line.contains("kiln reads only files inside it"), "{line}");
}

#[test]
fn image_uri_escapes_are_refused() {
    expect_escape_refused("image_escape_dotdot", "../outside.png", true, OUTSIDE);
    expect_escape_refused("image_escape_percent", "%2e%2e/outside.png", true, OUTSIDE);
    expect_escape_refused("image_escape_through_sub", "sub/../../outside.png", true, OUTSIDE);
    expect_escape_refused("image_escape_absolute", "/etc/hostname", true, "is an absolute path");
}

#[test]
fn absolute_uri_to_a_real_file_is_refused() {
    // Even a real file, and even one inside the asset's own folder: a file naming absolute
    // paths is not portable, and the rule is simplest as "relative, and inside".
    let s = Scratch::new("bad-input", "escape_absolute_real");
    let outside = s.0.join("outside.bin");
    let input = escape_layout(&s, outside.to_str().unwrap(), false);
    let (out, took) = render(&input, &s.out().join("out.png"), true);
    assert_refused("absolute path to a real file", &out, took, &input, "is an absolute path", &s.out());
}

#[cfg(unix)]
#[test]
fn symlink_out_of_the_folder_is_refused() {
    for (test, image, target) in [("symlink_buffer", false, "outside.bin"), ("symlink_image", true, "outside.png")] {
        let s = Scratch::new("bad-input", test);
        let input = escape_layout(&s, "link", image);
        std::os::unix::fs::symlink(s.0.join(target), s.0.join("asset/link")).unwrap();
        let (out, took) = render(&input, &s.out().join("out.png"), true);
        assert_refused(test, &out, took, &input, OUTSIDE, &s.out());
        // A symlinked folder is followed too.
        let input = escape_layout(&s, &format!("up/{target}"), image);
        std::os::unix::fs::symlink(&s.0, s.0.join("asset/up")).unwrap();
        let (out, took) = render(&input, &s.out().join("out.png"), true);
        assert_refused(&format!("{test} (folder)"), &out, took, &input, OUTSIDE, &s.out());
    }
}

#[test]
fn bake_refuses_an_escape_and_writes_nothing() {
    let s = Scratch::new("bad-input", "bake_escape");
    let input = escape_layout(&s, "../outside.png", true);
    let output = s.out().join("baked.glb");
    let (out, took) = KilnRun::bake(&input, &output).timed(true);
    assert_refused("bake with an escaping image", &out, took, &input, OUTSIDE, &s.out());
}

/// The baker's writer reads the buffers and images again (to embed them): it must follow the
/// same rule, refusing without --allow-path and reading with it.
#[test]
fn bake_follows_allow_path() {
    let s = Scratch::new("bad-input", "bake_allow_path");
    let input = escape_layout(&s, "../allowed/outside.png", true);
    let output = s.out().join("baked.glb");
    let allowed = s.0.join("allowed");
    let quick = ["--texels-per-unit", "8", "--samples", "4", "--bounces", "0", "--area-samples", "1", "--no-world-maps"];
    let (out, took) = KilnRun::bake(&input, &output).args(quick).timed(true);
    assert_refused("bake without --allow-path", &out, took, &input, OUTSIDE, &s.out());
    let (out, _) =
        KilnRun::bake(&input, &output).args(quick).args([std::ffi::OsStr::new("--allow-path"), allowed.as_os_str()]).timed(false);
    assert_eq!(out.status.code(), Some(0), "bake with --allow-path failed: {}", stderr(&out));
    let baked = std::fs::read(&output).unwrap();
    let png = tiny_png();
    assert!(baked.windows(png.len()).any(|w| w == png), "the baked file does not embed the allowed image");
}

#[test]
fn allow_path_makes_an_outside_file_readable() {
    let s = Scratch::new("bad-input", "allow_path");
    let allowed = s.0.join("allowed");
    for (uri, image) in [("../allowed/outside.bin", false), ("../allowed/outside.png", true)] {
        let input = escape_layout(&s, uri, image);
        let png = s.out().join("out.png");
        let (out, took) = render(&input, &png, true);
        assert_refused(&format!("{uri} without --allow-path"), &out, took, &input, OUTSIDE, &s.out());
        let extra = ["--allow-path", allowed.to_str().unwrap()];
        let (out, _) = render_with(&input, &png, &extra, false);
        assert_eq!(out.status.code(), Some(0), "{uri} with --allow-path: {}", stderr(&out));
        assert!(png.is_file(), "{uri} with --allow-path: no PNG");
        std::fs::remove_file(&png).unwrap();
        let args: Vec<&std::ffi::OsStr> = vec!["info".as_ref(), input.as_os_str(), extra[0].as_ref(), extra[1].as_ref()];
        let (out, _) = run(&args, false);
        assert_eq!(out.status.code(), Some(0), "info {uri} with --allow-path: {}", stderr(&out));
        // The allow-list admits that folder only, not its parent.
        let (out, took) = render_with(&input, &png, &["--allow-path", s.out().to_str().unwrap()], true);
        assert_refused(&format!("{uri} with another --allow-path"), &out, took, &input, OUTSIDE, &s.out());
    }
    // An absolute path inside an allowed folder is admitted too.
    let input = escape_layout(&s, allowed.join("outside.bin").to_str().unwrap(), false);
    let png = s.out().join("out.png");
    let (out, _) = render_with(&input, &png, &["--allow-path", allowed.to_str().unwrap()], false);
    assert_eq!(out.status.code(), Some(0), "absolute path with --allow-path: {}", stderr(&out));
    // Data URIs and files inside the folder need nothing.
    let input = escape_layout(&s, "./sub/../scene.bin", false);
    std::fs::remove_file(&png).unwrap();
    let (out, _) = render(&input, &png, false);
    assert_eq!(out.status.code(), Some(0), "a climb that stays inside: {}", stderr(&out));
}

#[test]
fn allow_path_must_name_a_folder() {
    let s = Scratch::new("bad-input", "allow_path_missing");
    let input = write(&s.0, Kind::Glb, &base(Kind::Glb));
    let (out, _) = render_with(&input, &s.out().join("out.png"), &["--allow-path", "/no/such/folder"], false);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "a missing --allow-path folder was accepted:\n{err}");
    assert!(err.contains("is not a folder"), "{err}");
}

#[cfg(unix)]
#[test]
fn device_behind_an_allowed_symlink_is_not_read() {
    let s = Scratch::new("bad-input", "device_symlink");
    let input = escape_layout(&s, "zero", false);
    std::os::unix::fs::symlink("/dev/zero", s.0.join("asset/zero")).unwrap();
    let (out, took) = render_with(&input, &s.out().join("out.png"), &["--allow-path", "/dev"], true);
    assert_refused("a symlink to /dev/zero with --allow-path /dev", &out, took, &input, "not a regular file", &s.out());
}
