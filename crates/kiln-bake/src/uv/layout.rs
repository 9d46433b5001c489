//! What the chart builders ([`super::planar`], [`super::curved`]) and the entry point
//! share: the [`Layout`] they return, the angles and tolerances that shape charts, and the
//! primitive arithmetic (triangle corners, mesh size, rebuilding a primitive around new
//! TEXCOORD_1).

use glam::{Vec2, Vec3};
use kiln_scene::{Influences, Primitive, MAX_INFLUENCES};

/// Triangles join a chart when their normal is within this angle of the chart's normal.
pub const CHART_NORMAL_DEGREES: f32 = 2.0;
/// ... and their corners lie within this fraction of the mesh size of the chart's plane.
pub const COPLANAR_TOLERANCE: f32 = 1e-4;
/// Planar charts that meet at less than this angle are one smooth surface: a primitive with
/// such an edge gets curved charts.
pub const CREASE_DEGREES: f32 = 30.0;
/// Curved charts grow while their triangles' normals stay within this angle of the chart's
/// average normal.
pub const CURVED_CHART_DEGREES: f32 = 70.0;
/// The smallest side an existing TEXCOORD_1's layout gets.
pub(super) const MIN_SIDE: u32 = 4;
/// Factor applied to the texel density while the generated charts do not fit.
pub(super) const SHRINK: f64 = 0.8;

/// A primitive ready for lightmapping: TEXCOORD_1 set (vertices duplicated where generated
/// charts meet), with the texel rectangle its UVs span.
#[derive(Clone, Debug)]
pub struct Layout {
    /// The primitive with its TEXCOORD_1 (all other attributes kept).
    pub primitive: Primitive,
    /// Width of the texel rectangle its UVs span.
    pub width: u32,
    /// Height of the texel rectangle its UVs span.
    pub height: u32,
    /// True when the UVs were generated here; false when the primitive's own were kept.
    pub generated: bool,
}

/// The vertex indices of triangle `t`.
pub(super) fn corners(indices: &[u32], t: usize) -> [usize; 3] {
    [indices[3 * t] as usize, indices[3 * t + 1] as usize, indices[3 * t + 2] as usize]
}

/// The diagonal of the positions' bounding box (at least a tiny positive length).
pub(super) fn mesh_size(p: &Primitive) -> f64 {
    let (lo, hi) = p
        .positions
        .iter()
        .filter(|v| v.is_finite())
        .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
    let d = f64::from((hi - lo).length());
    if d.is_finite() && d > 0.0 {
        d
    } else {
        1e-6
    }
}

/// The output primitive of a generated layout: vertex `k` is a copy of `p`'s vertex
/// `source[k]` with TEXCOORD_1 `uv1[k]`. Attributes with one entry per vertex follow their
/// vertex; anything else is left out.
pub(super) fn rebuild(p: &Primitive, source: &[u32], uv1: Vec<Vec2>, indices: Vec<u32>) -> Primitive {
    let n = p.positions.len();
    Primitive {
        positions: pick(&p.positions, source),
        normals: if p.normals.len() == n { pick(&p.normals, source) } else { Vec::new() },
        tangents: p.tangents.as_deref().filter(|v| v.len() == n).map(|v| pick(v, source)),
        uv0: p.uv0.as_deref().filter(|v| v.len() == n).map(|v| pick(v, source)),
        uv1: Some(uv1),
        colors: p.colors.as_deref().filter(|v| v.len() == n).map(|v| pick(v, source)),
        influences: p
            .influences
            .as_ref()
            .filter(|inf| inf.joints.len() == n * MAX_INFLUENCES && inf.weights.len() == n * MAX_INFLUENCES)
            .map(|inf| remap_influences(inf, source)),
        targets: p
            .targets
            .iter()
            .filter(|t| t.positions.len() == n)
            .map(|t| kiln_scene::MorphTarget {
                positions: pick(&t.positions, source),
                normals: t.normals.as_deref().filter(|v| v.len() == n).map(|v| pick(v, source)),
                tangents: t.tangents.as_deref().filter(|v| v.len() == n).map(|v| pick(v, source)),
                bounds: t.bounds,
            })
            .collect(),
        indices,
        material: p.material,
        bounds: p.bounds,
    }
}

fn pick<T: Copy>(v: &[T], source: &[u32]) -> Vec<T> {
    source.iter().map(|&i| v[i as usize]).collect()
}

fn remap_influences(inf: &Influences, source: &[u32]) -> Influences {
    let mut out = Influences { max_used: inf.max_used, max_in_file: inf.max_in_file, ..Default::default() };
    for &i in source {
        let r = i as usize * MAX_INFLUENCES..(i as usize + 1) * MAX_INFLUENCES;
        out.joints.extend_from_slice(&inf.joints[r.clone()]);
        out.weights.extend_from_slice(&inf.weights[r]);
    }
    out
}
