//! The baked file (docs/FORMAT.md): the input scene, self-contained as one GLB, plus the
//! lightmap pages, world maps and per-node placements of the `KILN_lightmaps` extension.
//!
//! The writer works on the input's JSON as generic JSON, so every node, mesh, material,
//! texture, sampler, camera, light, skin, animation, extension and extra it does not touch is
//! carried over as it was. What it changes:
//!
//! - buffers: the bytes of every bufferView are copied into the one GLB BIN buffer (each at the
//!   same offset modulo 4 as before, so every accessor keeps its alignment) and the views are
//!   re-pointed at it;
//! - images given by URI (files or data: URIs) are embedded as bufferView images with the
//!   MIME type of their bytes;
//! - rewritten primitives get new accessors; the old ones, and the views only they used, are
//!   retired in place (named "KILN_lightmaps: unused") so that no other index moves;
//! - the lightmap pages and world maps are appended as RGBM PNG images;
//! - a previous `KILN_lightmaps` (re-baking a baked file) is replaced, and its images dropped
//!   unless a texture uses them.

use glam::{Mat4, Vec4};
use kiln_scene::{LayerKind, LightmappedInstance, Primitive};
use serde_json::{json, Map, Value};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The extension's name.
pub const EXTENSION: &str = "KILN_lightmaps";

/// Format version written into `KILN_lightmaps.version`.
pub const FORMAT_VERSION: u32 = 1;

/// Largest page or world map side, as the importer accepts.
const MAX_SIDE: u32 = 16384;

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;
const FLOAT: u32 = 5126;

/// Everything a bake produces, ready to be written with [`write_baked_glb`].
#[derive(Clone, Debug, Default)]
pub struct BakeOutput {
    /// RGBM range: the largest E/pi a texel can hold (larger values clamp).
    pub rgbm_range: f32,
    /// Lightmap page sizes (width, height) in texels, shared by every layer.
    pub page_sizes: Vec<(u32, u32)>,
    /// Per layer: kind and, per page, linear E/pi RGB texels (row 0 = top, v = 0), row-major,
    /// `width * height` of them.
    pub layers: Vec<(LayerKind, Vec<Vec<[f32; 3]>>)>,
    /// Lightmapped nodes: lightmap UV = TEXCOORD_1 * scale + offset on `page`.
    pub instances: Vec<LightmappedInstance>,
    /// Primitives rewritten with TEXCOORD_1, keyed by (mesh index, primitive index) as
    /// `kiln_scene::Scene::meshes[m].primitives[p]` numbers them (the importer skips point and
    /// line primitives; the writer maps back to the file's numbering). Their attributes replace
    /// the original ones in the output: POSITION (with min/max), NORMAL, TANGENT, TEXCOORD_0,
    /// TEXCOORD_1, COLOR_0 and JOINTS/WEIGHTS as present; indices u16 below 65536 vertices,
    /// else u32. Morph targets are kept only when the vertex count is unchanged.
    pub primitives: BTreeMap<(usize, usize), Primitive>,
    pub world_maps: Vec<WorldMapData>,
    /// How each light was baked (numbered as `--light N` counts them): `--light-mode`
    /// overrides the lights' extras, and the renderer must know what the bake did.
    pub light_modes: Vec<kiln_scene::LightMode>,
}

/// A world-space 2.5D map (see `kiln_scene::WorldMap`).
#[derive(Clone, Debug)]
pub struct WorldMapData {
    /// The light instance it holds, `None` for all lights combined.
    pub light: Option<usize>,
    pub width: u32,
    pub height: u32,
    /// Linear E/pi RGB, row 0 = top (v = 0), row-major, `width * height` of them.
    pub texels: Vec<[f32; 3]>,
    /// World to map: (u, v) = (projection * (x, y, z, 1)).xy.
    pub projection: Mat4,
    /// Height above the floor below each texel at which the map holds E/pi.
    pub height_above_floor: f32,
}

/// Encodes linear E/pi as RGBM for `range` (> 0): decoding gives (r, g, b) * m * range with
/// each byte / 255. Channels are clamped to [0, range] (NaN to 0). The multiplier is the
/// smallest that holds the largest channel, m = ceil(max / range * 255) / 255 (at least 1/255,
/// so alpha is never 0), and each channel is rounded to the nearest step of m * range / 255.
/// The decoded value is therefore within 0.5 * m * range / 255 of the clamped input in every
/// channel; for the largest channel that is a relative error of at most
/// (0.5 / 255) * (1 + range / (255 * max)): under 0.22% for max >= 0.05 * range.
pub fn rgbm_encode(value: [f32; 3], range: f32) -> [u8; 4] {
    let c = value.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, range) });
    let max = c[0].max(c[1]).max(c[2]);
    let m = (max / range * 255.0).ceil().clamp(1.0, 255.0);
    // v / (m/255 * range) * 255
    let scale = 255.0 * 255.0 / (m * range);
    let q = |v: f32| (v * scale).round().clamp(0.0, 255.0) as u8;
    [q(c[0]), q(c[1]), q(c[2]), m as u8]
}

/// Decodes an RGBM texel: E/pi = (r, g, b) / 255 * (a / 255) * range.
pub fn rgbm_decode(texel: [u8; 4], range: f32) -> [f32; 3] {
    let m = texel[3] as f32 / 255.0 * range;
    [texel[0] as f32 / 255.0 * m, texel[1] as f32 / 255.0 * m, texel[2] as f32 / 255.0 * m]
}

