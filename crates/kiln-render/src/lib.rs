//! kiln's renderer: it turns a [`kiln_scene::Scene`] into pixels through the GLES2 backend.
//!
//! The front end ([`Renderer::render`]) decides what to draw — visible instances, opaque
//! before blended, blended sorted back to front — and each pass under [`passes`] owns its
//! shaders and issues the GL calls for one job. Shaders are `#version 100`, composed from the
//! shared chunks in `shaders/` and the pass's own sources by `#define` variants.

mod frame;
mod gpu_scene;
pub mod passes;
pub mod shaders;

pub use frame::{Casters, DynamicLighting, Fog, FrameSettings, FrameStats, RenderError, Renderer, View};
pub use gpu_scene::GpuScene;
