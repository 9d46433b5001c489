//! Stage 9, seams: seam stitching. Where a smooth surface is cut into two charts, the texels along
//! each side are lit on their own side only, and dilation extends each side outwards on its
//! own, so a bilinear lookup at the same point of the surface gives two values: a visible line
//! on curved meshes. After dilation, the texels that both sides' bilinear footprints read
//! are nudged, pair of sample points by pair, towards the two lookups' mean, as Unity's and
//! Bakery's seam fixes do.
//!
//! Only seams whose two sides have the same vertex normals are stitched: a crease (a box's
//! edge) is meant to show, and faceted meshes keep their bytes.

use super::ctx::BakeCtx;
use glam::{Vec2, Vec3};
use kiln_scene::Primitive;
use std::collections::BTreeMap;

/// Passes over every pair of sample points; each brings the two lookups closer.
const PASSES: usize = 16;
/// Sample points per texel of seam length.
const SAMPLES_PER_TEXEL: f32 = 2.0;
/// Two vertex normals are the same direction when their dot product is above this.
const SAME_NORMAL: f32 = 0.9995;

/// A vertex position as welding compares it (bits, with -0.0 taken as 0.0).
type Welded = [u32; 3];

/// The triangles along one welded edge: the first one's index, then each side's (end 0,
/// end 1) vertices.
type EdgeSides = (usize, Vec<[u32; 2]>);

/// One point of a seam seen from both sides: texel-space positions on one page.
struct Pair {
    page: usize,
    a: Vec2,
    b: Vec2,
}

/// Stitches every layer's pages along the smooth seams of every placed instance.
pub(super) fn stitch(ctx: &BakeCtx, layers: &mut [(kiln_scene::LayerKind, Vec<Vec<[f32; 3]>>)]) {
    let pairs = seam_pairs(ctx);
    if pairs.is_empty() {
        return;
    }
    for (_, pages) in layers.iter_mut() {
        for _ in 0..PASSES {
            for pair in &pairs {
                let (w, h) = ctx.page_sizes[pair.page];
                let page = &mut pages[pair.page];
                let fa = footprint(pair.a, w, h);
                let fb = footprint(pair.b, w, h);
                let half = (lookup(page, &fb) - lookup(page, &fa)) * 0.5;
                nudge(page, &fa, half);
                nudge(page, &fb, -half);
            }
        }
    }
}

/// The bilinear footprint of texel-space point `p`: four texels and their weights, clamped
/// to the page as a GPU's `CLAMP_TO_EDGE` does.
fn footprint(p: Vec2, w: u32, h: u32) -> [(usize, f32); 4] {
    let f = (p - 0.5).clamp(Vec2::ZERO, Vec2::new(w as f32 - 1.0, h as f32 - 1.0));
    let (x0, y0) = (f.x.floor() as u32, f.y.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (tx, ty) = (f.x - x0 as f32, f.y - y0 as f32);
    let at = |x: u32, y: u32| (y * w + x) as usize;
    [(at(x0, y0), (1.0 - tx) * (1.0 - ty)), (at(x1, y0), tx * (1.0 - ty)), (at(x0, y1), (1.0 - tx) * ty), (at(x1, y1), tx * ty)]
}

fn lookup(page: &[[f32; 3]], f: &[(usize, f32); 4]) -> Vec3 {
    f.iter().map(|&(i, w)| Vec3::from_array(page[i]) * w).sum()
}

/// Moves the footprint's lookup by `delta`, each texel in proportion to its weight (the
/// smallest change that does so).
fn nudge(page: &mut [[f32; 3]], f: &[(usize, f32); 4], delta: Vec3) {
    let norm: f32 = f.iter().map(|&(_, w)| w * w).sum();
    if norm <= 0.0 {
        return;
    }
    for &(i, w) in f {
        page[i] = (Vec3::from_array(page[i]) + delta * (w / norm)).max(Vec3::ZERO).to_array();
    }
}

/// Every instance's smooth seams as sample pairs, in instance and edge order.
fn seam_pairs(ctx: &BakeCtx) -> Vec<Pair> {
    let mut pairs = Vec::new();
    for placed in &ctx.placed {
        let layout = &ctx.layouts[&placed.mesh];
        let (pw, ph) = ctx.page_sizes[placed.page];
        let origin = Vec2::new(placed.x as f32, placed.y as f32);
        let to_page = |uv: Vec2| origin + uv * Vec2::new(layout.width as f32, layout.height as f32);
        for p in &layout.primitives {
            for [a0, a1, b0, b1] in smooth_seams(p) {
                let (a0, a1, b0, b1) = (to_page(a0), to_page(a1), to_page(b0), to_page(b1));
                let texels = a0.distance(a1).max(b0.distance(b1));
                let n = ((texels * SAMPLES_PER_TEXEL).ceil() as usize).max(1);
                for k in 0..n {
                    let t = (k as f32 + 0.5) / n as f32;
                    let (a, b) = (a0.lerp(a1, t), b0.lerp(b1, t));
                    if a.x < pw as f32 && a.y < ph as f32 && b.x < pw as f32 && b.y < ph as f32 {
                        pairs.push(Pair { page: placed.page, a, b });
                    }
                }
            }
        }
    }
    pairs
}

/// Edges of `p` (ends welded by position) shared by exactly two triangles that give them
/// different TEXCOORD_1 but the same normals: `[uv of end 0 on side A, end 1 on A, end 0 on
/// B, end 1 on B]`, in the order the edges first appear.
fn smooth_seams(p: &Primitive) -> Vec<[Vec2; 4]> {
    let (Some(uv), true) = (p.uv1.as_deref(), p.normals.len() == p.positions.len()) else { return Vec::new() };
    let key = |i: u32| p.positions[i as usize].to_array().map(|c| if c == 0.0 { 0 } else { c.to_bits() });
    let mut edges: BTreeMap<(Welded, Welded), EdgeSides> = BTreeMap::new();
    for (t, tri) in p.indices.chunks_exact(3).enumerate() {
        for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
            let (a, b) = if key(a) <= key(b) { (a, b) } else { (b, a) };
            if key(a) != key(b) {
                edges.entry((key(a), key(b))).or_insert((t, Vec::new())).1.push([a, b]);
            }
        }
    }
    let smooth = |s: [u32; 2], o: [u32; 2]| (0..2).all(|k| p.normals[s[k] as usize].dot(p.normals[o[k] as usize]) > SAME_NORMAL);
    let mut seams: Vec<(usize, [Vec2; 4])> = edges
        .into_values()
        .flat_map(|(first, sides)| {
            // Two sides; or four where a double-sided surface's back twins run along the
            // front's edge (the pairs that face the same way are the two seams).
            let pairs: Vec<([u32; 2], [u32; 2])> = match sides[..] {
                [s, o] => vec![(s, o)],
                [a, b, c, d] if smooth(a, b) && smooth(c, d) => vec![(a, b), (c, d)],
                [a, b, c, d] if smooth(a, c) && smooth(b, d) => vec![(a, c), (b, d)],
                [a, b, c, d] if smooth(a, d) && smooth(b, c) => vec![(a, d), (b, c)],
                _ => Vec::new(),
            };
            pairs.into_iter().filter_map(move |(s, o)| {
                let cut = (0..2).any(|k| uv[s[k] as usize] != uv[o[k] as usize]);
                (smooth(s, o) && cut).then(|| (first, [uv[s[0] as usize], uv[s[1] as usize], uv[o[0] as usize], uv[o[1] as usize]]))
            })
        })
        .collect();
    seams.sort_by_key(|s| s.0);
    seams.into_iter().map(|s| s.1).collect()
}