/// Encodes a page or map as an RGBA8 RGBM PNG.
fn rgbm_png(texels: &[[f32; 3]], width: u32, height: u32, range: f32) -> Result<Vec<u8>, String> {
    use image::ImageEncoder;
    let rgba: Vec<u8> = texels.iter().flat_map(|&t| rgbm_encode(t, range)).collect();
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgba, width, height, image::ExtendedColorType::Rgba8)
        .map_err(|e| format!("cannot encode a lightmap PNG: {e}"))?;
    Ok(png)
}

/// Writes the baked file for `input` (the scene the bake started from): returns the GLB bytes
/// (the caller writes them atomically). Errors are one line.
pub fn write_baked_glb(input: &Path, out: &BakeOutput) -> Result<Vec<u8>, String> {
    check_output(out)?;
    let raw = kiln_scene::import::load_raw(input).map_err(|e| e.to_string())?;
    let mut doc = raw.json.clone();
    if !doc.is_object() {
        return Err(format!("{}: the glTF JSON is not an object", input.display()));
    }
    remove_previous_bake(&mut doc);

    let mut w = Writer::new(doc);
    // New data goes into BIN first; the original views are copied after it, all but those
    // the rewritten primitives left unused.
    let replaced = w.rewrite_primitives(&out.primitives)?;
    w.retire_accessors(replaced);
    w.copy_buffer_views(&raw.buffers)?;
    w.embed_uri_images(&raw)?;

    // Lightmap pages and world maps.
    let range = out.rgbm_range;
    let mut layers = Vec::new();
    for (kind, pages) in &out.layers {
        let mut images = Vec::new();
        for (p, (texels, &(width, height))) in pages.iter().zip(&out.page_sizes).enumerate() {
            let png = rgbm_png(texels, width, height, range)?;
            let name = match kind {
                LayerKind::Baked => format!("{EXTENSION} baked page {p}"),
                LayerKind::Light { light } => format!("{EXTENSION} light {light} page {p}"),
            };
            images.push(w.push_png(png, &name));
        }
        layers.push(match kind {
            LayerKind::Baked => json!({"kind": "baked", "images": images}),
            LayerKind::Light { light } => json!({"kind": "light", "light": light, "images": images}),
        });
    }
    let mut world_maps = Vec::new();
    for (i, m) in out.world_maps.iter().enumerate() {
        let png = rgbm_png(&m.texels, m.width, m.height, range)?;
        let image = w.push_png(png, &format!("{EXTENSION} world map {i}"));
        world_maps.push(json!({
            "light": m.light,
            "image": image,
            "projection": m.projection.to_cols_array().iter().map(|&f| f as f64).collect::<Vec<_>>(),
            "height": m.height_above_floor as f64,
            "width": m.width,
            "heightTexels": m.height,
        }));
    }
    let pages: Vec<Value> = out.page_sizes.iter().map(|&(w, h)| json!({"width": w, "height": h})).collect();
    let ext = json!({
        "version": FORMAT_VERSION,
        "encoding": {"type": "RGBM", "range": range as f64},
        "pages": pages,
        "layers": layers,
        "worldMaps": world_maps,
        "lightModes": out.light_modes.iter().map(|m| match m {
            kiln_scene::LightMode::Baked => "baked",
            kiln_scene::LightMode::Mixed => "mixed",
            kiln_scene::LightMode::Dynamic => "dynamic",
        }).collect::<Vec<_>>(),
    });
    w.place_instances(&out.instances)?;
    w.finish_retired();
    let doc = &mut w.doc;
    obj(doc).entry("extensions").or_insert_with(|| json!({}));
    obj(&mut doc["extensions"]).insert(EXTENSION.into(), ext);
    let used = obj(doc).entry("extensionsUsed").or_insert_with(|| json!([]));
    if let Some(used) = used.as_array_mut() {
        if !used.iter().any(|e| e == EXTENSION) {
            used.push(EXTENSION.into());
        }
    }
    // Optional: viewers that do not know it still show the scene.
    if let Some(req) = doc.get_mut("extensionsRequired").and_then(Value::as_array_mut) {
        req.retain(|e| e != EXTENSION);
    }

    let Writer { bin, mut doc, .. } = w;
    if bin.is_empty() {
        obj(&mut doc).remove("buffers");
    } else {
        obj(&mut doc).insert("buffers".into(), json!([{"byteLength": bin.len()}]));
    }
    drop_empty_arrays(&mut doc);
    let bytes = glb(&doc, &bin)?;
    // Never hand back a file kiln itself would refuse (a light number past the scene's
    // lights, say): import it once, without decoding images.
    let options = kiln_scene::ImportOptions { skip_images: true };
    kiln_scene::load_from_bytes(&bytes, &raw.base, Path::new("the baked file"), &options)
        .map_err(|e| format!("kiln bake wrote an invalid file: {e}"))?;
    Ok(bytes)
}

