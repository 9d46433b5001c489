//! Bakes against closed-form answers: a point light and a directional light over a plane
//! (with a box's analytic shadow), a closed emissive box's interreflection series, and the
//! world-space maps' values at their sample points.

use glam::{Mat4, Vec2, Vec3, Vec4};
use kiln_bake::{bake, BakeOptions, Baked, Silent};
use kiln_scene::procedural::{box_primitive, plane_primitive, SceneBuilder};
use kiln_scene::{LayerKind, LightKind, LightMode, Scene};

/// For each covered texel of the baked layer: (world position of its centre, E/pi).
fn texels(scene: &Scene, baked: &Baked, mesh_node: usize) -> Vec<(Vec3, f32)> {
    let out = &baked.output;
    let inst = out.instances.iter().find(|i| i.node == mesh_node).expect("the node is lightmapped");
    let mesh = scene.nodes[mesh_node].mesh.unwrap();
    let (pw, ph) = out.page_sizes[inst.page];
    let layer = &out.layers.iter().find(|(k, _)| *k == LayerKind::Baked).unwrap().1[inst.page];
    let world = scene.nodes[mesh_node].world;
    let mut result = Vec::new();
    for (pi, _) in scene.meshes[mesh].primitives.iter().enumerate() {
        let prim = &out.primitives[&(mesh, pi)];
        let uv1 = prim.uv1.as_ref().unwrap();
        for py in 0..ph {
            for px in 0..pw {
                let page_uv = Vec2::new((px as f32 + 0.5) / pw as f32, (py as f32 + 0.5) / ph as f32);
                let so = inst.scale_offset;
                let uv = (page_uv - Vec2::new(so.z, so.w)) / Vec2::new(so.x, so.y);
                // The triangle holding this texel centre, and where on the surface it is.
                for t in prim.indices.chunks_exact(3) {
                    let (a, b, c) = (uv1[t[0] as usize], uv1[t[1] as usize], uv1[t[2] as usize]);
                    let d = (b - a).perp_dot(c - a);
                    if d.abs() < 1e-12 {
                        continue;
                    }
                    let l1 = (uv - a).perp_dot(c - a) / d;
                    let l2 = (b - a).perp_dot(uv - a) / d;
                    let l0 = 1.0 - l1 - l2;
                    if l0 >= 0.0 && l1 >= 0.0 && l2 >= 0.0 {
                        let p =
                            prim.positions[t[0] as usize] * l0 + prim.positions[t[1] as usize] * l1 + prim.positions[t[2] as usize] * l2;
                        result.push((world.transform_point3(p), layer[(py * pw + px) as usize][0]));
                        break;
                    }
                }
            }
        }
    }
    result
}

fn plane_scene(light: LightKind, at: Vec3, intensity: f32, with_box: bool) -> (Scene, usize) {
    let mut b = SceneBuilder::default();
    let white = b.material("white", Vec4::new(0.8, 0.8, 0.8, 1.0));
    let plane = b.mesh("plane", vec![plane_primitive(4.0, 1, Some(white))]);
    let floor = b.node("floor", Mat4::IDENTITY, Some(plane));
    if with_box {
        let cube = b.mesh("box", vec![box_primitive(Vec3::splat(0.5), Some(white))]);
        b.node("box", Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)), Some(cube));
    }
    b.point_light("light", at, Vec3::ONE, intensity);
    let mut scene = b.build();
    scene.lights[0].kind = light;
    scene.lights[0].mode = LightMode::Baked;
    if light == LightKind::Directional {
        // Point the light node's -Z along the wanted direction (`at` is the direction).
        let n = scene.nodes.iter().position(|n| n.light.is_some()).unwrap();
        let q = glam::Quat::from_rotation_arc(Vec3::NEG_Z, at.normalize());
        scene.nodes[n].local = Mat4::from_quat(q);
        scene.nodes[n].trs.rotation = q;
        scene.nodes[n].trs.translation = Vec3::ZERO;
        scene.update_world_transforms();
    }
    (scene, floor)
}

