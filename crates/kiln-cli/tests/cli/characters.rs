//! `kiln render WORLD --add CHARACTER@X,Y,Z,YAW:CLIP:OFFSET`: the added character must stand
//! where the placement says, in the pose of its own clip at `--time` plus its own offset. The
//! expected picture is worked out on the CPU (the clip posed with kiln_anim, the placement
//! applied by hand, the contract camera's projection and ray cast from kiln_testkit).

use crate::common::{kiln, scratch, GltfBuilder, KilnRun, GL_CONFIGS};
use glam::{Mat4, Vec2, Vec3};
use kiln_scene::Scene;
use kiln_testkit::{asset, cast_camera, compare_masks, dilate, OracleCamera, RayScene};
use serde_json::json;
use std::path::{Path, PathBuf};

const W: u32 = 200;
const H: u32 = 150;
const EYE: Vec3 = Vec3::new(0.0, 160.0, 260.0);
const TARGET: Vec3 = Vec3::new(0.0, 30.0, -20.0);
const FOV_Y: f32 = 50.0;
/// --time of every render; each character adds its own offset.
const TIME: f32 = 0.2;

fn camera() -> OracleCamera {
    OracleCamera { eye: EYE, target: TARGET, up: Vec3::Y, fov_y: FOV_Y.to_radians(), near: 1.0, width: W, height: H }
}

/// The world: a pure blue ground quad at y = 0 (the Fox is about 80 units tall, 155 long).
fn world(dir: &Path) -> PathBuf {
    let mut g = GltfBuilder::default();
    let s = 500.0;
    let pos = g.floats(&[-s, 0.0, -s, s, 0.0, -s, s, 0.0, s, -s, 0.0, s], 3);
    let idx = g.indices_u16(&[0, 2, 1, 0, 3, 2]);
    let m =
        g.push("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 1, 1], "metallicFactor": 0}, "doubleSided": true}));
    let mesh = g.push("meshes", json!({"primitives": [{"attributes": {"POSITION": pos}, "indices": idx, "material": m}]}));
    g.push("nodes", json!({"mesh": mesh}));
    g.write(dir, "world")
}

fn fox() -> PathBuf {
    asset("Fox/Fox.glb")
}

/// Renders the world with the characters `adds` (the albedo view: no lighting, no shadows,
/// so a character's pixels depend on nothing but its own pose) and returns RGBA.
fn render(world: &Path, adds: &[String], out: &Path, env: &[(&str, &str)]) -> Vec<u8> {
    let (w, h, rgba) = KilnRun::render(world, out)
        .size(W, H)
        .camera(EYE, TARGET, FOV_Y)
        .args(["--time", &TIME.to_string(), "--view", "albedo", "--background", "transparent"])
        .args(adds.iter().flat_map(|a| ["--add", a.as_str()]))
        .env(env)
        .image();
    assert_eq!((w, h), (W, H));
    rgba
}

/// Pixels that are neither background (transparent) nor the blue ground.
fn character_mask(rgba: &[u8]) -> Vec<bool> {
    rgba.chunks_exact(4).map(|p| p[3] > 0 && !(p[2] > 200 && p[0] < 60 && p[1] < 60)).collect()
}

/// The Fox posed on the CPU: `clip` at time `t` (clamped), skinned, then placed by
/// translation * rotation_y(yaw) above its roots.
fn posed_fox(file: &Path, clip: &str, t: f32, at: Vec3, yaw_degrees: f32) -> Scene {
    let mut scene = kiln_scene::load(file, &Default::default()).unwrap();
    let anim = kiln_anim::find_animation(&scene, clip).unwrap();
    kiln_anim::apply_animation(&mut scene, anim, t, kiln_anim::TimeMode::Clamp);
    let mut snap = kiln_anim::skinned_snapshot(&scene);
    let placement = Mat4::from_translation(at) * Mat4::from_rotation_y(yaw_degrees.to_radians());
    for r in snap.roots.clone() {
        snap.nodes[r].local = placement * snap.nodes[r].local;
    }
    snap.update_world_transforms();
    snap
}

/// Continuous pixel bounding box (min, max) of every vertex of `scene` through the camera.
fn projected_box(scene: &Scene) -> (Vec2, Vec2) {
    let cam = camera();
    let mut b = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for inst in scene.mesh_instances() {
        for p in scene.meshes[inst.mesh].primitives.iter().flat_map(|p| &p.positions) {
            let q = cam.project(inst.world.transform_point3(*p)).expect("the character is behind the camera");
            b = (b.0.min(q), b.1.max(q));
        }
    }
    b
}

/// Pixel bounding box (min corner, max corner + 1) of a mask, as continuous coordinates.
fn mask_box(mask: &[bool]) -> (Vec2, Vec2) {
    let mut b = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let p = Vec2::new((i as u32 % W) as f32, (i as u32 / W) as f32);
        b = (b.0.min(p), b.1.max(p + 1.0));
    }
    b
}

fn in_box(b: (Vec2, Vec2), i: usize) -> bool {
    let p = Vec2::new((i as u32 % W) as f32 + 0.5, (i as u32 / W) as f32 + 0.5);
    p.cmpge(b.0).all() && p.cmple(b.1).all()
}

