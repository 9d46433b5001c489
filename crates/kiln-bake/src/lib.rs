//! kiln's world export (`kiln bake`): what can be precomputed about light, precomputed.
//!
//! [`bake()`] takes a scene and returns, for its static geometry, lightmap UVs, lightmap pages
//! per layer (everything fully baked plus indirect light; one layer per mixed light) and the
//! world-space 2.5D maps for dynamic geometry; [`output`] writes them into a glTF file
//! described by docs/FORMAT.md. Failures are [`BakeError`]s.
//!
//! The lightmap modules build on each other in one direction:
//! [`texel`] (texel space, centre ownership, which texels a triangle touches) <- [`uv`]
//! (laying out and checking TEXCOORD_1) <- [`raster`] (texels to surface points) <- the
//! bake's stages.
//!
//! The bake lives in `src/bake/`: `bake/mod.rs` lists its stages in the order [`bake()`] runs
//! them, one file each (layout, texels, buried texels, denoiser guides, direct light, bounces
//! and their tail, world maps, assemble, seams); `bake/ctx.rs` holds what the stages share,
//! `bake/options.rs` what a bake is asked, and `bake/helpers/` what the stages use and no stage
//! is (sampling, denoising, emitters, materials, pages, sides, limits). No module imports one
//! that imports it back, directly or through others.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod bake;
mod error;
mod light;
pub mod output;
pub mod raster;
mod rng;
pub mod shard;
pub mod texel;
pub mod uv;

pub use bake::{
    bake, bake_share, dilate, BakeOptions, BakeStats, Baked, Directional, PageReport, Progress, Quality, ReflectionStats, Reflections,
    Role, Share, Silent, AUTO_TEXELS, BYTES_PER_TEXEL, DEFAULT_MAX_TEXELS, DEFAULT_REFLECTION_SIZE, MAX_PAGES,
};
pub use error::BakeError;
pub use light::{cosine_direction, BakeLight};
