//! Rectangle packing into power-of-two pages, and the diffuse texture atlas built on it.
//!
//! * [`pack()`] places rectangles (textures now, lightmap charts later) on as few POT pages as
//!   it can, each no larger than a given size, deterministically.
//! * [`build_texture_atlas`] packs a scene's base-colour textures into atlas pages and remaps
//!   the texture coordinates of the primitives that sample them, so that draws which only
//!   differed in their texture can share one.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

pub mod pack;
pub mod texture_atlas;

pub use pack::{nearest_pot, pack, PackError, PackRequest, PackedPages, Placement};
pub use texture_atlas::{build_texture_atlas, AtlasOptions, AtlasReport, ATLAS_SAMPLER, UV_EPSILON};
