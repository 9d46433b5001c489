//! Budgets the renderer plans with: how many lights, layers and joints one draw may take,
//! derived from the GLES2 minimums or the queried limits.

use kiln_gl::Capabilities;

/// Finite shadow volumes end this much past their extent (`FrameCtx::caster_extent`), so
/// that rounding, and the far cap's chords between extruded vertices, never open a gap inside
/// it: kiln-shadow's volume rules, which the page shares.
pub use kiln_shadow::frame::EXTRUSION_MARGIN;

/// Lights the base pass evaluates in one go (four vec4 uniforms each).
pub const MAX_BASE_LIGHTS: usize = 8;

/// The most mixed-light layers the base pass sums: with base colour, emission and the baked
/// layer that is seven of the eight texture units GLES2 guarantees.
pub const MAX_EXTRA_LAYERS: usize = 4;

/// Vertex uniform vectors the surface pass needs besides the joint palette: matrices (15), eye
/// and view axis (2), UV transform (3) and per-vertex lights (4 per light + 1), with slack
/// for drivers that pack less tightly.
const RESERVED_VERTEX_VECTORS: u32 = 52;

/// The most joints a palette holds: enough for every test asset in one batch where the GPU
/// allows, small enough to keep uniform uploads cheap.
const MAX_PALETTE_JOINTS: u32 = 64;

/// Fragment uniform vectors the surface pass uses besides its lights.
const FRAGMENT_VECTORS_BESIDES_LIGHTS: usize = 12;

/// Joints that fit the palette for a vertex uniform budget (25 at the GLES2 minimum of 128).
/// Never below 24, the most one triangle can name (three vertices, eight influences each).
pub fn palette_joints_for(max_vertex_uniform_vectors: u32) -> u16 {
    (max_vertex_uniform_vectors.saturating_sub(RESERVED_VERTEX_VECTORS) / 3).clamp(24, MAX_PALETTE_JOINTS) as u16
}

/// Per-pixel lights need their uniforms in the fragment shader; GLES2 guarantees only 16
/// fragment vectors, so the eight-light base pass goes per pixel only where the queried
/// budget holds them. A single light's pass (four vectors) always fits.
pub fn base_lights_fit_per_pixel(caps: &Capabilities) -> bool {
    caps.max_fragment_uniform_vectors as usize >= BASE_LIGHTS_FRAGMENT_VECTORS
}

/// The fragment uniform vectors the eight-light base pass needs per pixel (see
/// [`base_lights_fit_per_pixel`]).
pub const BASE_LIGHTS_FRAGMENT_VECTORS: usize = MAX_BASE_LIGHTS * 4 + FRAGMENT_VECTORS_BESIDES_LIGHTS;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gles2_minimum_palette_holds_one_triangle_of_eight_influences() {
        assert_eq!(palette_joints_for(128), 25);
        assert_eq!(palette_joints_for(0), 24);
        assert_eq!(palette_joints_for(4096), 64);
    }
}
