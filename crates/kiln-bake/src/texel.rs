//! Texel space: the conventions every lightmap module shares, which texel centres a triangle
//! owns, and which texels a triangle touches. [`crate::uv`] (laying out and checking
//! TEXCOORD_1) and [`crate::raster`] (turning texels into surface points) both build on this
//! module; `raster` also takes `uv`'s [`crate::uv::Layout`], and `uv` needs nothing of
//! `raster`.
//!
//! Its types and functions are the crate's own; the module is public for the conventions
//! below, which every TEXCOORD_1 kiln writes or accepts follows.
//!
//! # Texel convention
//!
//! * a layout is `width` x `height` texels; texel `(x, y)` covers the closed square
//!   `u in [x/w, (x+1)/w]`, `v in [y/h, (y+1)/h]`;
//! * `v = 0` is row 0, the top row of the image, as glTF UVs address images; rows are stored
//!   top to bottom (row-major, row 0 first);
//! * "texel space" is `(u * w, v * h)`: one unit per texel, texel centres at half-integers
//!   `(x + 0.5, y + 0.5)`.
//!
//! # Owning texel centres
//!
//! A texel centre (or any sample point) belongs to a triangle when it is strictly inside, or
//! on an edge that the triangle "owns" under a top-left style rule (`UvTriangle::covers`).
//! Two triangles that share an edge never both own a point on it, so "a texel centre covered
//! by two triangles" means a real overlap.
//!
//! # Touching texels
//!
//! Rasterisation is conservative: a triangle touches every texel whose closed square its
//! closed UV footprint meets, edges and corners included (`UvTriangle::touched_texels`), so
//! that bilinear filtering at chart borders never reads a texel that nothing lit.

use glam::{DVec2, Vec2};

/// A UV coordinate in texel space (see the module docs), in f64 so that the edge tests are
/// exact enough for the shared-edge rule.
pub(crate) fn texel_space(uv: Vec2, width: u32, height: u32) -> DVec2 {
    uv.as_dvec2() * DVec2::new(f64::from(width), f64::from(height))
}

/// One texel centre claimed by two triangles (`first` claimed it first).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Overlap {
    pub first: u32,
    pub second: u32,
    pub x: u32,
    pub y: u32,
}

/// Texel centres that two triangles of `uv` own at `width` x `height`, at most `limit`.
///
/// Centres are owned under the shared-edge rule of [`UvTriangle::covers`], so neighbours
/// that only share an edge or a vertex never show up here. Degenerate triangles own nothing.
pub(crate) fn centre_overlaps(uv: &[Vec2], indices: &[u32], width: u32, height: u32, limit: usize) -> Vec<Overlap> {
    let mut found = Vec::new();
    if limit == 0 || width == 0 || height == 0 {
        return found;
    }
    let mut owner = vec![u32::MAX; width as usize * height as usize];
    for (t, idx) in indices.chunks_exact(3).enumerate() {
        if idx.iter().any(|&i| i as usize >= uv.len()) {
            continue;
        }
        let Some(tri) = UvTriangle::new([0, 1, 2].map(|k| texel_space(uv[idx[k] as usize], width, height))) else { continue };
        // Centres x + 0.5 within the bounding box.
        let range = |lo: f64, hi: f64, n: u32| {
            let a = (lo - 0.5).ceil().max(0.0);
            let b = (hi - 0.5).floor().min(f64::from(n) - 1.0);
            (a <= b).then_some((a as u32, b as u32))
        };
        let (Some((x0, x1)), Some((y0, y1))) = (range(tri.min.x, tri.max.x, width), range(tri.min.y, tri.max.y, height)) else {
            continue;
        };
        for y in y0..=y1 {
            for x in x0..=x1 {
                if !tri.covers(DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5)) {
                    continue;
                }
                let o = &mut owner[y as usize * width as usize + x as usize];
                if *o == u32::MAX {
                    *o = t as u32;
                } else {
                    found.push(Overlap { first: *o, second: t as u32, x, y });
                    if found.len() >= limit {
                        return found;
                    }
                }
            }
        }
    }
    found
}

/// The signed edge function of `p` against the edge `a -> b` (twice the area of `a, b, p`,
/// positive to the left). Evaluated with the endpoints in a fixed order, so the two
/// triangles sharing an edge get exactly opposite values and agree on which side a point is.
fn edge(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    if (a.x, a.y) <= (b.x, b.y) {
        (b - a).perp_dot(p - a)
    } else {
        -(a - b).perp_dot(p - b)
    }
}

/// Whether a triangle owns points exactly on its edge `a -> b` (inside to the left). For
/// the same edge walked the other way the answer flips, so exactly one of two neighbours
/// owns it. This equals nudging the point by `(-1, -e)` for an infinitesimal `e`, which
/// also settles shared vertices: exactly one triangle of a fan owns its centre.
fn owns(a: DVec2, b: DVec2) -> bool {
    let d = b - a;
    d.y > 0.0 || (d.y == 0.0 && d.x < 0.0)
}

