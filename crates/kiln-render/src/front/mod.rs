//! The front end: everything a frame draws, decided before any GL call and without GL.
//!
//! [`FrameCtx`] gathers the frame's facts (settings, per-frame constants, draw lists, lights)
//! from the scene and, for a baked file, the [`BakedFacts`] of its lightmaps. [`plan`] turns
//! them into the frame's steps; [`shadows`] gives each step's shadow volumes (casters,
//! rectangles, extents, z-pass or z-fail, silhouettes); [`FramePlan`] holds all three with
//! each step's scissor. The back end (`frame`, `passes`) only issues GL for what it holds.
//! Modules here never import the back end, so a frame can be planned and tested with no
//! context, and other renderers of kiln's frame (kiln web's page) read the same decisions.

mod ctx;
mod draws;
mod frame_plan;
mod lights;
mod morph;
pub mod plan;
mod reflections;
mod shading;
pub mod shadows;
mod sources;

pub use ctx::{DrawSet, FrameCtx, PassConstants};
pub use draws::{scene_depth_range, AlphaKind, Draw, DrawLists};
pub use frame_plan::{FramePlan, PlannedStep};
pub use lights::{frame_lights, to_rect, to_scissor, FrameLight};
pub use morph::MorphSplit;
pub use reflections::reflection_probe;
pub use shading::{BakedSource, FogMode, Prebaked, Shading, SurfaceMode, SurfaceView};
pub use sources::{source_spec, BakedFacts, Placement, PrebakedTexture, SourceSpec};

#[cfg(test)]
mod tests;
