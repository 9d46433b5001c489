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
//! 7. world maps ([`world_map`]): the world-space maps for dynamic geometry; then, when
//!    asked, probes ([`probes`]): light probes on a tetrahedral mesh, for the same;
//! 8. assemble ([`assemble`]): buried texels filled, dilation, and the [`Baked`] result: the
//!    [`crate::output::BakeOutput`], [`BakeStats`] and page reports;
//! 9. seams ([`seams`]): the texels along smooth chart seams stitched, so both sides agree;
//! 10. reflections ([`reflections`]): when some material is glossy (or when asked), reflection
//!     probes captured from the finished lightmaps as cube maps, prefiltered by roughness.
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
mod probes;
mod reflections;
mod seams;
mod soft;
mod tail;
mod world_map;

pub use assemble::{BakeStats, Baked, PageReport, ProbeStats, ReflectionStats};
pub use helpers::limits::{BYTES_PER_TEXEL, MAX_PAGES};
pub use helpers::pages::dilate;
pub use helpers::work::Role;
pub use options::{
    BakeOptions, Directional, Progress, Quality, Reflections, Silent, AUTO_TEXELS, DEFAULT_MAX_TEXELS, DEFAULT_REFLECTION_SIZE,
};

use crate::error::BakeError;
use crate::shard::{Ledger, ShardPart};
use ctx::BakeCtx;
use helpers::emitters::Emitters;
use helpers::work::Work;
use kiln_scene::Scene;
use std::time::Instant;

/// Bakes `scene`'s static geometry as `o` asks, reporting to `progress`.
///
/// Fails when nothing is static, when a mesh or the atlas does not fit the pages, or when
/// `progress` cancels.
pub fn bake(scene: &Scene, o: &BakeOptions, progress: &dyn Progress) -> Result<Baked, BakeError> {
    run(scene, o, progress, &Work::whole())
}

/// What one run of a sharded bake gives ([`bake_share`]).
pub enum Share {
    /// A shard's results of the next round, for its file.
    Part(ShardPart),
    /// The merge of the last round: the bake, the same bits as [`bake`]'s.
    Done(Box<Baked>),
    /// The merge of a round after which the bake needs another: the shards of round `round`
    /// (from 0) are baked next.
    NeedsRound {
        /// The round the shards bake next (the ledger's round count).
        round: usize,
    },
}

/// One run of a sharded bake (`crate::shard`): as [`Role`] says, a shard's share of the round
/// after `ledger`'s, or the merge of `ledger` (which already holds the round just gathered).
/// Fails as [`bake`] does, and with [`BakeError::Shard`] when the ledger does not fit the bake.
pub fn bake_share(scene: &Scene, o: &BakeOptions, progress: &dyn Progress, ledger: &Ledger, role: Role) -> Result<Share, BakeError> {
    let work = Work::sharded(ledger, role);
    match (run(scene, o, progress, &work), role) {
        (Err(BakeError::RoundDone), Role::Shard { .. }) => work.take_part().map(Share::Part).ok_or(BakeError::RoundDone),
        (Err(BakeError::RoundDone), Role::Merge) => Ok(Share::NeedsRound { round: ledger.rounds.len() }),
        (Ok(_), Role::Shard { .. }) => {
            Err(BakeError::Shard("the ledger already holds every round of this bake: merge it (kiln merge)".to_string()))
        }
        (Ok(baked), Role::Merge) if work.loops() == ledger.rounds.len() => Ok(Share::Done(Box::new(baked))),
        (Ok(_), Role::Merge) => {
            Err(BakeError::Shard(format!("the ledger holds {} rounds, but the bake has {}", ledger.rounds.len(), work.loops())))
        }
        (Err(e), _) => Err(e),
    }
}