/// Checks that `out` is consistent before anything is written.
fn check_output(out: &BakeOutput) -> Result<(), String> {
    if !(out.rgbm_range.is_finite() && out.rgbm_range > 0.0) {
        return Err(format!("the RGBM range must be a positive finite number, not {}", out.rgbm_range));
    }
    let side_ok = |w: u32, h: u32| (1..=MAX_SIDE).contains(&w) && (1..=MAX_SIDE).contains(&h);
    for (p, &(w, h)) in out.page_sizes.iter().enumerate() {
        if !side_ok(w, h) {
            return Err(format!("lightmap page {p} is {w}x{h} texels; sides must be 1 to {MAX_SIDE}"));
        }
    }
    let mut kinds = Vec::new();
    for (l, (kind, pages)) in out.layers.iter().enumerate() {
        if kinds.contains(&kind) {
            return Err(format!("lightmap layer {l} repeats the kind {kind:?}"));
        }
        kinds.push(kind);
        if pages.len() != out.page_sizes.len() {
            return Err(format!("lightmap layer {l} has {} pages, not {}", pages.len(), out.page_sizes.len()));
        }
        for (p, (texels, &(w, h))) in pages.iter().zip(&out.page_sizes).enumerate() {
            if texels.len() != (w * h) as usize {
                return Err(format!("lightmap layer {l} page {p} holds {} texels, not {w}x{h}", texels.len()));
            }
        }
    }
    for inst in &out.instances {
        if inst.page >= out.page_sizes.len() {
            return Err(format!("lightmapped node {} is on page {}, which does not exist", inst.node, inst.page));
        }
        if !inst.scale_offset.is_finite() {
            return Err(format!("lightmapped node {} has a scale/offset that is not finite", inst.node));
        }
    }
    for (i, m) in out.world_maps.iter().enumerate() {
        if !side_ok(m.width, m.height) {
            return Err(format!("world map {i} is {}x{} texels; sides must be 1 to {MAX_SIDE}", m.width, m.height));
        }
        if m.texels.len() != (m.width * m.height) as usize {
            return Err(format!("world map {i} holds {} texels, not {}x{}", m.texels.len(), m.width, m.height));
        }
        if !m.projection.is_finite() || !m.height_above_floor.is_finite() {
            return Err(format!("world map {i} has a projection or height that is not finite"));
        }
    }
    Ok(())
}

fn obj(v: &mut Value) -> &mut Map<String, Value> {
    if !v.is_object() {
        *v = json!({});
    }
    v.as_object_mut().unwrap()
}

/// The array `doc[key]`, created when missing.
fn arr<'a>(doc: &'a mut Value, key: &str) -> &'a mut Vec<Value> {
    let v = obj(doc).entry(key).or_insert_with(|| json!([]));
    if !v.is_array() {
        *v = json!([]);
    }
    v.as_array_mut().unwrap()
}

fn index_of(v: Option<&Value>) -> Option<usize> {
    v.and_then(Value::as_u64).and_then(|i| usize::try_from(i).ok())
}

/// glTF's top-level arrays must not be empty when present.
fn drop_empty_arrays(doc: &mut Value) {
    let o = obj(doc);
    o.retain(|_, v| !matches!(v, Value::Array(a) if a.is_empty()));
}

/// Every place a glTF document names a bufferView.
fn buffer_view_refs(doc: &mut Value, mut f: impl FnMut(&mut Value)) {
    let Some(o) = doc.as_object_mut() else { return };
    if let Some(accessors) = o.get_mut("accessors").and_then(Value::as_array_mut) {
        for a in accessors {
            if let Some(v) = a.get_mut("bufferView") {
                f(v);
            }
            if let Some(sparse) = a.get_mut("sparse") {
                for part in ["indices", "values"] {
                    if let Some(v) = sparse.get_mut(part).and_then(|p| p.get_mut("bufferView")) {
                        f(v);
                    }
                }
            }
        }
    }
    if let Some(images) = o.get_mut("images").and_then(Value::as_array_mut) {
        for i in images {
            if let Some(v) = i.get_mut("bufferView") {
                f(v);
            }
        }
    }
    if let Some(meshes) = o.get_mut("meshes").and_then(Value::as_array_mut) {
        for m in meshes {
            if let Some(prims) = m.get_mut("primitives").and_then(Value::as_array_mut) {
                for p in prims {
                    if let Some(v) = p.pointer_mut("/extensions/KHR_draco_mesh_compression/bufferView") {
                        f(v);
                    }
                }
            }
        }
    }
}

