//! Lightmap UVs (TEXCOORD_1): keep a primitive's own set when it can hold a lightmap, else
//! generate charts and pack them: planar charts for meshes of flat faces, curved charts for
//! smooth ones.
//!
//! Texels, texel space and which triangle owns a texel centre follow [`crate::texel`]: "a
//! texel centre covered by two triangles" means a real overlap, never two neighbours that
//! share an edge.
//!
//! # Planar charts
//!
//! Triangles are grouped into charts: connected components over shared edges (vertices
//! welded by exact position) of triangles whose normal is within [`CHART_NORMAL_DEGREES`] of
//! the chart's first triangle and whose corners lie on its plane (within
//! [`COPLANAR_TOLERANCE`] times the mesh size). A planar chart projected onto its plane cannot
//! fold over itself, so charts keep the surface's metric exactly (no stretch). Each chart is
//! projected onto its plane, rotated to the smallest bounding rectangle, scaled to
//! `texels_per_unit` and packed with [`kiln_atlas::pack()`]. Charts are `2 * padding` texels
//! apart (every packed rectangle has `padding` around it) and `padding` texels from the
//! layout's edges.
//!
//! # Curved charts
//!
//! Planar charts of a curved surface are single triangles or quads, each padded: a UV sphere
//! becomes hundreds of charts, mostly padding, and every edge a seam. So a primitive where
//! two planar charts meet at less than [`CREASE_DEGREES`] (a smooth surface, not a crease) is
//! unwrapped by the `uvunwrap` crate instead: vertices welded by position alone (smooth
//! meshes split vertices only at UV seams, which must not end a chart), charts grown over
//! shared edges while normals stay within [`CURVED_CHART_DEGREES`] of the chart's average,
//! flattened by least-squares conformal maps refined by as-rigid-as-possible iterations
//! (flat charts are projected), and packed by shape with 90-degree rotations at
//! `texels_per_unit` (lower while it does not fit `max_size`). Texels touched by two charts
//! are at least `2 * padding - 1` apart (uvunwrap's rule counts a chart edge on a texel
//! boundary as touching only one side) and `padding` from the layout's edges; when the unwrap
//! fails or breaks that, the planar charts are used. The unwrap is deterministic on one
//! machine; uvunwrap's direct solver (2.7x less CPU than its iterative one) picks SIMD kernels
//! for the CPU, so machines of different kinds may differ (sharded bakes check: `crate::shard`).
//!
//! The layout rectangle of a generated layout is tight around its charts and their padding
//! (not a power-of-two page): lightmaps of many primitives are packed again into pages later,
//! so rounding up here would only waste texels.

mod curved;
mod layout;
mod planar;
#[cfg(test)]
mod tests;

pub use layout::{Layout, CHART_NORMAL_DEGREES, COPLANAR_TOLERANCE, CREASE_DEGREES, CURVED_CHART_DEGREES};

use crate::texel::centre_overlaps;
use glam::Vec2;
use kiln_scene::Primitive;
use layout::{corners, mesh_size, MIN_SIDE};

/// How far (in UV units) an existing TEXCOORD_1 may stray outside `[0, 1]`.
pub const UV_EPSILON: f32 = 1e-4;
/// The largest `max_size` honoured (keeps the packer's power-of-two page representable).
const SIZE_CAP: u32 = 1 << 24;

