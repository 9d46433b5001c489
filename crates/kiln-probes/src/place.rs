//! Where probes go: a grid over the static geometry's bounds, refined near geometry
//! ([`refined_grid`]), plus the probes a file marks (nodes whose extras say `"kiln_probe":
//! true`, gathered by the baker).
//!
//! The grid's density: `spacing` metres between neighbours along each axis (`kiln bake
//! --probe-spacing`), with [`auto_spacing`] when none is given: the longest side over 8, so a
//! room gets 9 probes along its length; never more than [`MAX_GRID_PROBES`], past which the
//! spacing grows until the grid fits. Each axis is divided into `ceil(side / spacing)` equal
//! cells and a probe sits at each cell's centre: never on the bounds, where floors, walls and
//! ceilings usually are. Between the outer probes and the bounds, the mesh's outer cells
//! carry the hull's light outwards (`kiln_probes::field`).
//!
//! **Refined near geometry.** A cell that a static triangle meets (an exact triangle-box
//! overlap test, the box closed) is split into its 8 octants; an octant is split again where
//! one of those triangles comes within half the octant's side of it (meets its box grown by
//! that much all round), [`REFINE_LEVELS`] levels in all, and each piece that is not split
//! holds a probe at its centre. So probes stand at the full spacing in open space, at half of
//! it in the cells that hold a surface, and at a quarter of it in the layer nearest the
//! surface (within about a quarter of the spacing of it): light changes fastest there
//! (contact shadows, the bounce from a near wall or floor), and dynamic objects most often
//! stand there. Refinement stops a level early where the probes would pass
//! [`MAX_GRID_PROBES`].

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

/// The cells over `extent` at `spacing` or coarser (module docs): per axis, their count and
/// their side; `None` for an empty or non-finite box or spacing.
fn cells(extent: Vec3, spacing: f32) -> Option<(UVec3, Vec3)> {
    if !extent.is_finite() || spacing.is_nan() || spacing <= 0.0 {
        return None;
    }
    let mut s = spacing;
    let mut n = counts(extent, s);
    while (n.x as usize) * (n.y as usize) * (n.z as usize) > MAX_GRID_PROBES {
        s *= 1.25;
        n = counts(extent, s);
    }
    Some((n, extent / n.as_vec3()))
}

/// The grid over the box `lo`..`hi` at `spacing` (module docs), in x-fastest order.
pub fn grid(lo: Vec3, hi: Vec3, spacing: f32) -> Vec<Vec3> {
    let Some((n, d)) = cells((hi - lo).max(Vec3::ZERO), spacing) else { return Vec::new() };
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

/// How many times a cell that static geometry meets is halved (module docs).
pub const REFINE_LEVELS: u32 = 2;

/// A probe of the refined grid: where it stands and the longest side of its cell (how far
/// the baker may move it out of a solid: half of that).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placed {
    pub at: Vec3,
    pub cell: f32,
}

/// The grid over `lo`..`hi` at `spacing`, refined where `triangles` meet its cells (module
/// docs): in the coarse cells' x-fastest order, each refined cell's probes in octant order
/// (x fastest, then y, then z) within it. The same input gives the same probes in the same
/// order.
pub fn refined_grid(lo: Vec3, hi: Vec3, spacing: f32, triangles: &[[Vec3; 3]]) -> Vec<Placed> {
    let Some((n, d)) = cells((hi - lo).max(Vec3::ZERO), spacing) else { return Vec::new() };
    // Each triangle binned into the coarse cells its bounding box touches.
    let index = |x: u32, y: u32, z: u32| (x + n.x * (y + n.y * z)) as usize;
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); (n.x * n.y * n.z) as usize];
    let last = n.as_ivec3() - 1;
    for (t, tri) in triangles.iter().enumerate() {
        if !tri.iter().all(|v| v.is_finite()) {
            continue;
        }
        let (tlo, thi) = (tri[0].min(tri[1]).min(tri[2]), tri[0].max(tri[1]).max(tri[2]));
        let a = ((tlo - lo) / d - 1e-4).floor().as_ivec3().clamp(glam::IVec3::ZERO, last);
        let b = ((thi - lo) / d + 1e-4).floor().as_ivec3().clamp(glam::IVec3::ZERO, last);
        for z in a.z..=b.z {
            for y in a.y..=b.y {
                for x in a.x..=b.x {
                    bins[index(x as u32, y as u32, z as u32)].push(t as u32);
                }
            }
        }
    }
    for levels in (0..=REFINE_LEVELS).rev() {
        let mut out = Vec::new();
        for z in 0..n.z {
            for y in 0..n.y {
                for x in 0..n.x {
                    let at = lo + d * Vec3::new(x as f32, y as f32, z as f32);
                    let (c, h) = (at + d * 0.5, d * 0.5);
                    let near: Vec<&[Vec3; 3]> =
                        bins[index(x, y, z)].iter().map(|&t| &triangles[t as usize]).filter(|t| overlaps(c, h, t)).collect();
                    split(at, at + d, &near, levels, &mut out);
                }
            }
            if out.len() > MAX_GRID_PROBES {
                break;
            }
        }
        if out.len() <= MAX_GRID_PROBES || levels == 0 {
            return out;
        }
    }
    unreachable!("refinement level 0 always returns")
}

