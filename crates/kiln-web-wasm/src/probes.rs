//! The page's light probes: the file's field (`KILN_light_probes`, as kiln web wrote it into
//! data.js) checked by kiln-probes, and each frame's per-object lookup by kiln-probes'
//! `light_objects`, the rule kiln render's front end runs (samples in the union of a dynamic
//! node's draws' bounds, nodes in order, walks from last frame's cells).

use glam::{Vec3, Vec4};
use kiln_probes::{Cursor, ProbeField, Sh9};
use std::collections::{BTreeMap, HashMap};
use std::hash::{BuildHasherDefault, DefaultHasher};

/// Floats per object in [`Probes::light`]'s answer: the node, the 27 SH floats of its first
/// sample, the 27 of its second and the two samples' positions (`kiln_probes::ObjectLight`).
pub const OBJECT_FLOATS: usize = 61;

/// The field, the cursors the walks keep and the last answer.
#[derive(Default)]
pub struct Probes {
    field: Option<ProbeField>,
    /// Fixed hashing: the module has no randomness to seed one, and needs none.
    cursors: HashMap<usize, Cursor, BuildHasherDefault<DefaultHasher>>,
    answer: Vec<f32>,
}

impl Probes {
    /// No field yet.
    pub const fn new() -> Self {
        Self { field: None, cursors: HashMap::with_hasher(BuildHasherDefault::new()), answer: Vec::new() }
    }

    /// Loads a field from its flat arrays (xyz per probe, 27 floats per probe, 4 corners and
    /// 4 neighbours per tetrahedron, 4 floats of cut plane per tetrahedron, all zero where
    /// none). `Err` names what kiln-probes refused.
    pub fn load(&mut self, positions: &[f32], sh: &[f32], tets: &[u32], neighbors: &[i32], cuts: &[f32]) -> Result<(), String> {
        let n = tets.len() / 4;
        if !positions.len().is_multiple_of(3)
            || !sh.len().is_multiple_of(27)
            || tets.len() != n * 4
            || neighbors.len() != n * 4
            || cuts.len() != n * 4
        {
            return Err("the probe arrays do not fit together".into());
        }
        let positions = positions.chunks_exact(3).map(Vec3::from_slice).collect();
        let sh = sh.chunks_exact(27).map(|c| Sh9(std::array::from_fn(|k| Vec3::from_slice(&c[3 * k..3 * k + 3])))).collect();
        let quad = |c: &[u32]| [c[0], c[1], c[2], c[3]];
        let tets = tets.chunks_exact(4).map(quad).collect();
        let neighbors = neighbors.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        let cuts = cuts.chunks_exact(4).map(|c| Some(Vec4::from_slice(c)).filter(|p| *p != Vec4::ZERO)).collect();
        self.field = Some(ProbeField::new(positions, sh, tets, neighbors, cuts)?);
        self.cursors.clear();
        Ok(())
    }

    /// Each dynamic node's light this frame: `bounds` holds, per draw, its world bounds'
    /// corners and 1 for a dynamic draw (7 floats), `nodes` each draw's node. Returns the
    /// number of objects; [`Probes::answer`] holds them ([`OBJECT_FLOATS`] each).
    pub fn light(&mut self, bounds: &[f32], nodes: &[u32]) -> usize {
        self.answer.clear();
        let Some(field) = &self.field else { return 0 };
        if bounds.len() != nodes.len() * 7 {
            return 0;
        }
        let mut objects: BTreeMap<usize, (Vec3, Vec3)> = BTreeMap::new();
        for (b, &node) in bounds.chunks_exact(7).zip(nodes).filter(|(b, _)| b[6] != 0.0) {
            let o = objects.entry(node as usize).or_insert((Vec3::INFINITY, Vec3::NEG_INFINITY));
            *o = (o.0.min(Vec3::from_slice(&b[0..3])), o.1.max(Vec3::from_slice(&b[3..6])));
        }
        let lit = kiln_probes::light_objects(field, objects.into_iter().map(|(n, (lo, hi))| (n, lo, hi)), &mut self.cursors);
        for (node, light) in &lit {
            self.answer.push(*node as f32);
            for sh in [&light.a, &light.b] {
                self.answer.extend(sh.0.iter().flat_map(|c| c.to_array()));
            }
            self.answer.extend(light.ends.iter().flat_map(|p| p.to_array()));
        }
        lit.len()
    }

    /// The last answer.
    pub fn answer(&self) -> &[f32] {
        &self.answer
    }
}
