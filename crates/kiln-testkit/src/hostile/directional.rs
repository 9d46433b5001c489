//! Direction pages (`KILN_lightmaps.directional`, docs/FORMAT.md): the triangle with one 2x2
//! lightmap page, its direction page and a soft direction page, broken one way per case. Each
//! must be refused naming its cause.

use super::build::*;
use super::Corpus;
use super::Expect::Reject;
use serde_json::{json, Value};

/// The triangle with a 2x2 image (0) and a 1x1 image (1), and a valid `KILN_lightmaps` of one
/// 2x2 page whose baked layer, direction page and soft direction page are image 0, changed by
/// `f`.
fn with_direction_pages(d: &mut Doc, f: impl FnOnce(&mut Value)) {
    let mut images = Vec::new();
    for side in [2, 1] {
        let view = d.view(&png(side, side, &vec![128; (4 * side * side) as usize]));
        images.push(json!({"bufferView": view, "mimeType": "image/png"}));
    }
    d.json["images"] = json!(images);
    let mut ext = json!({
        "version": 1,
        "encoding": {"type": "RGBM", "range": 1.0},
        "pages": [{"width": 2, "height": 2}],
        "layers": [{"kind": "baked", "images": [0], "range": 1.0}],
        "directional": {"images": [0], "soft": [0]},
    });
    f(&mut ext);
    d.json["extensions"] = json!({ "KILN_lightmaps": ext });
    d.json["extensionsUsed"] = json!(["KILN_lightmaps"]);
}

/// A case: its name, the cause its error must name, and how it breaks the extension.
type Case = (&'static str, &'static str, fn(&mut Value));

pub(super) fn direction_pages(c: &mut Corpus) {
    let cases: [Case; 5] = [
        ("soft_direction_wrong_size", "soft[0]: image 1 is 1x1 texels but its page", |e| e["directional"]["soft"] = json!([1])),
        ("soft_direction_count", "soft has 2 page images but the file has 1 pages", |e| e["directional"]["soft"] = json!([0, 0])),
        ("soft_direction_not_an_array", "directional.soft must be an array", |e| e["directional"]["soft"] = json!({"0": 0})),
        ("soft_direction_image_out_of_range", "soft[0]: image 7 does not exist", |e| e["directional"]["soft"] = json!([7])),
        ("direction_page_wrong_size", "images[0]: image 1 is 1x1 texels but its page", |e| e["directional"]["images"] = json!([1])),
    ];
    for (name, cause, f) in cases {
        c.tri(name, "directional", Reject(cause), |d| with_direction_pages(d, f));
    }
}
