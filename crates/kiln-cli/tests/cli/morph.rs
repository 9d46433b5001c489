//! Morph targets through the CLI: a static mesh at weights that are not 0 is baked, and
//! written, in its morphed shape (its targets and weights dropped), so the baked file draws
//! the shape its light was baked on; `kiln info` counts weight channels; `kiln web`'s page
//! morphs (surfaces and shadow volumes) as kiln render does.

use crate::common::*;
use glam::{Mat4, Vec3};
use kiln_scene::procedural::{box_primitive, plane_primitive, SceneBuilder};
use kiln_scene::MorphTarget;

#[test]
fn a_static_morphed_mesh_is_baked_and_written_in_its_morphed_shape() {
    let dir = scratch("morph-bake");
    let mut b = SceneBuilder::default();
    let grey = b.material("grey", glam::Vec4::new(0.7, 0.7, 0.7, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(6.0, 1, Some(grey))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let mut boxed = box_primitive(Vec3::splat(0.5), Some(grey));
    let up: Vec<Vec3> = boxed.positions.iter().map(|p| if p.y > 0.0 { Vec3::Y * 1.5 } else { Vec3::ZERO }).collect();
    boxed.targets = vec![MorphTarget { bounds: kiln_scene::Aabb::from_points(&up), positions: up, normals: None, tangents: None }];
    let mesh = b.mesh("tower", vec![boxed]);
    let node = b.node("tower", Mat4::from_translation(Vec3::Y * 0.5), Some(mesh));
    b.sun("sun", Vec3::new(-0.3, -1.0, -0.2), Vec3::ONE, 3.0);
    let mut scene = b.build();
    scene.materials[grey].metallic = 0.0;
    scene.nodes[node].weights = Some(vec![0.8]);
    scene.meshes[mesh].weights = vec![0.0];
    let input = dir.join("tower.glb");
    std::fs::write(&input, kiln_scene::to_glb(&scene)).unwrap();
    let loaded = kiln_scene::load(&input, &Default::default()).unwrap();
    assert_eq!(loaded.nodes[node].weights, Some(vec![0.8]), "the node's weights survive export and import");

    let output = dir.join("baked.glb");
    run_ok(
        &["bake", input.to_str().unwrap(), "-o", output.to_str().unwrap(), "--texels-per-unit", "4", "--samples", "8", "--bounces", "1"],
        &[],
    );
    let baked = kiln_scene::load(&output, &Default::default()).unwrap();
    let p = &baked.meshes[mesh].primitives[0];
    assert!(p.targets.is_empty() && baked.meshes[mesh].weights.is_empty() && baked.nodes[node].weights.is_none());
    // The top was at 0.5 and moved up by 0.8 x 1.5.
    let top = p.positions.iter().map(|v| v.y).fold(f32::MIN, f32::max);
    assert!((top - (0.5 + 0.8 * 1.5)).abs() < 1e-5, "the baked tower's top is at {top}");
    // And it draws as the morphed input does.
    let render = |file: &std::path::Path, png: &str| -> Vec<u8> {
        let out = dir.join(png);
        run_ok(&["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", "96x96", "--view", "albedo"], &[]);
        image::open(&out).unwrap().to_rgba8().into_raw()
    };
    let (a, b) = (render(&input, "in.png"), render(&output, "baked.png"));
    let differ = a.chunks_exact(4).zip(b.chunks_exact(4)).filter(|(x, y)| (x[3] > 0) != (y[3] > 0)).count();
    assert!(differ <= 4, "{differ} pixels of coverage differ between the morphed input and its bake");
}

/// Khronos's AnimatedMorphCube added to the web tests' baked world as a dynamic object,
/// placed as `--add` places it (0.4 of its size), its weight clip played to `time` (looping),
/// morphed into a plain mesh for the ray-cast edge oracle.
const CUBE_AT: &str = "@-0.9,0.45,0.9,20,0.4";
fn cube_world(file: &std::path::Path, time: f32) -> kiln_scene::Scene {
    let mut scene = kiln_scene::load(file, &Default::default()).unwrap();
    kiln_anim::apply_animation(&mut scene, 0, time, kiln_anim::TimeMode::Loop);
    let cube = kiln_scene::load(crate::web::asset("AnimatedMorphCube/AnimatedMorphCube.gltf"), &Default::default()).unwrap();
    let placement =
        Mat4::from_translation(Vec3::new(-0.9, 0.45, 0.9)) * Mat4::from_rotation_y(20f32.to_radians()) * Mat4::from_scale(Vec3::splat(0.4));
    let offsets = scene.append(cube, placement, "cube");
    kiln_anim::apply_animation(&mut scene, offsets.animations, time, kiln_anim::TimeMode::Loop);
    kiln_anim::skinned_snapshot(&scene)
}

/// The page sums a morphed draw's targets on the CPU (the GLES2 minimums' path) and poses its
/// shadow caster from the same sum; kiln render (on llvmpipe, targets on the GPU) draws the
/// same frame: the first frame at `--time`, and after the page has played the weight clip on.
#[test]
fn the_page_morphs_surfaces_and_their_shadows_as_kiln_render_does() {
    use crate::web::{assert_feature, assert_matches, oracle_camera, ready_page, CAMERA};
    let Some(browser) = crate::web::chromium() else { return };
    let dir = scratch("web-morph");
    let file = crate::web::baked_scene(&dir, true, false);
    let f = file.to_str().unwrap();
    let size = format!("{}x{}", crate::web::W, crate::web::H);
    let cube = format!("{}{CUBE_AT}", crate::web::asset("AnimatedMorphCube/AnimatedMorphCube.gltf").display());
    let add = ["--add", cube.as_str(), "--loop"];
    let render = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let o = run_ok(&[&["render", f, "-o", out.to_str().unwrap(), "--size", &size][..], &CAMERA[..], &add[..], extra].concat(), &[]);
        (kiln_testkit::load_png_rgba(&out).2, o)
    };
    let (want, rendered) = render("render.png", &["--time", "1.2"]);
    let ev = crate::web::picked_ev(&rendered.stderr);
    let site = dir.join("site");
    run_ok(&[&["web", f, "-o", site.to_str().unwrap(), "--size", &size, "--time", "1.2"][..], &CAMERA[..], &add[..]].concat(), &[]);
    let index = site.join("index.html");
    let page = ready_page(browser, &index, "?hud=0&paused=1&frames=1", &dir.join("page.png"));
    let edges = assert_matches("morphed cube", &page, &want, &cube_world(&file, 1.2), &oracle_camera());
    // Not vacuous: the cube's shape and shadows at 1.2 s differ from its base shape's (the
    // clip starts at weights 0).
    let (base, _) = render("render-base.png", &["--time", "0", "--exposure", &ev]);
    assert_feature("the morphed shape and its shadows", &page, &want, &base, &edges, 150);
    // Played on by 1.5 s on the page's clock: the weights its own sampler gives.
    let later = ready_page(browser, &index, "?hud=0&paused=1&seek=1.5&frames=1", &dir.join("page-later.png"));
    let (want_later, _) = render("render-later.png", &["--time", "2.7", "--exposure", &ev]);
    let edges = assert_matches("morphed cube, 1.5 s on", &later, &want_later, &cube_world(&file, 2.7), &oracle_camera());
    assert_feature("the weights the page played to", &later, &want_later, &want, &edges, 100);
}
