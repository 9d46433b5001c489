//! Planar charts: connected triangles on one plane, projected onto it without stretch and
//! packed as rectangles (see the parent module's docs).

use super::layout::{corners, mesh_size, rebuild, Layout, CHART_NORMAL_DEGREES, COPLANAR_TOLERANCE, MIN_SIDE, SHRINK};
use crate::texel::centre_overlaps;
use glam::{DVec2, DVec3, Vec2};
use kiln_atlas::{nearest_pot, pack, PackRequest};
use kiln_scene::Primitive;
use std::collections::HashMap;

/// One generated chart: its triangles' corners projected onto its plane.
pub(super) struct Chart {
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

/// Generates, packs and applies planar charts (see the parent module's docs).
pub(super) fn planar_layout(p: &Primitive, texels_per_unit: f32, padding: u32, max_size: u32) -> Layout {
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
pub(super) struct Adjacency {
    /// The welded vertex of every vertex.
    pub(super) welded: Vec<u32>,
    /// Triangles around each welded edge, in triangle order (keeps chart growth
    /// deterministic).
    pub(super) edges: HashMap<(u32, u32), Vec<u32>>,
}

impl Adjacency {
    /// The adjacency of the first `tris` triangles of `p`.
    pub(super) fn new(p: &Primitive, tris: usize) -> Self {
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
pub(super) fn face_normals(pos: &[DVec3], indices: &[u32], tris: usize) -> Vec<Option<DVec3>> {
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
pub(super) fn build_charts(p: &Primitive, alone: &[bool]) -> (Vec<u32>, Vec<Chart>) {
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
    let primitive = rebuild(p, &source, uv1, indices);
    Layout { primitive, width: packing.width, height: packing.height, generated: true }
}
