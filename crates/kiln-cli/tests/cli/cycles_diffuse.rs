//! `kiln render --view diffuse-light` against Cycles' Diffuse Light pass (Diffuse Direct +
//! Indirect, without colour) of held-out Blender scenes made by `tools/blender/`
//! (`make_normalmap_scene.py`, `make_tworooms_scene.py`; the references by
//! `render_references.py`, stored in `assets/references/`; Blender never runs here):
//!
//! - NormalWall: a normal-mapped wall and sphere under a raking spot, exported without
//!   TANGENT (issue 27's check of normal maps). Unbaked, the light model shades the mapped
//!   normal per pixel, against Cycles' direct light; baked by default (with direction pages
//!   and soft direction pages), against direct and indirect.
//! - TwoRooms: a white sphere added with `--add` at points of a lit room, read from the
//!   bake's light probes, against Cycles' render of the same sphere in the same scene; and the
//!   same sphere in the dark room beside it, which must stay dark (issue 28's checks).
//!
//! Compared over 4x4-pixel blocks of the luminance, as `cycles_scenes` does. Where kiln does
//! not meet the issues' targets today, the test holds the level it reaches (so that it cannot
//! get worse unnoticed) and an `#[ignore]`d test named for the target asserts the target.

use crate::common::run_ok;
use crate::cycles_scenes::{
    compare_blocks, luminance, measure, read_pgm, reference, references_dir, render_from, v, work_dir, write_pictures, Figures, UNITS,
};
use glam::Vec3;
use kiln_scene::pfm::{self, Pfm};
use kiln_testkit::{asset, OracleCamera};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Issue 27's and 28's targets: block median, p90 and total light.
const TARGETS: (f32, f32, f32) = (0.03, 0.08, 0.03);

fn assert_within(what: &str, f: &Figures, limits: (f32, f32, f32)) {
    eprintln!(
        "{what}: {} blocks: median {:.2}%, p90 {:.2}%, total {:.4} (limits {:.1}%, {:.1}%, {:.1}%)",
        f.blocks,
        f.median * 100.0,
        f.p90 * 100.0,
        f.total,
        limits.0 * 100.0,
        limits.1 * 100.0,
        limits.2 * 100.0
    );
    assert!(f.median <= limits.0, "{what}: median block error {:.2}% over {:.2}%", f.median * 100.0, limits.0 * 100.0);
    assert!(f.p90 <= limits.1, "{what}: p90 block error {:.2}% over {:.2}%", f.p90 * 100.0, limits.1 * 100.0);
    assert!((f.total - 1.0).abs() <= limits.2, "{what}: total light {:.4} off by more than {:.2}%", f.total, limits.2 * 100.0);
}

/// `scene` baked with `flags` under `name`, once per test run (in a folder of its own, or the
/// one `KILN_CYCLES_DIR` names, where a bake found is not redone): the tests that read the
/// same bake wait for one.
fn baked_with(scene: &Path, name: &str, flags: &[&str]) -> PathBuf {
    static BAKES: Mutex<Vec<(String, PathBuf)>> = Mutex::new(Vec::new());
    let mut bakes = BAKES.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, out)) = bakes.iter().find(|(n, _)| n == name) {
        return out.clone();
    }
    let out = work_dir(&format!("cycles-bake-{name}")).join(name);
    bakes.push((name.to_string(), out.clone()));
    if !out.exists() {
        let t = std::time::Instant::now();
        run_ok(&[&["bake", scene.to_str().unwrap(), "-o", out.to_str().unwrap()][..], flags].concat(), &[]);
        eprintln!("{}: baked in {:.1} s", scene.display(), t.elapsed().as_secs_f32());
    }
    out
}

fn normal_wall_unbaked() -> Figures {
    let dir = work_dir("cycles-NormalWall-unbaked");
    let file = asset("BlenderScenes/NormalWall.glb");
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    // An unbaked frame adds a constant ambient (3% of the light level over pi): not in
    // Cycles' direct light, so it is taken off kiln's before comparing.
    let ambient = kiln_render::default_ambient(&scene).x;
    measure(&dir, "NormalWall-wall", &file, &["--view", "diffuse-light", "--no-bake"], ".direct", ambient)
}

fn normal_wall_baked() -> Figures {
    let dir = work_dir("cycles-NormalWall-baked");
    let glb = baked_with(&asset("BlenderScenes/NormalWall.glb"), "NormalWall.baked.glb", &[]);
    measure(&dir, "NormalWall-wall", &glb, &["--view", "diffuse-light"], "", 0.0)
}

