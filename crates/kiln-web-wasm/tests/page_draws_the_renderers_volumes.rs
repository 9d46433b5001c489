//! The page's volume module against kiln-render's front end: for the demo's courtyard with a
//! skinned walker, baked (the walker casts for the mixed lights) and unbaked (everything casts
//! for dynamic lights), from eyes outside and inside shadows, every volume step's volumes
//! must be the renderer's to the bit: the same casters in the same order, z-pass or z-fail,
//! reach, stretch, the box, and the same index lists.

use glam::{Mat4, Vec3, Vec4};
use kiln_render::front::plan::Step;
use kiln_render::front::shadows::{CasterMeshes, Counting};
use kiln_render::{BakedFacts, Casters, FramePlan, FrameSettings};
use kiln_scene::{procedural, Camera, Projection, Scene};
use kiln_shadow::CasterMesh;
use kiln_web_wasm::{Page, DRAW_FLOATS, HEADER_FLOATS, VOLUME_FLOATS};

fn courtyard_with_walker(turn_degrees: f32, seconds: f32) -> Scene {
    let mut scene = procedural::courtyard();
    let walker = procedural::humanoid(Vec4::new(0.85, 0.55, 0.35, 1.0));
    let placement = Mat4::from_translation(Vec3::new(0.5, 0.0, 0.8)) * Mat4::from_rotation_y(turn_degrees.to_radians());
    let at = scene.append(walker, placement, "walker");
    kiln_anim::apply_animation(&mut scene, at.animations, seconds, kiln_anim::TimeMode::Loop);
    scene
}

/// Every static instance baked on one page with a layer and a world map per light.
fn baked_facts(scene: &Scene) -> BakedFacts {
    let dynamic = scene.dynamic_nodes();
    BakedFacts {
        instances: scene
            .mesh_instances()
            .iter()
            .filter(|i| !dynamic[i.node])
            .map(|i| (i.node, (0, Vec4::new(0.5, 0.5, 0.0, 0.0))))
            .collect(),
        world_map: Some(Mat4::orthographic_rh_gl(-6.0, 6.0, -6.0, 6.0, -10.0, 10.0)),
        layered: (0..scene.light_instances().len()).collect(),
        light_world_maps: (0..scene.light_instances().len()).collect(),
        directional: false,
        soft_directional: false,
        reflection_probes: Vec::new(),
        probes: None,
        probe_cursors: Default::default(),
    }
}

fn settings(eye: Vec3, target: Vec3) -> FrameSettings {
    let camera = Camera::look_at(eye, target, Vec3::Y, Projection::Perspective { fov_y: 55f32.to_radians(), near: 0.05 }).unwrap();
    // The page's plan has no scissors.
    FrameSettings { shadows: true, scissor: false, ..FrameSettings::new(640, 480, camera) }
}

