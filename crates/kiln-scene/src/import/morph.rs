//! Morph targets, validated as hostile input: every target's accessors have the primitive's
//! vertex count (checked in `validate`), every primitive of a mesh has as many targets,
//! `mesh.weights` and `node.weights` give one weight per target, and a weights channel one
//! value per target per keyframe. Each disagreement is an error naming the counts.

use super::accessor::read_floats;
use crate::{Aabb, MorphTarget};
use glam::Vec3;

fn vec3s(f: &[f32]) -> Vec<Vec3> {
    f.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect()
}

/// The displacements of a primitive's targets, `count` per attribute.
pub(super) fn targets(p: &gltf::Primitive, buffers: &[Vec<u8>], count: usize) -> Result<Vec<MorphTarget>, String> {
    let mut out = Vec::new();
    for (t, target) in p.morph_targets().enumerate() {
        let read = |acc: Option<gltf::Accessor>, name: &str| -> Result<Option<Vec<Vec3>>, String> {
            let Some(acc) = acc else { return Ok(None) };
            let (data, n) = read_floats(&acc, buffers).map_err(|e| format!("targets[{t}].{name}: {e}"))?;
            if n != 3 {
                return Err(format!("targets[{t}].{name} has {n} components; morph displacements are VEC3"));
            }
            if data.len() / 3 != count {
                return Err(format!("targets[{t}].{name} has {} elements but POSITION has {count}", data.len() / 3));
            }
            if data.iter().any(|v| !v.is_finite()) {
                return Err(format!("targets[{t}].{name} holds NaN or infinite values"));
            }
            Ok(Some(vec3s(&data)))
        };
        let positions = read(target.positions(), "POSITION")?.unwrap_or_else(|| vec![Vec3::ZERO; count]);
        let normals = read(target.normals(), "NORMAL")?;
        let tangents = read(target.tangents(), "TANGENT")?;
        out.push(MorphTarget { bounds: Aabb::from_points(&positions), positions, normals, tangents });
    }
    Ok(out)
}

/// How many targets mesh `m`'s primitives have: the same for each (glTF 3.7.2.2).
pub(super) fn target_count(m: &gltf::Mesh) -> Result<usize, String> {
    let mut counts = m.primitives().map(|p| p.morph_targets().count());
    let first = counts.next().unwrap_or(0);
    if let Some((i, n)) = counts.enumerate().find(|(_, n)| *n != first) {
        return Err(format!(
            "mesh {}: primitive {} has {n} morph targets but primitive 0 has {first} (glTF requires the same number)",
            m.index(),
            i + 1
        ));
    }
    Ok(first)
}

/// `weights` (a mesh's or node's) must give one weight per target, all finite.
fn check_weights(whose: &str, weights: &[f32], targets: usize, mesh: usize) -> Result<(), String> {
    if weights.len() != targets {
        return Err(format!(
            "{whose} gives {} morph weights but mesh {mesh} has {targets} morph targets (glTF requires one weight per target)",
            weights.len()
        ));
    }
    if weights.iter().any(|w| !w.is_finite()) {
        return Err(format!("{whose}: its morph weights hold NaN or infinite values"));
    }
    Ok(())
}

/// Mesh `m`'s default weights: the file's `weights`, else zeros.
pub(super) fn mesh_weights(m: &gltf::Mesh) -> Result<Vec<f32>, String> {
    let targets = target_count(m)?;
    match m.weights() {
        Some(w) => {
            check_weights(&format!("mesh {}", m.index()), w, targets, m.index())?;
            Ok(w.to_vec())
        }
        None => Ok(vec![0.0; targets]),
    }
}

/// Node `n`'s own weights, if it gives them.
pub(super) fn node_weights(n: &gltf::Node) -> Result<Option<Vec<f32>>, String> {
    let Some(w) = n.weights() else { return Ok(None) };
    let Some(mesh) = n.mesh() else {
        return Err(format!("node {} gives morph weights but has no mesh (glTF requires one with morph targets)", n.index()));
    };
    check_weights(&format!("node {}", n.index()), w, target_count(&mesh)?, mesh.index())?;
    Ok(Some(w.to_vec()))
}

/// A weights channel's target: the morph target count of the animated node's mesh.
pub(super) fn channel_targets(node: &gltf::Node) -> Result<usize, String> {
    match node.mesh() {
        Some(m) if target_count(&m)? > 0 => target_count(&m),
        _ => Err(format!("it animates the morph weights of node {}, whose mesh has no morph targets", node.index())),
    }
}

/// A weights channel's output: `keys × per_key` values of `targets` floats each.
pub(super) fn check_channel_output(values: usize, keys: usize, per_key: usize, targets: usize) -> Result<(), String> {
    if !values.is_multiple_of(targets) {
        return Err(format!(
            "its weights output holds {values} floats, not a multiple of the mesh's {targets} morph targets (one weight per target per keyframe)"
        ));
    }
    if values != keys * per_key * targets {
        return Err(format!("{keys} keyframes need {} weights, the output accessor has {values}", keys * per_key * targets));
    }
    Ok(())
}