/// Removes the `KILN_lightmaps` of a previous bake: the root and node objects, and the images
/// they named that no texture uses (with the bufferViews only those images used).
fn remove_previous_bake(doc: &mut Value) {
    let Some(old) = doc.get_mut("extensions").and_then(Value::as_object_mut).and_then(|e| e.remove(EXTENSION)) else {
        strip_node_extensions(doc);
        return;
    };
    strip_node_extensions(doc);
    let mut old_images = BTreeSet::new();
    if let Some(layers) = old.get("layers").and_then(Value::as_array) {
        for l in layers {
            old_images.extend(l.get("images").and_then(Value::as_array).into_iter().flatten().filter_map(|v| index_of(Some(v))));
        }
    }
    if let Some(maps) = old.get("worldMaps").and_then(Value::as_array) {
        old_images.extend(maps.iter().filter_map(|m| index_of(m.get("image"))));
    }
    // Texture sources, core and in texture extensions (EXT_texture_webp, KHR_texture_basisu...).
    let texture_sources = |doc: &mut Value, f: &mut dyn FnMut(&mut Value)| {
        if let Some(textures) = doc.get_mut("textures").and_then(Value::as_array_mut) {
            for t in textures {
                if let Some(s) = t.get_mut("source") {
                    f(s);
                }
                if let Some(exts) = t.get_mut("extensions").and_then(Value::as_object_mut) {
                    for e in exts.values_mut() {
                        if let Some(s) = e.get_mut("source") {
                            f(s);
                        }
                    }
                }
            }
        }
    };
    let mut used = BTreeSet::new();
    texture_sources(doc, &mut |s| used.extend(index_of(Some(&*s))));
    let image_count = doc.get("images").and_then(Value::as_array).map_or(0, Vec::len);
    let remove: BTreeSet<usize> = old_images.into_iter().filter(|i| *i < image_count && !used.contains(i)).collect();
    if remove.is_empty() {
        return;
    }
    let remap: Vec<Option<usize>> = {
        let mut next = 0;
        (0..image_count)
            .map(|i| {
                if remove.contains(&i) {
                    None
                } else {
                    next += 1;
                    Some(next - 1)
                }
            })
            .collect()
    };
    texture_sources(doc, &mut |s| {
        if let Some(new) = index_of(Some(&*s)).and_then(|i| remap.get(i).copied().flatten()) {
            *s = new.into();
        }
    });
    let images = arr(doc, "images");
    let removed_views: BTreeSet<usize> = remove.iter().filter_map(|&i| index_of(images[i].get("bufferView"))).collect();
    let mut i = 0;
    images.retain(|_| {
        i += 1;
        !remove.contains(&(i - 1))
    });
    // Drop the bufferViews only the removed images used.
    let mut still_used = BTreeSet::new();
    buffer_view_refs(doc, |v| still_used.extend(index_of(Some(&*v))));
    let drop: BTreeSet<usize> = removed_views.difference(&still_used).copied().collect();
    if drop.is_empty() {
        return;
    }
    let view_count = doc.get("bufferViews").and_then(Value::as_array).map_or(0, Vec::len);
    let view_remap: Vec<Option<usize>> = {
        let mut next = 0;
        (0..view_count)
            .map(|i| {
                if drop.contains(&i) {
                    None
                } else {
                    next += 1;
                    Some(next - 1)
                }
            })
            .collect()
    };
    buffer_view_refs(doc, |v| {
        if let Some(new) = index_of(Some(&*v)).and_then(|i| view_remap.get(i).copied().flatten()) {
            *v = new.into();
        }
    });
    let mut i = 0;
    arr(doc, "bufferViews").retain(|_| {
        i += 1;
        !drop.contains(&(i - 1))
    });
}

fn strip_node_extensions(doc: &mut Value) {
    if let Some(nodes) = doc.get_mut("nodes").and_then(Value::as_array_mut) {
        for n in nodes {
            if let Some(exts) = n.get_mut("extensions").and_then(Value::as_object_mut) {
                exts.remove(EXTENSION);
                if exts.is_empty() {
                    obj(n).remove("extensions");
                }
            }
        }
    }
}

/// The name of accessors and bufferViews the writer retired: rewritten primitives left them
/// unused, and removing them would renumber every later one (which extensions kiln does not
/// know may name). A retired view is 64 zero bytes of BIN (enough for any one element); a
/// retired accessor is one element of a retired view. The next bake reuses them for new data.
const RETIRED: &str = "KILN_lightmaps: unused";
const RETIRED_BYTES: usize = 64;

fn is_retired(v: &Value) -> bool {
    v.get("name").and_then(Value::as_str) == Some(RETIRED)
}

/// Every place a glTF document names an accessor.
fn accessor_refs(doc: &mut Value, mut f: impl FnMut(&mut Value)) {
    let Some(o) = doc.as_object_mut() else { return };
    for mesh in o.get_mut("meshes").and_then(Value::as_array_mut).into_iter().flatten() {
        for p in mesh.get_mut("primitives").and_then(Value::as_array_mut).into_iter().flatten() {
            if let Some(a) = p.get_mut("attributes").and_then(Value::as_object_mut) {
                a.values_mut().for_each(&mut f);
            }
            if let Some(i) = p.get_mut("indices") {
                f(i);
            }
            for t in p.get_mut("targets").and_then(Value::as_array_mut).into_iter().flatten() {
                if let Some(t) = t.as_object_mut() {
                    t.values_mut().for_each(&mut f);
                }
            }
        }
    }
    for skin in o.get_mut("skins").and_then(Value::as_array_mut).into_iter().flatten() {
        if let Some(i) = skin.get_mut("inverseBindMatrices") {
            f(i);
        }
    }
    for anim in o.get_mut("animations").and_then(Value::as_array_mut).into_iter().flatten() {
        for s in anim.get_mut("samplers").and_then(Value::as_array_mut).into_iter().flatten() {
            for k in ["input", "output"] {
                if let Some(i) = s.get_mut(k) {
                    f(i);
                }
            }
        }
    }
    for node in o.get_mut("nodes").and_then(Value::as_array_mut).into_iter().flatten() {
        if let Some(a) = node.pointer_mut("/extensions/EXT_mesh_gpu_instancing/attributes").and_then(Value::as_object_mut) {
            a.values_mut().for_each(&mut f);
        }
    }
}

/// Calls its callback on every reference of one kind in a document.
type Refs = fn(&mut Value, &mut dyn FnMut(&mut Value));

fn referenced(doc: &mut Value, refs: Refs) -> BTreeSet<usize> {
    let mut set = BTreeSet::new();
    refs(doc, &mut |v| set.extend(index_of(Some(&*v))));
    set
}