/// A triangle in texel space, its corners reordered so that its inside is to the left of
/// every edge (positive `edge` values).
#[derive(Clone, Copy, Debug)]
pub(crate) struct UvTriangle {
    v: [DVec2; 3],
    /// `v[k]` is corner `corner[k]` of the primitive's triangle.
    corner: [usize; 3],
    /// `edge(v[0], v[1], v[2])`: twice the area, > 0.
    area2: f64,
    pub min: DVec2,
    pub max: DVec2,
}

/// Slack for the conservative touch test, in texels: float noise must not drop a texel a
/// triangle only grazes (an extra grazed texel costs nothing but one sample).
const TOUCH_SLACK: f64 = 1e-9;

impl UvTriangle {
    /// `None` for a triangle with no area (or a non-finite corner).
    pub(crate) fn new(v: [DVec2; 3]) -> Option<Self> {
        if !v.iter().all(|p| p.is_finite()) {
            return None;
        }
        let area2 = edge(v[0], v[1], v[2]);
        let (v, corner, area2) = if area2 > 0.0 {
            (v, [0, 1, 2], area2)
        } else if area2 < 0.0 {
            // Mirrored in UV: walk it the other way. The orientation test is the edge
            // function itself, so it agrees with `covers`.
            ([v[0], v[2], v[1]], [0, 2, 1], edge(v[0], v[2], v[1]))
        } else {
            return None;
        };
        if area2 <= 0.0 || area2.is_nan() {
            return None;
        }
        let min = v[0].min(v[1]).min(v[2]);
        let max = v[0].max(v[1]).max(v[2]);
        Some(Self { v, corner, area2, min, max })
    }

    fn edges(&self) -> [(DVec2, DVec2); 3] {
        [(self.v[0], self.v[1]), (self.v[1], self.v[2]), (self.v[2], self.v[0])]
    }

    /// Whether the triangle owns point `p`: strictly inside, or on an edge it owns.
    pub(crate) fn covers(&self, p: DVec2) -> bool {
        self.edges().iter().all(|&(a, b)| {
            let e = edge(a, b, p);
            e > 0.0 || (e == 0.0 && owns(a, b))
        })
    }

    /// The texels `(x, y)` of a `w` x `h` layout whose closed squares the triangle meets
    /// (conservatively: float noise never drops a grazed texel), row by row, left to right.
    pub(crate) fn touched_texels(self, w: u32, h: u32) -> impl Iterator<Item = (u32, u32)> {
        self.touched_range(w, h).into_iter().flat_map(move |(x0, x1, y0, y1)| {
            (y0..=y1).flat_map(move |y| (x0..=x1).map(move |x| (x, y))).filter(move |&(x, y)| self.touches_texel(x, y))
        })
    }

    /// Texels whose closed squares the bounding box touches, clipped to the layout.
    fn touched_range(&self, w: u32, h: u32) -> Option<(u32, u32, u32, u32)> {
        // Texel x touches [min, max] when x <= max and x + 1 >= min.
        let range = |lo: f64, hi: f64, n: u32| {
            let a = (lo - TOUCH_SLACK).ceil() - 1.0;
            let a = a.max(0.0);
            let b = (hi + TOUCH_SLACK).floor().min(f64::from(n) - 1.0);
            (a <= b).then_some((a as u32, b as u32))
        };
        let (x0, x1) = range(self.min.x, self.max.x, w)?;
        let (y0, y1) = range(self.min.y, self.max.y, h)?;
        Some((x0, x1, y0, y1))
    }

    /// Whether the triangle and the closed square of texel `(x, y)` meet (separating axes:
    /// the square's two and the triangle's three edge normals).
    fn touches_texel(&self, x: u32, y: u32) -> bool {
        let lo = DVec2::new(f64::from(x), f64::from(y));
        let hi = lo + 1.0;
        if self.max.x < lo.x - TOUCH_SLACK
            || self.min.x > hi.x + TOUCH_SLACK
            || self.max.y < lo.y - TOUCH_SLACK
            || self.min.y > hi.y + TOUCH_SLACK
        {
            return false;
        }
        let square = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
        self.edges().iter().all(|&(a, b)| {
            // Separated when every corner is outside this edge (distance below -slack).
            let slack = TOUCH_SLACK * (b - a).length();
            square.iter().any(|&c| edge(a, b, c) >= -slack)
        })
    }

    /// The centroid, in texel space.
    pub(crate) fn centroid(&self) -> DVec2 {
        (self.v[0] + self.v[1] + self.v[2]) / 3.0
    }

