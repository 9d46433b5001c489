//! Tangents for normal maps: glTF says a primitive without TANGENT gets MikkTSpace tangents
//! computed from its positions, normals and the normal texture's UVs, which is what Blender
//! (and most bakers) bake normal maps against; anything else shows seams. Bevy's
//! `bevy_mikktspace` (a safe port of the reference implementation) computes them.

use crate::Primitive;
use glam::{Vec2, Vec3, Vec4};
use std::collections::HashMap;

/// The primitive's MikkTSpace tangents (xyz, and the bitangent's sign in w) for the UV set
/// `tex_coord`, stored in `p.tangents`. MikkTSpace gives a tangent per triangle corner; where
/// the corners of one vertex disagree (a mirrored UV seam that shares vertices), the vertex is
/// split so each side keeps its own. Returns false (and changes nothing) where the primitive
/// lacks the UV set or MikkTSpace finds no tangent space (degenerate UVs everywhere).
pub fn generate_tangents(p: &mut Primitive, tex_coord: u32) -> bool {
    let Some(uv) = p.uv(tex_coord).map(<[Vec2]>::to_vec) else { return false };
    if p.normals.len() != p.positions.len() || !p.indices.len().is_multiple_of(3) || p.indices.is_empty() {
        return false;
    }
    let mut corners =
        Corners { positions: &p.positions, normals: &p.normals, uv: &uv, indices: &p.indices, tangents: vec![None; p.indices.len()] };
    if bevy_mikktspace::generate_tangents(&mut corners).is_err() {
        return false;
    }
    // glTF's UVs start at the image's top-left, and its normal maps' green points up the
    // image (towards decreasing v); MikkTSpace's bitangent follows increasing v. So w is
    // negated, as three.js's computeMikkTSpaceTangents does for glTF (and as Blender's
    // exporter, which flips v, writes TANGENT). A corner MikkTSpace gave nothing (a
    // degenerate triangle with no neighbour to borrow from) takes +X.
    let per_corner: Vec<Vec4> =
        corners.tangents.into_iter().map(|t| t.map_or(Vec4::new(1.0, 0.0, 0.0, 1.0), |[x, y, z, w]| Vec4::new(x, y, z, -w))).collect();
    // One vertex per distinct (vertex, tangent); the first keeps the vertex's own index.
    let mut source: Vec<u32> = (0..p.positions.len() as u32).collect();
    let mut tangents: Vec<Option<Vec4>> = vec![None; p.positions.len()];
    let mut split: HashMap<(u32, [u32; 4]), u32> = HashMap::new();
    let mut indices = Vec::with_capacity(p.indices.len());
    for (corner, &v) in p.indices.iter().enumerate() {
        let t = per_corner[corner];
        let index = match tangents[v as usize] {
            None => {
                tangents[v as usize] = Some(t);
                v
            }
            Some(own) if own == t => v,
            Some(_) => *split.entry((v, t.to_array().map(f32::to_bits))).or_insert_with(|| {
                source.push(v);
                tangents.push(Some(t));
                (source.len() - 1) as u32
            }),
        };
        indices.push(index);
    }
    if source.len() > p.positions.len() {
        p.gather_vertices(&source);
    }
    // Vertices no triangle uses keep a tangent along +X.
    p.tangents = Some(tangents.into_iter().map(|t| t.unwrap_or(Vec4::new(1.0, 0.0, 0.0, 1.0))).collect());
    p.indices = indices;
    true
}

/// The primitive's triangles as MikkTSpace reads them, and the tangent of each corner.
struct Corners<'p> {
    positions: &'p [Vec3],
    normals: &'p [Vec3],
    uv: &'p [Vec2],
    indices: &'p [u32],
    tangents: Vec<Option<[f32; 4]>>,
}

impl Corners<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.indices[face * 3 + vert] as usize
    }
}

impl bevy_mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.indices.len() / 3
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.positions[self.vertex(face, vert)].to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.normals[self.vertex(face, vert)].to_array()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uv[self.vertex(face, vert)].to_array()
    }

    fn set_tangent(&mut self, tangent_space: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
        self.tangents[face * 3 + vert] = tangent_space.map(|t| t.tangent_encoded());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::plane_primitive;

    #[test]
    fn a_plane_gets_its_uv_axes_as_tangents() {
        // plane_primitive lies in XZ with u along +X and v along +Z (checked here, not assumed).
        let mut p = plane_primitive(2.0, 2, None);
        assert!(generate_tangents(&mut p, 0));
        let t = p.tangents.as_ref().unwrap();
        assert_eq!(t.len(), p.positions.len());
        let uv = p.uv0.as_ref().unwrap();
        // The tangent is the direction in which u grows, the bitangent (n x t * w) v's.
        let (a, b) = (0usize, 1usize);
        let (du, dp) = (uv[b] - uv[a], p.positions[b] - p.positions[a]);
        for (k, tan) in t.iter().enumerate() {
            let n = p.normals[k];
            assert!((tan.truncate().length() - 1.0).abs() < 1e-4 && tan.truncate().dot(n).abs() < 1e-4, "{tan}");
            assert!(tan.w == 1.0 || tan.w == -1.0);
            if du.x.abs() > 1e-6 {
                assert!(tan.truncate().dot(dp) * du.x > 0.0, "tangent {tan} against u's direction {dp}");
            }
        }
    }

    #[test]
    fn a_mirrored_seam_splits_its_vertices() {
        // Two triangles sharing an edge, the second's UVs mirrored in u: the shared vertices
        // need a tangent each way.
        let mut p = Primitive {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(0.0, 0.0, -1.0), Vec3::new(-1.0, 0.0, 0.0)],
            normals: vec![Vec3::Y; 4],
            uv0: Some(vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::X]),
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        };
        assert!(generate_tangents(&mut p, 0));
        let t = p.tangents.as_ref().unwrap();
        assert!(p.positions.len() > 4, "the seam's vertices were split: {} vertices", p.positions.len());
        assert_eq!((p.positions.len(), t.len(), p.normals.len()), (t.len(), p.uv0.as_ref().unwrap().len(), t.len()));
        for tri in p.indices.chunks_exact(3) {
            let x = t[tri[0] as usize];
            assert!(tri.iter().all(|&v| t[v as usize] == x), "one tangent per flat triangle");
        }
    }
}
