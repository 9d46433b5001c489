//! The one glTF builder of kiln's tests: a document's JSON, its one binary buffer and the
//! files beside it, written as `.gltf` + `.bin` or as a GLB container.
//!
//! Two ways in: [`GltfBuilder::default`] (an empty document, typed accessors appended with
//! [`GltfBuilder::floats`] and the like, then [`GltfBuilder::write`]), and
//! [`GltfBuilder::triangle`] (a small valid document that bad-input tests and the hostile
//! corpus mutate, byte by byte where they must).

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// GLB chunk type of the JSON chunk (`JSON`).
pub const GLB_JSON: u32 = 0x4E4F_534A;
/// GLB chunk type of the binary chunk (`BIN\0`).
pub const GLB_BIN: u32 = 0x004E_4942;

/// Byte offset of the positions (3 x vec3 f32) in [`GltfBuilder::triangle`]'s buffer.
pub const TRIANGLE_POSITIONS: usize = 0;
/// Byte offset of the texture coordinates (3 x vec2 f32) in the triangle's buffer.
pub const TRIANGLE_UVS: usize = 36;
/// Byte offset of the indices (3 x u16) in the triangle's buffer.
pub const TRIANGLE_INDICES: usize = 60;

/// A glTF document before it is written.
#[derive(Clone)]
pub struct GltfBuilder {
    /// The document's JSON.
    pub json: Value,
    /// The bytes of buffer 0 (the GLB's BIN chunk, or the `.bin` file).
    pub bin: Vec<u8>,
    /// Other files of the document (images, ...), relative to its folder.
    pub files: Vec<(String, Vec<u8>)>,
}

impl Default for GltfBuilder {
    fn default() -> Self {
        Self { json: json!({"asset": {"version": "2.0", "generator": "kiln tests"}}), bin: Vec::new(), files: Vec::new() }
    }
}

/// A [`GltfBuilder`] with what a test keeps beside it (`extra`: symbolic links, an edit of the
/// written bytes, ...), the builder's fields and methods reached through it.
#[derive(Clone)]
pub struct GltfWith<T> {
    /// The document.
    pub gltf: GltfBuilder,
    /// What the test adds.
    pub extra: T,
}

impl<T> std::ops::Deref for GltfWith<T> {
    type Target = GltfBuilder;
    fn deref(&self) -> &GltfBuilder {
        &self.gltf
    }
}

impl<T> std::ops::DerefMut for GltfWith<T> {
    fn deref_mut(&mut self) -> &mut GltfBuilder {
        &mut self.gltf
    }
}

/// Byte offsets in the buffer of the parts [`GltfBuilder::skinned`] adds.
#[derive(Clone, Copy, Debug)]
pub struct SkinParts {
    /// JOINTS_0: u8 VEC4 per vertex.
    pub joints: usize,
    /// WEIGHTS_0: f32 VEC4 per vertex.
    pub weights: usize,
    /// The clip's keyframe times: f32 [0, 1].
    pub times: usize,
    /// The clip's rotations: two f32 quaternions (x, y, z, w).
    pub rotations: usize,
}

