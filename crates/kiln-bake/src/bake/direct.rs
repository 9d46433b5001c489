//! Stage 5, direct light. Fully baked lights, emitters ([`super::helpers::emitters`]) and the
//! sky go into one layer, each mixed light into its own; all of it is what the first bounce
//! reflects. The sky's and the emitters' light is sampled adaptively
//! ([`super::helpers::sampling`]) and denoised ([`super::helpers::denoise`]).

use super::ctx::{BakeCtx, Lighting, Pages, TexelJob};
use super::helpers::bumps::{soft_share, turned};
use super::helpers::denoise::Guides;
use super::helpers::emitters::Emitters;
use super::helpers::pages::{blank, vec_pages};
use super::helpers::sampling::{filtered, sample_hemispheres, Budget, Estimate, Sums, DARK_FLOOR};
use super::helpers::work::Record;
use crate::error::BakeError;
use crate::light::luminance;
use crate::rng::Rng;
use glam::Vec3;
use kiln_scene::LightMode;
use std::f32::consts::PI;

/// Irradiance at one texel, from its lights.
#[derive(Default)]
struct TexelLight {
    /// Fully baked lights.
    baked: Vec3,
    /// Per light in [`BakeCtx::lights`] order: a mixed light's (zero for the others).
    mixed: Vec<Vec3>,
}

/// Lights every texel directly; the layers hold E/pi. The sky's and the emitters' light, soft
/// as indirect light is, are sampled adaptively and denoised as the bounces are before they join
/// the baked layer. Returns the rays per texel the sky took and the emitter samples per texel,
/// on average (0 without a sky or emitters).
pub(super) fn direct_light(
    ctx: &BakeCtx,
    jobs: &[TexelJob],
    emitters: &Emitters,
    guides: Option<&Guides>,
) -> Result<(Lighting, f64, f64), BakeError> {
    ctx.progress.stage("direct light", jobs.len() as u64);
    let texel = |ji: usize| {
        if ctx.stopping() {
            return (TexelLight::default(), (Vec3::ZERO, Vec3::ZERO));
        }
        let lit = direct_texel(ctx, &jobs[ji]);
        ctx.progress.advance(1);
        lit
    };
    // Directional bakes' records hold the vector and the light at the mapped normals too,
    // under a name of their own (so that a ledger of another kind is refused, not misread);
    // the others' are as they were.
    let direct: Vec<(TexelLight, Option<(Vec3, Vec3)>)> = if ctx.directional {
        let lit = ctx.work.map("direct light, directional, mapped", jobs.len(), |ji| points(&jobs[ji]), texel)?;
        lit.into_iter().map(|(t, v)| (t, Some(v))).collect()
    } else {
        let lit = ctx.work.map("direct light", jobs.len(), |ji| points(&jobs[ji]), |ji| texel(ji).0)?;
        lit.into_iter().map(|t| (t, None)).collect()
    };
    ctx.check_cancelled()?;
    // Emitters are soft lights too: their light goes through the same edge-aware filter as
    // the sky's and the bounces', guided by each texel's variance, so the differences noise
    // cannot explain (their shadows) stay.
    let (emitted, emitter_samples) = match emitters.area.is_empty() {
        true => (vec![Vec3::ZERO; jobs.len()], 0.0),
        false => filtered(&emitter_light(ctx, emitters, jobs)?, guides, ctx.o.indirect_filter),
    };
    let sizes = &ctx.page_sizes;
    let (sky, sky_samples) = match &ctx.sky {
        Some(sky) => {
            // Cosine-weighted rays that leave the scene bring the sky's radiance from their
            // direction (E = pi x the mean, for cosine sampling). Bounces then reflect this
            // light; their own rays that escape add nothing, or the sky would count twice.
            let budget = Budget::of(ctx.o);
            ctx.progress.stage("skylight", jobs.len() as u64 * budget.passes());
            let e = sample_hemispheres(ctx, jobs, budget, 2, guides, |origin, _, dir| {
                sky.radiance(dir) * (PI * ctx.transmittance(origin, dir, f32::MAX))
            })?;
            filtered(&e, guides, ctx.o.indirect_filter)
        }
        None => (vec![Vec3::ZERO; jobs.len()], 0.0),
    };
    let inv_pi = 1.0 / PI;
    let mut lighting = Lighting {
        baked: blank(sizes),
        direction: ctx.directional.then(|| blank(sizes)),
        soft_direction: None,
        lights: ctx.lights.iter().map(|_| blank(sizes)).collect::<Vec<Pages>>(),
        covered: vec_pages(sizes, false),
        bounce_source: blank(sizes),
    };
    for (((job, (t, vectors)), sky), emitted) in jobs.iter().zip(&direct).zip(&sky).zip(&emitted) {
        let i = ctx.texel_index(job.page, job.x, job.y);
        let mut all = t.baked + *emitted + *sky;
        lighting.baked[job.page][i] = all * inv_pi;
        if let (Some(pages), Some((v, _))) = (&mut lighting.direction, vectors) {
            pages[job.page][i] = *v * inv_pi;
        }
        for (li, e) in t.mixed.iter().enumerate() {
            lighting.lights[li][job.page][i] = *e * inv_pi;
            all += *e;
        }
        // A normal-mapped texel reflects the light its mapped normals receive (helpers::bumps):
        // its lights' at each point, the soft light by the share of the hemisphere they see.
        if let (Some(bumps), Some((_, mapped))) = (&job.bumps, vectors) {
            all = *mapped + (*emitted + *sky) * soft_share(&job.points, bumps);
        }
        lighting.bounce_source[job.page][i] = all * inv_pi;
        lighting.covered[job.page][i] = true;
    }
    Ok((lighting, sky_samples, emitter_samples))
}

