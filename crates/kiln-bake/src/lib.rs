//! kiln's world export (`kiln bake`): what can be precomputed about light, precomputed.
//!
//! [`bake`] takes a scene and returns, for its static geometry, lightmap UVs, lightmap pages
//! per layer (everything fully baked plus indirect light; one layer per mixed light) and the
//! world-space 2.5D maps for dynamic geometry; [`output`] writes them into a glTF file
//! described by docs/FORMAT.md.

mod bake;
mod light;
pub mod output;
pub mod raster;
mod rng;
pub mod uv;

pub use bake::{bake, dilate, BakeOptions, BakeStats, Baked, Progress, Silent};
pub use light::{cosine_direction, BakeLight};
