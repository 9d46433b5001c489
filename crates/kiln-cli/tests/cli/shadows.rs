//! Stencil shadow volumes against an independent CPU ray cast from the same camera: for each
//! pixel's first hit, is the segment to the light blocked? The shadow-mask view must agree on
//! at least 99% of pixels, edge pixels aside, under each GL configuration.

use crate::common::{run_ok, scratch, GltfBuilder, ShadowOracle, GL_CONFIGS};
use glam::Vec3;
use kiln_testkit::{asset, cast_camera, load_png_rgba, OracleCamera, RayScene};
use serde_json::json;
use std::path::{Path, PathBuf};

const W: u32 = 160;
const H: u32 = 120;

fn v(p: Vec3) -> String {
    format!("{},{},{}", p.x, p.y, p.z)
}

/// Appends a box (24 vertices, closed once welded) centred at `c` with half extents `h`,
/// leaving out the faces in `skip` (0..6: +X, -X, +Y, -Y, +Z, -Z) to punch holes.
pub(crate) fn add_box(g: &mut GltfBuilder, c: Vec3, h: Vec3, skip: &[usize], material: usize) {
    let mut pos = Vec::new();
    let mut nrm = Vec::new();
    let mut idx: Vec<u16> = Vec::new();
    let mut face = 0;
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let n = Vec3::from_array(std::array::from_fn(|i| if i == axis { sign } else { 0.0 }));
            let u = Vec3::from_array(std::array::from_fn(|i| if i == (axis + 1) % 3 { 1.0 } else { 0.0 }));
            let w = n.cross(u);
            if !skip.contains(&face) {
                let base = (pos.len() / 3) as u16;
                for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    let p = c + (n + u * a + w * b) * h;
                    pos.extend(p.to_array());
                    nrm.extend(n.to_array());
                }
                idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
            }
            face += 1;
        }
    }
    let p = g.floats(&pos, 3);
    let n = g.floats(&nrm, 3);
    let i = g.indices_u16(&idx);
    let mesh = g.push("meshes", json!({"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": material}]}));
    g.push("nodes", json!({"mesh": mesh}));
}

fn floor(g: &mut GltfBuilder, size: f32, material: usize) {
    let s = size * 0.5;
    let p = g.floats(&[-s, 0.0, -s, -s, 0.0, s, s, 0.0, s, s, 0.0, -s], 3);
    let n = g.floats(&[0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0], 3);
    let i = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let mesh = g.push("meshes", json!({"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": material}]}));
    g.push("nodes", json!({"mesh": mesh}));
}

fn grey(g: &mut GltfBuilder, double_sided: bool) -> usize {
    g.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.7, 0.7, 1.0], "metallicFactor": 0.0}, "doubleSided": double_sided}),
    )
}

struct Case<'a> {
    name: &'a str,
    file: PathBuf,
    lights: Vec<Vec3>,
    eye: Vec3,
    target: Vec3,
    near: f32,
    /// Extra arguments (animation time for skinned casters).
    extra: Vec<String>,
    /// The oracle's scene (posed for skinned casters); `None` loads `file`.
    oracle_scene: Option<kiln_scene::Scene>,
}

