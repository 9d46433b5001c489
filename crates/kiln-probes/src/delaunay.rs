//! A 3D Delaunay tetrahedralization: Bowyer-Watson insertion with a visibility walk, on
//! Shewchuk's exact adaptive predicates (the `robust` crate's `orient3d` and `insphere`).
//!
//! Written here because no maintained pure-Rust 3D Delaunay crate was found to fit: `spade`
//! is 2D only, `tritet` wraps TetGen (C++, AGPL), and the `delaunay` crate is a general
//! d-dimensional library far heavier than a few thousand probes need.
//!
//! Probes sit on grids, so the input is as degenerate as it gets: whole cubes of eight
//! cospherical points and hull faces of many coplanar ones. Exact predicates make every
//! decision consistent; the cavity of a new point holds every tetrahedron whose open
//! circumsphere contains it, and is then grown over the ones whose sphere passes through it
//! (a tie) until every boundary face sees the point strictly in front. Every tetrahedron
//! made therefore has a strictly positive volume, and every circumsphere stays empty of
//! points in its interior (points on it are ties, which any Delaunay mesh of such input has).
//!
//! The mesh starts inside a tetrahedron 10^6 times the points' extent; its corners and the
//! tetrahedra that touch them are removed at the end. What remains is the Delaunay mesh of
//! the points, whose boundary is their convex hull.

use glam::DVec3;
use robust::{insphere, orient3d, Coord3D};
use std::collections::HashMap;

/// No neighbour (a hull face).
pub const NONE: u32 = u32::MAX;

#[derive(Clone, Copy)]
struct Tet {
    v: [u32; 4],
    /// `n[i]`: the tetrahedron across the face opposite `v[i]`.
    n: [u32; 4],
    alive: bool,
}

fn c(p: DVec3) -> Coord3D<f64> {
    Coord3D { x: p.x, y: p.y, z: p.z }
}

/// Positive when `d` lies on the side of plane (a, b, c) that makes (a, b, c, d) positively
/// oriented (kiln's convention: every tetrahedron it keeps has orient > 0).
fn orient(a: DVec3, b: DVec3, cc: DVec3, d: DVec3) -> f64 {
    // Shewchuk's orient3d is positive when d lies below the plane where a, b, c run
    // counter-clockwise seen from above: the opposite of the right-handed volume.
    -orient3d(c(a), c(b), c(cc), c(d))
}

/// Positive when `e` lies inside the circumsphere of the positively oriented (a, b, c, d).
fn in_sphere(a: DVec3, b: DVec3, cc: DVec3, d: DVec3, e: DVec3) -> f64 {
    // Shewchuk's insphere wants orient3d(a, b, c, d) > 0; ours is the opposite, so swap two.
    insphere(c(b), c(a), c(cc), c(d), c(e))
}

/// The result: tetrahedra as indices into the input (each positively oriented:
/// `(b - a) . ((c - a) x (d - a)) > 0`) and, per tetrahedron, the neighbour across the face
/// opposite each corner ([`NONE`] on the hull).
#[derive(Clone, Debug, Default)]
pub struct Tetrahedralization {
    pub tets: Vec<[u32; 4]>,
    pub neighbors: Vec<[u32; 4]>,
}

struct Builder {
    pts: Vec<DVec3>,
    tets: Vec<Tet>,
    last: usize,
}

impl Builder {
    fn p(&self, i: u32) -> DVec3 {
        self.pts[i as usize]
    }

    /// The orientation of tetrahedron `t` with corner `k` replaced by `q`.
    fn orient_with(&self, t: usize, k: usize, q: DVec3) -> f64 {
        let mut v = self.tets[t].v.map(|i| self.p(i));
        v[k] = q;
        orient(v[0], v[1], v[2], v[3])
    }

