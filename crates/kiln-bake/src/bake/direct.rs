//! Stage 3: direct light. Fully baked lights, emitters and the sky go into one layer, each
//! mixed light into its own; all of it is what the first bounce reflects.

use super::denoise::Guides;
use super::emitters::Emitters;
use super::jobs::TexelJob;
use super::pages::{blank, vec_pages};
use super::sampling::{sample_hemispheres, Budget};
use super::{BakeCtx, BakeError, Lighting, Pages};
use crate::rng::Rng;
use glam::Vec3;
use kiln_scene::LightMode;
use rayon::prelude::*;
use std::f32::consts::PI;

/// Irradiance at one texel, from its lights.
#[derive(Default)]
struct TexelLight {
    /// Fully baked lights and emitters.
    baked: Vec3,
    /// Per light in [`BakeCtx::lights`] order: a mixed light's (zero for the others).
    mixed: Vec<Vec3>,
}

/// Lights every texel directly; the layers hold E/pi. The sky's light, soft as indirect light
/// is, is sampled adaptively and denoised as the bounces are before it joins the baked layer;
/// returns the rays per texel the sky took on average (0 without one).
pub(super) fn direct_light(ctx: &BakeCtx, jobs: &[TexelJob], guides: Option<&Guides>) -> Result<(Lighting, f64), BakeError> {
    let emitters = Emitters::new(&ctx.ray_scene);
    ctx.progress.stage("direct light", jobs.len() as u64);
    let direct: Vec<TexelLight> = jobs
        .par_iter()
        .enumerate()
        .map(|(ji, job)| {
            if ctx.stopping() {
                return TexelLight::default();
            }
            let lit = direct_texel(ctx, &emitters, ji, job);
            ctx.progress.advance(1);
            lit
        })
        .collect();
    ctx.check_cancelled()?;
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
            let samples = e.iter().map(|e| e.samples as f64).sum::<f64>() / jobs.len().max(1) as f64;
            let mean: Vec<Vec3> = e.iter().map(|e| e.mean).collect();
            let sky = match guides {
                Some(g) => g.denoise(&mean, &e.iter().map(|e| e.var).collect::<Vec<_>>(), ctx.o.indirect_filter),
                None => mean,
            };
            (sky, samples)
        }
        None => (vec![Vec3::ZERO; jobs.len()], 0.0),
    };
    let inv_pi = 1.0 / PI;
    let mut lighting = Lighting {
        baked: blank(sizes),
        lights: ctx.lights.iter().map(|_| blank(sizes)).collect::<Vec<Pages>>(),
        covered: vec_pages(sizes, false),
        bounce_source: blank(sizes),
    };
    for ((job, t), sky) in jobs.iter().zip(&direct).zip(&sky) {
        let i = ctx.texel_index(job.page, job.x, job.y);
        let mut all = t.baked + *sky;
        lighting.baked[job.page][i] = all * inv_pi;
        for (li, e) in t.mixed.iter().enumerate() {
            lighting.lights[li][job.page][i] = *e * inv_pi;
            all += *e;
        }
        lighting.bounce_source[job.page][i] = all * inv_pi;
        lighting.covered[job.page][i] = true;
    }
    Ok((lighting, sky_samples))
}

/// Irradiance at one texel (job `ji`): from fully baked lights and emitters, and per light
/// from each mixed one.
fn direct_texel(ctx: &BakeCtx, emitters: &Emitters, ji: usize, job: &TexelJob) -> TexelLight {
    let eps = ctx.eps;
    let mut baked = Vec3::ZERO;
    let mut mixed = vec![Vec3::ZERO; ctx.lights.len()];
    let mut rng = Rng::new(ctx.o.seed, 1, ji as u64);
    let mut count = 0u64;
    for &(p, n, w) in &job.points {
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
                match light.mode {
                    LightMode::Mixed => mixed[li] += e * (w * through),
                    _ => baked += e * (w * through),
                }
            }
        }
        if !emitters.area.is_empty() {
            let per_point = ctx.o.area_samples.div_ceil(job.points.len() as u32).max(1);
            baked += emitters.irradiance(ctx, origin, n, per_point, &mut rng, &mut count) * w;
        }
    }
    ctx.count_rays(count);
    TexelLight { baked, mixed }
}
