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

/// An object's light from the probes: the SH at one sample point, or for a large object at
/// two ([`light_objects`]'s rule), and where they sit. A vertex at `p` takes `a` blended
/// towards `b` by `t = clamp((p - ends[0]) . d / d . d, 0, 1)`, `d = ends[1] - ends[0]`
/// (kiln-render's `probe_ends.glsl`); a small object has `b = a` and both ends at its centre.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObjectLight {
    /// The SH at the first sample (the only one of a small object).
    pub a: Sh9,
    /// The SH at the second sample.
    pub b: Sh9,
    /// The two samples' positions.
    pub ends: [Vec3; 2],
}

impl ObjectLight {
    /// The SH a vertex at `p` blends (what the shader computes, on the CPU).
    pub fn at(&self, p: Vec3) -> Sh9 {
        let d = self.ends[1] - self.ends[0];
        let t = ((p - self.ends[0]).dot(d) / d.dot(d).max(1e-12)).clamp(0.0, 1.0);
        Sh9(std::array::from_fn(|k| self.a.0[k] * (1.0 - t) + self.b.0[k] * t))
    }
}

/// Each object's light this frame, one per object in the order given (`objects`: an id and
/// its world bounds' corners), each walk starting from the tetrahedron that object was in
/// last frame (`cursors`, kept by the caller), an object new to them from where the
/// previous object's walk ended. `kiln render` and the web page's module both light their
/// dynamic objects with this.
///
/// **Large objects.** An object samples the probes at the centre of its bounds; one whose
/// bounding radius (half the box's diagonal) is larger than the cell its centre lies in
/// (the longest edge of that tetrahedron, or of the hull face outside the mesh) samples at
/// two points instead: on the box's longest axis through its centre, a quarter of the box's
/// length from either end (the top and bottom of a standing character, the ends of a long
/// boat), and its vertices blend the two by position ([`ObjectLight::at`]). A character
/// smaller than the probe spacing keeps the single centre sample.
pub fn light_objects<S: std::hash::BuildHasher>(
    field: &ProbeField,
    objects: impl IntoIterator<Item = (usize, Vec3, Vec3)>,
    cursors: &mut HashMap<usize, Cursor, S>,
) -> Vec<(usize, ObjectLight)> {
    let mut last = Cursor::default();
    objects
        .into_iter()
        .map(|(id, lo, hi)| {
            let cursor = cursors.entry(id).or_insert(last);
            let centre = (lo + hi) * 0.5;
            let sh = field.sh_at(centre, cursor);
            last = *cursor;
            let half = (hi - lo) * 0.5;
            let light = if half.length() > field.cell_size(cursor) {
                let axis = Vec3::AXES[half.max_position()] * half.max_element() * 0.5;
                let mut walk = *cursor;
                let (a, b) = (centre - axis, centre + axis);
                ObjectLight { a: field.sh_at(a, &mut walk), b: field.sh_at(b, &mut walk), ends: [a, b] }
            } else {
                ObjectLight { a: sh, b: sh, ends: [centre, centre] }
            };
            (id, light)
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
