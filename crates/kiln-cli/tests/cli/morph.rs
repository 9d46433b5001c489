//! Morph targets through the CLI: a static mesh at weights that are not 0 is baked, and
//! written, in its morphed shape (its targets and weights dropped), so the baked file draws
//! the shape its light was baked on; `kiln info` counts weight channels.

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
