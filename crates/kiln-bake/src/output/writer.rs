//! The writer's state: the new BIN buffer and the document being rewritten, with the
//! bufferViews and accessors it adds, reuses and retires.

use super::format::{EXTENSION, FLOAT};
use super::glb::sniff_mime;
use super::json::{accessor_refs, arr, buffer_view_refs, index_of, obj, referenced};
use crate::error::BakeError;
use kiln_scene::LightmappedInstance;
use serde_json::{json, Value};
use std::collections::BTreeSet;

/// The name of accessors and bufferViews the writer retired: rewritten primitives left them
/// unused, and removing them would renumber every later one (which extensions kiln does not
/// know may name). A retired view is 64 zero bytes of BIN (enough for any one element); a
/// retired accessor is one element of a retired view. The next bake reuses them for new data.
pub(super) const RETIRED: &str = "KILN_lightmaps: unused";
const RETIRED_BYTES: usize = 64;

/// Whether `v` (an accessor or view) is one the writer retired.
pub(super) fn is_retired(v: &Value) -> bool {
    v.get("name").and_then(Value::as_str) == Some(RETIRED)
}

/// Puts `value` into the root array `key` of `doc`: into the lowest retired slot of `free`
/// when there is one (popped from the end), else at the end; returns its index.
fn put(doc: &mut Value, key: &str, free: &mut Vec<usize>, value: Value) -> usize {
    let all = arr(doc, key);
    match free.pop() {
        Some(i) => {
            all[i] = value;
            i
        }
        None => {
            all.push(value);
            all.len() - 1
        }
    }
}

/// A document being rewritten and the GLB BIN buffer it will point into.
pub(super) struct Writer {
    /// The new BIN buffer.
    pub bin: Vec<u8>,
    /// The document.
    pub doc: Value,
    /// Retired accessors and views free for new data.
    free_accessors: Vec<usize>,
    free_views: Vec<usize>,
    /// Views this writer filled (not to be copied from the input's buffers).
    new_views: BTreeSet<usize>,
}

impl Writer {
    /// Starts from the input's document; retired accessors and views of an earlier bake
    /// are free for new data.
    pub fn new(mut doc: Value) -> Self {
        // Retired accessors pin no view: `finish_retired` points them at one again.
        for a in doc.get_mut("accessors").and_then(Value::as_array_mut).into_iter().flatten() {
            if is_retired(a) {
                obj(a).remove("bufferView");
            }
        }
        let used_accessors = referenced(&mut doc, |d, f| accessor_refs(d, f));
        let used_views = referenced(&mut doc, |d, f| buffer_view_refs(d, f));
        let free = |doc: &Value, key: &str, used: &BTreeSet<usize>| -> Vec<usize> {
            let all = doc.get(key).and_then(Value::as_array).map_or(&[][..], Vec::as_slice);
            // Popped from the end: lowest index first.
            (0..all.len()).rev().filter(|i| is_retired(&all[*i]) && !used.contains(i)).collect()
        };
        let free_accessors = free(&doc, "accessors", &used_accessors);
        let free_views = free(&doc, "bufferViews", &used_views);
        Self { bin: Vec::new(), doc, free_accessors, free_views, new_views: BTreeSet::new() }
    }

    /// Appends `bytes` to BIN at an offset that is `residue` modulo 4.
    pub fn append(&mut self, bytes: &[u8], residue: usize) -> usize {
        while self.bin.len() % 4 != residue % 4 {
            self.bin.push(0);
        }
        let at = self.bin.len();
        self.bin.extend_from_slice(bytes);
        at
    }

    /// Appends a new bufferView holding `bytes` (4-byte aligned); returns its index.
    pub fn push_view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        let at = self.append(bytes, 0);
        let mut view = json!({"buffer": 0, "byteOffset": at, "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = t.into();
        }
        let i = put(&mut self.doc, "bufferViews", &mut self.free_views, view);
        self.new_views.insert(i);
        i
    }

    /// Adds an accessor, into a retired slot when there is one; returns its index.
    pub fn push_accessor(&mut self, accessor: Value) -> usize {
        put(&mut self.doc, "accessors", &mut self.free_accessors, accessor)
    }

    /// Retires the accessors in `candidates` that nothing names any more, and the views that
    /// only they used.
    pub fn retire_accessors(&mut self, candidates: BTreeSet<usize>) {
        let used = referenced(&mut self.doc, |d, f| accessor_refs(d, f));
        let mut views = BTreeSet::new();
        for i in candidates.difference(&used).copied() {
            let Some(a) = self.doc.get_mut("accessors").and_then(|a| a.get_mut(i)) else { continue };
            views.extend(index_of(a.get("bufferView")));
            for part in ["indices", "values"] {
                views.extend(index_of(a.pointer(&format!("/sparse/{part}/bufferView"))));
            }
            let component = a.get("componentType").cloned().unwrap_or(FLOAT.into());
            let ty = a.get("type").cloned().unwrap_or("SCALAR".into());
            *a = json!({"componentType": component, "count": 1, "type": ty, "name": RETIRED});
        }
        let used = referenced(&mut self.doc, |d, f| buffer_view_refs(d, f));
        for i in views.difference(&used).copied() {
            if let Some(v) = self.doc.get_mut("bufferViews").and_then(|v| v.get_mut(i)) {
                *v = json!({"buffer": 0, "byteOffset": 0, "byteLength": RETIRED_BYTES, "name": RETIRED});
            }
        }
    }