/// Renders the shadow mask of every light and compares it with the ray cast. Returns the
/// renderer's stats line of the last render (for tests that check z-fail was chosen).
fn check(case: &Case) -> String {
    let dir = scratch(case.name);
    let scene = case.oracle_scene.clone().unwrap_or_else(|| kiln_scene::load(&case.file, &Default::default()).unwrap());
    let rays = RayScene::new(&scene);
    let cam =
        OracleCamera { eye: case.eye, target: case.target, up: Vec3::Y, fov_y: 50f32.to_radians(), near: case.near, width: W, height: H };
    let image = cast_camera(&rays, &cam);
    let scale = scene.bounds().radius();
    let mut last_stats = String::new();
    for (li, light) in case.lights.iter().enumerate() {
        let oracle = ShadowOracle::new(&rays, &image, &cam, *light, scale);
        let lit = &oracle.lit;
        let lit_count = lit.iter().filter(|l| **l == Some(true)).count();
        let dark_count = lit.iter().filter(|l| **l == Some(false)).count();
        assert!(
            lit_count > 200 && dark_count > 100,
            "{}: light {li} shows too little shadow to test ({lit_count} lit, {dark_count} dark)",
            case.name
        );
        // Intensity for about unit irradiance across the scene, whatever its size.
        let intensity = 4.0 * scale * scale;
        let light_args: Vec<String> =
            case.lights.iter().flat_map(|l| ["--light-add".to_string(), format!("point:{}:1,1,1:{intensity}", v(*l))]).collect();
        for (config, env) in GL_CONFIGS {
            let out = dir.join(format!("{config}-light{li}.png"));
            let size = format!("{W}x{H}");
            let (eye, target, near, light_n) = (v(case.eye), v(case.target), case.near.to_string(), li.to_string());
            let mut args: Vec<&str> = vec![
                "render",
                case.file.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--size",
                &size,
                "--eye",
                &eye,
                "--target",
                &target,
                "--near",
                &near,
                "--view",
                "shadow-mask",
                "--light",
                &light_n,
                "--stats",
            ];
            args.extend(light_args.iter().map(String::as_str));
            args.extend(case.extra.iter().map(String::as_str));
            let result = run_ok(&args, env);
            last_stats = String::from_utf8_lossy(&result.stderr).lines().filter(|l| l.contains("stats:")).collect();
            let (_, _, rgba) = load_png_rgba(&out);
            let (compared, agreeing, _) = oracle.agreement(&rgba);
            let frac = agreeing as f64 / compared.max(1) as f64;
            eprintln!("{} [{config}] light {li}: mask agrees on {:.2}% of {compared} pixels", case.name, frac * 100.0);
            if frac < 0.99 {
                let truth: Vec<bool> = lit.iter().map(|l| *l == Some(true)).collect();
                let gpu: Vec<bool> = rgba.chunks_exact(4).map(|p| p[0] > 127).collect();
                kiln_testkit::write_diff_png(out.with_extension("diff.png"), W, H, &gpu, &truth).unwrap();
            }
            assert!(compared > (W * H / 4) as usize, "{} [{config}] light {li}: only {compared} pixels compared", case.name);
            assert!(
                frac >= 0.99,
                "{} [{config}] light {li}: shadow mask agrees on {agreeing}/{compared} (see {})",
                case.name,
                out.display()
            );
            // The same light in the lit path, where volumes end at the light's reach and each
            // caster's volume is scissored (or skipped) by where its shadow can fall: shadowed
            // pixels are black, lit ones lit.
            let light_view = dir.join(format!("{config}-light{li}-view.png"));
            let mask_flags = args.iter().position(|a| *a == "shadow-mask").unwrap();
            args[mask_flags] = "light";
            args[3] = light_view.to_str().unwrap();
            args.extend(["--exposure", "0", "--tonemap", "none"]);
            run_ok(&args, env);
            let (_, _, rgba) = load_png_rgba(&light_view);
            let (mut shadowed, mut shadowed_lit, mut lit_n, mut lit_dark) = (0, 0, 0, 0);
            for ((l, p), edge) in lit.iter().zip(rgba.chunks_exact(4)).zip(oracle.excluded.iter()) {
                let bright = p[0].max(p[1]).max(p[2]);
                match (l, *edge) {
                    (Some(false), false) => {
                        shadowed += 1;
                        shadowed_lit += (bright > 2) as usize;
                    }
                    (Some(true), false) => {
                        lit_n += 1;
                        lit_dark += (bright <= 2) as usize;
                    }
                    _ => {}
                }
            }
            assert!(
                shadowed_lit * 100 <= shadowed && lit_dark * 50 <= lit_n,
                "{} [{config}] light {li}: in the light view {shadowed_lit}/{shadowed} shadowed pixels are lit and {lit_dark}/{lit_n} lit ones dark (see {})",
                case.name,
                light_view.display()
            );
        }
    }
    last_stats
}

