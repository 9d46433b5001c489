//! Combining scenes: a character appended into a world.

use crate::{Node, Scene, TextureRef, Trs};
use glam::Mat4;

/// Where an appended scene's items landed in the scene it was appended to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AppendOffsets {
    /// The index of the appended scene's first node.
    pub nodes: usize,
    /// The index of the appended scene's first animation.
    pub animations: usize,
    /// The node that holds the appended scene's roots (its placement).
    pub root: usize,
}

impl Scene {
    /// Appends `other` under a new root node with local transform `placement` (how
    /// `--add CHARACTER@X,Y,Z,YAW` places characters into a world). Every index of `other`
    /// is shifted; nothing of `self` moves.
    pub fn append(&mut self, mut other: Scene, placement: Mat4, name: &str) -> AppendOffsets {
        let (n0, m0, mat0, t0, i0, c0, l0, s0, a0) = (
            self.nodes.len(),
            self.meshes.len(),
            self.materials.len(),
            self.textures.len(),
            self.images.len(),
            self.cameras.len(),
            self.lights.len(),
            self.skins.len(),
            self.animations.len(),
        );
        let shift_ref = |r: &mut Option<TextureRef>| {
            if let Some(r) = r {
                r.texture += t0;
            }
        };
        for m in &mut other.materials {
            shift_ref(&mut m.base_color_texture);
            shift_ref(&mut m.emissive_texture);
            shift_ref(&mut m.normal_texture);
        }
        for t in &mut other.textures {
            t.image += i0;
        }
        for mesh in &mut other.meshes {
            for p in &mut mesh.primitives {
                p.material = p.material.map(|m| m + mat0);
            }
        }
        let root = n0 + other.nodes.len();
        for n in &mut other.nodes {
            n.children.iter_mut().for_each(|c| *c += n0);
            n.parent = Some(n.parent.map_or(root, |p| p + n0));
            n.mesh = n.mesh.map(|m| m + m0);
            n.camera = n.camera.map(|c| c + c0);
            n.light = n.light.map(|l| l + l0);
            n.skin = n.skin.map(|s| s + s0);
        }
        // Nodes outside the shown scene of `other` stay detached.
        let children: Vec<usize> = other.roots.iter().map(|r| r + n0).collect();
        // A lookup table, not `children.contains`: a file with 100,000 roots would make that
        // quadratic.
        let mut is_root = vec![false; other.nodes.len()];
        other.roots.iter().for_each(|&r| is_root[r] = true);
        for (i, n) in other.nodes.iter_mut().enumerate() {
            if n.parent == Some(root) && !is_root[i] {
                n.parent = None;
            }
        }
        for s in &mut other.skins {
            s.joints.iter_mut().for_each(|j| *j += n0);
            s.skeleton = s.skeleton.map(|k| k + n0);
        }
        for a in &mut other.animations {
            a.channels.iter_mut().for_each(|c| c.node += n0);
        }
        self.nodes.append(&mut other.nodes);
        let (scale, rotation, translation) = placement.to_scale_rotation_translation();
        self.nodes.push(Node {
            name: Some(name.into()),
            local: placement,
            trs: Trs { translation, rotation, scale },
            world: placement,
            children,
            ..Default::default()
        });
        self.roots.push(root);
        self.meshes.append(&mut other.meshes);
        self.materials.append(&mut other.materials);
        self.textures.append(&mut other.textures);
        self.images.append(&mut other.images);
        self.cameras.append(&mut other.cameras);
        self.lights.append(&mut other.lights);
        self.skins.append(&mut other.skins);
        self.animations.append(&mut other.animations);
        self.warnings.append(&mut other.warnings);
        self.update_world_transforms();
        AppendOffsets { nodes: n0, animations: a0, root }
    }
}
