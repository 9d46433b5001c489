//! Adjacency and per-light volume index lists.

use glam::{Vec3, Vec4};
use std::collections::HashMap;

/// A pair of opposite uses of an edge: `a -> b` in `t0`, `b -> a` in `t1` (an edge of a closed
/// mesh has one such pair, or one per closed part meeting there).
#[derive(Clone, Copy, Debug)]
struct ManifoldEdge {
    a: u32,
    b: u32,
    t0: u32,
    t1: u32,
}

/// Meshes under this many triangles are their own proxy: there is little to gain.
#[cfg(feature = "proxy")]
const MIN_PROXY_TRIANGLES: usize = 64;

/// Welds positions equal to the bit (+0.0 and -0.0 alike): the distinct positions, and for
/// each input vertex the index of its welded one.
fn weld(positions: &[Vec3]) -> (Vec<Vec3>, Vec<u32>) {
    let mut weld: HashMap<[u32; 3], u32> = HashMap::with_capacity(positions.len());
    let mut welded = Vec::new();
    let remap = positions
        .iter()
        .map(|p| {
            let key = [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()];
            *weld.entry(key).or_insert_with(|| {
                welded.push(*p);
                welded.len() as u32 - 1
            })
        })
        .collect();
    (welded, remap)
}

/// Which parts of the volume to emit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VolumeParts {
    /// Front and back caps, needed for z-fail counting.
    pub caps: bool,
    /// The extruded vertices end at a finite distance (the vertex shader's extent), so a
    /// directional light's back cap no longer collapses to a point and must be drawn.
    pub finite: bool,
}

/// A shadow caster: welded positions, triangles, adjacency and triangle planes.
#[derive(Clone, Debug)]
pub struct CasterMesh {
    /// Welded positions (mesh space).
    pub positions: Vec<Vec3>,
    /// For each original vertex, its welded index.
    pub remap: Vec<u32>,
    /// Non-degenerate triangles as welded indices, in the mesh's winding.
    pub triangles: Vec<[u32; 3]>,
    /// Triangle planes (unnormalised normal, offset): `dot(n, p) + d`.
    planes: Vec<Vec4>,
    /// Per welded vertex, the longest edge of the triangles it is on (0 for a vertex on
    /// none): every point of those triangles lies within it of the vertex.
    spreads: Vec<f32>,
    edges: Vec<ManifoldEdge>,
    /// Edges of non-closed meshes: (a, b) with a < b, and the range of their uses.
    open_edges: Vec<(u32, u32, u32, u32)>,
    /// (triangle, +1 if it runs a -> b, -1 if b -> a), grouped per open edge.
    open_uses: Vec<(u32, i8)>,
    /// Every edge is shared by exactly two oppositely wound triangles, so the cheaper
    /// closed-mesh construction applies (see the crate docs).
    pub closed: bool,
}

impl CasterMesh {
    /// Builds adjacency for a triangle list. Positions equal to the bit are welded, so the
    /// seams of UV and normal splits do not open the mesh. Degenerate triangles are dropped.
    pub fn new(positions: &[Vec3], indices: &[u32]) -> Self {
        let (welded, remap) = weld(positions);
        let triangles = indices.chunks_exact(3).map(|t| [remap[t[0] as usize], remap[t[1] as usize], remap[t[2] as usize]]).collect();
        Self::from_parts(welded, remap, triangles)
    }

    /// A coarser stand-in for the mesh's volumes (a shadow proxy): the welded mesh simplified
    /// by meshoptimizer's edge collapse to at most a quarter of its triangles, its surface
    /// moving at most `max_error` (relative to the mesh's extent). Its vertices are a subset
    /// of the mesh's, so [`CasterMesh::set_positions`] takes the same skinned positions. Fewer
    /// triangles mean fewer silhouette edges: fewer, wider side quads to rasterise. Returns
    /// the full mesh where simplifying gains under a fifth of the triangles, or would open a
    /// closed mesh (the open construction costs more than it saves).
    #[cfg(feature = "proxy")]
    pub fn proxy(positions: &[Vec3], indices: &[u32], max_error: f32) -> Self {
        let full = Self::new(positions, indices);
        if full.triangles.len() < MIN_PROXY_TRIANGLES {
            return full;
        }
        let flat: Vec<u32> = full.triangles.iter().flatten().copied().collect();
        let points: Vec<[f32; 3]> = full.positions.iter().map(|p| p.to_array()).collect();
        let target = flat.len() / 4 / 3 * 3;
        let simplified = meshopt::simplify_decoder(&flat, &points, target, max_error, meshopt::SimplifyOptions::None, None);
        let triangles: Vec<[u32; 3]> = simplified.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
        if triangles.len() * 5 > full.triangles.len() * 4 {
            return full;
        }
        let proxy = Self::from_parts(full.positions.clone(), full.remap.clone(), triangles);
        if full.closed && !proxy.closed {
            return full;
        }
        proxy
    }

