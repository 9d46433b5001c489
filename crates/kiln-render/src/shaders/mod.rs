//! GLSL ES 1.00 chunks that more than one pass composes into its programs (each pass keeps
//! its own `.vert`/`.frag` beside its module and prepends what it needs of these).
//!
//! Every source is a [`Chunk`]: its file name and text. Programs are
//! [`ProgramRecipe`](crate::passes::ProgramRecipe)s over chunks, so another GLES2 client (the
//! WebGL page `kiln web` writes) composes the same programs from the same text.

/// One GLSL source file, as compiled into kiln: its file name (unique among kiln's shader
/// sources, so a client can store each chunk once) and its text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    /// The file name, e.g. `color.glsl` or `surface.frag`.
    pub name: &'static str,
    /// The GLSL text.
    pub source: &'static str,
}

/// sRGB encode/decode.
pub const COLOR: Chunk = Chunk { name: "color.glsl", source: include_str!("color.glsl") };
/// The tone curves (none, Khronos PBR Neutral, ACES), chosen by a uniform.
pub const TONEMAP: Chunk = Chunk { name: "tonemap.glsl", source: include_str!("tonemap.glsl") };
/// Linear and exponential fog.
pub const FOG: Chunk = Chunk { name: "fog.glsl", source: include_str!("fog.glsl") };
/// The normalised Blinn-Phong lobe and its roughness-to-exponent mapping (before LIGHTS).
pub const SPECULAR: Chunk = Chunk { name: "specular.glsl", source: include_str!("specular.glsl") };
/// Cycles' bump shadowing term on normal-mapped diffuse light (BUMP_SHADOWING programs only,
/// before LIGHTS and PREBAKED).
pub const BUMP: Chunk = Chunk { name: "bump.glsl", source: include_str!("bump.glsl") };
/// The OpenGL light model (diffuse and specular sums) for a few lights in one pass.
pub const LIGHTS: Chunk = Chunk { name: "lights.glsl", source: include_str!("lights.glsl") };
/// Prebaked light (lightmap layers, world maps, probes) at a pixel's shading normal: the one
/// place surface programs read baked light, direction pages included.
pub const PREBAKED: Chunk = Chunk { name: "prebaked.glsl", source: include_str!("prebaked.glsl") };
/// Environment specular from a reflection probe's cube map: box projection, the LOD for
/// roughness and the environment BRDF (after PREBAKED).
pub const ENVIRONMENT: Chunk = Chunk { name: "environment.glsl", source: include_str!("environment.glsl") };
/// Light probes: the L2 SH of an object's light, evaluated for a normal.
pub const PROBES: Chunk = Chunk { name: "probes.glsl", source: include_str!("probes.glsl") };
/// Light probes for large objects: a second sample's SH, blended per vertex by position
/// (after PROBES).
pub const PROBE_ENDS: Chunk = Chunk { name: "probe_ends.glsl", source: include_str!("probe_ends.glsl") };
/// Linear-blend skinning with a uniform joint palette.
pub const SKINNING: Chunk = Chunk { name: "skinning.glsl", source: include_str!("skinning.glsl") };
/// Morph targets: the largest weights' displacements as attributes (morph variants only).
pub const MORPH: Chunk = Chunk { name: "morph.glsl", source: include_str!("morph.glsl") };