/// Lays out a lightmap for `p`.
///
/// `texels_per_unit`: lightmap texels per unit of the primitive's own (mesh-space) length.
/// `padding`: texels of empty border around each chart (for dilation and bilinear
/// filtering). `max_size`: the largest width/height allowed.
///
/// The primitive's own TEXCOORD_1 is kept when [`uv1_usable`] accepts it at the size its
/// density asks for (a square of side `sqrt(area_3d * tpu^2 / area_uv)`, rounded up and
/// clamped to `[4, max_size]`). Otherwise charts are generated (see the module docs): curved
/// charts when the mesh is smooth somewhere, else (or when those fail) planar ones; the
/// density is lowered until they fit `max_size` x `max_size`. Only when even planar charts of
/// one or two texels cannot fit (tens of thousands of charts) is the result larger than
/// `max_size`: callers can see that in `width`/`height`.
///
/// Generated layouts keep the triangle order; each vertex is copied once per chart that uses
/// it, with all its attributes. Trailing indices that do not make a triangle are dropped.
pub fn lightmap_layout(p: &Primitive, texels_per_unit: f32, padding: u32, max_size: u32) -> Layout {
    let max_size = max_size.clamp(1, SIZE_CAP);
    if let Some(side) = existing_side(p, texels_per_unit, max_size) {
        if uv1_usable(p, side, side).is_ok() {
            return Layout { primitive: p.clone(), width: side, height: side, generated: false };
        }
    }
    if curved::is_curved(p) {
        if let Some(layout) = curved::curved_layout(p, texels_per_unit, padding, max_size) {
            return layout;
        }
    }
    planar::planar_layout(p, texels_per_unit, padding, max_size)
}

/// Why a primitive's own TEXCOORD_1 cannot hold a lightmap ([`uv1_usable`]); the message is
/// one line.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Uv1Problem {
    /// The primitive has no TEXCOORD_1 at all.
    #[error("the primitive has no TEXCOORD_1")]
    Missing,
    /// TEXCOORD_1 does not have one entry per vertex.
    #[error("TEXCOORD_1 has {uvs} entries for {vertices} vertices")]
    Count {
        /// Entries in TEXCOORD_1.
        uvs: usize,
        /// Vertices of the primitive.
        vertices: usize,
    },
    /// The lightmap asked about has no texels.
    #[error("a {width}x{height} lightmap holds nothing")]
    EmptyLightmap {
        /// Asked width in texels.
        width: u32,
        /// Asked height in texels.
        height: u32,
    },
    /// A vertex lies outside `[0, 1]` (beyond [`UV_EPSILON`]).
    #[error("vertex {vertex} has TEXCOORD_1 ({}, {}) outside [0, 1]", uv.x, uv.y)]
    Outside {
        /// The vertex.
        vertex: usize,
        /// Its TEXCOORD_1.
        uv: Vec2,
    },
    /// An index names a vertex that does not exist.
    #[error("index {index} is out of range ({vertices} vertices)")]
    IndexOutOfRange {
        /// The index value.
        index: u32,
        /// Vertices of the primitive.
        vertices: usize,
    },
    /// Every triangle is collapsed to nothing in UV.
    #[error("every triangle has zero area in TEXCOORD_1")]
    NoArea,
    /// More triangles are squashed to lines than are tolerated.
    #[error("{collapsed} of {triangles} triangles are collapsed in TEXCOORD_1 (at most {allowed} allowed)")]
    Collapsed {
        /// Collapsed triangles.
        collapsed: usize,
        /// All triangles.
        triangles: usize,
        /// The most tolerated.
        allowed: usize,
    },
    /// Two triangles own the same texel centre at the asked size.
    #[error("triangles {first} and {second} overlap in TEXCOORD_1: both cover texel ({}, {}) at {width}x{height}", texel.0, texel.1)]
    Overlap {
        /// The triangle that owned the centre first.
        first: u32,
        /// The triangle that owns it too.
        second: u32,
        /// The texel whose centre both own.
        texel: (u32, u32),
        /// Lightmap width in texels.
        width: u32,
        /// Lightmap height in texels.
        height: u32,
    },
}

