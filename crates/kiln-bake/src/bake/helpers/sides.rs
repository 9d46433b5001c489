//! Both sides of double-sided surfaces. A `doubleSided` material is drawn from behind too,
//! and an open surface (a lamp shade, a folding screen, a leaf) is lit differently on its two
//! sides: one lightmap texel cannot hold both. So the triangles of a double-sided primitive's
//! open parts (connected pieces of the mesh, welded by position, with a border edge) get back
//! twins: the same triangles with the winding reversed and the normals negated, laid out in
//! charts of their own and written into the primitive after its own triangles, which is then
//! drawn single-sided (the writer gives it a single-sided copy of its material), so each side
//! shows its own lightmap. Closed pieces (a box, a sphere) keep one side: their inside is
//! never seen.
//!
//! Rays see only the original triangles (double-sided as before); a ray that meets one from
//! behind reads its twin's texels ([`Sides::back_twin`]).

use glam::Vec4;
use kiln_scene::{Material, Primitive};
use std::collections::BTreeMap;

/// A vertex position as welding compares it (bits, with -0.0 taken as 0.0).
type Welded = [u32; 3];

fn weld(p: &Primitive, i: u32) -> Welded {
    p.positions[i as usize].to_array().map(|c| if c == 0.0 { 0 } else { c.to_bits() })
}