impl GltfBuilder {
    /// One triangle, (0,0,0) (1,0,0) (0,1,0), with texture coordinates and u16 indices in one
    /// 66-byte buffer (see [`TRIANGLE_POSITIONS`] and its neighbours), on the scene's one node.
    /// Buffer 0 has no `uri`: it is a GLB's BIN chunk until one is given.
    pub fn triangle() -> Self {
        let json = json!({
            "asset": {"version": "2.0", "generator": "kiln tests"},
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
                {"buffer": 0, "byteOffset": TRIANGLE_POSITIONS, "byteLength": 36},
                {"buffer": 0, "byteOffset": TRIANGLE_UVS, "byteLength": 24},
                {"buffer": 0, "byteOffset": TRIANGLE_INDICES, "byteLength": 6}
            ],
            "buffers": [{"byteLength": 66}]
        });
        Self { json, bin: triangle_bin(), files: Vec::new() }
    }

    /// Appends `value` to the top-level array `key` (created if absent); returns its index.
    pub fn push(&mut self, key: &str, value: Value) -> usize {
        let arr = self.json.as_object_mut().unwrap().entry(key).or_insert_with(|| json!([]));
        let arr = arr.as_array_mut().unwrap();
        arr.push(value);
        arr.len() - 1
    }

    /// Appends bytes to the buffer (4-aligned) in a new bufferView; returns the view's index.
    /// A declared buffer 0 has its `byteLength` kept up to date.
    pub fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let view = self.push("bufferViews", json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()}));
        self.bin.extend_from_slice(bytes);
        if let Some(buffer) = self.json.pointer_mut("/buffers/0") {
            buffer["byteLength"] = json!(self.bin.len());
        }
        view
    }

    /// Appends `accessor` (its `bufferView` set to a new view of `bytes`); returns its index.
    pub fn accessor(&mut self, bytes: &[u8], mut accessor: Value) -> usize {
        accessor["bufferView"] = json!(self.view(bytes));
        self.push("accessors", accessor)
    }

    /// Float accessor of `n` components per element (POSITION gets min/max, as glTF requires).
    pub fn floats(&mut self, data: &[f32], n: usize) -> usize {
        let ty = ["SCALAR", "VEC2", "VEC3", "VEC4"][n - 1];
        let mut accessor = json!({"componentType": 5126, "count": data.len() / n, "type": ty});
        if n == 3 {
            let (mut lo, mut hi) = (vec![f32::INFINITY; 3], vec![f32::NEG_INFINITY; 3]);
            for c in data.chunks_exact(3) {
                for k in 0..3 {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            accessor["min"] = lo.into();
            accessor["max"] = hi.into();
        }
        self.accessor(&f32s(data), accessor)
    }

    /// u8 index accessor.
    pub fn indices_u8(&mut self, data: &[u8]) -> usize {
        self.accessor(data, json!({"componentType": 5121, "count": data.len(), "type": "SCALAR"}))
    }

    /// u16 index accessor.
    pub fn indices_u16(&mut self, data: &[u16]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|i| i.to_le_bytes()).collect();
        self.accessor(&bytes, json!({"componentType": 5123, "count": data.len(), "type": "SCALAR"}))
    }

    /// u32 index accessor.
    pub fn indices_u32(&mut self, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|i| i.to_le_bytes()).collect();
        self.accessor(&bytes, json!({"componentType": 5125, "count": data.len(), "type": "SCALAR"}))
    }

    /// Gives mesh 0's first primitive material 0, whose base colour texture is `image` (the
    /// document's only image, texture and material).
    pub fn textured(&mut self, image: Value) {
        self.json["images"] = json!([image]);
        self.json["textures"] = json!([{"source": 0}]);
        self.json["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}}]);
        self.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    }

    /// Skins the [`triangle`](Self::triangle): joint 0 (node 1) at the origin with joint 1
    /// (node 2) one unit up as its child, vertex 0 on joint 0, vertex 1 half on each, vertex 2
    /// on joint 1; inverse bind matrices for that pose; one clip "Bend" turning the root joint
    /// 90 degrees about Z (LINEAR). Accessors: 3 JOINTS_0, 4 WEIGHTS_0, 5 inverse binds,
    /// 6 times, 7 rotations.
    pub fn skinned(&mut self) -> SkinParts {
        let mut add = |bytes: &[u8], accessor: Value| {
            let a = self.accessor(bytes, accessor);
            let view = self.json["accessors"][a]["bufferView"].as_u64().unwrap() as usize;
            (a, self.json["bufferViews"][view]["byteOffset"].as_u64().unwrap() as usize)
        };
        let (joints, joints_at) = add(&[0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0], json!({"componentType": 5121, "count": 3, "type": "VEC4"}));
        let w = f32s(&[1.0, 0.0, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        let (weights, weights_at) = add(&w, json!({"componentType": 5126, "count": 3, "type": "VEC4"}));
        let mut ibm = glam::Mat4::IDENTITY.to_cols_array().to_vec();
        ibm.extend(glam::Mat4::from_translation(glam::Vec3::new(0.0, -1.0, 0.0)).to_cols_array());
        let (ibm, _) = add(&f32s(&ibm), json!({"componentType": 5126, "count": 2, "type": "MAT4"}));
        let (times, times_at) =
            add(&f32s(&[0.0, 1.0]), json!({"componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]}));
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let (rot, rotations_at) =
            add(&f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, h, h]), json!({"componentType": 5126, "count": 2, "type": "VEC4"}));
        let prim = &mut self.json["meshes"][0]["primitives"][0]["attributes"];
        prim["JOINTS_0"] = json!(joints);
        prim["WEIGHTS_0"] = json!(weights);
        self.json["nodes"] = json!([{"mesh": 0, "skin": 0}, {"children": [2]}, {"translation": [0, 1, 0]}]);
        self.json["scenes"][0]["nodes"] = json!([0, 1]);
        self.json["skins"] = json!([{"joints": [1, 2], "inverseBindMatrices": ibm, "skeleton": 1}]);
        self.json["animations"] = json!([{
            "name": "Bend",
            "samplers": [{"input": times, "output": rot, "interpolation": "LINEAR"}],
            "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]
        }]);
        SkinParts { joints: joints_at, weights: weights_at, times: times_at, rotations: rotations_at }
    }

    /// The document as one GLB: the JSON as it is, the buffer in the BIN chunk.
    pub fn glb(&self) -> Vec<u8> {
        glb(&self.json, &self.bin)
    }

    /// Writes `NAME.gltf`, `NAME.bin` (buffer 0, the only buffer) and the other files into
    /// `dir`; a document without `scenes` gets one holding every node without a parent.
    /// Returns the `.gltf`'s path.
    pub fn write(mut self, dir: &Path, name: &str) -> PathBuf {
        std::fs::write(dir.join(format!("{name}.bin")), &self.bin).unwrap();
        for (file, bytes) in &self.files {
            std::fs::write(dir.join(file), bytes).unwrap();
        }
        self.json["buffers"] = json!([{"uri": format!("{name}.bin"), "byteLength": self.bin.len()}]);
        if self.json.get("scenes").is_none() {
            let nodes = self.json["nodes"].as_array().cloned().unwrap_or_default();
            let children: Vec<u64> =
                nodes.iter().flat_map(|n| n["children"].as_array().cloned().unwrap_or_default()).filter_map(|c| c.as_u64()).collect();
            let roots: Vec<usize> = (0..nodes.len()).filter(|i| !children.contains(&(*i as u64))).collect();
            self.json["scenes"] = json!([{"nodes": roots}]);
            self.json["scene"] = 0.into();
        }
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, serde_json::to_vec_pretty(&self.json).unwrap()).unwrap();
        path
    }
}

/// The triangle's buffer: positions, texture coordinates, indices (66 bytes).
pub fn triangle_bin() -> Vec<u8> {
    let mut bin = f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    bin.extend(f32s(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]));
    bin.extend([0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()));
    bin
}

/// Little-endian bytes of `v`.
pub fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A PNG of `width x height` RGBA8 pixels.
pub fn png(width: u32, height: u32, rgba: &[u8]) -> Vec<u8> {
    let image = image::RgbaImage::from_raw(width, height, rgba.to_vec()).expect("width x height RGBA8 pixels");
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write_to(&mut bytes, image::ImageFormat::Png).unwrap();
    bytes.into_inner()
}

/// `v` padded with `with` to a multiple of 4 bytes.
pub fn pad4(mut v: Vec<u8>, with: u8) -> Vec<u8> {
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

/// [`glb`] from the JSON chunk's text as it is (which need not parse).
pub fn glb_raw(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let json = pad4(json.to_vec(), b' ');
    let bin = pad4(bin.to_vec(), 0);
    if bin.is_empty() {
        glb_of_chunks(&[(GLB_JSON, &json)])
    } else {
        glb_of_chunks(&[(GLB_JSON, &json), (GLB_BIN, &bin)])
    }
}

/// A GLB header (version 2, its length right) followed by `chunks` (type, data) as given: no
/// padding, no check of their order or kinds.
pub fn glb_of_chunks(chunks: &[(u32, &[u8])]) -> Vec<u8> {
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend(0u32.to_le_bytes());
    for (kind, data) in chunks {
        out.extend(glb_chunk(*kind, data));
    }
    fix_glb_length(&mut out);
    out
}

/// One GLB chunk: length, type, data.
pub fn glb_chunk(kind: u32, data: &[u8]) -> Vec<u8> {
    let mut out = (data.len() as u32).to_le_bytes().to_vec();
    out.extend(kind.to_le_bytes());
    out.extend(data);
    out
}

/// Sets a GLB header's length field to the file's length.
pub fn fix_glb_length(b: &mut [u8]) {
    let n = b.len() as u32;
    b[8..12].copy_from_slice(&n.to_le_bytes());
}

/// The JSON and BIN chunks of a well-formed GLB file (the BIN empty where there is none).
pub fn split_glb(bytes: &[u8]) -> (Value, Vec<u8>) {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let json: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin = if bin_at + 8 <= bytes.len() { bytes[bin_at + 8..bin_at + 8 + word(bin_at)].to_vec() } else { Vec::new() };
    (json, bin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_glb_splits_back_into_its_json_and_buffer() {
        let mut g = GltfBuilder::triangle();
        g.skinned();
        let (json, bin) = split_glb(&g.glb());
        assert_eq!(json, g.json);
        assert_eq!(bin, pad4(g.bin.clone(), 0));
        assert_eq!(json["buffers"][0]["byteLength"], json!(g.bin.len()));
    }

    #[test]
    fn typed_accessors_are_aligned_and_bounded() {
        let mut g = GltfBuilder::default();
        let i = g.indices_u8(&[0, 1, 2]);
        let p = g.floats(&[0.0, 2.0, 0.0, 1.0, -1.0, 3.0], 3);
        assert_eq!((i, p), (0, 1));
        assert_eq!(g.json["bufferViews"][1]["byteOffset"], json!(4));
        assert_eq!(g.json["accessors"][1]["min"], json!([0.0, -1.0, 0.0]));
        assert_eq!(g.json["accessors"][1]["max"], json!([1.0, 2.0, 3.0]));
        assert!(g.json.get("buffers").is_none(), "the buffer is declared when written");
    }
}
