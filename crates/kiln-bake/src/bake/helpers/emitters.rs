//! Emissive triangles as area lights: picked by power (area x luminance of the emissive
//! factor x the mean luminance of the emissive texture over the triangle), and shining, at
//! each point, the factor times the emissive texture there (bilinear, the sampler's wrap,
//! decoded from sRGB). The factor already holds `KHR_materials_emissive_strength`.

use super::surface::{at_barycentric, corner_uvs, sample, srgb_texel};
use crate::bake::ctx::BakeCtx;
use crate::light::{cosine_direction, luminance, AreaLights, AreaTriangle};
use crate::rng::Rng;
use glam::{Vec2, Vec3};
use kiln_scene::{AlphaMode, Scene};
use std::f32::consts::PI;

/// The emissive triangles of the static scene, as area lights.
pub(crate) struct Emitters<'a> {
    pub area: AreaLights,
    /// For each ray-scene triangle, its index in `area` if it emits (triangles are numbered
    /// in the same order as [`kiln_rays::RayScene::new`] numbers them).
    emitter_of: Vec<Option<u32>>,
    /// The scene whose textures the emitters read.
    scene: &'a Scene,
}

impl<'a> Emitters<'a> {
    pub fn new(ray_scene: &'a Scene) -> Self {
        let mut tris = Vec::new();
        let mut of_triangle = Vec::new();
        for inst in ray_scene.mesh_instances() {
            for p in &ray_scene.meshes[inst.mesh].primitives {
                let m = ray_scene.material_of(p);
                let emits = m.emissive.max_element() > 0.0 && m.alpha_mode != AlphaMode::Blend;
                let flip = inst.world.determinant() < 0.0;
                for t in p.indices.chunks_exact(3) {
                    let id = of_triangle.len() as u32;
                    let v = [0, 1, 2].map(|k| inst.world.transform_point3(p.positions[t[k] as usize]));
                    let c = (v[1] - v[0]).cross(v[2] - v[0]);
                    let area = 0.5 * c.length();
                    if !emits || area <= 0.0 {
                        of_triangle.push(None);
                        continue;
                    }
                    of_triangle.push(Some(tris.len() as u32));
                    let normal = c.normalize() * if flip { -1.0 } else { 1.0 };
                    let texture = m.emissive_texture.and_then(|tex| Some((tex.texture, corner_uvs(p, [t[0], t[1], t[2]], &tex)?)));
                    let texture_luminance = texture.map_or(1.0, |(tex, uvs)| mean_luminance(ray_scene, tex, uvs));
                    let (double_sided, radiance) = (m.double_sided, m.emissive);
                    tris.push(AreaTriangle { v, normal, double_sided, area, radiance, texture_luminance, texture, id });
                }
            }
        }
        Self { area: AreaLights::new(tris), emitter_of: of_triangle, scene: ray_scene }
    }

    /// The radiance emitter `i` sheds at barycentric weights `w`.
    fn radiance(&self, i: usize, w: Vec3) -> Vec3 {
        let t = &self.area.triangles[i];
        match t.texture {
            None => t.radiance,
            Some((tex, uvs)) => {
                let c = sample(self.scene, tex, at_barycentric(uvs, w), srgb_texel);
                t.radiance * Vec3::new(c[0], c[1], c[2])
            }
        }
    }

    /// The radiance a ray along `dir` sees where it hit triangle `triangle` at weights `w`:
    /// the emitter's, when that triangle emits towards the ray (probes gather it so).
    pub fn seen(&self, triangle: u32, w: Vec3, dir: Vec3) -> Vec3 {
        let Some(ei) = self.emitter_of.get(triangle as usize).copied().flatten() else { return Vec3::ZERO };
        let t = &self.area.triangles[ei as usize];
        if t.double_sided || t.normal.dot(dir) < 0.0 {
            self.radiance(ei as usize, w)
        } else {
            Vec3::ZERO
        }
    }