    /// A live tetrahedron containing `q` (closed), by a visibility walk from the last one.
    fn locate(&self, q: DVec3, salt: usize) -> usize {
        let mut t = self.last;
        let mut steps = 0usize;
        'walk: loop {
            steps += 1;
            // Faces in a rotating order, so that the walk cannot cycle on ties.
            for j in 0..4 {
                let k = (j + salt + steps) % 4;
                if self.orient_with(t, k, q) < 0.0 {
                    let n = self.tets[t].n[k];
                    if n != NONE {
                        t = n as usize;
                        continue 'walk;
                    }
                }
            }
            if steps > self.tets.len() + 8 {
                // Never seen; a linear search is the safe answer.
                return (0..self.tets.len())
                    .find(|&t| self.tets[t].alive && (0..4).all(|k| self.orient_with(t, k, q) >= 0.0))
                    .unwrap_or(self.last);
            }
            return t;
        }
    }

    fn insert(&mut self, pi: u32, salt: usize) {
        let q = self.p(pi);
        let start = self.locate(q, salt);
        // The cavity: tetrahedra whose open circumsphere holds q, connected to `start`.
        let mut in_cavity: HashMap<usize, ()> = HashMap::new();
        let mut cavity = vec![start];
        in_cavity.insert(start, ());
        let mut i = 0;
        while i < cavity.len() {
            let t = cavity[i];
            i += 1;
            for k in 0..4 {
                let n = self.tets[t].n[k];
                if n == NONE || in_cavity.contains_key(&(n as usize)) {
                    continue;
                }
                let v = self.tets[n as usize].v.map(|x| self.p(x));
                if in_sphere(v[0], v[1], v[2], v[3], q) > 0.0 {
                    in_cavity.insert(n as usize, ());
                    cavity.push(n as usize);
                }
            }
        }
        // Grow over ties until every boundary face sees q strictly in front.
        loop {
            let mut grown = false;
            for ci in 0..cavity.len() {
                let t = cavity[ci];
                for k in 0..4 {
                    let n = self.tets[t].n[k];
                    if n != NONE && in_cavity.contains_key(&(n as usize)) {
                        continue;
                    }
                    if self.orient_with(t, k, q) <= 0.0 && n != NONE {
                        in_cavity.insert(n as usize, ());
                        cavity.push(n as usize);
                        grown = true;
                    }
                }
            }
            if !grown {
                break;
            }
        }
        // New tetrahedra: q joined to each boundary face.
        let mut made = Vec::new();
        for &t in &cavity {
            for k in 0..4 {
                let n = self.tets[t].n[k];
                if n != NONE && in_cavity.contains_key(&(n as usize)) {
                    continue;
                }
                let mut v = self.tets[t].v;
                v[k] = pi;
                let id = self.tets.len();
                let mut nb = [NONE; 4];
                nb[k] = n;
                self.tets.push(Tet { v, n: nb, alive: true });
                if n != NONE {
                    let o = &mut self.tets[n as usize];
                    for m in 0..4 {
                        if o.n[m] == t as u32 {
                            o.n[m] = id as u32;
                        }
                    }
                }
                made.push(id);
            }
        }
        for &t in &cavity {
            self.tets[t].alive = false;
        }
        // The faces through q pair up by the edge they share opposite q.
        let mut open: HashMap<(u32, u32), (usize, usize)> = HashMap::new();
        for &t in &made {
            let v = self.tets[t].v;
            for k in 0..4 {
                if v[k] == pi {
                    continue;
                }
                let mut e = [0u32; 2];
                let mut m = 0;
                for (j, &x) in v.iter().enumerate() {
                    if j != k && x != pi {
                        e[m] = x;
                        m += 1;
                    }
                }
                let key = (e[0].min(e[1]), e[0].max(e[1]));
                match open.remove(&key) {
                    Some((o, ok)) => {
                        self.tets[t].n[k] = o as u32;
                        self.tets[o].n[ok] = t as u32;
                    }
                    None => {
                        open.insert(key, (t, k));
                    }
                }
            }
        }
        self.last = *made.last().expect("a cavity has faces");
    }
}