fn direct_only() -> BakeOptions {
    BakeOptions { texels_per_unit: Some(8.0), bounces: 0, supersample: 4, world_map: None, ..Default::default() }
}

/// The segment from p to the light crosses the unit box on the floor (slab test).
fn box_blocks(p: Vec3, dir: Vec3, dist: f32) -> bool {
    let (lo, hi) = (Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5));
    let inv = dir.recip();
    let (t0, t1) = ((lo - p) * inv, (hi - p) * inv);
    let tmin = t0.min(t1).max_element().max(1e-4);
    let tmax = t0.max(t1).min_element().min(dist);
    tmin <= tmax
}

#[test]
fn point_light_over_a_plane_matches_the_closed_form() {
    let (h, i) = (2.0, 8.0);
    let (scene, floor) = plane_scene(LightKind::Point, Vec3::new(0.3, h, -0.2), i, false);
    let baked = bake(&scene, &direct_only(), &Silent).unwrap();
    let t = texels(&scene, &baked, floor);
    assert!(t.len() > 900, "{} texels", t.len());
    let light = Vec3::new(0.3, h, -0.2);
    // E/pi = I cos(theta) / d^2 / pi = I h / d^3 / pi.
    let err: f64 = t
        .iter()
        .map(|(p, v)| {
            let d = (light - *p).length();
            let want = i * h / (d * d * d) / std::f32::consts::PI;
            ((v - want) / want).abs() as f64
        })
        .sum::<f64>()
        / t.len() as f64;
    assert!(err < 0.01, "mean relative error {:.4}", err);
}

fn check_box_shadow(kind: LightKind, light_at: Vec3, intensity: f32) {
    let (scene, floor) = plane_scene(kind, light_at, intensity, true);
    let baked = bake(&scene, &direct_only(), &Silent).unwrap();
    let t = texels(&scene, &baked, floor);
    let (mut umbra, mut lit, mut lit_err) = (0, 0, 0.0f64);
    let texel = 1.0 / 8.0;
    for (p, v) in &t {
        let (dir, dist, unshadowed) = match kind {
            LightKind::Directional => {
                let d = -light_at.normalize();
                (d, f32::MAX, intensity * d.y / std::f32::consts::PI)
            }
            _ => {
                let d = light_at - *p;
                let len = d.length();
                (d / len, len, intensity * (d.y / len) / (len * len) / std::f32::consts::PI)
            }
        };
        // Classify with a margin of a texel and a half: the texel's whole footprint agrees.
        let samples = [Vec3::ZERO, Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z].map(|o| *p + o * texel * 1.5);
        let blocked: Vec<bool> = samples.iter().map(|q| box_blocks(*q, dir, dist)).collect();
        // Texels under the box itself are inside it: skip them.
        if p.x.abs() < 0.5 + texel * 2.0 && p.z.abs() < 0.5 + texel * 2.0 {
            continue;
        }
        if blocked.iter().all(|b| *b) {
            umbra += 1;
            assert!(*v < 0.01 * unshadowed, "texel at {p} in the umbra holds {v} (unshadowed {unshadowed})");
        } else if blocked.iter().all(|b| !*b) {
            lit += 1;
            lit_err += ((v - unshadowed) / unshadowed).abs() as f64;
        }
    }
    assert!(umbra > 20 && lit > 200, "{umbra} umbra texels, {lit} lit");
    let mean = lit_err / lit as f64;
    assert!(mean < 0.01, "lit texels off by {:.4} on average", mean);
}

#[test]
fn a_box_shadows_a_point_lit_plane_where_geometry_says() {
    check_box_shadow(LightKind::Point, Vec3::new(1.2, 2.5, 0.6), 10.0);
}