fn write(dir: &Path, name: &str, build: impl FnOnce(&mut GltfBuilder)) -> PathBuf {
    let mut g = GltfBuilder::default();
    build(&mut g);
    g.write(dir, name)
}

#[test]
fn a_box_on_a_floor_under_a_point_light() {
    let dir = scratch("box-floor-src");
    let file = write(&dir, "box", |g| {
        let m = grey(g, false);
        floor(g, 8.0, m);
        add_box(g, Vec3::new(0.0, 0.5, 0.0), Vec3::splat(0.5), &[], m);
    });
    check(&Case {
        name: "box-floor",
        file,
        lights: vec![Vec3::new(-1.0, 3.0, 0.5)],
        eye: Vec3::new(3.0, 3.5, 4.0),
        target: Vec3::new(0.5, 0.0, 0.0),
        near: 0.05,
        extra: vec![],
        oracle_scene: None,
    });
}

#[test]
fn the_eye_inside_the_shadow_volume_forces_z_fail() {
    let dir = scratch("inside-src");
    let file = write(&dir, "inside", |g| {
        let m = grey(g, false);
        floor(g, 10.0, m);
        add_box(g, Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.6, 1.0, 0.6), &[], m);
    });
    // The light is behind the box; the eye sits in the box's shadow, looking at the floor
    // where the shadow falls and past it.
    let stats = check(&Case {
        name: "inside",
        file,
        lights: vec![Vec3::new(-3.0, 2.5, 0.0)],
        eye: Vec3::new(1.5, 0.6, 0.2),
        target: Vec3::new(2.2, 0.0, 2.5),
        near: 0.05,
        extra: vec![],
        oracle_scene: None,
    });
    let zfail: usize = stats.split("z-fail casters ").nth(1).and_then(|s| s.split(',').next()).and_then(|s| s.parse().ok()).unwrap();
    assert!(zfail >= 1, "the eye is inside the volume but z-fail was not chosen: {stats}");
}

#[test]
fn a_caster_with_holes() {
    let dir = scratch("holes-src");
    let file = write(&dir, "holes", |g| {
        let m = grey(g, true);
        floor(g, 10.0, m);
        // A box without its top and its +X side: light falls in through both holes.
        add_box(g, Vec3::new(0.0, 0.6, 0.0), Vec3::new(0.8, 0.6, 0.8), &[0, 2], m);
    });
    check(&Case {
        name: "holes",
        file,
        lights: vec![Vec3::new(1.2, 3.0, 0.4)],
        eye: Vec3::new(2.8, 3.2, 3.2),
        target: Vec3::new(0.0, 0.3, 0.0),
        near: 0.05,
        extra: vec![],
        oracle_scene: None,
    });
}

#[test]
fn three_lights_and_a_light_between_two_casters() {
    let dir = scratch("three-src");
    let file = write(&dir, "three", |g| {
        let m = grey(g, false);
        floor(g, 10.0, m);
        add_box(g, Vec3::new(-1.2, 0.5, 0.0), Vec3::new(0.4, 0.5, 0.4), &[], m);
        add_box(g, Vec3::new(1.2, 0.7, 0.0), Vec3::new(0.4, 0.7, 0.4), &[], m);
    });
    check(&Case {
        name: "three",
        file,
        // The first light stands between the two boxes, shadowing each away from the other.
        lights: vec![Vec3::new(0.0, 1.2, 0.1), Vec3::new(-2.5, 3.0, 2.0), Vec3::new(2.0, 2.5, -2.0)],
        eye: Vec3::new(0.5, 4.5, 5.0),
        target: Vec3::new(0.0, 0.0, 0.0),
        near: 0.05,
        extra: vec![],
        oracle_scene: None,
    });
}