/// [`bake`], its per-texel loops run as `work` says.
fn run(scene: &Scene, o: &BakeOptions, progress: &dyn Progress, work: &Work) -> Result<Baked, BakeError> {
    let started = Instant::now();
    let unlit = helpers::unlit::as_emitters(scene);
    let scene = unlit.as_ref().unwrap_or(scene);
    let dynamic = scene.dynamic_nodes();
    // Static geometry never moves: it is baked at its default morph weights (node weights,
    // else the mesh's), as the renderer draws it.
    let morphed = kiln_scene::morph_static_meshes(scene, &dynamic);
    let scene = morphed.as_ref().unwrap_or(scene);
    let statics: Vec<_> = scene.mesh_instances().into_iter().filter(|i| !dynamic[i.node]).collect();
    if statics.is_empty() {
        return Err(BakeError::NoStaticGeometry);
    }
    let mut laps = Laps::new();
    let atlas = layout::lay_out(scene, &statics, o, progress)?;
    laps.lap("layout");
    let mut ctx = BakeCtx::new(scene, o, progress, &dynamic, atlas);
    ctx.work = work;
    ctx.directional = match o.directional {
        Directional::On => true,
        Directional::Off => false,
        Directional::Auto => statics.iter().any(|i| {
            let material = |p: &kiln_scene::Primitive| p.material.and_then(|m| scene.materials.get(m));
            scene.meshes[i.mesh].primitives.iter().any(|p| material(p).is_some_and(|m| m.normal_texture.is_some()))
        }),
    };
    reflections::check_points(&ctx)?;
    let mut jobs = jobs::texel_jobs(&ctx);
    work.check_texels(|| crate::shard::texels_digest(jobs.iter().map(|j| (j.page as u32, j.x, j.y, j.points.as_slice()))))?;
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
    let tail = tail::add_remaining_bounces(&ctx, &jobs, &mut lighting, before_bounces);
    laps.lap("bounces");
    // What the final gathers read, summed once for both.
    let finished = (ctx.directional || o.probes.is_some()).then(|| bounce::finished_light(&ctx, &lighting));
    if let Some(finished) = finished.as_ref().filter(|_| ctx.directional) {
        lighting.soft_direction = Some(soft::stage(&ctx, &jobs, finished, &emitters)?);
        laps.lap("soft light's direction");
    }
    let world_maps = world_map::stage(&ctx);
    laps.lap("world maps");
    let probes = match finished.as_ref().filter(|_| o.probes.is_some()) {
        Some(finished) => {
            let made = probes::stage(&ctx, finished, &emitters)?;
            laps.lap("probes");
            made
        }
        None => None,
    };
    // Its pages go before the assembly makes the output's.
    drop(finished);
    let mut baked = assemble::assemble(&ctx, &jobs, lighting, world_maps, guides.as_ref(), started);
    laps.lap("assemble");
    if let Some((field, placed)) = probes {
        baked.stats.probes = Some(ProbeStats {
            probes: field.positions.len(),
            dropped: placed - field.positions.len(),
            tetrahedra: field.tet_count(),
            cut: field.cuts.iter().filter(|c| c.is_some()).count(),
            seconds: laps.seconds.iter().rev().find(|(n, _)| n == "probes").map_or(0.0, |s| s.1),
            bytes: crate::output::probe_extension(&field).to_string().len(),
        });
        baked.output.probes = Some(field);
    }
    seams::stitch(&ctx, &mut baked.output.layers);
    laps.lap("seams");
    if reflections::wanted(&ctx) {
        baked.output.reflections = reflections::stage(&ctx, &baked.output.layers, &emitters)?;
        laps.lap("reflections");
        baked.stats.reflections = Some(ReflectionStats {
            probes: baked.output.reflections.len(),
            size: o.reflections.size,
            bytes: baked.output.reflections.iter().flat_map(|r| r.pngs.iter().flatten()).map(Vec::len).sum(),
            seconds: laps.seconds.last().map_or(0.0, |s| s.1),
        });
    }
    let mut soft = Vec::new();
    if !emitters.area.is_empty() {
        soft.push(("emitter samples".to_string(), emitter_samples));
    }
    if ctx.sky.is_some() {
        soft.push(("skylight".to_string(), sky_samples));
    }
    soft.extend(bounce_samples.into_iter().enumerate().map(|(i, s)| (format!("bounce {}", i + 1), s)));
    baked.stats.soft_samples = soft;
    baked.stats.bounce_tail = tail;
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
