//! GLSL ES 1.00 chunks shared between passes, and the list of every shader variant kiln can
//! build (the glslangValidator test compiles each of them).

/// sRGB encode/decode.
pub const COLOR: &str = include_str!("color.glsl");
/// Linear and exponential fog.
pub const FOG: &str = include_str!("fog.glsl");
/// The OpenGL light model's diffuse term for a few lights in one pass.
pub const LIGHTS: &str = include_str!("lights.glsl");
/// Linear-blend skinning with a uniform joint palette.
pub const SKINNING: &str = include_str!("skinning.glsl");

/// One buildable program variant, fully composed.
pub struct VariantSource {
    pub name: String,
    pub vertex: String,
    pub fragment: String,
    /// Attribute locations to bind before linking.
    pub attributes: &'static [(u32, &'static str)],
}

/// Every variant of every pass.
pub fn all_variants() -> Vec<VariantSource> {
    let mut v: Vec<VariantSource> = crate::passes::base::BaseVariant::all().into_iter().map(|v| v.source()).collect();
    v.extend(crate::passes::shadow_volume::variants());
    v.extend(crate::passes::fullscreen::variants());
    v
}
