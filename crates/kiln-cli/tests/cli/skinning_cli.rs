//! `kiln render CHARACTER --time T --animation A` under each GL configuration (an honest ES 2.0
//! context included) against the CPU-skinned ray cast.

use crate::common::{run_ok, scratch, GL_CONFIGS};
use glam::Vec3;
use kiln_testkit::{asset, cast_camera, iou, load_png_rgba, OracleCamera, RayScene};

fn check(file: &str, animation: &str, time: f32) {
    let path = asset(file);
    let dir = scratch(&format!("skin-{animation}"));
    let mut scene = kiln_scene::load(&path, &Default::default()).unwrap();
    let anim = kiln_anim::find_animation(&scene, animation).unwrap();
    kiln_anim::apply_animation(&mut scene, anim, time, kiln_anim::TimeMode::Clamp);
    let posed = kiln_anim::skinned_snapshot(&scene);
    let b = posed.bounds();
    let eye = b.center() + Vec3::new(-0.5, 0.3, 1.0).normalize() * b.radius() * 2.5;
    let cam =
        OracleCamera { eye, target: b.center(), up: Vec3::Y, fov_y: 40f32.to_radians(), near: b.radius() * 0.01, width: 120, height: 120 };
    let oracle = cast_camera(&RayScene::new(&posed), &cam).coverage();
    let v = |p: Vec3| format!("{},{},{}", p.x, p.y, p.z);
    for (config, env) in GL_CONFIGS {
        let out = dir.join(format!("{config}.png"));
        let (e, t, near, time) = (v(cam.eye), v(cam.target), cam.near.to_string(), time.to_string());
        run_ok(
            &[
                "render",
                path.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--size",
                "120x120",
                "--eye",
                &e,
                "--target",
                &t,
                "--fov-y",
                "40",
                "--near",
                &near,
                "--background",
                "transparent",
                "--animation",
                animation,
                "--time",
                &time,
            ],
            env,
        );
        let (_, _, rgba) = load_png_rgba(&out);
        let gpu: Vec<bool> = rgba.chunks_exact(4).map(|p| p[3] > 0).collect();
        let score = iou(&gpu, &oracle);
        assert!(score >= 0.99, "{file} {animation}@{time} [{config}]: IoU {score:.4} (see {})", out.display());
    }
}

#[test]
fn robot_dancing_under_every_gl_configuration() {
    check("robot/robot.glb", "Robot_Dance", 1.7);
}

#[test]
fn fox_running_under_every_gl_configuration() {
    check("Fox/Fox.glb", "Run", 0.4);
}

#[test]
fn cesium_man_keyframe_time_is_the_samplers_own() {
    // CesiumMan's clip runs over the samplers' own times; --time picks them as they are.
    check("CesiumMan/CesiumMan.glb", "0", 1.25);
}