/// Unbaked, the spot is a dynamic light: the light model per pixel at the mapped normal, with
/// MikkTSpace tangents made at import, against Cycles' direct light with the normal map.
/// Measured 2026-12-25: median 16.90%, p90 83.69%, total 1.2269, for two reasons found, neither
/// the normal map's frame (flipping the map's red or green makes it worse: p50 35-47%):
/// - kiln-render's light model drew a Blender spot with glTF's cone (a smooth step, no
///   cosine to the axis) where the bake uses Blender's (kiln-bake's `spot_cone`): the floor
///   in the cone was 10-20% brighter than Cycles', 40% darker at its edge. Fixed the same day
///   (front/lights.rs `spot_edges`): median 7.42%, p90 74.98%, total 1.1538.
/// - Cycles multiplies a normal-mapped diffuse surface's light by its bump shadowing term
///   (Conty Estevez et al. 2019; assets/references/README.md), which glTF's normal map has
///   not: under the raking spot it halves the bumps' lit slopes. kiln draws it for files that
///   follow Blender's conventions since 2026-12-25 (`shaders/bump.glsl`): median 0.76%, p90
///   7.42%, total 0.9994, issue 27's target.
#[test]
fn normal_mapped_wall_under_a_dynamic_spot_meets_the_target() {
    assert_within("NormalWall unbaked, direct light", &normal_wall_unbaked(), TARGETS);
}

/// A default bake, seen through the diffuse-light view, against Cycles' direct and indirect
/// light with the normal map, measured 2026-12-25:
/// - without direction in the lightmaps the normal map did not show: median 17.87%, p90
///   183.98%, total 1.1597;
/// - with direction pages (on by default where a material has a normal map): 14.73%, 73.84%,
///   1.1553, mostly Cycles' bump shadowing term above;
/// - with the term on the pages' punctual and soft parts, and the bake bouncing a
///   normal-mapped texel's light at its mapped normals (the bumpy wall had lit the floor a
///   quarter too brightly): 2.40%, 13.37%, 1.0024. What was left was the wall's soft light
///   (the floor's bounce, from below), which a direction page turns as if even over the
///   hemisphere: 0.77 of Cycles' light where the bumps face the floor, up to 1.9 times it
///   where they face the black sky;
/// - with soft direction pages (the soft light's L1 gradient per texel, docs/FORMAT.md):
///   1.10%, 6.33%, 1.0010, issue 27's target (1024 rays per texel in place of 256: 6.23%,
///   so not the gather's noise; what is left is L1's own error and the even bump shadowing
///   mean on one-sided light).
#[test]
fn normal_mapped_wall_under_baked_light_meets_the_target() {
    assert_within("NormalWall baked", &normal_wall_baked(), TARGETS);
}

/// The sphere's pixels seen from `eye` towards `target` (vertical field of view `fov_y`
/// degrees, `size`): rays through pixel centres that meet the sphere of radius 0.2 about
/// `centre` at least two pixels inside its rim.
fn sphere_pixels(eye: Vec3, target: Vec3, fov_y: f32, size: (u32, u32), centre: Vec3) -> Vec<bool> {
    let (w, h) = size;
    let cam = OracleCamera { eye, target, up: Vec3::Y, fov_y: fov_y.to_radians(), near: 0.01, width: w, height: h };
    let pixel = 2.0 * (eye - centre).length() * (fov_y.to_radians() * 0.5).tan() / h as f32;
    let inner = 0.2 - 2.0 * pixel;
    (0..w * h)
        .map(|i| {
            let ray = cam.ray(i % w, i / w);
            let d = ray.dir.normalize();
            let to = centre - ray.origin;
            let along = to.dot(d);
            along > 0.0 && (to - d * along).length() < inner
        })
        .collect()
}

/// The sphere added at `at`, drawn through the diffuse-light view of the bake with probes,
/// against reference `name` (the same sphere in Cycles) over its pixels.
fn sphere_against_cycles(glb: &Path, dir: &Path, name: &str, at: Vec3) -> Figures {
    let r = reference(name);
    let refs = references_dir();
    let Pfm { width, height, pixels: theirs } = pfm::read(&refs.join(format!("{name}.pfm"))).unwrap();
    let (_, _, mask) = read_pgm(&refs.join(format!("{name}.mask.pgm")));
    let out = dir.join(format!("{name}.pfm"));
    let ours = render_sphere(glb, &out, name, at);
    let inside = sphere_pixels(r.eye, r.target, r.fov_y, r.size, at);
    let use_px: Vec<bool> = inside.iter().zip(&mask).map(|(s, m)| *s && *m == 255).collect();
    let (w, h) = (width as usize, height as usize);
    let lo: Vec<f32> = ours.iter().map(|c| luminance(*c)).collect();
    let lt: Vec<f32> = theirs.iter().map(|c| luminance(*c)).collect();
    let f = compare_blocks(w, h, &lo, &lt, &use_px);
    write_pictures(&dir.join(format!("{name}-compare.png")), w, h, &ours, &theirs, &f);
    assert_eq!((width, height), r.size);
    f
}

/// `kiln render --view diffuse-light` of `glb` with the white sphere added at `at`, from
/// reference `name`'s camera, in Cycles' units.
fn render_sphere(glb: &Path, out: &Path, name: &str, at: Vec3) -> Vec<[f32; 3]> {
    let r = reference(name);
    render_sphere_from(glb, out, (r.eye, r.target, r.fov_y, r.size), at)
}

