//! Charts for curved meshes: which primitives need them, and the unwrap by `uvunwrap`
//! (see the parent module's docs).

use super::layout::{rebuild, Layout, CREASE_DEGREES, CURVED_CHART_DEGREES};
use super::planar::{build_charts, face_normals, Adjacency};
use crate::texel::{centre_overlaps, texel_space, UvTriangle};
use glam::{DVec2, DVec3, Vec2};
use kiln_scene::Primitive;
use std::collections::HashMap;

/// Unwraps tried at lower densities before a curved layout gives up on fitting its page.
const MAX_TRIES: usize = 24;

/// Whether `p` has smooth curvature: two of its planar charts meet along an edge at less
/// than [`CREASE_DEGREES`]. Meshes made only of flat faces meeting at creases (rooms, boxes,
/// walls, an eight-sided tube) answer false and keep their exact planar charts.
pub(super) fn is_curved(p: &Primitive) -> bool {
    let tris = p.indices.len() / 3;
    if tris < 2 || p.indices.iter().any(|&i| i as usize >= p.positions.len()) {
        return false;
    }
    let pos: Vec<DVec3> = p.positions.iter().map(|v| v.as_dvec3()).collect();
    let normals = face_normals(&pos, &p.indices, tris);
    let (chart_of, _) = build_charts(p, &vec![false; tris]);
    let adjacency = Adjacency::new(p, tris);
    let min_cos = f64::from(CREASE_DEGREES.to_radians().cos());
    adjacency.edges.values().any(|around| {
        around.iter().enumerate().any(|(k, &a)| {
            around[k + 1..].iter().any(|&b| {
                let (a, b) = (a as usize, b as usize);
                match (normals[a], normals[b]) {
                    (Some(na), Some(nb)) => chart_of[a] != chart_of[b] && na.dot(nb) > min_cos,
                    _ => false,
                }
            })
        })
    })
}

/// Unwraps `p` with `uvunwrap` at `texels_per_unit` (lower when that does not fit
/// `max_size` x `max_size`), `padding` texels around every chart. `None` when it cannot (an
/// error, several pages, texel centres owned twice, charts closer than
/// `2 * padding - 1` texels): the caller falls back to planar charts.
///
/// Vertices are welded by position alone, so charts grow across the vertex splits of UV
/// seams and hard normals; the cone and the distortion checks decide where charts end.
pub(super) fn curved_layout(p: &Primitive, texels_per_unit: f32, padding: u32, max_size: u32) -> Option<Layout> {
    let tris = p.indices.len() / 3;
    let indices = &p.indices[..3 * tris];
    if indices.iter().any(|&i| i as usize >= p.positions.len()) {
        return None;
    }
    let welded = Adjacency::new(p, tris).welded;
    let mut positions = vec![[0.0f32; 3]; welded.iter().map(|&w| w as usize + 1).max().unwrap_or(0)];
    for (v, &w) in welded.iter().enumerate() {
        positions[w as usize] = p.positions[v].to_array();
    }
    let welded_indices: Vec<u32> = indices.iter().map(|&i| welded[i as usize]).collect();
    let mesh = uvunwrap::MeshInput::new(&positions, &welded_indices);
    // uvunwrap's own spacing is occasionally a texel short of kiln's rule (a chart edge on a
    // texel boundary touches the texels on both sides): one more texel of padding settles it.
    (padding..=padding + 1).find_map(|asked| {
        let (atlas, width, height) = unwrap(&mesh, texels_per_unit, asked, max_size)?;
        let layout = apply(p, indices, &atlas, width, height);
        let chart_of: Vec<Option<u32>> =
            atlas.meshes[0].indices.chunks_exact(3).map(|t| atlas.meshes[0].vertices[t[0] as usize].chart).collect();
        let uv1 = layout.primitive.uv1.as_deref().unwrap_or(&[]);
        let apart = charts_apart(uv1, &layout.primitive.indices, &chart_of, (width, height), (2 * padding).saturating_sub(1), padding);
        (apart && centre_overlaps(uv1, &layout.primitive.indices, width, height, 1).is_empty()).then_some(layout)
    })
}

