//! One module per pass, each with its shaders beside it.

pub mod base;
pub mod fullscreen;
pub mod shadow_volume;

/// Fixed attribute locations shared by every program, bound before linking. Eight is the
/// GLES2 minimum of vertex attributes: skinning takes the last two, and eight influences
/// also take the slots of the second UV set and the tangent, which skinned (dynamic)
/// geometry does not use (it has no lightmap UVs).
pub mod attributes {
    pub const POSITION: u32 = 0;
    pub const NORMAL: u32 = 1;
    pub const UV0: u32 = 2;
    pub const UV1: u32 = 3;
    pub const COLOR: u32 = 4;
    pub const TANGENT: u32 = 5;
    pub const JOINTS0: u32 = 6;
    pub const WEIGHTS0: u32 = 7;
    pub const JOINTS1: u32 = UV1;
    pub const WEIGHTS1: u32 = TANGENT;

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

    pub fn bindings(influences: u8) -> &'static [(u32, &'static str)] {
        if influences > 4 {
            BINDINGS_EIGHT_INFLUENCES
        } else {
            BINDINGS
        }
    }
}
