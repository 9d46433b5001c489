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

//!
//! Inside: `check` (preconditions), `previous` (an earlier bake's extension), `writer` (BIN,
//! views, accessors, retiring), `primitives` (rewritten geometry), `pages` (RGBM images,
//! [`kiln_scene::rgbm`], and the extension object), `json` (generic glTF JSON walks) and
//! `glb` (the container).

mod check;
mod glb;
mod json;
mod pages;
mod previous;
mod primitives;
mod writer;

use crate::error::BakeError;
use glam::Mat4;
use json::{drop_empty_arrays, obj};
use kiln_scene::{LayerKind, LightmappedInstance, Primitive};
use serde_json::{json, Value};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use writer::Writer;

/// The extension's name.
pub const EXTENSION: &str = "KILN_lightmaps";

/// Format version written into `KILN_lightmaps.version`.
pub const FORMAT_VERSION: u32 = 1;

// glTF enums: bufferView targets and accessor component types.
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;
const FLOAT: u32 = 5126;

/// Everything a bake produces, ready to be written with [`write_baked_glb`].
#[derive(Clone, Debug, Default)]
pub struct BakeOutput {
    /// Lightmap page sizes (width, height) in texels, shared by every layer.
    pub page_sizes: Vec<(u32, u32)>,
    /// Per layer: kind and, per page, linear E/pi RGB texels (row 0 = top, v = 0), row-major,
    /// `width * height` of them. Each layer is written with an RGBM range of its own that
    /// fits its brightest texel ([`rgbm_range_of`]), as each world map is.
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
    /// The rewritten primitives (same keys) whose double-sided surfaces got back twins:
    /// triangles of their own for the back side, with their own lightmap texels. Each is
    /// written with a single-sided copy of its material (`doubleSided` false, the name with
    /// " (sides baked apart)" added), so that each side shows its own light.
    pub sides_baked_apart: BTreeSet<(usize, usize)>,
    /// World-space maps for dynamic geometry: all lights together first, then one per light.
    pub world_maps: Vec<WorldMapData>,
    /// How each light was baked (numbered as `--light N` counts them): `--light-mode`
    /// overrides the lights' extras, and the renderer must know what the bake did.
    pub light_modes: Vec<kiln_scene::LightMode>,
    /// The sky the bake lit the scene with, recorded for renderers; `None`: no sky.
    pub sky: Option<kiln_scene::Sky>,
}

/// The RGBM range kiln writes for a layer or world map holding `texels`: its largest finite
/// channel value exactly (so the brightest texel encodes as 255 and nothing clips), or 1 when
/// no texel is brighter than 1e-6 (a black layer). Infinite and NaN channels do not count;
/// they encode as the range and as 0.
pub fn rgbm_range_of<'a>(texels: impl IntoIterator<Item = &'a [f32; 3]>) -> f32 {
    let max = texels.into_iter().flat_map(|t| t.iter().copied()).filter(|v| v.is_finite()).fold(0.0f32, f32::max);
    if max > 1e-6 {
        max
    } else {
        1.0
    }
}

/// A world-space 2.5D map (see `kiln_scene::WorldMap`).
#[derive(Clone, Debug)]
pub struct WorldMapData {
    /// The light instance it holds, `None` for all lights combined.
    pub light: Option<usize>,
    /// Width in texels (along world x).
    pub width: u32,
    /// Height in texels (along world z).
    pub height: u32,
    /// Linear E/pi RGB, row 0 = top (v = 0), row-major, `width * height` of them.
    pub texels: Vec<[f32; 3]>,
    /// World to map: (u, v) = (projection * (x, y, z, 1)).xy.
    pub projection: Mat4,
    /// Height above the floor below each texel at which the map holds E/pi.
    pub height_above_floor: f32,
}

/// Writes the baked file for `input` (the scene the bake started from): returns the GLB bytes
/// (the caller writes them atomically). Errors are one line. Reads only files inside the
/// input's folder; [`write_baked_glb_with`] takes the importer's file-access options.
pub fn write_baked_glb(input: &Path, out: &BakeOutput) -> Result<Vec<u8>, BakeError> {
    write_baked_glb_with(input, out, &kiln_scene::ImportOptions::default())
}

/// [`write_baked_glb`], reading the buffers and images `input` names under `options`'
/// file-access rule (`allowed_dirs`: the folders `kiln bake --allow-path` admits), so that
/// the writer reads what the import read.
pub fn write_baked_glb_with(input: &Path, out: &BakeOutput, options: &kiln_scene::ImportOptions) -> Result<Vec<u8>, BakeError> {
    check::check_output(out)?;
    let raw = kiln_scene::import::load_raw_with(input, options).map_err(BakeError::Input)?;
    let mut doc = raw.json.clone();
    if !doc.is_object() {
        return Err(BakeError::NotAnObject { path: input.to_path_buf() });
    }
    previous::remove_previous_bake(&mut doc);

    let mut w = Writer::new(doc);
    // New data goes into BIN first; the original views are copied after it, all but those
    // the rewritten primitives left unused.
    let replaced = w.rewrite_primitives(&out.primitives)?;
    w.single_sided_copies(&out.sides_baked_apart)?;
    w.retire_accessors(replaced);
    w.copy_buffer_views(&raw.buffers)?;
    w.embed_uri_images(&raw)?;
    let ext = pages::lightmap_extension(&mut w, out)?;
    w.place_instances(&out.instances)?;
    w.finish_retired();
    register_extension(&mut w.doc, ext);

    let Writer { bin, mut doc, .. } = w;
    if bin.is_empty() {
        obj(&mut doc).remove("buffers");
    } else {
        obj(&mut doc).insert("buffers".into(), json!([{"byteLength": bin.len()}]));
    }
    drop_empty_arrays(&mut doc);
    let bytes = glb::glb(&doc, &bin)?;
    // Never hand back a file kiln itself would refuse (a light number past the scene's
    // lights, say): import it once, without decoding images.
    let options = kiln_scene::ImportOptions { skip_images: true, ..Default::default() };
    kiln_scene::load_from_bytes(&bytes, &raw.base, Path::new("the baked file"), &options).map_err(BakeError::WroteInvalid)?;
    Ok(bytes)
}

/// Puts `ext` at the root as `KILN_lightmaps` and lists the extension as used, not required:
/// viewers that do not know it still show the scene.
fn register_extension(doc: &mut Value, ext: Value) {
    obj(doc).entry("extensions").or_insert_with(|| json!({}));
    obj(&mut doc["extensions"]).insert(EXTENSION.into(), ext);
    let used = obj(doc).entry("extensionsUsed").or_insert_with(|| json!([]));
    if let Some(used) = used.as_array_mut() {
        if !used.iter().any(|e| e == EXTENSION) {
            used.push(EXTENSION.into());
        }
    }
    if let Some(req) = doc.get_mut("extensionsRequired").and_then(Value::as_array_mut) {
        req.retain(|e| e != EXTENSION);
    }
}
