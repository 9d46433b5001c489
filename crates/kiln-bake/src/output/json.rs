//! Generic glTF JSON helpers: objects and arrays made on demand, and every place a document
//! names a bufferView or an accessor (so that indices can be found, renumbered or retired
//! without a typed model that would drop what it does not know).

use serde_json::{json, Map, Value};
use std::collections::BTreeSet;

/// `v` as an object, made one (empty) when it is not.
pub(super) fn obj(v: &mut Value) -> &mut Map<String, Value> {
    if !v.is_object() {
        *v = json!({});
    }
    v.as_object_mut().unwrap()
}

/// The array `doc[key]`, created when missing.
pub(super) fn arr<'a>(doc: &'a mut Value, key: &str) -> &'a mut Vec<Value> {
    let v = obj(doc).entry(key).or_insert_with(|| json!([]));
    if !v.is_array() {
        *v = json!([]);
    }
    v.as_array_mut().unwrap()
}

/// An index value: a non-negative integer that fits `usize`.
pub(super) fn index_of(v: Option<&Value>) -> Option<usize> {
    v.and_then(Value::as_u64).and_then(|i| usize::try_from(i).ok())
}

/// glTF's top-level arrays must not be empty when present.
pub(super) fn drop_empty_arrays(doc: &mut Value) {
    let o = obj(doc);
    o.retain(|_, v| !matches!(v, Value::Array(a) if a.is_empty()));
}

/// Every place a glTF document names a bufferView.
pub(super) fn buffer_view_refs(doc: &mut Value, mut f: impl FnMut(&mut Value)) {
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

/// Every place a glTF document names an accessor.
pub(super) fn accessor_refs(doc: &mut Value, mut f: impl FnMut(&mut Value)) {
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
pub(super) type Refs = fn(&mut Value, &mut dyn FnMut(&mut Value));

/// The indices `refs` names in `doc`.
pub(super) fn referenced(doc: &mut Value, refs: Refs) -> BTreeSet<usize> {
    let mut set = BTreeSet::new();
    refs(doc, &mut |v| set.extend(index_of(Some(&*v))));
    set
}