/// The unwrap at `texels_per_unit`, or at a lower density that fits `max_size` once framed;
/// with the framed layout's size. `None` when it fails or cannot fit.
///
/// The density drops to what the page's size asks for, then by 5% at a time (uvunwrap's own
/// automatic density spaces charts more tightly than kiln's rule allows).
fn unwrap(mesh: &uvunwrap::MeshInput, texels_per_unit: f32, padding: u32, max_size: u32) -> Option<(uvunwrap::Atlas, u32, u32)> {
    // The page uvunwrap may fill: the layout adds a frame of one texel (see `apply`).
    let page = max_size.checked_sub(2).filter(|&s| s > 2 * padding)?;
    let mut density = texels_per_unit;
    for _ in 0..MAX_TRIES {
        let options = uvunwrap::Options {
            max_chart_angle: CURVED_CHART_DEGREES,
            density: uvunwrap::Density::Fixed { texels_per_unit: density, page_size: None },
            padding,
            ..Default::default()
        };
        let atlas = uvunwrap::generate(&[*mesh], &options).ok()?;
        let side = atlas.width.max(atlas.height);
        if side <= page {
            let whole = atlas.page_count == 1 && atlas.meshes.first().is_some_and(|m| m.indices.len() == mesh.indices.len());
            let (width, height) = (atlas.width + 2, atlas.height + 2);
            return whole.then_some((atlas, width, height));
        }
        density *= (f64::from(page) / f64::from(side)).min(0.95) as f32;
    }
    None
}

/// The layout of an unwrap: one vertex per (input vertex, unwrapped vertex) pair (the
/// unwrapped one says where its chart put it, the input one which attributes it has), in a
/// `width` x `height` rectangle: the unwrap's page with a frame of one texel around it.
///
/// uvunwrap puts a chart's corner on a texel boundary `padding` texels from its page's edge,
/// which also touches the texel before it; the frame keeps every touched texel `padding`
/// from the layout's edges, as the planar charts are.
fn apply(p: &Primitive, indices: &[u32], atlas: &uvunwrap::Atlas, width: u32, height: u32) -> Layout {
    let out = &atlas.meshes[0];
    let page = DVec2::new(f64::from(atlas.width), f64::from(atlas.height));
    let size = DVec2::new(f64::from(width), f64::from(height));
    let mut new_of: HashMap<(u32, u32), u32> = HashMap::new();
    let mut source = Vec::new();
    let mut uv1 = Vec::new();
    let mut new_indices = Vec::with_capacity(indices.len());
    for (k, &i) in indices.iter().enumerate() {
        let o = out.indices[k];
        let n = *new_of.entry((i, o)).or_insert_with(|| {
            source.push(i);
            let texel = DVec2::from(out.vertices[o as usize].uv.map(f64::from)) * page;
            uv1.push(((texel + 1.0) / size).as_vec2());
            (source.len() - 1) as u32
        });
        new_indices.push(n);
    }
    Layout { primitive: rebuild(p, &source, uv1, new_indices), width, height, generated: true }
}

/// Whether no texel is touched by two charts (`chart_of` each triangle, `None` for those
/// without a chart), texels of different charts have at least `gap` empty texels between
/// them, and none lies within `border` texels of the layout's edges.
fn charts_apart(uv: &[Vec2], indices: &[u32], chart_of: &[Option<u32>], (w, h): (u32, u32), gap: u32, border: u32) -> bool {
    let mut owner = vec![u32::MAX; w as usize * h as usize];
    for (t, c) in chart_of.iter().enumerate() {
        let Some(c) = *c else { continue };
        let corners = [0, 1, 2].map(|k| texel_space(uv[indices[3 * t + k] as usize], w, h));
        let Some(tri) = UvTriangle::new(corners) else { continue };
        for (x, y) in tri.touched_texels(w, h) {
            let inside = x >= border && y >= border && x + border < w && y + border < h;
            let o = &mut owner[y as usize * w as usize + x as usize];
            if !inside || (*o != u32::MAX && *o != c) {
                return false;
            }
            *o = c;
        }
    }
    let r = i64::from(gap);
    let (wi, hi) = (i64::from(w), i64::from(h));
    (0..hi).all(|y| {
        (0..wi).all(|x| {
            let c = owner[(y * wi + x) as usize];
            c == u32::MAX
                || ((y - r).max(0)..=(y + r).min(hi - 1)).all(|yy| {
                    ((x - r).max(0)..=(x + r).min(wi - 1)).all(|xx| matches!(owner[(yy * wi + xx) as usize], o if o == u32::MAX || o == c))
                })
        })
    })
}
