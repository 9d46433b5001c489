//! Morph targets (glTF 2.0, 3.7.2.2): per-vertex displacements of a primitive's positions,
//! normals and tangents, mixed by one weight per target. This is the CPU form of the
//! equations, which the bake (default weights), the renderer's CPU share and the shadow
//! casters use, and which the tests hold the GPU's share against:
//!
//! ```text
//! position = base + Σ w_i ΔP_i
//! normal   = normalize(base + Σ w_i ΔN_i)
//! tangent  = (normalize(base.xyz + Σ w_i ΔT_i), base.w)
//! ```

use crate::{Aabb, Mesh, Node, Primitive};
use glam::{Vec3, Vec4};

/// One morph target of a primitive: displacements, one per vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphTarget {
    /// Position displacements (zeros where the target moves no position).
    pub positions: Vec<Vec3>,
    /// Normal displacements, if the target has them.
    pub normals: Option<Vec<Vec3>>,
    /// Tangent displacements (xyz; the handedness never changes), if the target has them.
    pub tangents: Option<Vec<Vec3>>,
    /// Bounds of `positions` (the displacements, not the moved points).
    pub bounds: Aabb,
}

/// A primitive's vertices under a set of weights.
#[derive(Clone, Debug, PartialEq)]
pub struct Morphed {
    /// Moved positions.
    pub positions: Vec<Vec3>,
    /// Moved normals, unit length.
    pub normals: Vec<Vec3>,
    /// Moved tangents (unit xyz, w kept), where the primitive has tangents.
    pub tangents: Option<Vec<Vec4>>,
}

/// The weights a node's mesh is drawn with: the node's own (animated or from the file), else
/// the mesh's defaults.
pub fn node_weights<'a>(node: &'a Node, mesh: &'a Mesh) -> &'a [f32] {
    node.weights.as_deref().unwrap_or(&mesh.weights)
}

impl Primitive {
    /// Its vertices morphed by `weights` (one per target; missing ones count as 0).
    pub fn morphed(&self, weights: &[f32]) -> Morphed {
        self.morphed_sum(weights, true)
    }

    /// As [`Primitive::morphed`], normals and tangents renormalised only where `renormalise`
    /// (a partial sum that a GPU completes and renormalises stays as summed).
    pub fn morphed_sum(&self, weights: &[f32], renormalise: bool) -> Morphed {
        let mut positions = self.positions.clone();
        let mut normals = self.normals.clone();
        let mut tangents: Option<Vec<Vec4>> = self.tangents.clone();
        let mut moved_normals = false;
        let mut moved_tangents = false;
        for (t, &w) in self.targets.iter().zip(weights) {
            if w == 0.0 {
                continue;
            }
            for (p, d) in positions.iter_mut().zip(&t.positions) {
                *p += w * *d;
            }
            if let Some(dn) = &t.normals {
                moved_normals = true;
                for (n, d) in normals.iter_mut().zip(dn) {
                    *n += w * *d;
                }
            }
            if let (Some(dt), Some(ts)) = (&t.tangents, tangents.as_mut()) {
                moved_tangents = true;
                for (x, d) in ts.iter_mut().zip(dt) {
                    *x += (w * *d).extend(0.0);
                }
            }
        }
        if moved_normals && renormalise {
            normals.iter_mut().for_each(|n| *n = n.normalize_or_zero());
        }
        if let (true, true, Some(ts)) = (moved_tangents, renormalise, tangents.as_mut()) {
            ts.iter_mut().for_each(|t| *t = t.truncate().normalize_or_zero().extend(t.w));
        }
        Morphed { positions, normals, tangents }
    }

    /// Mesh-space bounds of its positions under `weights`, without morphing a vertex: the base
    /// bounds plus each target's displacement bounds times its weight (conservative).
    pub fn morphed_bounds(&self, weights: &[f32]) -> Aabb {
        let mut b = self.bounds;
        if b.is_empty() {
            return b;
        }
        for (t, &w) in self.targets.iter().zip(weights) {
            if w == 0.0 || t.bounds.is_empty() {
                continue;
            }
            let (lo, hi) = (t.bounds.min * w, t.bounds.max * w);
            b.min += lo.min(hi);
            b.max += lo.max(hi);
        }
        b
    }
}

/// Per mesh, the weights the first shown static node that draws it gives, and a warning line
/// for each mesh that static nodes draw with different weights.
fn static_weights<'s>(scene: &'s crate::Scene, dynamic: &[bool]) -> (Vec<Option<&'s [f32]>>, Vec<String>) {
    let mut chosen: Vec<Option<&[f32]>> = vec![None; scene.meshes.len()];
    let mut warnings = Vec::new();
    for inst in scene.mesh_instances() {
        let mesh = &scene.meshes[inst.mesh];
        if dynamic[inst.node] || mesh.weights.is_empty() {
            continue;
        }
        let w = node_weights(&scene.nodes[inst.node], mesh);
        match chosen[inst.mesh] {
            None => chosen[inst.mesh] = Some(w),
            Some(first) if first != w => {
                let line = format!(
                    "mesh {}: static nodes draw it with different morph weights; the bake lights it at {first:?}, the first node's",
                    inst.mesh
                );
                if !warnings.contains(&line) {
                    warnings.push(line);
                }
            }
            Some(_) => {}
        }
    }
    (chosen, warnings)
}

