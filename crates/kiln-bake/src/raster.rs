//! Texels to surface points: which parts of a primitive each lightmap texel shows.
//!
//! Texel space, centre ownership and the conservative touch test are [`crate::texel`]'s:
//! every texel that a triangle's UV footprint touches (edges and corners included) gets at
//! least one sample of that triangle, so that bilinear filtering at chart borders never
//! reads a texel that nothing lit.

use crate::texel::{texel_space, UvTriangle};
use crate::uv::Layout;
use glam::{DVec2, Vec3};

/// A point of the surface that a texel shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceSample {
    /// Mesh space.
    pub position: Vec3,
    /// Mesh space, unit length (the interpolated vertex normal).
    pub normal: Vec3,
    /// Index of the triangle in the primitive (`indices[3 * triangle..][..3]`).
    pub triangle: u32,
    /// Which primitive of a mesh's composed raster the triangle is in (0 for one primitive's
    /// raster).
    pub primitive: u32,
    /// Weights of the triangle's three corners, in index order; they sum to 1.
    pub barycentric: Vec3,
    /// This sample's share of its texel; a texel's weights sum to 1.
    pub weight: f32,
}

/// Per texel of the layout (row-major, row 0 = v in [0, 1/h]), the surface points it covers,
/// weights summing to 1 (empty where no triangle touches the texel).
#[derive(Clone, Debug, Default)]
pub struct TexelSamples {
    /// Layout width in texels.
    pub width: u32,
    /// Layout height in texels.
    pub height: u32,
    /// `width * height` texels, row-major.
    pub texels: Vec<Vec<SurfaceSample>>,
}

impl TexelSamples {
    /// The samples of texel `(x, y)`.
    pub fn at(&self, x: u32, y: u32) -> &[SurfaceSample] {
        &self.texels[y as usize * self.width as usize + x as usize]
    }
}

/// Samples every texel of `layout` that its triangles touch.
///
/// Each touched texel is sampled on a `supersample` x `supersample` grid (at least 1, so
/// the texel centre); grid points a triangle owns (inside, or on an edge it owns, so a point
/// on a shared edge counts once) become samples. A triangle that touches the texel but owns
/// none of its grid points contributes one sample instead: its point closest to the texel
/// centre among those inside the texel, moved a quarter of a grid step towards the
/// triangle's centroid (off its edge). Each sample counts as one, and every texel's
/// weights are then normalised to sum to 1, so triangles share a texel by how much of it
/// they cover.
///
/// Triangles with zero UV area (and UVs outside the layout) give no samples. Cost:
/// O(triangles x their footprint in texels x supersample^2).
pub fn rasterize_texels(layout: &Layout, supersample: u32) -> TexelSamples {
    let (w, h) = (layout.width, layout.height);
    let mut texels = vec![Vec::new(); w as usize * h as usize];
    let p = &layout.primitive;
    let Some(uv) = p.uv1.as_deref() else { return TexelSamples { width: w, height: h, texels } };
    let s = supersample.max(1);
    let step = 1.0 / f64::from(s);
    for (t, idx) in p.indices.chunks_exact(3).enumerate() {
        let idx = [idx[0] as usize, idx[1] as usize, idx[2] as usize];
        if idx.iter().any(|&i| i >= uv.len() || i >= p.positions.len()) {
            continue;
        }
        let Some(tri) = UvTriangle::new(idx.map(|i| texel_space(uv[i], w, h))) else { continue };
        let surface = Surface::new(p, idx);
        for (x, y) in tri.touched_texels(w, h) {
            let cell = &mut texels[y as usize * w as usize + x as usize];
            let before = cell.len();
            let corner = DVec2::new(f64::from(x), f64::from(y));
            for j in 0..s {
                for i in 0..s {
                    let q = corner + DVec2::new((f64::from(i) + 0.5) * step, (f64::from(j) + 0.5) * step);
                    if tri.covers(q) {
                        cell.push(surface.sample(t as u32, tri.barycentric(q)));
                    }
                }
            }
            if cell.len() == before {
                // Touching but owning no grid point: one sample where it is nearest, moved a
                // quarter of a grid step into the triangle. Such a point lies on the
                // triangle's edge, often on an inner corner's line (a wall's foot on the
                // floor), where its rays would start on the other surface's plane and whether
                // they hit it would be down to rounding: a dark or bright texel that bilinear
                // lookups show as a line along the corner.
                let q = tri.closest_in_texel(x, y);
                let b = tri.barycentric(q);
                let centroid = tri.centroid();
                let len = (centroid - q).length();
                let d = if len > 0.0 { (0.25 * step / len).min(0.5) } else { 0.0 };
                cell.push(surface.sample(t as u32, b.map(|b| b * (1.0 - d) + d / 3.0)));
            }
        }
    }
    // Every sample counts as one: normalising is dividing by the count.
    for cell in &mut texels {
        let weight = 1.0 / cell.len().max(1) as f32;
        for sample in cell.iter_mut() {
            sample.weight = weight;
        }
    }
    TexelSamples { width: w, height: h, texels }
}

