//! The page's probe lookup against kiln-render's front end: a walker crossing the demo's
//! courtyard through a field of probes (some tetrahedra cut), frame after frame (the walks
//! start from the last frame's cells on both sides). Each dynamic node's SH must be the one
//! `FrameCtx::probe_light` hands the renderer's shader, to the bit, and the field must
//! arrive through the module's flat arrays (kiln web's data.js) unchanged.

use glam::{Mat4, Vec3, Vec4};
use kiln_probes::{mesh, place, ProbeField, Sh9};
use kiln_render::{BakedFacts, DynamicLighting, FrameCtx, FrameSettings};
use kiln_scene::{procedural, Camera, Projection, Scene};
use kiln_web_wasm::{Page, OBJECT_FLOATS};
use std::sync::Arc;

fn walker_at(seconds: f32) -> Scene {
    let mut scene = procedural::courtyard();
    let walker = procedural::humanoid(Vec4::new(0.85, 0.55, 0.35, 1.0));
    // Across the courtyard, about 1.2 m a second.
    let placement = Mat4::from_translation(Vec3::new(-2.5 + 1.2 * seconds, 0.0, 0.8)) * Mat4::from_rotation_y(1.2);
    let at = scene.append(walker, placement, "walker");
    kiln_anim::apply_animation(&mut scene, at.animations, seconds, kiln_anim::TimeMode::Loop);
    scene
}

/// A grid over the courtyard with light that varies in every direction, the tetrahedra that
/// cross the plane x = 0.3 cut there.
fn field(scene: &Scene) -> ProbeField {
    let b = kiln_anim::skinned_bounds(scene);
    let positions = place::grid(b.min, b.max, 0.9);
    let sh = positions
        .iter()
        .map(|p| Sh9(std::array::from_fn(|k| Vec3::new(0.3 + 0.1 * p.x, 0.2 + 0.05 * k as f32, 0.4 - 0.03 * p.z))))
        .collect();
    let crossing = |a: Vec3, b: Vec3| ((a.x - 0.3) * (b.x - 0.3) < 0.0).then(|| (a.lerp(b, (0.3 - a.x) / (b.x - a.x)), Vec3::X));
    let (tets, neighbors, cuts) = mesh(&positions, crossing);
    assert!(cuts.iter().any(Option::is_some), "some tetrahedra are cut");
    ProbeField::new(positions, sh, tets, neighbors, cuts).unwrap()
}

#[test]
fn the_page_lights_each_dynamic_node_with_the_renderers_probe_sh() {
    let field = Arc::new(field(&walker_at(0.0)));
    let facts = BakedFacts { probes: Some(field.clone()), ..Default::default() };
    // The field as kiln web flattens it into data.js.
    let positions: Vec<f32> = field.positions.iter().flat_map(|p| p.to_array()).collect();
    let sh: Vec<f32> = field.sh.iter().flat_map(|s| s.0.iter().flat_map(|c| c.to_array())).collect();
    let tets: Vec<u32> = field.tets.iter().flatten().copied().collect();
    let neighbors: Vec<i32> = field.neighbors.iter().flatten().copied().collect();
    let cuts: Vec<f32> = field.cuts.iter().flat_map(|c| c.unwrap_or(Vec4::ZERO).to_array()).collect();
    let mut page = Page::new();
    page.probes.load(&positions, &sh, &tets, &neighbors, &cuts).expect("the module takes kiln web's field");
    let mut compared = 0;
    for frame in 0..40 {
        let scene = walker_at(frame as f32 * 0.125);
        let camera =
            Camera::look_at(Vec3::new(0.0, 3.0, 7.0), Vec3::ZERO, Vec3::Y, Projection::Perspective { fov_y: 1.0, near: 0.05 }).unwrap();
        let settings = FrameSettings { dynamic_lighting: DynamicLighting::Probes, ..FrameSettings::new(64, 48, camera) };
        let ctx = FrameCtx::new(&scene, Some(&facts), &settings).unwrap();
        assert!(!ctx.probe_light.is_empty(), "frame {frame}: the renderer lights the walker from the probes");
        // The draws as the page places them: bounds and the dynamic flag, and their nodes.
        let draws = &ctx.draws.opaque;
        let bounds: Vec<f32> = draws
            .iter()
            .flat_map(|d| d.bounds.min.to_array().into_iter().chain(d.bounds.max.to_array()).chain([d.dynamic as u8 as f32]))
            .collect();
        let nodes: Vec<u32> = draws.iter().map(|d| d.node as u32).collect();
        let count = page.probes.light(&bounds, &nodes);
        assert_eq!(count, ctx.probe_light.len(), "frame {frame}: one answer per dynamic node");
        for o in page.probes.answer().chunks_exact(OBJECT_FLOATS) {
            let node = o[0] as usize;
            let l = &ctx.probe_light[&node];
            let sh = |s: &Sh9| s.0.iter().flat_map(|c| c.to_array()).collect::<Vec<f32>>();
            let want: Vec<f32> = [sh(&l.a), sh(&l.b), l.ends.iter().flat_map(|p| p.to_array()).collect()].concat();
            assert_eq!(
                o[1..].iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                want.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "frame {frame}, node {node}"
            );
            compared += 1;
        }
    }
    assert!(compared >= 40, "{compared} lookups compared");
    // A field that does not fit together is refused, not looked up.
    assert!(page.probes.load(&positions, &sh[..27], &tets, &neighbors, &cuts).is_err());
}