#[test]
fn added_character_stands_where_placed_in_its_clip_pose() {
    let fox = fox();
    let dir = scratch("characters-placed");
    let world = world(&dir);
    for (x, y, z, yaw) in [(60.0, 10.0, -40.0, 90.0), (-50.0, 0.0, 30.0, -140.0)] {
        let add = format!("{}@{x},{y},{z},{yaw}:Walk:0.3", fox.display());
        let expected = posed_fox(&fox, "Walk", TIME + 0.3, Vec3::new(x, y, z), yaw);
        let want = projected_box(&expected);
        assert!(
            want.0.cmpge(Vec2::splat(4.0)).all() && want.1.cmple(Vec2::new(W as f32 - 4.0, H as f32 - 4.0)).all(),
            "{add}: off-screen {want:?}"
        );
        let oracle = cast_camera(&RayScene::new(&expected), &camera());
        let edges = dilate(&oracle.edge_mask(), W, H, 1);
        for (config, env) in GL_CONFIGS {
            let rgba = render(&world, std::slice::from_ref(&add), &dir.join(format!("{config}-{x}.png")), env);
            let mask = character_mask(&rgba);
            let got = mask_box(&mask);
            let off = (got.0 - want.0).abs().max((got.1 - want.1).abs()).max_element();
            assert!(off <= 2.0, "[{config}] {add}: drawn in {got:?}, expected {want:?}");
            // The silhouette, edges aside: the pose at --time 0.2 alone, 0.3 alone or 0 would
            // differ on 57 to 141 pixels here, a mirrored yaw on hundreds.
            let agree = compare_masks(&mask, &oracle.coverage(), &edges);
            assert!(agree.disagreeing() <= 10, "[{config}] {add}: silhouette agrees on {agree}");
        }
    }
}

#[test]
fn each_character_plays_its_own_time_offset() {
    let fox = fox();
    let dir = scratch("characters-offsets");
    let world = world(&dir);
    let spots = [(Vec3::new(-90.0, 0.0, -20.0), 20.0), (Vec3::new(90.0, 0.0, -20.0), -20.0)];
    let add = |k: usize, offset: f32| {
        format!("{}@{},{},{},{}:Walk:{offset}", fox.display(), spots[k].0.x, spots[k].0.y, spots[k].0.z, spots[k].1)
    };
    // Each character's screen area over both poses, a little widened; the two must not meet.
    let area = |k: usize| {
        let boxes = [0.0, 0.3].map(|o| projected_box(&posed_fox(&fox, "Walk", TIME + o, spots[k].0, spots[k].1)));
        (boxes[0].0.min(boxes[1].0) - 3.0, boxes[0].1.max(boxes[1].1) + 3.0)
    };
    let areas = [area(0), area(1)];
    assert!(areas[0].1.x < areas[1].0.x, "the characters overlap on screen: {areas:?}");
    let crop = |rgba: &[u8], k: usize| -> Vec<u8> {
        rgba.chunks_exact(4).enumerate().filter(|(i, _)| in_box(areas[k], *i)).flat_map(|(_, p)| p.to_vec()).collect()
    };
    let a0_b3 = render(&world, &[add(0, 0.0), add(1, 0.3)], &dir.join("a0-b3.png"), &[]);
    let a0_b0 = render(&world, &[add(0, 0.0), add(1, 0.0)], &dir.join("a0-b0.png"), &[]);
    let a3_b3 = render(&world, &[add(0, 0.3), add(1, 0.3)], &dir.join("a3-b3.png"), &[]);
    for (k, img) in [(0, &a0_b3), (1, &a0_b3)] {
        assert!(character_mask(&crop(img, k)).iter().filter(|m| **m).count() > 200, "character {k} is missing");
    }
    // Same offset: the same pixels, whatever the other character does.
    assert!(crop(&a0_b3, 0) == crop(&a0_b0, 0), "character 0 (offset 0 both times) changed");
    assert!(crop(&a0_b3, 1) == crop(&a3_b3, 1), "character 1 (offset 0.3 both times) changed");
    // Another offset: another pose.
    assert!(crop(&a0_b3, 1) != crop(&a0_b0, 1), "character 1 looks the same at offsets 0.3 and 0");
    assert!(crop(&a0_b3, 0) != crop(&a3_b3, 0), "character 0 looks the same at offsets 0 and 0.3");
}

#[test]
fn malformed_add_is_refused_with_the_problem_named() {
    let dir = scratch("characters-bad-add");
    let world = world(&dir);
    let out = dir.join("out.png");
    for (spec, cause) in [
        ("fox.glb", "expected PATH@X,Y,Z"),
        ("fox.glb@1,2", "expected 3, 4 or 5 comma-separated numbers, got 2"),
        ("fox.glb@1,2,3,4,5,6", "got 6"),
        ("fox.glb@1,2,3,90,0", "the scale must be positive"),
        ("fox.glb@1,x,3", "\"x\" is not a number"),
        ("fox.glb@1,2,3:Walk:abc", "time offset \"abc\" is not a number"),
    ] {
        let res =
            kiln().args(["render", world.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", "8x8", "--add", spec]).output().unwrap();
        let err = String::from_utf8_lossy(&res.stderr);
        let first = err.lines().next().unwrap_or("");
        assert_eq!(res.status.code(), Some(1), "--add {spec}: {err}");
        assert!(first.starts_with("kiln: error: --add") && first.contains(spec) && first.contains(cause), "--add {spec}: {err}");
        assert!(!err.contains("panicked") && !out.exists(), "--add {spec}: {err}");
    }
}
