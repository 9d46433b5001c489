//! GPU morph targets against a CPU reference of the glTF equations, written here (positions
//! = base + Σ w_i ΔP_i, in f64; LINEAR weights sampled by the spec's formula): the rendered
//! coverage may differ from the reference's projected triangles only at pixels whose centre
//! lies within 0.5 px of the reference's silhouette. Checked on Khronos's AnimatedMorphCube
//! at several times of its clip, and on a sphere with six targets (four on the GPU, two
//! summed on the CPU, and a node's own weights), as queried and with the GLES2 minimums
//! forced (eight attributes: every weight on the CPU).

use glam::{DVec3, Mat4, Vec2, Vec3};
use kiln_gl::{Capabilities, HeadlessContext};
use kiln_render::{FrameSettings, Renderer, View};
use kiln_scene::{AnimatedPath, Camera, MorphTarget, Projection, Scene};
use kiln_testkit::{asset, OracleCamera};
use std::collections::HashMap;

const SIZE: u32 = 96;

/// The spec's LINEAR sampling of a weights channel at `t`, independently of kiln-anim.
fn linear_weights(times: &[f32], values: &[f32], t: f32) -> Vec<f32> {
    let n = values.len() / times.len();
    let key = |k: usize| &values[k * n..k * n + n];
    if t <= times[0] {
        return key(0).to_vec();
    }
    let Some(k) = (0..times.len() - 1).find(|&k| t < times[k + 1]) else { return key(times.len() - 1).to_vec() };
    let s = (t - times[k]) / (times[k + 1] - times[k]);
    key(k).iter().zip(key(k + 1)).map(|(a, b)| a * (1.0 - s) + b * s).collect()
}

/// World-space triangles of every mesh instance, morphed by the reference's equations with
/// the weights `weights_of(node)` gives.
fn reference_triangles(scene: &Scene, weights_of: &dyn Fn(usize) -> Vec<f32>) -> Vec<[Vec3; 3]> {
    let mut out = Vec::new();
    for inst in scene.mesh_instances() {
        let w = weights_of(inst.node);
        for p in &scene.meshes[inst.mesh].primitives {
            let moved: Vec<Vec3> = (0..p.positions.len())
                .map(|v| {
                    let mut x = p.positions[v].as_dvec3();
                    for (t, &wi) in p.targets.iter().zip(&w) {
                        x += t.positions[v].as_dvec3() * wi as f64;
                    }
                    inst.world.transform_point3(x.as_vec3())
                })
                .collect();
            out.extend(p.indices.chunks_exact(3).map(|t| [moved[t[0] as usize], moved[t[1] as usize], moved[t[2] as usize]]));
        }
    }
    out
}

fn cross(a: Vec2, b: Vec2) -> f32 {
    a.x * b.y - a.y * b.x
}

/// Distance from `p` to the segment `a`-`b`.
fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let s = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    (a + ab * s - p).length()
}

/// The reference in screen space: coverage at pixel centres and the silhouette edges (edges,
/// welded by position, with exactly one camera-facing triangle).
fn reference_image(tris: &[[Vec3; 3]], cam: &OracleCamera) -> (Vec<bool>, Vec<(Vec2, Vec2)>) {
    let projected: Vec<[Vec2; 3]> = tris.iter().map(|t| t.map(|p| cam.project(p).expect("in front of the eye"))).collect();
    let mut coverage = vec![false; (SIZE * SIZE) as usize];
    for t in &projected {
        for y in 0..SIZE {
            for x in 0..SIZE {
                let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let s = [cross(t[1] - t[0], c - t[0]), cross(t[2] - t[1], c - t[1]), cross(t[0] - t[2], c - t[2])];
                if s.iter().all(|&v| v >= 0.0) || s.iter().all(|&v| v <= 0.0) {
                    coverage[(y * SIZE + x) as usize] = true;
                }
            }
        }
    }
    let key = |p: Vec3| (p * 1e4).round().as_ivec3().to_array();
    // Per welded edge: how many camera-facing triangles use it, and its screen segment.
    type Edge = ([i32; 3], [i32; 3]);
    let mut facing: HashMap<Edge, (usize, (Vec2, Vec2))> = HashMap::new();
    for (t, s) in tris.iter().zip(&projected) {
        // Pixel rows go down, so counter-clockwise in the world is negative area here.
        if cross(s[1] - s[0], s[2] - s[0]) >= 0.0 {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
            let e = facing.entry(if a < b { (a, b) } else { (b, a) }).or_insert((0, (s[k], s[(k + 1) % 3])));
            e.0 += 1;
        }
    }
    (coverage, facing.into_values().filter(|(n, _)| *n == 1).map(|(_, e)| e).collect())
}