/// The warnings [`morph_static_meshes`] would have: meshes static nodes draw with different
/// weights (the importer says them).
pub fn static_morph_conflicts(scene: &crate::Scene) -> Vec<String> {
    static_weights(scene, &scene.dynamic_nodes()).1
}

/// Morphs every mesh that static nodes draw at the weights those nodes give (the bake's
/// geometry, which never moves): at the first shown static node's weights, where several
/// disagree ([`static_morph_conflicts`]). Targets are dropped from the copy (the file keeps
/// them); `None` where no mesh changes.
pub fn morph_static_meshes(scene: &crate::Scene, dynamic: &[bool]) -> Option<crate::Scene> {
    let (chosen, _) = static_weights(scene, dynamic);
    if chosen.iter().flatten().all(|w| w.iter().all(|&x| x == 0.0)) {
        return None;
    }
    let mut out = scene.clone();
    for (m, w) in chosen.iter().enumerate() {
        let Some(w) = w.filter(|w| w.iter().any(|&x| x != 0.0)) else { continue };
        for p in &mut out.meshes[m].primitives {
            let moved = p.morphed(w);
            p.bounds = Aabb::from_points(&moved.positions);
            p.positions = moved.positions;
            p.normals = moved.normals;
            p.tangents = moved.tangents;
            p.targets.clear();
        }
        out.meshes[m].weights.clear();
        for n in out.nodes.iter_mut().filter(|n| n.mesh == Some(m)) {
            n.weights = None;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prim() -> Primitive {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let up = MorphTarget {
            positions: vec![Vec3::Z, Vec3::ZERO, Vec3::new(0.0, -1.0, 0.0)],
            normals: Some(vec![Vec3::X, Vec3::ZERO, Vec3::ZERO]),
            tangents: None,
            bounds: Aabb { min: Vec3::new(0.0, -1.0, 0.0), max: Vec3::Z },
        };
        Primitive {
            bounds: Aabb::from_points(&positions),
            positions,
            normals: vec![Vec3::Z; 3],
            targets: vec![
                up.clone(),
                MorphTarget { positions: vec![Vec3::X; 3], normals: None, bounds: Aabb { min: Vec3::X, max: Vec3::X }, ..up },
            ],
            indices: vec![0, 1, 2],
            ..Default::default()
        }
    }

    #[test]
    fn positions_add_weighted_displacements_and_normals_are_renormalised() {
        let m = prim().morphed(&[0.5, 2.0]);
        assert_eq!(m.positions, vec![Vec3::new(2.0, 0.0, 0.5), Vec3::new(3.0, 0.0, 0.0), Vec3::new(2.0, 0.5, 0.0)]);
        assert!((m.normals[0] - Vec3::new(0.5, 0.0, 1.0).normalize()).length() < 1e-6);
        assert_eq!(m.normals[1], Vec3::Z);
        // Zero weights give the base shape back.
        assert_eq!(prim().morphed(&[0.0, 0.0]).positions, prim().positions);
    }

    #[test]
    fn morphed_bounds_hold_every_morphed_vertex() {
        let p = prim();
        for w in [[0.5, 2.0], [-1.0, 0.3], [1.0, -2.0]] {
            let b = p.morphed_bounds(&w);
            for v in p.morphed(&w).positions {
                assert!(v.cmpge(b.min - 1e-6).all() && v.cmple(b.max + 1e-6).all(), "{v} outside {b:?} at {w:?}");
            }
        }
    }

    #[test]
    fn static_meshes_are_flattened_at_their_nodes_weights_and_dynamic_ones_kept() {
        let mut scene = crate::Scene {
            meshes: vec![Mesh { name: None, primitives: vec![prim()], weights: vec![0.5, 0.0] }],
            nodes: vec![Node { mesh: Some(0), in_scene: true, ..Default::default() }],
            roots: vec![0],
            ..Default::default()
        };
        let flat = morph_static_meshes(&scene, &[false]).expect("a mesh at weights that are not 0 changes");
        let p = &flat.meshes[0].primitives[0];
        assert_eq!(p.positions, prim().morphed(&[0.5, 0.0]).positions);
        assert!(p.targets.is_empty() && flat.meshes[0].weights.is_empty(), "flattened, without its targets");
        assert!(morph_static_meshes(&scene, &[true]).is_none(), "a dynamic node's mesh is left to the renderer");
        // A node's own weights win; two static nodes that disagree are named.
        scene.nodes[0].weights = Some(vec![0.0, 0.0]);
        assert!(morph_static_meshes(&scene, &[false]).is_none(), "all zero: nothing to flatten");
        scene.nodes.push(Node { mesh: Some(0), in_scene: true, ..Default::default() });
        scene.roots.push(1);
        let conflicts = static_morph_conflicts(&scene);
        assert_eq!(conflicts.len(), 1, "{conflicts:?}");
        assert!(conflicts[0].starts_with("mesh 0: static nodes draw it with different morph weights"), "{}", conflicts[0]);
    }
}
