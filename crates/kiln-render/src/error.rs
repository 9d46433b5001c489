//! The renderer's errors: one line each, saying what to do where the user can act.

use crate::View;
use kiln_gl::GlError;

/// Why a frame or an upload failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The GL backend failed (context, shader, target, or a fault `--gl-debug` caught).
    #[error(transparent)]
    Gl(#[from] GlError),
    /// A per-light view names a light the scene lacks.
    #[error("there is no light {light} (the scene has {count})")]
    NoSuchLight {
        /// The light asked for.
        light: usize,
        /// How many the scene has.
        count: usize,
    },
    /// A per-light view without `--light N`.
    #[error("the {0:?} view needs --light N")]
    ViewNeedsLight(View),
    /// The lightmap view of a file without a bake.
    #[error("the lightmap view needs a baked file (kiln bake IN -o OUT.glb)")]
    ViewNeedsBake,
    /// Probe lighting asked of a file baked without probes.
    #[error("--dynamic-lighting probes needs a file baked with light probes (kiln bake --probe-spacing auto)")]
    NoProbes,
    /// The probes view asked of a file without probes.
    #[error("--view probes needs a file baked with light probes (kiln bake --probe-spacing auto)")]
    ViewNeedsProbes,
    /// The reflections view asked of a file without reflection probes.
    #[error("--view reflections needs a file baked with reflection probes (kiln bake --reflection-probe X,Y,Z)")]
    ViewNeedsReflections,
    /// Shadows or a stencil view on a target without a stencil buffer.
    #[error("this GPU gave no stencil buffer, which {0} needs; render with --shadows off, or use a GPU with OES_packed_depth_stencil")]
    NoStencil(&'static str),
    /// Scene data could not be put on the GPU.
    #[error("uploading the scene: {0}")]
    Upload(String),
}
