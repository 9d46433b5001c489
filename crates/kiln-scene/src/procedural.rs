//! Scenes built in code: boxes, planes and the built-in demo scene. They go through the same
//! [`Scene`] model as imported files, so everything downstream treats them alike.

use crate::{Aabb, LightDef, LightKind, LightMode, Material, Mesh, Node, Primitive, Scene};
use glam::{Mat4, Vec3, Vec4};

/// An axis-aligned box with one flat quad per face (24 vertices, 12 triangles), outward normals.
pub fn box_primitive(half: Vec3, material: Option<usize>) -> Primitive {
    let mut p = Primitive { material, ..Default::default() };
    // For each axis and sign: the face normal and two tangent axes ordered so that
    // u x v = normal, which keeps the winding counter-clockwise from outside.
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let n = Vec3::from_array(std::array::from_fn(|i| if i == axis { sign } else { 0.0 }));
            let u = Vec3::from_array(std::array::from_fn(|i| if i == (axis + 1) % 3 { 1.0 } else { 0.0 }));
            let v = n.cross(u);
            quad(&mut p, n * half, u * half, v * half, n);
        }
    }
    p.bounds = Aabb { min: -half, max: half };
    p
}

/// A square in the XZ plane facing +Y, `size` metres a side, centred on the origin, made of
/// `cells` x `cells` quads (per-vertex lighting needs vertices to light).
pub fn plane_primitive(size: f32, cells: u32, material: Option<usize>) -> Primitive {
    let mut p = Primitive { material, ..Default::default() };
    let n = cells.max(1);
    let cell = size / n as f32;
    let h = cell * 0.5;
    for i in 0..n {
        for j in 0..n {
            let c = Vec3::new(-size * 0.5 + (j as f32 + 0.5) * cell, 0.0, -size * 0.5 + (i as f32 + 0.5) * cell);
            quad(&mut p, c, Vec3::new(0.0, 0.0, h), Vec3::new(h, 0.0, 0.0), Vec3::Y);
        }
    }
    let s = size * 0.5;
    p.bounds = Aabb { min: Vec3::new(-s, 0.0, -s), max: Vec3::new(s, 0.0, s) };
    p
}

/// Appends the quad `center ± u ± v` with normal `n` (= u x v direction), UVs over [0,1].
fn quad(p: &mut Primitive, center: Vec3, u: Vec3, v: Vec3, n: Vec3) {
    let base = p.positions.len() as u32;
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let uv = p.uv0.get_or_insert_with(Vec::new);
    for (a, b) in corners {
        p.positions.push(center + u * a + v * b);
        p.normals.push(n);
        uv.push(glam::Vec2::new((a + 1.0) * 0.5, (1.0 - b) * 0.5));
    }
    p.indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
}

/// Builds scenes node by node.
#[derive(Default)]
pub struct SceneBuilder {
    scene: Scene,
}

impl SceneBuilder {
    pub fn material(&mut self, name: &str, base_color: Vec4) -> usize {
        self.scene.materials.push(Material { name: Some(name.into()), base_color, ..Default::default() });
        self.scene.materials.len() - 1
    }

    pub fn mesh(&mut self, name: &str, primitives: Vec<Primitive>) -> usize {
        self.scene.meshes.push(Mesh { name: Some(name.into()), primitives });
        self.scene.meshes.len() - 1
    }

    /// Adds a root node; returns its index.
    pub fn node(&mut self, name: &str, local: Mat4, mesh: Option<usize>) -> usize {
        let (scale, rotation, translation) = local.to_scale_rotation_translation();
        let trs = crate::Trs { translation, rotation, scale };
        self.scene.nodes.push(Node { name: Some(name.into()), local, trs, world: local, mesh, ..Default::default() });
        let i = self.scene.nodes.len() - 1;
        self.scene.roots.push(i);
        i
    }

    pub fn point_light(&mut self, name: &str, position: Vec3, color: Vec3, intensity: f32) -> usize {
        self.scene.lights.push(LightDef {
            name: Some(name.into()),
            kind: LightKind::Point,
            color,
            intensity,
            range: None,
            attenuation: None,
            mode: LightMode::Mixed,
        });
        let light = self.scene.lights.len() - 1;
        let n = self.node(name, Mat4::from_translation(position), None);
        self.scene.nodes[n].light = Some(light);
        n
    }

    pub fn build(mut self) -> Scene {
        self.scene.update_world_transforms();
        self.scene
    }
}