/// The farthest (in pixels) that a pixel whose coverage differs from the reference's lies
/// from the reference's silhouette, and how many pixels the reference covers.
fn worst_miss(rgba: &[u8], tris: &[[Vec3; 3]], cam: &OracleCamera) -> (f32, usize) {
    let (coverage, silhouette) = reference_image(tris, cam);
    let mut worst = 0.0f32;
    for (i, px) in rgba.chunks_exact(4).enumerate() {
        if (px[3] > 0) != coverage[i] {
            let c = Vec2::new((i as u32 % SIZE) as f32 + 0.5, (i as u32 / SIZE) as f32 + 0.5);
            let d = silhouette.iter().map(|(a, b)| segment_distance(c, *a, *b)).fold(f32::INFINITY, f32::min);
            worst = worst.max(d);
        }
    }
    (worst, coverage.iter().filter(|c| **c).count())
}

/// A camera on the scene's box, looking from above the +X+Z corner.
fn camera_for(tris: &[[Vec3; 3]]) -> (OracleCamera, Camera) {
    let b = kiln_scene::Aabb::from_points(tris.iter().flatten());
    let r = b.radius();
    let eye = b.center() + Vec3::new(0.8, 0.5, 1.0).normalize() * r * 2.8;
    let cam = OracleCamera { eye, target: b.center(), up: Vec3::Y, fov_y: 40f32.to_radians(), near: r * 0.05, width: SIZE, height: SIZE };
    let camera = Camera::look_at(eye, cam.target, Vec3::Y, Projection::Perspective { fov_y: cam.fov_y, near: cam.near }).unwrap();
    (cam, camera)
}

fn render(renderer: &mut Renderer, scene: &Scene, camera: Camera) -> Vec<u8> {
    let gpu = renderer.upload(scene).unwrap();
    let mut frame = FrameSettings::new(SIZE, SIZE, camera);
    frame.view = View::Albedo;
    renderer.render(scene, &gpu, &frame).unwrap()
}

/// [`worst_miss`], said on stderr, and the render written to `$KILN_MORPH_PNG/NAME.png` when
/// that is set (to look at).
fn measured(name: &str, rgba: &[u8], tris: &[[Vec3; 3]], cam: &OracleCamera) -> (f32, usize) {
    let (worst, covered) = worst_miss(rgba, tris, cam);
    eprintln!("{name}: worst {worst:.3} px over {covered} pixels");
    if let Ok(dir) = std::env::var("KILN_MORPH_PNG") {
        image::save_buffer(format!("{dir}/{name}.png"), rgba, SIZE, SIZE, image::ColorType::Rgba8).unwrap();
    }
    (worst, covered)
}

#[test]
fn animated_morph_cube_matches_the_spec_within_half_a_pixel() {
    let base = kiln_scene::load(asset("AnimatedMorphCube/AnimatedMorphCube.gltf"), &Default::default()).unwrap();
    assert!(base.not_drawn.is_empty(), "morph targets are drawn now: {:?}", base.not_drawn);
    let ch = &base.animations[0].channels[0];
    assert_eq!(ch.path, AnimatedPath::Weights);
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    for minimums in [false, true] {
        let mut renderer = Renderer::new(ctx.gl().clone(), Capabilities::query(ctx.gl(), minimums));
        for t in [0.6, 1.4, 2.3, 3.1, 3.9] {
            let mut scene = base.clone();
            kiln_anim::apply_animation(&mut scene, 0, t, kiln_anim::TimeMode::Clamp);
            let want = linear_weights(&ch.times, &ch.values, t);
            let tris = reference_triangles(&scene, &|_| want.clone());
            let (cam, camera) = camera_for(&reference_triangles(&base, &|_| vec![0.0; 2]));
            let rgba = render(&mut renderer, &scene, camera);
            let (worst, covered) = measured(&format!("cube_{t}_{minimums}"), &rgba, &tris, &cam);
            assert!(covered > 500, "t = {t}: the cube covers only {covered} pixels");
            assert!(worst <= 0.5, "t = {t} (minimums {minimums}, weights {want:?}): a pixel {worst:.2} px from the silhouette differs");
            // The oracle can fail: the unmorphed cube's silhouette is pixels away.
            let (unmorphed, _) = worst_miss(&rgba, &reference_triangles(&base, &|_| vec![0.0; 2]), &cam);
            assert!(unmorphed > 1.5, "t = {t}: the morph moves the silhouette only {unmorphed:.2} px");
        }
    }
}