struct Writer {
    bin: Vec<u8>,
    doc: Value,
    /// Retired accessors and views free for new data.
    free_accessors: Vec<usize>,
    free_views: Vec<usize>,
    /// Views this writer filled (not to be copied from the input's buffers).
    new_views: BTreeSet<usize>,
}

impl Writer {
    fn new(mut doc: Value) -> Self {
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
    fn append(&mut self, bytes: &[u8], residue: usize) -> usize {
        while self.bin.len() % 4 != residue % 4 {
            self.bin.push(0);
        }
        let at = self.bin.len();
        self.bin.extend_from_slice(bytes);
        at
    }

    /// Appends a new bufferView holding `bytes` (4-byte aligned); returns its index.
    fn push_view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        let at = self.append(bytes, 0);
        let mut view = json!({"buffer": 0, "byteOffset": at, "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = t.into();
        }
        let i = match self.free_views.pop() {
            Some(i) => {
                arr(&mut self.doc, "bufferViews")[i] = view;
                i
            }
            None => {
                let views = arr(&mut self.doc, "bufferViews");
                views.push(view);
                views.len() - 1
            }
        };
        self.new_views.insert(i);
        i
    }

    fn push_accessor(&mut self, accessor: Value) -> usize {
        match self.free_accessors.pop() {
            Some(i) => {
                arr(&mut self.doc, "accessors")[i] = accessor;
                i
            }
            None => {
                let accessors = arr(&mut self.doc, "accessors");
                accessors.push(accessor);
                accessors.len() - 1
            }
        }
    }

    /// Retires the accessors in `candidates` that nothing names any more, and the views that
    /// only they used.
    fn retire_accessors(&mut self, candidates: BTreeSet<usize>) {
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
    fn finish_retired(&mut self) {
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

    fn push_png(&mut self, png: Vec<u8>, name: &str) -> usize {
        let view = self.push_view(&png, None);
        let images = arr(&mut self.doc, "images");
        images.push(json!({"bufferView": view, "mimeType": "image/png", "name": name}));
        images.len() - 1
    }

    /// Copies the bytes of every view of the input (but retired ones) into BIN and re-points
    /// the view at buffer 0.
    fn copy_buffer_views(&mut self, buffers: &[Vec<u8>]) -> Result<(), String> {
        let mut views = std::mem::take(arr(&mut self.doc, "bufferViews"));
        for (i, v) in views.iter_mut().enumerate() {
            if self.new_views.contains(&i) {
                continue;
            }
            if is_retired(v) {
                continue; // `finish_retired`
            }
            let buffer = index_of(v.get("buffer")).ok_or_else(|| format!("bufferView {i} has no buffer"))?;
            let offset = index_of(v.get("byteOffset")).unwrap_or(0);
            let length = index_of(v.get("byteLength")).ok_or_else(|| format!("bufferView {i} has no byteLength"))?;
            let data = buffers.get(buffer).ok_or_else(|| format!("bufferView {i}: buffer {buffer} does not exist"))?;
            let bytes = offset
                .checked_add(length)
                .and_then(|end| data.get(offset..end))
                .ok_or_else(|| format!("bufferView {i} runs past the end of buffer {buffer}"))?;
            let at = self.append(bytes, offset);
            v["buffer"] = 0.into();
            v["byteOffset"] = at.into();
        }
        *arr(&mut self.doc, "bufferViews") = views;
        Ok(())
    }

    /// Turns every image given by URI (file or data:) into a bufferView image.
    fn embed_uri_images(&mut self, raw: &kiln_scene::import::RawGltf) -> Result<(), String> {
        let count = self.doc.get("images").and_then(Value::as_array).map_or(0, Vec::len);
        for i in 0..count {
            let Some(uri) = self.doc["images"][i].get("uri").and_then(Value::as_str).map(String::from) else { continue };
            let bytes = raw.read_uri(&uri).map_err(|e| format!("image {i}: {e}"))?;
            let mime = match sniff_mime(&bytes) {
                Some(m) => m.to_string(),
                None => self.doc["images"][i]
                    .get("mimeType")
                    .and_then(Value::as_str)
                    .map(String::from)
                    .ok_or_else(|| format!("image {i}: cannot tell its format (not PNG, JPEG, WebP or KTX2) and it has no mimeType"))?,
            };
            let view = self.push_view(&bytes, None);
            let img = obj(&mut self.doc["images"][i]);
            img.remove("uri");
            img.insert("bufferView".into(), view.into());
            img.insert("mimeType".into(), mime.into());
        }
        Ok(())
    }

    /// Replaces the attributes and indices of the rewritten primitives with new accessors.
    /// Returns the accessors the old attributes, indices and dropped targets used.
    fn rewrite_primitives(&mut self, primitives: &BTreeMap<(usize, usize), Primitive>) -> Result<BTreeSet<usize>, String> {
        let mut drop_morphs = BTreeSet::new();
        let mut replaced = BTreeSet::new();
        for (&(m, p), prim) in primitives {
            let what = format!("rewritten mesh {m} primitive {p}");
            let file_p = self.file_primitive(m, p).ok_or_else(|| format!("{what}: the input has no such primitive"))?;
            let n = prim.positions.len();
            check_primitive(prim).map_err(|e| format!("{what}: {e}"))?;
            let old_count = self.doc["meshes"][m]["primitives"][file_p]
                .pointer("/attributes/POSITION")
                .and_then(|a| index_of(Some(a)))
                .and_then(|a| self.doc["accessors"].get(a))
                .and_then(|a| index_of(a.get("count")));
            let has_targets = self.doc["meshes"][m]["primitives"][file_p].get("targets").is_some();
            if has_targets && old_count != Some(n) {
                drop_morphs.insert(m);
            }
            let mut old = json!({"meshes": [{"primitives": [self.doc["meshes"][m]["primitives"][file_p].clone()]}]});
            accessor_refs(&mut old, |a| replaced.extend(index_of(Some(&*a))));
            let attributes = self.write_attributes(prim);
            let indices = self.write_indices(&prim.indices, n);
            let target = obj(&mut self.doc["meshes"][m]["primitives"][file_p]);
            target.insert("attributes".into(), attributes);
            target.insert("indices".into(), indices.into());
            target.remove("mode"); // triangles
            if let Some(exts) = target.get_mut("extensions").and_then(Value::as_object_mut) {
                // It would decode to the old geometry.
                exts.remove("KHR_draco_mesh_compression");
            }
        }
        for m in drop_morphs {
            self.drop_morph_targets(m);
        }
        Ok(replaced)
    }

    /// The file's index of `Scene::meshes[m].primitives[p]`: the importer skips point and line
    /// primitives.
    fn file_primitive(&self, m: usize, p: usize) -> Option<usize> {
        let prims = self.doc.get("meshes")?.get(m)?.get("primitives")?.as_array()?;
        prims.iter().enumerate().filter(|(_, prim)| !matches!(prim.get("mode").and_then(Value::as_u64), Some(0..=3))).nth(p).map(|(i, _)| i)
    }

    fn write_attributes(&mut self, prim: &Primitive) -> Value {
        let n = prim.positions.len();
        let mut attributes = Map::new();
        let (mut min, mut max) = (prim.positions[0], prim.positions[0]);
        for &p in &prim.positions {
            min = min.min(p);
            max = max.max(p);
        }
        let f64s = |v: glam::Vec3| v.to_array().map(|f| f as f64).to_vec();
        let pos = self.float_accessor(prim.positions.iter().flat_map(|v| v.to_array()), n, "VEC3", Some((f64s(min), f64s(max))));
        attributes.insert("POSITION".into(), pos.into());
        // The validator wants unit normals and tangents, and tangent w = ±1.
        let normals = prim.normals.iter().flat_map(|v| v.normalize_or(glam::Vec3::Y).to_array());
        attributes.insert("NORMAL".into(), self.float_accessor(normals, n, "VEC3", None).into());
        if let Some(t) = &prim.tangents {
            let tangents = t.iter().flat_map(|t| {
                let xyz = t.truncate().normalize_or(glam::Vec3::X);
                xyz.extend(if t.w < 0.0 { -1.0 } else { 1.0 }).to_array()
            });
            attributes.insert("TANGENT".into(), self.float_accessor(tangents, n, "VEC4", None).into());
        }
        for (set, uv) in [(0, &prim.uv0), (1, &prim.uv1)] {
            if let Some(uv) = uv {
                let a = self.float_accessor(uv.iter().flat_map(|v| v.to_array()), n, "VEC2", None);
                attributes.insert(format!("TEXCOORD_{set}"), a.into());
            }
        }
        // glTF numbers TEXCOORD_n from 0 without gaps: a primitive that had no UVs gets its
        // lightmap UVs as TEXCOORD_0 too (the same accessor; no texture of its reads them).
        if prim.uv0.is_none() {
            if let Some(a) = attributes.get("TEXCOORD_1").cloned() {
                attributes.insert("TEXCOORD_0".into(), a);
            }
        }
        if let Some(c) = &prim.colors {
            let a = self.float_accessor(c.iter().flat_map(|v| v.to_array()), n, "VEC4", None);
            attributes.insert("COLOR_0".into(), a.into());
        }
        if let Some(inf) = &prim.influences {
            const SLOTS: usize = kiln_scene::MAX_INFLUENCES;
            let sets = if inf.max_used > 4 { 2 } else { 1 };
            for set in 0..sets {
                let slots = |v: usize| v * SLOTS + set * 4..v * SLOTS + set * 4 + 4;
                let joints: Vec<u8> =
                    (0..n).flat_map(|v| inf.joints[slots(v)].iter().flat_map(|j| j.to_le_bytes()).collect::<Vec<_>>()).collect();
                let view = self.push_view(&joints, Some(ARRAY_BUFFER));
                let a = self.push_accessor(json!({"bufferView": view, "componentType": UNSIGNED_SHORT, "count": n, "type": "VEC4"}));
                attributes.insert(format!("JOINTS_{set}"), a.into());
                let weights = (0..n).flat_map(|v| inf.weights[slots(v)].to_vec());
                let a = self.float_accessor(weights, n, "VEC4", None);
                attributes.insert(format!("WEIGHTS_{set}"), a.into());
            }
        }
        Value::Object(attributes)
    }

    fn float_accessor(
        &mut self,
        values: impl Iterator<Item = f32>,
        count: usize,
        ty: &str,
        min_max: Option<(Vec<f64>, Vec<f64>)>,
    ) -> usize {
        let bytes: Vec<u8> = values.flat_map(f32::to_le_bytes).collect();
        let view = self.push_view(&bytes, Some(ARRAY_BUFFER));
        let mut a = json!({"bufferView": view, "componentType": FLOAT, "count": count, "type": ty});
        if let Some((min, max)) = min_max {
            a["min"] = min.into();
            a["max"] = max.into();
        }
        self.push_accessor(a)
    }

    fn write_indices(&mut self, indices: &[u32], vertices: usize) -> usize {
        let (bytes, ty): (Vec<u8>, u32) = if vertices < 65536 {
            (indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), UNSIGNED_SHORT)
        } else {
            (indices.iter().flat_map(|&i| i.to_le_bytes()).collect(), UNSIGNED_INT)
        };
        let view = self.push_view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.push_accessor(json!({"bufferView": view, "componentType": ty, "count": indices.len(), "type": "SCALAR"}))
    }

    /// Drops mesh `m`'s morph targets everywhere they are named: every primitive's targets,
    /// the mesh's and its nodes' default weights, and animation channels of those weights
    /// (animations left without channels go too).
    fn drop_morph_targets(&mut self, m: usize) {
        if let Some(prims) = self.doc["meshes"][m].get_mut("primitives").and_then(Value::as_array_mut) {
            for p in prims {
                obj(p).remove("targets");
            }
        }
        obj(&mut self.doc["meshes"][m]).remove("weights");
        let mut nodes = BTreeSet::new();
        if let Some(all) = self.doc.get_mut("nodes").and_then(Value::as_array_mut) {
            for (i, n) in all.iter_mut().enumerate() {
                if index_of(n.get("mesh")) == Some(m) {
                    obj(n).remove("weights");
                    nodes.insert(i);
                }
            }
        }
        if let Some(anims) = self.doc.get_mut("animations").and_then(Value::as_array_mut) {
            for a in anims.iter_mut() {
                if let Some(channels) = a.get_mut("channels").and_then(Value::as_array_mut) {
                    channels.retain(|c| {
                        let t = c.get("target");
                        let weights = t.and_then(|t| t.get("path")).and_then(Value::as_str) == Some("weights");
                        !(weights && index_of(t.and_then(|t| t.get("node"))).is_some_and(|n| nodes.contains(&n)))
                    });
                }
            }
            anims.retain(|a| a.get("channels").and_then(Value::as_array).is_some_and(|c| !c.is_empty()));
        }
    }

    /// Adds each lightmapped node's `KILN_lightmaps` object.
    fn place_instances(&mut self, instances: &[LightmappedInstance]) -> Result<(), String> {
        let mut seen = BTreeSet::new();
        for inst in instances {
            let node = self
                .doc
                .get("nodes")
                .and_then(|n| n.get(inst.node))
                .ok_or_else(|| format!("lightmapped node {} does not exist", inst.node))?;
            if !seen.insert(inst.node) {
                return Err(format!("node {} is lightmapped twice", inst.node));
            }
            let mesh = index_of(node.get("mesh")).ok_or_else(|| format!("lightmapped node {} has no mesh", inst.node))?;
            let prims = self.doc["meshes"][mesh]["primitives"].as_array().map_or(&[][..], Vec::as_slice);
            if let Some(p) = prims.iter().position(|p| p.pointer("/attributes/TEXCOORD_1").is_none()) {
                return Err(format!(
                    "lightmapped node {}: mesh {mesh} primitive {p} has no TEXCOORD_1 (rewrite it with lightmap UVs)",
                    inst.node
                ));
            }
            let so = inst.scale_offset.to_array().map(|f| f as f64);
            let node = &mut self.doc["nodes"][inst.node];
            let exts = obj(node).entry("extensions").or_insert_with(|| json!({}));
            obj(exts).insert(EXTENSION.into(), json!({"page": inst.page, "scaleOffset": so}));
        }
        Ok(())
    }
}

/// The rewritten primitive must be a consistent, finite triangle list.
fn check_primitive(p: &Primitive) -> Result<(), String> {
    let n = p.positions.len();
    if n == 0 {
        return Err("it has no vertices".into());
    }
    if p.normals.len() != n {
        return Err(format!("{} normals for {n} vertices", p.normals.len()));
    }
    let lens = [
        ("tangents", p.tangents.as_ref().map(Vec::len)),
        ("TEXCOORD_0", p.uv0.as_ref().map(Vec::len)),
        ("TEXCOORD_1", p.uv1.as_ref().map(Vec::len)),
        ("colours", p.colors.as_ref().map(Vec::len)),
        ("influences", p.influences.as_ref().map(|i| i.joints.len().min(i.weights.len()) / kiln_scene::MAX_INFLUENCES)),
    ];
    for (what, len) in lens {
        if let Some(len) = len.filter(|&l| l != n) {
            return Err(format!("{len} {what} for {n} vertices"));
        }
    }
    if p.uv1.is_none() {
        return Err("it has no TEXCOORD_1".into());
    }
    let finite = p.positions.iter().all(|v| v.is_finite())
        && p.normals.iter().all(|v| v.is_finite())
        && p.tangents.iter().flatten().all(|v| v.is_finite())
        && p.uv0.iter().chain(&p.uv1).flatten().all(|v| v.is_finite())
        && p.colors.iter().flatten().all(|v: &Vec4| v.is_finite());
    if !finite {
        return Err("it holds NaN or infinite values".into());
    }
    if p.indices.len() % 3 != 0 {
        return Err(format!("{} indices is not a whole number of triangles", p.indices.len()));
    }
    if let Some(bad) = p.indices.iter().find(|&&i| i as usize >= n) {
        return Err(format!("index {bad} is past the vertex count {n}"));
    }
    Ok(())
}

/// The MIME type of an image's bytes, by their magic number.
fn sniff_mime(b: &[u8]) -> Option<&'static str> {
    if b.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some("image/png")
    } else if b.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("image/jpeg")
    } else if b.len() >= 12 && &b[..4] == b"RIFF" && &b[8..12] == b"WEBP" {
        Some("image/webp")
    } else if b.starts_with(b"\xABKTX 20\xBB\r\n\x1a\n") {
        Some("image/ktx2")
    } else {
        None
    }
}

