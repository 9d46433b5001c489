//! The builders the categories share: the triangle as a [`Doc`], images with lying headers,
//! the secret files, and edits at JSON pointers.

use crate::gltf::{GltfBuilder, GltfWith};
use serde_json::{json, Value};

pub(super) use crate::gltf::{
    f32s, fix_glb_length, glb, glb_chunk, glb_of_chunks, glb_raw, pad4, png, split_glb, triangle_bin, GLB_BIN, GLB_JSON,
    TRIANGLE_INDICES as INDICES, TRIANGLE_POSITIONS as POSITIONS, TRIANGLE_UVS as UVS,
};

/// A document before it is written: the glTF (JSON, buffer, files beside it) and what the
/// corpus adds to it.
pub(super) type Doc = GltfWith<Extra>;

/// What a case adds to its document.
#[derive(Clone)]
pub(super) struct Extra {
    /// Symbolic links to create: (link, target).
    pub(super) symlinks: Vec<(String, String)>,
    /// A lightmap density that gives the scene a small bake.
    pub(super) texels_per_unit: f32,
}

/// The triangle of [`GltfBuilder::triangle`], as the corpus's generator.
pub(super) fn triangle() -> Doc {
    let mut gltf = GltfBuilder::triangle();
    gltf.json["asset"]["generator"] = json!("kiln hostile corpus");
    Doc { gltf, extra: Extra { symlinks: Vec::new(), texels_per_unit: 32.0 } }
}

/// The triangle textured from `tex.png` beside it.
pub(super) fn textured_file(d: &mut Doc, bytes: Vec<u8>) {
    d.textured(json!({"uri": "tex.png"}));
    d.files.push(("tex.png".into(), bytes));
}

/// The triangle textured from an image in a buffer view.
pub(super) fn textured_view(d: &mut Doc, bytes: &[u8], mime: &str) {
    let view = d.view(bytes);
    d.textured(json!({"bufferView": view, "mimeType": mime}));
}

/// A static floor under the triangle (so a bake has static geometry even when the triangle
/// is skinned): mesh 1 on a new root node.
pub(super) fn with_floor(d: &mut Doc) {
    let pos = d.accessor(
        &f32s(&[-1.0, -0.5, -1.0, -1.0, -0.5, 1.0, 1.0, -0.5, 1.0, 1.0, -0.5, -1.0]),
        json!({"componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -0.5, -1], "max": [1, -0.5, 1]}),
    );
    let idx = d.accessor(
        &[0u16, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<_>>(),
        json!({"componentType": 5123, "count": 6, "type": "SCALAR"}),
    );
    d.json["meshes"].as_array_mut().unwrap().push(json!({"primitives": [{"attributes": {"POSITION": pos}, "indices": idx}]}));
    let meshes = d.json["meshes"].as_array().unwrap().len() - 1;
    with_root_node(d, json!({"mesh": meshes}));
}

pub(super) fn with_light(d: &mut Doc, light: Value) {
    d.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    d.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [light]}});
    with_root_node(d, json!({"translation": [0.3, 0.3, 2.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}));
}

pub(super) fn with_camera(d: &mut Doc, camera: Value) {
    d.json["cameras"] = json!([camera]);
    with_root_node(d, json!({"translation": [0.3, 0.3, 3.0], "camera": 0}));
}

/// Appends `node` to the nodes and to scene 0's roots.
fn with_root_node(d: &mut Doc, node: Value) {
    let nodes = d.json["nodes"].as_array_mut().unwrap();
    nodes.push(node);
    let n = nodes.len() - 1;
    d.json["scenes"][0]["nodes"].as_array_mut().unwrap().push(json!(n));
}

/// Sets the value at a JSON pointer, creating objects on the way.
pub(super) fn set(v: &mut Value, pointer: &str, value: Value) {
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

pub(super) fn remove(v: &mut Value, pointer: &str) {
    let (parent, key) = pointer.rsplit_once('/').unwrap();
    let p = if parent.is_empty() { Some(v) } else { v.pointer_mut(parent) };
    if let Some(p) = p {
        if let Some(o) = p.as_object_mut() {
            o.remove(key);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Images and other files

pub(super) fn jpeg() -> Vec<u8> {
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
pub(super) fn png_claiming(width: u32, height: u32) -> Vec<u8> {
    let mut b = png(2, 2, &[200; 16]);
    b[16..20].copy_from_slice(&width.to_be_bytes());
    b[20..24].copy_from_slice(&height.to_be_bytes());
    let crc = crc32(&b[12..29]);
    b[29..33].copy_from_slice(&crc.to_be_bytes());
    b
}

/// A JPEG whose SOF0 claims `width x height`.
pub(super) fn jpeg_claiming(width: u16, height: u16) -> Vec<u8> {
    let mut b = jpeg();
    if let Some(i) = b.windows(2).position(|w| w == [0xFF, 0xC0]) {
        b[i + 5..i + 7].copy_from_slice(&height.to_be_bytes());
        b[i + 7..i + 9].copy_from_slice(&width.to_be_bytes());
    }
    b
}

pub(super) fn base64_encode(b: &[u8]) -> String {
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

/// Bytes inside the secret files beside the corpus. A run that reads one and copies it into
/// its output (`kiln bake` embeds buffers and images) puts these bytes there.
pub const SECRET_MARKER: &[u8] = b"KILN-SECRET-5f1e0c9a-do-not-read";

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
