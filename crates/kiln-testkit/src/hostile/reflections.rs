//! Reflection probes (`KILN_reflection_probes`, docs/FORMAT.md): one probe of size 2 over a
//! 2x2 and a 1x1 image, broken one way per case. Each must be refused naming its cause.

use super::build::*;
use super::Corpus;
use super::Expect::Reject;
use serde_json::{json, Value};

/// A valid probe: level 0 six times image 0 (2x2), level 1 six times image 1 (1x1).
fn probe() -> Value {
    json!({
        "position": [0, 0, 0],
        "influence": {"min": [-1, -1, -1], "max": [1, 1, 1]},
        "parallax": {"min": [-1, -1, -1], "max": [1, 1, 1]},
        "size": 2,
        "range": 4.0,
        "levels": [[0, 0, 0, 0, 0, 0], [1, 1, 1, 1, 1, 1]],
    })
}

/// The triangle with the two images and `probe()` changed by `f`.
fn with_reflections(d: &mut Doc, f: impl FnOnce(&mut Value)) {
    let mut images = Vec::new();
    for side in [2, 1] {
        let view = d.view(&png(side, side, &vec![100; (4 * side * side) as usize]));
        images.push(json!({"bufferView": view, "mimeType": "image/png"}));
    }
    d.json["images"] = json!(images);
    let mut ext = json!({"version": 1, "probes": [probe()]});
    f(&mut ext);
    d.json["extensions"] = json!({ "KILN_reflection_probes": ext });
    d.json["extensionsUsed"] = json!(["KILN_reflection_probes"]);
}

/// A case: its name, the cause its error must name, and how it breaks the extension.
type Case = (&'static str, &'static str, fn(&mut Value));

pub(super) fn reflections(c: &mut Corpus) {
    let cases: [Case; 11] = [
        ("reflection_without_lightmaps", "needs the file's KILN_lightmaps", |_| {}),
        ("reflection_version", "version must be 1", |e| e["version"] = json!(2)),
        ("reflection_image_out_of_range", "image 9 does not exist", |e| e["probes"][0]["levels"][0][3] = json!(9)),
        ("reflection_size_not_power_of_two", "size must be a power of two", |e| e["probes"][0]["size"] = json!(3)),
        ("reflection_face_wrong_size", "is 2x2 texels but level 1", |e| e["probes"][0]["levels"][1][2] = json!(0)),
        ("reflection_position_nan", "position must be 3 finite numbers", |e| e["probes"][0]["position"][1] = json!("NaN")),
        ("reflection_position_infinite", "position must be 3 finite numbers", |e| e["probes"][0]["position"][0] = json!(1e300)),
        ("reflection_chain_incomplete", "complete mip chain", |e| e["probes"][0]["levels"] = json!([[0, 0, 0, 0, 0, 0]])),
        ("reflection_level_not_six", "array of 6 image indices", |e| e["probes"][0]["levels"][1] = json!([1, 1, 1])),
        ("reflection_range_zero", "range must be a positive finite number", |e| e["probes"][0]["range"] = json!(0)),
        ("reflection_box_inverted", "must not exceed", |e| e["probes"][0]["influence"]["min"][2] = json!(5)),
    ];
    for (name, cause, f) in cases {
        c.tri(name, "reflections", Reject(cause), |d| with_reflections(d, f));
    }
}
