//! GLSL ES 1.00 chunks that more than one pass composes into its programs (each pass keeps
//! its own `.vert`/`.frag` beside its module and prepends what it needs of these).

/// sRGB encode/decode.
pub const COLOR: &str = include_str!("color.glsl");
/// The tone curves (none, Khronos PBR Neutral, ACES), chosen by a uniform.
pub const TONEMAP: &str = include_str!("tonemap.glsl");
/// Linear and exponential fog.
pub const FOG: &str = include_str!("fog.glsl");
/// The OpenGL light model's diffuse term for a few lights in one pass.
pub const LIGHTS: &str = include_str!("lights.glsl");
/// Linear-blend skinning with a uniform joint palette.
pub const SKINNING: &str = include_str!("skinning.glsl");
