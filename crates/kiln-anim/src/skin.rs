//! CPU linear-blend skinning, with the same mathematics as the vertex shaders: the
//! influences' joint matrices are blended, positions go through the blend, and normals go
//! through its cofactor matrix (the inverse transpose up to scale), which keeps them
//! perpendicular to the surface under non-uniform scale.

use glam::{Mat3, Mat4, Vec3};
use kiln_scene::{Aabb, Primitive, Scene};

/// Σ w_i M_i for one vertex, with helpers for positions and normals.
#[derive(Clone, Copy, Debug)]
pub struct BlendedMatrix(
    /// The blended matrix itself.
    pub Mat4,
);

impl BlendedMatrix {
    /// Blends `joints` by the vertex's (joint index, weight) influences; the weights are used
    /// as given (the importer has already normalised them).
    pub fn new(joints: &[Mat4], influences: impl Iterator<Item = (u16, f32)>) -> Self {
        let mut m = Mat4::ZERO;
        for (j, w) in influences {
            m += joints[j as usize] * w;
        }
        Self(m)
    }

    /// A bind-pose position, skinned.
    pub fn position(&self, p: Vec3) -> Vec3 {
        self.0.transform_point3(p)
    }

    /// Cofactor of the 3x3 part times n, normalised: columns c0, c1, c2 give the rows
    /// c1 x c2, c2 x c0, c0 x c1, which is det(M) * inverse(M)^T without a division; the sign
    /// of det keeps mirrored joints from turning normals inside out.
    pub fn normal(&self, n: Vec3) -> Vec3 {
        let m = Mat3::from_mat4(self.0);
        let (c0, c1, c2) = (m.x_axis, m.y_axis, m.z_axis);
        let sign = if c0.dot(c1.cross(c2)) < 0.0 { -1.0 } else { 1.0 };
        (c1.cross(c2) * n.x + c2.cross(c0) * n.y + c0.cross(c1) * n.z).normalize_or_zero() * sign
    }
}

/// Skinned mesh-space positions and normals of `p`'s base shape under `joints` (from
/// [`crate::joint_matrices`]; [`pose_primitive`] morphs first). An unskinned primitive comes
/// back unchanged.
pub fn skin_primitive(p: &Primitive, joints: &[Mat4]) -> (Vec<Vec3>, Vec<Vec3>) {
    let Some(inf) = &p.influences else { return (p.positions.clone(), p.normals.clone()) };
    (0..p.positions.len())
        .map(|v| {
            let m = BlendedMatrix::new(joints, inf.vertex(v));
            (m.position(p.positions[v]), m.normal(p.normals[v]))
        })
        .unzip()
}

/// Posed mesh-space positions and normals of `p`: morphed by `weights` first, then skinned by
/// `joints` (glTF 3.7.3: morph targets apply before skinning). Either may be empty.
pub fn pose_primitive(p: &Primitive, weights: &[f32], joints: &[Mat4]) -> (Vec<Vec3>, Vec<Vec3>) {
    if p.targets.is_empty() || weights.iter().all(|&w| w == 0.0) {
        return skin_primitive(p, joints);
    }
    let m = p.morphed(weights);
    let morphed = Primitive { positions: m.positions, normals: m.normals, ..Primitive::default() };
    let Some(inf) = &p.influences else { return (morphed.positions, morphed.normals) };
    (0..morphed.positions.len())
        .map(|v| {
            let b = BlendedMatrix::new(joints, inf.vertex(v));
            (b.position(morphed.positions[v]), b.normal(morphed.normals[v]))
        })
        .unzip()
}

/// Whether node `node`'s mesh is drawn morphed: it has targets and a weight that is not 0.
pub fn is_morphed(scene: &Scene, node: usize) -> bool {
    let Some(m) = scene.nodes[node].mesh.map(|m| &scene.meshes[m]) else { return false };
    !m.weights.is_empty() && kiln_scene::node_weights(&scene.nodes[node], m).iter().any(|&w| w != 0.0)
}