/// A triangle's vertex data, for turning barycentric weights into surface samples.
struct Surface {
    positions: [Vec3; 3],
    normals: [Vec3; 3],
    face: Vec3,
}

impl Surface {
    fn new(p: &kiln_scene::Primitive, idx: [usize; 3]) -> Self {
        let positions = idx.map(|i| p.positions[i]);
        let face = (positions[1] - positions[0]).cross(positions[2] - positions[0]).normalize_or(Vec3::Z);
        // Without usable vertex normals the face normal stands in.
        let normals = if p.normals.len() == p.positions.len() { idx.map(|i| p.normals[i]) } else { [face; 3] };
        Self { positions, normals, face }
    }

    fn sample(&self, triangle: u32, b: [f64; 3]) -> SurfaceSample {
        let b = Vec3::new(b[0] as f32, b[1] as f32, b[2] as f32);
        let position = self.positions[0] * b.x + self.positions[1] * b.y + self.positions[2] * b.z;
        let normal = (self.normals[0] * b.x + self.normals[1] * b.y + self.normals[2] * b.z).normalize_or(self.face);
        SurfaceSample { position, normal, triangle, primitive: 0, barycentric: b, weight: 1.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uv::lightmap_layout;
    use glam::Vec2;
    use kiln_scene::procedural::{box_primitive, plane_primitive};
    use kiln_scene::Primitive;

    /// A layout of one triangle given in texel coordinates, on a `w` x `h` lightmap.
    fn one_triangle(texels: [Vec2; 3], w: u32, h: u32) -> Layout {
        let size = Vec2::new(w as f32, h as f32);
        let primitive = Primitive {
            positions: texels.iter().map(|t| Vec3::new(t.x, 1.0, t.y)).collect(),
            normals: vec![Vec3::Y; 3],
            uv1: Some(texels.iter().map(|t| *t / size).collect()),
            indices: vec![0, 1, 2],
            ..Default::default()
        };
        Layout { primitive, width: w, height: h, generated: false }
    }

    /// Independent point-in-triangle test (closed), by barycentric signs.
    fn inside_closed(t: [DVec2; 3], p: DVec2) -> bool {
        let d = |a: DVec2, b: DVec2| (b - a).perp_dot(p - a);
        let (e0, e1, e2) = (d(t[0], t[1]), d(t[1], t[2]), d(t[2], t[0]));
        (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) || (e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0)
    }

    fn texel_corners(layout: &Layout, t: usize) -> [DVec2; 3] {
        let p = &layout.primitive;
        let uv = p.uv1.as_ref().unwrap();
        [0, 1, 2].map(|k| texel_space(uv[p.indices[3 * t + k] as usize], layout.width, layout.height))
    }

    fn box_layout() -> Layout {
        lightmap_layout(&box_primitive(Vec3::new(1.0, 0.5, 0.25), None), 12.0, 2, 1024)
    }

    #[test]
    fn texels_with_a_covered_centre_have_samples() {
        let layout = box_layout();
        let samples = rasterize_texels(&layout, 1);
        let mut checked = 0;
        for t in 0..layout.primitive.triangle_count() {
            let c = texel_corners(&layout, t);
            for y in 0..layout.height {
                for x in 0..layout.width {
                    if inside_closed(c, DVec2::new(x as f64 + 0.5, y as f64 + 0.5)) {
                        let s = samples.at(x, y);
                        assert!(s.iter().any(|s| s.triangle as usize == t), "texel ({x}, {y}) lacks triangle {t}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 500);
        // And the padding stays empty.
        assert!(samples.texels.iter().filter(|s| s.is_empty()).count() > 0);
        assert!(samples.at(0, 0).is_empty());
    }

    #[test]
    fn conservative_coverage_catches_slivers_and_grazing_corners() {
        // A sliver between y = 0.2 and 0.35: no texel centre (y = 0.5) inside, yet it
        // crosses texels 0..=7 of row 0.
        let layout = one_triangle([Vec2::new(0.1, 0.2), Vec2::new(7.9, 0.3), Vec2::new(7.9, 0.35)], 8, 8);
        for s in [1, 2, 4] {
            let samples = rasterize_texels(&layout, s);
            for x in 0..8 {
                let cell = samples.at(x, 0);
                assert!(!cell.is_empty(), "texel ({x}, 0) missed at supersample {s}");
                for sample in cell {
                    // The sample lies in the texel (closest point inside it, then a quarter
                    // grid step off the edge) and on the sliver.
                    let uv = Vec2::new(sample.position.x, sample.position.z);
                    let off = 0.25 / s as f32 + 1e-4;
                    assert!(uv.x >= x as f32 - off && uv.x <= x as f32 + 1.0 + off, "{uv} outside texel {x}");
                    assert!((0.2 - 1e-4..=0.35 + 1e-4).contains(&uv.y), "{uv}");
                }
            }
            for y in 1..8 {
                for x in 0..8 {
                    assert!(samples.at(x, y).is_empty());
                }
            }
        }
        // A triangle whose corner sits exactly on the corner of texel (1, 1): that texel
        // touches it in that single point, its neighbours (2, 1) and (1, 2) along an edge.
        let layout = one_triangle([Vec2::new(2.0, 2.0), Vec2::new(5.0, 2.0), Vec2::new(2.0, 5.0)], 8, 8);
        let samples = rasterize_texels(&layout, 2);
        for (x, y, want) in [(1, 1, Vec3::new(2.0, 1.0, 2.0)), (2, 1, Vec3::new(2.5, 1.0, 2.0)), (1, 2, Vec3::new(2.0, 1.0, 2.5))] {
            let cell = samples.at(x, y);
            assert_eq!(cell.len(), 1, "texel ({x}, {y})");
            // The point of the triangle in the texel nearest its centre, moved up to a quarter
            // grid step (0.125 texel) towards the centroid (3, 3): into the triangle, off its
            // edge.
            let p = cell[0].position;
            let moved = p - want;
            assert!(moved.length() > 0.05 && moved.length() <= 0.125 + 1e-5, "{p:?}");
            assert!(moved.normalize().dot((Vec3::new(3.0, 1.0, 3.0) - want).normalize()) > 0.999, "{p:?}");
            assert!(p.x > 2.0 && p.z > 2.0, "{p:?} on the triangle's edge");
        }
        assert!(samples.at(0, 0).is_empty() && samples.at(0, 1).is_empty());
        // An edge lying exactly on the texel line x = 5 touches column 5 too.
        let layout = one_triangle([Vec2::new(2.0, 2.5), Vec2::new(5.0, 2.5), Vec2::new(5.0, 6.5)], 8, 8);
        let samples = rasterize_texels(&layout, 1);
        assert!(!samples.at(5, 4).is_empty());
        assert!(samples.at(6, 4).is_empty());
    }

    #[test]
    fn samples_lie_on_their_triangle() {
        let layout = box_layout();
        let p = &layout.primitive;
        let samples = rasterize_texels(&layout, 3);
        let mut n = 0;
        for s in samples.texels.iter().flatten() {
            let t = s.triangle as usize;
            let [a, b, c] = [0, 1, 2].map(|k| p.positions[p.indices[3 * t + k] as usize]);
            let normal = (b - a).cross(c - a).normalize();
            assert!((s.position - a).dot(normal).abs() < 1e-5, "off the plane");
            // Inside: independent barycentrics from the position.
            let bary = |p: Vec3| {
                let area = (b - a).cross(c - a).dot(normal);
                Vec3::new((c - b).cross(p - b).dot(normal), (a - c).cross(p - c).dot(normal), (b - a).cross(p - a).dot(normal)) / area
            };
            let l = bary(s.position);
            assert!(l.min_element() > -1e-5, "outside its triangle: {l}");
            assert!((l - s.barycentric).abs().max_element() < 1e-4);
            assert!((s.barycentric.element_sum() - 1.0).abs() < 1e-5);
            assert!((s.normal.length() - 1.0).abs() < 1e-5 && s.normal.dot(normal) > 0.999);
            n += 1;
        }
        assert!(n > 1000);
    }

    #[test]
    fn weights_sum_to_one() {
        for layout in [box_layout(), lightmap_layout(&plane_primitive(2.0, 3, None), 9.0, 1, 256)] {
            for s in [1, 2, 4] {
                let samples = rasterize_texels(&layout, s);
                assert_eq!(samples.texels.len(), (layout.width * layout.height) as usize);
                for cell in samples.texels.iter().filter(|c| !c.is_empty()) {
                    let sum: f32 = cell.iter().map(|s| s.weight).sum();
                    assert!((sum - 1.0).abs() < 1e-5, "weights sum to {sum}");
                }
            }
        }
    }

    #[test]
    fn supersample_4_gives_16_sub_samples_on_interior_texels() {
        let layout = one_triangle([Vec2::new(0.5, 0.5), Vec2::new(15.5, 0.5), Vec2::new(0.5, 15.5)], 16, 16);
        let c = texel_corners(&layout, 0);
        let samples = rasterize_texels(&layout, 4);
        let mut interior = 0;
        for y in 0..16u32 {
            for x in 0..16u32 {
                let corners = [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(i, j)| DVec2::new(f64::from(x + i), f64::from(y + j)));
                if !corners.iter().all(|&q| inside_closed(c, q)) {
                    continue;
                }
                let cell = samples.at(x, y);
                assert_eq!(cell.len(), 16, "texel ({x}, {y})");
                assert!(cell.iter().all(|s| (s.weight - 1.0 / 16.0).abs() < 1e-7));
                // Sixteen distinct points on a 4 x 4 grid, a quarter texel apart.
                let mut xs: Vec<i64> = cell.iter().map(|s| ((s.position.x - x as f32) * 8.0).round() as i64).collect();
                xs.sort();
                xs.dedup();
                assert_eq!(xs, vec![1, 3, 5, 7]);
                interior += 1;
            }
        }
        assert!(interior > 50);
        // A texel the hypotenuse cuts gets fewer grid samples, all from the triangle.
        let cut = samples.at(8, 7);
        assert!(!cut.is_empty() && cut.len() < 16, "{}", cut.len());
    }

    #[test]
    fn a_shared_edge_splits_sub_samples_between_its_triangles() {
        // A quad of two triangles whose diagonal runs through sub-sample points: each texel it
        // crosses still has exactly 16 grid samples in total (none counted twice).
        let mut layout = one_triangle([Vec2::new(1.0, 1.0), Vec2::new(7.0, 1.0), Vec2::new(7.0, 7.0)], 8, 8);
        let p = &mut layout.primitive;
        p.positions.push(Vec3::new(1.0, 1.0, 7.0));
        p.normals.push(Vec3::Y);
        p.uv1.as_mut().unwrap().push(Vec2::new(1.0, 7.0) / 8.0);
        p.indices.extend_from_slice(&[0, 2, 3]);
        let samples = rasterize_texels(&layout, 4);
        for k in 2..6 {
            // Diagonal texel (k, k): both triangles own grid points in it.
            let cell = samples.at(k, k);
            assert_eq!(cell.len(), 16, "texel ({k}, {k})");
            assert!(cell.iter().any(|s| s.triangle == 0) && cell.iter().any(|s| s.triangle == 1));
        }
    }
}
