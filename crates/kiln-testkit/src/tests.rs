//! Tests of the oracle against answers worked out by hand, and of the BVH against brute force.

use super::*;
use glam::{Mat4, Vec2, Vec3, Vec4};
use kiln_scene::procedural::{box_primitive, SceneBuilder};
use kiln_scene::{Aabb, Primitive, Scene};

fn cam(eye: Vec3, target: Vec3, width: u32, height: u32) -> OracleCamera {
    OracleCamera { eye, target, up: Vec3::Y, fov_y: 60f32.to_radians(), near: 0.01, width, height }
}

/// One box per entry (half extents, world transform), all with one material.
fn boxes(items: &[(Vec3, Mat4)], double_sided: bool) -> Scene {
    let mut b = SceneBuilder::default();
    let m = b.material("m", Vec4::ONE);
    for (i, (half, world)) in items.iter().enumerate() {
        let mesh = b.mesh(&format!("box{i}"), vec![box_primitive(*half, Some(m))]);
        b.node(&format!("box{i}"), *world, Some(mesh));
    }
    let mut scene = b.build();
    scene.materials[m].double_sided = double_sided;
    scene
}

fn unit_box() -> Scene {
    boxes(&[(Vec3::ONE, Mat4::IDENTITY)], false)
}

fn close(a: Vec3, b: Vec3, eps: f32) -> bool {
    (a - b).abs().max_element() <= eps
}

