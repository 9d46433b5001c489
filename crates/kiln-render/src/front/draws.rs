//! The frame's draw lists: every primitive of every instance with what the passes ask of it
//! (transform, pose, bounds, alpha kind, static or dynamic), sorted for drawing.

use crate::View;
use glam::{Mat4, Vec3};
use kiln_scene::{Aabb, AlphaMode, Primitive, Scene};
use kiln_shadow::Sphere;
use std::rc::Rc;

/// How a draw is composited.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AlphaKind {
    /// Replaces what is behind it.
    Opaque,
    /// Alpha-tested against the material's cutoff.
    Mask,
    /// Blended over what is behind it, drawn back to front.
    Blend,
}

/// One primitive of one instance, ready to draw: named by index, so the back end finds its
/// buffers (`GpuScene::meshes[mesh][primitive]`) and the plan needs none.
pub struct Draw {
    /// Object to world.
    pub world: Mat4,
    /// Mesh-space joint matrices of the instance's skin (empty when not skinned).
    pub joints: Rc<Vec<Mat4>>,
    /// The instance's morph weights, one per target (empty when it is not morphed: no
    /// targets, or every weight 0).
    pub weights: Rc<Vec<f32>>,
    /// View-axis distance of its bounds' centre (the sort key).
    pub depth: f32,
    /// How it is composited.
    pub alpha: AlphaKind,
    /// The instance's node (shadow casters of skinned instances are per node).
    pub node: usize,
    /// The mesh it draws.
    pub mesh: usize,
    /// The primitive within the mesh.
    pub primitive: usize,
    /// World bounding sphere (posed for skinned and morphed instances).
    pub sphere: Sphere,
    /// World bounding box (posed for skinned instances).
    pub bounds: Aabb,
    /// Skinned, animated or marked dynamic (see `Scene::dynamic_nodes`).
    pub dynamic: bool,
}

/// The frame's draws, split as the passes use them.
pub struct DrawLists {
    /// Opaque and alpha-tested draws, front to back (early depth rejection).
    pub opaque: Vec<Draw>,
    /// Blended draws, back to front (correct compositing).
    pub blended: Vec<Draw>,
}

impl DrawLists {
    /// Every primitive of every instance; sorts are stable so ties keep node order.
    pub fn collect(scene: &Scene, view: View, eye: Vec3, axis: Vec3) -> Self {
        let mut opaque = Vec::new();
        let mut blended = Vec::new();
        let dynamic = scene.dynamic_nodes();
        for inst in scene.mesh_instances() {
            let joints = Rc::new(if inst.skin.is_some() { kiln_anim::joint_matrices(scene, inst.node) } else { Vec::new() });
            let weights = Rc::new(if kiln_anim::is_morphed(scene, inst.node) {
                kiln_scene::node_weights(&scene.nodes[inst.node], &scene.meshes[inst.mesh]).to_vec()
            } else {
                Vec::new()
            });
            for (pi, source) in scene.meshes[inst.mesh].primitives.iter().enumerate() {
                let alpha = match scene.material_of(source).alpha_mode {
                    AlphaMode::Opaque => AlphaKind::Opaque,
                    AlphaMode::Mask(_) => AlphaKind::Mask,
                    AlphaMode::Blend if view.is_data() => AlphaKind::Opaque,
                    AlphaMode::Blend => AlphaKind::Blend,
                };
                // Morphed bounds hold every weighted displacement; skinned bounds follow the
                // pose (from the joints' reach of the bind bounds).
                let local = if weights.is_empty() { source.bounds } else { source.morphed_bounds(&weights) };
                let bounds = if joints.is_empty() {
                    local.transformed(&inst.world)
                } else {
                    skinned_world_bounds(source, local, &joints, &inst.world)
                };
                let center = bounds.center();
                let draw = Draw {
                    world: inst.world,
                    joints: joints.clone(),
                    weights: weights.clone(),
                    depth: (center - eye).dot(axis),
                    alpha,
                    node: inst.node,
                    mesh: inst.mesh,
                    primitive: pi,
                    sphere: Sphere { center, radius: bounds.radius() },
                    bounds,
                    dynamic: dynamic[inst.node],
                };
                if alpha == AlphaKind::Blend {
                    blended.push(draw)
                } else {
                    opaque.push(draw)
                }
            }
        }
        opaque.sort_by(|a, b| a.depth.total_cmp(&b.depth));
        blended.sort_by(|a, b| b.depth.total_cmp(&a.depth));
        Self { opaque, blended }
    }
}

/// World bounds of a skinned primitive in its pose: its (morphed) bind box `local` through
/// every joint matrix its vertices use (conservative, and cheap next to skinning every vertex).
fn skinned_world_bounds(p: &Primitive, local: Aabb, joints: &[Mat4], world: &Mat4) -> Aabb {
    let Some(inf) = &p.influences else { return local.transformed(world) };
    let mut used = vec![false; joints.len()];
    for (j, w) in inf.joints.iter().zip(&inf.weights) {
        if *w > 0.0 && (*j as usize) < used.len() {
            used[*j as usize] = true;
        }
    }
    let mut b = Aabb::EMPTY;
    for (j, m) in joints.iter().enumerate() {
        if used[j] {
            b = b.union(&local.transformed(&(*world * *m)));
        }
    }
    b
}

/// Default depth-view range: the scene box's nearest and farthest corner along the view axis.
pub fn scene_depth_range(scene: &Scene, eye: Vec3, axis: Vec3, near: f32) -> (f32, f32) {
    let b = kiln_anim::skinned_bounds(scene);
    if b.is_empty() {
        return (near, near + 1.0);
    }
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        );
        let d = (c - eye).dot(axis);
        lo = lo.min(d);
        hi = hi.max(d);
    }
    let lo = lo.max(near);
    (lo, hi.max(lo + 1e-6))
}
