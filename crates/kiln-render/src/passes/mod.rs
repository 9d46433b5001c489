//! One module per pass, each with its shaders beside it. A pass owns its programs and issues
//! the draws for one job of the frame; the frame's plan says when each runs.

pub mod fullscreen;
pub mod shadow_volume;
pub mod surface;

/// One buildable program variant, fully composed.
pub struct VariantSource {
    /// A readable name (shader errors and the validation test name it).
    pub name: String,
    /// The vertex shader's full source.
    pub vertex: String,
    /// The fragment shader's full source.
    pub fragment: String,
    /// Attribute locations to bind before linking.
    pub attributes: &'static [(u32, &'static str)],
}

/// Every variant of every pass (the glslangValidator test compiles each of them).
pub fn all_variants() -> Vec<VariantSource> {
    let mut v: Vec<VariantSource> = surface::SurfaceVariant::all().into_iter().map(|v| v.source()).collect();
    v.extend(shadow_volume::variants());
    v.extend(fullscreen::variants());
    v
}

/// Adds `w` to `warnings` unless it is there already (a warning per material, not per draw).
pub(crate) fn warn_once(warnings: &mut Vec<String>, w: String) {
    if !warnings.contains(&w) {
        warnings.push(w);
    }
}