    /// `samples` estimates of the irradiance from emitters at `origin` (already offset) with
    /// normal `n`, each handed to `each`. Each draws one point on an emitter and one
    /// cosine-weighted direction and weights both with the power heuristic: light sampling is
    /// sharp for small emitters (the CornellBox ceiling), direction sampling for large or near
    /// ones, where a light sample's 1/r^2 would make the estimate heavy-tailed.
    pub fn irradiance_samples(
        &self,
        ctx: &BakeCtx,
        (origin, n): (Vec3, Vec3),
        samples: u32,
        rng: &mut Rng,
        rays: &mut u64,
        mut each: impl FnMut(Vec3),
    ) {
        for _ in 0..samples {
            each(self.light_sample(ctx, origin, n, rng, rays) + self.direction_sample(ctx, origin, n, rng, rays));
        }
    }

    /// One light sample's share of the estimate (comparisons written so that NaN gives 0).
    fn light_sample(&self, ctx: &BakeCtx, origin: Vec3, n: Vec3, rng: &mut Rng, rays: &mut u64) -> Vec3 {
        let eps = ctx.eps;
        let (ti, q, bary, pdf_a) = self.area.sample(rng.next_f32(), rng.next_f32(), rng.next_f32());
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
            // A point where the emitter itself is cut out sheds nothing.
            if cos_p > 0.0 && cos_q > 0.0 && !ctx.see_through.passes(&ctx.ray_scene, t.id, bary) {
                *rays += 1;
                let through = ctx.transmittance(origin, dir, d - 2.0 * eps);
                if through > 0.0 {
                    let pdf_light = pdf_a * d2 / cos_q;
                    let pdf_cos = cos_p * (1.0 / PI);
                    let mis = pdf_light * pdf_light / (pdf_light * pdf_light + pdf_cos * pdf_cos);
                    return self.radiance(ti, bary) * (cos_p / pdf_light * mis * through);
                }
            }
        }
        Vec3::ZERO
    }

    /// One cosine-weighted direction sample's share of the estimate.
    fn direction_sample(&self, ctx: &BakeCtx, origin: Vec3, n: Vec3, rng: &mut Rng, rays: &mut u64) -> Vec3 {
        let dir = cosine_direction(n, rng.next_f32(), rng.next_f32());
        *rays += 1;
        let Some(hit) = ctx.intersect(origin, dir, 0.0, f32::MAX) else { return Vec3::ZERO };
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
            return self.radiance(ei as usize, hit.barycentric) * (PI * mis);
        }
        Vec3::ZERO
    }
}

/// The mean luminance of texture `tex` (sRGB decoded) over the triangle whose corners read
/// `uvs`: at n x n evenly spread points, n from the triangle's size in texels (4 to 32).
fn mean_luminance(scene: &Scene, tex: usize, uvs: [Vec2; 3]) -> f32 {
    let img = &scene.images[scene.textures[tex].image];
    let texel_area = 0.5 * (uvs[1] - uvs[0]).perp_dot(uvs[2] - uvs[0]).abs() * img.width as f32 * img.height as f32;
    let n = (texel_area.sqrt().ceil() as u32).clamp(4, 32);
    let (mut sum, mut count) = (0.0f32, 0u32);
    // The n^2 cells of the triangle's regular subdivision, each at its centroid.
    for i in 0..n {
        for j in 0..n - i {
            for (di, dj, up) in [(1.0 / 3.0, 1.0 / 3.0, true), (2.0 / 3.0, 2.0 / 3.0, false)] {
                if !up && i + j + 1 >= n {
                    continue;
                }
                let (a, b) = ((i as f32 + di) / n as f32, (j as f32 + dj) / n as f32);
                let c = sample(scene, tex, at_barycentric(uvs, Vec3::new(1.0 - a - b, a, b)), srgb_texel);
                sum += luminance(Vec3::new(c[0], c[1], c[2]));
                count += 1;
            }
        }
    }
    sum / count.max(1) as f32
}
