//! Re-baking a baked file: the previous `KILN_lightmaps` (and `KILN_reflection_probes`) goes,
//! with the images only they used.

use super::format::EXTENSION;
use super::json::{arr, buffer_view_refs, index_of, obj};
use super::reflections::REFLECTION_EXTENSION;
use serde_json::Value;
use std::collections::BTreeSet;

/// Removes the `KILN_lightmaps` of a previous bake: the root and node objects, and the images
/// they named that no texture uses (with the bufferViews only those images used).
pub(super) fn remove_previous_bake(doc: &mut Value) {
    let reflections = doc.get_mut("extensions").and_then(Value::as_object_mut).and_then(|e| e.remove(REFLECTION_EXTENSION));
    let Some(old) = doc.get_mut("extensions").and_then(Value::as_object_mut).and_then(|e| e.remove(EXTENSION)) else {
        strip_node_extensions(doc);
        return;
    };
    strip_node_extensions(doc);
    let mut old_images = bake_images(&old);
    // The reflection probes' faces: every level's six images.
    for p in reflections.iter().flat_map(|r| r.get("probes").and_then(Value::as_array)).flatten() {
        let levels = p.get("levels").and_then(Value::as_array).into_iter().flatten();
        old_images.extend(levels.flat_map(|l| l.as_array().into_iter().flatten().filter_map(|v| index_of(Some(v)))));
    }
    let mut used = BTreeSet::new();
    texture_sources(doc, &mut |s| used.extend(index_of(Some(&*s))));
    let image_count = doc.get("images").and_then(Value::as_array).map_or(0, Vec::len);
    let remove: BTreeSet<usize> = old_images.into_iter().filter(|i| *i < image_count && !used.contains(i)).collect();
    if remove.is_empty() {
        return;
    }
    let removed_views = remove_images(doc, &remove, image_count);
    // Drop the bufferViews only the removed images used.
    let mut still_used = BTreeSet::new();
    buffer_view_refs(doc, |v| still_used.extend(index_of(Some(&*v))));
    let drop: BTreeSet<usize> = removed_views.difference(&still_used).copied().collect();
    if !drop.is_empty() {
        remove_views(doc, &drop);
    }
}

/// The images a `KILN_lightmaps` object names: its layers' pages and its world maps.
fn bake_images(ext: &Value) -> BTreeSet<usize> {
    let mut images = BTreeSet::new();
    if let Some(layers) = ext.get("layers").and_then(Value::as_array) {
        for l in layers {
            images.extend(l.get("images").and_then(Value::as_array).into_iter().flatten().filter_map(|v| index_of(Some(v))));
        }
    }
    if let Some(maps) = ext.get("worldMaps").and_then(Value::as_array) {
        images.extend(maps.iter().filter_map(|m| index_of(m.get("image"))));
    }
    images
}

/// Texture sources, core and in texture extensions (EXT_texture_webp, KHR_texture_basisu...).
fn texture_sources(doc: &mut Value, f: &mut dyn FnMut(&mut Value)) {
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
}

/// The new index of each of `count` entries once those in `remove` are gone.
fn renumbering(count: usize, remove: &BTreeSet<usize>) -> Vec<Option<usize>> {
    let mut next = 0;
    (0..count)
        .map(|i| {
            if remove.contains(&i) {
                None
            } else {
                next += 1;
                Some(next - 1)
            }
        })
        .collect()
}

/// Removes the images in `remove` (of `image_count`) and renumbers texture sources; returns
/// the bufferViews the removed images used.
fn remove_images(doc: &mut Value, remove: &BTreeSet<usize>, image_count: usize) -> BTreeSet<usize> {
    let remap = renumbering(image_count, remove);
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
    removed_views
}

/// Removes the bufferViews in `drop` and renumbers every reference to the others.
fn remove_views(doc: &mut Value, drop: &BTreeSet<usize>) {
    let view_count = doc.get("bufferViews").and_then(Value::as_array).map_or(0, Vec::len);
    let view_remap = renumbering(view_count, drop);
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
