//! The world export, end to end: [`bake`] runs these stages in order, each in its own file,
//! over one [`BakeCtx`] (`ctx.rs`: what the stages share):
//!
//! 1. layout ([`layout`]): lightmap layouts per mesh, instances packed into power-of-two pages;
//! 2. texels ([`jobs`]): texels rasterised to surface points, moved out of geometry they lie
//!    inside;
//! 3. buried texels ([`buried`]): the texels whose surface lies inside a closed solid, marked;
//! 4. denoiser guides ([`guides`]): what the denoiser and the adaptive sampler know of texels;
//! 5. direct light ([`direct`]): every punctual light, emissive triangles and the sky, with
//!    ray-cast occlusion (alpha-masked cut-outs let light through), into the fully baked layer
//!    and one layer per mixed light; the sky's and the emitters' light, soft as indirect light
//!    is, sampled adaptively and denoised;
//! 6. bounces ([`bounce`]): diffuse bounces gathered off the previous bounce's light, sampled
//!    adaptively and denoised the same way; then ([`tail`]) the bounces not gathered, as a
//!    geometric series of the last;
//! 7. world maps ([`world_map`]): the world-space maps for dynamic geometry;
//! 8. assemble ([`assemble`]): buried texels filled, dilation, and the [`Baked`] result: the
//!    [`crate::output::BakeOutput`], [`BakeStats`] and page reports;
//! 9. seams ([`seams`]): the texels along smooth chart seams stitched, so both sides agree.
//!
//! Each stage is timed under its name ([`BakeStats::stage_seconds`]; the bounces' time holds
//! the tail's). [`options`] holds what a bake is asked ([`BakeOptions`], [`Quality`]) and
//! where it reports ([`Progress`]). What the stages use and no stage is, lives in
//! [`helpers`]: adaptive hemisphere sampling, the denoiser, emitters as area lights, what rays
//! see of materials, lightmap pages in memory, the sides of double-sided surfaces, and the
//! resource limits. Helpers never import a stage, and no stage imports this file.
//!
//! Everything that draws random numbers keys them by texel and sample, and results are
//! gathered in texel order, so the bytes do not depend on the thread count.

mod assemble;
mod bounce;
mod buried;
mod ctx;
mod direct;
mod guides;
mod helpers;
mod jobs;
mod layout;
mod options;
mod seams;
mod tail;
mod world_map;

pub use assemble::{BakeStats, Baked, PageReport};
pub use helpers::limits::{BYTES_PER_TEXEL, MAX_PAGES};
pub use helpers::pages::dilate;
pub use options::{BakeOptions, Progress, Quality, Silent, AUTO_TEXELS, DEFAULT_MAX_TEXELS};

use crate::error::BakeError;
use ctx::BakeCtx;
use helpers::emitters::Emitters;
use kiln_scene::Scene;
use std::time::Instant;

/// Bakes `scene`'s static geometry as `o` asks, reporting to `progress`.
///
/// Fails when nothing is static, when a mesh or the atlas does not fit the pages, or when
/// `progress` cancels.
pub fn bake(scene: &Scene, o: &BakeOptions, progress: &dyn Progress) -> Result<Baked, BakeError> {
    let started = Instant::now();
    let unlit = helpers::unlit::as_emitters(scene);
    let scene = unlit.as_ref().unwrap_or(scene);
    let dynamic = scene.dynamic_nodes();
    let statics: Vec<_> = scene.mesh_instances().into_iter().filter(|i| !dynamic[i.node]).collect();
    if statics.is_empty() {
        return Err(BakeError::NoStaticGeometry);
    }
    let mut laps = Laps::new();
    let atlas = layout::lay_out(scene, &statics, o, progress)?;
    laps.lap("layout");
    let ctx = BakeCtx::new(scene, o, progress, &dynamic, atlas);
    let mut jobs = jobs::texel_jobs(&ctx);
    laps.lap("texels");
    buried::mark(&ctx, &mut jobs);
    laps.lap("buried texels");
    let emitters = Emitters::new(&ctx.ray_scene);
    let guides = guides::guides(&ctx, &jobs, &emitters);
    laps.lap("denoiser guides");
    let (mut lighting, sky_samples, emitter_samples) = direct::direct_light(&ctx, &jobs, &emitters, guides.as_ref())?;
    laps.lap("direct light");
    let before_bounces = tail::total(&ctx, &jobs, &lighting.baked);
    let bounce_samples = bounce::bounces(&ctx, &jobs, guides.as_ref(), &mut lighting)?;
    tail::add_remaining_bounces(&ctx, &jobs, &mut lighting, before_bounces);
    laps.lap("bounces");
    let world_maps = world_map::stage(&ctx);
    laps.lap("world maps");
    let mut baked = assemble::assemble(&ctx, &jobs, lighting, world_maps, guides.as_ref(), started);
    laps.lap("assemble");
    seams::stitch(&ctx, &mut baked.output.layers);
    laps.lap("seams");
    let mut soft = Vec::new();
    if !emitters.area.is_empty() {
        soft.push(("emitter samples".to_string(), emitter_samples));
    }
    if ctx.sky.is_some() {
        soft.push(("skylight".to_string(), sky_samples));
    }
    soft.extend(bounce_samples.into_iter().enumerate().map(|(i, s)| (format!("bounce {}", i + 1), s)));
    baked.stats.soft_samples = soft;
    baked.stats.stage_seconds = laps.seconds;
    baked.stats.seconds = started.elapsed().as_secs_f64();
    Ok(baked)
}

/// The wall-clock seconds of each stage, in order ([`BakeStats::stage_seconds`]).
struct Laps {
    seconds: Vec<(String, f64)>,
    clock: Instant,
}

impl Laps {
    fn new() -> Self {
        Laps { seconds: Vec::new(), clock: Instant::now() }
    }

    /// Ends the stage `name`: its time since the previous lap (or the start).
    fn lap(&mut self, name: &str) {
        self.seconds.push((name.to_string(), self.clock.elapsed().as_secs_f64()));
        self.clock = Instant::now();
    }
}
