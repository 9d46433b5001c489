//! Where probes go: a grid over the static geometry's bounds ([`grid`]), plus the probes a
//! file marks (nodes whose extras say `"kiln_probe": true`, gathered by the baker).
//!
//! The grid's density: `spacing` metres between neighbours along each axis (`kiln bake
//! --probe-spacing`), with [`auto_spacing`] when none is given: the longest side over 8, so a
//! room gets 9 probes along its length; never more than [`MAX_GRID_PROBES`], past which the
//! spacing grows until the grid fits. Each axis is divided into `ceil(side / spacing)` equal
//! cells and a probe sits at each cell's centre: never on the bounds, where floors, walls and
//! ceilings usually are. Between the outer probes and the bounds, the mesh's outer cells
//! carry the hull's light outwards (`kiln_probes::field`).

use glam::{UVec3, Vec3};

/// The most probes the grid places.
pub const MAX_GRID_PROBES: usize = 32768;

/// The spacing when none is asked: the longest side of `extent` over 8 (at least 1 cm).
pub fn auto_spacing(extent: Vec3) -> f32 {
    (extent.max_element() / 8.0).max(0.01)
}

/// Probes (cells) per axis for `spacing` over `extent` (1 on a flat side).
fn counts(extent: Vec3, spacing: f32) -> UVec3 {
    extent.to_array().map(|e| if e <= 0.0 { 1 } else { ((e / spacing).ceil() as u32).max(1) }).into()
}

/// The grid over the box `lo`..`hi` at `spacing` (module docs), in x-fastest order.
pub fn grid(lo: Vec3, hi: Vec3, spacing: f32) -> Vec<Vec3> {
    let extent = (hi - lo).max(Vec3::ZERO);
    if !extent.is_finite() || spacing.is_nan() || spacing <= 0.0 {
        return Vec::new();
    }
    let mut s = spacing;
    let mut n = counts(extent, s);
    while (n.x as usize) * (n.y as usize) * (n.z as usize) > MAX_GRID_PROBES {
        s *= 1.25;
        n = counts(extent, s);
    }
    let d = extent / n.as_vec3();
    let mut out = Vec::with_capacity((n.x * n.y * n.z) as usize);
    for z in 0..n.z {
        for y in 0..n.y {
            for x in 0..n.x {
                out.push(lo + d * (Vec3::new(x as f32, y as f32, z as f32) + 0.5));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_spans_the_bounds_at_the_spacing_or_finer() {
        let g = grid(Vec3::ZERO, Vec3::new(4.0, 2.5, 1.0), 1.0);
        assert_eq!(g.len(), 4 * 3);
        assert_eq!(g[0], Vec3::new(0.5, 2.5 / 6.0, 0.5));
        assert_eq!(*g.last().unwrap(), Vec3::new(3.5, 2.5 * 5.0 / 6.0, 0.5));
        assert!(grid(Vec3::ZERO, Vec3::splat(1000.0), 0.01).len() <= MAX_GRID_PROBES);
        assert_eq!(auto_spacing(Vec3::new(16.0, 3.0, 4.0)), 2.0);
    }
}
