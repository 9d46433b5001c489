//! The `kiln web` page's share of kiln's frame front end, compiled to WebAssembly: the
//! exposure rules (kiln-exposure: the EV a meter frame asks for, eye adaptation), the light
//! probe lookup per dynamic object (kiln-probes: [`Probes`]) and each
//! frame's shadow volumes, decided by kiln-shadow's volume rules (which casters a light
//! reaches, z-pass or z-fail, where each volume ends, the box its counts are exact in) and
//! extracted by kiln-shadow's `CasterMesh` (planes, spreads, silhouettes and caps) — the
//! very code kiln-render's front end runs, so the page draws the renderer's volumes rather
//! than a JavaScript copy of its rules.
//!
//! [`Page`] holds the casters kiln web wrote (welded positions, remap and triangles, shadow
//! proxies already simplified) and answers per light and frame. The C ABI below is all the
//! page calls (`page/shadows.js`): no wasm-bindgen, numbers and pointers into the module's
//! memory only. `tools/build-wasm.sh` builds the `.wasm` that kiln-web embeds; a kiln-web
//! test fails when the committed file is not what this source builds.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod abi;
mod probes;

pub use probes::{Probes, OBJECT_FLOATS};

use glam::{Mat4, Vec3, Vec4};
use kiln_shadow::frame::{eye_sphere, volume_extent, VolumeFrame, VolumeLight, VolumeRules};
use kiln_shadow::{CasterMesh, Sphere};

/// Floats per draw in [`Page::light_volumes`]'s `draws`: the model matrix (column major),
/// the world bounds' near and far corners, and 1 for a dynamic draw.
pub const DRAW_FLOATS: usize = 23;
/// Floats in [`Page::light_volumes`]'s `frame`: the light (xyzw), its reach, the eye (xyz),
/// the camera's near distance, the half height of the near plane (or `ymag`), the aspect
/// ratio, and 0/1 flags: force z-fail, per-caster extents, dynamic casters only.
pub const FRAME_FLOATS: usize = 14;
/// Floats in the answer's header: 1 where volumes end vertex by vertex in the box
/// (`u_boxOn`), the box's corners, and the number of volumes.
pub const HEADER_FLOATS: usize = 8;
/// Floats per volume in the answer: the draw, 1 for z-fail, `u_reach`, `u_stretch`, the first
/// index, the side indices and all indices.
pub const VOLUME_FLOATS: usize = 7;

/// The page's casters and its last answer.
#[derive(Default)]
pub struct Page {
    casters: Vec<Caster>,
    /// [`HEADER_FLOATS`], then [`VOLUME_FLOATS`] per volume.
    answer: Vec<f32>,
    /// Every volume's indices, one after the other.
    indices: Vec<u32>,
    /// The file's light probes and each frame's lookups.
    pub probes: Probes,
}

struct Caster {
    mesh: CasterMesh,
    /// The volume vertex buffer (`CasterMesh::volume_vertices`), flat.
    vertices: Vec<f32>,
}

impl Caster {
    fn new(mesh: CasterMesh) -> Self {
        Self { vertices: flat_vertices(&mesh), mesh }
    }
}

fn flat_vertices(mesh: &CasterMesh) -> Vec<f32> {
    mesh.volume_vertices().into_iter().flatten().collect()
}

impl Page {
    /// An empty page.
    pub const fn new() -> Self {
        Self { casters: Vec::new(), answer: Vec::new(), indices: Vec::new(), probes: Probes::new() }
    }

    /// Adds a caster from its welded parts (xyz per welded vertex, its welded index per
    /// original vertex, three welded indices per triangle); returns its id. `None` where the
    /// parts do not fit together.
    pub fn add_caster(&mut self, positions: &[f32], remap: &[u32], triangles: &[u32]) -> Option<u32> {
        let welded: Vec<Vec3> = positions.chunks_exact(3).map(Vec3::from_slice).collect();
        let n = welded.len() as u32;
        if !positions.len().is_multiple_of(3) || !triangles.len().is_multiple_of(3) || remap.iter().chain(triangles).any(|&i| i >= n) {
            return None;
        }
        let triangles = triangles.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
        self.casters.push(Caster::new(CasterMesh::from_parts(welded, remap.to_vec(), triangles)));
        Some(self.casters.len() as u32 - 1)
    }