impl Record for TexelLight {
    fn put(&self, out: &mut Vec<u8>) {
        self.baked.put(out);
        self.mixed.put(out);
    }
    fn get(bytes: &mut &[u8]) -> Option<Self> {
        <(Vec3, Vec<Vec3>)>::get(bytes).map(|(baked, mixed)| TexelLight { baked, mixed })
    }
}

/// A job's estimated cost, by which shards divide a loop: its surface points.
fn points(job: &TexelJob) -> u64 {
    job.points.len() as u64
}

/// Irradiance at one texel from fully baked lights, and per light from each mixed one; and
/// the fully baked lights' irradiance vector: the luminance of each one's irradiance on a
/// plane facing it, times its direction, summed (what direction pages hold); and, for a
/// normal-mapped texel, every light's irradiance at its points' mapped normals (what it
/// reflects: [`super::helpers::bumps`]; zero for the others).
fn direct_texel(ctx: &BakeCtx, job: &TexelJob) -> (TexelLight, (Vec3, Vec3)) {
    let eps = ctx.eps;
    let mut baked = Vec3::ZERO;
    let mut mixed = vec![Vec3::ZERO; ctx.lights.len()];
    let mut vector = Vec3::ZERO;
    let mut mapped = Vec3::ZERO;
    let mut count = 0u64;
    for (k, &(p, n, w)) in job.points.iter().enumerate() {
        let bump = job.bumps.as_ref().map(|b| b[k]);
        let origin = p + n * eps;
        for (li, light) in ctx.lights.iter().enumerate() {
            let (dir, dist) = light.towards(p);
            let cos = n.dot(dir);
            if cos <= 0.0 {
                continue;
            }
            let e = light.unoccluded(p, cos);
            if e == Vec3::ZERO {
                continue;
            }
            count += 1;
            let t_max = if dist.is_finite() { dist - 2.0 * eps } else { f32::MAX };
            let through = ctx.transmittance(origin, dir, t_max);
            if through > 0.0 {
                if let Some(bump) = bump {
                    mapped += turned(e * (w * through), bump, n, dir, cos);
                }
                match light.mode {
                    LightMode::Mixed => mixed[li] += e * (w * through),
                    _ => {
                        baked += e * (w * through);
                        vector += dir * (luminance(e) / cos * w * through);
                    }
                }
            }
        }
    }
    ctx.count_rays(count);
    (TexelLight { baked, mixed }, (vector, mapped))
}

