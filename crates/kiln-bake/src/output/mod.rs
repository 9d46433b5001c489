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
//! Inside: `format` (what the file holds: [`BakeOutput`], the extension's name, the glTF
//! enums), `check` (preconditions), `previous` (an earlier bake's extension), `writer` (BIN,
//! views, accessors, retiring), `primitives` (rewritten geometry), `pages` (RGBM images,
//! [`kiln_scene::rgbm`], and the extension object), `json` (generic glTF JSON walks) and
//! `glb` (the container).

mod check;
mod ext_lightmap;
mod format;
mod glb;
mod json;
mod pages;
mod previous;
mod primitives;
mod probes;
mod reflections;
mod writer;

pub use ext_lightmap::{composite_pages, normalise, LightmapFormat, EXT_LIGHTMAP};
pub use format::{rgbm_range_of, BakeOutput, ReflectionCapture, WorldMapData, EXTENSION, FORMAT_VERSION};
pub use probes::{probe_extension, PROBE_EXTENSION};
pub use reflections::{rgbm_png, REFLECTION_EXTENSION};

use crate::error::BakeError;
use json::{drop_empty_arrays, obj};
use serde_json::{json, Value};
use std::path::Path;
use writer::Writer;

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
    write_baked_glb_as(input, out, options, LightmapFormat::Rgbm)
}

/// [`write_baked_glb_with`] in the lightmap encodings `format` names: kiln's RGBM
/// `KILN_lightmaps`, the draft `EXT_lightmap`, or both (`kiln bake --lightmap-format`).
pub fn write_baked_glb_as(
    input: &Path,
    out: &BakeOutput,
    options: &kiln_scene::ImportOptions,
    format: LightmapFormat,
) -> Result<Vec<u8>, BakeError> {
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
    let ext = if format.rgbm() { Some(pages::lightmap_extension(&mut w, out)?) } else { None };
    w.place_instances(&out.instances, format.rgbm())?;
    if format.ext() {
        ext_lightmap::write(&mut w, out)?;
    }
    w.finish_retired();
    if let Some(ext) = ext {
        register_extension(&mut w.doc, ext);
    }
    probes::register(&mut w.doc, out.probes.as_ref());
    reflections::register(&mut w, &out.reflections);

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