    /// Barycentric weights of `p` in the primitive's corner order, clamped to the triangle
    /// (points found by clipping may sit a rounding error outside).
    pub(crate) fn barycentric(&self, p: DVec2) -> [f64; 3] {
        let l = [
            edge(self.v[1], self.v[2], p) / self.area2,
            edge(self.v[2], self.v[0], p) / self.area2,
            edge(self.v[0], self.v[1], p) / self.area2,
        ]
        .map(|x| x.max(0.0));
        let sum = l[0] + l[1] + l[2];
        let l = if sum > 0.0 { l.map(|x| x / sum) } else { [1.0 / 3.0; 3] };
        let mut out = [0.0; 3];
        for k in 0..3 {
            out[self.corner[k]] = l[k];
        }
        out
    }

    /// The point of the triangle inside the closed square of texel `(x, y)` nearest the
    /// texel centre; the triangle's point nearest the centre if clipping finds nothing (a
    /// graze within rounding error).
    pub(crate) fn closest_in_texel(&self, x: u32, y: u32) -> DVec2 {
        let lo = DVec2::new(f64::from(x), f64::from(y));
        let hi = lo + 1.0;
        let centre = lo + 0.5;
        // Sutherland-Hodgman against the square's four sides, keeping points on them.
        let mut poly: Vec<DVec2> = self.v.to_vec();
        let sides: [&dyn Fn(DVec2) -> f64; 4] =
            [&|p: DVec2| p.x - lo.x, &|p: DVec2| hi.x - p.x, &|p: DVec2| p.y - lo.y, &|p: DVec2| hi.y - p.y];
        for inside in sides {
            if poly.is_empty() {
                break;
            }
            let mut out = Vec::with_capacity(poly.len() + 1);
            for i in 0..poly.len() {
                let (prev, cur) = (poly[(i + poly.len() - 1) % poly.len()], poly[i]);
                let (dp, dc) = (inside(prev), inside(cur));
                if (dp >= 0.0) != (dc >= 0.0) {
                    out.push(prev + (cur - prev) * (dp / (dp - dc)));
                }
                if dc >= 0.0 {
                    out.push(cur);
                }
            }
            poly = out;
        }
        if poly.is_empty() {
            poly = self.v.to_vec();
        }
        closest_on_polygon(&poly, centre)
    }
}

/// The point of a convex polygon (counter-clockwise in `edge`'s sense, possibly degenerate)
/// nearest `p`.
fn closest_on_polygon(poly: &[DVec2], p: DVec2) -> DVec2 {
    let n = poly.len();
    if n >= 3 && (0..n).all(|i| (poly[(i + 1) % n] - poly[i]).perp_dot(p - poly[i]) >= 0.0) {
        return p;
    }
    let mut best = poly[0];
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let d = b - a;
        let len2 = d.length_squared();
        let t = if len2 > 0.0 { ((p - a).dot(d) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let q = a + d * t;
        if q.distance_squared(p) < best.distance_squared(p) {
            best = q;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fan_centre_and_shared_edges_are_owned_once() {
        // Eight triangles around (4.5, 4.5), edges through texel centres: every centre inside
        // the fan's square is owned by exactly one triangle.
        let c = DVec2::new(4.5, 4.5);
        let ring: Vec<DVec2> = (0..8)
            .map(|k| {
                let a = k as f64 * std::f64::consts::FRAC_PI_4;
                c + DVec2::new(a.cos(), a.sin()).round() * 3.0
            })
            .collect();
        let tris: Vec<UvTriangle> = (0..8).map(|k| UvTriangle::new([c, ring[k], ring[(k + 1) % 8]]).unwrap()).collect();
        for y in 2..7 {
            for x in 2..7 {
                let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let owners = tris.iter().filter(|t| t.covers(q)).count();
                assert_eq!(owners, 1, "centre {q} owned {owners} times");
            }
        }
        // Mirrored corner order changes nothing.
        let flipped: Vec<UvTriangle> = (0..8).map(|k| UvTriangle::new([c, ring[(k + 1) % 8], ring[k]]).unwrap()).collect();
        assert_eq!(flipped.iter().filter(|t| t.covers(c)).count(), 1);
        assert!(UvTriangle::new([c, c, ring[0]]).is_none());
    }

    #[test]
    fn overlaps_are_found() {
        let uv = [Vec2::new(0.1, 0.1), Vec2::new(0.9, 0.1), Vec2::new(0.1, 0.9)];
        assert!(centre_overlaps(&uv, &[0, 1, 2], 8, 8, 10).is_empty());
        let o = centre_overlaps(&uv, &[0, 1, 2, 0, 2, 1], 8, 8, 1);
        assert_eq!(o.len(), 1);
        assert_eq!((o[0].first, o[0].second), (0, 1));
    }
}