/// The small built-in scene `kiln demo` renders: a floor, a few boxes and three lights.
pub fn demo_scene() -> Scene {
    let mut b = SceneBuilder::default();
    let floor_m = b.material("floor", Vec4::new(0.8, 0.78, 0.72, 1.0));
    let red = b.material("red", Vec4::new(0.8, 0.2, 0.15, 1.0));
    let blue = b.material("blue", Vec4::new(0.2, 0.35, 0.8, 1.0));
    let stone = b.material("stone", Vec4::new(0.6, 0.6, 0.62, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(10.0, 20, Some(floor_m))]);
    let crate_ = b.mesh("crate", vec![box_primitive(Vec3::splat(0.5), Some(red))]);
    let pillar = b.mesh("pillar", vec![box_primitive(Vec3::new(0.3, 1.5, 0.3), Some(stone))]);
    let block = b.mesh("block", vec![box_primitive(Vec3::new(1.0, 0.4, 0.6), Some(blue))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    b.node("crate", Mat4::from_translation(Vec3::new(-1.5, 0.5, 0.5)), Some(crate_));
    b.node(
        "crate.001",
        Mat4::from_translation(Vec3::new(-1.2, 1.5, 0.3)) * Mat4::from_rotation_y(0.6),
        Some(crate_),
    );
    for (i, x) in [-3.0f32, 3.0].into_iter().enumerate() {
        b.node(&format!("pillar.{i}"), Mat4::from_translation(Vec3::new(x, 1.5, -2.5)), Some(pillar));
    }
    b.node("block", Mat4::from_translation(Vec3::new(1.5, 0.4, 0.0)) * Mat4::from_rotation_y(-0.4), Some(block));
    b.point_light("warm", Vec3::new(-2.0, 3.0, 2.0), Vec3::new(1.0, 0.8, 0.6), 12.0);
    b.point_light("cool", Vec3::new(2.5, 2.5, 1.5), Vec3::new(0.5, 0.7, 1.0), 10.0);
    b.point_light("green", Vec3::new(0.0, 2.0, -1.5), Vec3::new(0.5, 1.0, 0.5), 6.0);
    b.build()
}

/// A tube along +Y skinned to a chain of `joints` joints, `rings` rings of `sides` vertices,
/// each vertex weighted over its `influences` nearest joints (smooth falloff, weights sum to
/// 1), with one clip ("bend") that bends every joint about Z. For benchmarks and tests: the
/// vertex count, influence count and skeleton size are all chosen by the caller.
pub fn skinned_tube(joints: usize, rings: usize, sides: usize, influences: usize) -> Scene {
    use crate::{AnimatedPath, Animation, Channel, Influences, Interpolation, Skin, MAX_INFLUENCES};
    let joints = joints.max(1);
    let influences = influences.clamp(1, MAX_INFLUENCES);
    let length = 2.0f32;
    let seg = length / joints as f32;
    let mut p = Primitive::default();
    let mut inf = Influences { max_used: influences, max_in_file: influences, ..Default::default() };
    for r in 0..rings {
        let y = length * r as f32 / (rings - 1).max(1) as f32;
        // Joint "coordinate" of this ring: weights fall off with distance along the chain.
        let jc = (y / seg - 0.5).clamp(0.0, (joints - 1) as f32);
        let mut near: Vec<(usize, f32)> = (0..joints).map(|j| (j, (j as f32 - jc).abs())).collect();
        near.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        near.truncate(influences);
        let ws: Vec<f32> = near.iter().map(|(_, d)| 1.0 / (0.25 + d * d)).collect();
        let total: f32 = ws.iter().sum();
        for s in 0..sides {
            let a = std::f32::consts::TAU * s as f32 / sides as f32;
            let (sin, cos) = a.sin_cos();
            p.positions.push(Vec3::new(0.15 * cos, y, 0.15 * sin));
            p.normals.push(Vec3::new(cos, 0.0, sin));
            for k in 0..MAX_INFLUENCES {
                let (j, w) = if k < near.len() { (near[k].0 as u16, ws[k] / total) } else { (0, 0.0) };
                inf.joints.push(j);
                inf.weights.push(w);
            }
        }
    }
    for r in 0..rings.saturating_sub(1) as u32 {
        for s in 0..sides as u32 {
            let (a, b) = (r * sides as u32 + s, r * sides as u32 + (s + 1) % sides as u32);
            let (c, d) = (a + sides as u32, b + sides as u32);
            p.indices.extend_from_slice(&[a, c, b, b, c, d]);
        }
    }
    p.bounds = Aabb::from_points(&p.positions);
    p.influences = Some(inf);
    let mut b = SceneBuilder::default();
    let m = b.material("tube", Vec4::new(0.8, 0.6, 0.3, 1.0));
    p.material = Some(m);
    let mesh = b.mesh("tube", vec![p]);
    let mesh_node = b.node("tube", Mat4::IDENTITY, Some(mesh));
    let mut scene = b.build();
    scene.nodes[mesh_node].skin = Some(0);
    let mut joint_nodes = Vec::new();
    for j in 0..joints {
        let t = Vec3::new(0.0, if j == 0 { 0.0 } else { seg }, 0.0);
        scene.nodes.push(Node {
            name: Some(format!("joint.{j}")),
            local: Mat4::from_translation(t),
            trs: crate::Trs { translation: t, ..Default::default() },
            parent: joint_nodes.last().copied(),
            ..Default::default()
        });
        let n = scene.nodes.len() - 1;
        if let Some(&parent) = joint_nodes.last() {
            scene.nodes[parent].children.push(n);
        } else {
            scene.roots.push(n);
        }
        joint_nodes.push(n);
    }
    let inverse_bind = (0..joints).map(|j| Mat4::from_translation(Vec3::new(0.0, -(j as f32) * seg, 0.0))).collect();
    scene.skins.push(Skin { name: Some("chain".into()), joints: joint_nodes.clone(), inverse_bind, skeleton: Some(joint_nodes[0]) });
    let bend = |angle: f32| glam::Quat::from_rotation_z(angle).to_array();
    scene.animations.push(Animation {
        name: Some("bend".into()),
        channels: joint_nodes
            .iter()
            .map(|&n| Channel {
                node: n,
                path: AnimatedPath::Rotation,
                interpolation: Interpolation::Linear,
                times: vec![0.0, 1.0, 2.0],
                values: [bend(0.0), bend(0.5 / joints as f32 * 3.0), bend(0.0)].concat(),
            })
            .collect(),
        ignored_channels: 0,
        start: 0.0,
        end: 2.0,
    });
    scene.update_world_transforms();
    scene
}
