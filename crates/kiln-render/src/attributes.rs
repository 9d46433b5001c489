//! Fixed attribute locations shared by every program, bound before linking. Eight is the
//! GLES2 minimum of vertex attributes: skinning takes the last two, and eight influences
//! also take the slots of the second UV set and the tangent, which skinned (dynamic)
//! geometry does not use (it has no lightmap UVs).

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