    /// A caster from its welded parts, as [`CasterMesh::positions`], [`CasterMesh::remap`]
    /// and [`CasterMesh::triangles`] hold them (degenerate triangles dropped): the same mesh
    /// again, as `kiln web`'s page rebuilds the casters kiln web wrote.
    pub fn from_parts(welded: Vec<Vec3>, remap: Vec<u32>, triangles: Vec<[u32; 3]>) -> Self {
        let triangles: Vec<[u32; 3]> = triangles.into_iter().filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]).collect();
        // Directed uses per undirected edge.
        let mut uses: HashMap<(u32, u32), Vec<(u32, i8)>> = HashMap::with_capacity(triangles.len() * 2);
        for (ti, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (key, dir) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
                uses.entry(key).or_default().push((ti as u32, dir));
            }
        }
        // Closed: every edge's uses pair up in opposite directions. Two closed parts that
        // meet along an edge (limbs whose caps share welded points) stay closed, the edge
        // taking one pair of uses per part: the closed construction emits, per edge, the
        // net count of its light-facing uses whichever way the uses are paired, and so
        // counts the facing surfaces a shadow ray crosses, the same as for separate parts.
        let closed = uses.values().all(|u| u.iter().map(|x| x.1 as i32).sum::<i32>() == 0);
        let mut keys: Vec<(u32, u32)> = uses.keys().copied().collect();
        keys.sort_unstable(); // deterministic volume index order
        let mut mesh = Self {
            positions: welded,
            remap,
            triangles,
            planes: Vec::new(),
            spreads: Vec::new(),
            edges: Vec::new(),
            open_edges: Vec::new(),
            open_uses: Vec::new(),
            closed,
        };
        for (a, b) in keys {
            let u = &uses[&(a, b)];
            if closed {
                let fwd = u.iter().filter(|x| x.1 == 1).map(|x| x.0);
                let back = u.iter().filter(|x| x.1 == -1).map(|x| x.0);
                for (t0, t1) in fwd.zip(back) {
                    mesh.edges.push(ManifoldEdge { a, b, t0, t1 });
                }
            } else {
                let start = mesh.open_uses.len() as u32;
                mesh.open_uses.extend_from_slice(u);
                mesh.open_edges.push((a, b, start, mesh.open_uses.len() as u32));
            }
        }
        mesh.update_planes();
        mesh
    }

    /// New positions for the original (unwelded) vertices, as skinning produces each frame.
    pub fn set_positions(&mut self, original: &[Vec3]) {
        for (i, &w) in self.remap.iter().enumerate() {
            self.positions[w as usize] = original[i];
        }
        self.update_planes();
    }

    fn update_planes(&mut self) {
        let p = &self.positions;
        self.spreads.clear();
        self.spreads.resize(p.len(), 0.0);
        for t in &self.triangles {
            let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
            let longest = a.distance_squared(b).max(b.distance_squared(c)).max(c.distance_squared(a));
            for &v in t {
                let s = &mut self.spreads[v as usize];
                *s = s.max(longest);
            }
        }
        for s in &mut self.spreads {
            *s = s.sqrt();
        }
        self.planes = self
            .triangles
            .iter()
            .map(|t| {
                let n = (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]);
                n.extend(-n.dot(p[t[0] as usize]))
            })
            .collect();
    }

    /// Welded vertices: half the length of [`CasterMesh::volume_vertices`], and the offset of
    /// the extruded copies in its index space.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// The volume vertex buffer: each welded position with w = 1, then again to be extruded,
    /// with w = minus its spread (w <= 0): the longest edge of the triangles it is on, so
    /// that the volume shader can end each extruded vertex as soon as the rays through its
    /// own triangles have left the scene, rather than by the mesh's longest edge.
    pub fn volume_vertices(&self) -> Vec<[f32; 4]> {
        let near = self.positions.iter().map(|p| [p.x, p.y, p.z, 1.0]);
        let far = self.positions.iter().zip(&self.spreads).map(|(p, s)| [p.x, p.y, p.z, -s]);
        near.chain(far).collect()
    }

    /// Per welded vertex, the longest edge of the triangles it is on (mesh space).
    pub fn spreads(&self) -> &[f32] {
        &self.spreads
    }

    /// Appends the volume's triangles for `light` (mesh space: xyz position and w = 1, or
    /// the direction towards a directional light and w = 0) to `out`. `mirrored` is set when
    /// the mesh's transform flips orientation (negative determinant). Returns the number of
    /// silhouette side quads.
    pub fn volume_indices(&self, light: Vec4, mirrored: bool, parts: VolumeParts, out: &mut Vec<u32>) -> usize {
        let n = self.positions.len() as u32;
        let sign = if mirrored { -1.0 } else { 1.0 };
        // A plane faces the light when the light is on its positive side.
        let facing = |t: u32| sign * self.planes[t as usize].dot(light) > 0.0;
        let far_cap = light.w != 0.0 || parts.finite;
        let mut quads = 0;
        let mut side = |a: u32, b: u32, out: &mut Vec<u32>| {
            // Edge a -> b of a light-facing triangle: (a, a', b') and (a, b', b), outward.
            out.extend_from_slice(&[a, a + n, b + n, a, b + n, b]);
            quads += 1;
        };
        let cap = |t: [u32; 3], turned: bool, out: &mut Vec<u32>| {
            let [a, b, c] = if turned { [t[0], t[2], t[1]] } else { t };
            out.extend_from_slice(&[a, b, c]);
            if far_cap {
                // The back cap; at infinity a directional light's collapses to a point.
                out.extend_from_slice(&[a + n, c + n, b + n]);
            }
        };
        if self.closed {
            for e in &self.edges {
                // A mirroring transform reverses every winding, so the edge runs the other way.
                match (facing(e.t0) != mirrored, facing(e.t1) != mirrored) {
                    _ if facing(e.t0) == facing(e.t1) => {}
                    (true, _) => side(e.a, e.b, out),
                    _ => side(e.b, e.a, out),
                }
            }
            if parts.caps {
                for (ti, t) in self.triangles.iter().enumerate() {
                    if facing(ti as u32) {
                        cap(*t, mirrored, out);
                    }
                }
            }
        } else {
            for &(a, b, start, end) in &self.open_edges {
                // Turned triangles: a non-facing one runs its edges backwards.
                let net: i32 = self.open_uses[start as usize..end as usize]
                    .iter()
                    .map(|&(t, dir)| if facing(t) { dir as i32 } else { -(dir as i32) })
                    .sum();
                let (from, to) = if (net > 0) != mirrored { (a, b) } else { (b, a) };
                for _ in 0..net.unsigned_abs() {
                    side(from, to, out);
                }
            }
            if parts.caps {
                for (ti, t) in self.triangles.iter().enumerate() {
                    cap(*t, facing(ti as u32) == mirrored, out);
                }
            }
        }
        quads
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube made of 6 quads with 24 unwelded vertices (like an exported mesh).
    fn cube() -> (Vec<Vec3>, Vec<u32>) {
        let mut pos = Vec::new();
        let mut idx = Vec::new();
        for axis in 0..3 {
            for sign in [1.0f32, -1.0] {
                let n = Vec3::from_array(std::array::from_fn(|i| if i == axis { sign } else { 0.0 }));
                let u = Vec3::from_array(std::array::from_fn(|i| if i == (axis + 1) % 3 { 1.0 } else { 0.0 }));
                let v = n.cross(u);
                let base = pos.len() as u32;
                for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    pos.push((n + u * a + v * b) * 0.5);
                }
                idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
            }
        }
        (pos, idx)
    }

    /// Extrudes w = 0 vertices a finite distance so the volume can be checked as a solid. A
    /// directional light sends them all to one point at infinity: here one far apex.
    fn finite(mesh: &CasterMesh, light: Vec4, idx: &[u32]) -> Vec<[Vec3; 3]> {
        let n = mesh.positions.len() as u32;
        let at = |i: u32| {
            if i < n {
                mesh.positions[i as usize]
            } else if light.w == 0.0 {
                -light.truncate().normalize() * 1000.0
            } else {
                let p = mesh.positions[(i - n) as usize];
                p + (p - light.truncate()).normalize() * 100.0
            }
        };
        idx.chunks_exact(3).map(|t| [at(t[0]), at(t[1]), at(t[2])]).collect()
    }

    /// Indices with every extruded vertex of a directional light merged into one.
    fn merged(mesh: &CasterMesh, light: Vec4, idx: &[u32]) -> Vec<u32> {
        let n = mesh.positions.len() as u32;
        idx.iter().map(|&i| if light.w == 0.0 && i >= n { n } else { i }).collect()
    }

    /// Signed volume by the divergence theorem: positive when faces point outwards.
    fn signed_volume(tris: &[[Vec3; 3]]) -> f32 {
        tris.iter().map(|t| t[0].dot(t[1].cross(t[2])) / 6.0).sum()
    }

    /// Every directed edge is matched by its reverse: a closed, consistently oriented surface.
    fn is_closed(idx: &[u32]) -> bool {
        let mut count: HashMap<(u32, u32), i32> = HashMap::new();
        for t in idx.chunks_exact(3) {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a == b {
                    continue;
                }
                *count.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
            }
        }
        count.values().all(|&c| c == 0)
    }

    #[test]
    fn a_welded_cube_is_closed_and_has_a_four_edge_silhouette_from_above() {
        let (p, i) = cube();
        let m = CasterMesh::new(&p, &i);
        assert!(m.closed);
        assert_eq!(m.vertex_count(), 8);
        let mut out = Vec::new();
        // Light straight above: the top face (two triangles) faces it; four side edges.
        let quads = m.volume_indices(Vec4::new(0.0, 5.0, 0.0, 1.0), false, VolumeParts { caps: true, finite: false }, &mut out);
        assert_eq!(quads, 4);
        assert!(is_closed(&out));
        let vol = signed_volume(&finite(&m, Vec4::new(0.0, 5.0, 0.0, 1.0), &out));
        assert!(vol > 0.0, "volume faces point inwards ({vol})");
        // From a corner direction three faces face the light: a six-edge silhouette.
        out.clear();
        let quads = m.volume_indices(Vec4::new(4.0, 5.0, 6.0, 1.0), false, VolumeParts { caps: true, finite: false }, &mut out);
        assert_eq!(quads, 6);
        assert!(is_closed(&out) && signed_volume(&finite(&m, Vec4::new(4.0, 5.0, 6.0, 1.0), &out)) > 0.0);
    }

    #[test]
    fn a_mirrored_transform_keeps_the_volume_outward() {
        let (p, i) = cube();
        // Mirror x in the mesh data itself and say so, as a negative-determinant node would.
        let mirrored: Vec<Vec3> = p.iter().map(|v| Vec3::new(-v.x, v.y, v.z)).collect();
        let m = CasterMesh::new(&mirrored, &i);
        let light = Vec4::new(1.0, 5.0, 2.0, 1.0);
        let mut out = Vec::new();
        m.volume_indices(light, true, VolumeParts { caps: true, finite: false }, &mut out);
        assert!(is_closed(&out));
        assert!(signed_volume(&finite(&m, light, &out)) > 0.0);
    }

    #[test]
    fn an_open_box_casts_a_closed_volume_from_both_sides() {
        let (p, i) = cube();
        // Remove the top face (+Y quad is the third face: axis 1, sign +1).
        let idx: Vec<u32> = i.chunks_exact(6).enumerate().filter(|(f, _)| *f != 2).flat_map(|(_, q)| q.to_vec()).collect();
        let m = CasterMesh::new(&p, &idx);
        assert!(!m.closed);
        for light in [Vec4::new(0.0, 5.0, 0.0, 1.0), Vec4::new(3.0, -4.0, 1.0, 1.0), Vec4::new(0.3, 1.0, 0.2, 0.0)] {
            let mut out = Vec::new();
            m.volume_indices(light, false, VolumeParts { caps: true, finite: false }, &mut out);
            assert!(is_closed(&merged(&m, light, &out)), "open box volume not closed for light {light}");
            assert!(signed_volume(&finite(&m, light, &out)) > 0.0);
        }
    }

    /// A directional light's volume ended at a finite distance (every vertex moved the same
    /// way) gets its back cap and is a closed solid, for a closed and an open mesh.
    #[test]
    fn a_finite_directional_volume_is_closed_by_its_back_cap() {
        let (p, i) = cube();
        let open: Vec<u32> = i.chunks_exact(6).enumerate().filter(|(f, _)| *f != 2).flat_map(|(_, q)| q.to_vec()).collect();
        let light = Vec4::new(0.3, 1.0, 0.2, 0.0);
        let away = -light.truncate().normalize() * 7.0;
        for idx in [i.clone(), open] {
            let m = CasterMesh::new(&p, &idx);
            let mut out = Vec::new();
            m.volume_indices(light, false, VolumeParts { caps: true, finite: true }, &mut out);
            assert!(is_closed(&out), "closed mesh {}: not closed", m.closed);
            let n = m.positions.len() as u32;
            let at = |k: u32| if k < n { m.positions[k as usize] } else { m.positions[(k - n) as usize] + away };
            let tris: Vec<[Vec3; 3]> = out.chunks_exact(3).map(|t| [at(t[0]), at(t[1]), at(t[2])]).collect();
            assert!(signed_volume(&tris) > 0.0);
        }
    }

    #[test]
    fn a_single_quad_casts_whichever_side_faces_the_light() {
        let p = vec![Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(-1.0, 0.0, 1.0)];
        // Wound to face -Y.
        let idx = vec![0, 1, 2, 0, 2, 3];
        let m = CasterMesh::new(&p, &idx);
        for light in [Vec4::new(0.0, 3.0, 0.0, 1.0), Vec4::new(0.0, -3.0, 0.0, 1.0)] {
            let mut out = Vec::new();
            let quads = m.volume_indices(light, false, VolumeParts { caps: true, finite: false }, &mut out);
            assert_eq!(quads, 4, "the quad's outline");
            assert!(is_closed(&out));
            assert!(signed_volume(&finite(&m, light, &out)) > 0.0);
        }
    }

    #[test]
    fn z_pass_emits_sides_only() {
        let (p, i) = cube();
        let m = CasterMesh::new(&p, &i);
        let mut out = Vec::new();
        m.volume_indices(Vec4::new(0.0, 5.0, 0.0, 1.0), false, VolumeParts { caps: false, finite: false }, &mut out);
        assert_eq!(out.len(), 4 * 6);
    }

    #[test]
    fn skinned_positions_update_the_planes() {
        let (p, i) = cube();
        let mut m = CasterMesh::new(&p, &i);
        // Flip the cube upside down by moving every vertex: the bottom now faces +Y.
        let moved: Vec<Vec3> = p.iter().map(|v| Vec3::new(v.x, -v.y, -v.z)).collect();
        m.set_positions(&moved);
        let mut out = Vec::new();
        m.volume_indices(Vec4::new(0.0, 5.0, 0.0, 1.0), false, VolumeParts { caps: true, finite: false }, &mut out);
        assert!(is_closed(&out));
        assert!(signed_volume(&finite(&m, Vec4::new(0.0, 5.0, 0.0, 1.0), &out)) > 0.0);
    }

    /// A unit UV sphere with its seam column duplicated, as exporters write it.
    fn sphere(rings: u32, sides: u32) -> (Vec<Vec3>, Vec<u32>) {
        let mut pos = Vec::new();
        for i in 0..=rings {
            let th = std::f32::consts::PI * i as f32 / rings as f32;
            // Exactly one point at each pole, so the poles weld shut.
            let (r, y) = if i == 0 || i == rings { (0.0, th.cos().signum()) } else { (th.sin(), th.cos()) };
            for j in 0..=sides {
                let ph = std::f32::consts::TAU * (j % sides) as f32 / sides as f32;
                pos.push(Vec3::new(r * ph.cos(), y, r * ph.sin()));
            }
        }
        let mut idx = Vec::new();
        for i in 0..rings {
            for j in 0..sides {
                let (a, b) = (i * (sides + 1) + j, i * (sides + 1) + j + 1);
                let (c, d) = (a + sides + 1, b + sides + 1);
                idx.extend_from_slice(&[a, b, c, b, d, c]);
            }
        }
        (pos, idx)
    }

    #[test]
    fn a_proxy_is_a_closed_coarser_mesh_close_to_the_surface() {
        let (p, i) = sphere(24, 48);
        let full = CasterMesh::new(&p, &i);
        let proxy = CasterMesh::proxy(&p, &i, 0.01);
        assert!(full.closed && proxy.closed, "the sphere ({}) and its proxy ({}) are closed", full.closed, proxy.closed);
        assert!(proxy.triangles.len() * 4 <= full.triangles.len() + 8, "{} of {} triangles", proxy.triangles.len(), full.triangles.len());
        // Its corners are the sphere's own vertices; its faces stay within the error (1% of
        // the extent of 2, plus the flattening of a face with corners on the sphere).
        for t in &proxy.triangles {
            let centre = t.iter().map(|&k| proxy.positions[k as usize]).sum::<Vec3>() / 3.0;
            assert!(centre.length() > 0.9, "a proxy face sinks to {} of the radius", centre.length());
        }
        // Skinned positions reach it through the same remap.
        let mut moved = proxy.clone();
        moved.set_positions(&p.iter().map(|v| *v * 2.0).collect::<Vec<_>>());
        assert_eq!(moved.positions[proxy.triangles[0][0] as usize], proxy.positions[proxy.triangles[0][0] as usize] * 2.0);
        // Its volume is a closed solid with fewer side quads.
        let light = Vec4::new(3.0, 2.0, 1.0, 1.0);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let full_quads = full.volume_indices(light, false, VolumeParts { caps: true, finite: false }, &mut a);
        let proxy_quads = proxy.volume_indices(light, false, VolumeParts { caps: true, finite: false }, &mut b);
        assert!(is_closed(&b) && signed_volume(&finite(&proxy, light, &b)) > 0.0);
        assert!(proxy_quads * 3 < full_quads * 2, "{proxy_quads} side quads against {full_quads}");
    }

    #[test]
    fn small_meshes_are_their_own_proxy() {
        let (p, i) = cube();
        let proxy = CasterMesh::proxy(&p, &i, 0.01);
        assert_eq!(proxy.triangles, CasterMesh::new(&p, &i).triangles);
    }

    #[test]
    fn two_closed_parts_meeting_along_an_edge_stay_closed() {
        // Two cubes touching along one edge (welded, that edge has four uses), as the walker's
        // shoulder and upper arm meet along two spokes of their end caps.
        let (p, i) = cube();
        let mut pos = p.clone();
        pos.extend(p.iter().map(|v| *v + Vec3::new(1.0, 1.0, 0.0)));
        let mut idx = i.clone();
        idx.extend(i.iter().map(|k| k + p.len() as u32));
        let both = CasterMesh::new(&pos, &idx);
        assert!(both.closed, "every edge's uses pair up in opposite directions");
        let one = CasterMesh::new(&p, &i);
        for light in [Vec4::new(0.3, 5.0, 0.2, 1.0), Vec4::new(4.0, 2.0, 6.0, 1.0), Vec4::new(-1.0, 3.0, 0.5, 0.0)] {
            let (mut out, mut single) = (Vec::new(), Vec::new());
            let parts = VolumeParts { caps: true, finite: false };
            let quads = both.volume_indices(light, false, parts, &mut out);
            let own = one.volume_indices(light, false, parts, &mut single);
            let moved = light - Vec4::new(1.0, 1.0, 0.0, 0.0) * light.w;
            let other = one.volume_indices(moved, false, parts, &mut Vec::new());
            // The closed construction: each part's silhouette, not both sides of every face.
            assert_eq!(quads, own + other, "light {light}");
            assert!(is_closed(&merged(&both, light, &out)), "light {light}");
            assert!(signed_volume(&finite(&both, light, &out)) > 0.0, "light {light}");
        }
    }

    #[test]
    fn extruded_vertices_carry_the_longest_edge_of_their_triangles() {
        let (p, i) = cube();
        let mut m = CasterMesh::new(&p, &i);
        let n = m.vertex_count();
        let v = m.volume_vertices();
        // Every cube vertex is on a face diagonal.
        assert!(v[..n].iter().all(|q| q[3] == 1.0));
        assert!(v[n..].iter().all(|q| (q[3] + 2f32.sqrt()).abs() < 1e-6), "{:?}", &v[n..]);
        // Posing updates them: stretched along x, the diagonals of the x faces stay, the others grow.
        m.set_positions(&p.iter().map(|q| Vec3::new(q.x * 3.0, q.y, q.z)).collect::<Vec<_>>());
        assert!(m.spreads().iter().all(|s| (s - 10f32.sqrt()).abs() < 1e-5), "{:?}", m.spreads());
    }
}
