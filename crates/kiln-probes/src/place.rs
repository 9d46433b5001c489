//! Where probes go: a grid over the static geometry's bounds ([`grid`]), plus the probes a
//! file marks (nodes whose extras say `"kiln_probe": true`, gathered by the baker).
//!
//! The grid's density: `spacing` metres between neighbours along each axis (`kiln bake
//! --probe-spacing`), with [`auto_spacing`] when none is given: the longest side over 8, so a
//! room gets 9 probes along its length; never more than [`MAX_GRID_PROBES`], past which the
//! spacing grows until the grid fits. Each axis is divided evenly from the bounds' minimum to
//! their maximum, so the grid's outer probes lie on the bounds and the mesh covers them all.

use glam::{UVec3, Vec3};

/// The most probes the grid places.
pub const MAX_GRID_PROBES: usize = 32768;

/// The spacing when none is asked: the longest side of `extent` over 8 (at least 1 cm).
pub fn auto_spacing(extent: Vec3) -> f32 {
    (extent.max_element() / 8.0).max(0.01)
}

/// Probes per axis for `spacing` over `extent` (at least 2 on a side that has length, 1 on a
/// flat one).
fn counts(extent: Vec3, spacing: f32) -> UVec3 {
    extent.to_array().map(|e| if e <= 0.0 { 1 } else { ((e / spacing).ceil() as u32).max(1) + 1 }).into()
}

/// The grid over the box `lo`..`hi` at `spacing` (module docs), in x-fastest order.
pub fn grid(lo: Vec3, hi: Vec3, spacing: f32) -> Vec<Vec3> {
    let extent = (hi - lo).max(Vec3::ZERO);
    if !extent.is_finite() || !(spacing > 0.0) {
        return Vec::new();
    }
    let mut s = spacing;
    let mut n = counts(extent, s);
    while (n.x as usize) * (n.y as usize) * (n.z as usize) > MAX_GRID_PROBES {
        s *= 1.25;
        n = counts(extent, s);
    }
    let step = |axis: usize| if n[axis] > 1 { extent[axis] / (n[axis] - 1) as f32 } else { 0.0 };
    let d = Vec3::new(step(0), step(1), step(2));
    let mut out = Vec::with_capacity((n.x * n.y * n.z) as usize);
    for z in 0..n.z {
        for y in 0..n.y {
            for x in 0..n.x {
                out.push(lo + d * Vec3::new(x as f32, y as f32, z as f32));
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
        assert_eq!(g.len(), 5 * 4 * 2);
        assert_eq!(g[0], Vec3::ZERO);
        assert_eq!(*g.last().unwrap(), Vec3::new(4.0, 2.5, 1.0));
        assert!((g[5 * 1].y - 2.5 / 3.0).abs() < 1e-6);
        assert!(grid(Vec3::ZERO, Vec3::splat(1000.0), 0.01).len() <= MAX_GRID_PROBES);
        assert_eq!(auto_spacing(Vec3::new(16.0, 3.0, 4.0)), 2.0);
    }
}