/// A static copy of the scene in its current pose: every skinned or morphed mesh instance gets
/// its own mesh holding the CPU-posed vertices (morphed, then skinned), and no node is skinned
/// or morphed any more.
pub fn skinned_snapshot(scene: &Scene) -> Scene {
    let mut out = scene.clone();
    for inst in scene.mesh_instances() {
        let morphed = is_morphed(scene, inst.node);
        if inst.skin.is_none() && !morphed {
            continue;
        }
        let joints = if inst.skin.is_some() { crate::joint_matrices(scene, inst.node) } else { Vec::new() };
        let weights = kiln_scene::node_weights(&scene.nodes[inst.node], &scene.meshes[inst.mesh]).to_vec();
        let mut mesh = scene.meshes[inst.mesh].clone();
        for p in &mut mesh.primitives {
            if p.influences.is_some() || morphed {
                let (pos, nrm) = pose_primitive(p, &weights, if p.influences.is_some() { &joints } else { &[] });
                if morphed {
                    p.tangents = p.morphed(&weights).tangents;
                }
                p.bounds = Aabb::from_points(&pos);
                p.positions = pos;
                p.normals = nrm;
                p.influences = None;
                p.targets.clear();
            }
        }
        mesh.weights.clear();
        out.meshes.push(mesh);
        out.nodes[inst.node].mesh = Some(out.meshes.len() - 1);
        out.nodes[inst.node].skin = None;
        out.nodes[inst.node].weights = None;
    }
    out
}

/// World bounds of the scene in its current pose (skinned and morphed meshes where the pose
/// put them).
pub fn skinned_bounds(scene: &Scene) -> Aabb {
    if scene.nodes.iter().enumerate().all(|(i, n)| n.skin.is_none() && !is_morphed(scene, i)) {
        scene.bounds()
    } else {
        skinned_snapshot(scene).bounds()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kiln_scene::{Influences, MAX_INFLUENCES};

    fn prim(positions: Vec<Vec3>, normals: Vec<Vec3>, weights: &[&[(u16, f32)]]) -> Primitive {
        let mut inf = Influences {
            joints: vec![0; positions.len() * MAX_INFLUENCES],
            weights: vec![0.0; positions.len() * MAX_INFLUENCES],
            max_used: 2,
            max_in_file: 2,
        };
        for (v, ws) in weights.iter().enumerate() {
            for (k, (j, w)) in ws.iter().enumerate() {
                inf.joints[v * MAX_INFLUENCES + k] = *j;
                inf.weights[v * MAX_INFLUENCES + k] = *w;
            }
        }
        Primitive { positions, normals, influences: Some(inf), ..Default::default() }
    }

    #[test]
    fn positions_blend_linearly_between_joints() {
        let joints = [Mat4::IDENTITY, Mat4::from_translation(Vec3::new(0.0, 2.0, 0.0))];
        let p = prim(vec![Vec3::X, Vec3::X], vec![Vec3::Y; 2], &[&[(0, 1.0)], &[(0, 0.25), (1, 0.75)]]);
        let (pos, _) = skin_primitive(&p, &joints);
        assert_eq!(pos[0], Vec3::X);
        assert!((pos[1] - Vec3::new(1.0, 1.5, 0.0)).length() < 1e-6);
    }

    #[test]
    fn normals_stay_perpendicular_under_non_uniform_scale() {
        // A 45-degree surface with normal (1, 1, 0)/√2 and tangent (1, -1, 0); stretch x by 4.
        let joints = [Mat4::from_scale(Vec3::new(4.0, 1.0, 1.0))];
        let n = Vec3::new(1.0, 1.0, 0.0).normalize();
        let p = prim(vec![Vec3::ZERO], vec![n], &[&[(0, 1.0)]]);
        let (_, nrm) = skin_primitive(&p, &joints);
        let tangent = joints[0].transform_vector3(Vec3::new(1.0, -1.0, 0.0));
        assert!(nrm[0].dot(tangent).abs() < 1e-6, "{}", nrm[0]);
        assert!((nrm[0].length() - 1.0).abs() < 1e-6);
        // The naive M*n would not be perpendicular.
        assert!(joints[0].transform_vector3(n).dot(tangent).abs() > 0.1);
    }
}
