//! `KILN_reflection_probes` (docs/FORMAT.md): the bake's reflection probes as a root
//! extension object naming, per probe and mip level, six RGBM PNG faces appended as images;
//! written beside `KILN_lightmaps` and replaced on a re-bake.

use super::format::ReflectionCapture;
use super::json::{arr, obj};
use super::writer::Writer;
use serde_json::{json, Value};

pub use super::pages::rgbm_png;

/// The extension's name.
pub const REFLECTION_EXTENSION: &str = "KILN_reflection_probes";

/// A box as `{"min": [...], "max": [...]}`.
fn aabb(b: &kiln_scene::Aabb) -> Value {
    json!({"min": b.min.to_array(), "max": b.max.to_array()})
}

/// Appends every probe's faces as images and puts the extension at the root (listed as used,
/// not required); with no probes, removes an earlier bake's object instead.
pub(super) fn register(w: &mut Writer, probes: &[ReflectionCapture]) {
    if let Some(e) = w.doc.get_mut("extensions").and_then(Value::as_object_mut) {
        e.remove(REFLECTION_EXTENSION);
    }
    if let Some(used) = w.doc.get_mut("extensionsUsed").and_then(Value::as_array_mut) {
        used.retain(|e| e != REFLECTION_EXTENSION);
    }
    if probes.is_empty() {
        return;
    }
    let mut list = Vec::new();
    for (i, p) in probes.iter().enumerate() {
        let levels: Vec<Value> = p
            .pngs
            .iter()
            .enumerate()
            .map(|(k, faces)| {
                let ids: Vec<usize> = faces
                    .iter()
                    .enumerate()
                    .map(|(f, png)| w.push_png(png.clone(), &format!("{REFLECTION_EXTENSION} {i} level {k} face {f}")))
                    .collect();
                json!(ids)
            })
            .collect();
        let mut v = json!({
            "position": p.position.to_array(),
            "influence": aabb(&p.influence),
            "size": p.size,
            "range": p.range as f64,
            "levels": levels,
        });
        if let Some(b) = &p.parallax {
            v["parallax"] = aabb(b);
        }
        list.push(v);
    }
    obj(&mut w.doc).entry("extensions").or_insert_with(|| json!({}));
    obj(&mut w.doc["extensions"]).insert(REFLECTION_EXTENSION.into(), json!({"version": 1, "probes": list}));
    arr(&mut w.doc, "extensionsUsed").push(REFLECTION_EXTENSION.into());
}
