//! Skins, animation clips (morph weights among them, checked in `morph`) and per-vertex
//! influences, validated as hostile input: joint
//! indices past the joint count, too few inverse bind matrices, keyframe times that go
//! backwards and NaN in animation data are errors; weights that do not sum to 1 and more
//! influences than fit are repaired, with a warning.

use super::accessor::read_floats;
use crate::{AnimatedPath, Animation, Channel, Influences, Interpolation, Scene, Skin, MAX_INFLUENCES};
use glam::Mat4;
use gltf::animation::Property;

pub(super) fn skin(s: &gltf::Skin, buffers: &[Vec<u8>]) -> Result<Skin, String> {
    let joints: Vec<usize> = s.joints().map(|j| j.index()).collect();
    if joints.is_empty() {
        return Err(format!("skin {} has no joints", s.index()));
    }
    let inverse_bind = match s.inverse_bind_matrices() {
        None => vec![Mat4::IDENTITY; joints.len()],
        Some(acc) => {
            if acc.data_type() != gltf::accessor::DataType::F32 {
                return Err(format!("skin {}: inverseBindMatrices must be FLOAT MAT4, not {:?}", s.index(), acc.data_type()));
            }
            let (m, n) = read_floats(&acc, buffers).map_err(|e| format!("skin {} inverseBindMatrices: {e}", s.index()))?;
            if n != 16 {
                return Err(format!("skin {}: inverseBindMatrices must be MAT4", s.index()));
            }
            if m.len() / 16 < joints.len() {
                return Err(format!("skin {} has {} joints but only {} inverse bind matrices", s.index(), joints.len(), m.len() / 16));
            }
            if m.iter().any(|v| !v.is_finite()) {
                return Err(format!("skin {}: inverseBindMatrices hold NaN or infinite values", s.index()));
            }
            m.chunks_exact(16).take(joints.len()).map(Mat4::from_cols_slice).collect()
        }
    };
    Ok(Skin { name: s.name().map(String::from), joints, inverse_bind, skeleton: s.skeleton().map(|n| n.index()) })
}

pub(super) fn animation(a: &gltf::Animation, buffers: &[Vec<u8>]) -> Result<Animation, String> {
    let err = |c: usize, e: String| format!("animation {} channel {c}: {e}", a.index());
    let mut channels = Vec::new();
    let (mut start, mut end) = (f32::INFINITY, f32::NEG_INFINITY);
    for (ci, ch) in a.channels().enumerate() {
        let path = match ch.target().property() {
            Property::Translation => AnimatedPath::Translation,
            Property::Rotation => AnimatedPath::Rotation,
            Property::Scale => AnimatedPath::Scale,
            Property::MorphTargetWeights => AnimatedPath::Weights,
        };
        let sampler = ch.sampler();
        let (times, n) = read_floats(&sampler.input(), buffers).map_err(|e| err(ci, e))?;
        if n != 1 {
            return Err(err(ci, "keyframe times must be scalars".into()));
        }
        if times.is_empty() {
            return Err(err(ci, "it has no keyframes".into()));
        }
        if let Some(bad) = times.iter().find(|t| !t.is_finite()) {
            return Err(err(ci, format!("keyframe time {bad} is not finite (NaN in animation data)")));
        }
        if times[0] < 0.0 {
            return Err(err(ci, format!("keyframe time {} is negative (glTF requires times >= 0)", times[0])));
        }
        if let Some(i) = (1..times.len()).find(|&i| times[i] <= times[i - 1]) {
            return Err(err(ci, format!("keyframe times must be strictly increasing, but {} follows {}", times[i], times[i - 1])));
        }
        let interpolation = match sampler.interpolation() {
            gltf::animation::Interpolation::Step => Interpolation::Step,
            gltf::animation::Interpolation::Linear => Interpolation::Linear,
            gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
        };
        let (values, comps) = read_floats(&sampler.output(), buffers).map_err(|e| err(ci, e))?;
        let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
        if path == AnimatedPath::Weights {
            // One scalar per morph target per keyframe (glTF 3.11.2).
            let targets = super::morph::channel_targets(&ch.target().node()).map_err(|e| err(ci, e))?;
            if comps != 1 {
                return Err(err(ci, format!("weights values are scalars, not {comps}-component vectors")));
            }
            super::morph::check_channel_output(values.len(), times.len(), per_key, targets).map_err(|e| err(ci, e))?;
        }
        let want = match path {
            AnimatedPath::Rotation => 4,
            AnimatedPath::Weights => 1,
            _ => 3,
        };
        if comps != want {
            return Err(err(ci, format!("{path:?} values need {want} components, not {comps}")));
        }
        if path != AnimatedPath::Weights && values.len() != times.len() * per_key * comps {
            return Err(err(
                ci,
                format!(
                    "{} keyframes need {} values, the output accessor has {}",
                    times.len(),
                    times.len() * per_key,
                    values.len() / comps
                ),
            ));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(err(ci, "its values hold NaN or infinite numbers".into()));
        }
        if path == AnimatedPath::Rotation {
            // Cubic spline tangents may be anything; keyframe values are unit quaternions, and
            // a zero one normalises to NaN.
            let value_at = if per_key == 3 { 1 } else { 0 };
            for (k, key) in values.chunks_exact(4 * per_key).enumerate() {
                let q = &key[4 * value_at..4 * value_at + 4];
                if q.iter().map(|x| x * x).sum::<f32>() < 1e-12 {
                    return Err(err(ci, format!("rotation keyframe {k} is a zero quaternion, not a rotation")));
                }
            }
        }
        start = start.min(times[0]);
        end = end.max(*times.last().unwrap());
        channels.push(Channel { node: ch.target().node().index(), path, interpolation, times, values });
    }
    if start > end {
        (start, end) = (0.0, 0.0);
    }
    Ok(Animation { name: a.name().map(String::from), channels, start, end })
}