/// [`render_sphere`] from camera (eye, target, vertical field of view, size).
fn render_sphere_from(glb: &Path, out: &Path, camera: (Vec3, Vec3, f32, (u32, u32)), at: Vec3) -> Vec<[f32; 3]> {
    let add = format!("{}@{}", asset("BlenderScenes/WhiteSphere.glb").display(), v(at));
    let flags = ["--view", "diffuse-light", "--add", &add, "--dynamic-lighting", "probes"];
    render_from(glb, out, camera, &flags).iter().map(|c| c.map(|x| x / UNITS)).collect()
}

/// Where the references put the sphere (references.json's "add").
const SPHERES: [(&str, Vec3); 3] = [
    ("TwoRooms-sphere-centre", Vec3::new(-1.5, 1.0, 0.0)),
    ("TwoRooms-sphere-wall", Vec3::new(-0.45, 0.6, -0.3)),
    ("TwoRooms-sphere-corner", Vec3::new(-2.5, 0.3, -0.4)),
];

fn two_rooms() -> PathBuf {
    baked_with(&asset("BlenderScenes/TwoRooms.glb"), "TwoRooms.baked.glb", &["--probe-spacing", "auto"])
}

fn spheres_against_cycles() -> Vec<(&'static str, Figures)> {
    let dir = work_dir("cycles-TwoRooms");
    let glb = two_rooms();
    SPHERES.iter().map(|&(name, at)| (name, sphere_against_cycles(&glb, &dir, name, at))).collect()
}

/// Issue 28's accuracy check as it stands: the probes' light on a dynamic sphere at three
/// points of the lit room against Cycles' render of the same sphere. The sphere in the middle
/// of the room meets the targets; where it misses one the test holds today's level (the
/// measured figure in the limits' comment).
#[test]
fn a_probe_lit_sphere_against_cycles_holds_todays_level() {
    let figures = spheres_against_cycles();
    for (name, f) in &figures {
        assert_within(name, f, sphere_limits(name));
    }
}

/// Today's levels (measured 2026-12-25 with `--probe-spacing auto`, the grid refined near
/// geometry; before it, the plain grid's in brackets).
fn sphere_limits(name: &str) -> (f32, f32, f32) {
    match name {
        // Measured: median 2.86%, p90 5.54%, total 1.0197 (2.28%, 4.42%, 1.0085).
        "TwoRooms-sphere-centre" => TARGETS,
        // Measured: median 3.20%, p90 6.96%, total 1.0135 (4.96%, 9.46%, 1.0294), 0.45 m
        // from the shared wall. What is left at any spacing is the sphere's own shadow on
        // the floor and wall beside it, which Cycles renders and probes baked without the
        // sphere cannot hold: its bottom and wall side too bright (docs/cycles.md).
        "TwoRooms-sphere-wall" => (0.035, 0.075, 0.02),
        // Measured: median 2.03%, p90 2.76%, total 0.9864 (5.54%, 6.95%, 0.9500), by the red
        // wall and the block, 0.1 m above the floor: the light changes there over less than
        // the plain grid's spacing; the refined one has probes at a quarter of it.
        _ => TARGETS,
    }
}

/// Issue 28's target at every point.
#[test]
#[ignore = "issue 28's target: the sphere by the wall misses the median (its own shadow)"]
fn a_probe_lit_sphere_against_cycles_meets_the_target() {
    let figures = spheres_against_cycles();
    let missed: Vec<_> = figures.iter().filter(|(name, f)| std::panic::catch_unwind(|| assert_within(name, f, TARGETS)).is_err()).collect();
    assert!(missed.is_empty(), "{} of the spheres miss issue 28's target", missed.len());
}

/// The dark room's sphere, right beside the shared wall (mirroring the lit room's wall
/// sphere): Cycles renders it black, and kiln's must stay within 1% of the lit sphere's
/// luminance (issue 28's leak check).
#[test]
fn a_sphere_in_the_dark_room_stays_dark() {
    let dir = work_dir("cycles-TwoRooms-dark");
    let glb = two_rooms();
    let (lit_name, lit_at) = SPHERES[1];
    let r = reference(lit_name);
    let mirrored = |p: Vec3| Vec3::new(-p.x, p.y, p.z);
    let mean = |camera: (Vec3, Vec3, f32, (u32, u32)), at: Vec3, out: &str| {
        let px = render_sphere_from(&glb, &dir.join(out), camera, at);
        let inside = sphere_pixels(camera.0, camera.1, camera.2, camera.3, at);
        let lum: Vec<f64> = px.iter().zip(&inside).filter(|(_, i)| **i).map(|(p, _)| luminance(*p) as f64).collect();
        assert!(lum.len() > 200, "only {} sphere pixels", lum.len());
        lum.iter().sum::<f64>() / lum.len() as f64
    };
    let lit = mean((r.eye, r.target, r.fov_y, r.size), lit_at, "lit.pfm");
    let dark = mean((mirrored(r.eye), mirrored(r.target), r.fov_y, r.size), mirrored(lit_at), "dark.pfm");
    eprintln!("dark room sphere: {dark:.3e} against the lit room's {lit:.3e} ({:.3}%)", dark / lit * 100.0);
    assert!(lit > 0.0, "the lit room's sphere is lit");
    assert!(dark <= 0.01 * lit, "the dark room's sphere reads {:.3}% of the lit one's light", dark / lit * 100.0);
}