#[test]
fn directional_light_over_a_plane_and_its_box_shadow() {
    check_box_shadow(LightKind::Directional, Vec3::new(-1.5, -1.0, -0.5), 2.0);
}

#[test]
fn a_closed_emissive_box_converges_to_the_series() {
    let (emit, albedo) = (0.5f32, 0.6f32);
    let mut b = SceneBuilder::default();
    let m = b.material("walls", Vec4::new(albedo, albedo, albedo, 1.0));
    // The procedural box faces outwards; turn it inside out.
    let mut inside = box_primitive(Vec3::splat(1.0), Some(m));
    for t in inside.indices.chunks_exact_mut(3) {
        t.swap(1, 2);
    }
    inside.normals.iter_mut().for_each(|n| *n = -*n);
    let mesh = b.mesh("room", vec![inside]);
    let node = b.node("room", Mat4::IDENTITY, Some(mesh));
    let mut scene = b.build();
    scene.materials[m].emissive = Vec3::splat(emit);
    for bounces in [0u32, 1, 3] {
        let o = BakeOptions {
            texels_per_unit: Some(4.0),
            bounces,
            supersample: 2,
            area_samples: 256,
            indirect_samples: 256,
            world_map: None,
            ..Default::default()
        };
        let baked = bake(&scene, &o, &Silent).unwrap();
        let t = texels(&scene, &baked, node);
        let mean: f32 = t.iter().map(|(_, v)| *v).sum::<f32>() / t.len() as f32;
        let want: f32 = (0..=bounces).map(|k| emit * albedo.powi(k as i32)).sum();
        assert!(((mean - want) / want).abs() < 0.01, "{bounces} bounces: mean {mean}, expected {want}");
    }
}

#[test]
fn world_space_maps_hold_the_direct_light_at_their_sample_points() {
    let light = Vec3::new(0.4, 2.5, -0.3);
    let (scene, _) = plane_scene(LightKind::Point, light, 9.0, false);
    let height = 0.8;
    let o = BakeOptions { world_map: Some((Some(4.0), height)), bounces: 0, ..direct_only() };
    let baked = bake(&scene, &o, &Silent).unwrap();
    let maps = &baked.output.world_maps;
    assert_eq!(maps.len(), 2, "a combined map and one for the light");
    for map in maps {
        let inv = map.projection.inverse();
        let mut checked = 0;
        for y in 0..map.height {
            for x in 0..map.width {
                let uv = Vec2::new((x as f32 + 0.5) / map.width as f32, (y as f32 + 0.5) / map.height as f32);
                // Back from (u, v) to the world: the floor is y = 0, the map measures at `height`.
                let w = inv * Vec4::new(uv.x, uv.y, 0.0, 1.0);
                let p = Vec3::new(w.x, height, w.z);
                let d2 = (light - p).length_squared();
                let want = 9.0 / d2 / std::f32::consts::PI; // no cosine: distance and occlusion only
                let got = map.texels[(y * map.width + x) as usize][0];
                assert!(((got - want) / want).abs() < 0.01, "map {:?} texel ({x},{y}) at {p}: {got} vs {want}", map.light);
                checked += 1;
            }
        }
        assert!(checked >= 64);
    }
}

#[test]
fn the_same_seed_gives_the_same_bake_whatever_the_thread_count() {
    let (scene, _) = plane_scene(LightKind::Point, Vec3::new(0.3, 2.0, 0.1), 8.0, true);
    let o = BakeOptions { texels_per_unit: Some(4.0), bounces: 1, indirect_samples: 16, ..Default::default() };
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| bake(&scene, &o, &Silent).unwrap());
    let two = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap().install(|| bake(&scene, &o, &Silent).unwrap());
    assert_eq!(one.output.layers, two.output.layers);
    let other = bake(&scene, &BakeOptions { seed: 2, ..o.clone() }, &Silent).unwrap();
    assert_ne!(one.output.layers, other.output.layers, "the seed must matter once bounces sample randomly");
}
