//! What a frame did: counters the passes fill in, for `--stats`, tests and `kiln bench`.

/// What the last frame did, for tests and `kiln bench`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Lights drawn with stencil shadows.
    pub shadowed_lights: usize,
    /// Casters drawn into their volumes, summed over lights.
    pub volume_casters: usize,
    /// Of those, the ones counted with z-fail.
    pub zfail_casters: usize,
    /// Casters within a light's reach whose shadow cannot reach the screen: no volume drawn.
    pub culled_casters: usize,
    /// Silhouette quads extruded, summed over lights.
    pub silhouette_quads: usize,
    /// Pixels covered by the scissors of the scissored steps, summed.
    pub scissor_pixels: u64,
    /// The steps the frame ran.
    pub steps: usize,
    /// With `Renderer::profile`: milliseconds per step label (see `Step::label`),
    /// each step bracketed by `glFinish`, in the order the labels first ran.
    pub step_ms: Vec<(String, f64)>,
}
