//! Lightmap UVs (TEXCOORD_1): keep a primitive's own set when it can hold a lightmap, else
//! generate planar charts and pack them.
//!
//! Texels, texel space and which triangle owns a texel centre follow [`crate::texel`]: "a
//! texel centre covered by two triangles" means a real overlap, never two neighbours that
//! share an edge.
//!
//! # Generated charts
//!
//! Triangles are grouped into charts: connected components over shared edges (vertices
//! welded by exact position) of triangles whose normal is within [`CHART_NORMAL_DEGREES`] of
//! the chart's first triangle and whose corners lie on its plane (within
//! [`COPLANAR_TOLERANCE`] times the mesh size). A planar chart projected onto its plane cannot
//! fold over itself, so charts keep the surface's metric exactly (no stretch); curved meshes
//! get more, smaller charts. Each chart is projected onto its plane, rotated to the smallest
//! bounding rectangle, scaled to `texels_per_unit` and packed with [`kiln_atlas::pack()`].
//! Charts are `2 * padding` texels apart (every packed rectangle has `padding` around it)
//! and `padding` texels from the layout's edges.
//!
//! The layout rectangle of a generated layout is the tight bounding box of the packed
//! rectangles plus their padding (not the packer's power-of-two page): lightmaps of many
//! primitives are packed again into pages later, so rounding up here would only waste texels.

use crate::texel::centre_overlaps;
use glam::{DVec2, DVec3, Vec2, Vec3};
use kiln_atlas::{nearest_pot, pack, PackRequest};
use kiln_scene::{Influences, Primitive, MAX_INFLUENCES};
use std::collections::HashMap;

/// How far (in UV units) an existing TEXCOORD_1 may stray outside `[0, 1]`.
pub const UV_EPSILON: f32 = 1e-4;
/// Triangles join a chart when their normal is within this angle of the chart's normal.
pub const CHART_NORMAL_DEGREES: f32 = 2.0;
/// ... and their corners lie within this fraction of the mesh size of the chart's plane.
pub const COPLANAR_TOLERANCE: f32 = 1e-4;
/// The smallest side an existing TEXCOORD_1's layout gets.
const MIN_SIDE: u32 = 4;
/// Factor applied to the texel density while the generated charts do not fit.
const SHRINK: f64 = 0.8;
/// The largest `max_size` honoured (keeps the packer's power-of-two page representable).
const SIZE_CAP: u32 = 1 << 24;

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

/// Lays out a lightmap for `p`.
///
/// `texels_per_unit`: lightmap texels per unit of the primitive's own (mesh-space) length.
/// `padding`: texels of empty border around each chart (for dilation and bilinear
/// filtering). `max_size`: the largest width/height allowed.
///
/// The primitive's own TEXCOORD_1 is kept when [`uv1_usable`] accepts it at the size its
/// density asks for (a square of side `sqrt(area_3d * tpu^2 / area_uv)`, rounded up and
/// clamped to `[4, max_size]`). Otherwise charts are generated (see the module docs); the
/// density is lowered (by 0.8 at a time) until they fit `max_size` x `max_size`. Only when
/// even charts of one or two texels cannot fit (tens of thousands of charts) is the result
/// larger than `max_size`: callers can see that in `width`/`height`.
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
    generate(p, texels_per_unit, padding, max_size)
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

fn corners(indices: &[u32], t: usize) -> [usize; 3] {
    [indices[3 * t] as usize, indices[3 * t + 1] as usize, indices[3 * t + 2] as usize]
}