/// Per triangle of `p`: whether it belongs to an open piece (connected to a border edge
/// through edges shared by exactly two triangles or more; positions welded).
pub(crate) fn open_triangles(p: &Primitive) -> Vec<bool> {
    let n = p.triangle_count();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut edges: BTreeMap<(Welded, Welded), (usize, u32)> = BTreeMap::new();
    for (t, tri) in p.indices.chunks_exact(3).enumerate() {
        for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
            let (ka, kb) = (weld(p, a), weld(p, b));
            if ka == kb {
                continue;
            }
            let key = if ka < kb { (ka, kb) } else { (kb, ka) };
            let e = edges.entry(key).or_insert((t, 0));
            e.1 += 1;
            let (ra, rb) = (find(&mut parent, e.0), find(&mut parent, t));
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    let mut open_root = vec![false; n];
    for &(t, count) in edges.values() {
        if count == 1 {
            let r = find(&mut parent, t);
            open_root[r] = true;
        }
    }
    (0..n).map(|t| open_root[find(&mut parent, t)]).collect()
}

/// The back twins of primitive `p` (material `materials[p.material]`): `None` when it is
/// single-sided, skinned, or has no open piece; else the back primitive (the open triangles,
/// reversed, normals negated, tangents' handedness flipped) and, per front triangle, its
/// twin's index in the back primitive (`u32::MAX`: none).
pub(crate) fn back_faces(p: &Primitive, materials: &[Material]) -> Option<(Primitive, Vec<u32>)> {
    let double_sided = p.material.and_then(|m| materials.get(m)).is_some_and(|m| m.double_sided);
    if !double_sided || p.influences.is_some() || p.indices.is_empty() {
        return None;
    }
    let open = open_triangles(p);
    if !open.iter().any(|o| *o) {
        return None;
    }
    let mut back = Primitive {
        positions: Vec::new(),
        normals: Vec::new(),
        tangents: p.tangents.as_ref().map(|_| Vec::new()),
        uv0: p.uv0.as_ref().map(|_| Vec::new()),
        uv1: None,
        colors: p.colors.as_ref().map(|_| Vec::new()),
        influences: None,
        targets: Vec::new(),
        indices: Vec::new(),
        material: p.material,
        bounds: p.bounds,
    };
    let mut remap: BTreeMap<u32, u32> = BTreeMap::new();
    let mut twin = vec![u32::MAX; p.triangle_count()];
    for (t, tri) in p.indices.chunks_exact(3).enumerate() {
        if !open[t] {
            continue;
        }
        twin[t] = (back.indices.len() / 3) as u32;
        for &i in [tri[0], tri[2], tri[1]].iter() {
            let j = *remap.entry(i).or_insert_with(|| {
                let v = i as usize;
                back.positions.push(p.positions[v]);
                back.normals.push(-p.normals.get(v).copied().unwrap_or_default());
                if let (Some(dst), Some(src)) = (&mut back.tangents, &p.tangents) {
                    let s = src.get(v).copied().unwrap_or(Vec4::X);
                    dst.push(s.truncate().extend(-s.w));
                }
                if let (Some(dst), Some(src)) = (&mut back.uv0, &p.uv0) {
                    dst.push(src.get(v).copied().unwrap_or_default());
                }
                if let (Some(dst), Some(src)) = (&mut back.colors, &p.colors) {
                    dst.push(src.get(v).copied().unwrap_or(Vec4::ONE));
                }
                (back.positions.len() - 1) as u32
            });
            back.indices.push(j);
        }
    }
    Some((back, twin))
}

/// `front` followed by `back` in one primitive (`back`'s indices offset past `front`'s
/// vertices); both must have TEXCOORD_1 or neither.
pub(crate) fn append(front: &Primitive, back: &Primitive) -> Primitive {
    let mut p = front.clone();
    let offset = p.positions.len() as u32;
    p.positions.extend_from_slice(&back.positions);
    p.normals.extend_from_slice(&back.normals);
    fn cat<T: Clone>(a: &mut Option<Vec<T>>, b: &Option<Vec<T>>) {
        match (a.as_mut(), b) {
            (Some(a), Some(b)) => a.extend_from_slice(b),
            _ => *a = None,
        }
    }
    cat(&mut p.tangents, &back.tangents);
    cat(&mut p.uv0, &back.uv0);
    cat(&mut p.uv1, &back.uv1);
    cat(&mut p.colors, &back.colors);
    p.indices.extend(back.indices.iter().map(|i| i + offset));
    p
}

/// Which primitives of a mesh layout have back twins, and where.
#[derive(Clone, Debug, Default)]
pub(crate) struct Sides {
    /// Per layout primitive: how many of its triangles are the original ones (the rest are
    /// back twins), and per original triangle its twin's triangle index in the primitive
    /// (`u32::MAX`: none). Empty for a primitive without twins.
    pub per_primitive: Vec<(usize, Vec<u32>)>,
}

impl Sides {
    /// The triangle whose texels describe the back of triangle `index` of primitive
    /// `primitive`, if it has a twin.
    pub fn back_twin(&self, primitive: usize, index: usize) -> Option<usize> {
        let (_, twins) = self.per_primitive.get(primitive)?;
        twins.get(index).copied().filter(|t| *t != u32::MAX).map(|t| t as usize)
    }

    /// How many triangles of primitive `primitive` rays see (the original ones).
    pub fn front_triangles(&self, primitive: usize, all: usize) -> usize {
        self.per_primitive.get(primitive).map_or(all, |(n, twins)| if twins.is_empty() { all } else { *n })
    }

    /// Whether primitive `primitive` has back twins.
    pub fn has_twins(&self, primitive: usize) -> bool {
        self.per_primitive.get(primitive).is_some_and(|(_, t)| !t.is_empty())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Vec2, Vec3};

    fn prim(positions: Vec<Vec3>, indices: Vec<u32>) -> Primitive {
        let n = positions.len();
        Primitive {
            normals: vec![Vec3::Y; n],
            uv0: Some(vec![Vec2::ZERO; n]),
            bounds: Default::default(),
            positions,
            indices,
            material: Some(0),
            tangents: None,
            uv1: None,
            colors: None,
            influences: None,
            targets: Vec::new(),
        }
    }

    /// A unit cube, each face with vertices of its own (as exporters split them by normal).
    fn cube() -> Primitive {
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let n = Vec3::from_array(std::array::from_fn(|k| if k == axis { sign } else { 0.0 }));
                let (u, v) = n.any_orthonormal_pair();
                let base = positions.len() as u32;
                for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    positions.push(n + u * a + v * b);
                }
                indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
            }
        }
        prim(positions, indices)
    }

    #[test]
    fn closed_pieces_are_closed_and_open_ones_open() {
        let c = cube();
        assert!(open_triangles(&c).iter().all(|o| !o), "a cube of split faces is closed");
        // The cube without one face, beside a closed cube: only the open one's triangles.
        let mut open = cube();
        open.indices.truncate(30);
        let n = open.positions.len() as u32;
        open.positions.extend(c.positions.iter().map(|p| *p + Vec3::X * 5.0));
        open.normals.extend(c.normals.iter());
        open.uv0.as_mut().unwrap().extend(c.uv0.as_ref().unwrap());
        open.indices.extend(c.indices.iter().map(|i| i + n));
        let o = open_triangles(&open);
        assert_eq!(o.iter().filter(|o| **o).count(), 10);
        assert!(o[..10].iter().all(|o| *o) && o[10..].iter().all(|o| !*o));
    }

    #[test]
    fn back_twins_face_the_other_way() {
        let mut materials = vec![Material::default()];
        let quad = prim(vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 0.0, -1.0), Vec3::new(0.0, 0.0, -1.0)], vec![0, 1, 2, 0, 2, 3]);
        assert!(back_faces(&quad, &materials).is_none(), "single-sided: no twins");
        materials[0].double_sided = true;
        let (back, twin) = back_faces(&quad, &materials).expect("an open double-sided quad");
        assert_eq!(twin, vec![0, 1]);
        assert_eq!(back.triangle_count(), 2);
        for (f, b) in quad.indices.chunks_exact(3).zip(back.indices.chunks_exact(3)) {
            let face = |p: &Primitive, t: &[u32]| {
                let v = t.iter().map(|&i| p.positions[i as usize]).collect::<Vec<_>>();
                (v[1] - v[0]).cross(v[2] - v[0])
            };
            assert!(face(&quad, f).dot(face(&back, b)) < 0.0, "reversed winding");
            assert!(b.iter().all(|&i| back.normals[i as usize] == -Vec3::Y), "negated normals");
        }
        let both = append(&quad, &back);
        assert_eq!(both.triangle_count(), 4);
        assert_eq!(both.positions.len(), 8);
        assert!(back_faces(&cube(), &materials).is_none(), "closed: no twins");
    }
}