/// Reads JOINTS_n/WEIGHTS_n into [`Influences`]: every set, the largest [`MAX_INFLUENCES`]
/// kept per vertex, weights renormalised to sum to 1.
pub(super) fn influences(
    p: &gltf::Primitive,
    buffers: &[Vec<u8>],
    count: usize,
    warnings: &mut Vec<String>,
) -> Result<Option<Influences>, String> {
    use gltf::mesh::Semantic;
    let mut sets = Vec::new();
    for set in 0.. {
        let (Some(j), Some(w)) = (p.get(&Semantic::Joints(set)), p.get(&Semantic::Weights(set))) else { break };
        let (joints, jn) = read_floats(&j, buffers).map_err(|e| format!("JOINTS_{set}: {e}"))?;
        let (weights, wn) = read_floats(&w, buffers).map_err(|e| format!("WEIGHTS_{set}: {e}"))?;
        if jn != 4 || wn != 4 || joints.len() != count * 4 || weights.len() != count * 4 {
            return Err(format!("JOINTS_{set}/WEIGHTS_{set} must be VEC4 with one element per vertex"));
        }
        if weights.iter().any(|w| !w.is_finite()) {
            return Err(format!("WEIGHTS_{set} holds NaN or infinite values"));
        }
        sets.push((joints, weights));
    }
    if sets.is_empty() {
        return Ok(None);
    }
    let mut out =
        Influences { joints: vec![0; count * MAX_INFLUENCES], weights: vec![0.0; count * MAX_INFLUENCES], max_used: 1, max_in_file: 0 };
    let (mut renormalised, mut reduced, mut unweighted) = (false, false, false);
    let mut pairs: Vec<(u16, f32)> = Vec::with_capacity(4 * sets.len());
    for v in 0..count {
        pairs.clear();
        for (joints, weights) in &sets {
            for k in 0..4 {
                let w = weights[v * 4 + k];
                if w > 0.0 {
                    pairs.push((joints[v * 4 + k] as u16, w));
                }
            }
        }
        out.max_in_file = out.max_in_file.max(pairs.len());
        // Largest first; ties by joint so the result does not depend on the set order.
        pairs.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        if pairs.len() > MAX_INFLUENCES {
            pairs.truncate(MAX_INFLUENCES);
            reduced = true;
        }
        let sum: f32 = pairs.iter().map(|p| p.1).sum();
        if pairs.is_empty() {
            // No weight at all: follow the first joint rather than collapse to the origin.
            pairs.push((0, 1.0));
            unweighted = true;
        } else if (sum - 1.0).abs() > 1e-3 {
            renormalised = true;
        }
        let total: f32 = pairs.iter().map(|p| p.1).sum();
        for (k, (j, w)) in pairs.iter().enumerate() {
            out.joints[v * MAX_INFLUENCES + k] = *j;
            out.weights[v * MAX_INFLUENCES + k] = w / total;
        }
        out.max_used = out.max_used.max(pairs.len());
    }
    if reduced {
        warnings.push(format!(
            "a primitive has up to {} influences per vertex; kept the {MAX_INFLUENCES} largest and renormalised",
            out.max_in_file
        ));
    }
    if renormalised {
        warnings.push("a primitive's skin weights do not sum to 1; renormalised them".into());
    }
    if unweighted {
        warnings.push("a primitive has vertices with no skin weight; they follow the skin's first joint".into());
    }
    Ok(Some(out))
}

/// Every skinned node's primitives must only name joints its skin has.
pub(super) fn check_bindings(scene: &Scene) -> Result<(), String> {
    for (ni, node) in scene.nodes.iter().enumerate() {
        let (Some(mesh), Some(skin)) = (node.mesh, node.skin) else { continue };
        let joint_count = scene.skins[skin].joints.len();
        for (pi, p) in scene.meshes[mesh].primitives.iter().enumerate() {
            if let Some(inf) = &p.influences {
                if let Some(j) = inf.joints.iter().zip(&inf.weights).filter(|(_, w)| **w > 0.0).map(|(j, _)| *j).max() {
                    if j as usize >= joint_count {
                        return Err(format!(
                            "node {ni}: mesh {mesh} primitive {pi} names joint {j}, past the {joint_count} joints of skin {skin}"
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}
