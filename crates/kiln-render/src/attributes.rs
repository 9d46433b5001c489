//! Fixed attribute locations shared by every program, bound before linking. Eight is the
//! GLES2 minimum of vertex attributes: skinning takes the last two, and eight influences
//! also take the slots of the second UV set and the tangent, which skinned (dynamic)
//! geometry does not use (it has no lightmap UVs).
//!
//! Morph targets' displacements go past those eight, at [`MORPH_FIRST`] and up, one
//! attribute per target for positions, another for normals and another for tangents where
//! drawn ([`morph_gpu_targets`]): the eight fixed slots stay the same in every program, so one
//! vertex layout serves every pass, and at the GLES2 minimum of eight attributes every
//! weight is applied on the CPU.

/// Object-space position.
pub const POSITION: u32 = 0;
/// Object-space normal.
pub const NORMAL: u32 = 1;
/// TEXCOORD_0.
pub const UV0: u32 = 2;
/// TEXCOORD_1 (lightmap UVs).
pub const UV1: u32 = 3;
/// COLOR_0.
pub const COLOR: u32 = 4;
/// TANGENT.
pub const TANGENT: u32 = 5;
/// JOINTS_0.
pub const JOINTS0: u32 = 6;
/// WEIGHTS_0.
pub const WEIGHTS0: u32 = 7;
/// JOINTS_1, in the UV1 slot (eight influences only).
pub const JOINTS1: u32 = UV1;
/// WEIGHTS_1, in the tangent slot (eight influences only).
pub const WEIGHTS1: u32 = TANGENT;

/// Locations and names for up to four influences.
pub const BINDINGS: &[(u32, &str)] = &[
    (POSITION, "a_position"),
    (NORMAL, "a_normal"),
    (UV0, "a_uv0"),
    (UV1, "a_uv1"),
    (COLOR, "a_color"),
    (TANGENT, "a_tangent"),
    (JOINTS0, "a_joints0"),
    (WEIGHTS0, "a_weights0"),
];

/// For eight influences: no second UV set or tangent, the second joint/weight set instead.
pub const BINDINGS_EIGHT_INFLUENCES: &[(u32, &str)] = &[
    (POSITION, "a_position"),
    (NORMAL, "a_normal"),
    (UV0, "a_uv0"),
    (JOINTS1, "a_joints1"),
    (COLOR, "a_color"),
    (WEIGHTS1, "a_weights1"),
    (JOINTS0, "a_joints0"),
    (WEIGHTS0, "a_weights0"),
];

/// The bindings for a primitive with `influences` joints per vertex.
pub fn bindings(influences: u8) -> &'static [(u32, &'static str)] {
    if influences > 4 {
        BINDINGS_EIGHT_INFLUENCES
    } else {
        BINDINGS
    }
}

/// The first location past the fixed eight: where morph displacements start.
pub const MORPH_FIRST: u32 = 8;

/// The most morph targets one draw applies on the GPU (the largest weights; the rest are
/// applied on the CPU): four weights are one `vec4` uniform.
pub const MAX_GPU_MORPH_TARGETS: usize = 4;

/// Which displacements a morphed program reads per target on the GPU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct MorphLayout {
    /// Targets applied on the GPU (0..=4).
    pub targets: u8,
    /// Normal displacements are read.
    pub normals: bool,
    /// Tangent displacements are read.
    pub tangents: bool,
}

impl MorphLayout {
    /// Attributes per target: the position's, and the normal's and tangent's where read.
    pub fn per_target(self) -> u32 {
        1 + self.normals as u32 + self.tangents as u32
    }

    /// Target `k`'s locations: (position, normal, tangent), the last two where read.
    pub fn locations(self, k: u32) -> (u32, Option<u32>, Option<u32>) {
        let at = MORPH_FIRST + k * self.per_target();
        (at, self.normals.then_some(at + 1), self.tangents.then_some(at + 1 + self.normals as u32))
    }
}

/// How many of a primitive's `targets` morph targets the GPU applies with `max_attributes`
/// vertex attributes (`GL_MAX_VERTEX_ATTRIBS`): as many as fit past the fixed eight at
/// [`MorphLayout::per_target`] attributes each, at most [`MAX_GPU_MORPH_TARGETS`].
pub fn morph_gpu_targets(targets: usize, normals: bool, tangents: bool, max_attributes: u32) -> MorphLayout {
    let layout = MorphLayout { targets: 0, normals, tangents };
    let fit = max_attributes.saturating_sub(MORPH_FIRST) / layout.per_target();
    MorphLayout { targets: targets.min(MAX_GPU_MORPH_TARGETS).min(fit as usize) as u8, ..layout }
}

const MORPH_NAMES: [[&str; 3]; MAX_GPU_MORPH_TARGETS] = [
    ["a_morphPosition0", "a_morphNormal0", "a_morphTangent0"],
    ["a_morphPosition1", "a_morphNormal1", "a_morphTangent1"],
    ["a_morphPosition2", "a_morphNormal2", "a_morphTangent2"],
    ["a_morphPosition3", "a_morphNormal3", "a_morphTangent3"],
];

/// The bindings of a program with `influences` joints per vertex and `morph` displacements:
/// [`bindings`], then the displacements' (made once per layout and kept).
pub fn bindings_with_morph(influences: u8, morph: MorphLayout) -> &'static [(u32, &'static str)] {
    if morph.targets == 0 {
        return bindings(influences);
    }
    type Table = std::collections::HashMap<(bool, MorphLayout), &'static [(u32, &'static str)]>;
    static MADE: std::sync::Mutex<Option<Table>> = std::sync::Mutex::new(None);
    let mut made = MADE.lock().unwrap_or_else(|e| e.into_inner());
    let key = (influences > 4, morph);
    made.get_or_insert_with(Default::default).entry(key).or_insert_with(|| {
        let mut v = bindings(influences).to_vec();
        for k in 0..morph.targets as u32 {
            let (p, n, t) = morph.locations(k);
            let names = MORPH_NAMES[k as usize];
            v.push((p, names[0]));
            v.extend(n.map(|n| (n, names[1])));
            v.extend(t.map(|t| (t, names[2])));
        }
        Vec::leak(v)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morph_targets_fit_past_the_fixed_eight_or_go_to_the_cpu() {
        // The GLES2 minimum leaves none; 16 attributes (llvmpipe's) hold four with normals,
        // two with tangents too; 32 hold four of each.
        assert_eq!(morph_gpu_targets(8, true, false, 8).targets, 0);
        assert_eq!(morph_gpu_targets(8, true, false, 16).targets, 4);
        assert_eq!(morph_gpu_targets(8, true, true, 16).targets, 2);
        assert_eq!(morph_gpu_targets(2, true, true, 32).targets, 2);
        assert_eq!(morph_gpu_targets(9, false, false, 32).targets, 4);
        let m = morph_gpu_targets(4, true, true, 32);
        let b = bindings_with_morph(4, m);
        assert_eq!(b.len(), 8 + 12);
        let mut locations: Vec<u32> = b.iter().map(|(l, _)| *l).collect();
        locations.sort();
        locations.dedup();
        assert_eq!(locations.len(), 20, "no location bound twice");
        assert!(locations.iter().all(|&l| l < 32));
    }
}