    /// A caster's volume vertex buffer: xyzw per welded vertex, then again to be extruded.
    pub fn vertices(&self, caster: u32) -> &[f32] {
        self.casters.get(caster as usize).map_or(&[], |c| &c.vertices)
    }

    /// Poses a skinned caster: xyz per original vertex, as skinning produced them. False
    /// where the count is not the caster's.
    pub fn pose(&mut self, caster: u32, original: &[f32]) -> bool {
        let Some(c) = self.casters.get_mut(caster as usize) else { return false };
        if original.len() != c.mesh.remap.len() * 3 {
            return false;
        }
        let positions: Vec<Vec3> = original.chunks_exact(3).map(Vec3::from_slice).collect();
        c.mesh.set_positions(&positions);
        c.vertices = flat_vertices(&c.mesh);
        true
    }

    /// One light's volumes this frame, as kiln-render's `volume_set` decides them without a
    /// scissor (the page's plan has none): `frame` as [`FRAME_FLOATS`] says, `draws` the
    /// frame's opaque draws ([`DRAW_FLOATS`] each), `casters` each draw's caster id
    /// (`u32::MAX` for none). Returns the number of volumes; [`Page::answer`] and
    /// [`Page::indices`] hold them.
    pub fn light_volumes(&mut self, frame: &[f32], draws: &[f32], casters: &[u32]) -> usize {
        self.answer.clear();
        self.indices.clear();
        self.answer.resize(HEADER_FLOATS, 0.0);
        if frame.len() != FRAME_FLOATS || draws.len() != casters.len() * DRAW_FLOATS {
            return 0;
        }
        let light = VolumeLight { world: Vec4::from_slice(&frame[0..4]), reach: frame[4] };
        let eye = eye_sphere(Vec3::from_slice(&frame[5..8]), frame[8], frame[9], frame[10]);
        let rules = VolumeRules { force_zfail: frame[11] != 0.0, caster_extents: frame[12] != 0.0 };
        let dynamic_only = frame[13] != 0.0;
        let placed: Vec<Placed> = draws.chunks_exact(DRAW_FLOATS).map(Placed::of).collect();
        let (lo, hi) = placed.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), d| (lo.min(d.min), hi.max(d.max)));
        let vframe = VolumeFrame { eye, surfaces_min: lo, surfaces_max: hi, rules };
        let extent = volume_extent(&light, placed.iter().map(|d| d.sphere), eye);
        let (box_min, box_max) = vframe.volume_box();
        self.answer[0] = vframe.box_on(&light) as u8 as f32;
        self.answer[1..4].copy_from_slice(&box_min.to_array());
        self.answer[4..7].copy_from_slice(&box_max.to_array());
        let mut count = 0;
        for (i, (d, &caster)) in placed.iter().zip(casters).enumerate() {
            let Some(c) = self.casters.get(caster as usize) else { continue };
            if (dynamic_only && !d.dynamic) || !light.reaches(&d.sphere) {
                continue;
            }
            let zfail = vframe.needs_zfail(&light, &d.sphere, (d.min, d.max));
            let decided = vframe.decide(&light, &d.world, &d.sphere, zfail, extent);
            let first = self.indices.len();
            let quads = c.mesh.volume_indices(decided.light_mesh, decided.mirrored, decided.parts, &mut self.indices);
            let total = self.indices.len() - first;
            let sides = (quads * 6).min(total);
            let record = [i as f32, zfail as u8 as f32, decided.reach, decided.stretch, first as f32, sides as f32, total as f32];
            self.answer.extend_from_slice(&record);
            count += 1;
        }
        self.answer[7] = count as f32;
        count
    }

    /// The last answer: [`HEADER_FLOATS`], then [`VOLUME_FLOATS`] per volume.
    pub fn answer(&self) -> &[f32] {
        &self.answer
    }

    /// The last answer's indices.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }
}

/// One draw as the page placed it this frame.
struct Placed {
    world: Mat4,
    min: Vec3,
    max: Vec3,
    sphere: Sphere,
    dynamic: bool,
}

impl Placed {
    fn of(f: &[f32]) -> Self {
        let (min, max) = (Vec3::from_slice(&f[16..19]), Vec3::from_slice(&f[19..22]));
        // kiln_scene::Aabb's centre and radius.
        let sphere = Sphere { center: (min + max) * 0.5, radius: (max - min).length() * 0.5 };
        Self { world: Mat4::from_cols_slice(&f[0..16]), min, max, sphere, dynamic: f[22] != 0.0 }
    }
}