/// Whether `p`'s own TEXCOORD_1 can hold a `width` x `height` lightmap; the error says why not.
///
/// It must exist with one UV per vertex, lie inside `[0, 1]` (within [`UV_EPSILON`]), have
/// no more than a few collapsed triangles (see below), and no texel centre may be owned by
/// two triangles at this resolution (so no two triangles would share a lightmap texel's
/// centre).
///
/// A triangle is collapsed when its UV area is below 1/1000 of what the mesh's average
/// UV-to-surface ratio gives it (a triangle squashed to a line). Up to `max(2, n / 100)` are
/// tolerated: they only lose their own lighting.
pub fn uv1_usable(p: &Primitive, width: u32, height: u32) -> Result<(), Uv1Problem> {
    let uv = p.uv1.as_deref().ok_or(Uv1Problem::Missing)?;
    if uv.len() != p.positions.len() {
        return Err(Uv1Problem::Count { uvs: uv.len(), vertices: p.positions.len() });
    }
    if width == 0 || height == 0 {
        return Err(Uv1Problem::EmptyLightmap { width, height });
    }
    let (lo, hi) = (-UV_EPSILON, 1.0 + UV_EPSILON);
    if let Some((i, t)) = uv.iter().enumerate().find(|(_, t)| !(t.x >= lo && t.x <= hi && t.y >= lo && t.y <= hi)) {
        return Err(Uv1Problem::Outside { vertex: i, uv: *t });
    }
    if let Some(&i) = p.indices.iter().find(|&&i| i as usize >= uv.len()) {
        return Err(Uv1Problem::IndexOutOfRange { index: i, vertices: uv.len() });
    }
    let tris = p.indices.len() / 3;
    let areas: Vec<(f64, f64)> = (0..tris).map(|t| (surface_area(p, t), uv_area(uv, &p.indices, t))).collect();
    let (total_3d, total_uv): (f64, f64) = areas.iter().fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d));
    if tris > 0 && (total_uv <= 0.0 || total_uv.is_nan()) {
        return Err(Uv1Problem::NoArea);
    }
    // Collapsed: a visible triangle whose UV area is far below what the mean ratio gives it.
    let ratio = if total_3d > 0.0 { total_uv / total_3d } else { 0.0 };
    let tiny = 1e-12 * mesh_size(p).powi(2);
    let collapsed = areas.iter().filter(|&&(a3, auv)| a3 > tiny && auv < 1e-3 * ratio * a3).count();
    let allowed = (tris / 100).max(2);
    if collapsed > allowed {
        return Err(Uv1Problem::Collapsed { collapsed, triangles: tris, allowed });
    }
    if let Some(o) = centre_overlaps(uv, &p.indices, width, height, 1).first() {
        return Err(Uv1Problem::Overlap { first: o.first, second: o.second, texel: (o.x, o.y), width, height });
    }
    Ok(())
}

/// The square side that gives `p`'s existing TEXCOORD_1 the asked density, if it has one.
fn existing_side(p: &Primitive, texels_per_unit: f32, max_size: u32) -> Option<u32> {
    let uv = p.uv1.as_deref()?;
    if uv.len() != p.positions.len() || p.indices.iter().any(|&i| i as usize >= uv.len()) {
        return None;
    }
    let tris = p.indices.len() / 3;
    let area_3d: f64 = (0..tris).map(|t| surface_area(p, t)).sum();
    let area_uv: f64 = (0..tris).map(|t| uv_area(uv, &p.indices, t)).sum();
    let tpu = f64::from(texels_per_unit).max(0.0);
    let side = (area_3d * tpu * tpu / area_uv).sqrt().ceil();
    if !side.is_finite() {
        return None;
    }
    // Clamp in f64 first: the side may be far beyond u32.
    Some((side.min(f64::from(max_size)) as u32).max(MIN_SIDE.min(max_size)))
}

/// Surface area of triangle `t` of `p`, in mesh units squared.
fn surface_area(p: &Primitive, t: usize) -> f64 {
    let [a, b, c] = corners(&p.indices, t).map(|i| p.positions[i].as_dvec3());
    0.5 * (b - a).cross(c - a).length()
}

/// Absolute area of triangle `t` in `uv`, in UV units squared.
fn uv_area(uv: &[Vec2], indices: &[u32], t: usize) -> f64 {
    let [a, b, c] = corners(indices, t).map(|i| uv[i].as_dvec2());
    0.5 * (b - a).perp_dot(c - a).abs()
}
