//! GPU skinning against CPU skinning: for every skinned test asset, at several times of every
//! clip, the coverage of the GPU render agrees with a ray cast of the CPU-skinned mesh
//! (intersection over union at least 0.99), as queried and with the GLES2 minimums forced
//! (which splits robot.glb's 43 joints into palette batches). Also the textbook loop.

use glam::Vec3;
use kiln_gl::{Capabilities, HeadlessContext};
use kiln_render::{FrameSettings, Renderer, View};
use kiln_scene::{Camera, Projection, Scene};
use kiln_testkit::{asset, cast_camera, iou, OracleCamera, RayScene};

const SIZE: u32 = 128;

/// Renders `scene` (already posed) and returns (GPU coverage, oracle coverage).
fn coverages(renderer: &mut Renderer, scene: &Scene) -> (Vec<bool>, Vec<bool>, OracleCamera) {
    let posed = kiln_anim::skinned_snapshot(scene);
    let b = posed.bounds();
    let r = b.radius();
    let eye = b.center() + Vec3::new(0.7, 0.4, 1.0).normalize() * r * 2.6;
    let cam = OracleCamera { eye, target: b.center(), up: Vec3::Y, fov_y: 45f32.to_radians(), near: r * 0.01, width: SIZE, height: SIZE };
    let camera = Camera::look_at(eye, cam.target, Vec3::Y, Projection::Perspective { fov_y: cam.fov_y, near: cam.near }).unwrap();
    let gpu = renderer.upload(scene).unwrap();
    let mut frame = FrameSettings::new(SIZE, SIZE, camera);
    frame.view = View::Albedo;
    let rgba = renderer.render(scene, &gpu, &frame).unwrap();
    let gpu_cov: Vec<bool> = rgba.chunks_exact(4).map(|p| p[3] > 0).collect();
    let oracle = cast_camera(&RayScene::new(&posed), &cam);
    (gpu_cov, oracle.coverage(), cam)
}

/// Every clip at its start, a third, two thirds and its end (or the rest pose without clips).
fn check_asset(path: &str, textbook: bool) {
    let file = asset(path);
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    let base = kiln_scene::load(&file, &Default::default()).unwrap();
    for minimums in [false, true] {
        let caps = Capabilities::query(ctx.gl(), minimums);
        let mut renderer = Renderer::new(ctx.gl().clone(), caps);
        renderer.skinning_textbook = textbook;
        let mut cases: Vec<(String, Scene)> = Vec::new();
        if base.animations.is_empty() {
            cases.push(("rest pose".into(), base.clone()));
        }
        for (i, a) in base.animations.iter().enumerate() {
            for f in [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0] {
                let t = a.start + (a.end - a.start) * f;
                let mut s = base.clone();
                kiln_anim::apply_animation(&mut s, i, t, kiln_anim::TimeMode::Clamp);
                cases.push((format!("clip {i} {:?} at t = {t}", a.name.as_deref().unwrap_or("")), s));
            }
        }
        for (what, scene) in cases {
            let (gpu, oracle, _) = coverages(&mut renderer, &scene);
            let covered = oracle.iter().filter(|c| **c).count();
            assert!(covered > 200, "{path} {what}: the character covers only {covered} pixels");
            let score = iou(&gpu, &oracle);
            assert!(score >= 0.99, "{path} {what} (minimums {minimums}, textbook {textbook}): IoU {score:.4}");
        }
    }
}

#[test]
fn simple_skin() {
    check_asset("SimpleSkin/SimpleSkin.gltf", false);
}

#[test]
fn simple_skin_as_written_by_assimp() {
    check_asset("quad_skin/simple_skin.gltf", false);
}

#[test]
fn rigged_simple() {
    check_asset("RiggedSimple/RiggedSimple.glb", false);
}

#[test]
fn rigged_figure_with_weights_that_do_not_sum_to_one() {
    check_asset("RiggedFigure/RiggedFigure.glb", false);
}

#[test]
fn cesium_man() {
    check_asset("CesiumMan/CesiumMan.glb", false);
}

#[test]
fn fox_all_three_clips() {
    check_asset("Fox/Fox.glb", false);
}

#[test]
fn fox_with_the_textbook_loop() {
    check_asset("Fox/Fox.glb", true);
}

#[test]
fn robot_43_joints_all_clips_split_into_palette_batches_under_the_minimums() {
    check_asset("robot/robot.glb", false);
    // And the split really happens: 43 joints do not fit the minimum palette.
    let ctx = HeadlessContext::new().unwrap();
    let r = Renderer::new(ctx.gl().clone(), Capabilities::query(ctx.gl(), true));
    assert!(r.palette_joints < 43, "palette of {} joints at the GLES2 minimums", r.palette_joints);
}

#[test]
fn quad_skin_with_ten_influences_keeps_eight() {
    let file = asset("quad_skin/quad_skin.glb");
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let inf = scene.meshes.iter().flat_map(|m| &m.primitives).find_map(|p| p.influences.as_ref()).unwrap();
    assert_eq!(inf.max_in_file, 10);
    assert_eq!(inf.max_used, 8);
    for v in 0..inf.weights.len() / 8 {
        let sum: f32 = inf.vertex(v).map(|(_, w)| w).sum();
        assert!((sum - 1.0).abs() < 1e-5, "vertex {v} weights sum to {sum}");
        // Kept the largest: sorted descending.
        let w: Vec<f32> = inf.vertex(v).map(|(_, w)| w).collect();
        assert!(w.windows(2).all(|p| p[0] >= p[1]));
    }
    assert!(scene.warnings.iter().any(|w| w.contains("kept the 8 largest")), "{:?}", scene.warnings);
    check_asset("quad_skin/quad_skin.glb", false);
    check_asset("quad_skin/quad_skin.glb", true);
}

#[test]
fn robot_renders_the_same_with_the_minimums_forced_as_without() {
    let file = asset("robot/robot.glb");
    let ctx = HeadlessContext::new().unwrap();
    let mut scene = kiln_scene::load(&file, &Default::default()).unwrap();
    kiln_anim::apply_animation(&mut scene, 0, 1.3, kiln_anim::TimeMode::Clamp);
    let mut images = Vec::new();
    for minimums in [false, true] {
        let mut r = Renderer::new(ctx.gl().clone(), Capabilities::query(ctx.gl(), minimums));
        let (_, _, cam) = coverages(&mut r, &scene);
        let camera = Camera::look_at(cam.eye, cam.target, Vec3::Y, Projection::Perspective { fov_y: cam.fov_y, near: cam.near }).unwrap();
        let gpu = r.upload(&scene).unwrap();
        let mut frame = FrameSettings::new(SIZE, SIZE, camera);
        frame.view = View::Normals;
        images.push(r.render(&scene, &gpu, &frame).unwrap());
    }
    let differing = images[0]
        .chunks_exact(4)
        .zip(images[1].chunks_exact(4))
        .filter(|(a, b)| a.iter().zip(*b).any(|(x, y)| (*x as i32 - *y as i32).abs() > 2))
        .count();
    assert!(differing <= 4, "{differing} pixels of the normals view differ between the palette sizes");
}