/// The Delaunay tetrahedralization of `points` (duplicates are left out of it: a repeated
/// point is no corner). Fewer than four points, or all coplanar, give no tetrahedra.
pub fn tetrahedralize(points: &[DVec3]) -> Tetrahedralization {
    if points.len() < 4 {
        return Tetrahedralization::default();
    }
    let (mut lo, mut hi) = (points[0], points[0]);
    for &p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let centre = (lo + hi) * 0.5;
    let r = (hi - lo).length().max(1e-9) * 1e6;
    let mut pts = points.to_vec();
    let n = points.len() as u32;
    let corners = [DVec3::new(1.0, 1.0, 1.0), DVec3::new(1.0, -1.0, -1.0), DVec3::new(-1.0, 1.0, -1.0), DVec3::new(-1.0, -1.0, 1.0)];
    pts.extend(corners.iter().map(|&k| centre + k * r));
    let mut v = [n, n + 1, n + 2, n + 3];
    if orient(pts[v[0] as usize], pts[v[1] as usize], pts[v[2] as usize], pts[v[3] as usize]) < 0.0 {
        v.swap(0, 1);
    }
    let mut b = Builder { pts, tets: vec![Tet { v, n: [NONE; 4], alive: true }], last: 0 };
    // Insertion along a Morton order keeps walks short.
    let mut order: Vec<u32> = (0..n).collect();
    let ext = (hi - lo).max(DVec3::splat(1e-12));
    let key = |p: DVec3| {
        let g = ((p - lo) / ext * 1023.0).as_uvec3();
        let spread = |mut x: u32| {
            x &= 0x3ff;
            x = (x | (x << 16)) & 0x030000ff;
            x = (x | (x << 8)) & 0x0300f00f;
            x = (x | (x << 4)) & 0x030c30c3;
            (x | (x << 2)) & 0x09249249
        };
        spread(g.x) | (spread(g.y) << 1) | (spread(g.z) << 2)
    };
    order.sort_by_key(|&i| (key(points[i as usize]), i));
    let mut seen = std::collections::HashSet::new();
    for (salt, &i) in order.iter().enumerate() {
        let p = points[i as usize];
        if !p.is_finite() || !seen.insert([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]) {
            continue;
        }
        b.insert(i, salt);
    }
    // Keep the tetrahedra of input points only, renumbered.
    let mut new_id = vec![NONE; b.tets.len()];
    let mut out = Tetrahedralization::default();
    for (t, tet) in b.tets.iter().enumerate() {
        if tet.alive && tet.v.iter().all(|&x| x < n) {
            new_id[t] = out.tets.len() as u32;
            out.tets.push(tet.v);
        }
    }
    for (t, tet) in b.tets.iter().enumerate() {
        if new_id[t] != NONE {
            out.neighbors.push(tet.n.map(|x| if x == NONE { NONE } else { new_id[x as usize] }));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Every tetrahedron positive, every circumsphere free of points inside (exactly),
    /// adjacency symmetric and sharing the face, and the volumes adding up to `hull_volume`.
    fn check(points: &[DVec3], t: &Tetrahedralization, hull_volume: Option<f64>) {
        assert!(!t.tets.is_empty());
        let p = |i: u32| points[i as usize];
        let mut volume = 0.0;
        for (k, tet) in t.tets.iter().enumerate() {
            let [a, b, cc, d] = tet.map(p);
            assert!(orient(a, b, cc, d) > 0.0, "tet {k} is flat or inverted");
            volume += (b - a).dot((cc - a).cross(d - a)) / 6.0;
            for (i, &q) in points.iter().enumerate() {
                assert!(in_sphere(a, b, cc, d, q) <= 0.0, "point {i} inside the circumsphere of tet {k}");
            }
            for f in 0..4 {
                let n = t.neighbors[k][f];
                if n == NONE {
                    continue;
                }
                let back = t.neighbors[n as usize].iter().position(|&x| x == k as u32).expect("adjacency is symmetric");
                let mut mine: Vec<u32> = (0..4).filter(|&j| j != f).map(|j| tet[j]).collect();
                let mut theirs: Vec<u32> = (0..4).filter(|&j| j != back).map(|j| t.tets[n as usize][j]).collect();
                mine.sort();
                theirs.sort();
                assert_eq!(mine, theirs, "tets {k} and {n} share that face");
            }
        }
        if let Some(v) = hull_volume {
            assert!((volume - v).abs() < 1e-9 * v.max(1.0), "volume {volume}, hull {v}");
        }
    }

    #[test]
    fn random_points_give_a_delaunay_mesh() {
        for seed in 1..4 {
            let mut r = rng(seed);
            let pts: Vec<DVec3> = (0..300).map(|_| DVec3::new(r(), r(), r()) * 4.0 - 1.0).collect();
            check(&pts, &tetrahedralize(&pts), None);
        }
    }

    #[test]
    fn a_grid_of_cospherical_cubes_fills_its_box() {
        let mut pts = Vec::new();
        for z in 0..4 {
            for y in 0..3 {
                for x in 0..5 {
                    pts.push(DVec3::new(x as f64, y as f64 * 0.5, z as f64 * 2.0));
                }
            }
        }
        let t = tetrahedralize(&pts);
        check(&pts, &t, Some(4.0 * 1.0 * 6.0));
    }

    #[test]
    fn cospherical_points_and_duplicates() {
        // Points on one sphere (every insphere test a tie) plus its centre, and a repeat.
        let mut r = rng(9);
        let mut pts: Vec<DVec3> = (0..60)
            .map(|_| {
                let z = r() * 2.0 - 1.0;
                let a = r() * std::f64::consts::TAU;
                let s = (1.0 - z * z).sqrt();
                DVec3::new(s * a.cos(), s * a.sin(), z)
            })
            .collect();
        // Exact points on the sphere (axes) so that ties are real ties.
        for k in [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z] {
            pts.push(k);
        }
        pts.push(DVec3::ZERO);
        pts.push(DVec3::X);
        let t = tetrahedralize(&pts);
        check(&pts, &t, None);
        assert!(t.tets.iter().any(|tet| tet.contains(&(pts.len() as u32 - 2))), "the centre is a corner");
        assert!(!t.tets.iter().any(|tet| tet.contains(&(pts.len() as u32 - 1))), "the repeat is not");
    }

    #[test]
    fn too_few_or_flat_points_give_nothing() {
        assert!(tetrahedralize(&[DVec3::ZERO, DVec3::X, DVec3::Y]).tets.is_empty());
        let flat: Vec<DVec3> = (0..9).map(|i| DVec3::new((i % 3) as f64, (i / 3) as f64, 0.0)).collect();
        assert!(tetrahedralize(&flat).tets.is_empty());
    }
}
