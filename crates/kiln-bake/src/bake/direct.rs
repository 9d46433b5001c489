//! Stage 3: direct light. Fully baked lights and emitters go into one layer, each mixed light
//! into its own; all of it is what the first bounce reflects.

use super::jobs::TexelJob;
use super::pages::{blank, vec_pages};
use super::{BakeCtx, BakeError, Lighting, Pages};
use crate::light::{cosine_direction, AreaLights, AreaTriangle};
use crate::rng::Rng;
use glam::Vec3;
use kiln_scene::{AlphaMode, LightMode, Scene};
use rayon::prelude::*;
use std::f32::consts::PI;

/// Lights every texel directly; the layers hold E/pi.
pub(super) fn direct_light(ctx: &BakeCtx, jobs: &[TexelJob]) -> Result<Lighting, BakeError> {
    let emitters = Emitters::new(&ctx.ray_scene);
    ctx.progress.stage("direct light", jobs.len() as u64);
    let direct: Vec<(Vec3, Vec<Vec3>)> = jobs
        .par_iter()
        .enumerate()
        .map(|(ji, job)| {
            if ctx.stopping() {
                return (Vec3::ZERO, Vec::new());
            }
            let lit = direct_texel(ctx, &emitters, ji, job);
            ctx.progress.advance(1);
            lit
        })
        .collect();
    ctx.check_cancelled()?;
    let sizes = &ctx.page_sizes;
    let inv_pi = 1.0 / PI;
    let mut lighting = Lighting {
        baked: blank(sizes),
        lights: ctx.lights.iter().map(|_| blank(sizes)).collect::<Vec<Pages>>(),
        covered: vec_pages(sizes, false),
        bounce_source: blank(sizes),
    };
    for (job, (b, m)) in jobs.iter().zip(&direct) {
        let i = ctx.texel_index(job.page, job.x, job.y);
        lighting.baked[job.page][i] = *b * inv_pi;
        let mut all = *b;
        for (li, e) in m.iter().enumerate() {
            lighting.lights[li][job.page][i] = *e * inv_pi;
            all += *e;
        }
        lighting.bounce_source[job.page][i] = all * inv_pi;
        lighting.covered[job.page][i] = true;
    }
    Ok(lighting)
}

/// Irradiance at one texel (job `ji`): from fully baked lights and emitters, and per light
/// from each mixed one.
fn direct_texel(ctx: &BakeCtx, emitters: &Emitters, ji: usize, job: &TexelJob) -> (Vec3, Vec<Vec3>) {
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
            if !ctx.rs.occluded(origin, dir, t_max) {
                match light.mode {
                    LightMode::Mixed => mixed[li] += e * w,
                    _ => baked += e * w,
                }
            }
        }
        if !emitters.area.is_empty() {
            let per_point = ctx.o.area_samples.div_ceil(job.points.len() as u32).max(1);
            baked += emitters.irradiance(ctx, origin, n, per_point, &mut rng, &mut count) * w;
        }
    }
    ctx.count_rays(count);
    (baked, mixed)
}

/// The emissive triangles of the static scene, as area lights.
struct Emitters {
    area: AreaLights,
    /// For each ray-scene triangle, its index in `area` if it emits (triangles are numbered
    /// in the same order as [`kiln_rays::RayScene::new`] numbers them).
    emitter_of: Vec<Option<u32>>,
}

