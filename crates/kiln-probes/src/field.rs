//! A baked probe field: probes, their SH, the Delaunay tetrahedra over them with adjacency
//! and wall bits, checked whole when it is made ([`ProbeField::new`]), and the lookup that
//! objects make each frame ([`ProbeField::lookup`]).
//!
//! **Inside the mesh** a point takes the barycentric weights of its tetrahedron, found by a
//! walk from the tetrahedron the object was in last frame ([`Cursor`]): each step crosses the
//! face opposite the most negative weight, so an object that moved a little finds its cell in
//! one or two steps.
//!
//! **Outside the mesh** (past the convex hull of the probes) a point takes the light of the
//! nearest point of the hull: the hull's faces are the outer cells, each reached from the
//! tetrahedron behind it, and the point's weights are the barycentric weights of its nearest
//! point on the face, found by a descent over neighbouring hull faces. The light there is the
//! hull face's own, blended from its three probes, so nothing goes black past the edge of
//! the volume and the light is continuous across the hull (Godot's edge problem).
//!
//! **Walls.** A tetrahedron some edge of which runs through static geometry is cut: it
//! carries a plane (`cuts`), the surface where its edges cross it, as the bake found it (the
//! mean of the crossing points, the mean of the surfaces' normals). A point inside it blends
//! only the corners on its own side of the plane (their weights scaled back to sum to 1), so
//! a tetrahedron that spans a wall between a lit room and a dark one gives each side its own
//! probes' light. A point with no corner on its side (a cut that missed) keeps them all.

use crate::sh::Sh9;
use glam::{Vec3, Vec4};

/// The edges of a tetrahedron.
pub const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// No neighbour across a face: the hull.
pub const HULL: i32 = -1;

/// What was wrong with a probe field (one line, for the importer's message).
pub type FieldError = String;

/// A hull face: an outer cell.
#[derive(Clone, Copy, Debug, PartialEq)]
struct HullFace {
    /// Its probes, counter-clockwise seen from outside.
    v: [u32; 3],
    /// The hull faces across its edges (v1 v2), (v2 v0), (v0 v1).
    n: [u32; 3],
    /// The tetrahedron behind it.
    tet: u32,
}

/// A probe field ready for lookups.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProbeField {
    pub positions: Vec<Vec3>,
    /// Per probe: E/pi as L2 SH.
    pub sh: Vec<Sh9>,
    /// Corners of each tetrahedron, positively oriented.
    pub tets: Vec<[u32; 4]>,
    /// Per tetrahedron, the one across the face opposite each corner, or [`HULL`].
    pub neighbors: Vec<[i32; 4]>,
    /// Per tetrahedron, the plane that cuts it where it crosses static geometry (module
    /// docs): unit normal in xyz, `w = -normal . point`.
    pub cuts: Vec<Option<Vec4>>,
    /// Per tetrahedron: the inverse of [v0 - v3, v1 - v3, v2 - v3], rows (for weights).
    inverse: Vec<[Vec3; 3]>,
    hull: Vec<HullFace>,
    /// Per tetrahedron and face, the hull face there (u32::MAX inside).
    hull_of: Vec<[u32; 4]>,
}

/// Where an object was last frame: its tetrahedron (or hull face), kept by the caller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Cursor {
    pub tet: u32,
    /// Set while the object is outside the hull: the hull face it was nearest.
    pub outside: Option<u32>,
}

/// Which probes a point blends and how much: up to four (probe, weight), summing to 1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Weights {
    pub probes: [(u32, f32); 4],
    pub count: usize,
}

impl Weights {
    pub fn as_slice(&self) -> &[(u32, f32)] {
        &self.probes[..self.count]
    }
}

