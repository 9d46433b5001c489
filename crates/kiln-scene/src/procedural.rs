//! Scenes built in code: boxes, planes, spheres, tori and the built-in demo scene. They go through the same
//! [`Scene`] model as imported files, so everything downstream treats them alike.

use crate::{Aabb, LightMode, Material, Mesh, Node, Primitive, Scene};
use glam::{Mat4, Vec3, Vec4};

mod surfaces;
pub use surfaces::{tile_normal_map, tile_orm_map};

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

/// A smooth UV sphere of `radius` centred on the origin: `rings` bands of latitude and
/// `segments` of longitude (16 x 32 gives 960 triangles, Blender's default), with vertex
/// normals along the radius, TEXCOORD_0 over longitude and latitude, and the vertices
/// split along the seam at longitude 0 and at the poles, as exporters write them.
pub fn uv_sphere(radius: f32, rings: u32, segments: u32, material: Option<usize>) -> Primitive {
    let (rings, segments) = (rings.max(2), segments.max(3));
    let mut p = Primitive { material, ..Default::default() };
    let uv = p.uv0.get_or_insert_with(Vec::new);
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..=segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            // Counter-clockwise seen from outside with the indices below.
            let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
            p.positions.push(n * radius);
            p.normals.push(n);
            uv.push(glam::Vec2::new(j as f32 / segments as f32, i as f32 / rings as f32));
        }
    }
    let row = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (i * row + j, i * row + j + 1, (i + 1) * row + j, (i + 1) * row + j + 1);
            if i != 0 {
                p.indices.extend_from_slice(&[a, c, b]);
            }
            if i != rings - 1 {
                p.indices.extend_from_slice(&[b, c, d]);
            }
        }
    }
    p.bounds = Aabb { min: Vec3::splat(-radius), max: Vec3::splat(radius) };
    p
}