impl Emitters {
    fn new(ray_scene: &Scene) -> Self {
        let mut tris = Vec::new();
        let mut of_triangle = Vec::new();
        for inst in ray_scene.mesh_instances() {
            for p in &ray_scene.meshes[inst.mesh].primitives {
                let m = ray_scene.material_of(p);
                let emits = m.emissive.max_element() > 0.0 && m.alpha_mode != AlphaMode::Blend;
                let flip = inst.world.determinant() < 0.0;
                for t in p.indices.chunks_exact(3) {
                    let v = [0, 1, 2].map(|k| inst.world.transform_point3(p.positions[t[k] as usize]));
                    let c = (v[1] - v[0]).cross(v[2] - v[0]);
                    let area = 0.5 * c.length();
                    if !emits || area <= 0.0 {
                        of_triangle.push(None);
                        continue;
                    }
                    of_triangle.push(Some(tris.len() as u32));
                    let normal = c.normalize() * if flip { -1.0 } else { 1.0 };
                    tris.push(AreaTriangle { v, normal, double_sided: m.double_sided, area, radiance: m.emissive });
                }
            }
        }
        Self { area: AreaLights::new(tris), emitter_of: of_triangle }
    }

    /// Irradiance from emitters at `origin` (already offset) with normal `n`. Each sample
    /// draws one point on an emitter and one cosine-weighted direction and weights both with
    /// the power heuristic: light sampling is sharp for small emitters (the CornellBox
    /// ceiling), direction sampling for large or near ones, where a light sample's 1/r^2
    /// would make the estimate heavy-tailed.
    fn irradiance(&self, ctx: &BakeCtx, origin: Vec3, n: Vec3, samples: u32, rng: &mut Rng, rays: &mut u64) -> Vec3 {
        let mut e = Vec3::ZERO;
        for _ in 0..samples {
            e += self.light_sample(ctx, origin, n, rng, rays);
            e += self.direction_sample(ctx, origin, n, rng, rays);
        }
        e / samples as f32
    }

    /// One light sample's share of the estimate (comparisons written so that NaN gives 0).
    fn light_sample(&self, ctx: &BakeCtx, origin: Vec3, n: Vec3, rng: &mut Rng, rays: &mut u64) -> Vec3 {
        let eps = ctx.eps;
        let (ti, q, pdf_a) = self.area.sample(rng.next_f32(), rng.next_f32(), rng.next_f32());
        let t = &self.area.triangles[ti];
        let w = q - origin;
        let d2 = w.length_squared();
        if d2 > eps * eps {
            let d = d2.sqrt();
            let dir = w / d;
            let cos_p = n.dot(dir);
            let mut cos_q = -t.normal.dot(dir);
            if t.double_sided {
                cos_q = cos_q.abs();
            }
            if cos_p > 0.0 && cos_q > 0.0 {
                *rays += 1;
                if !ctx.rs.occluded(origin, dir, d - 2.0 * eps) {
                    let pdf_light = pdf_a * d2 / cos_q;
                    let pdf_cos = cos_p * (1.0 / PI);
                    let mis = pdf_light * pdf_light / (pdf_light * pdf_light + pdf_cos * pdf_cos);
                    return t.radiance * (cos_p / pdf_light * mis);
                }
            }
        }
        Vec3::ZERO
    }

    /// One cosine-weighted direction sample's share of the estimate.
    fn direction_sample(&self, ctx: &BakeCtx, origin: Vec3, n: Vec3, rng: &mut Rng, rays: &mut u64) -> Vec3 {
        let dir = cosine_direction(n, rng.next_f32(), rng.next_f32());
        *rays += 1;
        let Some(hit) = ctx.rs.intersect(origin, dir, 0.0, f32::MAX) else { return Vec3::ZERO };
        let Some(ei) = self.emitter_of[hit.triangle as usize] else { return Vec3::ZERO };
        let t = &self.area.triangles[ei as usize];
        let mut cos_q = -t.normal.dot(dir);
        if t.double_sided {
            cos_q = cos_q.abs();
        }
        if cos_q > 0.0 {
            let cos_p = n.dot(dir);
            let pdf_light = self.area.pdf_area(ei as usize) * hit.t * hit.t / cos_q;
            let pdf_cos = cos_p * (1.0 / PI);
            let mis = pdf_cos * pdf_cos / (pdf_light * pdf_light + pdf_cos * pdf_cos);
            // E += L cos / pdf_cos = L * pi for cosine sampling.
            return t.radiance * (PI * mis);
        }
        Vec3::ZERO
    }
}
