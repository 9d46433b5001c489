//! Light probes (`KILN_light_probes`, docs/FORMAT.md): a field of two tetrahedra over five
//! probes on the triangle, broken one way per case. Each must be refused naming its cause.

use super::build::*;
use super::Corpus;
use super::Expect::Reject;
use serde_json::{json, Value};

/// A valid field: tetrahedra (0 1 2 3) and (1 2 3 4) sharing the face (1 2 3).
fn field() -> Value {
    json!({
        "version": 1,
        "positions": [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1],
        "sh": vec![0.1; 27 * 5],
        "tetrahedra": [0, 1, 2, 3, 1, 2, 3, 4],
        "neighbors": [1, -1, -1, -1, -1, -1, -1, 0],
        "cuts": [],
    })
}

/// The triangle with `field()` changed by `f`.
fn with_probes(d: &mut Doc, f: impl FnOnce(&mut Value)) {
    let mut p = field();
    f(&mut p);
    d.json["extensions"] = json!({ "KILN_light_probes": p });
    d.json["extensionsUsed"] = json!(["KILN_light_probes"]);
}

/// A case: its name, the cause its error must name, and how it breaks the field.
type Case = (&'static str, &'static str, fn(&mut Value));

pub(super) fn probes(c: &mut Corpus) {
    let cases: [Case; 16] = [
        ("probes_without_lightmaps", "needs the file's KILN_lightmaps", |_| {}),
        ("probe_index_out_of_range", "names probe 9", |p| p["tetrahedra"][3] = json!(9)),
        ("probe_tetrahedron_inverted", "degenerate or inverted", |p| p["tetrahedra"] = json!([1, 0, 2, 3, 1, 2, 3, 4])),
        ("probe_tetrahedron_flat", "degenerate or inverted", |p| p["positions"][11] = json!(0)),
        ("probe_sh_infinite", "not all finite", |p| p["sh"][4] = json!(1e300)),
        ("probe_sh_not_a_number", "sh[4] is not a number", |p| p["sh"][4] = json!("NaN")),
        ("probe_sh_count", "5 probes but 4 SH sets", |p| p["sh"] = json!(vec![0.1; 27 * 4])),
        ("probe_adjacency_one_sided", "adjacency disagrees", |p| p["neighbors"][7] = json!(-1)),
        ("probe_adjacency_wrong_face", "adjacency disagrees", |p| p["neighbors"] = json!([1, -1, -1, -1, 0, -1, -1, -1])),
        ("probe_neighbor_out_of_range", "does not exist", |p| p["neighbors"][0] = json!(7)),
        ("probe_neighbor_itself", "names itself", |p| p["neighbors"] = json!([0, -1, -1, -1, -1, -1, -1, -1])),
        ("probe_cut_not_a_plane", "cut plane", |p| p["cuts"] = json!([[0, 0, 0, 0, 1]])),
        ("probe_position_infinite", "probe 0's position is not finite", |p| p["positions"][0] = json!(1e300)),
        ("probe_tetrahedra_truncated", "not a multiple of 4", |p| p["tetrahedra"] = json!([0, 1, 2, 3, 1, 2, 3])),
        ("probe_index_negative", "not an integer of at least 0", |p| p["tetrahedra"][0] = json!(-1)),
        ("probe_adjacency_count", "2 tetrahedra but 1 adjacency rows", |p| p["neighbors"] = json!([1, -1, -1, -1])),
    ];
    for (name, cause, f) in cases {
        c.tri(name, "probes", Reject(cause), |d| with_probes(d, f));
    }
}
