//! What the stages use and no stage is: the bake's helpers. None of them imports a stage.
//!
//! - [`sampling`]: adaptive hemisphere sampling of the soft light (sky, bounces), guided by
//!   what neighbours' first rays found, and the running sums the emitters' sampler shares;
//! - [`denoise`]: the edge-aware à-trous filter of the soft light and its [`denoise::Guides`];
//! - [`emitters`]: emissive triangles as area lights, sampled with multiple importance;
//! - [`surface`]: what rays see of materials (texture lookups, alpha-masked and blended
//!   surfaces light passes through);
//! - [`pages`]: lightmap pages in memory (allocation, bilinear lookups, dilation);
//! - [`prefilter`]: reflection probes' mip chains, prefiltered by roughness;
//! - [`sides`]: both sides of double-sided open surfaces, as back twins with texels of
//!   their own;
//! - [`limits`]: the memory a bake may take, checked before it is allocated;
//! - [`unlit`]: KHR_materials_unlit surfaces as the bake sees them (emitters that reflect
//!   nothing).
//! - [`bumps`]: normal maps as the bake sees them (the light normal-mapped texels reflect);
//! - [`work`]: how the per-texel loops run: all here, or one round of a sharded bake.

pub(super) mod bumps;
pub(super) mod denoise;
pub(super) mod emitters;
pub(super) mod limits;
pub(super) mod pages;
pub(super) mod prefilter;
pub(super) mod sampling;
pub(super) mod sides;
pub(super) mod surface;
pub(super) mod unlit;
pub(super) mod work;