/// Compares every volume step of one frame; returns (volumes, of them z-fail).
fn compare(scene: &Scene, facts: Option<&BakedFacts>, frame: &FrameSettings) -> (usize, usize) {
    let mut meshes = CasterMeshes::new(true);
    let plan = FramePlan::new(scene, facts, frame, &mut meshes).unwrap();
    let ctx = &plan.ctx;
    let draws = &ctx.draws.opaque;

    // The page's casters, as kiln web writes them, posed as the page poses them.
    let mut page = Page::new();
    let mut casters = Vec::new();
    let mut placed = Vec::new();
    for d in draws {
        let p = &scene.meshes[d.mesh].primitives[d.primitive];
        let m = match frame.casts_from_proxy(d.dynamic) {
            true => CasterMesh::proxy(&p.positions, &p.indices, kiln_render::SHADOW_PROXY_ERROR),
            false => CasterMesh::new(&p.positions, &p.indices),
        };
        let flat: Vec<f32> = m.positions.iter().flat_map(|v| v.to_array()).collect();
        let triangles: Vec<u32> = m.triangles.iter().flatten().copied().collect();
        let id = page.add_caster(&flat, &m.remap, &triangles).expect("kiln web's casters fit together");
        if !d.joints.is_empty() && p.influences.is_some() {
            let (posed, _) = kiln_anim::skin_primitive(p, &d.joints);
            assert!(page.pose(id, &posed.iter().flat_map(|v| v.to_array()).collect::<Vec<_>>()));
        }
        casters.push(id);
        placed.extend_from_slice(&d.world.to_cols_array());
        placed.extend_from_slice(&d.bounds.min.to_array());
        placed.extend_from_slice(&d.bounds.max.to_array());
        placed.push(d.dynamic as u8 as f32);
    }
    assert_eq!(placed.len(), draws.len() * DRAW_FLOATS);

    let Projection::Perspective { fov_y, near } = frame.camera.projection else { unreachable!() };
    let (mut volumes, mut zfail) = (0, 0);
    for step in &plan.steps {
        let (Step::Volumes { light, casters: set_casters, .. }, Some(set)) = (&step.step, &step.volumes) else { continue };
        let l = &ctx.lights[*light];
        let mut input = l.world.to_array().to_vec();
        input.push(l.reach);
        input.extend_from_slice(&frame.camera.eye().to_array());
        input.extend([near, near * (fov_y * 0.5).tan(), frame.width as f32 / frame.height as f32]);
        input.extend([frame.force_zfail as u8 as f32, frame.caster_extents as u8 as f32, (*set_casters == Casters::Dynamic) as u8 as f32]);
        let count = page.light_volumes(&input, &placed, &casters);
        let answer = page.answer();
        assert_eq!(count, set.volumes.len(), "light {light}: the page's volumes are the renderer's");
        assert_eq!(answer[0], set.box_on as u8 as f32);
        assert_eq!(&answer[1..7], &[set.box_min.to_array(), set.box_max.to_array()].concat()[..]);
        for (k, v) in set.volumes.iter().enumerate() {
            let r = &answer[HEADER_FLOATS + k * VOLUME_FLOATS..][..VOLUME_FLOATS];
            let d = &draws[r[0] as usize];
            assert_eq!(d.world, v.world, "light {light}, volume {k}: the same caster");
            assert_eq!(r[1] == 1.0, v.counting == Counting::ZFail, "light {light}, volume {k}: counting");
            assert_eq!((r[2], r[3]), (v.reach, v.stretch), "light {light}, volume {k}: reach and stretch");
            let (first, sides, total) = (r[4] as usize, r[5] as usize, r[6] as usize);
            assert_eq!((sides, total), (v.side_indices(), v.indices.len()), "light {light}, volume {k}: index counts");
            assert_eq!(&page.indices()[first..first + total], &v.indices[..], "light {light}, volume {k}: indices");
            zfail += (v.counting == Counting::ZFail) as usize;
        }
        volumes += count;
    }
    (volumes, zfail)
}

#[test]
fn the_page_counts_the_volumes_the_renderer_counts() {
    let scene = courtyard_with_walker(200.0, 0.4);
    let facts = baked_facts(&scene);
    let high = settings(Vec3::new(5.0, 4.2, 5.4), Vec3::new(0.0, 0.6, 0.0));
    let (baked, _) = compare(&scene, Some(&facts), &high);
    assert!(baked > 0, "the walker casts for the mixed lights");
    let (unbaked, _) = compare(&scene, None, &high);
    assert!(unbaked > baked, "unbaked, the courtyard casts too ({unbaked} volumes against {baked})");

    // An eye at the walker's feet, looking up past him at the sun's side, sits in shadows: some
    // volumes count z-fail, and the page picks the same ones.
    let mut zfails = 0;
    for (turn, t) in [(200.0, 0.4), (20.0, 1.1), (110.0, 0.0)] {
        let scene = courtyard_with_walker(turn, t);
        let low = settings(Vec3::new(0.45, 0.3, 0.7), Vec3::new(3.0, 4.0, -2.0));
        zfails += compare(&scene, None, &low).1 + compare(&scene, Some(&baked_facts(&scene)), &low).1;
    }
    assert!(zfails > 0, "some eye lies in some shadow");
}

#[test]
fn parts_that_do_not_fit_together_are_refused() {
    let mut page = Page::new();
    assert_eq!(page.add_caster(&[0.0; 9], &[0, 1, 2], &[0, 1, 3]), None, "a triangle past the welded vertices");
    assert_eq!(page.add_caster(&[0.0; 8], &[0, 1], &[0, 1, 1]), None, "positions not in threes");
    let id = page.add_caster(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], &[0, 1, 2], &[0, 1, 2]).unwrap();
    assert!(!page.pose(id, &[0.0; 6]), "a pose of the wrong size");
    assert!(page.pose(id, &[0.0; 9]));
    assert_eq!(page.light_volumes(&[0.0; 3], &[], &[]), 0, "a short frame");
}