#[test]
fn a_volume_that_crosses_the_near_plane() {
    let dir = scratch("near-src");
    let file = write(&dir, "near", |g| {
        let m = grey(g, false);
        floor(g, 10.0, m);
        add_box(g, Vec3::new(0.0, 0.8, 0.0), Vec3::splat(0.3), &[], m);
    });
    // The light above and slightly in front: the box's volume reaches down past the camera,
    // which sits low and close, its near plane cutting through the volume's side.
    check(&Case {
        name: "near",
        file,
        lights: vec![Vec3::new(0.0, 3.0, -0.5)],
        eye: Vec3::new(0.0, 0.35, 1.3),
        target: Vec3::new(0.0, 0.1, -1.0),
        near: 0.2,
        extra: vec![],
        oracle_scene: None,
    });
}

#[test]
fn a_skinned_caster_at_an_animation_time() {
    let fox = asset("Fox/Fox.glb");
    let dir = scratch("fox-src");
    let world = write(&dir, "ground", |g| {
        let m = grey(g, false);
        floor(g, 400.0, m);
    });
    // The oracle: the ground plus the Fox posed by CPU skinning, placed as --add places it.
    let mut scene = kiln_scene::load(&world, &Default::default()).unwrap();
    let mut fox_scene = kiln_scene::load(&fox, &Default::default()).unwrap();
    let walk = kiln_anim::find_animation(&fox_scene, "Walk").unwrap();
    kiln_anim::apply_animation(&mut fox_scene, walk, 0.4, kiln_anim::TimeMode::Clamp);
    scene.append(kiln_anim::skinned_snapshot(&fox_scene), glam::Mat4::IDENTITY, "fox");
    check(&Case {
        name: "fox",
        file: world,
        lights: vec![Vec3::new(-40.0, 160.0, 60.0)],
        eye: Vec3::new(120.0, 110.0, 160.0),
        target: Vec3::new(0.0, 20.0, 0.0),
        near: 1.0,
        extra: vec!["--add".into(), format!("{}@0,0,0:Walk", fox.display()), "--time".into(), "0.4".into()],
        oracle_scene: Some(scene),
    });
}