/// A smooth torus around the Y axis: a tube of radius `minor` whose centre runs on a circle
/// of radius `major`, `rings` x `sides` quads, with vertex normals, TEXCOORD_0 and the
/// vertices split along both seams.
pub fn torus(major: f32, minor: f32, rings: u32, sides: u32, material: Option<usize>) -> Primitive {
    let (rings, sides) = (rings.max(3), sides.max(3));
    let mut p = Primitive { material, ..Default::default() };
    let uv = p.uv0.get_or_insert_with(Vec::new);
    for i in 0..=rings {
        let a = std::f32::consts::TAU * i as f32 / rings as f32;
        let centre = Vec3::new(a.cos(), 0.0, -a.sin());
        for j in 0..=sides {
            let b = std::f32::consts::TAU * j as f32 / sides as f32;
            let n = centre * b.cos() + Vec3::Y * b.sin();
            p.positions.push(centre * major + n * minor);
            p.normals.push(n);
            uv.push(glam::Vec2::new(i as f32 / rings as f32, j as f32 / sides as f32));
        }
    }
    let row = sides + 1;
    for i in 0..rings {
        for j in 0..sides {
            let (a, b, c, d) = (i * row + j, i * row + j + 1, (i + 1) * row + j, (i + 1) * row + j + 1);
            p.indices.extend_from_slice(&[a, c, b, b, c, d]);
        }
    }
    let r = major + minor;
    p.bounds = Aabb { min: Vec3::new(-r, -minor, -r), max: Vec3::new(r, minor, r) };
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

/// Gives every normal-mapped primitive of a scene made in code that has no TANGENT its
/// MikkTSpace tangents, as the importer does for a file's.
fn add_normal_map_tangents(scene: &mut Scene) {
    let materials = &scene.materials;
    for p in scene.meshes.iter_mut().flat_map(|m| m.primitives.iter_mut()) {
        if let Some(normal) = p.material.and_then(|m| materials[m].normal_texture) {
            if p.tangents.is_none() {
                assert!(crate::tangents::generate_tangents(p, normal.tex_coord), "a procedural mesh without UVs");
            }
        }
    }
}

/// Builds scenes node by node.
#[derive(Default)]
pub struct SceneBuilder {
    scene: Scene,
}

impl SceneBuilder {
    /// Goes on building `scene` (a scene made by another builder, to add to it).
    pub fn from_scene(scene: Scene) -> Self {
        Self { scene }
    }

    /// Adds a matte dielectric material of one base colour (metallic 0, roughness 1, as kiln's
    /// scenes have always been drawn; glTF's default would be a metal); returns its index.
    pub fn material(&mut self, name: &str, base_color: Vec4) -> usize {
        self.scene.materials.push(Material { name: Some(name.into()), base_color, metallic: 0.0, ..Default::default() });
        self.scene.materials.len() - 1
    }

    /// Adds a texture of `image` (trilinear, repeating), read through TEXCOORD_0 scaled by
    /// `repeats` (KHR_texture_transform's scale, so a tile map repeats over a large plane).
    pub fn texture(&mut self, image: crate::Image, repeats: f32) -> crate::TextureRef {
        self.scene.images.push(image);
        let image = self.scene.images.len() - 1;
        self.scene.textures.push(crate::Texture { image, sampler: Default::default() });
        let transform = (repeats != 1.0).then(|| glam::Mat3::from_scale(glam::Vec2::splat(repeats)));
        crate::TextureRef { texture: self.scene.textures.len() - 1, tex_coord: 0, transform }
    }

    /// The material `m`, to give it what an authored one has (maps, metal, roughness).
    pub fn material_mut(&mut self, m: usize) -> &mut Material {
        &mut self.scene.materials[m]
    }

    /// Adds a mesh; returns its index.
    pub fn mesh(&mut self, name: &str, primitives: Vec<Primitive>) -> usize {
        self.scene.meshes.push(Mesh { name: Some(name.into()), primitives, weights: Vec::new() });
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

    /// A mixed point light (the procedural scenes are made to be baked) on a root node.
    pub fn point_light(&mut self, name: &str, position: Vec3, color: Vec3, intensity: f32) -> usize {
        let n = self.scene.add_point_light(name, position, color, intensity);
        let light = self.scene.nodes[n].light.unwrap();
        self.scene.lights[light].mode = LightMode::Mixed;
        n
    }

    /// Adds a mixed directional light shining along `direction` (its node's -Z), with
    /// `intensity` in lux.
    pub fn sun(&mut self, name: &str, direction: Vec3, color: Vec3, intensity: f32) -> usize {
        let n = self.point_light(name, Vec3::ZERO, color, intensity);
        let light = self.scene.nodes[n].light.unwrap();
        self.scene.lights[light].kind = crate::LightKind::Directional;
        let rotation = glam::Quat::from_rotation_arc(Vec3::NEG_Z, direction.normalize());
        self.scene.nodes[n].trs = crate::Trs { rotation, ..Default::default() };
        self.scene.nodes[n].local = self.scene.nodes[n].trs.matrix();
        n
    }

    /// The scene, its world transforms resolved and its normal-mapped primitives given
    /// MikkTSpace tangents, as the importer gives a file's.
    pub fn build(mut self) -> Scene {
        add_normal_map_tangents(&mut self.scene);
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
    b.node("crate.001", Mat4::from_translation(Vec3::new(-1.2, 1.5, 0.3)) * Mat4::from_rotation_y(0.6), Some(crate_));
    for (i, x) in [-3.0f32, 3.0].into_iter().enumerate() {
        b.node(&format!("pillar.{i}"), Mat4::from_translation(Vec3::new(x, 1.5, -2.5)), Some(pillar));
    }
    b.node("block", Mat4::from_translation(Vec3::new(1.5, 0.4, 0.0)) * Mat4::from_rotation_y(-0.4), Some(block));
    b.point_light("warm", Vec3::new(-2.0, 3.0, 2.0), Vec3::new(1.0, 0.8, 0.6), 12.0);
    b.point_light("cool", Vec3::new(2.5, 2.5, 1.5), Vec3::new(0.5, 0.7, 1.0), 10.0);
    b.point_light("green", Vec3::new(0.0, 2.0, -1.5), Vec3::new(0.5, 1.0, 0.5), 6.0);
    let mut scene = b.build();
    scene.append(humanoid(Vec4::new(0.85, 0.55, 0.35, 1.0)), Mat4::from_translation(Vec3::new(0.2, 0.0, 1.6)), "walker");
    scene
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
        start: 0.0,
        end: 2.0,
    });
    scene.update_world_transforms();
    scene
}

/// Joints of [`humanoid`]: (name, parent, bind position in metres, tube radius to the child).
const HUMANOID_JOINTS: [(&str, Option<usize>, [f32; 3]); 19] = [
    ("hips", None, [0.0, 0.95, 0.0]),
    ("spine", Some(0), [0.0, 1.1, 0.0]),
    ("chest", Some(1), [0.0, 1.3, 0.0]),
    ("neck", Some(2), [0.0, 1.5, 0.0]),
    ("head", Some(3), [0.0, 1.6, 0.0]),
    ("shoulder.L", Some(2), [0.12, 1.45, 0.0]),
    ("upper_arm.L", Some(5), [0.2, 1.45, 0.0]),
    ("forearm.L", Some(6), [0.24, 1.17, 0.0]),
    ("hand.L", Some(7), [0.26, 0.9, 0.03]),
    ("shoulder.R", Some(2), [-0.12, 1.45, 0.0]),
    ("upper_arm.R", Some(9), [-0.2, 1.45, 0.0]),
    ("forearm.R", Some(10), [-0.24, 1.17, 0.0]),
    ("hand.R", Some(11), [-0.26, 0.9, 0.03]),
    ("thigh.L", Some(0), [0.1, 0.9, 0.0]),
    ("shin.L", Some(13), [0.11, 0.5, 0.0]),
    ("foot.L", Some(14), [0.11, 0.08, 0.0]),
    ("thigh.R", Some(0), [-0.1, 0.9, 0.0]),
    ("shin.R", Some(16), [-0.11, 0.5, 0.0]),
    ("foot.R", Some(17), [-0.11, 0.08, 0.0]),
];

/// Limbs: (joint that moves the tube, joint at its far end, radius at start, radius at end).
const HUMANOID_LIMBS: [(usize, usize, f32, f32); 15] = [
    (0, 2, 0.14, 0.15),   // pelvis and belly (hips to chest)
    (2, 3, 0.16, 0.08),   // chest to neck
    (3, 4, 0.05, 0.05),   // neck
    (6, 7, 0.055, 0.045), // upper arms
    (7, 8, 0.045, 0.035), // forearms
    (10, 11, 0.055, 0.045),
    (11, 12, 0.045, 0.035),
    (13, 14, 0.08, 0.06),  // thighs
    (14, 15, 0.06, 0.045), // shins
    (16, 17, 0.08, 0.06),
    (17, 18, 0.06, 0.045),
    (5, 6, 0.06, 0.055), // shoulders
    (9, 10, 0.06, 0.055),
    (4, 4, 0.11, 0.11),   // head: a sphere-ish tube above the head joint
    (15, 15, 0.05, 0.05), // feet: short tubes forward
];

/// A procedural humanoid (1.7 m, facing +Z) with a 19-joint skeleton, smooth skin weights of
/// two to three influences per vertex and one clip, "walk": a generated in-place walk cycle of
/// one second (legs and arms swing, knees and elbows bend, hips bob). `color` is its material.
pub fn humanoid(color: Vec4) -> Scene {
    use crate::{AnimatedPath, Animation, Channel, Influences, Interpolation, Skin, MAX_INFLUENCES};
    let bind: Vec<Vec3> = HUMANOID_JOINTS.iter().map(|j| Vec3::from_array(j.2)).collect();
    let parent = |j: usize| HUMANOID_JOINTS[j].1;
    let mut p = Primitive::default();
    let mut inf = Influences { max_used: 3, max_in_file: 3, ..Default::default() };
    let (rings, sides) = (8usize, 10usize);
    for &(joint, end, r0, r1) in &HUMANOID_LIMBS {
        let (a, b) = match (joint, end) {
            (4, 4) => (bind[4], bind[4] + Vec3::new(0.0, 0.24, 0.0)),
            (15, 15) => (bind[15], bind[15] + Vec3::new(0.0, -0.03, 0.18)),
            _ => (bind[joint], bind[end]),
        };
        let axis = (b - a).normalize();
        let side = if axis.y.abs() > 0.9 { Vec3::X } else { Vec3::Y }.cross(axis).normalize();
        let up = axis.cross(side);
        let base = p.positions.len() as u32;
        for r in 0..rings {
            let s = r as f32 / (rings - 1) as f32;
            // Capsule-like ends: the radius closes towards both ends.
            let bulge = (1.0 - (2.0 * s - 1.0).powi(4)).max(0.15).sqrt();
            let radius = (r0 + (r1 - r0) * s) * bulge;
            let centre = a + (b - a) * s;
            // Smooth weights: blend into the parent near the start, into the child near the end.
            let mut w: Vec<(usize, f32)> = vec![(joint, 1.0)];
            if let Some(par) = parent(joint) {
                let t = (1.0 - s / 0.3).clamp(0.0, 1.0);
                w.push((par, 0.5 * t * t * (3.0 - 2.0 * t)));
            }
            if end != joint {
                let t = ((s - 0.7) / 0.3).clamp(0.0, 1.0);
                w.push((end, 0.5 * t * t * (3.0 - 2.0 * t)));
            }
            w.retain(|x| x.1 > 1e-4);
            let total: f32 = w.iter().map(|x| x.1).sum();
            for k in 0..sides {
                let ang = std::f32::consts::TAU * k as f32 / sides as f32;
                let n = side * ang.cos() + up * ang.sin();
                p.positions.push(centre + n * radius);
                p.normals.push(n);
                for slot in 0..MAX_INFLUENCES {
                    let (j, wt) = w.get(slot).map_or((0, 0.0), |x| (x.0 as u16, x.1 / total));
                    inf.joints.push(j);
                    inf.weights.push(wt);
                }
            }
        }
        for r in 0..rings as u32 - 1 {
            for k in 0..sides as u32 {
                let (i0, i1) = (base + r * sides as u32 + k, base + r * sides as u32 + (k + 1) % sides as u32);
                let (i2, i3) = (i0 + sides as u32, i1 + sides as u32);
                p.indices.extend_from_slice(&[i0, i1, i2, i1, i3, i2]);
            }
        }
        // Close both ends with a fan, so every limb is a closed mesh: shadow volumes then take
        // the cheap silhouette construction instead of casting both sides of an open tube.
        let s = sides as u32;
        for (ring, centre, normal) in [(0u32, a, -axis), (rings as u32 - 1, b, axis)] {
            let first = base + ring * s;
            let c = p.positions.len() as u32;
            p.positions.push(centre);
            p.normals.push(normal);
            let w0 = first as usize * MAX_INFLUENCES;
            let (js, ws) = (inf.joints[w0..w0 + MAX_INFLUENCES].to_vec(), inf.weights[w0..w0 + MAX_INFLUENCES].to_vec());
            inf.joints.extend(js);
            inf.weights.extend(ws);
            for k in 0..s {
                let (v0, v1) = (first + k, first + (k + 1) % s);
                // Counter-clockwise seen from outside: from -axis at the start, +axis at the end.
                if ring == 0 {
                    p.indices.extend_from_slice(&[c, v1, v0]);
                } else {
                    p.indices.extend_from_slice(&[c, v0, v1]);
                }
            }
        }
    }
    // Winding check: the tubes must face outwards (counter-clockwise seen from outside).
    p.bounds = Aabb::from_points(&p.positions);
    p.influences = Some(inf);
    let mut b = SceneBuilder::default();
    let m = b.material("skin", color);
    p.material = Some(m);
    let mesh = b.mesh("humanoid", vec![p]);
    let mesh_node = b.node("humanoid", Mat4::IDENTITY, Some(mesh));
    let mut scene = b.build();
    scene.nodes[mesh_node].skin = Some(0);
    let first = scene.nodes.len();
    for (j, (name, par, pos)) in HUMANOID_JOINTS.iter().enumerate() {
        let t = Vec3::from_array(*pos) - par.map_or(Vec3::ZERO, |q| bind[q]);
        scene.nodes.push(Node {
            name: Some((*name).into()),
            local: Mat4::from_translation(t),
            trs: crate::Trs { translation: t, ..Default::default() },
            parent: par.map(|q| first + q),
            ..Default::default()
        });
        match par {
            Some(q) => scene.nodes[first + q].children.push(first + j),
            None => scene.roots.push(first + j),
        }
    }
    scene.skins.push(Skin {
        name: Some("humanoid".into()),
        joints: (first..first + HUMANOID_JOINTS.len()).collect(),
        inverse_bind: bind.iter().map(|p| Mat4::from_translation(-*p)).collect(),
        skeleton: Some(first),
    });
    // The walk cycle: nine keys over one second, sampled from sinusoids.
    let keys = 9;
    let times: Vec<f32> = (0..keys).map(|k| k as f32 / (keys - 1) as f32).collect();
    let phase = |t: f32| (t * std::f32::consts::TAU).sin();
    let rot = |joint: usize, f: &dyn Fn(f32) -> glam::Quat| Channel {
        node: first + joint,
        path: AnimatedPath::Rotation,
        interpolation: Interpolation::Linear,
        times: times.clone(),
        values: times.iter().flat_map(|&t| f(t).to_array()).collect(),
    };
    let swing = 0.5;
    let channels = vec![
        rot(13, &|t| glam::Quat::from_rotation_x(-swing * phase(t))),
        rot(16, &|t| glam::Quat::from_rotation_x(swing * phase(t))),
        // Knees bend on the forward swing only.
        rot(14, &|t| glam::Quat::from_rotation_x(0.7 * (phase(t + 0.1)).max(0.0))),
        rot(17, &|t| glam::Quat::from_rotation_x(0.7 * (-phase(t + 0.1)).max(0.0))),
        // Arms swing against the legs, elbows a little bent.
        rot(6, &|t| glam::Quat::from_rotation_x(0.4 * phase(t))),
        rot(10, &|t| glam::Quat::from_rotation_x(-0.4 * phase(t))),
        rot(7, &|t| glam::Quat::from_rotation_x(-0.3 - 0.2 * phase(t).max(0.0))),
        rot(11, &|t| glam::Quat::from_rotation_x(-0.3 - 0.2 * (-phase(t)).max(0.0))),
        rot(2, &|t| glam::Quat::from_rotation_y(0.12 * phase(t))),
        Channel {
            node: first,
            path: AnimatedPath::Translation,
            interpolation: Interpolation::Linear,
            times: times.clone(),
            values: times.iter().flat_map(|&t| [0.0, 0.95 + 0.03 * (2.0 * t * std::f32::consts::TAU).cos(), 0.0]).collect(),
        },
    ];
    scene.animations.push(Animation { name: Some("walk".into()), channels, start: 0.0, end: 1.0 });
    scene.update_world_transforms();
    scene
}

/// The demo's courtyard: a 12 x 12 m paved floor, walls with a doorway in each side and an
/// arch over it, four pillars, a few crates and a low wall, lit by three coloured mixed
/// lamps (warm, cool, green) and a mixed sun — everything static, ready to bake.
pub fn courtyard() -> Scene {
    let mut b = SceneBuilder::default();
    let paving = b.material("paving", Vec4::new(0.62, 0.58, 0.52, 1.0));
    let plaster = b.material("plaster", Vec4::new(0.78, 0.74, 0.68, 1.0));
    let stone = b.material("stone", Vec4::new(0.55, 0.56, 0.6, 1.0));
    let wood = b.material("wood", Vec4::new(0.55, 0.36, 0.2, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(12.0, 12, Some(paving))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    // Each side: two wall pieces either side of a 2 m doorway, and an arch block above it.
    let piece = b.mesh("wall", vec![box_primitive(Vec3::new(2.5, 1.5, 0.2), Some(plaster))]);
    let arch = b.mesh("arch", vec![box_primitive(Vec3::new(1.0, 0.35, 0.2), Some(stone))]);
    for side in 0..4 {
        let rot = Mat4::from_rotation_y(side as f32 * std::f32::consts::FRAC_PI_2);
        for x in [-3.5f32, 3.5] {
            b.node(&format!("wall.{side}.{x}"), rot * Mat4::from_translation(Vec3::new(x, 1.5, -6.0)), Some(piece));
        }
        b.node(&format!("arch.{side}"), rot * Mat4::from_translation(Vec3::new(0.0, 2.65, -6.0)), Some(arch));
    }
    let pillar = b.mesh("pillar", vec![box_primitive(Vec3::new(0.3, 1.6, 0.3), Some(stone))]);
    for (i, (x, z)) in [(-3.0, -3.0), (3.0, -3.0), (-3.0, 3.0), (3.0, 3.0)].into_iter().enumerate() {
        b.node(&format!("pillar.{i}"), Mat4::from_translation(Vec3::new(x, 1.6, z)), Some(pillar));
    }
    let crate_ = b.mesh("crate", vec![box_primitive(Vec3::splat(0.4), Some(wood))]);
    for (i, (x, y, z, yaw)) in
        [(-1.2f32, 0.4, -1.0, 0.3f32), (-0.5, 0.4, -1.6, -0.2), (-0.9, 1.2, -1.3, 0.7), (1.8, 0.4, 1.4, 0.5)].into_iter().enumerate()
    {
        b.node(&format!("crate.{i}"), Mat4::from_translation(Vec3::new(x, y, z)) * Mat4::from_rotation_y(yaw), Some(crate_));
    }
    let low = b.mesh("low-wall", vec![box_primitive(Vec3::new(1.2, 0.35, 0.15), Some(stone))]);
    b.node("low-wall", Mat4::from_translation(Vec3::new(1.5, 0.35, -1.5)) * Mat4::from_rotation_y(0.4), Some(low));
    // A red-painted wall beside the walker's loop, facing the camera and the warm lamp: the
    // light it bounces tints what passes it (the light probes carry that to the walker).
    let red = b.material("red paint", Vec4::new(0.8, 0.12, 0.08, 1.0));
    let painted = b.mesh("painted-wall", vec![box_primitive(Vec3::new(0.1, 1.1, 0.9), Some(red))]);
    b.node("painted-wall", Mat4::from_translation(Vec3::new(-2.9, 1.1, 0.4)), Some(painted));
    b.point_light("warm", Vec3::new(-2.5, 2.8, 1.5), Vec3::new(1.0, 0.75, 0.5), 14.0);
    b.point_light("cool", Vec3::new(2.8, 2.6, -2.0), Vec3::new(0.5, 0.7, 1.0), 12.0);
    b.point_light("green", Vec3::new(0.5, 3.0, 3.2), Vec3::new(0.55, 1.0, 0.55), 9.0);
    // A low afternoon sun (38 degrees up): the walls' shadows cover about a third of the floor.
    b.sun("sun", Vec3::new(0.55, -0.62, 0.55), Vec3::new(1.0, 0.92, 0.8), 2.0);
    b.build()
}

/// Where the demo's walker is at time `t` (seconds): a loop through the courtyard's light and
/// shadow, walking at 1.1 m/s. Returns (position, yaw in radians about +Y facing +Z).
pub fn courtyard_path(t: f32) -> (Vec3, f32) {
    let (rx, rz) = (2.0f32, 1.4f32);
    // Angular speed so that the ellipse's average speed is about 1.1 m/s.
    let w = 1.1 / (0.5 * (rx + rz));
    let a = t * w;
    let p = Vec3::new(rx * a.cos(), 0.0, rz * a.sin() + 0.2);
    let v = Vec3::new(-rx * a.sin(), 0.0, rz * a.cos());
    (p, v.x.atan2(v.z))
}

/// `props` UV spheres of 16,384 triangles each on a square grid over a floor, under one sun:
/// the ray casters' curved scene; one mesh drawn `props` times.
pub fn props_on_floor(props: usize) -> Scene {
    props_grid(props, false)
}

/// [`props_on_floor`] with every prop a mesh of its own (radii 0.7 to 0.9 m), as a real
/// world's million triangles are: each mesh is charted and unwrapped by itself, so this is
/// the bake's scale scene (64 props: a million triangles), the one that measures the layout.
pub fn distinct_props_on_floor(props: usize) -> Scene {
    props_grid(props, true)
}

fn props_grid(props: usize, distinct: bool) -> Scene {
    let mut b = SceneBuilder::default();
    let stone = b.material("stone", Vec4::new(0.7, 0.68, 0.64, 1.0));
    let side = (props as f32).sqrt().ceil().max(1.0);
    let floor = b.mesh("floor", vec![plane_primitive(side * 4.0 + 4.0, 16, Some(stone))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let shared = (!distinct).then(|| b.mesh("prop", vec![uv_sphere(0.8, 64, 128, Some(stone))]));
    for i in 0..props {
        // The golden ratio's fraction spreads the radii evenly without repeating.
        let radius = if distinct { 0.7 + 0.2 * (i as f32 * 0.618_034).fract() } else { 0.8 };
        let prop = shared.unwrap_or_else(|| b.mesh(&format!("prop.{i}"), vec![uv_sphere(radius, 64, 128, Some(stone))]));
        let (x, z) = ((i % side as usize) as f32, (i / side as usize) as f32);
        let at = Vec3::new((x - (side - 1.0) * 0.5) * 4.0, radius, (z - (side - 1.0) * 0.5) * 4.0);
        b.node(&format!("prop.{i}"), Mat4::from_translation(at), Some(prop));
    }
    b.sun("sun", Vec3::new(-0.4, -1.0, -0.3), Vec3::ONE, 3.0);
    b.build()
}

/// The room of the shadow and prebaked benchmarks (`kiln bench`): a 12 x 12 m stone floor,
/// four walls, four pillars and three mixed point lights (warm, cool, green); walkers go in
/// with [`add_walkers`].
pub fn shadow_room() -> Scene {
    let mut b = SceneBuilder::default();
    let stone = b.material("stone", Vec4::new(0.7, 0.68, 0.64, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(12.0, 24, Some(stone))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let wall = b.mesh("wall", vec![box_primitive(Vec3::new(6.0, 1.5, 0.15), Some(stone))]);
    for (i, (pos, yaw)) in [
        (Vec3::new(0.0, 1.5, -6.0), 0.0f32),
        (Vec3::new(0.0, 1.5, 6.0), 0.0),
        (Vec3::new(-6.0, 1.5, 0.0), 90.0),
        (Vec3::new(6.0, 1.5, 0.0), 90.0),
    ]
    .into_iter()
    .enumerate()
    {
        b.node(&format!("wall.{i}"), Mat4::from_translation(pos) * Mat4::from_rotation_y(yaw.to_radians()), Some(wall));
    }
    let pillar = b.mesh("pillar", vec![box_primitive(Vec3::new(0.25, 1.5, 0.25), Some(stone))]);
    for (i, (x, z)) in [(-3.0, -3.0), (3.0, -3.0), (-3.0, 3.0), (3.0, 3.0)].into_iter().enumerate() {
        b.node(&format!("pillar.{i}"), Mat4::from_translation(Vec3::new(x, 1.5, z)), Some(pillar));
    }
    b.point_light("warm", Vec3::new(-2.0, 2.6, 1.0), Vec3::new(1.0, 0.8, 0.6), 10.0);
    b.point_light("cool", Vec3::new(2.5, 2.4, -1.5), Vec3::new(0.6, 0.75, 1.0), 10.0);
    b.point_light("green", Vec3::new(0.5, 2.8, 3.0), Vec3::new(0.6, 1.0, 0.6), 8.0);
    b.build()
}

/// Places `count` (up to four) [`humanoid`] walkers around [`shadow_room`]'s floor, named
/// `walker.N`. Returns the clip each is to be posed with, mid-walk: (animation, time), for
/// `kiln_anim::apply_animation` with its clip looping.
pub fn add_walkers(scene: &mut Scene, count: usize) -> Vec<(usize, f32)> {
    let mut clips = Vec::new();
    for (i, w) in ROOM_WALKERS.into_iter().take(count).enumerate() {
        let placement = Mat4::from_translation(Vec3::new(w.x, 0.0, w.z)) * Mat4::from_rotation_y(w.yaw_degrees.to_radians());
        let offsets = scene.append(humanoid(WALKER_COLOR), placement, &format!("walker.{i}"));
        clips.push((offsets.animations, w.time));
    }
    clips
}

/// Where [`add_walkers`] puts a walker on [`shadow_room`]'s floor, and when in its clip.
#[derive(Clone, Copy, Debug)]
pub struct WalkerSpot {
    /// Position on the floor (y = 0).
    pub x: f32,
    /// Position on the floor (y = 0).
    pub z: f32,
    /// Turned about +Y, in degrees (0 faces +Z).
    pub yaw_degrees: f32,
    /// Seconds into its "walk" clip (looped).
    pub time: f32,
}

/// The four walkers of [`add_walkers`], as other engines place them (`kiln bench --suite web`).
pub const ROOM_WALKERS: [WalkerSpot; 4] = [
    WalkerSpot { x: -1.5, z: 0.0, yaw_degrees: 30.0, time: 0.2 },
    WalkerSpot { x: 1.0, z: 1.5, yaw_degrees: -60.0, time: 0.2 + 0.23 * 1.0 },
    WalkerSpot { x: 0.5, z: -2.0, yaw_degrees: 150.0, time: 0.2 + 0.23 * 2.0 },
    WalkerSpot { x: -2.0, z: 2.5, yaw_degrees: 90.0, time: 0.2 + 0.23 * 3.0 },
];

/// The walkers' material colour in [`add_walkers`].
pub const WALKER_COLOR: Vec4 = Vec4::new(0.8, 0.5, 0.35, 1.0);

/// The Cycles calibration scene of `tools/blender/bake_lightmap.py`: a 4x4 m floor, a 1 m box at
/// its centre, albedo 0.8, one point light of 79.58 W/sr (Blender's 1000 W) at glTF
/// (1.5, 2.0, -0.5), baked; `boxes` more boxes around it grow the scene.
pub fn calibration_scene(boxes: usize) -> Scene {
    let mut b = SceneBuilder::default();
    let m = b.material("lambert", Vec4::new(0.8, 0.8, 0.8, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(4.0, 1, Some(m))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let cube = b.mesh("box", vec![box_primitive(Vec3::splat(0.5), Some(m))]);
    b.node("box", Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)), Some(cube));
    let small = b.mesh("small", vec![box_primitive(Vec3::splat(0.05), Some(m))]);
    for i in 0..boxes {
        let a = i as f32 * 2.399; // golden angle: spread without overlap
        let r = 0.9 + 0.9 * (i as f32 / boxes.max(1) as f32);
        b.node(&format!("small.{i}"), Mat4::from_translation(Vec3::new(r * a.cos(), 0.05, r * a.sin())), Some(small));
    }
    b.point_light("lamp", Vec3::new(1.5, 2.0, -0.5), Vec3::ONE, 1000.0 / (4.0 * std::f32::consts::PI));
    let mut s = b.build();
    s.lights[0].mode = LightMode::Baked;
    s
}