/// Deterministic random numbers (splitmix64), so failures reproduce.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
    fn vec(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = self.vec(-1.0, 1.0);
            if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

#[test]
fn centre_pixel_hits_the_front_face_at_the_analytic_distance() {
    let rays = RayScene::new(&unit_box());
    // Odd sizes put a pixel centre exactly on the view axis.
    let c = cam(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 65, 49);
    let img = cast_camera(&rays, &c);
    let h = img.hit(32, 24).expect("the centre pixel sees the box");
    assert!((h.t - 4.0).abs() < 1e-5, "t = {}", h.t);
    assert!((h.view_depth - 4.0).abs() < 1e-5, "view depth = {}", h.view_depth);
    assert!(close(h.position, Vec3::new(0.0, 0.0, 1.0), 1e-5), "{}", h.position);
    assert!(close(h.geometric_normal, Vec3::Z, 1e-6));
    assert!(close(h.shading_normal, Vec3::Z, 1e-6));
    assert!(!h.back_face);
    assert_eq!(rays.triangle(h.triangle).front_normal, Vec3::Z);
    assert!(img.hit(0, 0).is_none() && img.hit(64, 48).is_none(), "corners miss");
}

#[test]
fn coverage_follows_the_contract_rays() {
    // A 2x2 face at depth 4 covers |slope| <= 1/4, where slope is the ray's offset per unit
    // of depth: ndc_x * tan(fov/2) * aspect across, ndc_y * tan(fov/2) up.
    let rays = RayScene::new(&unit_box());
    let c = cam(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 81, 41);
    let img = cast_camera(&rays, &c);
    let tan = (c.fov_y * 0.5).tan();
    let mut hits = 0;
    for x in 0..c.width {
        let slope = (pixel_ndc(x, 20, c.width, c.height).x * tan * c.aspect()).abs();
        if (slope - 0.25).abs() < 1e-4 {
            continue;
        }
        let h = img.hit(x, 20);
        assert_eq!(h.is_some(), slope < 0.25, "column {x}, slope {slope}");
        if let Some(h) = h {
            assert!((h.view_depth - 4.0).abs() < 1e-4, "flat face at depth 4, got {}", h.view_depth);
            hits += 1;
        }
    }
    for y in 0..c.height {
        let slope = (pixel_ndc(40, y, c.width, c.height).y * tan).abs();
        if (slope - 0.25).abs() > 1e-4 {
            assert_eq!(img.hit(40, y).is_some(), slope < 0.25, "row {y}, slope {slope}");
        }
    }
    assert!(hits > 5, "the box spans several columns, got {hits}");
}

/// Rows and columns `(y_min, y_max, x_min, x_max)` of the covered pixels.
fn covered_extent(img: &OracleImage) -> (u32, u32, u32, u32) {
    let mut e = (u32::MAX, 0, u32::MAX, 0);
    for y in 0..img.height {
        for x in 0..img.width {
            if img.hit(x, y).is_some() {
                e = (e.0.min(y), e.1.max(y), e.2.min(x), e.3.max(x));
            }
        }
    }
    assert!(e.0 != u32::MAX, "nothing covered");
    e
}

#[test]
fn row_zero_is_the_top_and_plus_x_is_to_the_right() {
    let (w, h) = (64, 48);
    let eye = Vec3::new(0.0, 0.0, 8.0);
    let above = RayScene::new(&boxes(&[(Vec3::splat(0.5), Mat4::from_translation(Vec3::new(0.0, 2.0, 0.0)))], false));
    let (y0, y1, _, _) = covered_extent(&cast_camera(&above, &cam(eye, Vec3::ZERO, w, h)));
    assert!(y1 < h / 2, "a box above the axis shows in the upper rows, got rows {y0}..={y1}");

    let right = RayScene::new(&boxes(&[(Vec3::splat(0.5), Mat4::from_translation(Vec3::new(2.0, 0.0, 0.0)))], false));
    let (_, _, x0, x1) = covered_extent(&cast_camera(&right, &cam(eye, Vec3::ZERO, w, h)));
    assert!(x0 >= w / 2, "a box on +X shows on the right, got columns {x0}..={x1}");

    // Turning `up` over turns the picture over.
    let upside_down = OracleCamera { up: Vec3::NEG_Y, ..cam(eye, Vec3::ZERO, w, h) };
    let (y0, _, x0, x1) = covered_extent(&cast_camera(&above, &upside_down));
    assert!(y0 >= h / 2, "with up = -Y the box shows in the lower rows, got rows from {y0}");
    let (_, _, _, x1r) = covered_extent(&cast_camera(&right, &upside_down));
    assert!(x1r < w / 2, "with up = -Y +X is on the left, got columns up to {x1r} ({x0}..={x1})");
}

#[test]
fn project_inverts_the_pixel_rays() {
    let c = OracleCamera {
        eye: Vec3::new(1.0, 2.0, 3.0),
        target: Vec3::new(-0.5, 0.2, -1.0),
        up: Vec3::Y,
        fov_y: 0.9,
        near: 0.1,
        width: 40,
        height: 30,
    };
    for (x, y) in [(0, 0), (39, 29), (17, 5), (3, 22)] {
        let r = c.ray(x, y);
        assert!((r.dir.length() - 1.0).abs() < 1e-6);
        let p = c.project(r.origin + r.dir * 7.0).unwrap();
        assert!((p - Vec2::new(x as f32 + 0.5, y as f32 + 0.5)).abs().max_element() < 1e-3, "{x},{y} -> {p}");
        // t_min lands on the near plane.
        let (f, _, _) = c.basis();
        assert!(((r.dir * r.t_min).dot(f) - c.near).abs() < 1e-6);
    }
    assert!(c.project(c.eye - (c.target - c.eye)).is_none(), "behind the eye");
}

#[test]
fn back_faces_of_single_sided_materials_are_culled() {
    let c = cam(Vec3::ZERO, Vec3::new(0.3, -0.2, -1.0), 16, 12);
    // From inside a single-sided box every face is a back face.
    let inside = RayScene::new(&boxes(&[(Vec3::splat(2.0), Mat4::IDENTITY)], false));
    assert!(cast_camera(&inside, &c).hits.iter().all(Option::is_none));

    // Double-sided: seen, from behind, with the shading normal turned towards the eye.
    let two_sided = RayScene::new(&boxes(&[(Vec3::splat(2.0), Mat4::IDENTITY)], true));
    let img = cast_camera(&two_sided, &c);
    for (i, h) in img.hits.iter().enumerate() {
        let h = h.unwrap_or_else(|| panic!("pixel {i} misses"));
        let dir = h.position.normalize();
        assert!(h.back_face);
        assert!(h.geometric_normal.dot(dir) > 0.0, "geometric normal stays outward");
        assert!(h.shading_normal.dot(dir) < 0.0, "shading normal faces the ray");
    }

    // Culling off: the single-sided box's back faces come back, their normals not flipped.
    let mut unculled = RayScene::new(&boxes(&[(Vec3::splat(2.0), Mat4::IDENTITY)], false));
    unculled.cull_single_sided_back_faces = false;
    let h = cast_camera(&unculled, &c).hit(8, 6).copied().expect("hit with culling off");
    assert!(h.back_face && h.shading_normal.dot(h.position) > 0.0);
    // Shadow rays see back faces whatever the setting.
    assert!(inside.occluded(Vec3::ZERO, Vec3::X, 10.0));
    assert!(!inside.occluded(Vec3::ZERO, Vec3::X, 1.9));
}

#[test]
fn geometry_nearer_than_the_near_plane_is_clipped() {
    let centre = |scene: &Scene, near: f32| {
        let c = OracleCamera { near, ..cam(Vec3::new(0.0, 0.0, 1.5), Vec3::ZERO, 33, 33) };
        cast_camera(&RayScene::new(scene), &c).hit(16, 16).copied()
    };
    let h = centre(&unit_box(), 0.4).expect("front face at depth 0.5 is beyond near 0.4");
    assert!((h.view_depth - 0.5).abs() < 1e-5);
    // Near 1 clips the front face; behind it only back faces, which are culled.
    assert!(centre(&unit_box(), 1.0).is_none());
    let h = centre(&boxes(&[(Vec3::ONE, Mat4::IDENTITY)], true), 1.0).expect("inside of the far face");
    assert!(h.back_face && (h.view_depth - 2.5).abs() < 1e-5, "{h:?}");
}

#[test]
fn orthographic_coverage_and_clip_range() {
    let c = OracleOrthoCamera {
        eye: Vec3::new(0.0, 0.0, 5.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        ymag: 2.0,
        near: 0.1,
        far: 100.0,
        width: 64,
        height: 32,
    };
    let rays = RayScene::new(&unit_box());
    let img = cast_orthographic(&rays, &c);
    for y in 0..c.height {
        for x in 0..c.width {
            let ndc = pixel_ndc(x, y, c.width, c.height);
            // xmag = ymag * aspect = 4, so the 2x2 face spans |ndc_x| < 1/4, |ndc_y| < 1/2.
            let inside = (ndc.x * 4.0).abs() < 1.0 && (ndc.y * 2.0).abs() < 1.0;
            let h = img.hit(x, y);
            assert_eq!(h.is_some(), inside, "pixel {x},{y}");
            if let Some(h) = h {
                assert!((h.view_depth - 4.0).abs() < 1e-5 && close(h.shading_normal, Vec3::Z, 1e-6));
            }
        }
    }
    let p = c.project(Vec3::new(1.0, 1.0, 0.0));
    assert!((p - Vec2::new(40.0, 8.0)).abs().max_element() < 1e-4, "{p}");
    // The front face sits at depth 4: a far plane before it, or a near plane past it, hides it.
    assert!(cast_orthographic(&rays, &OracleOrthoCamera { far: 3.5, ..c }).hits.iter().all(Option::is_none));
    assert!(cast_orthographic(&rays, &OracleOrthoCamera { near: 4.5, ..c }).hits.iter().all(Option::is_none));
}

/// A scene of one primitive built from raw triangles.
fn raw_scene(prim: Primitive, world: Mat4, double_sided: bool) -> Scene {
    let mut b = SceneBuilder::default();
    let m = b.material("m", Vec4::ONE);
    let mesh = b.mesh("raw", vec![Primitive { material: Some(m), ..prim }]);
    b.node("raw", world, Some(mesh));
    let mut scene = b.build();
    scene.materials[m].double_sided = double_sided;
    scene
}

fn flat_primitive(tris: &[[Vec3; 3]]) -> Primitive {
    let mut p = Primitive::default();
    for t in tris {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        for v in t {
            p.indices.push(p.positions.len() as u32);
            p.positions.push(*v);
            p.normals.push(n);
        }
    }
    p.bounds = Aabb::from_points(&p.positions);
    p
}

#[test]
fn normals_transform_by_the_inverse_transpose() {
    // A triangle in the plane x + y = 0, facing (1, 1, 0), stretched 3x along X: the plane
    // becomes X/3 + Y = 0, whose normal is (1/3, 1, 0), not the stretched (3, 1, 0).
    let tri = [Vec3::new(1.0, -1.0, -1.0), Vec3::new(-1.0, 1.0, 0.0), Vec3::new(1.0, -1.0, 1.0)];
    let scene = raw_scene(flat_primitive(&[tri]), Mat4::from_scale(Vec3::new(3.0, 1.0, 1.0)), false);
    let rays = RayScene::new(&scene);
    let expected = Vec3::new(1.0 / 3.0, 1.0, 0.0).normalize();
    let centroid = Vec3::new(1.0 / 3.0 * 3.0, -1.0 / 3.0, 0.0);
    let h = rays.intersect(centroid + expected * 2.0, -expected, 0.0, f32::INFINITY).expect("front hit");
    assert!(close(h.position, centroid, 1e-5), "{}", h.position);
    assert!(close(h.geometric_normal, expected, 1e-5), "{}", h.geometric_normal);
    assert!(close(h.shading_normal, expected, 1e-5), "{}", h.shading_normal);
    assert!((h.t - 2.0).abs() < 1e-5);
    // From the other side it is a back face of a single-sided material.
    assert!(rays.intersect(centroid - expected * 2.0, expected, 0.0, f32::INFINITY).is_none());
}

#[test]
fn mirrored_instances_keep_outward_front_faces() {
    // glTF: a negative determinant makes the winding clockwise, so a mirrored box is still
    // seen from outside, with outward normals.
    let scene = boxes(&[(Vec3::ONE, Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)))], false);
    let img = cast_camera(&RayScene::new(&scene), &cam(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 33, 33));
    let h = img.hit(16, 16).expect("mirrored box is visible");
    assert!(!h.back_face && close(h.geometric_normal, Vec3::Z, 1e-6) && close(h.shading_normal, Vec3::Z, 1e-6));
}

