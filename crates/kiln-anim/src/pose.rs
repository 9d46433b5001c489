//! Posing: an animation clip written into the nodes, and the joint matrices of a skin.

use crate::sample::{sample_channel, Sampled};
use glam::Mat4;
use kiln_scene::{AnimatedPath, Scene};

/// What happens past a clip's last keyframe.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TimeMode {
    /// Hold the first/last pose outside [start, end].
    #[default]
    Clamp,
    /// Wrap into [start, end) (so `end` shows `start`'s pose).
    Loop,
}

/// Why [`find_animation`] found no clip; the message names what the file does have, so a
/// user can correct the selector.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FindAnimationError {
    /// A numeric selector at or past the number of clips.
    #[error("there is no animation {index} (the file has {count})")]
    NoIndex {
        /// The index asked for.
        index: usize,
        /// How many clips the scene has.
        count: usize,
    },
    /// No clip carries this name.
    #[error("there is no animation named {name:?} (it has: {})", name_list(.available))]
    NoName {
        /// The name asked for.
        name: String,
        /// Every clip's name (its index where it has none), in file order.
        available: Vec<String>,
    },
}

fn name_list(names: &[String]) -> String {
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

/// An animation by name, or by index when `selector` is a number.
pub fn find_animation(scene: &Scene, selector: &str) -> Result<usize, FindAnimationError> {
    if let Ok(i) = selector.parse::<usize>() {
        if i < scene.animations.len() {
            return Ok(i);
        }
        return Err(FindAnimationError::NoIndex { index: i, count: scene.animations.len() });
    }
    scene.animations.iter().position(|a| a.name.as_deref() == Some(selector)).ok_or_else(|| FindAnimationError::NoName {
        name: selector.to_string(),
        available: scene.animations.iter().enumerate().map(|(i, a)| a.name.clone().unwrap_or_else(|| i.to_string())).collect(),
    })
}

/// Writes animation `anim` at time `t` (the samplers' own time units) into the local
/// transforms (and morph weights) of the nodes it targets, then recomputes every world
/// transform.
pub fn apply_animation(scene: &mut Scene, anim: usize, t: f32, mode: TimeMode) {
    let a = &scene.animations[anim];
    let t = match mode {
        TimeMode::Loop if a.end > a.start => a.start + (t - a.start).rem_euclid(a.end - a.start),
        _ => t,
    };
    for ch in &a.channels {
        let node = &mut scene.nodes[ch.node];
        match sample_channel(ch, t) {
            Sampled::Translation(v) => node.trs.translation = v,
            Sampled::Rotation(q) => node.trs.rotation = q,
            Sampled::Scale(v) => node.trs.scale = v,
            Sampled::Weights(w) => node.weights = Some(w),
        }
    }
    // Weights leave the transform alone (a matrix node may animate its weights alone).
    for ch in scene.animations[anim].channels.iter().filter(|c| c.path != AnimatedPath::Weights) {
        let n = &mut scene.nodes[ch.node];
        n.local = n.trs.matrix();
    }
    scene.update_world_transforms();
}

/// Joint matrices of the skin bound to `node`, per the glTF spec:
/// inverse(global(mesh node)) * global(joint) * inverseBind. They take mesh-space bind
/// positions to mesh-space skinned positions; the node's world transform then places them.
pub fn joint_matrices(scene: &Scene, node: usize) -> Vec<Mat4> {
    let Some(skin) = scene.nodes[node].skin.map(|s| &scene.skins[s]) else { return Vec::new() };
    let to_mesh = scene.nodes[node].world.inverse();
    skin.joints.iter().zip(&skin.inverse_bind).map(|(&j, ibm)| to_mesh * scene.nodes[j].world * *ibm).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};
    use kiln_scene::{Animation, Channel, Interpolation, Node, Skin, Trs};

    /// Root joint at the origin, child joint one unit up the Y axis, a mesh node with a skin.
    fn rig() -> Scene {
        let mut s = Scene::default();
        let node = |name: &str, t: Vec3| Node {
            name: Some(name.into()),
            trs: Trs { translation: t, ..Default::default() },
            local: Mat4::from_translation(t),
            ..Default::default()
        };
        s.nodes = vec![node("root", Vec3::ZERO), node("tip", Vec3::Y), node("mesh", Vec3::new(5.0, 0.0, 0.0))];
        s.nodes[0].children = vec![1];
        s.nodes[1].parent = Some(0);
        s.nodes[2].skin = Some(0);
        s.roots = vec![0, 2];
        s.skins = vec![Skin {
            name: None,
            joints: vec![0, 1],
            inverse_bind: vec![Mat4::IDENTITY, Mat4::from_translation(-Vec3::Y)],
            skeleton: Some(0),
        }];
        let q = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        s.animations = vec![Animation {
            name: Some("bend".into()),
            channels: vec![Channel {
                node: 0,
                path: AnimatedPath::Rotation,
                interpolation: Interpolation::Linear,
                times: vec![1.0, 2.0],
                values: [Quat::IDENTITY.to_array(), q.to_array()].concat(),
            }],
            start: 1.0,
            end: 2.0,
        }];
        s.update_world_transforms();
        s
    }

    #[test]
    fn bind_pose_gives_identity_joint_matrices_in_mesh_space() {
        let s = rig();
        // The mesh node is at x = 5 but its own transform cancels out (inverse(global(mesh))).
        let m = joint_matrices(&s, 2);
        let moved = |m: &Mat4| m.transform_point3(Vec3::new(0.0, 1.0, 0.0));
        assert!((moved(&m[0]) - Vec3::new(-5.0, 1.0, 0.0)).length() < 1e-5);
        assert!((moved(&m[1]) - Vec3::new(-5.0, 1.0, 0.0)).length() < 1e-5);
    }

    #[test]
    fn animation_time_clamps_or_loops() {
        let mut s = rig();
        apply_animation(&mut s, 0, 2.0, TimeMode::Clamp);
        // The tip swings from +Y to -X about the root.
        let tip = s.nodes[1].world.transform_point3(Vec3::ZERO);
        assert!((tip - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-5, "{tip}");
        apply_animation(&mut s, 0, 7.5, TimeMode::Clamp);
        assert!((s.nodes[1].world.transform_point3(Vec3::ZERO) - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-5);
        // Looping: 3.5 wraps to 1.5, halfway (45 degrees).
        apply_animation(&mut s, 0, 3.5, TimeMode::Loop);
        let tip = s.nodes[1].world.transform_point3(Vec3::ZERO);
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!((tip - Vec3::new(-h, h, 0.0)).length() < 1e-5, "{tip}");
    }

    #[test]
    fn animations_are_found_by_name_or_index() {
        let s = rig();
        assert_eq!(find_animation(&s, "bend"), Ok(0));
        assert_eq!(find_animation(&s, "0"), Ok(0));
        assert!(find_animation(&s, "1").is_err());
        assert!(find_animation(&s, "walk").unwrap_err().to_string().contains("bend"));
    }
}