/// A sphere with six targets, each pushing a different band of it out along one axis.
fn six_target_sphere() -> Scene {
    let mut p = kiln_scene::procedural::uv_sphere(1.0, 12, 16, None);
    let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
    p.targets = axes
        .iter()
        .map(|&a| {
            let positions: Vec<Vec3> = p.positions.iter().map(|&v| a * 0.6 * v.dot(a).max(0.0).powi(2)).collect();
            MorphTarget { bounds: kiln_scene::Aabb::from_points(&positions), positions, normals: None, tangents: None }
        })
        .collect();
    let mut b = kiln_scene::procedural::SceneBuilder::default();
    let mesh = b.mesh("blob", vec![p]);
    let node = b.node("blob", Mat4::IDENTITY, Some(mesh));
    let mut scene = b.build();
    scene.meshes[mesh].weights = vec![0.9, 0.2, -0.5, 0.7, 0.35, 0.6];
    // The node's own weights override the mesh's (glTF `node.weights`).
    scene.nodes[node].weights = Some(vec![0.9, 0.25, -0.5, 0.8, 0.4, 0.6]);
    scene
}

#[test]
fn six_targets_four_on_the_gpu_and_two_on_the_cpu_match_the_spec() {
    let scene = six_target_sphere();
    let want = scene.nodes[0].weights.clone().unwrap();
    let tris = reference_triangles(&scene, &|_| want.clone());
    let (cam, camera) = camera_for(&tris);
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    for minimums in [false, true] {
        let caps = Capabilities::query(ctx.gl(), minimums);
        let mut renderer = Renderer::new(ctx.gl().clone(), caps.clone());
        let gpu = renderer.upload(&scene).unwrap();
        // Four on the GPU where attributes allow (position displacements only: one each),
        // none at the GLES2 minimum.
        let gpu_targets = gpu.meshes[0][0].morph.targets;
        assert_eq!(gpu_targets, if minimums { 0 } else { 4 }, "max attributes {}", caps.max_vertex_attribs);
        let rgba = render(&mut renderer, &scene, camera);
        let (worst, covered) = measured(&format!("sphere_{minimums}"), &rgba, &tris, &cam);
        assert!(covered > 1000, "the sphere covers only {covered} pixels");
        assert!(worst <= 0.5, "minimums {minimums}: a pixel {worst:.2} px from the silhouette differs");
        // Dropping the two CPU weights moves the silhouette visibly: they are really applied.
        let gpu_only: Vec<f32> = want.iter().map(|&w| if w.abs() < 0.5 { 0.0 } else { w }).collect();
        let (without, _) = worst_miss(&rgba, &reference_triangles(&scene, &|_| gpu_only.clone()), &cam);
        assert!(without > 1.0, "without the CPU's weights the silhouette moves only {without:.2} px");
    }
}

