//! `KILN_light_probes` (docs/FORMAT.md): the bake's probe field as a root extension object of
//! flat JSON number arrays, written beside `KILN_lightmaps` and replaced on a re-bake.

use super::json::obj;
use kiln_probes::ProbeField;
use serde_json::{json, Number, Value};

/// The extension's name.
pub const PROBE_EXTENSION: &str = "KILN_light_probes";

/// A float as its shortest f32 decimal (`0.1`, not `0.10000000149011612`); non-finite ones
/// never reach here ([`ProbeField::new`] refuses them).
fn num(x: f32) -> Value {
    Number::from_f64(format!("{x}").parse::<f64>().unwrap_or(0.0)).map_or(Value::Null, Value::Number)
}

/// The extension object of `field`.
pub fn probe_extension(field: &ProbeField) -> Value {
    let positions: Vec<Value> = field.positions.iter().flat_map(|p| p.to_array()).map(num).collect();
    let sh: Vec<Value> = field.sh.iter().flat_map(|s| s.0.iter().flat_map(|c| c.to_array())).map(num).collect();
    let tets: Vec<u32> = field.tets.iter().flatten().copied().collect();
    let neighbors: Vec<i32> = field.neighbors.iter().flatten().copied().collect();
    let cuts: Vec<Value> = field
        .cuts
        .iter()
        .enumerate()
        .filter_map(|(t, c)| c.map(|c| Value::Array([json!(t)].into_iter().chain(c.to_array().map(num)).collect())))
        .collect();
    json!({
        "version": 1,
        "positions": positions,
        "sh": sh,
        "tetrahedra": tets,
        "neighbors": neighbors,
        "cuts": cuts,
    })
}

/// Puts `field` at the root, listed as used (not required), or removes an earlier bake's.
pub(super) fn register(doc: &mut Value, field: Option<&ProbeField>) {
    if let Some(e) = doc.get_mut("extensions").and_then(Value::as_object_mut) {
        e.remove(PROBE_EXTENSION);
    }
    if let Some(used) = doc.get_mut("extensionsUsed").and_then(Value::as_array_mut) {
        used.retain(|e| e != PROBE_EXTENSION);
    }
    let Some(field) = field else { return };
    obj(doc).entry("extensions").or_insert_with(|| json!({}));
    obj(&mut doc["extensions"]).insert(PROBE_EXTENSION.into(), probe_extension(field));
    if let Some(used) = obj(doc).entry("extensionsUsed").or_insert_with(|| json!([])).as_array_mut() {
        used.push(PROBE_EXTENSION.into());
    }
}