/// Takes `per_point` more emitter samples at each of job's points into `s`.
fn take_emitters(ctx: &BakeCtx, emitters: &Emitters, job: &TexelJob, s: &mut Sums, per_point: u32, rng: &mut Rng) {
    let mut rays = 0;
    let points = job.points.len() as f32;
    for &(p, n, w) in &job.points {
        // Each sample stands for the texel: its point's weight times the point count.
        let weight = w * points;
        emitters.irradiance_samples(ctx, (p + n * ctx.eps, n), per_point, rng, &mut rays, |e| {
            s.add(e * weight);
        });
    }
    s.per_point += per_point;
    ctx.count_rays(rays);
}

/// Irradiance from emissive surfaces at every texel, sampled as the soft light is
/// ([`super::helpers::sampling`]): every texel starts with `--area-samples`, then, while the standard
/// error of its estimate exceeds the target (relative to its own light, or to a fifth of the
/// mean over the texels for darker ones), doubles them, up to the multiple of the start that
/// the soft light may take. A few samples are plenty far from a small emitter and leave
/// blotches beside it, where its light is bright and half the points drawn on it face away.
fn emitter_light(ctx: &BakeCtx, emitters: &Emitters, jobs: &[TexelJob]) -> Result<Vec<Estimate>, BakeError> {
    let budget = Budget::of(ctx.o);
    let start = |job: &TexelJob| ctx.o.area_samples.div_ceil(job.points.len() as u32).max(1);
    ctx.progress.stage("emitters", jobs.len() as u64 * budget.passes());
    let mut sums: Vec<Sums> = ctx.work.map(
        "emitters",
        jobs.len(),
        |ji| points(&jobs[ji]),
        |ji| {
            let (job, mut s) = (&jobs[ji], Sums::default());
            if !ctx.stopping() {
                take_emitters(ctx, emitters, job, &mut s, start(job), &mut Rng::new(ctx.o.seed, 1, ji as u64));
                ctx.progress.advance(1);
            }
            s
        },
    )?;
    ctx.check_cancelled()?;
    let estimate = |s: &Sums, job: &TexelJob| s.estimate(job.points.len());
    if budget.adaptive() {
        // Summed in texel order: the floor does not depend on the thread count.
        let mean = sums.iter().zip(jobs).map(|(s, job)| luminance(estimate(s, job).mean) as f64).sum::<f64>() / jobs.len().max(1) as f64;
        let floor = (DARK_FLOOR as f64 * mean) as f32;
        let most = budget.max / budget.min;
        sums = ctx.work.map(
            "emitters, adaptive",
            jobs.len(),
            |ji| points(&jobs[ji]),
            |ji| {
                let (job, mut s) = (&jobs[ji], sums[ji]);
                let mut rng = Rng::new(ctx.o.seed, 3, ji as u64);
                let first = s.per_point;
                while !ctx.stopping() && s.per_point < first * most {
                    let e = estimate(&s, job);
                    if e.var.sqrt() <= budget.target * luminance(e.mean).max(floor) {
                        break;
                    }
                    let more = s.per_point.min(first * most - s.per_point);
                    take_emitters(ctx, emitters, job, &mut s, more, &mut rng);
                }
                ctx.progress.advance(1);
                s
            },
        )?;
        ctx.check_cancelled()?;
    }
    Ok(sums.iter().zip(jobs).map(|(s, job)| estimate(s, job)).collect())
}
