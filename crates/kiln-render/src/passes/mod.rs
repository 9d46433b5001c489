//! One module per pass, each with its shaders beside it.

pub mod base;

/// Fixed attribute locations shared by every program, bound before linking. Eight is the
/// GLES2 minimum of vertex attributes; skinning takes the last two.
pub mod attributes {
    pub const POSITION: u32 = 0;
    pub const NORMAL: u32 = 1;
    pub const UV0: u32 = 2;
    pub const UV1: u32 = 3;
    pub const COLOR: u32 = 4;
    pub const TANGENT: u32 = 5;

    pub const BINDINGS: &[(u32, &str)] =
        &[(POSITION, "a_position"), (NORMAL, "a_normal"), (UV0, "a_uv0"), (UV1, "a_uv1"), (COLOR, "a_color"), (TANGENT, "a_tangent")];
}
