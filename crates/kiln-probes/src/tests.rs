//! The field end to end: a mesh over probes, lookups inside and outside it, walls.

use super::*;
use glam::Vec3;

/// Probes at every whole multiple of `step` from `lo` to `hi` (the corners included).
fn lattice(lo: Vec3, hi: Vec3, step: f32) -> Vec<Vec3> {
    let n = ((hi - lo) / step).round().as_uvec3() + 1;
    let mut out = Vec::new();
    for z in 0..n.z {
        for y in 0..n.y {
            for x in 0..n.x {
                out.push(lo + Vec3::new(x as f32, y as f32, z as f32) * step);
            }
        }
    }
    out
}

fn rng(seed: u64) -> impl FnMut() -> f32 {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// A field whose probe i has constant light f(position).
fn field(positions: Vec<Vec3>, light: impl Fn(Vec3) -> Vec3, crossing: impl Fn(Vec3, Vec3) -> Option<(Vec3, Vec3)>) -> ProbeField {
    let sh = positions
        .iter()
        .map(|&p| {
            let mut s = Sh9::default();
            s.0[0] = light(p) / 0.282_094_8;
            s
        })
        .collect();
    let (tets, neighbors, cuts) = mesh(&positions, crossing);
    ProbeField::new(positions, sh, tets, neighbors, cuts).expect("a valid field")
}

#[test]
fn the_walk_finds_the_containing_tetrahedron_and_weights_sum_to_one() {
    let mut r = rng(3);
    let pts: Vec<Vec3> = (0..400).map(|_| Vec3::new(r(), r(), r()) * 5.0).collect();
    // Linear light: barycentric blending reproduces it exactly inside the mesh.
    let lin = |p: Vec3| Vec3::splat(1.0 + p.x * 0.3 + p.y * 0.2 - p.z * 0.1);
    let f = field(pts, lin, |_, _| None);
    let mut cursor = Cursor::default();
    let mut inside = 0;
    for i in 0..2000 {
        let q = Vec3::new(r(), r(), r()) * 4.0 + 0.5;
        let w = f.lookup(q, &mut cursor);
        let sum: f32 = w.as_slice().iter().map(|x| x.1).sum();
        assert!((sum - 1.0).abs() < 1e-5, "lookup {i}: weights sum to {sum}");
        if cursor.outside.is_none() {
            inside += 1;
            // The tetrahedron the cursor names contains q (by its barycentric weights).
            let b = f.barycentric(cursor.tet as usize, q);
            assert!(b.iter().all(|&x| x >= -1e-4), "lookup {i}: {b:?}");
            let blended: Vec3 = w.as_slice().iter().map(|&(p, w)| f.positions[p as usize] * w).sum();
            assert!(blended.distance(q) < 1e-3, "the weights put q at {blended}, not {q}");
            let got = Sh9::blend(&f.sh, w.as_slice()).eval(Vec3::Y).x;
            assert!((got - lin(q).x).abs() < 1e-4, "linear light at {q}: {got} vs {}", lin(q).x);
        }
    }
    assert!(inside > 1900, "most of the inner box is inside the hull: {inside}");
}

#[test]
fn outside_the_hull_the_light_is_the_nearest_hull_points() {
    let pts = lattice(Vec3::ZERO, Vec3::new(4.0, 2.0, 3.0), 1.0);
    let f = field(pts, |p| Vec3::splat(1.0 + p.x), |_, _| None);
    let mut cursor = Cursor::default();
    // Straight out past the +x face: the light of the face there, never black.
    for (q, want) in [
        (Vec3::new(9.0, 1.0, 1.5), 5.0),
        (Vec3::new(-3.0, 1.0, 1.5), 1.0),
        (Vec3::new(2.0, 7.0, 1.5), 3.0),
        (Vec3::new(8.0, 9.0, -4.0), 5.0),
    ] {
        let got = f.sh_at(q, &mut cursor).eval(Vec3::Y).x;
        assert!(cursor.outside.is_some(), "{q} is outside");
        assert!((got - want).abs() < 1e-4, "{q}: {got}, expected {want}");
    }
    // Continuous across the hull: just inside and just outside agree.
    let a = f.sh_at(Vec3::new(3.999, 1.3, 1.7), &mut cursor).eval(Vec3::Y).x;
    let b = f.sh_at(Vec3::new(4.001, 1.3, 1.7), &mut cursor).eval(Vec3::Y).x;
    assert!((a - b).abs() < 1e-3, "{a} inside, {b} outside");
}

#[test]
fn a_wall_between_probes_keeps_each_side_to_its_own() {
    // Probes on both sides of a wall at x = 2.5 (the lit side, light 1; the dark side light
    // 0); every edge through the wall is cut.
    let pts = lattice(Vec3::ZERO, Vec3::new(4.0, 2.0, 2.0), 1.0);
    let wall = 2.5;
    let f = field(
        pts,
        |p| Vec3::splat(if p.x < wall { 1.0 } else { 0.0 }),
        |a, b| {
            ((a.x - wall) * (b.x - wall) < 0.0)
                .then(|| (a.lerp(b, (wall - a.x) / (b.x - a.x)), if a.x < wall { Vec3::NEG_X } else { Vec3::X }))
        },
    );
    let mut cursor = Cursor::default();
    let mut uncut = Cursor::default();
    let g = field(lattice(Vec3::ZERO, Vec3::new(4.0, 2.0, 2.0), 1.0), |p| Vec3::splat(if p.x < wall { 1.0 } else { 0.0 }), |_, _| None);
    for x in [2.6f32, 3.0, 3.5, 4.0] {
        let q = Vec3::new(x, 0.7, 1.3);
        let dark = f.sh_at(q, &mut cursor).eval(Vec3::Y).x;
        assert!(dark <= 0.01, "x {x}: {dark} in the dark room");
        let lit = f.sh_at(Vec3::new(5.0 - x, 0.7, 1.3), &mut cursor).eval(Vec3::Y).x;
        assert!(lit >= 0.99, "x {x}: {lit} in the lit room");
    }
    // Not vacuous: uncut, the tetrahedra across the wall leak.
    let leaked = g.sh_at(Vec3::new(2.6, 0.7, 1.3), &mut uncut).eval(Vec3::Y).x;
    assert!(leaked > 0.1, "{leaked}");
}

#[test]
fn bad_fields_are_refused_with_the_cause() {
    let pts = lattice(Vec3::ZERO, Vec3::ONE, 1.0);
    let (tets, nb, walls) = mesh(&pts, |_, _| None);
    let walls: Vec<Option<glam::Vec4>> = walls;
    let sh = vec![Sh9::default(); pts.len()];
    let make = |p: Vec<Vec3>, s: Vec<Sh9>, t: Vec<[u32; 4]>, n: Vec<[i32; 4]>, w: Vec<Option<glam::Vec4>>| {
        ProbeField::new(p, s, t, n, w).err().unwrap_or_default()
    };
    assert_eq!(make(pts.clone(), sh.clone(), tets.clone(), nb.clone(), walls.clone()), "");
    let mut t = tets.clone();
    t[0][2] = 99;
    assert!(make(pts.clone(), sh.clone(), t, nb.clone(), walls.clone()).contains("names probe 99"));
    let mut t = tets.clone();
    t[0].swap(0, 1);
    assert!(make(pts.clone(), sh.clone(), t, nb.clone(), walls.clone()).contains("degenerate or inverted"));
    let mut flat = pts.clone();
    flat[tets[0][3] as usize] = flat[tets[0][0] as usize];
    assert!(make(flat, sh.clone(), tets.clone(), nb.clone(), walls.clone()).contains("degenerate"));
    let mut s = sh.clone();
    s[3].0[4].y = f32::NAN;
    assert!(make(pts.clone(), s, tets.clone(), nb.clone(), walls.clone()).contains("not all finite"));
    let mut n = nb.clone();
    let (t0, f0) = (0..n.len()).flat_map(|t| (0..4).map(move |f| (t, f))).find(|&(t, f)| n[t][f] != HULL).unwrap();
    n[t0][f0] = HULL;
    assert!(make(pts.clone(), sh.clone(), tets.clone(), n, walls.clone()).contains("adjacency disagrees"));
    let mut w = walls.clone();
    w[0] = Some(glam::Vec4::new(0.0, 2.0, 0.0, 1.0));
    assert!(make(pts.clone(), sh.clone(), tets.clone(), nb.clone(), w).contains("cut plane"));
    let mut n = nb.clone();
    n[0][0] = 1000;
    assert!(make(pts.clone(), sh.clone(), tets.clone(), n, walls.clone()).contains("does not exist"));
}

#[test]
fn light_is_continuous_across_tetrahedron_faces_and_the_hull() {
    // Random light on random probes; a path through many cells and out past the hull.
    let mut r = rng(11);
    let pts: Vec<Vec3> = (0..300).map(|_| Vec3::new(r(), r(), r()) * 4.0).collect();
    let light: Vec<f32> = (0..pts.len()).map(|_| 0.5 + r()).collect();
    let f = {
        let sh = light
            .iter()
            .map(|&l| {
                Sh9([
                    Vec3::splat(l / 0.282_094_8),
                    Vec3::ZERO,
                    Vec3::ZERO,
                    Vec3::ZERO,
                    Vec3::ZERO,
                    Vec3::ZERO,
                    Vec3::ZERO,
                    Vec3::ZERO,
                    Vec3::ZERO,
                ])
            })
            .collect();
        let (tets, neighbors, cuts) = mesh(&pts, |_, _| None);
        ProbeField::new(pts, sh, tets, neighbors, cuts).unwrap()
    };
    let mut cursor = Cursor::default();
    let (a, b) = (Vec3::new(-1.0, 0.3, 0.7), Vec3::new(5.0, 3.6, 3.1));
    let steps = 6000;
    let mut last = f.sh_at(a, &mut cursor).eval(Vec3::Y).x;
    let (mut tets_seen, mut prev_tet) = (0, u32::MAX);
    for k in 1..=steps {
        let q = a.lerp(b, k as f32 / steps as f32);
        let now = f.sh_at(q, &mut cursor).eval(Vec3::Y).x;
        // A step of 1.3 mm through cells some 0.3 m across: a jump would be a face's seam.
        assert!((now - last).abs() <= 0.02 * last, "step {k} at {q}: {last} -> {now}");
        if cursor.tet != prev_tet {
            tets_seen += 1;
            prev_tet = cursor.tet;
        }
        last = now;
    }
    assert!(tets_seen > 20, "the path crossed {tets_seen} cells");
}

#[test]
fn a_small_object_samples_its_centre_and_a_large_one_its_two_quarter_points() {
    // Light linear in position: barycentric blending reproduces it exactly inside the mesh.
    let light = |p: Vec3| Vec3::new(0.2 + 0.1 * p.x, 0.3 + 0.05 * p.y, 0.5 - 0.04 * p.z);
    let f = field(lattice(Vec3::ZERO, Vec3::new(8.0, 4.0, 8.0), 1.0), light, |_, _| None);
    let dc = |s: &Sh9| s.0[0] * 0.282_094_8;
    let mut cursors = std::collections::HashMap::new();
    // A 0.4 m ball: smaller than its cell (edges of 1 to 1.7 m), one sample at its centre,
    // the very SH a single lookup there gives.
    let (lo, hi) = (Vec3::new(2.9, 1.1, 3.3), Vec3::new(3.3, 1.5, 3.7));
    let small = light_objects(&f, [(7, lo, hi)], &mut cursors)[0].1;
    let single = f.sh_at((lo + hi) * 0.5, &mut Cursor::default());
    assert_eq!((small.a, small.b, small.ends), (single, single, [(lo + hi) * 0.5; 2]));
    assert_eq!(small.at(Vec3::new(9.0, -3.0, 0.0)), single, "every vertex reads the one sample");
    // A 6 m beam along x: two samples a quarter from either end, blended along it.
    let (lo, hi) = (Vec3::new(1.0, 1.8, 3.9), Vec3::new(7.0, 2.2, 4.3));
    let beam = light_objects(&f, [(8, lo, hi)], &mut cursors)[0].1;
    let want = [Vec3::new(2.5, 2.0, 4.1), Vec3::new(5.5, 2.0, 4.1)];
    assert!(beam.ends[0].distance(want[0]) < 1e-5 && beam.ends[1].distance(want[1]) < 1e-5, "{:?}", beam.ends);
    for x in [1.0f32, 2.5, 3.3, 4.0, 5.5, 7.0] {
        let p = Vec3::new(x, 2.1, 4.0);
        let want = light(Vec3::new(x.clamp(2.5, 5.5), 2.0, 4.1));
        assert!((dc(&beam.at(p)) - want).abs().max_element() < 1e-4, "at x = {x}: {} against {want}", dc(&beam.at(p)));
    }
    // Its single centre sample would have lit both ends alike.
    assert!((dc(&beam.a) - dc(&beam.b)).length() > 0.25);
}
