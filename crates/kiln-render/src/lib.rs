//! kiln's renderer: it turns a [`kiln_scene::Scene`] into pixels through the GLES2 backend.
//!
//! Each frame, [`Renderer::render`] gathers a frame context (draw lists, lights, per-frame
//! constants: `context`), plans the frame as a list of steps from it (`frame::plan`, pure and
//! unit-tested) and walks the steps, each handed to the pass that owns its programs
//! (`passes::surface`, `passes::shadow_volume`, `passes::fullscreen`). Passes state their
//! whole GL state through `kiln_gl::StateCache`. Shaders are `#version 100`, composed from the
//! shared chunks in `shaders/` and each pass's own sources by `#define` variants.
//!
//! Modules from the ground up: `settings`, `limits`, `attributes` and `error` need nothing
//! else here; `gpu_scene` holds GPU resources; `draws` and `lights` describe a frame's
//! content; `context` gathers them; `passes` draw; `frame` plans and runs.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

pub mod attributes;
mod context;
mod draws;
mod error;
pub mod frame;
mod gpu_scene;
mod lights;
pub mod limits;
pub mod passes;
mod settings;
pub mod shaders;
mod stats;

pub use context::{DrawSet, FrameCtx, PassConstants};
pub use draws::{AlphaKind, Draw, DrawLists};
pub use error::RenderError;
pub use frame::{decode_rgbe, default_ambient, light_level, luminance, LinearImage, Renderer, PHOTOMETRIC_LEVEL};
pub use gpu_scene::{
    lightmap_range, lightmap_totals, plan_batches, primitive_batches, skin_shader_influences, BatchData, BatchPlan, GpuLightmaps,
    GpuPrimitive, GpuScene, CAP_OFFSET,
};
pub use lights::{frame_lights, FrameLight};
pub use settings::{gl_debug_requested, Casters, DynamicLighting, Fog, FrameOutput, FrameSettings, ToneMap, View, SHADOW_PROXY_ERROR};
pub use stats::FrameStats;
