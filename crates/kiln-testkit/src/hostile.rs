//! A hostile glTF corpus, generated: hand-written cases on a small valid document (a textured
//! triangle, and a skinned, animated one) and systematic mutations of the repository's real
//! assets, each labelled with what kiln must do with it.
//!
//! The corpus is deterministic (no randomness: every mutation is chosen by a fixed rule), so a
//! failure names a case that can be written again with [`write_corpus`] and looked at.
//!
//! Layout written by [`write_corpus`]:
//!
//! ```text
//! <root>/secret.bin, <root>/secret.png          files no case may read
//! <root>/cases/secret.bin, <root>/cases/secret.png   (the same, one folder up from each case)
//! <root>/cases/<case>/<main>                    the scene file, its buffers and images
//! ```
//!
//! The secret files are valid data (the triangle's buffer, a PNG), so a URI that reaches one
//! and is not refused would load; they hold [`SECRET_MARKER`], which no output may contain.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Bytes inside the secret files beside the corpus. A run that reads one and copies it into
/// its output (`kiln bake` embeds buffers and images) puts these bytes there.
pub const SECRET_MARKER: &[u8] = b"KILN-SECRET-5f1e0c9a-do-not-read";

/// What kiln must do with a case.
#[derive(Clone, Debug, PartialEq)]
pub enum Expect {
    /// `info`, `render` and `bake` all exit with status 1 and one `kiln: error:` line naming
    /// the file, holding this text (empty: any cause), and write nothing.
    Reject(&'static str),
    /// Valid: `info` and `render` must accept it (exit 0, warnings allowed); `bake` may refuse
    /// it with one clean error line where it has nothing to bake (every mesh skinned).
    Accept,
    /// Valid, or repairable: kiln may accept it (warnings allowed) or refuse it with one
    /// clean error line; never a panic, a hang or a half-written output.
    MayAccept,
}

/// One file of the corpus, with the files it names.
#[derive(Clone, Debug)]
pub struct Case {
    /// Unique and usable as a folder name.
    pub name: String,
    /// The issue's category (truncation, glb, json, references, accessors, ...).
    pub category: &'static str,
    /// What kiln must do with it.
    pub expect: Expect,
    /// The scene file, relative to the case's folder.
    pub main: String,
    /// Every file of the case (the scene file included), relative to the case's folder.
    pub files: Vec<(String, Vec<u8>)>,
    /// Symbolic links to create: (link, target), the link relative to the case's folder, the
    /// target as the link holds it.
    pub symlinks: Vec<(String, String)>,
    /// A lightmap density that gives the case's scene a small bake (a few thousand texels).
    pub texels_per_unit: f32,
}

// ---------------------------------------------------------------------------------------------
// Containers

fn pad(mut v: Vec<u8>, with: u8) -> Vec<u8> {
    while !v.len().is_multiple_of(4) {
        v.push(with);
    }
    v
}

/// A GLB container: header, JSON chunk (space-padded), BIN chunk (zero-padded) if `bin` is not
/// empty.
pub fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    glb_raw(&serde_json::to_vec(json).unwrap(), bin)
}

fn glb_raw(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let json = pad(json.to_vec(), b' ');
    let bin = pad(bin.to_vec(), 0);
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend(0u32.to_le_bytes());
    out.extend(chunk(0x4E4F_534A, &json));
    if !bin.is_empty() {
        out.extend(chunk(0x004E_4942, &bin));
    }
    fix_length(&mut out);
    out
}

fn chunk(kind: u32, data: &[u8]) -> Vec<u8> {
    let mut out = (data.len() as u32).to_le_bytes().to_vec();
    out.extend(kind.to_le_bytes());
    out.extend(data);
    out
}

fn fix_length(b: &mut [u8]) {
    let n = b.len() as u32;
    b[8..12].copy_from_slice(&n.to_le_bytes());
}

/// The JSON and BIN chunks of a well-formed GLB file.
fn split_glb(bytes: &[u8]) -> (Value, Vec<u8>) {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let json: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin = if bin_at + 8 <= bytes.len() { bytes[bin_at + 8..bin_at + 8 + word(bin_at)].to_vec() } else { Vec::new() };
    (json, bin)
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn png(width: u32, height: u32, rgba: &[u8]) -> Vec<u8> {
    let mut bytes = Vec::new();
    image::write_buffer_with_format(
        &mut std::io::Cursor::new(&mut bytes),
        rgba,
        width,
        height,
        image::ExtendedColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .unwrap();
    bytes
}

fn jpeg() -> Vec<u8> {
    let mut bytes = Vec::new();
    let rgb: Vec<u8> = (0..8 * 8 * 3).map(|i| (i * 7 % 256) as u8).collect();
    image::write_buffer_with_format(
        &mut std::io::Cursor::new(&mut bytes),
        &rgb,
        8,
        8,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Jpeg,
    )
    .unwrap();
    bytes
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A PNG whose IHDR claims `width x height` (CRC fixed, so only the size is a lie); the pixel
/// data is that of a 2x2 image.
fn png_claiming(width: u32, height: u32) -> Vec<u8> {
    let mut b = png(2, 2, &[200; 16]);
    b[16..20].copy_from_slice(&width.to_be_bytes());
    b[20..24].copy_from_slice(&height.to_be_bytes());
    let crc = crc32(&b[12..29]);
    b[29..33].copy_from_slice(&crc.to_be_bytes());
    b
}

/// A JPEG whose SOF0 claims `width x height`.
fn jpeg_claiming(width: u16, height: u16) -> Vec<u8> {
    let mut b = jpeg();
    if let Some(i) = b.windows(2).position(|w| w == [0xFF, 0xC0]) {
        b[i + 5..i + 7].copy_from_slice(&height.to_be_bytes());
        b[i + 7..i + 9].copy_from_slice(&width.to_be_bytes());
    }
    b
}

/// The secret files' bytes: the triangle's buffer (so that a buffer URI reaching it would load)
/// followed by the marker; and a PNG holding the marker in a text chunk.
pub fn secret_bin() -> Vec<u8> {
    let mut b = triangle_bin();
    b.extend(SECRET_MARKER);
    b
}

/// A valid PNG with [`SECRET_MARKER`] in a tEXt chunk before IEND.
pub fn secret_png() -> Vec<u8> {
    let mut b = png(2, 2, &[9, 8, 7, 255, 1, 2, 3, 255, 4, 5, 6, 255, 7, 8, 9, 255]);
    let iend = b.len() - 12;
    let mut body = b"tEXt".to_vec();
    body.extend(b"Comment\0");
    body.extend(SECRET_MARKER);
    let mut c = ((body.len() - 4) as u32).to_be_bytes().to_vec();
    c.extend(&body);
    c.extend(crc32(&body).to_be_bytes());
    b.splice(iend..iend, c);
    b
}

// ---------------------------------------------------------------------------------------------
// The triangle

// Offsets in the triangle's buffer: positions (3 x vec3 f32), uvs (3 x vec2 f32), u16 indices.
const POSITIONS: usize = 0;
const UVS: usize = 36;
const INDICES: usize = 60;

fn triangle_bin() -> Vec<u8> {
    let mut bin = f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    bin.extend(f32s(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]));
    bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    bin
}

/// A document before it is written.
#[derive(Clone)]
struct Doc {
    json: Value,
    bin: Vec<u8>,
    /// Other files of the case.
    files: Vec<(String, Vec<u8>)>,
    symlinks: Vec<(String, String)>,
    texels_per_unit: f32,
}

fn triangle() -> Doc {
    let json = json!({
        "asset": {"version": "2.0", "generator": "kiln hostile corpus"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 24},
            {"buffer": 0, "byteOffset": INDICES, "byteLength": 6}
        ],
        "buffers": [{"byteLength": 66}]
    });
    Doc { json, bin: triangle_bin(), files: Vec::new(), symlinks: Vec::new(), texels_per_unit: 32.0 }
}

/// Appends bytes to the buffer (4-aligned) in a new bufferView; returns the view's index.
fn append_view(d: &mut Doc, bytes: &[u8]) -> usize {
    while !d.bin.len().is_multiple_of(4) {
        d.bin.push(0);
    }
    let offset = d.bin.len();
    d.bin.extend_from_slice(bytes);
    d.json["buffers"][0]["byteLength"] = json!(d.bin.len());
    let views = d.json["bufferViews"].as_array_mut().unwrap();
    views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}));
    views.len() - 1
}

/// Appends an accessor over new data; returns its index.
fn append_accessor(d: &mut Doc, bytes: &[u8], mut accessor: Value) -> usize {
    let view = append_view(d, bytes);
    accessor["bufferView"] = json!(view);
    let accessors = d.json["accessors"].as_array_mut().unwrap();
    accessors.push(accessor);
    accessors.len() - 1
}

