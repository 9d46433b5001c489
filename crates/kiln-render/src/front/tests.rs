//! The demo's frame planned with no GL context: the procedural courtyard with its lightmap
//! facts as its bake records them, and the skinned walker, posed mid-stride where the demo's
//! window and page put it.

use super::plan::{Clip, Step};
use super::shadows::{CasterMeshes, Counting};
use super::{BakedFacts, DrawSet, FramePlan};
use crate::settings::{Casters, FrameSettings};
use glam::{Mat4, Vec3, Vec4};
use kiln_scene::{procedural, Camera, LightKind, Projection, Scene};
use std::collections::HashMap;

/// The courtyard with the walker at `(0.5, 0, 0.8)` turned 200 degrees, mid-stride.
fn demo_scene() -> Scene {
    let mut scene = procedural::courtyard();
    let walker = procedural::humanoid(Vec4::new(0.85, 0.55, 0.35, 1.0));
    let placement = Mat4::from_translation(Vec3::new(0.5, 0.0, 0.8)) * Mat4::from_rotation_y(200f32.to_radians());
    let at = scene.append(walker, placement, "walker");
    kiln_anim::apply_animation(&mut scene, at.animations, 0.4, kiln_anim::TimeMode::Loop);
    scene
}

/// What the demo's bake records: every static instance on a page, a layer and a world-space
/// map per mixed light, and the combined world-space map.
fn demo_facts(scene: &Scene) -> BakedFacts {
    let dynamic = scene.dynamic_nodes();
    let lights = scene.light_instances().len();
    BakedFacts {
        instances: scene
            .mesh_instances()
            .iter()
            .filter(|i| !dynamic[i.node])
            .map(|i| (i.node, (0, Vec4::new(0.5, 0.5, 0.0, 0.0))))
            .collect(),
        world_map: Some(Mat4::orthographic_rh_gl(-6.0, 6.0, -6.0, 6.0, -10.0, 10.0)),
        layered: (0..lights).collect(),
        light_world_maps: (0..lights).collect(),
        ..Default::default()
    }
}

fn demo_settings() -> FrameSettings {
    let camera = Camera::look_at(
        Vec3::new(5.0, 4.2, 5.4),
        Vec3::new(0.0, 0.6, 0.0),
        Vec3::Y,
        Projection::Perspective { fov_y: 55f32.to_radians(), near: 0.05 },
    )
    .unwrap();
    FrameSettings { shadows: true, ..FrameSettings::new(960, 540, camera) }
}

/// Where a world point lands in the frame, in pixels from the bottom left (GL's scissor
/// convention).
fn pixel(view_proj: &Mat4, p: Vec3, (w, h): (u32, u32)) -> (f32, f32) {
    let c = *view_proj * p.extend(1.0);
    let ndc = c.truncate() / c.w;
    ((ndc.x * 0.5 + 0.5) * w as f32, (ndc.y * 0.5 + 0.5) * h as f32)
}

