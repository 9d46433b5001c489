//! Morph targets whose counts disagree (glTF 3.7.2.2, 3.11.2): weights that do not give one
//! weight per target, primitives of one mesh with different target counts, and weights
//! channels whose output is not one value per target per keyframe; and valid morphs, which
//! must draw and bake.

use super::build::*;
use super::Corpus;
use super::Expect::{Accept, Reject};
use serde_json::json;

/// The triangle with two targets (the first lifts vertex 2 along Z, the second moves it
/// along X), mesh weights [0.5, 0.25], and optionally a weights channel of `keys` keyframes
/// whose output holds `outputs` scalars.
fn morphed(d: &mut Doc, channel: Option<(usize, usize, &str)>) {
    let lift = d.accessor(
        &f32s(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5]),
        json!({"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0.5]}),
    );
    let slide = d.accessor(
        &f32s(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0]),
        json!({"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [0.3, 0, 0]}),
    );
    d.json["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": lift}, {"POSITION": slide}]);
    d.json["meshes"][0]["weights"] = json!([0.5, 0.25]);
    if let Some((keys, outputs, interpolation)) = channel {
        let times: Vec<f32> = (0..keys).map(|k| k as f32 * 0.5).collect();
        let values: Vec<f32> = (0..outputs).map(|k| (k % 3) as f32 * 0.4).collect();
        let max = *times.last().unwrap();
        let input = d.accessor(&f32s(&times), json!({"componentType": 5126, "count": keys, "type": "SCALAR", "min": [0.0], "max": [max]}));
        let output = d.accessor(&f32s(&values), json!({"componentType": 5126, "count": outputs, "type": "SCALAR"}));
        d.json["animations"] = json!([{
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
            "samplers": [{"input": input, "output": output, "interpolation": interpolation}]
        }]);
    }
}

pub(super) fn morph_targets(c: &mut Corpus) {
    c.tri("morph_valid_mesh_weights", "morph", Accept, |d| morphed(d, None));
    c.tri("morph_valid_node_weights", "morph", Accept, |d| {
        morphed(d, None);
        d.json["nodes"][0]["weights"] = json!([1.0, -0.5]);
    });
    c.tri("morph_valid_weights_channel", "morph", Accept, |d| morphed(d, Some((3, 6, "LINEAR"))));
    c.tri("morph_valid_weights_cubic_spline", "morph", Accept, |d| morphed(d, Some((2, 12, "CUBICSPLINE"))));
    c.tri("morph_mesh_weights_count_differs", "morph", Reject("gives 3 morph weights but mesh 0 has 2 morph targets"), |d| {
        morphed(d, None);
        d.json["meshes"][0]["weights"] = json!([0.5, 0.25, 1.0]);
    });
    c.tri("morph_node_weights_count_differs", "morph", Reject("node 0 gives 1 morph weights but mesh 0 has 2"), |d| {
        morphed(d, None);
        d.json["nodes"][0]["weights"] = json!([0.5]);
    });
    c.tri("morph_node_weights_without_targets", "morph", Reject("node 0 gives 2 morph weights but mesh 0 has 0"), |d| {
        d.json["nodes"][0]["weights"] = json!([0.5, 0.5]);
    });
    c.tri("morph_weights_not_finite", "morph", Reject(""), |d| {
        morphed(d, None);
        d.json["meshes"][0]["weights"] = json!([0.5, 1e39]);
    });
    c.tri("morph_primitives_disagree_on_targets", "morph", Reject("primitive 1 has 0 morph targets but primitive 0 has 2"), |d| {
        morphed(d, None);
        let p = d.json["meshes"][0]["primitives"][0].clone();
        let mut second = p.clone();
        second.as_object_mut().unwrap().remove("targets");
        d.json["meshes"][0]["primitives"] = json!([p, second]);
    });
    c.tri("morph_target_not_finite", "morph", Reject("NaN or infinite"), |d| {
        morphed(d, None);
        let bad = d.accessor(
            &f32s(&[0.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]),
            json!({"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]}),
        );
        d.json["meshes"][0]["primitives"][0]["targets"][1]["NORMAL"] = json!(bad);
    });
    c.tri("morph_weights_channel_not_a_multiple", "morph", Reject("not a multiple of the mesh's 2 morph targets"), |d| {
        morphed(d, Some((3, 5, "LINEAR")))
    });
    c.tri("morph_weights_channel_output_short", "morph", Reject("3 keyframes need 6 weights"), |d| morphed(d, Some((3, 4, "LINEAR"))));
    c.tri("morph_weights_channel_cubic_untripled", "morph", Reject("2 keyframes need 12 weights"), |d| {
        morphed(d, Some((2, 4, "CUBICSPLINE")))
    });
    c.tri("morph_weights_channel_without_targets", "morph", Reject("whose mesh has no morph targets"), |d| {
        morphed(d, Some((2, 4, "LINEAR")));
        remove(&mut d.json, "/meshes/0/primitives/0/targets");
        remove(&mut d.json, "/meshes/0/weights");
    });
}