#[test]
fn shading_normals_interpolate_the_vertex_normals() {
    let tri = [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
    let mut p = flat_primitive(&[tri]);
    p.normals = vec![Vec3::new(-1.0, 0.0, 1.0).normalize(), Vec3::new(1.0, 0.0, 1.0).normalize(), Vec3::new(0.0, 1.0, 1.0)];
    let rays = RayScene::new(&raw_scene(p.clone(), Mat4::IDENTITY, false));
    let w = Vec3::new(0.2, 0.3, 0.5);
    let target = tri[0] * w.x + tri[1] * w.y + tri[2] * w.z;
    let h = rays.intersect(target + Vec3::Z, Vec3::NEG_Z, 0.0, 10.0).expect("hit");
    assert!(close(h.barycentric, w, 1e-5), "{}", h.barycentric);
    let expected = (p.normals[0] * w.x + p.normals[1] * w.y + p.normals[2].normalize() * w.z).normalize();
    assert!(close(h.shading_normal, expected, 1e-5), "{} vs {expected}", h.shading_normal);
    assert!(close(h.geometric_normal, Vec3::Z, 1e-6));
    // t_max bounds the ray.
    assert!(rays.intersect(target + Vec3::Z, Vec3::NEG_Z, 0.0, 0.99).is_none());
}

/// Brute force with its own back-face rule (the ray against the front normal), so the
/// BVH and the triangle routine are both checked.
fn brute_nearest(rays: &RayScene, o: Vec3, d: Vec3, t_max: f32, cull: bool) -> Option<(f32, u32)> {
    let mut best: Option<(f32, u32)> = None;
    for (id, t) in rays.triangles().iter().enumerate() {
        if cull && !t.double_sided && d.dot(t.front_normal) > 0.0 {
            continue;
        }
        if let Some(hit_t) = ray_triangle_plain(o, d, t.positions) {
            if hit_t >= 0.0 && hit_t <= t_max && best.is_none_or(|(bt, _)| hit_t < bt) {
                best = Some((hit_t, id as u32));
            }
        }
    }
    best
}

/// Ray/plane, then inside-test by edge functions: a different method from Möller–Trumbore.
fn ray_triangle_plain(o: Vec3, d: Vec3, [a, b, c]: [Vec3; 3]) -> Option<f32> {
    let n = (b - a).cross(c - a);
    let denom = n.dot(d);
    if denom == 0.0 {
        return None;
    }
    let t = n.dot(a - o) / denom;
    let p = o + d * t;
    let inside = [(a, b), (b, c), (c, a)].iter().all(|&(u, v)| (v - u).cross(p - u).dot(n) >= 0.0);
    inside.then_some(t)
}

fn random_scene(rng: &mut Rng, count: usize) -> Scene {
    let mut tris = Vec::new();
    for _ in 0..count {
        let centre = rng.vec(-5.0, 5.0);
        let size = rng.range(0.05, 2.0);
        tris.push([centre + rng.dir() * size, centre + rng.dir() * size, centre + rng.dir() * size]);
    }
    // Half single-sided, half double-sided, plus boxes for the flat BVH nodes they make.
    let mut b = SceneBuilder::default();
    let single = b.material("single", Vec4::ONE);
    let double = b.material("double", Vec4::ONE);
    let (first, second) = tris.split_at(count / 2);
    let prims = vec![
        Primitive { material: Some(single), ..flat_primitive(first) },
        Primitive { material: Some(double), ..flat_primitive(second) },
        box_primitive(Vec3::new(1.0, 0.5, 2.0), Some(single)),
    ];
    let mesh = b.mesh("soup", prims);
    b.node("soup", Mat4::from_rotation_y(0.3), Some(mesh));
    let crate_ = b.mesh("crate", vec![box_primitive(Vec3::splat(0.7), Some(double))]);
    b.node("crate", Mat4::from_translation(Vec3::new(2.0, -1.0, 0.5)), Some(crate_));
    let mut scene = b.build();
    scene.materials[double].double_sided = true;
    scene
}

#[test]
fn bvh_agrees_with_brute_force() {
    let mut rng = Rng(7);
    let scene = random_scene(&mut rng, 400);
    let mut rays = RayScene::new(&scene);
    assert_eq!(rays.triangle_count(), 400 + 24);
    let (mut hits, mut occluded) = (0, 0);
    for i in 0..3000 {
        let cull = i % 2 == 0;
        rays.cull_single_sided_back_faces = cull;
        // Half the rays aim at a triangle, so many hit; the rest go anywhere.
        let o = rng.vec(-8.0, 8.0);
        let d = if i % 4 < 2 {
            let t = rays.triangle((rng.next() * 424.0) as u32 % 424).positions;
            ((t[0] + t[1] + t[2]) / 3.0 - o).normalize()
        } else {
            rng.dir()
        };
        let t_max = if i % 3 == 0 { rng.range(0.5, 10.0) } else { f32::INFINITY };
        let got = rays.intersect(o, d, 0.0, t_max);
        let want = brute_nearest(&rays, o, d, t_max, cull);
        match (got, want) {
            (None, None) => {}
            (Some(g), Some((t, id))) => {
                hits += 1;
                assert!((g.t - t).abs() <= 1e-4 * t.max(1.0), "ray {i}: t {} vs {t}", g.t);
                // Another triangle at the same distance (a shared edge) is just as right.
                assert!(g.triangle == id || (g.t - t).abs() < 1e-5, "ray {i}: triangle {} vs {id}", g.triangle);
                assert!(close(g.position, o + d * t, 1e-3));
            }
            _ => panic!("ray {i} from {o} along {d}: bvh {got:?}, brute force {want:?}"),
        }
        let any = brute_nearest(&rays, o, d, t_max, false).is_some_and(|(t, _)| t > 0.0 && t < t_max);
        assert_eq!(rays.occluded(o, d, t_max), any, "ray {i}: occluded");
        occluded += any as usize;
    }
    assert!(hits > 1000 && occluded > 1000, "the test must exercise hits: {hits} hits, {occluded} occluded");
}

#[test]
fn material_filter_hides_primitives_but_keeps_ids() {
    let mut rng = Rng(11);
    let scene = random_scene(&mut rng, 50);
    let all = RayScene::new(&scene);
    let single_only = RayScene::with_material_filter(&scene, |m| !m.double_sided);
    assert_eq!(all.triangle_count(), single_only.triangle_count());
    for (a, b) in all.triangles().iter().zip(single_only.triangles()) {
        assert_eq!(a.positions, b.positions);
        assert_eq!(b.included, !b.double_sided);
    }
    let c = cam(Vec3::new(0.0, 3.0, 15.0), Vec3::ZERO, 48, 36);
    let img = cast_camera(&single_only, &c);
    assert!(img.hits.iter().flatten().all(|h| !single_only.triangle(h.triangle).double_sided));
    assert!(img.hits.iter().flatten().count() > 0);
}

#[test]
fn edge_mask_marks_silhouettes_but_not_coplanar_splits() {
    let img = cast_camera(&RayScene::new(&unit_box()), &cam(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 65, 49));
    let edges = img.edge_mask();
    let cov = img.coverage();
    let at = |x: u32, y: u32| (y * 65 + x) as usize;
    // The face's two triangles meet on its diagonal, through the centre pixel.
    let (a, b) = (img.hit(31, 23).unwrap().triangle, img.hit(33, 23).unwrap().triangle);
    let (c, d) = (img.hit(31, 25).unwrap().triangle, img.hit(33, 25).unwrap().triangle);
    assert!(a != b || a != c || a != d, "the diagonal crosses the middle of the face");
    assert!(!edges[at(32, 24)] && !edges[at(0, 0)]);
    // Every edge pixel is next to a coverage change (there is nothing else to see), and
    // every pixel next to one is an edge.
    for y in 0..49i64 {
        for x in 0..65i64 {
            let near_change = (-1..=1).any(|dy: i64| {
                (-1..=1).any(|dx: i64| {
                    let (nx, ny) = ((x + dx).clamp(0, 64), (y + dy).clamp(0, 48));
                    cov[at(nx as u32, ny as u32)] != cov[at(x as u32, y as u32)]
                })
            });
            assert_eq!(edges[at(x as u32, y as u32)], near_change, "pixel {x},{y}");
        }
    }
    assert!(edges.iter().any(|&e| e));
}

#[test]
fn edge_masks_see_a_face_in_front_of_a_parallel_wall() {
    // Same normal on both sides of the silhouette, but different planes.
    let scene =
        boxes(&[(Vec3::ONE, Mat4::IDENTITY), (Vec3::new(20.0, 20.0, 0.1), Mat4::from_translation(Vec3::new(0.0, 0.0, -3.0)))], false);
    let img = cast_camera(&RayScene::new(&scene), &cam(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 81, 41));
    assert!(img.coverage().iter().all(|&c| c), "the wall fills the view");
    let edges = img.edge_mask();
    let smooth_edges = img.normal_edge_mask(5f32.to_radians(), 0.01);
    let row = 20u32;
    let on_box = |x: u32| img.hit(x, row).unwrap().view_depth < 5.0;
    let boundary = (1..81).find(|&x| on_box(x) != on_box(x - 1)).expect("the box is in the row");
    for mask in [&edges, &smooth_edges] {
        assert!(mask[(row * 81 + boundary) as usize] && mask[(row * 81 + boundary - 1) as usize]);
        assert!(!mask[(row * 81 + 40) as usize] && !mask[(row * 81 + 2) as usize]);
    }
}

#[test]
fn normal_edge_mask_marks_creases() {
    // A box seen from a corner: three faces meet at the centre of the image.
    let c = cam(Vec3::splat(4.0), Vec3::ZERO, 61, 61);
    let img = cast_camera(&RayScene::new(&unit_box()), &c);
    let mask = img.normal_edge_mask(10f32.to_radians(), 0.01);
    let p = c.project(Vec3::ONE).unwrap();
    assert!(mask[(p.y as u32 * 61 + p.x as u32) as usize], "the corner is a crease");
    let face = c.project(Vec3::new(0.0, 1.0, 0.0)).unwrap();
    assert!(!mask[(face.y as u32 * 61 + face.x as u32) as usize], "the middle of the top face is not");
    assert!(img.edge_mask()[(p.y as u32 * 61 + p.x as u32) as usize]);
}

#[test]
fn mask_comparisons() {
    let gpu = [true, true, false, false, true];
    let oracle = [true, false, false, true, true];
    let exclude = [false, false, false, true, false];
    let a = compare_masks(&gpu, &oracle, &exclude);
    assert_eq!(a, Agreement { compared: 4, agreeing: 3 });
    assert_eq!(a.fraction(), 0.75);
    assert_eq!(a.disagreeing(), 1);
    assert_eq!(compare_masks(&gpu, &oracle, &[true; 5]).fraction(), 0.0, "nothing compared is no agreement");
    assert!((iou(&gpu, &oracle) - 2.0 / 4.0).abs() < 1e-12);
    assert_eq!(iou(&[false; 3], &[false; 3]), 1.0);
    assert_eq!(alpha_mask(&[0, 0, 0, 0, 9, 9, 9, 1]), vec![false, true]);
}

#[test]
fn normals_view_decodes_linear_8_bit() {
    let px = [255, 128, 0, 255, 10, 20, 30, 0, 128, 128, 255, 7];
    let n = decode_normals_view(&px);
    assert_eq!(n.len(), 3);
    assert!(close(n[0].unwrap(), Vec3::new(1.0, 1.0 / 255.0, -1.0), 1e-6));
    assert!(n[1].is_none());
    assert!(close(n[2].unwrap(), Vec3::new(1.0 / 255.0, 1.0 / 255.0, 1.0), 1e-6));
    let oracle = vec![Some(Vec3::X), Some(Vec3::Z), Some(Vec3::Z)];
    let a = compare_normals(&n, &oracle, &[false; 3], 2f32.to_radians());
    assert_eq!(a, Agreement { compared: 3, agreeing: 1 }, "X vs (1,0,-1) off, missing GPU normal off");
}

#[test]
fn diff_png_round_trips() {
    let path = std::env::temp_dir().join(format!("kiln-testkit-{}", std::process::id())).join("diff.png");
    let gpu = [true, true, false, false];
    let oracle = [true, false, true, false];
    write_diff_png(&path, 2, 2, &gpu, &oracle).unwrap();
    let (w, h, rgba) = load_png_rgba(&path);
    assert_eq!((w, h), (2, 2));
    assert_eq!(rgba, [DIFF_BOTH, DIFF_GPU_ONLY, DIFF_ORACLE_ONLY, DIFF_NEITHER].concat());
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

#[test]
fn dilate_grows_masks() {
    let mut m = vec![false; 5 * 4];
    m[2 * 5 + 1] = true;
    let d = dilate(&m, 5, 4, 1);
    let set: Vec<usize> = (0..20).filter(|&i| d[i]).collect();
    assert_eq!(set, vec![5, 6, 7, 10, 11, 12, 15, 16, 17]);
    assert_eq!(dilate(&m, 5, 4, 0), m);
}

#[test]
fn forty_thousand_triangles_cast_quickly() {
    // The size of the big glTF sample scenes: 3500 boxes, 42k triangles, 77k rays.
    let mut items = Vec::new();
    for i in 0..70 {
        for j in 0..50 {
            let p = Vec3::new(i as f32 - 35.0, ((i * 7 + j * 3) % 5) as f32 * 0.3, j as f32 - 25.0);
            items.push((Vec3::splat(0.35), Mat4::from_translation(p) * Mat4::from_rotation_y((i + j) as f32)));
        }
    }
    let start = std::time::Instant::now();
    let rays = RayScene::new(&boxes(&items, false));
    let built = start.elapsed();
    let img = cast_camera(&rays, &cam(Vec3::new(0.0, 25.0, 45.0), Vec3::ZERO, 320, 240));
    let cast = start.elapsed() - built;
    eprintln!("42k triangles: BVH built in {built:?}, 320x240 cast in {cast:?}");
    assert_eq!(rays.triangle_count(), 42_000);
    let covered = img.coverage().iter().filter(|&&c| c).count();
    assert!(covered > 320 * 240 / 4, "the grid fills much of the view: {covered}");
    // Spot-check the image against brute force.
    for (x, y) in [(160, 120), (40, 200), (300, 30), (200, 100)] {
        let r = cam(Vec3::new(0.0, 25.0, 45.0), Vec3::ZERO, 320, 240).ray(x, y);
        let want = brute_nearest(&rays, r.origin, r.dir, f32::INFINITY, true).map(|(_, id)| id);
        assert_eq!(img.hit(x, y).map(|h| h.triangle), want, "pixel {x},{y}");
    }
}
