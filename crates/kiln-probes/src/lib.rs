//! kiln's light probes for dynamic objects, free of GL and of the scene model: L2 SH
//! irradiance ([`sh`]), where probes go ([`place`]), a robust 3D Delaunay mesh over them
//! ([`delaunay`]) and the field a renderer looks up per object and frame ([`field`]).
//!
//! `kiln bake` places probes, moves or drops the ones inside solids, gathers their light and
//! cuts the tetrahedra that cross walls; the baked file stores what [`ProbeField::new`]
//! checks (docs/FORMAT.md, `KILN_light_probes`); `kiln render` looks each dynamic object up
//! with [`ProbeField::lookup`] and hands its blended [`Sh9`] to the shader.

pub mod delaunay;
pub mod field;
pub mod place;
pub mod sh;

pub use field::{Cursor, ProbeField, Weights, EDGES, HULL};
pub use sh::{Radiance, Sh9};

use glam::{DVec3, Vec3, Vec4};
use std::collections::HashMap;

/// Each object's light this frame, one per object in the order given (`objects`: an id and
/// its world bounds' corners): the SH blended at the centre of its bounds, each walk starting
/// from the tetrahedron that object was in last frame (`cursors`, kept by the caller), an
/// object new to them from where the previous object's walk ended. `kiln render` and the web
/// page's module both light their dynamic objects with this.
pub fn light_objects<S: std::hash::BuildHasher>(
    field: &ProbeField,
    objects: impl IntoIterator<Item = (usize, Vec3, Vec3)>,
    cursors: &mut HashMap<usize, Cursor, S>,
) -> Vec<(usize, Sh9)> {
    let mut last = Cursor::default();
    objects
        .into_iter()
        .map(|(id, lo, hi)| {
            let cursor = cursors.entry(id).or_insert(last);
            let sh = field.sh_at((lo + hi) * 0.5, cursor);
            last = *cursor;
            (id, sh)
        })
        .collect()
}

/// A mesh in the file's form: tetrahedra, their neighbours, their cuts.
pub type Mesh = (Vec<[u32; 4]>, Vec<[i32; 4]>, Vec<Option<Vec4>>);

/// The Delaunay tetrahedra over `positions` with adjacency in the file's form ([`HULL`] on
/// the hull), and each one's cut ([`ProbeField::cuts`]) from `crossing(a, b)`: where the
/// segment between two probes first meets geometry and that surface's normal, if it does.
pub fn mesh(positions: &[Vec3], crossing: impl Fn(Vec3, Vec3) -> Option<(Vec3, Vec3)>) -> Mesh {
    let pts: Vec<DVec3> = positions.iter().map(|p| p.as_dvec3()).collect();
    let t = delaunay::tetrahedralize(&pts);
    let neighbors = t.neighbors.iter().map(|n| n.map(|x| if x == delaunay::NONE { HULL } else { x as i32 })).collect();
    let mut edges: std::collections::HashMap<(u32, u32), Option<(Vec3, Vec3)>> = std::collections::HashMap::new();
    let cuts = t
        .tets
        .iter()
        .map(|tet| {
            let (mut point, mut normal, mut n) = (Vec3::ZERO, Vec3::ZERO, 0);
            for &(a, b) in &EDGES {
                let key = (tet[a].min(tet[b]), tet[a].max(tet[b]));
                let hit = *edges.entry(key).or_insert_with(|| crossing(positions[key.0 as usize], positions[key.1 as usize]));
                if let Some((p, nn)) = hit {
                    // Normals agree with the first crossing's side.
                    let nn = if n > 0 && nn.dot(normal) < 0.0 { -nn } else { nn };
                    point += p;
                    normal += nn;
                    n += 1;
                }
            }
            (n > 0 && normal.length() > 1e-6).then(|| {
                let normal = normal.normalize();
                normal.extend(-normal.dot(point / n as f32))
            })
        })
        .collect();
    (t.tets, neighbors, cuts)
}

#[cfg(test)]
mod tests;