/// The probes of the box `lo`..`hi`, which the triangles `meets` meet (those of its coarse
/// cell within reach of it): its centre, or where some do and `levels` are left, its
/// octants' probes, each octant keeping the triangles that come within half its side of it.
fn split(lo: Vec3, hi: Vec3, meets: &[&[Vec3; 3]], levels: u32, out: &mut Vec<Placed>) {
    if levels == 0 || meets.is_empty() {
        out.push(Placed { at: (lo + hi) * 0.5, cell: (hi - lo).max_element() });
        return;
    }
    let h = (hi - lo) * 0.25;
    for o in 0..8u32 {
        let pick = Vec3::new((o & 1) as f32, ((o >> 1) & 1) as f32, ((o >> 2) & 1) as f32);
        let a = lo + h * 2.0 * pick;
        // The octant's box grown by half its side all round: twice its half-sides.
        let near: Vec<&[Vec3; 3]> = meets.iter().copied().filter(|t| overlaps(a + h, h * 2.0, t)).collect();
        split(a, a + h * 2.0, &near, levels - 1, out);
    }
}

/// Whether triangle `t` meets the closed box of centre `c` and half-sides `h`: the
/// separating axis test of Akenine-Möller ("Fast 3D Triangle-Box Overlap Testing", 2001):
/// the box's 3 axes, the triangle's normal and the 9 cross products of their edges. Written
/// here (13 projections) rather than taking a geometry crate (parry3d) for one test.
pub fn overlaps(c: Vec3, h: Vec3, t: &[Vec3; 3]) -> bool {
    let v = t.map(|p| p - c);
    let e = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    let separates = |a: Vec3| {
        if a.length_squared() < 1e-20 {
            return false;
        }
        let p = v.map(|x| x.dot(a));
        let r = h.dot(a.abs());
        p[0].min(p[1]).min(p[2]) > r || p[0].max(p[1]).max(p[2]) < -r
    };
    let mut axes = vec![Vec3::X, Vec3::Y, Vec3::Z, e[0].cross(e[1])];
    for b in [Vec3::X, Vec3::Y, Vec3::Z] {
        axes.extend(e.iter().map(|ed| b.cross(*ed)));
    }
    !axes.into_iter().any(separates)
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

    /// A square wall (two triangles) across the box.
    fn wall_at_x(x: f32, lo: f32, hi: f32) -> Vec<[Vec3; 3]> {
        let c = |y: f32, z: f32| Vec3::new(x, y, z);
        vec![[c(lo, lo), c(hi, lo), c(hi, hi)], [c(lo, lo), c(hi, hi), c(lo, hi)]]
    }

    #[test]
    fn cells_a_wall_meets_are_split_to_a_quarter_of_the_spacing_and_no_others() {
        // A 4 m cube at 1 m with a wall at x = 1.1: it meets the coarse column x in 1..2
        // (not 0..1), which splits into halves; the half 1..1.5 has it within half its side
        // (1.1 < 1.5 + 0.25) and splits into quarters, the half 1.5..2 has not (1.1 < 1.25)
        // and stays whole. Worked by hand: per (y, z) cell of that column, 4 half-cells at
        // x = 1.75 and 2 x 4 x 4 = 32 quarter-cells at x = 1.125 and 1.375; elsewhere one
        // probe per cell at its centre.
        let probes = refined_grid(Vec3::ZERO, Vec3::splat(4.0), 1.0, &wall_at_x(1.1, 0.0, 4.0));
        let at_x = |x: f32| probes.iter().filter(|p| p.at.x == x).count();
        assert_eq!(probes.len(), 48 + 16 * (4 + 32));
        for (x, n, cell) in [(0.5, 16, 1.0), (1.125, 256, 0.25), (1.375, 256, 0.25), (1.75, 64, 0.5), (2.5, 16, 1.0), (3.5, 16, 1.0)] {
            assert_eq!(at_x(x), n, "probes at x = {x}");
            assert!(probes.iter().filter(|p| p.at.x == x).all(|p| p.cell == cell), "cells at x = {x}");
        }
        // A wall that stops short splits only the cells it reaches: at y, z in 0..1.5 it
        // meets the coarse cells y, z in 0..2 (4 of the column's 16).
        let short = refined_grid(Vec3::ZERO, Vec3::splat(4.0), 1.0, &wall_at_x(1.1, 0.0, 1.5));
        assert_eq!(short.iter().filter(|p| p.cell == 1.0).count(), 64 - 4);
        assert!(short.iter().filter(|p| p.cell < 1.0).all(|p| p.at.y < 2.0 && p.at.z < 2.0 && p.at.x > 1.0 && p.at.x < 2.0));
        // Each probe at the centre of its own cell, no two the same, and none on the wall.
        let mut seen: Vec<[u32; 3]> = probes.iter().map(|p| p.at.to_array().map(f32::to_bits)).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), probes.len());
        assert!(probes.iter().all(|p| (p.at.x - 1.1).abs() >= 0.025 - 1e-6));
        // Without geometry, the refined grid is the plain grid.
        let plain: Vec<Vec3> = refined_grid(Vec3::ZERO, Vec3::new(4.0, 2.5, 1.0), 1.0, &[]).iter().map(|p| p.at).collect();
        assert_eq!(plain, grid(Vec3::ZERO, Vec3::new(4.0, 2.5, 1.0), 1.0));
    }

    #[test]
    fn the_overlap_test_separates_by_every_axis_kind() {
        let (c, h) = (Vec3::ZERO, Vec3::splat(1.0));
        // Inside, touching a face, and crossing the box with no vertex in it.
        assert!(overlaps(c, h, &[Vec3::splat(0.1), Vec3::new(0.2, 0.1, 0.1), Vec3::new(0.1, 0.2, 0.1)]));
        assert!(overlaps(c, h, &[Vec3::new(1.0, -5.0, -5.0), Vec3::new(1.0, 5.0, -5.0), Vec3::new(1.0, 0.0, 5.0)]));
        assert!(overlaps(c, h, &[Vec3::new(-5.0, -5.0, 0.0), Vec3::new(5.0, -5.0, 0.0), Vec3::new(0.0, 5.0, 0.0)]));
        // Apart along a box axis, along the triangle's normal (its plane clears the corner),
        // and along an edge cross product only: a sliver past the box's edge whose box axes
        // and plane all overlap the box
        assert!(!overlaps(c, h, &[Vec3::new(1.1, 0.0, 0.0), Vec3::new(2.0, 0.0, 0.0), Vec3::new(1.5, 1.0, 0.0)]));
        assert!(!overlaps(c, h, &[Vec3::new(3.1, 0.0, 0.0), Vec3::new(0.0, 3.1, 0.0), Vec3::new(0.0, 0.0, 3.1)]));
        // (found by a search; it touches the box once moved 0.7 m towards -x).
        let sliver = |dx: f32| [Vec3::new(1.0 + dx, -1.0, -2.5), Vec3::new(2.5 + dx, -1.0, -1.0), Vec3::new(2.0 + dx, 0.5, 0.0)];
        assert!(!overlaps(c, h, &sliver(0.0)));
        assert!(overlaps(c, h, &sliver(-0.7)));
    }
}
