//! Embree (when the system has it) and kiln's own BVH give the same answers through every
//! `RayScene` query: nearest hits with their triangle, distance, side and weights, with back
//! faces culled or not, with an any-hit filter, and occlusion; and the lean nearest-hit query
//! gives the full one's triangle, distance and side.

use glam::Vec3;
use kiln_rays::{Caster, RayScene};

/// Rays from a lattice of points above and inside the scene, in directions spread over the sphere.
fn rays() -> Vec<(Vec3, Vec3)> {
    let mut out = Vec::new();
    let mut k = 0u32;
    for x in -6..=6 {
        for z in -6..=6 {
            for y in [0.3f32, 1.2, 4.0] {
                let origin = Vec3::new(x as f32 * 0.9 + 0.13, y, z as f32 * 0.9 - 0.07);
                for _ in 0..6 {
                    // A golden-angle spiral over the sphere.
                    k += 1;
                    let cos_theta = 1.0 - 2.0 * ((k as f32 * 0.618034) % 1.0);
                    let phi = k as f32 * 2.399963;
                    let s = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
                    out.push((origin, Vec3::new(s * phi.cos(), cos_theta, s * phi.sin())));
                }
            }
        }
    }
    out
}

#[test]
fn embree_and_kilns_bvh_agree_on_every_query() {
    let mut scene = kiln_scene::procedural::courtyard();
    // A curved prop among the walls, and a mirrored copy of it (clockwise winding).
    let props = kiln_scene::procedural::props_on_floor(1);
    scene.append(props.clone(), glam::Mat4::from_translation(Vec3::new(1.5, 0.02, 0.5)), "prop");
    scene.append(
        props,
        glam::Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) * glam::Mat4::from_translation(Vec3::new(1.5, 0.04, -1.5)),
        "mirrored",
    );
    scene.update_world_transforms();
    let mut auto = RayScene::with_caster(&scene, |_| true, Caster::Auto);
    if auto.caster_name() != "embree" {
        assert!(std::env::var_os("CI").is_none(), "CI installs Embree (libembree3-3): its caster must be tested");
        eprintln!("skipped: Embree is not installed here");
        return;
    }
    let mut native = RayScene::native(&scene);
    let rays = rays();
    let (mut hits, mut compared) = (0, 0);
    for cull in [true, false] {
        auto.cull_single_sided_back_faces = cull;
        native.cull_single_sided_back_faces = cull;
        for &(o, d) in &rays {
            let (a, b) = (auto.intersect(o, d, 0.0, f32::MAX), native.intersect(o, d, 0.0, f32::MAX));
            assert_eq!(a.is_some(), b.is_some(), "hit or miss from {o} along {d} (cull {cull})");
            if let (Some(a), Some(b)) = (a, b) {
                hits += 1;
                assert!((a.t - b.t).abs() <= 1e-4 * b.t.max(1.0), "t {} against {}", a.t, b.t);
                if a.triangle == b.triangle {
                    compared += 1;
                    assert_eq!(a.back_face, b.back_face);
                    assert!((a.barycentric - b.barycentric).abs().max_element() < 1e-3, "{} against {}", a.barycentric, b.barycentric);
                    assert!((a.shading_normal - b.shading_normal).length() < 1e-3);
                    assert!((a.position - b.position).length() < 1e-3 * b.t.max(1.0));
                }
            }
            // The lean query is the same hit, without the shading.
            for (scene, full) in [(&auto, a), (&native, b)] {
                let lean = scene.nearest(o, d, 0.0, f32::MAX);
                assert_eq!(lean.map(|h| (h.triangle, h.t, h.back_face)), full.map(|h| (h.triangle, h.t, h.back_face)));
            }
            // A filter that lets light through every third triangle and the left half of each.
            let accept = |id: u32, w: Vec3| !id.is_multiple_of(3) && w.y < 0.5;
            let (a, b) = (auto.intersect_where(o, d, 0.0, f32::MAX, accept), native.intersect_where(o, d, 0.0, f32::MAX, accept));
            assert_eq!(a.map(|h| (h.t * 1e3).round()), b.map(|h| (h.t * 1e3).round()), "filtered hit from {o} along {d}");
            let lean = auto.nearest_where(o, d, 0.0, f32::MAX, accept);
            assert_eq!(lean.map(|h| (h.triangle, h.back_face)), a.map(|h| (h.triangle, h.back_face)));
            for reach in [0.5f32, 3.0, f32::MAX] {
                assert_eq!(auto.occluded(o, d, reach), native.occluded(o, d, reach), "occlusion from {o} along {d} within {reach}");
                assert_eq!(auto.occluded_where(o, d, reach, accept), native.occluded_where(o, d, reach, accept));
            }
        }
    }
    // The rays are not trivial: most hit something, and most hits compared in full.
    assert!(hits > rays.len(), "{hits} hits of {} rays, twice", rays.len());
    assert!(compared * 10 > hits * 9, "{compared} of {hits} on the same triangle");
}