/// The diagonal of the positions' bounding box (at least a tiny positive length).
fn mesh_size(p: &Primitive) -> f64 {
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

/// One generated chart: its triangles' corners projected onto its plane.
struct Chart {
    /// `(vertex, position in mesh units)`, the bounding box starting at `(0, 0)`.
    vertices: Vec<(u32, DVec2)>,
    /// Bounding box size in mesh units.
    extent: DVec2,
}

/// Where the packed charts went at one density.
struct Packing {
    scale: f64,
    width: u32,
    height: u32,
    /// Top-left texel of each chart's rectangle.
    origins: Vec<(u32, u32)>,
}

/// Generates, packs and applies charts (see the module docs).
fn generate(p: &Primitive, texels_per_unit: f32, padding: u32, max_size: u32) -> Layout {
    let tris = p.indices.len() / 3;
    let valid = p.indices.iter().all(|&i| (i as usize) < p.positions.len());
    if tris == 0 || !valid {
        // Nothing to lay out (or nothing safe to read): an empty TEXCOORD_1 of the minimum size.
        let mut primitive = p.clone();
        primitive.indices.clear();
        primitive.uv1 = Some(vec![Vec2::ZERO; p.positions.len()]);
        let side = MIN_SIDE.min(max_size);
        return Layout { primitive, width: side, height: side, generated: true };
    }
    // Triangles that must be charts of their own: those found overlapping a chart-mate
    // (duplicated faces, non-manifold folds). Each round frees at least one, so this ends.
    let mut alone = vec![false; tris];
    loop {
        let (chart_of, charts) = build_charts(p, &alone);
        let packing = pack_charts(&charts, f64::from(texels_per_unit), padding, max_size);
        let layout = apply(p, &chart_of, &charts, &packing);
        let mut progress = false;
        for o in centre_overlaps(
            layout.primitive.uv1.as_deref().unwrap_or(&[]),
            &layout.primitive.indices,
            layout.width,
            layout.height,
            usize::MAX,
        ) {
            // Keep the earlier triangle in its chart; the later one moves out.
            let later = o.first.max(o.second) as usize;
            progress |= !std::mem::replace(&mut alone[later], true);
        }
        if !progress {
            return layout;
        }
    }
}

/// Triangles that meet along an edge, with vertices welded by exact position.
struct Adjacency {
    /// The welded vertex of every vertex.
    welded: Vec<u32>,
    /// Triangles around each welded edge, in triangle order (keeps chart growth
    /// deterministic).
    edges: HashMap<(u32, u32), Vec<u32>>,
}

impl Adjacency {
    fn new(p: &Primitive, tris: usize) -> Self {
        // Weld by exact position (-0.0 and 0.0 alike) so that split vertices still connect.
        let mut weld: HashMap<[u32; 3], u32> = HashMap::new();
        let welded: Vec<u32> = p
            .positions
            .iter()
            .map(|v| {
                let key = v.to_array().map(|c| if c == 0.0 { 0u32 } else { c.to_bits() });
                let next = weld.len() as u32;
                *weld.entry(key).or_insert(next)
            })
            .collect();
        let mut adjacency = Self { welded, edges: HashMap::new() };
        for t in 0..tris {
            let [a, b, c] = corners(&p.indices, t);
            for (x, y) in [(a, b), (b, c), (c, a)] {
                if let Some(key) = adjacency.edge_key(x, y) {
                    adjacency.edges.entry(key).or_default().push(t as u32);
                }
            }
        }
        adjacency
    }

    /// The welded edge between vertices `a` and `b`; `None` when they weld into one.
    fn edge_key(&self, a: usize, b: usize) -> Option<(u32, u32)> {
        let (a, b) = (self.welded[a], self.welded[b]);
        (a != b).then(|| (a.min(b), a.max(b)))
    }

    /// The triangles on the edge between vertices `a` and `b` (none when they weld into one).
    fn around(&self, a: usize, b: usize) -> &[u32] {
        self.edge_key(a, b).map_or(&[], |k| &self.edges[&k])
    }
}

/// Unit face normals of the first `tris` triangles of `indices`; `None` for triangles without area.
fn face_normals(pos: &[DVec3], indices: &[u32], tris: usize) -> Vec<Option<DVec3>> {
    (0..tris)
        .map(|t| {
            let [a, b, c] = corners(indices, t).map(|i| pos[i]);
            let n = (b - a).cross(c - a);
            let len = n.length();
            (len > 0.0 && len.is_finite()).then(|| n / len)
        })
        .collect()
}

/// The plane a chart seeded by triangle `seed` projects onto: its normal and two axes
/// spanning it. An area-less seed projects along its longest edge so that its length
/// survives.
fn seed_plane(pos: &[DVec3], corners_of: [usize; 3], normal: Option<DVec3>) -> (DVec3, (DVec3, DVec3)) {
    match normal {
        Some(n) => (n, n.any_orthonormal_pair()),
        None => {
            let [a, b, c] = corners_of.map(|i| pos[i]);
            let e = [b - a, c - b, a - c].into_iter().max_by(|x, y| x.length().total_cmp(&y.length())).unwrap();
            let e = e.try_normalize().unwrap_or(DVec3::X);
            let o = e.any_orthonormal_vector();
            (e.cross(o), (e, o))
        }
    }
}

/// Groups triangles into planar charts; returns each triangle's chart and the charts, with
/// their vertices projected (in mesh units).
fn build_charts(p: &Primitive, alone: &[bool]) -> (Vec<u32>, Vec<Chart>) {
    let tris = alone.len();
    let pos: Vec<DVec3> = p.positions.iter().map(|v| v.as_dvec3()).collect();
    let tri = |t: usize| corners(&p.indices, t);
    let normals = face_normals(&pos, &p.indices, tris);
    let adjacency = Adjacency::new(p, tris);
    let tolerance = f64::from(COPLANAR_TOLERANCE) * mesh_size(p);
    let min_cos = f64::from(CHART_NORMAL_DEGREES.to_radians().cos());
    let mut chart_of = vec![u32::MAX; tris];
    let mut charts = Vec::new();
    // Seeds: triangles with a normal first (in order), so that area-less triangles can join
    // a neighbour's chart before they are given charts of their own.
    let seeds = (0..tris).filter(|&t| normals[t].is_some()).chain((0..tris).filter(|&t| normals[t].is_none()));
    for seed in seeds {
        if chart_of[seed] != u32::MAX {
            continue;
        }
        let id = charts.len() as u32;
        chart_of[seed] = id;
        let mut members = vec![seed as u32];
        let origin = pos[tri(seed)[0]];
        let (normal, axes) = seed_plane(&pos, tri(seed), normals[seed]);
        // Only real seeds grow: an area-less or lone triangle stays alone.
        if normals[seed].is_some() && !alone[seed] {
            let mut next = 0;
            while next < members.len() {
                let t = members[next] as usize;
                next += 1;
                let [a, b, c] = tri(t);
                for (x, y) in [(a, b), (b, c), (c, a)] {
                    for &u in adjacency.around(x, y) {
                        let u = u as usize;
                        if chart_of[u] != u32::MAX || alone[u] {
                            continue;
                        }
                        let facing = normals[u].is_none_or(|n| n.dot(normal) >= min_cos);
                        let flat = tri(u).iter().all(|&i| (pos[i] - origin).dot(normal).abs() < tolerance);
                        if facing && flat {
                            chart_of[u] = id;
                            members.push(u as u32);
                        }
                    }
                }
            }
        }
        charts.push(project_chart(&pos, &p.indices, &members, origin, axes));
    }
    (chart_of, charts)
}

/// Projects a chart's vertices onto its plane (`axes` spanning it, from `origin`), turns it
/// to its smallest bounding rectangle and moves that rectangle's corner to `(0, 0)`.
fn project_chart(pos: &[DVec3], indices: &[u32], triangles: &[u32], origin: DVec3, axes: (DVec3, DVec3)) -> Chart {
    let mut seen: HashMap<u32, usize> = HashMap::new();
    let mut vertices: Vec<(u32, DVec2)> = Vec::new();
    for &t in triangles {
        for i in corners(indices, t as usize) {
            seen.entry(i as u32).or_insert_with(|| {
                let d = pos[i] - origin;
                vertices.push((i as u32, DVec2::new(d.dot(axes.0), d.dot(axes.1))));
                vertices.len() - 1
            });
        }
    }
    // A rotation (not a reflection) keeps every triangle's orientation in the chart.
    let dir = smallest_box_direction(&vertices.iter().map(|v| v.1).collect::<Vec<_>>());
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for v in &mut vertices {
        v.1 = DVec2::new(v.1.dot(dir), dir.perp_dot(v.1));
        lo = lo.min(v.1);
        hi = hi.max(v.1);
    }
    for v in &mut vertices {
        v.1 -= lo;
    }
    Chart { vertices, extent: (hi - lo).max(DVec2::ZERO) }
}

/// The unit direction to use as the x axis so the points' bounding box is smallest: one of
/// the convex hull's edges (the minimum-area rectangle has a side along one). `(1, 0)`
/// unless another is clearly better, so axis-aligned charts stay as they are.
fn smallest_box_direction(points: &[DVec2]) -> DVec2 {
    let hull = convex_hull(points);
    let area = |d: DVec2| {
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for &q in &hull {
            let r = DVec2::new(q.dot(d), d.perp_dot(q));
            lo = lo.min(r);
            hi = hi.max(r);
        }
        let s = hi - lo;
        s.x * s.y
    };
    let mut best = (DVec2::X, area(DVec2::X));
    if hull.len() < 3 {
        return best.0;
    }
    for i in 0..hull.len() {
        let Some(d) = (hull[(i + 1) % hull.len()] - hull[i]).try_normalize() else { continue };
        let a = area(d);
        if a < best.1 * (1.0 - 1e-6) {
            best = (d, a);
        }
    }
    best.0
}

/// Andrew's monotone chain; the hull counter-clockwise without collinear points.
fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut pts: Vec<DVec2> = points.iter().copied().filter(|p| p.is_finite()).collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<DVec2> = Vec::with_capacity(pts.len() + 1);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 { Box::new(pts.iter()) } else { Box::new(pts.iter().rev()) };
        for &q in iter {
            while hull.len() >= start + 2 && (hull[hull.len() - 1] - hull[hull.len() - 2]).perp_dot(q - hull[hull.len() - 2]) <= 0.0 {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop(); // the last point starts the other half
    }
    hull
}

/// The texel rectangle of one chart at `scale` texels per unit: its extent rounded up plus
/// one texel, so that with the chart placed half a texel in, every texel its closed
/// footprint touches lies inside (with half a texel to spare on every side).
fn chart_rect(extent: DVec2, scale: f64) -> (u64, u64) {
    let side = |e: f64| (e * scale).ceil().max(0.0).min(u32::MAX as f64 / 4.0) as u64 + 1;
    (side(extent.x), side(extent.y))
}

/// Packs the charts at the highest density up to `tpu` at which they fit `max_size`.
fn pack_charts(charts: &[Chart], tpu: f64, padding: u32, max_size: u32) -> Packing {
    let mut scale = if tpu.is_finite() && tpu > 0.0 { tpu } else { 0.0 };
    let pad = u64::from(padding);
    let limit = u64::from(max_size);
    for _ in 0..400 {
        let rects: Vec<(u64, u64)> = charts.iter().map(|c| chart_rect(c.extent, scale)).collect();
        // Cheap rejections first: a chart too large, or more area than the page has.
        let too_big = rects.iter().any(|&(w, h)| w + 2 * pad > limit || h + 2 * pad > limit);
        let area: u64 = rects.iter().map(|&(w, h)| (w + 2 * pad) * (h + 2 * pad)).sum();
        if !too_big && area <= limit * limit {
            if let Some(packing) = try_pack(&rects, padding, nearest_pot(max_size), scale) {
                if packing.width <= max_size && packing.height <= max_size {
                    return packing;
                }
            }
        }
        // Smallest charts already: shrinking further cannot help.
        if rects.iter().all(|&(w, h)| w <= 2 && h <= 2) {
            break;
        }
        scale *= SHRINK;
    }
    // Last resort (documented): keep the smallest charts and their padding, exceed max_size.
    let rects: Vec<(u64, u64)> = charts.iter().map(|c| chart_rect(c.extent, scale)).collect();
    let mut page = nearest_pot(max_size).saturating_mul(2);
    loop {
        if let Some(packing) = try_pack(&rects, padding, page, scale) {
            return packing;
        }
        assert!(page < 1 << 30, "lightmap charts do not fit any page");
        page *= 2;
    }
}

/// Packs on a single page of at most `page` x `page`; the layout is the tight bounding box.
fn try_pack(rects: &[(u64, u64)], padding: u32, page: u32, scale: f64) -> Option<Packing> {
    let requests: Vec<PackRequest> = rects
        .iter()
        .map(|&(w, h)| Some(PackRequest { width: u32::try_from(w).ok()?, height: u32::try_from(h).ok()? }))
        .collect::<Option<_>>()?;
    let packed = pack(&requests, padding, page).ok()?;
    if packed.page_sizes.len() > 1 {
        return None;
    }
    let mut width = padding.max(1);
    let mut height = padding.max(1);
    for (r, pl) in requests.iter().zip(&packed.placements) {
        width = width.max(pl.x + r.width + padding);
        height = height.max(pl.y + r.height + padding);
    }
    let origins = packed.placements.iter().map(|pl| (pl.x, pl.y)).collect();
    Some(Packing { scale, width, height, origins })
}

/// Builds the output primitive: one vertex per (chart, vertex) pair, triangle order kept.
fn apply(p: &Primitive, chart_of: &[u32], charts: &[Chart], packing: &Packing) -> Layout {
    let size = DVec2::new(f64::from(packing.width), f64::from(packing.height));
    // UV of every (chart, vertex): rectangle corner + half a texel + scaled projection.
    let mut uv_of: HashMap<(u32, u32), Vec2> = HashMap::new();
    for (c, chart) in charts.iter().enumerate() {
        let (ox, oy) = packing.origins[c];
        let origin = DVec2::new(f64::from(ox), f64::from(oy)) + 0.5;
        for &(v, local) in &chart.vertices {
            uv_of.insert((c as u32, v), ((origin + local * packing.scale) / size).as_vec2());
        }
    }
    let mut new_of: HashMap<(u32, u32), u32> = HashMap::new();
    let mut source: Vec<u32> = Vec::new(); // the original vertex of each new one
    let mut uv1 = Vec::new();
    let mut indices = Vec::with_capacity(chart_of.len() * 3);
    for (t, &c) in chart_of.iter().enumerate() {
        for i in corners(&p.indices, t) {
            let key = (c, i as u32);
            let n = *new_of.entry(key).or_insert_with(|| {
                source.push(i as u32);
                uv1.push(uv_of[&key]);
                (source.len() - 1) as u32
            });
            indices.push(n);
        }
    }
    // Attributes with one entry per vertex follow their vertex; anything else is left out.
    let n = p.positions.len();
    let primitive = Primitive {
        positions: pick(&p.positions, &source),
        normals: if p.normals.len() == n { pick(&p.normals, &source) } else { Vec::new() },
        tangents: p.tangents.as_deref().filter(|v| v.len() == n).map(|v| pick(v, &source)),
        uv0: p.uv0.as_deref().filter(|v| v.len() == n).map(|v| pick(v, &source)),
        uv1: Some(uv1),
        colors: p.colors.as_deref().filter(|v| v.len() == n).map(|v| pick(v, &source)),
        influences: p
            .influences
            .as_ref()
            .filter(|inf| inf.joints.len() == n * MAX_INFLUENCES && inf.weights.len() == n * MAX_INFLUENCES)
            .map(|inf| remap_influences(inf, &source)),
        indices,
        material: p.material,
        bounds: p.bounds,
    };
    Layout { primitive, width: packing.width, height: packing.height, generated: true }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texel::{texel_space, UvTriangle};
    use kiln_scene::procedural::{box_primitive, plane_primitive, skinned_tube};

    /// Charts of a generated layout: triangles joined through vertices with the same position
    /// and the same UV (every chart has vertices of its own, and charts lie apart in UV, so
    /// these are exactly the charts).
    fn chart_ids(layout: &Layout) -> Vec<usize> {
        let p = &layout.primitive;
        let uv = p.uv1.as_ref().unwrap();
        let mut same: HashMap<([u32; 3], [u32; 2]), usize> = HashMap::new();
        let class: Vec<usize> = (0..p.positions.len())
            .map(|i| {
                let next = same.len();
                *same.entry((p.positions[i].to_array().map(f32::to_bits), uv[i].to_array().map(f32::to_bits))).or_insert(next)
            })
            .collect();
        let indices: Vec<u32> = p.indices.iter().map(|&i| class[i as usize] as u32).collect();
        let mut parent: Vec<usize> = (0..same.len()).collect();
        fn find(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for t in indices.chunks_exact(3) {
            for k in 1..3 {
                let (a, b) = (find(&mut parent, t[0] as usize), find(&mut parent, t[k] as usize));
                parent[a.max(b)] = a.min(b);
            }
        }
        indices.chunks_exact(3).map(|t| find(&mut parent, t[0] as usize)).collect()
    }

    /// Conservatively rasterizes every chart and checks that no texel is touched by two, that
    /// texels of different charts have at least `gap` empty texels between them and that
    /// `border` texels along the layout's edges are empty. Returns the number of charts.
    fn check_charts_apart(layout: &Layout, gap: u32, border: u32) -> usize {
        let charts = chart_ids(layout);
        let (w, h) = (layout.width as i64, layout.height as i64);
        let p = &layout.primitive;
        let uv = p.uv1.as_ref().unwrap();
        let mut touched = vec![std::collections::BTreeSet::new(); (w * h) as usize];
        for (t, &chart) in charts.iter().enumerate() {
            let corners = corners(&p.indices, t).map(|i| texel_space(uv[i], layout.width, layout.height));
            let Some(tri) = UvTriangle::new(corners) else { continue };
            for (x, y) in tri.touched_texels(layout.width, layout.height) {
                touched[(i64::from(y) * w + i64::from(x)) as usize].insert(chart);
            }
        }
        let owner: Vec<Option<usize>> = touched
            .into_iter()
            .enumerate()
            .map(|(i, ids)| {
                assert!(ids.len() <= 1, "texel ({}, {}) is touched by charts {ids:?}", i as i64 % w, i as i64 / w);
                ids.first().copied()
            })
            .collect();
        let r = i64::from(gap);
        for y in 0..h {
            for x in 0..w {
                let Some(c) = owner[(y * w + x) as usize] else { continue };
                for yy in (y - r).max(0)..=(y + r).min(h - 1) {
                    for xx in (x - r).max(0)..=(x + r).min(w - 1) {
                        if let Some(d) = owner[(yy * w + xx) as usize] {
                            assert_eq!(c, d, "charts {c} at ({x}, {y}) and {d} at ({xx}, {yy}) are closer than {gap} texels");
                        }
                    }
                }
            }
        }
        let r = i64::from(border);
        for (i, o) in owner.iter().enumerate() {
            if o.is_some() {
                let (x, y) = (i as i64 % w, i as i64 / w);
                assert!(x >= r && y >= r && x < w - r && y < h - r, "texel ({x}, {y}) is inside the border padding");
            }
        }
        charts.iter().collect::<std::collections::BTreeSet<_>>().len()
    }

    /// Every triangle's texel-space area over its surface area, which is tpu^2 when nothing stretches.
    fn area_ratios(layout: &Layout) -> Vec<f64> {
        let p = &layout.primitive;
        (0..p.triangle_count())
            .filter(|&t| surface_area(p, t) > 1e-9)
            .map(|t| {
                uv_area(p.uv1.as_ref().unwrap(), &p.indices, t) * f64::from(layout.width) * f64::from(layout.height) / surface_area(p, t)
            })
            .collect()
    }

    /// Same triangles, same corners, same attributes in the same order.
    fn check_attributes_kept(input: &Primitive, out: &Primitive) {
        assert_eq!(input.indices.len(), out.indices.len());
        for (&i, &o) in input.indices.iter().zip(&out.indices) {
            let (i, o) = (i as usize, o as usize);
            assert_eq!(input.positions[i], out.positions[o]);
            assert_eq!(input.normals[i], out.normals[o]);
            if let Some(uv0) = &input.uv0 {
                assert_eq!(uv0[i], out.uv0.as_ref().unwrap()[o]);
            }
            if let Some(inf) = &input.influences {
                let oi = out.influences.as_ref().unwrap();
                assert_eq!(&inf.weights[i * 8..i * 8 + 8], &oi.weights[o * 8..o * 8 + 8]);
                assert_eq!(&inf.joints[i * 8..i * 8 + 8], &oi.joints[o * 8..o * 8 + 8]);
            }
        }
        assert_eq!(out.uv1.as_ref().unwrap().len(), out.positions.len());
    }

    #[test]
    fn plane_layout_matches_density() {
        // A 2 m plane at 8 texels per unit: 16 texels of surface, +1 for the half-texel
        // inset, + padding on both sides. One planar chart.
        let p = plane_primitive(2.0, 4, None);
        let layout = lightmap_layout(&p, 8.0, 2, 1024);
        assert!(layout.generated);
        assert_eq!((layout.width, layout.height), (16 + 1 + 4, 16 + 1 + 4));
        assert_eq!(check_charts_apart(&layout, 2, 2), 1);
        for r in area_ratios(&layout) {
            assert!((r / 64.0 - 1.0).abs() < 1e-4, "ratio {r}");
        }
        uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
        check_attributes_kept(&p, &layout.primitive);
        // One chart: its shared vertices are not duplicated.
        assert_eq!(layout.primitive.positions.len(), p.positions.len());
    }

    #[test]
    fn box_charts_do_not_overlap_and_keep_padding() {
        let p = box_primitive(Vec3::new(1.0, 0.5, 0.25), None);
        for padding in [0, 1, 3] {
            let layout = lightmap_layout(&p, 16.0, padding, 1024);
            assert!(layout.generated);
            assert_eq!(check_charts_apart(&layout, padding, padding), 6);
            // In fact 2 * padding apart: every packed rectangle has its own padding.
            assert_eq!(check_charts_apart(&layout, 2 * padding, padding), 6);
            uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
            check_attributes_kept(&p, &layout.primitive);
            assert!(layout.width <= 1024 && layout.height <= 1024);
        }
    }

    #[test]
    fn generated_charts_are_isometric() {
        for (p, tpu) in [
            (box_primitive(Vec3::new(1.0, 0.5, 0.25), None), 16.0f32),
            (plane_primitive(3.0, 3, None), 5.0),
            (skinned_tube(2, 5, 7, 2).meshes[0].primitives[0].clone(), 40.0),
        ] {
            let layout = lightmap_layout(&p, tpu, 2, 4096);
            let want = f64::from(tpu * tpu);
            for r in area_ratios(&layout) {
                assert!((r / want - 1.0).abs() < 1e-3, "texel area / surface area {r}, want {want}");
            }
        }
    }

    #[test]
    fn rotated_chart_is_turned_to_its_smallest_box() {
        // A 1 x 1 square rotated 30 degrees in its plane: the chart must come back axis-aligned.
        let mut p = plane_primitive(1.0, 1, None);
        let rot = glam::Quat::from_rotation_y(std::f32::consts::FRAC_PI_6);
        for v in &mut p.positions {
            *v = rot * *v;
        }
        let layout = lightmap_layout(&p, 10.0, 1, 256);
        // Axis-aligned: 10 texels (+1 inset, +1 for rounding noise) + padding; turned 30
        // degrees it would need 13.7.
        assert!(layout.width <= 14 && layout.height <= 14, "{}x{}", layout.width, layout.height);
    }

    #[test]
    fn overlapping_uv1_is_regenerated() {
        // Every quad of the plane maps onto the whole unit square: they all overlap.
        let mut p = plane_primitive(2.0, 2, None);
        p.uv1 = p.uv0.clone();
        let err = uv1_usable(&p, 16, 16).unwrap_err().to_string();
        assert!(err.contains("overlap"), "{err}");
        let layout = lightmap_layout(&p, 8.0, 2, 1024);
        assert!(layout.generated);
        assert_ne!(layout.primitive.uv1, p.uv1);
        uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
        check_attributes_kept(&p, &layout.primitive);
        check_charts_apart(&layout, 2, 2);
    }

    #[test]
    fn good_uv1_is_kept() {
        // One quad over the unit square: 4 m^2 at 8 texels per unit -> a 16 x 16 square.
        let mut p = plane_primitive(2.0, 1, None);
        p.uv1 = p.uv0.clone();
        uv1_usable(&p, 16, 16).unwrap();
        let layout = lightmap_layout(&p, 8.0, 2, 1024);
        assert!(!layout.generated);
        assert_eq!((layout.width, layout.height), (16, 16));
        assert_eq!(layout.primitive.uv1, p.uv1);
        assert_eq!(layout.primitive.indices, p.indices);
        // Clamped to [4, max_size].
        assert_eq!(lightmap_layout(&p, 0.5, 2, 1024).width, 4);
        assert_eq!(lightmap_layout(&p, 100.0, 2, 64).width, 64);

        // A generated layout is itself good: fed back at the same density it is kept.
        let boxed = lightmap_layout(&box_primitive(Vec3::splat(0.5), None), 16.0, 2, 1024);
        let again = lightmap_layout(&boxed.primitive, 16.0, 2, 1024);
        assert!(!again.generated);
        assert_eq!(again.primitive.uv1, boxed.primitive.uv1);
    }

    #[test]
    fn bad_uv1_is_rejected() {
        let mut p = plane_primitive(2.0, 1, None);
        p.uv1 = Some(p.uv0.as_ref().unwrap().iter().map(|t| *t * 1.5).collect());
        assert!(uv1_usable(&p, 16, 16).unwrap_err().to_string().contains("outside"));
        // All corners on one line: collapsed.
        p.uv1 = Some(p.uv0.as_ref().unwrap().iter().map(|t| Vec2::new(t.x, 0.5)).collect());
        assert!(uv1_usable(&p, 16, 16).is_err());
        p.uv1 = Some(vec![Vec2::ZERO; 3]);
        assert!(uv1_usable(&p, 16, 16).unwrap_err().to_string().contains("entries"));
        p.uv1 = None;
        assert!(uv1_usable(&p, 16, 16).is_err());
        assert!(lightmap_layout(&p, 8.0, 1, 64).generated);
    }

    #[test]
    fn shared_edges_and_vertices_are_not_overlaps() {
        // A fan of 8 triangles around a centre that sits exactly on a texel centre, with
        // edges running through texel centres (all exact in binary at 8 x 8).
        let c = Vec2::new(4.5, 4.5);
        let mut p = Primitive::default();
        let mut uv = vec![c];
        p.positions.push(Vec3::new(c.x, 0.0, c.y));
        for k in 0..8 {
            let a = k as f32 * std::f32::consts::FRAC_PI_4;
            let q = c + Vec2::new(a.cos(), a.sin()).round() * 3.0;
            uv.push(q);
            p.positions.push(Vec3::new(q.x, 0.0, q.y));
        }
        for k in 0..8u32 {
            p.indices.extend_from_slice(&[0, 1 + k, 1 + (k + 1) % 8]);
        }
        p.normals = vec![Vec3::Y; p.positions.len()];
        p.uv1 = Some(uv.iter().map(|q| *q / 8.0).collect());
        uv1_usable(&p, 8, 8).unwrap();
        // The same fan with one triangle doubled does overlap.
        p.indices.extend_from_slice(&[0, 1, 2]);
        assert!(uv1_usable(&p, 8, 8).unwrap_err().to_string().contains("overlap"));
    }

    #[test]
    fn duplicated_faces_get_charts_of_their_own() {
        let mut p = plane_primitive(2.0, 2, None);
        let dup = p.indices[..6].to_vec();
        p.indices.extend_from_slice(&dup);
        let layout = lightmap_layout(&p, 8.0, 2, 1024);
        uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
        check_attributes_kept(&p, &layout.primitive);
        // The plane's chart plus the two copies, each moved out on its own.
        assert_eq!(check_charts_apart(&layout, 2, 2), 3);
    }

    #[test]
    fn humanoid_layout_is_valid() {
        let p = kiln_scene::procedural::humanoid(glam::Vec4::ONE).meshes[0].primitives[0].clone();
        let layout = lightmap_layout(&p, 64.0, 2, 2048);
        assert!(layout.generated);
        let charts = check_charts_apart(&layout, 2, 2);
        assert!(charts > 15 && charts <= p.triangle_count(), "{charts} charts");
        uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
        check_attributes_kept(&p, &layout.primitive);
        for r in area_ratios(&layout) {
            assert!((r / (64.0 * 64.0) - 1.0).abs() < 1e-3, "{r}");
        }
    }

    #[test]
    fn shrinks_to_fit_max_size() {
        // 100 m at 8 texels per unit would be 800 texels; 64 is all there is.
        let p = plane_primitive(100.0, 10, None);
        let layout = lightmap_layout(&p, 8.0, 2, 64);
        assert!(layout.width <= 64 && layout.height <= 64, "{}x{}", layout.width, layout.height);
        assert!(layout.width >= 40, "shrunk far more than needed: {}", layout.width);
        uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
        // Many charts (a box at a high density) with a non-power-of-two limit.
        let layout = lightmap_layout(&box_primitive(Vec3::splat(1.0), None), 100.0, 2, 100);
        assert!(layout.width <= 100 && layout.height <= 100);
        check_charts_apart(&layout, 2, 2);
    }

    #[test]
    fn curved_skinned_mesh_gets_many_separate_charts() {
        let p = skinned_tube(3, 6, 8, 3).meshes[0].primitives[0].clone();
        let layout = lightmap_layout(&p, 32.0, 2, 1024);
        assert!(layout.generated);
        // Each of the 8 sides is one flat strip of quads: one chart per side.
        assert_eq!(check_charts_apart(&layout, 2, 2), 8);
        uv1_usable(&layout.primitive, layout.width, layout.height).unwrap();
        check_attributes_kept(&p, &layout.primitive);
    }

    #[test]
    fn empty_primitive_gives_an_empty_layout() {
        let layout = lightmap_layout(&Primitive::default(), 8.0, 2, 1024);
        assert!(layout.generated && layout.primitive.indices.is_empty());
        assert_eq!((layout.width, layout.height), (4, 4));
    }
}