    /// Points every retired view at 64 zero bytes of BIN and every retired accessor at a
    /// retired view.
    pub fn finish_retired(&mut self) {
        let retired = |doc: &Value, key: &str| -> Vec<usize> {
            let all = doc.get(key).and_then(Value::as_array).map_or(&[][..], Vec::as_slice);
            (0..all.len()).filter(|&i| is_retired(&all[i])).collect()
        };
        let accessors = retired(&self.doc, "accessors");
        let mut views = retired(&self.doc, "bufferViews");
        if accessors.is_empty() && views.is_empty() {
            return;
        }
        let zeros = self.append(&[0; RETIRED_BYTES], 0);
        if views.is_empty() {
            let all = arr(&mut self.doc, "bufferViews");
            all.push(json!({"name": RETIRED}));
            views.push(all.len() - 1);
        }
        for &i in &views {
            self.doc["bufferViews"][i] = json!({"buffer": 0, "byteOffset": zeros, "byteLength": RETIRED_BYTES, "name": RETIRED});
        }
        for &i in &accessors {
            self.doc["accessors"][i]["bufferView"] = views[0].into();
        }
    }

    /// Adds a PNG image named `name`; returns its index.
    pub fn push_png(&mut self, png: Vec<u8>, name: &str) -> usize {
        let view = self.push_view(&png, None);
        let images = arr(&mut self.doc, "images");
        images.push(json!({"bufferView": view, "mimeType": "image/png", "name": name}));
        images.len() - 1
    }

    /// Copies the bytes of every view of the input (but retired ones) into BIN and re-points
    /// the view at buffer 0.
    pub fn copy_buffer_views(&mut self, buffers: &[Vec<u8>]) -> Result<(), BakeError> {
        let mut views = std::mem::take(arr(&mut self.doc, "bufferViews"));
        for (i, v) in views.iter_mut().enumerate() {
            if self.new_views.contains(&i) {
                continue;
            }
            if is_retired(v) {
                continue; // `finish_retired`
            }
            let problem = |problem: String| BakeError::BufferView { view: i, problem };
            let buffer = index_of(v.get("buffer")).ok_or_else(|| problem("has no buffer".into()))?;
            let offset = index_of(v.get("byteOffset")).unwrap_or(0);
            let length = index_of(v.get("byteLength")).ok_or_else(|| problem("has no byteLength".into()))?;
            let data = buffers.get(buffer).ok_or_else(|| problem(format!("names buffer {buffer}, which does not exist")))?;
            let bytes = offset
                .checked_add(length)
                .and_then(|end| data.get(offset..end))
                .ok_or_else(|| problem(format!("runs past the end of buffer {buffer}")))?;
            let at = self.append(bytes, offset);
            v["buffer"] = 0.into();
            v["byteOffset"] = at.into();
        }
        *arr(&mut self.doc, "bufferViews") = views;
        Ok(())
    }

    /// Turns every image given by URI (file or data:) into a bufferView image.
    pub fn embed_uri_images(&mut self, raw: &kiln_scene::import::RawGltf) -> Result<(), BakeError> {
        let count = self.doc.get("images").and_then(Value::as_array).map_or(0, Vec::len);
        for i in 0..count {
            let Some(uri) = self.doc["images"][i].get("uri").and_then(Value::as_str).map(String::from) else { continue };
            let bytes = raw.read_uri(&uri).map_err(|cause| BakeError::Image { image: i, cause })?;
            let mime = match sniff_mime(&bytes) {
                Some(m) => m.to_string(),
                None => {
                    self.doc["images"][i].get("mimeType").and_then(Value::as_str).map(String::from).ok_or_else(|| BakeError::Image {
                        image: i,
                        cause: "cannot tell its format (not PNG, JPEG, WebP or KTX2) and it has no mimeType".into(),
                    })?
                }
            };
            let view = self.push_view(&bytes, None);
            let img = obj(&mut self.doc["images"][i]);
            img.remove("uri");
            img.insert("bufferView".into(), view.into());
            img.insert("mimeType".into(), mime.into());
        }
        Ok(())
    }

    /// Checks each lightmapped node and, when `write`, adds its `KILN_lightmaps` object.
    pub fn place_instances(&mut self, instances: &[LightmappedInstance], write: bool) -> Result<(), BakeError> {
        let mut seen = BTreeSet::new();
        for inst in instances {
            let node = self
                .doc
                .get("nodes")
                .and_then(|n| n.get(inst.node))
                .ok_or_else(|| BakeError::Inconsistent(format!("lightmapped node {} does not exist", inst.node)))?;
            if !seen.insert(inst.node) {
                return Err(BakeError::Inconsistent(format!("node {} is lightmapped twice", inst.node)));
            }
            let mesh =
                index_of(node.get("mesh")).ok_or_else(|| BakeError::Inconsistent(format!("lightmapped node {} has no mesh", inst.node)))?;
            let prims = self.doc["meshes"][mesh]["primitives"].as_array().map_or(&[][..], Vec::as_slice);
            if let Some(p) = prims.iter().position(|p| p.pointer("/attributes/TEXCOORD_1").is_none()) {
                return Err(BakeError::Inconsistent(format!(
                    "lightmapped node {}: mesh {mesh} primitive {p} has no TEXCOORD_1 (rewrite it with lightmap UVs)",
                    inst.node
                )));
            }
            if !write {
                continue;
            }
            let so = inst.scale_offset.to_array().map(|f| f as f64);
            let node = &mut self.doc["nodes"][inst.node];
            let exts = obj(node).entry("extensions").or_insert_with(|| json!({}));
            obj(exts).insert(EXTENSION.into(), json!({"page": inst.page, "scaleOffset": so}));
        }
        Ok(())
    }
}