#[test]
fn the_demo_frame_is_planned_without_gl() {
    let scene = demo_scene();
    let facts = demo_facts(&scene);
    let settings = demo_settings();
    let mut casters = CasterMeshes::new(false);
    let plan = FramePlan::new(&scene, Some(&facts), &settings, &mut casters).unwrap();
    let ctx = &plan.ctx;
    assert!(ctx.baked, "a baked file's final view is lit from its maps");
    let walker_draws: Vec<_> = ctx.draws.opaque.iter().filter(|d| d.dynamic).collect();
    assert!(!walker_draws.is_empty() && walker_draws.iter().all(|d| !d.joints.is_empty()), "the walker is skinned");

    // Every light is mixed with a layer: the base pass sums the layers, then each light's
    // volumes from the walker take its layer out of his shadow, and light him where he is
    // not in it. The sun's shadow of the walker reaches the screen, so it has its volumes.
    let steps: Vec<&Step> = plan.steps.iter().map(|p| &p.step).collect();
    assert!(matches!(steps[0], Step::Begin { .. }));
    assert!(matches!(steps[1], Step::Surfaces { draws: DrawSet::Opaque, .. }));
    assert!(matches!(steps.last(), Some(Step::Resolve)));
    let sun = scene.light_instances().iter().position(|li| scene.lights[li.light].kind == LightKind::Directional).unwrap();
    let sun_volumes = plan
        .steps
        .iter()
        .find(|p| matches!(p.step, Step::Volumes { light, casters: Casters::Dynamic, clear_stencil: true } if light == sun))
        .expect("the sun counts the walker's volumes");
    let take_out = plan
        .steps
        .iter()
        .find(|p| matches!(p.step, Step::Surfaces { draws: DrawSet::OpaqueStatic, clip: Clip::Volumes { light, .. }, .. } if light == sun))
        .expect("the sun's layer is taken out of the walker's shadow");

    // The sun's volumes: one per walker primitive, from his posed mesh, counted z-pass (the
    // eye is nowhere near his shadow), each inside the step's rectangle (where his shadow can
    // fall on anything; the take-out's holds only where it falls on static surfaces).
    let set = sun_volumes.volumes.as_ref().unwrap();
    assert!(set.drawn && set.culled == 0);
    assert_eq!(set.volumes.len(), walker_draws.len());
    let step_rect = take_out.scissor.expect("the take-out is scissored to the walker's shadow");
    let volumes_rect = ctx.volume_rect(sun, Casters::Dynamic).expect("the walker's shadow is on screen");
    for v in &set.volumes {
        assert_eq!(v.counting, Counting::ZPass);
        assert!(v.caster.0.is_some(), "a skinned caster's volume is its instance's own");
        let (mesh, _) = casters.get(&v.caster).unwrap();
        assert!(v.quads > 0 && v.indices.iter().all(|&i| (i as usize) < 2 * mesh.vertex_count()));
        let (r, s) = (v.scissor.unwrap(), volumes_rect);
        assert!(r.x >= s.x && r.y >= s.y && r.x + r.width <= s.x + s.width && r.y + r.height <= s.y + s.height);
    }

    // Oracle for the rectangles: the walker's posed vertices, cast along the sun onto the
    // floor (y = 0) by plain ray arithmetic, land inside the take-out's scissor.
    let to_sun = ctx.lights[sun].world.truncate();
    let size = (settings.width, settings.height);
    let mut landed = 0;
    for d in &walker_draws {
        let p = &scene.meshes[d.mesh].primitives[d.primitive];
        let (posed, _) = kiln_anim::skin_primitive(p, &d.joints);
        for v in posed {
            let w = d.world.transform_point3(v);
            let on_floor = w - to_sun * (w.y / to_sun.y);
            let (x, y) = pixel(&ctx.constants.view_proj, on_floor, size);
            let r = step_rect;
            assert!(x >= r.x as f32 - 1.0 && x <= (r.x + r.width) as f32 + 1.0, "shadow x {x} outside {r:?}");
            assert!(y >= r.y as f32 - 1.0 && y <= (r.y + r.height) as f32 + 1.0, "shadow y {y} outside {r:?}");
            landed += 1;
        }
    }
    assert!(landed > 100);

    // Static geometry never casts in the baked frame: its shadows are in the layers.
    for p in &plan.steps {
        if let (Step::Volumes { casters: set_casters, .. }, Some(set)) = (&p.step, &p.volumes) {
            assert_eq!(*set_casters, Casters::Dynamic);
            assert!(set.volumes.iter().all(|v| v.caster.0.is_some()));
        }
    }

    // The next frame re-poses the walker's casters once (a new version for the back end to
    // upload), however many lights use them.
    let versions = |c: &CasterMeshes| -> HashMap<_, u64> { set.volumes.iter().map(|v| (v.caster, c.get(&v.caster).unwrap().1)).collect() };
    let before = versions(&casters);
    let _ = FramePlan::new(&scene, Some(&facts), &settings, &mut casters).unwrap();
    let after = versions(&casters);
    assert!(before.iter().all(|(k, v)| after[k] == v + 1), "{before:?} -> {after:?}");

    // Shadows off: no volumes, and the dynamic passes draw without the stencil.
    let off = FrameSettings { shadows: false, ..demo_settings() };
    let plan = FramePlan::new(&scene, Some(&facts), &off, &mut casters).unwrap();
    assert!(plan.steps.iter().all(|p| p.volumes.is_none() && !p.step.uses_stencil()));
}
