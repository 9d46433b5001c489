//! Where a lightmapped primitive's texel centres lie on its surface: the walk the bake tests
//! share to compare a baked texel with a closed form or an oracle at the same point.

use glam::{Vec2, Vec3, Vec4};

/// One texel of a page whose centre lies on a primitive's chart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexelOnSurface {
    /// The texel's column on the page.
    pub x: u32,
    /// Its row.
    pub y: u32,
    /// The primitive's triangle (vertex indices) that holds the centre.
    pub triangle: [u32; 3],
    /// The centre's barycentric weights in that triangle.
    pub weights: Vec3,
}

impl TexelOnSurface {
    /// A per-vertex value (position, normal) interpolated at the texel's centre.
    pub fn at(&self, values: &[Vec3]) -> Vec3 {
        let [a, b, c] = self.triangle.map(|i| values[i as usize]);
        a * self.weights.x + b * self.weights.y + c * self.weights.z
    }

    /// The triangle's face normal from `positions` (unnormalised, in the mesh's winding).
    pub fn face(&self, positions: &[Vec3]) -> Vec3 {
        let [a, b, c] = self.triangle.map(|i| positions[i as usize]);
        (b - a).cross(c - a)
    }
}

/// The texels of a page of `page` (width, height) texels whose centres lie on a triangle of
/// the primitive with lightmap UVs `uv1` and `indices`, placed on the page by `scale_offset`
/// (page uv = uv1 * (x, y) + (z, w), as kiln writes an instance's placement), row by row. A
/// centre on an edge two triangles share counts once, for the first of them.
pub fn texel_centres(uv1: &[Vec2], indices: &[u32], page: (u32, u32), scale_offset: Vec4) -> Vec<TexelOnSurface> {
    let (pw, ph) = page;
    let (scale, offset) = (Vec2::new(scale_offset.x, scale_offset.y), Vec2::new(scale_offset.z, scale_offset.w));
    let (lo, hi) = uv1.iter().fold((Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)), |(lo, hi), &uv| {
        let p = uv * scale + offset;
        (lo.min(p), hi.max(p))
    });
    if uv1.is_empty() || pw == 0 || ph == 0 {
        return Vec::new();
    }
    // Only texels whose centres can lie inside the chart's bounds (a texel to spare).
    let span = |lo: f32, hi: f32, n: u32| {
        let first = (lo * n as f32 - 0.5).floor().max(0.0) as u32;
        let end = ((hi * n as f32 - 0.5).ceil() + 1.0).clamp(0.0, n as f32) as u32;
        first.min(end)..end
    };
    let mut out = Vec::new();
    for y in span(lo.y, hi.y, ph) {
        for x in span(lo.x, hi.x, pw) {
            let page_uv = Vec2::new((x as f32 + 0.5) / pw as f32, (y as f32 + 0.5) / ph as f32);
            let uv = (page_uv - offset) / scale;
            for t in indices.chunks_exact(3) {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| uv1[i as usize]);
                let d = (b - a).perp_dot(c - a);
                if d.abs() < 1e-12 {
                    continue;
                }
                let l1 = (uv - a).perp_dot(c - a) / d;
                let l2 = (b - a).perp_dot(uv - a) / d;
                let l0 = 1.0 - l1 - l2;
                if l0 >= 0.0 && l1 >= 0.0 && l2 >= 0.0 {
                    out.push(TexelOnSurface { x, y, triangle: [t[0], t[1], t[2]], weights: Vec3::new(l0, l1, l2) });
                    break;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quad_filling_a_quarter_of_the_page_holds_its_texels_once_each() {
        let uv1 = [Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
        let indices = [0, 1, 2, 0, 2, 3];
        // The quad covers texels 4..8 x 0..4 of an 8x8 page.
        let texels = texel_centres(&uv1, &indices, (8, 8), Vec4::new(0.5, 0.5, 0.5, 0.0));
        assert_eq!(texels.len(), 16);
        assert!(texels.iter().all(|t| (4..8).contains(&t.x) && t.y < 4));
        let positions = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        let first = texels[0];
        assert_eq!((first.x, first.y), (4, 0));
        assert!((first.at(&positions) - Vec3::new(0.125, 0.125, 0.0)).length() < 1e-6);
        assert!(first.face(&positions).z > 0.0);
    }
}