#[test]
fn morphed_normals_are_the_renormalised_sum() {
    // The normals view of the cube half way through its clip against the reference's normals
    // (base + Σ w ΔN, renormalised) at the pixel centres a face covers.
    let base = kiln_scene::load(asset("AnimatedMorphCube/AnimatedMorphCube.gltf"), &Default::default()).unwrap();
    let mut scene = base.clone();
    kiln_anim::apply_animation(&mut scene, 0, 2.3, kiln_anim::TimeMode::Clamp);
    let w = kiln_scene::node_weights(&scene.nodes[0], &scene.meshes[0]).to_vec();
    let p = &scene.meshes[0].primitives[0];
    let world = scene.nodes[0].world;
    let normals: Vec<DVec3> = (0..p.normals.len())
        .map(|v| {
            let mut n = p.normals[v].as_dvec3();
            for (t, &wi) in p.targets.iter().zip(&w) {
                n += t.normals.as_ref().unwrap()[v].as_dvec3() * wi as f64;
            }
            glam::Mat3::from_mat4(world).inverse().transpose().mul_vec3(n.normalize().as_vec3()).normalize().as_dvec3()
        })
        .collect();
    let ctx = HeadlessContext::new().unwrap();
    let mut renderer = Renderer::new(ctx.gl().clone(), Capabilities::query(ctx.gl(), false));
    let (_, camera) = camera_for(&reference_triangles(&base, &|_| vec![0.0; 2]));
    let gpu = renderer.upload(&scene).unwrap();
    let mut frame = FrameSettings::new(SIZE, SIZE, camera);
    frame.view = View::Normals;
    let rgba = renderer.render(&scene, &gpu, &frame).unwrap();
    let shown = kiln_testkit::decode_normals_view(&rgba);
    // Every normal drawn must be one of the faces' reference normals (the cube's faces are
    // flat: each face's vertices share one).
    let mut checked = 0;
    for n in shown.iter().flatten() {
        let best = normals.iter().map(|r| r.dot(n.as_dvec3())).fold(-1.0, f64::max);
        assert!(best > 0.995, "a drawn normal {n} is {:.1} degrees from every reference normal", best.acos().to_degrees());
        checked += 1;
    }
    assert!(checked > 500, "only {checked} pixels drawn");
}

#[test]
fn a_morphed_caster_casts_its_volume_from_the_morphed_shape() {
    // A box on a floor under a point light, its top pushed up by a target at weight 0.8: the
    // caster mesh the volumes are drawn from holds the morphed vertices (and no base top).
    let mut b = kiln_scene::procedural::SceneBuilder::default();
    let floor = b.mesh("floor", vec![kiln_scene::procedural::plane_primitive(8.0, 1, None)]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let mut boxed = kiln_scene::procedural::box_primitive(Vec3::splat(0.5), None);
    let up: Vec<Vec3> = boxed.positions.iter().map(|p| if p.y > 0.0 { Vec3::Y * 1.5 } else { Vec3::ZERO }).collect();
    boxed.targets = vec![MorphTarget { bounds: kiln_scene::Aabb::from_points(&up), positions: up, normals: None, tangents: None }];
    let mesh = b.mesh("box", vec![boxed]);
    let node = b.node("box", Mat4::from_translation(Vec3::Y * 0.5), Some(mesh));
    b.point_light("lamp", Vec3::new(1.0, 5.0, 1.0), Vec3::ONE, 20.0);
    let mut scene = b.build();
    scene.meshes[mesh].weights = vec![0.8];
    let tris = reference_triangles(&scene, &|n| if n == node { vec![0.8] } else { Vec::new() });
    let (_, camera) = camera_for(&tris);
    let mut settings = FrameSettings::new(SIZE, SIZE, camera);
    settings.shadows = true;
    let mut casters = kiln_render::front::shadows::CasterMeshes::new(true);
    let plan = kiln_render::FramePlan::new(&scene, None, &settings, &mut casters).unwrap();
    let volumes: Vec<_> = plan.steps.iter().filter_map(|p| p.volumes.as_ref()).flat_map(|s| &s.volumes).collect();
    let v = volumes.iter().find(|v| v.caster.0 == Some(node)).expect("the morphed box casts a volume of its own pose");
    let (caster, _) = casters.get(&v.caster).unwrap();
    let held: Vec<Vec3> = caster.volume_vertices().iter().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
    let p = &scene.meshes[mesh].primitives[0];
    for (i, base) in p.positions.iter().enumerate() {
        let want = *base + p.targets[0].positions[i] * 0.8;
        assert!(held.iter().any(|h| (*h - want).length() < 1e-5), "the caster lacks the morphed vertex {want}");
        if p.targets[0].positions[i] != Vec3::ZERO {
            assert!(!held.iter().any(|h| (*h - *base).length() < 1e-3), "the caster still holds the base vertex {base}");
        }
    }
}