impl ProbeField {
    /// Checks a field whole and prepares it for lookups: every index in range, every
    /// tetrahedron of positive volume, every coefficient finite, adjacency that agrees with
    /// itself (a neighbour names the tetrahedron back, across the same three corners).
    pub fn new(
        positions: Vec<Vec3>,
        sh: Vec<Sh9>,
        tets: Vec<[u32; 4]>,
        neighbors: Vec<[i32; 4]>,
        cuts: Vec<Option<Vec4>>,
    ) -> Result<Self, FieldError> {
        if sh.len() != positions.len() {
            return Err(format!("{} probes but {} SH sets", positions.len(), sh.len()));
        }
        if neighbors.len() != tets.len() || cuts.len() != tets.len() {
            return Err(format!("{} tetrahedra but {} adjacency rows and {} cut slots", tets.len(), neighbors.len(), cuts.len()));
        }
        if let Some(t) = cuts.iter().position(|c| c.is_some_and(|c| !c.is_finite() || (c.truncate().length() - 1.0).abs() > 1e-3)) {
            return Err(format!("tetrahedron {t}'s cut plane is not a finite plane with a unit normal"));
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(format!("probe {i}'s position is not finite"));
        }
        if let Some(i) = sh.iter().position(|s| !s.is_finite()) {
            return Err(format!("probe {i}'s SH coefficients are not all finite (NaN or infinite)"));
        }
        let n = positions.len() as u32;
        for (t, tet) in tets.iter().enumerate() {
            if let Some(&v) = tet.iter().find(|&&v| v >= n) {
                return Err(format!("tetrahedron {t} names probe {v}, but there are {n} probes"));
            }
            // In f64, where the products of f32 coordinates are exact: the bake's exact
            // predicates made every tetrahedron positive, however thin.
            let [a, b, c, d] = tet.map(|v| positions[v as usize].as_dvec3());
            let volume = (b - a).dot((c - a).cross(d - a));
            let scale = (b - a).length().max((c - a).length()).max((d - a).length());
            if volume.is_nan() || volume <= 1e-12 * scale * scale * scale {
                return Err(format!("tetrahedron {t} is degenerate or inverted (signed volume {:e})", volume / 6.0));
            }
        }
        for (t, nb) in neighbors.iter().enumerate() {
            for (f, &o) in nb.iter().enumerate() {
                if o == HULL {
                    continue;
                }
                if o == t as i32 {
                    return Err(format!("tetrahedron {t} names itself as its neighbour across face {f}"));
                }
                if o < 0 || o as usize >= tets.len() {
                    return Err(format!("tetrahedron {t}'s neighbour {o} does not exist ({} tetrahedra)", tets.len()));
                }
                let face = |tet: &[u32; 4], skip: usize| {
                    let mut v: Vec<u32> = (0..4).filter(|&j| j != skip).map(|j| tet[j]).collect();
                    v.sort_unstable();
                    v
                };
                let back = neighbors[o as usize].iter().position(|&x| x == t as i32);
                match back {
                    Some(b) if face(&tets[t], f) == face(&tets[o as usize], b) => {}
                    _ => {
                        return Err(format!(
                            "adjacency disagrees: tetrahedron {t} names {o} across face {f}, which does not name it back across that face"
                        ))
                    }
                }
            }
        }
        let mut field = ProbeField { positions, sh, tets, neighbors, cuts, ..Default::default() };
        field.prepare();
        Ok(field)
    }