#[test]
fn walking_characters_cast_from_their_shadow_proxies() {
    // Two procedural walkers (closed limbs, 2,700 triangles each) mid-stride: kiln casts their
    // volumes from simplified proxies; the oracle ray-casts the full posed meshes.
    let dir = scratch("walkers-src");
    let walker = dir.join("walker.glb");
    let humanoid = kiln_scene::procedural::humanoid(glam::Vec4::new(0.8, 0.5, 0.35, 1.0));
    std::fs::write(&walker, kiln_scene::to_glb(&humanoid)).unwrap();
    let world = write(&dir, "ground", |g| {
        let m = grey(g, false);
        floor(g, 8.0, m);
    });
    let mut scene = kiln_scene::load(&world, &Default::default()).unwrap();
    let placements = [(Vec3::new(-0.6, 0.0, 0.2), 30.0f32, 0.3f32), (Vec3::new(0.7, 0.0, -0.4), -70.0, 0.7)];
    let mut extra = vec!["--time".to_string(), "0".to_string()];
    for (at, yaw, t) in placements {
        let mut posed = humanoid.clone();
        kiln_anim::apply_animation(&mut posed, 0, t, kiln_anim::TimeMode::Loop);
        let place = glam::Mat4::from_translation(at) * glam::Mat4::from_rotation_y(yaw.to_radians());
        scene.append(kiln_anim::skinned_snapshot(&posed), place, "walker");
        extra.extend(["--add".to_string(), format!("{}@{},{},{},{yaw}:0:{t}", walker.display(), at.x, at.y, at.z)]);
    }
    let case = Case {
        name: "walkers",
        file: world.clone(),
        lights: vec![Vec3::new(-2.5, 2.2, 1.0), Vec3::new(2.2, 1.9, 1.6)],
        eye: Vec3::new(1.0, 2.2, 2.6),
        target: Vec3::new(0.0, 0.4, 0.0),
        near: 0.05,
        extra: extra.clone(),
        oracle_scene: Some(scene),
    };
    let stats = check(&case);
    // The proxies pay: fewer silhouette quads than the full meshes cast.
    let quads = |stats: &str| -> usize {
        let at = stats.find("silhouette quads ").expect("a stats line") + "silhouette quads ".len();
        stats[at..].split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap()
    };
    let out = dir.join("full.png");
    let mut args: Vec<String> =
        ["render", world.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", "64x48", "--stats", "--eye", "1.5,3.2,4.2"]
            .map(String::from)
            .to_vec();
    args.extend(["--light-add".to_string(), "point:-2.5,3,1.5:1,1,1:10".to_string()]);
    args.extend(extra);
    let with = |flag: Option<&str>| {
        let mut a = args.clone();
        a.extend(flag.map(String::from));
        let r = run_ok(&a.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
        quads(&String::from_utf8_lossy(&r.stderr))
    };
    let (proxy, full) = (with(None), with(Some("--full-shadow-meshes")));
    assert!(proxy * 10 < full * 7, "proxies cast {proxy} silhouette quads, the full meshes {full}: {stats}");
}

#[test]
fn a_sun_shadows_with_volumes_ended_inside_the_scene_as_at_infinity() {
    // A directional light (KHR_lights_punctual), whose volumes now end where each caster's
    // shadow leaves the surfaces drawn instead of at infinity. The oracle stands in a point
    // light 10 km away along the sun's direction (under a millimetre of parallax here).
    let dir = scratch("sun-src");
    let file = write(&dir, "sun", |g| {
        let m = grey(g, false);
        floor(g, 10.0, m);
        add_box(g, Vec3::new(0.0, 0.6, 0.0), Vec3::new(0.4, 0.6, 0.3), &[], m);
        add_box(g, Vec3::new(1.6, 0.3, -1.0), Vec3::splat(0.3), &[], m);
        g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        g.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "directional", "intensity": 3.0}]}});
        // -Z turned 55 degrees down about X, then 150 degrees about Y (the shadows fall towards the eye).
        let q = glam::Quat::from_rotation_y(150f32.to_radians()) * glam::Quat::from_rotation_x(-55f32.to_radians());
        g.push("nodes", json!({"rotation": q.to_array(), "extensions": {"KHR_lights_punctual": {"light": 0}}}));
    });
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let towards = -(glam::Quat::from_rotation_y(150f32.to_radians()) * glam::Quat::from_rotation_x(-55f32.to_radians()) * Vec3::NEG_Z);
    let rays = RayScene::new(&scene);
    let (eye, target) = (Vec3::new(2.5, 3.5, 4.5), Vec3::new(0.0, 0.0, -0.5));
    let cam = OracleCamera { eye, target, up: Vec3::Y, fov_y: 50f32.to_radians(), near: 0.05, width: W, height: H };
    let image = cast_camera(&rays, &cam);
    let oracle = ShadowOracle::new(&rays, &image, &cam, towards * 1e4, scene.bounds().radius());
    let dark = oracle.lit.iter().filter(|l| **l == Some(false)).count();
    assert!(dark > 300, "too little shadow to test ({dark} pixels)");
    for (config, env) in GL_CONFIGS {
        for flag in [None, Some("--global-volume-extent"), Some("--zfail")] {
            let out = dir.join(format!("{config}-{}.png", flag.unwrap_or("default").trim_start_matches('-')));
            let size = format!("{W}x{H}");
            let (e, t) = (v(eye), v(target));
            let mut args = vec!["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", &size];
            args.extend(["--eye", &e, "--target", &t, "--near", "0.05", "--view", "shadow-mask", "--light", "0"]);
            args.extend(flag);
            run_ok(&args, env);
            let (_, _, rgba) = load_png_rgba(&out);
            let (compared, agreeing, _) = oracle.agreement(&rgba);
            let frac = agreeing as f64 / compared.max(1) as f64;
            eprintln!("sun [{config}] {flag:?}: mask agrees on {:.2}% of {compared} pixels", frac * 100.0);
            assert!(
                compared > (W * H / 4) as usize && frac >= 0.99,
                "sun [{config}] {flag:?}: {agreeing}/{compared} (see {})",
                out.display()
            );
        }
    }
}
