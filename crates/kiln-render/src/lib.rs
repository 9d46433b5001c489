//! kiln's renderer: it turns a [`kiln_scene::Scene`] into pixels through the GLES2 backend.
//!
//! A frame has a front end and a back end, as in Doom 3 BFG. The front end ([`front`]) is
//! GL-free: from the scene, the settings and a baked file's [`BakedFacts`] it gathers the
//! frame's facts (draw lists, lights, per-frame constants), plans the frame as a list of steps
//! (`front::plan`, pure and unit-tested) and decides each step's scissor and shadow volumes
//! (`front::shadows`: casters, extents, z-pass or z-fail, silhouettes). The back end
//! ([`Renderer`] in `frame`, the passes in `passes`) walks the steps and only issues GL,
//! each step handed to the pass that owns its programs (`passes::surface`,
//! `passes::shadow_volume`, `passes::fullscreen`). Passes state their whole GL state through
//! `kiln_gl::StateCache`. Shaders are `#version 100`, composed from the shared chunks in
//! `shaders/` and each pass's own sources by `#define` variants.
//!
//! Modules from the ground up: `settings`, `limits`, `attributes` and `error` need nothing
//! else here; `front` needs only them; `gpu_scene` holds GPU resources; `passes` draw;
//! `frame` runs. No module imports one above it.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

pub mod attributes;
mod error;
pub mod frame;
pub mod front;
mod gpu_scene;
pub mod limits;
pub mod passes;
mod settings;
pub mod shaders;
mod stats;

pub use error::RenderError;
pub use frame::{decode_rgbe, default_ambient, light_level, luminance, LinearImage, Renderer, PHOTOMETRIC_LEVEL};
pub use front::frame_lights;
pub use front::{AlphaKind, BakedFacts, Draw, DrawLists, DrawSet, FrameCtx, FrameLight, FramePlan, PassConstants};
pub use gpu_scene::{
    lightmap_range, lightmap_totals, plan_batches, planned_texture, primitive_batches, sampler_state, skin_shader_influences,
    tangent_stream, BatchData, BatchPlan, GpuLightmaps, GpuPrimitive, GpuScene, PlannedTexture, CAP_OFFSET,
};
pub use settings::{
    default_dynamic_lighting, gl_debug_requested, Casters, DynamicLighting, Fog, FrameOutput, FrameSettings, ToneMap, View,
    SHADOW_PROXY_ERROR,
};
pub use stats::FrameStats;