    fn prepare(&mut self) {
        self.inverse = self
            .tets
            .iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|v| self.positions[v as usize]);
                let m = glam::Mat3::from_cols(a - d, b - d, c - d).inverse();
                let r = m.transpose();
                [r.x_axis, r.y_axis, r.z_axis]
            })
            .collect();
        // Hull faces, oriented outwards, and their neighbours across edges.
        self.hull_of = vec![[u32::MAX; 4]; self.tets.len()];
        let mut edges: std::collections::HashMap<(u32, u32), (u32, usize)> = std::collections::HashMap::new();
        for (t, nb) in self.neighbors.iter().enumerate() {
            for f in 0..4 {
                if nb[f] != HULL {
                    continue;
                }
                let tet = self.tets[t];
                // The face opposite corner f, ordered so that its normal points away from it.
                let mut v: Vec<u32> = (0..4).filter(|&j| j != f).map(|j| tet[j]).collect();
                let p = |i: u32| self.positions[i as usize];
                if (p(v[1]) - p(v[0])).cross(p(v[2]) - p(v[0])).dot(p(tet[f]) - p(v[0])) > 0.0 {
                    v.swap(1, 2);
                }
                let id = self.hull.len() as u32;
                self.hull_of[t][f] = id;
                self.hull.push(HullFace { v: [v[0], v[1], v[2]], n: [u32::MAX; 3], tet: t as u32 });
            }
        }
        for id in 0..self.hull.len() {
            let v = self.hull[id].v;
            for e in 0..3 {
                let (a, b) = (v[(e + 1) % 3], v[(e + 2) % 3]);
                match edges.remove(&(b, a)) {
                    Some((o, oe)) => {
                        self.hull[id].n[e] = o;
                        self.hull[o as usize].n[oe] = id as u32;
                    }
                    None => {
                        edges.insert((a, b), (id as u32, e));
                    }
                }
            }
        }
    }

    /// The number of tetrahedra.
    pub fn tet_count(&self) -> usize {
        self.tets.len()
    }

    /// Barycentric weights of `q` in tetrahedron `t` (they sum to 1).
    pub fn barycentric(&self, t: usize, q: Vec3) -> [f32; 4] {
        let d = self.positions[self.tets[t][3] as usize];
        let r = &self.inverse[t];
        let x = q - d;
        let (a, b, c) = (r[0].dot(x), r[1].dot(x), r[2].dot(x));
        [a, b, c, 1.0 - a - b - c]
    }

    /// The weights of the probes at `q`, walking from `cursor` (updated to where `q` is).
    pub fn lookup(&self, q: Vec3, cursor: &mut Cursor) -> Weights {
        if self.tets.is_empty() {
            return self.nearest_probe(q);
        }
        let mut t = if (cursor.tet as usize) < self.tets.len() { cursor.tet as usize } else { 0 };
        if let Some(h) = cursor.outside.filter(|&h| (h as usize) < self.hull.len()) {
            t = self.hull[h as usize].tet as usize;
        }
        // Slivers and rounding can make a walk circle; past this many steps, search.
        let limit = 64 + self.tets.len().min(4096);
        for _ in 0..limit {
            let w = self.barycentric(t, q);
            let (mut k, mut low) = (0, w[0]);
            for (j, &x) in w.iter().enumerate().skip(1) {
                if x < low {
                    k = j;
                    low = x;
                }
            }
            if low >= -1e-5 {
                *cursor = Cursor { tet: t as u32, outside: None };
                return self.inside(t, w, q);
            }
            match self.neighbors[t][k] {
                HULL => return self.outside(q, self.hull_of[t][k], cursor),
                n => t = n as usize,
            }
        }
        // The robust fallback: the tetrahedron whose weights are least negative.
        let (best, _) = (0..self.tets.len())
            .map(|t| (t, self.barycentric(t, q).into_iter().fold(f32::MAX, f32::min)))
            .fold((0, f32::MIN), |a, b| if b.1 > a.1 { b } else { a });
        let w = self.barycentric(best, q);
        if w.iter().all(|&x| x >= -1e-3) {
            *cursor = Cursor { tet: best as u32, outside: None };
            return self.inside(best, w.map(|x| x.max(0.0)), q);
        }
        self.outside(q, self.hull_of_nearest(q), cursor)
    }

    /// The weights inside tetrahedron `t` at `q`, cut where it crosses a wall (module docs).
    fn inside(&self, t: usize, w: [f32; 4], q: Vec3) -> Weights {
        let tet = self.tets[t];
        let mut w = w.map(|x| x.max(0.0));
        if let Some(plane) = self.cuts[t] {
            let side = |p: Vec3| plane.truncate().dot(p) + plane.w >= 0.0;
            let mine = side(q);
            let mut kept = w;
            for j in 0..4 {
                if side(self.positions[tet[j] as usize]) != mine {
                    kept[j] = 0.0;
                }
            }
            if kept.iter().sum::<f32>() > 0.0 {
                w = kept;
            } else if let Some(j) = (0..4).find(|&j| side(self.positions[tet[j] as usize]) == mine) {
                // q sits on its side's corner's face: that corner alone.
                w = [0.0; 4];
                w[j] = 1.0;
            }
        }
        let sum: f32 = w.iter().sum();
        let mut out = Weights::default();
        for j in 0..4 {
            if w[j] > 0.0 {
                out.probes[out.count] = (tet[j], w[j] / sum);
                out.count += 1;
            }
        }
        out
    }

    /// The hull face nearest `q`, by brute force (the walk's last resort).
    fn hull_of_nearest(&self, q: Vec3) -> u32 {
        (0..self.hull.len() as u32).map(|h| (h, self.nearest_on_face(h, q).1)).fold((0, f32::MAX), |a, b| if b.1 < a.1 { b } else { a }).0
    }

    /// Barycentric weights of the point of hull face `h` nearest `q`, and its distance².
    fn nearest_on_face(&self, h: u32, q: Vec3) -> ([f32; 3], f32) {
        let [a, b, c] = self.hull[h as usize].v.map(|v| self.positions[v as usize]);
        let w = closest_on_triangle(q, a, b, c);
        let p = a * w[0] + b * w[1] + c * w[2];
        (w, p.distance_squared(q))
    }

    /// Outside the hull: the light of the nearest hull point, by descent from face `h`.
    fn outside(&self, q: Vec3, mut h: u32, cursor: &mut Cursor) -> Weights {
        if h as usize >= self.hull.len() {
            h = self.hull_of_nearest(q);
        }
        let (mut w, mut d) = self.nearest_on_face(h, q);
        for _ in 0..self.hull.len() {
            let mut better = None;
            for &o in &self.hull[h as usize].n {
                if o == u32::MAX {
                    continue;
                }
                let (ow, od) = self.nearest_on_face(o, q);
                if od < d - 1e-12 && better.is_none_or(|(_, _, bd)| od < bd) {
                    better = Some((o, ow, od));
                }
            }
            match better {
                Some((o, ow, od)) => {
                    h = o;
                    w = ow;
                    d = od;
                }
                None => break,
            }
        }
        *cursor = Cursor { tet: self.hull[h as usize].tet, outside: Some(h) };
        let v = self.hull[h as usize].v;
        let mut out = Weights::default();
        for j in 0..3 {
            if w[j] > 0.0 {
                out.probes[out.count] = (v[j], w[j]);
                out.count += 1;
            }
        }
        out
    }

    fn nearest_probe(&self, q: Vec3) -> Weights {
        let mut out = Weights::default();
        if let Some((i, _)) = self.positions.iter().enumerate().map(|(i, p)| (i, p.distance_squared(q))).min_by(|a, b| a.1.total_cmp(&b.1))
        {
            out.probes[0] = (i as u32, 1.0);
            out.count = 1;
        }
        out
    }

    /// The size of the cell `cursor` names: the longest edge of its tetrahedron, or of its
    /// hull face while it is outside (infinite for a field without tetrahedra).
    pub fn cell_size(&self, cursor: &Cursor) -> f32 {
        let corners: &[u32] = match cursor.outside.and_then(|h| self.hull.get(h as usize)) {
            Some(face) => &face.v,
            None => match self.tets.get(cursor.tet as usize) {
                Some(t) => t,
                None => return f32::INFINITY,
            },
        };
        let mut longest = 0.0f32;
        for (i, &a) in corners.iter().enumerate() {
            for &b in &corners[i + 1..] {
                longest = longest.max(self.positions[a as usize].distance(self.positions[b as usize]));
            }
        }
        longest
    }

    /// The blended SH at `q` (walking from `cursor`).
    pub fn sh_at(&self, q: Vec3, cursor: &mut Cursor) -> Sh9 {
        let w = self.lookup(q, cursor);
        Sh9::blend(&self.sh, w.as_slice())
    }
}

/// Barycentric weights of the point of triangle (a, b, c) nearest `p` (Ericson, Real-Time
/// Collision Detection, 5.1.5).
fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> [f32; 3] {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    [1.0 - v - w, v, w]
}