/// Packs the JSON and BIN chunks into a GLB.
fn glb(doc: &Value, bin: &[u8]) -> Result<Vec<u8>, String> {
    let mut json = serde_json::to_vec(doc).map_err(|e| format!("cannot serialise the glTF JSON: {e}"))?;
    json.resize(json.len().div_ceil(4) * 4, b' ');
    let bin_padded = bin.len().div_ceil(4) * 4;
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin_padded };
    let total32 = u32::try_from(total).map_err(|_| format!("the baked file would be {total} bytes, more than GLB allows"))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin_padded as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out.resize(total, 0);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound the encoding promises: half a step of m * range / 255 per channel.
    fn bound(value: [f32; 3], range: f32) -> f32 {
        let max = value.iter().fold(0.0f32, |a, &v| a.max(v.clamp(0.0, range)));
        let m = (max / range * 255.0).ceil().clamp(1.0, 255.0) / 255.0;
        0.5 * m * range / 255.0 * 1.0001 + 1e-7
    }

    #[test]
    fn rgbm_round_trips_within_the_bound() {
        for range in [1.0f32, 8.0, 64.0] {
            let mut worst_rel = 0.0f32;
            for i in 0..2000 {
                let t = i as f32 / 1999.0;
                let v = [t * range, (t * 7.3).fract() * t * range, (1.0 - t) * 0.3 * t * range];
                let d = rgbm_decode(rgbm_encode(v, range), range);
                let b = bound(v, range);
                for c in 0..3 {
                    assert!((d[c] - v[c]).abs() <= b, "range {range} value {v:?} decoded {d:?} (bound {b})");
                }
                let max = v[0].max(v[1]).max(v[2]);
                if max > 0.05 * range {
                    let c = (0..3).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap();
                    worst_rel = worst_rel.max((d[c] - v[c]).abs() / v[c]);
                }
            }
            assert!(worst_rel < 0.0022, "range {range}: worst relative error {worst_rel}");
        }
    }

    #[test]
    fn rgbm_zero_and_exact_values() {
        assert_eq!(rgbm_encode([0.0; 3], 8.0), [0, 0, 0, 1]);
        assert_eq!(rgbm_decode([0, 0, 0, 1], 8.0), [0.0; 3]);
        assert_eq!(rgbm_encode([8.0, 8.0, 8.0], 8.0), [255, 255, 255, 255]);
        assert_eq!(rgbm_decode([255, 255, 255, 255], 8.0), [8.0; 3]);
        // Negative and NaN become 0.
        assert_eq!(rgbm_decode(rgbm_encode([-1.0, f32::NAN, 0.0], 8.0), 8.0), [0.0; 3]);
        // Alpha is never 0 (some tools zero the colour of transparent texels).
        for v in [0.0f32, 1e-9, 0.01, 1.0] {
            assert!(rgbm_encode([v; 3], 4.0)[3] >= 1);
        }
    }

    #[test]
    fn rgbm_clamps_values_above_the_range() {
        let v = [20.0, 4.0, 100.0];
        let d = rgbm_decode(rgbm_encode(v, 8.0), 8.0);
        assert_eq!((d[0], d[2]), (8.0, 8.0));
        assert!((d[1] - 4.0).abs() <= bound(v, 8.0), "{d:?}");
        assert_eq!(rgbm_encode([f32::INFINITY, 0.0, 0.0], 2.0), [255, 0, 0, 255]);
    }

    #[test]
    fn rgbm_is_monotonic_up_to_its_precision() {
        // Within one multiplier the decode never decreases; where the multiplier steps up, the
        // coarser grid can put the decode below the last one by at most the encoding's bound.
        let range = 8.0;
        let (mut last, mut last_texel) = (0.0f32, rgbm_encode([0.0; 3], range));
        for i in 0..=100_000 {
            let v = i as f32 / 100_000.0 * range;
            let texel = rgbm_encode([v; 3], range);
            let d = rgbm_decode(texel, range)[0];
            if texel[3] == last_texel[3] {
                assert!(d >= last, "value {v}: decoded {d} after {last} at the same multiplier");
            } else {
                assert!(texel[3] > last_texel[3]);
                assert!(d >= last - bound([v; 3], range), "value {v}: decoded {d} after {last}");
            }
            (last, last_texel) = (d, texel);
        }
        // Values further apart than twice the bound always decode in order.
        for i in 1..1000 {
            let a = i as f32 / 1000.0 * range;
            let b = (a + 2.0 * bound([range; 3], range)).min(range);
            let (da, db) = (rgbm_decode(rgbm_encode([a; 3], range), range)[0], rgbm_decode(rgbm_encode([b; 3], range), range)[0]);
            assert!(db > da || b == range && db == da, "{a} -> {da}, {b} -> {db}");
        }
    }
}