/// The triangle with a base colour texture from `image`.
fn textured(d: &mut Doc, image: Value) {
    d.json["images"] = json!([image]);
    d.json["textures"] = json!([{"source": 0}]);
    d.json["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
    d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
}

/// The triangle textured from `tex.png` beside it.
fn textured_file(d: &mut Doc, bytes: Vec<u8>) {
    textured(d, json!({"uri": "tex.png"}));
    d.files.push(("tex.png".into(), bytes));
}

/// The triangle textured from an image in a buffer view.
fn textured_view(d: &mut Doc, bytes: &[u8], mime: &str) {
    let view = append_view(d, bytes);
    textured(d, json!({"bufferView": view, "mimeType": mime}));
}

/// Skins the triangle on two joints (nodes 1, 2) and gives it a clip turning joint 0 (LINEAR).
/// Accessors: 3 JOINTS_0, 4 WEIGHTS_0, 5 inverse binds, 6 times, 7 rotations.
fn skinned(d: &mut Doc) {
    let joints = append_accessor(d, &[0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0], json!({"componentType": 5121, "count": 3, "type": "VEC4"}));
    let w = f32s(&[1.0, 0.0, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let weights = append_accessor(d, &w, json!({"componentType": 5126, "count": 3, "type": "VEC4"}));
    let mut ibm = glam::Mat4::IDENTITY.to_cols_array().to_vec();
    ibm.extend(glam::Mat4::from_translation(glam::Vec3::new(0.0, -1.0, 0.0)).to_cols_array());
    let ibm = append_accessor(d, &f32s(&ibm), json!({"componentType": 5126, "count": 2, "type": "MAT4"}));
    let times =
        append_accessor(d, &f32s(&[0.0, 1.0]), json!({"componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]}));
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let rot = append_accessor(d, &f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, h, h]), json!({"componentType": 5126, "count": 2, "type": "VEC4"}));
    let prim = &mut d.json["meshes"][0]["primitives"][0]["attributes"];
    prim["JOINTS_0"] = json!(joints);
    prim["WEIGHTS_0"] = json!(weights);
    d.json["nodes"] = json!([{"mesh": 0, "skin": 0}, {"children": [2]}, {"translation": [0, 1, 0]}]);
    d.json["scenes"][0]["nodes"] = json!([0, 1]);
    d.json["skins"] = json!([{"joints": [1, 2], "inverseBindMatrices": ibm, "skeleton": 1}]);
    d.json["animations"] = json!([{
        "name": "Bend",
        "samplers": [{"input": times, "output": rot, "interpolation": "LINEAR"}],
        "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]
    }]);
}

/// A static floor under the triangle (so a bake has static geometry even when the triangle
/// is skinned): mesh 1 on a new root node.
fn with_floor(d: &mut Doc) {
    let pos = append_accessor(
        d,
        &f32s(&[-1.0, -0.5, -1.0, -1.0, -0.5, 1.0, 1.0, -0.5, 1.0, 1.0, -0.5, -1.0]),
        json!({"componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -0.5, -1], "max": [1, -0.5, 1]}),
    );
    let idx = append_accessor(
        d,
        &[0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>(),
        json!({"componentType": 5123, "count": 6, "type": "SCALAR"}),
    );
    d.json["meshes"].as_array_mut().unwrap().push(json!({"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}));
    let meshes = d.json["meshes"].as_array().unwrap().len() - 1;
    let nodes = d.json["nodes"].as_array_mut().unwrap();
    nodes.push(json!({"mesh": meshes}));
    let n = nodes.len() - 1;
    d.json["scenes"][0]["nodes"].as_array_mut().unwrap().push(json!(n));
}

fn with_light(d: &mut Doc, light: Value) {
    d.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    d.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [light]}});
    let nodes = d.json["nodes"].as_array_mut().unwrap();
    nodes.push(json!({"translation": [0.3, 0.3, 2.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}));
    let n = nodes.len() - 1;
    d.json["scenes"][0]["nodes"].as_array_mut().unwrap().push(json!(n));
}

fn with_camera(d: &mut Doc, camera: Value) {
    d.json["cameras"] = json!([camera]);
    let nodes = d.json["nodes"].as_array_mut().unwrap();
    nodes.push(json!({"translation": [0.3, 0.3, 3.0], "camera": 0}));
    let n = nodes.len() - 1;
    d.json["scenes"][0]["nodes"].as_array_mut().unwrap().push(json!(n));
}

/// Sets the value at a JSON pointer, creating objects on the way.
fn set(v: &mut Value, pointer: &str, value: Value) {
    let mut at = v;
    for key in pointer.split('/').skip(1) {
        at = match at {
            Value::Array(a) => {
                let i: usize = key.parse().unwrap();
                &mut a[i]
            }
            other => {
                if !other.is_object() {
                    *other = json!({});
                }
                other.as_object_mut().unwrap().entry(key.to_string()).or_insert(Value::Null)
            }
        };
    }
    *at = value;
}

fn remove(v: &mut Value, pointer: &str) {
    let (parent, key) = pointer.rsplit_once('/').unwrap();
    let p = if parent.is_empty() { Some(v) } else { v.pointer_mut(parent) };
    if let Some(p) = p {
        if let Some(o) = p.as_object_mut() {
            o.remove(key);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Building cases

/// How a document is written.
#[derive(Clone, Copy, PartialEq)]
enum Form {
    /// One .glb, the buffer in its BIN chunk.
    Glb,
    /// scene.gltf with its buffer in scene.bin.
    Gltf,
}

struct Corpus {
    cases: Vec<Case>,
}

impl Corpus {
    fn push(
        &mut self,
        name: impl Into<String>,
        category: &'static str,
        expect: Expect,
        main: &str,
        files: Vec<(String, Vec<u8>)>,
        d: &Doc,
    ) {
        let name = name.into();
        assert!(name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-'), "case name {name:?} is not a plain folder name");
        assert!(!self.cases.iter().any(|c| c.name == name), "two cases are named {name}");
        let mut all = files;
        all.extend(d.files.iter().cloned());
        self.cases.push(Case {
            name,
            category,
            expect,
            main: main.into(),
            files: all,
            symlinks: d.symlinks.clone(),
            texels_per_unit: d.texels_per_unit,
        });
    }

    /// Writes `d` in `form` as a case.
    fn doc(&mut self, name: impl Into<String>, category: &'static str, expect: Expect, form: Form, d: &Doc) {
        match form {
            Form::Glb => {
                let mut json = d.json.clone();
                if json["buffers"].is_array() && !d.bin.is_empty() {
                    if let Some(b) = json["buffers"].get_mut(0).and_then(Value::as_object_mut) {
                        b.remove("uri");
                    }
                }
                let bytes = glb(&json, if json["buffers"].get(0).is_some_and(|b| b.get("uri").is_none()) { &d.bin } else { &[] });
                self.push(name, category, expect, "scene.glb", vec![("scene.glb".into(), bytes)], d);
            }
            Form::Gltf => {
                let mut json = d.json.clone();
                let mut files = Vec::new();
                if let Some(b) = json["buffers"].get_mut(0).and_then(Value::as_object_mut) {
                    if !b.contains_key("uri") {
                        b.insert("uri".into(), json!("scene.bin"));
                    }
                    files.push(("scene.bin".to_string(), d.bin.clone()));
                }
                files.insert(0, ("scene.gltf".into(), serde_json::to_vec_pretty(&json).unwrap()));
                self.push(name, category, expect, "scene.gltf", files, d);
            }
        }
    }

    /// The triangle mutated by `f`, written as GLB.
    fn tri(&mut self, name: &str, category: &'static str, expect: Expect, f: impl FnOnce(&mut Doc)) {
        let mut d = triangle();
        f(&mut d);
        self.doc(name, category, expect, Form::Glb, &d);
    }

    /// The triangle mutated by `f`, written as .gltf + .bin.
    fn tri_gltf(&mut self, name: &str, category: &'static str, expect: Expect, f: impl FnOnce(&mut Doc)) {
        let mut d = triangle();
        f(&mut d);
        self.doc(name, category, expect, Form::Gltf, &d);
    }

    /// The skinned, animated triangle over a static floor, mutated by `f`, as GLB.
    fn skin(&mut self, name: &str, category: &'static str, expect: Expect, f: impl FnOnce(&mut Doc)) {
        let mut d = triangle();
        skinned(&mut d);
        with_floor(&mut d);
        f(&mut d);
        self.doc(name, category, expect, Form::Glb, &d);
    }

    /// A file given as bytes.
    fn bytes(&mut self, name: &str, category: &'static str, expect: Expect, main: &str, bytes: Vec<u8>) {
        let d = triangle();
        self.push(name, category, expect, main, vec![(main.into(), bytes)], &Doc { files: Vec::new(), ..d });
    }
}

use Expect::{Accept, MayAccept, Reject};

/// The whole corpus, hand-written cases first, then the mutations of the real assets.
pub fn corpus() -> Vec<Case> {
    let mut c = Corpus { cases: Vec::new() };
    valid(&mut c);
    truncation(&mut c);
    glb_headers(&mut c);
    json_types(&mut c);
    references(&mut c);
    accessors(&mut c);
    sparse(&mut c);
    indices_and_modes(&mut c);
    values(&mut c);
    hierarchy(&mut c);
    skins(&mut c);
    animations(&mut c);
    images(&mut c);
    uris(&mut c);
    textures_and_materials(&mut c);
    extensions(&mut c);
    lights(&mut c);
    cameras(&mut c);
    buffers(&mut c);
    empty_scenes(&mut c);
    versions(&mut c);
    real_assets(&mut c);
    c.cases
}

fn valid(c: &mut Corpus) {
    c.tri("valid_glb", "valid", Accept, |_| {});
    c.tri_gltf("valid_gltf", "valid", Accept, |_| {});
    c.tri_gltf("valid_textured_png", "valid", Accept, |d| textured_file(d, png(2, 2, &[255; 16])));
    c.tri("valid_textured_jpeg_view", "valid", Accept, |d| textured_view(d, &jpeg(), "image/jpeg"));
    c.skin("valid_skinned", "valid", Accept, |_| {});
    c.tri("valid_spot", "valid", Accept, |d| {
        with_light(d, json!({"type": "spot", "intensity": 10, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.6}}))
    });
    c.tri("valid_ortho", "valid", Accept, |d| {
        with_camera(d, json!({"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0, "zfar": 10}}))
    });
}

fn truncation(c: &mut Corpus) {
    let d = triangle();
    let full = glb(&d.json, &d.bin);
    let json_len = u32::from_le_bytes(full[12..16].try_into().unwrap()) as usize;
    let bin = 20 + json_len;
    for cut in [0, 1, 3, 4, 8, 11, 12, 16, 19, 20, 21, 20 + json_len / 2, bin - 1, bin, bin + 4, bin + 8, bin + 40, full.len() - 1] {
        c.bytes(&format!("glb_cut_at_{cut}"), "truncation", Reject(""), "scene.glb", full[..cut].to_vec());
    }
    // Truncated, with the header's length made to agree: the chunks then run short.
    for cut in [bin + 4, bin + 40, full.len() - 4] {
        let mut b = full[..cut].to_vec();
        fix_length(&mut b);
        c.bytes(&format!("glb_cut_at_{cut}_length_fixed"), "truncation", Reject(""), "scene.glb", b);
    }
    let text = serde_json::to_vec(&{
        let mut j = d.json.clone();
        j["buffers"][0]["uri"] = json!("scene.bin");
        j
    })
    .unwrap();
    for (i, cut) in [1, text.len() / 3, text.len() / 2, text.len() - 1].into_iter().enumerate() {
        let mut doc = triangle();
        doc.files.push(("scene.bin".into(), triangle_bin()));
        c.push(
            format!("gltf_cut_{i}"),
            "truncation",
            Reject("JSON"),
            "scene.gltf",
            vec![("scene.gltf".into(), text[..cut].to_vec())],
            &doc,
        );
    }
    for cut in [0, 10, 65] {
        let mut d = triangle();
        d.bin.truncate(cut);
        c.doc(format!("bin_file_cut_at_{cut}"), "truncation", Reject("declares 66 bytes"), Form::Gltf, &d);
    }
}

/// An edit of a GLB file's bytes.
type ByteEdit = dyn Fn(&mut Vec<u8>);

fn glb_headers(c: &mut Corpus) {
    let d = triangle();
    let good = glb(&d.json, &d.bin);
    let json_len = u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
    let bin = 20 + json_len;
    let edits: Vec<(&str, Expect, Box<ByteEdit>)> = vec![
        ("magic_lowercase", Reject(""), Box::new(|b| b[..4].copy_from_slice(b"gltf"))),
        ("magic_glTX", Reject("GLB"), Box::new(|b| b[3] = b'X')),
        ("version_0", Reject("version"), Box::new(|b| b[4..8].copy_from_slice(&0u32.to_le_bytes()))),
        ("version_1", Reject("version"), Box::new(|b| b[4..8].copy_from_slice(&1u32.to_le_bytes()))),
        ("version_3", Reject("version"), Box::new(|b| b[4..8].copy_from_slice(&3u32.to_le_bytes()))),
        ("version_max", Reject("version"), Box::new(|b| b[4..8].copy_from_slice(&u32::MAX.to_le_bytes()))),
        ("length_zero", Reject("GLB"), Box::new(|b| b[8..12].copy_from_slice(&0u32.to_le_bytes()))),
        ("length_12", Reject("GLB"), Box::new(|b| b[8..12].copy_from_slice(&12u32.to_le_bytes()))),
        (
            "length_plus_1",
            Reject("GLB"),
            Box::new(|b| {
                let n = b.len() as u32 + 1;
                b[8..12].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        (
            "length_minus_4",
            Reject("GLB"),
            Box::new(|b| {
                let n = b.len() as u32 - 4;
                b[8..12].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        ("length_max", Reject("GLB"), Box::new(|b| b[8..12].copy_from_slice(&u32::MAX.to_le_bytes()))),
        ("json_chunk_length_zero", Reject(""), Box::new(|b| b[12..16].copy_from_slice(&0u32.to_le_bytes()))),
        ("json_chunk_length_max", Reject(""), Box::new(|b| b[12..16].copy_from_slice(&u32::MAX.to_le_bytes()))),
        (
            "json_chunk_length_past_file",
            Reject(""),
            Box::new(|b| {
                let n = b.len() as u32;
                b[12..16].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        (
            "json_chunk_length_short",
            Reject(""),
            Box::new(|b| {
                let n = u32::from_le_bytes(b[12..16].try_into().unwrap()) - 4;
                b[12..16].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        ("json_chunk_type_bin", Reject(""), Box::new(|b| b[16..20].copy_from_slice(&0x004E_4942u32.to_le_bytes()))),
        ("json_chunk_type_garbage", Reject(""), Box::new(|b| b[16..20].copy_from_slice(b"ABCD"))),
        ("bin_chunk_length_max", Reject(""), Box::new(move |b| b[bin..bin + 4].copy_from_slice(&u32::MAX.to_le_bytes()))),
        (
            "bin_chunk_length_past_file",
            Reject(""),
            Box::new(move |b| {
                let n = (b.len() - bin) as u32;
                b[bin..bin + 4].copy_from_slice(&n.to_le_bytes())
            }),
        ),
        ("bin_chunk_length_short", Reject(""), Box::new(move |b| b[bin..bin + 4].copy_from_slice(&8u32.to_le_bytes()))),
        ("bin_chunk_type_json", Reject(""), Box::new(move |b| b[bin + 4..bin + 8].copy_from_slice(&0x4E4F_534Au32.to_le_bytes()))),
        ("bin_chunk_type_garbage", MayAccept, Box::new(move |b| b[bin + 4..bin + 8].copy_from_slice(b"WXYZ"))),
        ("json_has_nul_byte", Reject(""), Box::new(|b| b[25] = 0)),
        (
            "json_invalid_utf8",
            Reject(""),
            Box::new(|b| {
                b[21] = 0xC3;
                b[22] = 0x28
            }),
        ),
        (
            "extra_bytes_after_chunks",
            MayAccept,
            Box::new(|b| {
                b.extend([0u8; 8]);
                fix_length(b)
            }),
        ),
        (
            "unknown_chunk_after_bin",
            MayAccept,
            Box::new(|b| {
                b.extend(chunk(0x1234_5678, &[1, 2, 3, 4]));
                fix_length(b)
            }),
        ),
        (
            "unknown_chunk_huge_length",
            Reject(""),
            Box::new(|b| {
                b.extend(chunk(0x1234_5678, &[1, 2, 3, 4]));
                let n = b.len();
                b[n - 12..n - 8].copy_from_slice(&u32::MAX.to_le_bytes());
                fix_length(b)
            }),
        ),
        (
            "second_json_chunk",
            MayAccept,
            Box::new(|b| {
                b.extend(chunk(0x4E4F_534A, b"{}  "));
                fix_length(b)
            }),
        ),
    ];
    for (name, expect, edit) in edits {
        let mut b = good.clone();
        edit(&mut b);
        c.bytes(&format!("glb_{name}"), "glb", expect, "scene.glb", b);
    }
    // The BIN chunk before the JSON chunk.
    let json = pad(serde_json::to_vec(&d.json).unwrap(), b' ');
    let mut b = b"glTF".to_vec();
    b.extend(2u32.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.extend(chunk(0x004E_4942, &pad(d.bin.clone(), 0)));
    b.extend(chunk(0x4E4F_534A, &json));
    fix_length(&mut b);
    c.bytes("glb_bin_chunk_first", "glb", Reject(""), "scene.glb", b);
    // Header only, and a GLB without any chunk.
    let mut b = good[..12].to_vec();
    fix_length(&mut b);
    c.bytes("glb_header_only", "glb", Reject(""), "scene.glb", b);
    // A JSON chunk padded with NULs instead of spaces (the spec says spaces).
    let mut j = serde_json::to_vec(&d.json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(0);
    }
    j.extend([0u8; 4]);
    let mut b = b"glTF".to_vec();
    b.extend(2u32.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.extend(chunk(0x4E4F_534A, &j));
    b.extend(chunk(0x004E_4942, &pad(d.bin.clone(), 0)));
    fix_length(&mut b);
    c.bytes("glb_json_nul_padded", "glb", MayAccept, "scene.glb", b);
    // A JSON chunk not a multiple of 4 long.
    let j = serde_json::to_vec(&d.json).unwrap();
    let j = if j.len().is_multiple_of(4) { [j, b" ".to_vec()].concat() } else { j };
    let mut b = b"glTF".to_vec();
    b.extend(2u32.to_le_bytes());
    b.extend(0u32.to_le_bytes());
    b.extend(chunk(0x4E4F_534A, &j));
    b.extend(chunk(0x004E_4942, &pad(d.bin.clone(), 0)));
    fix_length(&mut b);
    c.bytes("glb_json_chunk_unaligned", "glb", MayAccept, "scene.glb", b);
    c.tri("glb_without_bin_chunk", "glb", Reject("binary chunk"), |d| d.bin.clear());
    // A .glb name on JSON, and a .gltf name on GLB bytes: kiln goes by the bytes.
    let mut text = triangle().json;
    text["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{}", base64_encode(&triangle_bin())));
    c.bytes("glb_name_on_json", "glb", MayAccept, "scene.glb", serde_json::to_vec(&text).unwrap());
    c.bytes("gltf_name_on_glb", "glb", MayAccept, "scene.gltf", good.clone());
    c.bytes("not_gltf_at_all", "glb", Reject(""), "scene.gltf", b"\x7fELF\x02\x01\x01 this is not a scene".to_vec());
    c.bytes(
        "utf16_json",
        "json",
        Reject(""),
        "scene.gltf",
        "{\"asset\":{\"version\":\"2.0\"}}".encode_utf16().flat_map(|u| u.to_le_bytes()).collect(),
    );
}

fn base64_encode(b: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for ch in b.chunks(3) {
        let n = (ch[0] as u32) << 16 | (*ch.get(1).unwrap_or(&0) as u32) << 8 | *ch.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= ch.len() {
                s.push(T[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn json_types(c: &mut Corpus) {
    // Values of the wrong JSON type, or out of the schema's range, at typed fields.
    let cases: &[(&str, &str, Value)] = &[
        ("asset_number", "/asset", json!(5)),
        ("asset_version_number", "/asset/version", json!(2.0)),
        ("asset_version_null", "/asset/version", Value::Null),
        ("scene_string", "/scene", json!("0")),
        ("scene_negative", "/scene", json!(-1)),
        ("scene_fraction", "/scene", json!(0.5)),
        ("scenes_object", "/scenes", json!({"nodes": [0]})),
        ("scene_nodes_string", "/scenes/0/nodes", json!("0")),
        ("nodes_object", "/nodes", json!({})),
        ("node_array", "/nodes/0", json!([])),
        ("node_mesh_string", "/nodes/0/mesh", json!("0")),
        ("node_mesh_huge", "/nodes/0/mesh", json!(4_294_967_296u64)),
        ("node_children_number", "/nodes/0/children", json!(0)),
        ("node_translation_short", "/nodes/0/translation", json!([1, 2])),
        ("node_translation_string", "/nodes/0/translation", json!("0 0 0")),
        ("node_rotation_short", "/nodes/0/rotation", json!([0, 0, 0])),
        ("node_scale_long", "/nodes/0/scale", json!([1, 1, 1, 1])),
        ("node_matrix_short", "/nodes/0/matrix", json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0])),
        ("node_name_number", "/nodes/0/name", json!(7)),
        ("meshes_null", "/meshes", Value::Null),
        ("primitives_object", "/meshes/0/primitives", json!({})),
        ("attributes_array", "/meshes/0/primitives/0/attributes", json!([0])),
        ("position_string", "/meshes/0/primitives/0/attributes/POSITION", json!("0")),
        ("position_negative", "/meshes/0/primitives/0/attributes/POSITION", json!(-1)),
        ("mode_string", "/meshes/0/primitives/0/mode", json!("TRIANGLES")),
        ("component_type_unknown", "/accessors/0/componentType", json!(5127)),
        ("component_type_double", "/accessors/0/componentType", json!(5130)),
        ("component_type_string", "/accessors/0/componentType", json!("FLOAT")),
        ("accessor_type_vec5", "/accessors/0/type", json!("VEC5")),
        ("accessor_type_lowercase", "/accessors/0/type", json!("vec3")),
        ("accessor_type_number", "/accessors/0/type", json!(3)),
        ("accessor_count_negative", "/accessors/0/count", json!(-3)),
        ("accessor_count_string", "/accessors/0/count", json!("3")),
        ("accessor_count_exponent", "/accessors/0/count", json!(1e300)),
        ("accessor_offset_negative", "/accessors/0/byteOffset", json!(-4)),
        ("accessor_normalized_number", "/accessors/0/normalized", json!(1)),
        ("accessor_min_string", "/accessors/0/min", json!("0")),
        ("view_length_negative", "/bufferViews/0/byteLength", json!(-1)),
        ("view_buffer_string", "/bufferViews/0/buffer", json!("0")),
        ("view_target_unknown", "/bufferViews/0/target", json!(1)),
        ("buffer_length_string", "/buffers/0/byteLength", json!("66")),
        ("buffer_length_negative", "/buffers/0/byteLength", json!(-66)),
        ("buffers_object", "/buffers", json!({"byteLength": 66})),
        ("extensions_used_string", "/extensionsUsed", json!("KHR_lights_punctual")),
        ("extensions_required_object", "/extensionsRequired", json!({})),
    ];
    for (name, pointer, value) in cases {
        c.tri(&format!("json_{name}"), "json", Reject(""), |d| set(&mut d.json, pointer, value.clone()));
    }
    // Whole documents of the wrong shape.
    for (name, text) in [
        ("json_empty_object", "{}"),
        ("json_null", "null"),
        ("json_array", "[1, 2, 3]"),
        ("json_string", "\"glTF\""),
        ("json_trailing_garbage", "{\"asset\": {\"version\": \"2.0\"}} trailing"),
        ("json_unterminated", "{\"asset\": {\"version\": \"2.0\""),
        ("json_bad_escape", "{\"asset\": {\"version\": \"2.\\q\"}}"),
        ("json_lone_surrogate", "{\"asset\": {\"version\": \"2.0\", \"generator\": \"\\ud800\"}}"),
        ("json_whitespace_only", "   \n\t  "),
    ] {
        let expect = if name == "json_lone_surrogate" { MayAccept } else { Reject("") };
        c.bytes(name, "json", expect, "scene.gltf", text.as_bytes().to_vec());
    }
    // Nesting deep enough to overflow a recursive parser's stack.
    let deep = format!("{{\"asset\": {{\"version\": \"2.0\"}}, \"extras\": {}{}}}", "[".repeat(100_000), "]".repeat(100_000));
    c.bytes("json_nested_100000_deep", "json", MayAccept, "scene.gltf", deep.into_bytes());
    let deep_obj = format!("{{\"asset\": {{\"version\": \"2.0\"}}, \"extras\": {}1{}}}", "{\"a\":".repeat(50_000), "}".repeat(50_000));
    c.bytes("json_nested_objects_deep", "json", MayAccept, "scene.gltf", deep_obj.into_bytes());
    // Duplicate keys, and a byte order mark.
    c.bytes(
        "json_duplicate_key",
        "json",
        MayAccept,
        "scene.gltf",
        b"{\"asset\": {\"version\": \"2.0\"}, \"asset\": {\"version\": \"2.0\"}}".to_vec(),
    );
    let mut bom = "\u{feff}".as_bytes().to_vec();
    bom.extend(b"{\"asset\": {\"version\": \"2.0\"}}");
    c.bytes("json_with_bom", "json", MayAccept, "scene.gltf", bom);
    // Unknown properties are allowed (ignored).
    c.tri("json_unknown_properties", "json", MayAccept, |d| {
        d.json["madeUp"] = json!({"x": [1, 2, 3]});
        d.json["nodes"][0]["colour"] = json!("red");
    });
    c.tri("json_extras_anything", "json", MayAccept, |d| d.json["nodes"][0]["extras"] = json!([1, {"dynamic": "yes"}, null]));
    c.tri("json_extras_dynamic_number", "json", MayAccept, |d| d.json["nodes"][0]["extras"] = json!({"dynamic": 5}));
}

fn references(c: &mut Corpus) {
    let tri: &[(&str, &str, Value)] = &[
        ("scene", "/scene", json!(1)),
        ("scene_node", "/scenes/0/nodes/0", json!(9)),
        ("node_mesh", "/nodes/0/mesh", json!(9)),
        ("node_child", "/nodes/0/children", json!([9])),
        ("node_skin", "/nodes/0/skin", json!(0)),
        ("node_camera", "/nodes/0/camera", json!(0)),
        ("position", "/meshes/0/primitives/0/attributes/POSITION", json!(9)),
        ("texcoord", "/meshes/0/primitives/0/attributes/TEXCOORD_0", json!(9)),
        ("normal", "/meshes/0/primitives/0/attributes/NORMAL", json!(9)),
        ("indices", "/meshes/0/primitives/0/indices", json!(9)),
        ("material", "/meshes/0/primitives/0/material", json!(0)),
        ("morph_target", "/meshes/0/primitives/0/targets", json!([{"POSITION": 9}])),
        ("accessor_view", "/accessors/0/bufferView", json!(9)),
        ("view_buffer", "/bufferViews/0/buffer", json!(9)),
        ("node_light", "/nodes/0/extensions", json!({"KHR_lights_punctual": {"light": 0}})),
        ("texture_in_material", "/materials", json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 3}}}])),
        ("normal_texture", "/materials", json!([{"normalTexture": {"index": 3}}])),
        ("emissive_texture", "/materials", json!([{"emissiveTexture": {"index": 3}}])),
        ("occlusion_texture", "/materials", json!([{"occlusionTexture": {"index": 3}}])),
        ("texture_source", "/textures", json!([{"source": 4}])),
        ("texture_sampler", "/textures", json!([{"source": 0, "sampler": 4}])),
        ("image_view", "/images", json!([{"bufferView": 9, "mimeType": "image/png"}])),
    ];
    for (name, pointer, value) in tri {
        c.tri(&format!("ref_{name}"), "references", Reject(""), |d| {
            if name.starts_with("texture_source") || name.starts_with("texture_sampler") {
                textured_view(d, &png(2, 2, &[255; 16]), "image/png");
            }
            if *name == "node_light" {
                d.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
            }
            set(&mut d.json, pointer, value.clone());
            if name.contains("texture") && !name.starts_with("texture_") {
                d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
            }
        });
    }
    let skin: &[(&str, &str, Value)] = &[
        ("skin_joint", "/skins/0/joints/1", json!(99)),
        ("skin_ibm", "/skins/0/inverseBindMatrices", json!(99)),
        ("skin_skeleton", "/skins/0/skeleton", json!(99)),
        ("joints_attribute", "/meshes/0/primitives/0/attributes/JOINTS_0", json!(99)),
        ("weights_attribute", "/meshes/0/primitives/0/attributes/WEIGHTS_0", json!(99)),
        ("channel_sampler", "/animations/0/channels/0/sampler", json!(5)),
        ("channel_node", "/animations/0/channels/0/target/node", json!(57)),
        ("sampler_input", "/animations/0/samplers/0/input", json!(99)),
        ("sampler_output", "/animations/0/samplers/0/output", json!(99)),
    ];
    for (name, pointer, value) in skin {
        c.skin(&format!("ref_{name}"), "references", Reject(""), |d| set(&mut d.json, pointer, value.clone()));
    }
    // Index fields holding the largest numbers JSON can: no index arithmetic may overflow.
    for (name, v) in [("u32_max", json!(u32::MAX)), ("u64_max", json!(u64::MAX)), ("i64_min", json!(i64::MIN))] {
        c.tri(&format!("ref_accessor_{name}"), "references", Reject(""), |d| {
            set(&mut d.json, "/meshes/0/primitives/0/attributes/POSITION", v.clone())
        });
        c.tri(&format!("ref_view_{name}"), "references", Reject(""), |d| set(&mut d.json, "/accessors/0/bufferView", v.clone()));
    }
}

fn accessors(c: &mut Corpus) {
    let cases: &[(&str, &str, Value)] = &[
        ("offset_past_view", "/accessors/0/byteOffset", json!(4)),
        ("offset_far_past_view", "/accessors/0/byteOffset", json!(1_000_000)),
        ("offset_misaligned", "/accessors/0/byteOffset", json!(2)),
        ("offset_u64_max", "/accessors/0/byteOffset", json!(u64::MAX)),
        ("count_past_view", "/accessors/1/count", json!(4)),
        ("count_zero", "/accessors/0/count", json!(0)),
        ("count_billions", "/accessors/0/count", json!(3_000_000_000u64)),
        ("count_u64_max", "/accessors/0/count", json!(u64::MAX)),
        ("index_count_billions", "/accessors/2/count", json!(3_000_000_000u64)),
        ("view_past_buffer", "/bufferViews/2/byteLength", json!(1000)),
        ("view_into_glb_padding", "/bufferViews/2/byteLength", json!(8)),
        ("view_offset_huge", "/bufferViews/0/byteOffset", json!(u64::MAX - 8)),
        ("view_offset_past_buffer", "/bufferViews/0/byteOffset", json!(64)),
        ("view_length_zero", "/bufferViews/0/byteLength", json!(0)),
        ("view_length_u64_max", "/bufferViews/0/byteLength", json!(u64::MAX)),
        ("stride_smaller_than_element", "/bufferViews/0/byteStride", json!(8)),
        ("stride_below_minimum", "/bufferViews/0/byteStride", json!(2)),
        ("stride_zero", "/bufferViews/0/byteStride", json!(0)),
        ("stride_above_maximum", "/bufferViews/0/byteStride", json!(256)),
        ("stride_not_multiple_of_4", "/bufferViews/0/byteStride", json!(13)),
        ("stride_huge", "/bufferViews/0/byteStride", json!(u32::MAX)),
        ("position_mat2", "/accessors/0/type", json!("MAT2")),
        ("position_scalar", "/accessors/0/type", json!("SCALAR")),
        ("position_vec2", "/accessors/0/type", json!("VEC2")),
        ("uv_vec3", "/accessors/1/type", json!("VEC3")),
        ("position_is_the_index_accessor", "/meshes/0/primitives/0/attributes/POSITION", json!(2)),
        ("indices_are_positions", "/meshes/0/primitives/0/indices", json!(0)),
    ];
    for (name, pointer, value) in cases {
        c.tri(&format!("accessor_{name}"), "accessors", Reject(""), |d| set(&mut d.json, pointer, value.clone()));
    }
    // Both offsets misaligned together: the accessor's and the view's sum must be a multiple
    // of the component size.
    c.tri("accessor_view_offset_misaligned", "accessors", Reject(""), |d| {
        d.bin.insert(0, 0);
        d.bin.truncate(66);
        d.json["bufferViews"][0]["byteOffset"] = json!(1);
        d.json["bufferViews"][0]["byteLength"] = json!(35);
        d.json["accessors"][0]["count"] = json!(2);
    });
    c.tri("accessor_offset_inside_view", "accessors", MayAccept, |d| {
        // The positions at offset 12 of a longer view: valid.
        let mut p = f32s(&[9.0, 9.0, 9.0]);
        p.extend(f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]));
        let v = append_view(d, &p);
        d.json["accessors"][0]["bufferView"] = json!(v);
        d.json["accessors"][0]["byteOffset"] = json!(12);
    });
    c.tri("accessor_stride_interleaved", "accessors", MayAccept, |d| {
        let mut p = Vec::new();
        for v in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            p.extend(f32s(&v));
            p.extend([0u8; 4]);
        }
        let v = append_view(d, &p);
        d.json["bufferViews"][v]["byteStride"] = json!(16);
        d.json["accessors"][0]["bufferView"] = json!(v);
    });
    c.tri("accessor_stride_last_element_short", "accessors", Reject(""), |d| {
        // Stride 16 over 3 elements needs 44 bytes; the view holds 40.
        let v = append_view(d, &[0u8; 40]);
        d.json["bufferViews"][v]["byteStride"] = json!(16);
        d.json["accessors"][0]["bufferView"] = json!(v);
        d.json["accessors"][0]["byteOffset"] = json!(0);
        d.json["bufferViews"][v]["byteLength"] = json!(40);
        d.json["accessors"][0]["count"] = json!(3);
        d.json["accessors"][0]["byteOffset"] = json!(4);
    });
    c.tri("accessor_min_max_wrong", "accessors", MayAccept, |d| {
        d.json["accessors"][0]["min"] = json!([5, 5, 5]);
        d.json["accessors"][0]["max"] = json!([-5, -5, -5]);
    });
    c.tri("accessor_min_max_wrong_length", "accessors", MayAccept, |d| d.json["accessors"][0]["max"] = json!([1]));
    c.tri("accessor_normalized_float", "accessors", MayAccept, |d| d.json["accessors"][0]["normalized"] = json!(true));
    c.tri("accessor_viewless_without_sparse", "accessors", Reject(""), |d| remove(&mut d.json, "/accessors/0/bufferView"));
    c.tri("accessor_viewless_huge_count", "accessors", Reject(""), |d| {
        remove(&mut d.json, "/accessors/0/bufferView");
        d.json["accessors"][0]["count"] = json!(3_000_000_000u64);
        d.json["accessors"][0]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}});
    });
    c.tri("accessor_positions_u16_unnormalized", "accessors", MayAccept, |d| {
        let v = append_view(d, &[0u16, 0, 0, 1, 0, 0, 0, 1, 0].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        d.json["accessors"][0] =
            json!({"bufferView": v, "componentType": 5123, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]});
    });
    c.tri("accessor_positions_i8_normalized_quantized", "accessors", MayAccept, |d| {
        d.json["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
        d.json["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
        let v = append_view(d, &[0u8, 0, 0, 0, 127, 0, 0, 0, 0, 127, 0, 0]);
        d.json["bufferViews"][v]["byteStride"] = json!(4);
        d.json["accessors"][0] = json!({"bufferView": v, "componentType": 5120, "normalized": true, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]});
    });
    c.tri("accessor_mat4_positions", "accessors", Reject(""), |d| {
        let v = append_view(d, &[0u8; 64 * 3]);
        d.json["accessors"][0] = json!({"bufferView": v, "componentType": 5126, "count": 3, "type": "MAT4"});
    });
    // What nothing reads must still be valid.
    c.tri("accessor_unused_past_its_view", "accessors", Reject("buffer view holds"), |d| {
        d.json["accessors"].as_array_mut().unwrap().push(json!({"bufferView": 0, "componentType": 5126, "count": 100, "type": "VEC3"}));
    });
    c.tri("accessor_unused_sparse_past_its_view", "accessors", Reject("sparse"), |d| {
        d.json["accessors"].as_array_mut().unwrap().push(json!({"componentType": 5126, "count": 100, "type": "VEC3",
            "sparse": {"count": 50, "indices": {"bufferView": 2, "componentType": 5121}, "values": {"bufferView": 0}}}));
    });
    c.tri("view_unused_past_its_buffer", "accessors", Reject("past the end of buffer"), |d| {
        d.json["bufferViews"].as_array_mut().unwrap().push(json!({"buffer": 0, "byteOffset": 60, "byteLength": 100}));
    });
    c.tri("attribute_counts_differ", "accessors", Reject("same count"), |d| {
        d.json["accessors"][1]["count"] = json!(2);
    });
    c.tri("attribute_unknown_semantic_count_differs", "accessors", Reject("same count"), |d| {
        d.json["accessors"].as_array_mut().unwrap().push(json!({"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC2"}));
        d.json["meshes"][0]["primitives"][0]["attributes"]["_CUSTOM"] = json!(3);
    });
    c.tri("morph_target_count_differs", "accessors", Reject("targets[0]"), |d| {
        d.json["accessors"].as_array_mut().unwrap().push(json!({"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC3"}));
        d.json["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": 3}]);
    });
    c.tri("morph_target_valid_ignored", "accessors", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": 0}]);
        d.json["meshes"][0]["weights"] = json!([0.5]);
    });
    c.tri("accessor_shared_by_everything", "accessors", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(0);
        d.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(0);
    });
}

fn sparse(c: &mut Corpus) {
    // Sparse substitution of the positions: indices (u16) and values (vec3 f32) in new views.
    fn sparse_doc(d: &mut Doc, indices: &[u16], values: &[f32], count: Value, index_type: u32) {
        let iv = append_view(d, &indices.iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        let vv = append_view(d, &f32s(values));
        d.json["accessors"][0]["sparse"] = json!({"count": count,
            "indices": {"bufferView": iv, "componentType": index_type}, "values": {"bufferView": vv}});
    }
    c.tri("sparse_valid", "sparse", MayAccept, |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_viewless_valid", "sparse", MayAccept, |d| {
        remove(&mut d.json, "/accessors/0/bufferView");
        sparse_doc(d, &[1, 2], &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0], json!(2), 5123);
    });
    c.tri("sparse_count_zero", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(0), 5123));
    c.tri("sparse_count_above_accessor_count", "sparse", Reject(""), |d| sparse_doc(d, &[0, 1, 2, 2], &[0.0; 12], json!(4), 5123));
    c.tri("sparse_count_past_views", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(3), 5123));
    c.tri("sparse_count_billions", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(3_000_000_000u64), 5123));
    c.tri("sparse_index_out_of_range", "sparse", Reject(""), |d| sparse_doc(d, &[7], &[2.0, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_index_u16_max", "sparse", Reject(""), |d| sparse_doc(d, &[u16::MAX], &[2.0, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_indices_decreasing", "sparse", Reject("increasing"), |d| sparse_doc(d, &[2, 1], &[0.0; 6], json!(2), 5123));
    c.tri("sparse_indices_repeated", "sparse", Reject("increasing"), |d| sparse_doc(d, &[1, 1], &[0.0; 6], json!(2), 5123));
    c.tri("sparse_index_type_float", "sparse", Reject(""), |d| sparse_doc(d, &[1, 0], &[2.0, 0.0, 0.0], json!(1), 5126));
    c.tri("sparse_index_type_signed", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5122));
    c.tri("sparse_values_nan", "sparse", Reject("NaN"), |d| sparse_doc(d, &[1], &[f32::NAN, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_values_huge", "sparse", Reject(""), |d| sparse_doc(d, &[1], &[1e30, 0.0, 0.0], json!(1), 5123));
    c.tri("sparse_indices_view_missing", "sparse", Reject(""), |d| {
        sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123);
        d.json["accessors"][0]["sparse"]["indices"]["bufferView"] = json!(99);
    });
    c.tri("sparse_values_view_missing", "sparse", Reject(""), |d| {
        sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123);
        d.json["accessors"][0]["sparse"]["values"]["bufferView"] = json!(99);
    });
    c.tri("sparse_indices_offset_past_view", "sparse", Reject(""), |d| {
        sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123);
        d.json["accessors"][0]["sparse"]["indices"]["byteOffset"] = json!(8);
    });
    c.tri("sparse_values_offset_huge", "sparse", Reject(""), |d| {
        sparse_doc(d, &[1], &[2.0, 0.0, 0.0], json!(1), 5123);
        d.json["accessors"][0]["sparse"]["values"]["byteOffset"] = json!(u64::MAX - 3);
    });
    c.tri("sparse_on_indices", "sparse", MayAccept, |d| {
        let iv = append_view(d, &1u16.to_le_bytes());
        let vv = append_view(d, &2u16.to_le_bytes());
        d.json["accessors"][2]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": iv, "componentType": 5123}, "values": {"bufferView": vv}});
    });
    c.tri("sparse_not_an_object", "sparse", Reject(""), |d| d.json["accessors"][0]["sparse"] = json!([1]));
}

fn indices_and_modes(c: &mut Corpus) {
    let put = |d: &mut Doc, at: usize, b: &[u8]| d.bin[at..at + b.len()].copy_from_slice(b);
    c.tri("index_past_vertex_count", "indices", Reject("past the vertex count"), |d| put(d, INDICES + 4, &3u16.to_le_bytes()));
    c.tri("index_u16_max", "indices", Reject(""), |d| put(d, INDICES + 2, &u16::MAX.to_le_bytes()));
    c.tri("index_u32_max", "indices", Reject(""), |d| {
        let v = append_view(d, &[0u32, 1, u32::MAX].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        d.json["accessors"][2] = json!({"bufferView": v, "componentType": 5125, "count": 3, "type": "SCALAR"});
    });
    c.tri("index_u8_valid", "indices", MayAccept, |d| {
        let v = append_view(d, &[0u8, 1, 2]);
        d.json["accessors"][2] = json!({"bufferView": v, "componentType": 5121, "count": 3, "type": "SCALAR"});
    });
    c.tri("indices_float", "indices", Reject(""), |d| d.json["accessors"][2]["componentType"] = json!(5126));
    c.tri("indices_signed_short", "indices", Reject(""), |d| d.json["accessors"][2]["componentType"] = json!(5122));
    c.tri("indices_vec3", "indices", Reject(""), |d| {
        d.json["accessors"][2]["type"] = json!("VEC3");
        d.json["accessors"][2]["count"] = json!(1);
    });
    c.tri("indices_not_multiple_of_3", "indices", MayAccept, |d| d.json["accessors"][2]["count"] = json!(2));
    c.tri("indices_count_one", "indices", MayAccept, |d| d.json["accessors"][2]["count"] = json!(1));
    c.tri("indices_with_stride", "indices", MayAccept, |d| {
        let v = append_view(d, &[0u16, 9, 1, 9, 2, 9].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        d.json["bufferViews"][v]["byteStride"] = json!(4);
        d.json["accessors"][2]["bufferView"] = json!(v);
    });
    c.tri("indices_normalized", "indices", MayAccept, |d| d.json["accessors"][2]["normalized"] = json!(true));
    c.tri("indices_sharing_the_position_view", "indices", MayAccept, |d| d.json["accessors"][2]["bufferView"] = json!(0));
    // Tiny files that decode to millions of zero-area triangles (the baker once charted each).
    c.tri("indices_500000_all_zero", "indices", MayAccept, |d| {
        let v = append_view(d, &vec![0u8; 1_000_000]);
        d.json["accessors"][2] = json!({"bufferView": v, "componentType": 5123, "count": 500_000, "type": "SCALAR"});
    });
    c.tri("positions_viewless_4194304_no_indices", "indices", MayAccept, |d| {
        remove(&mut d.json, "/accessors/0/bufferView");
        remove(&mut d.json, "/meshes/0/primitives/0/indices");
        remove(&mut d.json, "/meshes/0/primitives/0/attributes/TEXCOORD_0");
        d.json["accessors"][0]["count"] = json!(1 << 22);
        d.json["accessors"][0]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}});
    });
    c.tri("positions_viewless_past_the_cap", "indices", Reject("implausibly large"), |d| {
        remove(&mut d.json, "/accessors/0/bufferView");
        remove(&mut d.json, "/meshes/0/primitives/0/attributes/TEXCOORD_0");
        d.json["accessors"][0]["count"] = json!((1 << 22) + 1);
        d.json["accessors"][0]["sparse"] =
            json!({"count": 1, "indices": {"bufferView": 2, "componentType": 5123}, "values": {"bufferView": 0}});
    });
    c.tri("indices_many_degenerate", "indices", MayAccept, |d| {
        let v = append_view(d, &[0u16; 3000].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>());
        d.json["accessors"][2] = json!({"bufferView": v, "componentType": 5123, "count": 3000, "type": "SCALAR"});
    });
    for mode in 0..=6 {
        c.tri(&format!("mode_{mode}"), "modes", MayAccept, |d| d.json["meshes"][0]["primitives"][0]["mode"] = json!(mode));
        c.tri(&format!("mode_{mode}_two_indices"), "modes", MayAccept, |d| {
            d.json["meshes"][0]["primitives"][0]["mode"] = json!(mode);
            d.json["accessors"][2]["count"] = json!(2);
        });
    }
    for mode in [7i64, 8, 255, -1, 0x1_0000_0004] {
        c.tri(&format!("mode_invalid_{}", mode.unsigned_abs()), "modes", Reject(""), |d| {
            d.json["meshes"][0]["primitives"][0]["mode"] = json!(mode)
        });
    }
    c.tri("mode_strip_without_indices", "modes", MayAccept, |d| {
        remove(&mut d.json, "/meshes/0/primitives/0/indices");
        d.json["meshes"][0]["primitives"][0]["mode"] = json!(5);
    });
    c.tri("mode_points_only_mesh", "modes", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["mode"] = json!(0);
        d.json["meshes"][0]["primitives"].as_array_mut().unwrap().push(json!({"attributes": {"POSITION": 0}, "mode": 1}));
    });
}

fn values(c: &mut Corpus) {
    let put = |d: &mut Doc, at: usize, v: f32| d.bin[at..at + 4].copy_from_slice(&v.to_le_bytes());
    for (name, v, expect) in [
        ("nan", f32::NAN, Reject("NaN")),
        ("inf", f32::INFINITY, Reject("")),
        ("neg_inf", f32::NEG_INFINITY, Reject("")),
        ("1e30", 1e30, Reject("")),
        ("neg_1e30", -1e30, Reject("")),
        ("1e16", 1e16, Reject("")),
        ("f32_max", f32::MAX, Reject("")),
        ("1e12", 1e12, MayAccept),
        ("subnormal", 1e-40, MayAccept),
    ] {
        c.tri(&format!("position_{name}"), "values", expect.clone(), |d| put(d, POSITIONS + 4, v));
        let uv_expect = if matches!(name, "nan" | "inf" | "neg_inf") { Reject("") } else { MayAccept };
        c.tri(&format!("uv_{name}"), "values", uv_expect, |d| put(d, UVS + 4, v));
    }
    c.tri("positions_all_equal", "values", MayAccept, |d| {
        for i in 0..9 {
            put(d, POSITIONS + 4 * i, 0.5);
        }
    });
    for (name, v) in [("nan", f32::NAN), ("zero", 0.0), ("huge", 1e30)] {
        let expect = if name == "nan" { Reject("") } else { MayAccept };
        c.tri(&format!("normal_{name}"), "values", expect, |d| {
            let mut n = f32s(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
            n[4..8].copy_from_slice(&v.to_le_bytes());
            let a = append_accessor(d, &n, json!({"componentType": 5126, "count": 3, "type": "VEC3"}));
            d.json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(a);
        });
    }
    c.tri("color_nan", "values", Reject(""), |d| {
        let a = append_accessor(
            d,
            &f32s(&[f32::NAN, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]),
            json!({"componentType": 5126, "count": 3, "type": "VEC4"}),
        );
        d.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(a);
    });
    c.tri("tangent_inf", "values", Reject(""), |d| {
        let a = append_accessor(
            d,
            &f32s(&[f32::INFINITY, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0]),
            json!({"componentType": 5126, "count": 3, "type": "VEC4"}),
        );
        d.json["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = json!(a);
    });
    // Numbers in the JSON too large for an f32 read as infinity.
    for (name, pointer, v) in [
        ("translation_overflow", "/nodes/0/translation", "[1e39, 0, 0]"),
        ("translation_1e30", "/nodes/0/translation", "[1e30, 0, 0]"),
        ("scale_1e30", "/nodes/0/scale", "[1e30, 1e30, 1e30]"),
        ("scale_overflow", "/nodes/0/scale", "[1e39, 1, 1]"),
        ("matrix_overflow", "/nodes/0/matrix", "[1e39, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]"),
        ("rotation_overflow", "/nodes/0/rotation", "[1e39, 0, 0, 1]"),
        ("base_color_overflow", "/materials", "[{\"pbrMetallicRoughness\": {\"baseColorFactor\": [1e39, 1, 1, 1]}}]"),
        ("emissive_overflow", "/materials", "[{\"emissiveFactor\": [1e39, 0, 0]}]"),
        ("metallic_overflow", "/materials", "[{\"pbrMetallicRoughness\": {\"metallicFactor\": 1e39}}]"),
        ("alpha_cutoff_overflow", "/materials", "[{\"alphaMode\": \"MASK\", \"alphaCutoff\": 1e39}]"),
        ("emissive_strength_overflow", "/materials", "[{\"emissiveFactor\": [1, 1, 1], \"extensions\": {\"KHR_materials_emissive_strength\": {\"emissiveStrength\": 1e39}}}]"),
        ("texture_transform_overflow", "/materials", "[{\"pbrMetallicRoughness\": {\"baseColorTexture\": {\"index\": 0, \"extensions\": {\"KHR_texture_transform\": {\"offset\": [1e39, 0]}}}}}]"),
    ] {
        let mut d = triangle();
        if pointer == "/materials" {
            d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
            if name.starts_with("texture") {
                textured_view(&mut d, &png(2, 2, &[255; 16]), "image/png");
                d.json["extensionsUsed"] = json!(["KHR_texture_transform"]);
            }
            if name.starts_with("emissive_strength") {
                d.json["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
            }
        }
        set(&mut d.json, pointer, json!("@@"));
        let text = serde_json::to_string(&d.json).unwrap().replace("\"@@\"", v);
        let mut f = d.clone();
        f.json = json!(null);
        let bytes = glb_raw(text.as_bytes(), &d.bin);
        c.push(format!("json_{name}"), "values", Reject(""), "scene.glb", vec![("scene.glb".into(), bytes)], &f);
    }
    c.tri("scale_zero", "values", MayAccept, |d| d.json["nodes"][0]["scale"] = json!([0, 0, 0]));
    c.tri("scale_negative", "values", MayAccept, |d| d.json["nodes"][0]["scale"] = json!([-1, 1, 1]));
    c.tri("rotation_zero", "values", Reject("rotation"), |d| d.json["nodes"][0]["rotation"] = json!([0, 0, 0, 0]));
    c.tri("rotation_not_unit", "values", Reject("rotation"), |d| d.json["nodes"][0]["rotation"] = json!([0, 0, 0, 0.5]));
    c.tri("rotation_component_out_of_range", "values", Reject(""), |d| d.json["nodes"][0]["rotation"] = json!([0, 0, 0, 2]));
    c.tri("matrix_zero", "values", MayAccept, |d| d.json["nodes"][0]["matrix"] = json!(vec![0; 16]));
    c.tri("matrix_projective", "values", MayAccept, |d| {
        d.json["nodes"][0]["matrix"] = json!([1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1])
    });
    c.tri("matrix_and_trs", "values", Reject("matrix"), |d| {
        d.json["nodes"][0]["matrix"] = json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
        d.json["nodes"][0]["translation"] = json!([1, 0, 0]);
    });
    c.tri("material_factors_negative", "values", Reject(""), |d| {
        d.json["materials"] = json!([{"pbrMetallicRoughness": {"baseColorFactor": [-1, 0.5, 0.5, 1]}, "emissiveFactor": [-1, 0, 0]}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("material_factors_above_one", "values", Reject(""), |d| {
        d.json["materials"] = json!([{"pbrMetallicRoughness": {"baseColorFactor": [2, 0.5, 0.5, 1]}, "emissiveFactor": [5, 0, 0]}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("alpha_cutoff_negative", "values", Reject("alphaCutoff"), |d| {
        d.json["materials"] = json!([{"alphaMode": "MASK", "alphaCutoff": -1}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("alpha_mode_unknown", "values", Reject(""), |d| {
        d.json["materials"] = json!([{"alphaMode": "CUTOUT"}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("emissive_strength_negative", "values", Reject("emissiveStrength"), |d| {
        d.json["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
        d.json["materials"] =
            json!([{"emissiveFactor": [1, 1, 1], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": -4}}}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    c.tri("emissive_strength_huge", "values", MayAccept, |d| {
        d.json["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
        d.json["materials"] =
            json!([{"emissiveFactor": [1, 1, 1], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 1e30}}}]);
        d.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
}

fn hierarchy(c: &mut Corpus) {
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

fn skins(c: &mut Corpus) {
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
        let a = append_accessor(
            d,
            &f32s(&[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            json!({"componentType": 5126, "count": 3, "type": "VEC4"}),
        );
        d.json["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(a);
    });
    c.skin("skin_joints_float_huge", "skins", Reject("does not allow"), |d| {
        let a = append_accessor(
            d,
            &f32s(&[1e30, 0.0, 0.0, 0.0, -5.0, 1.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0]),
            json!({"componentType": 5126, "count": 3, "type": "VEC4"}),
        );
        d.json["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(a);
    });
    c.skin("skin_joints_count_short", "skins", Reject(""), |d| d.json["accessors"][3]["count"] = json!(2));
    c.skin("skin_joints_vec2", "skins", Reject(""), |d| d.json["accessors"][3]["type"] = json!("VEC2"));
    c.skin("skin_joints_normalized", "skins", Reject("does not allow"), |d| d.json["accessors"][3]["normalized"] = json!(true));
    c.skin("skin_weights_as_unnormalized_bytes", "skins", Reject("does not allow"), |d| {
        let a = append_accessor(d, &[255, 0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0], json!({"componentType": 5121, "count": 3, "type": "VEC4"}));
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

fn animations(c: &mut Corpus) {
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
        let a = append_accessor(
            d,
            &[0i16, 0, 0, 32767, 0, 0, 23170, 23170].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>(),
            json!({"componentType": 5122, "normalized": true, "count": 2, "type": "VEC4"}),
        );
        set(&mut d.json, &format!("{sm}/output"), json!(a));
    });
    c.skin("anim_translation_huge", "animations", MayAccept, |d| {
        let a = append_accessor(d, &f32s(&[0.0, 0.0, 0.0, 1e30, 0.0, 0.0]), json!({"componentType": 5126, "count": 2, "type": "VEC3"}));
        set(&mut d.json, &format!("{sm}/output"), json!(a));
        set(&mut d.json, &format!("{ch}/target/path"), json!("translation"));
    });
    c.skin("anim_scale_zero", "animations", MayAccept, |d| {
        let a = append_accessor(d, &f32s(&[0.0; 6]), json!({"componentType": 5126, "count": 2, "type": "VEC3"}));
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
        let ta = append_accessor(d, &f32s(&t), json!({"componentType": 5126, "count": n, "type": "SCALAR", "min": [0], "max": [t[n - 1]]}));
        let ra = append_accessor(d, &f32s(&r), json!({"componentType": 5126, "count": n, "type": "VEC4"}));
        set(&mut d.json, &format!("{sm}/input"), json!(ta));
        set(&mut d.json, &format!("{sm}/output"), json!(ra));
    });
}

fn images(c: &mut Corpus) {
    let good = png(2, 2, &[255; 16]);
    c.tri("image_neither_uri_nor_view", "images", Reject("neither"), |d| textured(d, json!({"mimeType": "image/png"})));
    c.tri("image_both_uri_and_view", "images", Reject(""), |d| {
        let v = append_view(d, &good);
        textured(d, json!({"bufferView": v, "mimeType": "image/png", "uri": "tex.png"}));
    });
    c.tri("image_view_without_mime", "images", Reject("mimeType"), |d| {
        let v = append_view(d, &good);
        textured(d, json!({"bufferView": v}));
    });
    c.tri("image_mime_gif_with_png_data", "images", MayAccept, |d| textured_view(d, &good, "image/gif"));
    c.tri("image_mime_jpeg_with_png_data", "images", MayAccept, |d| textured_view(d, &good, "image/jpeg"));
    c.tri("image_mime_html", "images", MayAccept, |d| textured_view(d, &good, "text/html"));
    c.tri("image_view_out_of_range", "images", Reject(""), |d| textured(d, json!({"bufferView": 99, "mimeType": "image/png"})));
    c.tri("image_view_with_stride", "images", MayAccept, |d| {
        textured_view(d, &good, "image/png");
        let v = d.json["images"][0]["bufferView"].as_u64().unwrap() as usize;
        d.json["bufferViews"][v]["byteStride"] = json!(4);
    });
    c.tri("image_unused_corrupt", "images", Reject(""), |d| {
        let v = append_view(d, b"definitely not an image");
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
    c.tri("image_data_uri_bad_base64", "images", Reject("base64"), |d| textured(d, json!({"uri": "data:image/png;base64,%%%%"})));
    c.tri("image_data_uri_not_base64", "images", Reject(""), |d| textured(d, json!({"uri": "data:image/png,rawbytes"})));
    c.tri("image_data_uri_no_comma", "images", Reject(""), |d| textured(d, json!({"uri": "data:image/png;base64"})));
    c.tri("image_data_uri_valid", "images", MayAccept, |d| {
        textured(d, json!({"uri": format!("data:image/png;base64,{}", base64_encode(&good))}))
    });
    c.tri_gltf("image_uri_empty", "images", Reject(""), |d| textured(d, json!({"uri": ""})));
    c.tri_gltf("image_uri_folder", "images", Reject(""), |d| {
        textured(d, json!({"uri": "sub"}));
        d.files.push(("sub/x".into(), b"x".to_vec()));
    });
}

/// Symbolic links: (link, target).
type Links<'a> = &'a [(&'a str, &'a str)];

fn uris(c: &mut Corpus) {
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
                textured(&mut d, json!({"uri": uri}));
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
            d.symlinks = ls.iter().map(|(l, t)| (l.replace("EXT", ext), t.replace("EXT", ext))).collect();
            let uri = uri.replace("EXT", ext);
            if what == "buffer" {
                d.json["buffers"][0]["uri"] = json!(uri);
            } else {
                textured(&mut d, json!({"uri": uri}));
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
        d.symlinks.push(("alias.bin".into(), "scene.bin".into()));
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

fn textures_and_materials(c: &mut Corpus) {
    let good = png(2, 2, &[255; 16]);
    c.tri("texture_texcoord_1_missing", "textures", Reject("TEXCOORD_1"), |d| {
        textured_view(d, &good, "image/png");
        d.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(1);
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

fn extensions(c: &mut Corpus) {
    for ext in ["EXT_kiln_made_up", "KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_texture_basisu", "KHR_materials_variants"]
    {
        c.tri(&format!("ext_required_{ext}"), "extensions", Reject("requires the glTF extension"), |d| {
            d.json["extensionsUsed"] = json!([ext]);
            d.json["extensionsRequired"] = json!([ext]);
        });
    }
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

fn lights(c: &mut Corpus) {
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

fn cameras(c: &mut Corpus) {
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

fn buffers(c: &mut Corpus) {
    c.tri("buffer_longer_than_bin_chunk", "buffers", Reject("declares 1000 bytes"), |d| d.json["buffers"][0]["byteLength"] = json!(1000));
    c.tri_gltf("buffer_longer_than_file", "buffers", Reject("declares 1000 bytes"), |d| d.json["buffers"][0]["byteLength"] = json!(1000));
    c.tri("buffer_length_zero", "buffers", Reject(""), |d| d.json["buffers"][0]["byteLength"] = json!(0));
    c.tri("buffer_length_u64_max", "buffers", Reject(""), |d| d.json["buffers"][0]["byteLength"] = json!(u64::MAX));
    c.tri("buffer_shorter_than_chunk", "buffers", MayAccept, |d| {
        d.bin.extend([0u8; 16]);
    });
    c.tri_gltf("buffer_shorter_than_file", "buffers", MayAccept, |d| d.bin.extend([7u8; 100]));
    c.tri_gltf("buffer_without_uri_in_gltf", "buffers", Reject("binary chunk"), |d| {
        d.json["buffers"][0]["uri"] = json!("@@remove");
    });
    c.tri("buffer_second_without_uri_in_glb", "buffers", Reject("buffers[1]"), |d| {
        d.json["buffers"].as_array_mut().unwrap().push(json!({"byteLength": 4}));
    });
    c.tri("buffer_second_used_without_uri", "buffers", Reject(""), |d| {
        d.json["buffers"].as_array_mut().unwrap().push(json!({"byteLength": 66}));
        d.json["bufferViews"][0]["buffer"] = json!(1);
    });
    c.tri_gltf("buffer_file_missing", "buffers", Reject("missing.bin"), |d| d.json["buffers"][0]["uri"] = json!("missing.bin"));
    c.tri_gltf("buffer_data_uri_short", "buffers", Reject(""), |d| {
        d.json["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{}", base64_encode(&d.bin[..30])));
    });
    c.tri_gltf("buffer_data_uri_not_base64", "buffers", Reject(""), |d| {
        d.json["buffers"][0]["uri"] = json!("data:application/octet-stream,abc")
    });
    c.tri_gltf("buffer_data_uri_bad_base64", "buffers", Reject("base64"), |d| {
        d.json["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@")
    });
    c.tri_gltf("buffer_data_uri_other_mime", "buffers", MayAccept, |d| {
        d.json["buffers"][0]["uri"] = json!(format!("data:application/gltf-buffer;base64,{}", base64_encode(&triangle_bin())));
    });
    c.tri_gltf("buffer_data_uri_uppercase_scheme", "buffers", MayAccept, |d| {
        d.json["buffers"][0]["uri"] = json!(format!("DATA:application/octet-stream;base64,{}", base64_encode(&triangle_bin())));
    });
    c.tri("buffer_unused_missing_file", "buffers", Reject(""), |d| {
        d.json["buffers"].as_array_mut().unwrap().push(json!({"byteLength": 4, "uri": "nowhere.bin"}));
    });
    c.tri("buffers_none_but_views", "buffers", Reject(""), |d| d.json["buffers"] = json!([]));
    c.tri("views_none_but_accessors", "buffers", Reject(""), |d| d.json["bufferViews"] = json!([]));
    c.tri("accessors_none_but_mesh", "buffers", Reject(""), |d| d.json["accessors"] = json!([]));
}

fn empty_scenes(c: &mut Corpus) {
    c.bytes("empty_file", "empty", Reject("empty"), "scene.gltf", Vec::new());
    c.bytes("empty_glb", "empty", Reject(""), "scene.glb", Vec::new());
    c.bytes("asset_only", "empty", MayAccept, "scene.gltf", b"{\"asset\": {\"version\": \"2.0\"}}".to_vec());
    c.tri("no_scenes", "empty", MayAccept, |d| {
        remove(&mut d.json, "/scene");
        remove(&mut d.json, "/scenes");
    });
    c.tri("scenes_empty_array", "empty", MayAccept, |d| {
        remove(&mut d.json, "/scene");
        d.json["scenes"] = json!([]);
    });
    c.tri("scene_without_nodes", "empty", MayAccept, |d| d.json["scenes"] = json!([{}]));
    c.tri("scene_nodes_empty", "empty", MayAccept, |d| d.json["scenes"] = json!([{"nodes": []}]));
    c.tri("second_scene_default", "empty", MayAccept, |d| {
        d.json["scenes"] = json!([{"nodes": [0]}, {"nodes": []}]);
        d.json["scene"] = json!(1);
    });
    c.tri("nodes_without_meshes", "empty", MayAccept, |d| {
        d.json["nodes"] = json!([{}]);
    });
    c.tri("mesh_primitives_empty", "empty", Reject("primitives"), |d| d.json["meshes"][0]["primitives"] = json!([]));
    c.tri("primitive_attributes_empty", "empty", Reject(""), |d| d.json["meshes"][0]["primitives"][0]["attributes"] = json!({}));
    c.tri("primitive_without_position", "empty", MayAccept, |d| {
        d.json["meshes"][0]["primitives"][0]["attributes"] = json!({"TEXCOORD_0": 1});
    });
    c.tri("scene_only_a_light", "empty", MayAccept, |d| {
        with_light(d, json!({"type": "point"}));
        d.json["scenes"][0]["nodes"] = json!([1]);
    });
    c.tri("scene_only_a_camera", "empty", MayAccept, |d| {
        with_camera(d, json!({"type": "perspective", "perspective": {"yfov": 1, "znear": 0.1}}));
        d.json["scenes"][0]["nodes"] = json!([1]);
    });
}

fn versions(c: &mut Corpus) {
    for (name, asset, expect) in [
        ("version_1_0", json!({"version": "1.0"}), Reject("version")),
        ("version_3_0", json!({"version": "3.0"}), Reject("version")),
        ("version_2", json!({"version": "2"}), Reject("version")),
        ("version_2_0_0", json!({"version": "2.0.0"}), Reject("version")),
        ("version_empty", json!({"version": ""}), Reject("version")),
        ("version_v2", json!({"version": "v2.0"}), Reject("version")),
        ("version_huge", json!({"version": "99999999999999999999.0"}), Reject("version")),
        ("version_missing", json!({}), Reject("")),
        ("version_2_1", json!({"version": "2.1"}), MayAccept),
        ("version_2_99", json!({"version": "2.99"}), MayAccept),
        ("min_version_2_0", json!({"version": "2.0", "minVersion": "2.0"}), MayAccept),
        ("min_version_2_1", json!({"version": "2.1", "minVersion": "2.1"}), Reject("minVersion")),
        ("min_version_3_0", json!({"version": "2.0", "minVersion": "3.0"}), Reject("minVersion")),
        ("min_version_above_version", json!({"version": "2.0", "minVersion": "2.5"}), Reject("minVersion")),
        ("min_version_garbage", json!({"version": "2.0", "minVersion": "latest"}), Reject("minVersion")),
        ("min_version_number", json!({"version": "2.0", "minVersion": 2.0}), Reject("")),
    ] {
        c.tri(&format!("asset_{name}"), "versions", expect, |d| d.json["asset"] = asset.clone());
    }
}

// ---------------------------------------------------------------------------------------------
// Mutations of the real assets

/// A real asset as a document: its JSON, its binary buffer, and the files beside it.
fn real(rel: &str, texels_per_unit: f32) -> Doc {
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
    Doc { json, bin, files, symlinks: Vec::new(), texels_per_unit }
}

fn percent_decoded(s: &str) -> String {
    s.replace("%20", " ")
}

fn write_real(c: &mut Corpus, name: String, category: &'static str, expect: Expect, d: &Doc, glb_form: bool) {
    if glb_form {
        let bytes = glb(&d.json, &d.bin);
        c.push(name, category, expect, "scene.glb", vec![("scene.glb".into(), bytes)], d);
    } else {
        let bytes = serde_json::to_vec_pretty(&d.json).unwrap();
        c.push(name, category, expect, "scene.gltf", vec![("scene.gltf".into(), bytes)], d);
    }
}

fn real_assets(c: &mut Corpus) {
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

// ---------------------------------------------------------------------------------------------
// Writing

/// Writes the corpus under `root` (emptied first): the secret files and one folder per case.
/// Returns each case's folder.
pub fn write_corpus(root: &Path, cases: &[Case]) -> std::io::Result<Vec<PathBuf>> {
    let _ = std::fs::remove_dir_all(root);
    std::fs::create_dir_all(root.join("cases"))?;
    for dir in [root.to_path_buf(), root.join("cases")] {
        std::fs::write(dir.join("secret.bin"), secret_bin())?;
        std::fs::write(dir.join("secret.png"), secret_png())?;
    }
    let abs = root.join("cases").canonicalize()?;
    let mut dirs = Vec::new();
    for case in cases {
        let dir = root.join("cases").join(&case.name);
        std::fs::create_dir_all(&dir)?;
        for (name, bytes) in &case.files {
            let path = dir.join(name);
            std::fs::create_dir_all(path.parent().unwrap())?;
            // Absolute URIs aimed at the secret need the corpus's real location.
            let bytes = if name == &case.main && contains(bytes, b"@ABS@") {
                let text = String::from_utf8_lossy(bytes).replace("@ABS@", &format!("{}/", abs.display()));
                text.into_bytes()
            } else if name == &case.main && contains(bytes, b"\"@@remove\"") {
                let mut v: Value = serde_json::from_slice(bytes).unwrap();
                v["buffers"][0].as_object_mut().unwrap().remove("uri");
                serde_json::to_vec_pretty(&v).unwrap()
            } else {
                bytes.clone()
            };
            std::fs::write(path, bytes)?;
        }
        #[cfg(unix)]
        for (link, target) in &case.symlinks {
            let path = dir.join(link);
            std::fs::create_dir_all(path.parent().unwrap())?;
            std::os::unix::fs::symlink(target, path)?;
        }
        dirs.push(dir);
    }
    Ok(dirs)
}

/// Does `hay` contain `needle`?
pub fn contains(hay: &[u8], needle: &[u8]) -> bool {
    !needle.is_empty() && hay.windows(needle.len()).any(|w| w == needle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_corpus_is_large_named_and_deterministic() {
        let a = corpus();
        let b = corpus();
        assert!(a.len() >= 300, "only {} cases", a.len());
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.name, y.name);
            assert_eq!(x.files.len(), y.files.len());
            for (f, g) in x.files.iter().zip(&y.files) {
                assert!(f == g, "{}: {} differs between two generations", x.name, f.0);
            }
        }
        let rejects = a.iter().filter(|c| matches!(c.expect, Expect::Reject(_))).count();
        assert!(rejects > a.len() / 2, "{rejects} must-reject cases of {}", a.len());
    }

    #[test]
    fn secrets_hold_the_marker_and_decode() {
        assert!(contains(&secret_bin(), SECRET_MARKER));
        let png = secret_png();
        assert!(contains(&png, SECRET_MARKER));
        assert_eq!(image::load_from_memory(&png).unwrap().width(), 2);
        assert_eq!(image::load_from_memory(&png_claiming(3, 4)).map(|i| i.width()).unwrap_or(3), 3);
    }
}
