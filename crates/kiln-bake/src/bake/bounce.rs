//! Stage 4: diffuse bounces. Each gathers the previous bounce's light off the surfaces its
//! texels see (adaptively: [`super::sampling`]), denoises it ([`super::denoise`]), and adds it
//! to the baked layer.

use super::denoise::Guides;
use super::jobs::TexelJob;
use super::layout::Placed;
use super::pages::{bilinear, blank, dilate};
use super::sampling::{sample_hemispheres, Budget};
use super::surface::{at_barycentric, corner_uvs, sample, srgb_texel};
use super::{BakeCtx, BakeError, Lighting, Pages};
use glam::Vec3;
use kiln_scene::Scene;
use std::collections::BTreeMap;

/// Runs every bounce the options ask for, adding each to `lighting.baked`; returns the rays
/// per texel each bounce took on average.
pub(super) fn bounces(ctx: &BakeCtx, jobs: &[TexelJob], guides: Option<&Guides>, lighting: &mut Lighting) -> Result<Vec<f64>, BakeError> {
    let o = ctx.o;
    let lookup = Lookup::new(ctx);
    let budget = Budget::of(o);
    let mut per_texel = Vec::new();
    for bounce in 1..=o.bounces {
        dilate(&mut lighting.bounce_source, &lighting.covered, &ctx.page_sizes, o.padding + 1);
        ctx.progress.stage(&format!("bounce {bounce}"), jobs.len() as u64 * budget.passes());
        let source = &lighting.bounce_source;
        let estimates = sample_hemispheres(ctx, jobs, budget, 100 + bounce as u64, guides, |origin, _, dir| {
            ctx.intersect(origin, dir, 0.0, f32::MAX).map_or(Vec3::ZERO, |hit| lookup.reflected(&hit, dir, source))
        })?;
        per_texel.push(estimates.iter().map(|e| e.samples as f64).sum::<f64>() / jobs.len().max(1) as f64);
        let gathered: Vec<Vec3> = estimates.iter().map(|e| e.mean).collect();
        let gathered = match guides {
            Some(g) => g.denoise(&gathered, &estimates.iter().map(|e| e.var).collect::<Vec<_>>(), o.indirect_filter),
            None => gathered,
        };
        let mut next = blank(&ctx.page_sizes);
        for (job, g) in jobs.iter().zip(&gathered) {
            let i = ctx.texel_index(job.page, job.x, job.y);
            next[job.page][i] = *g;
            lighting.baked[job.page][i] += *g;
        }
        lighting.bounce_source = next;
    }
    Ok(per_texel)
}

/// Looks up the previous bounce's light where a ray hit, times the surface's albedo.
struct Lookup<'a> {
    ctx: &'a BakeCtx<'a>,
    /// Where each lightmapped node is in the atlas.
    placement_of: BTreeMap<usize, Placed>,
    /// Per material, its albedo for bounces.
    albedo: Vec<Vec3>,
}

impl<'a> Lookup<'a> {
    fn new(ctx: &'a BakeCtx<'a>) -> Self {
        let placement_of = ctx.placed.iter().map(|p| (p.node, *p)).collect();
        let albedo = ctx.scene.materials.iter().map(|m| material_albedo(ctx.scene, m)).collect();
        Self { ctx, placement_of, albedo }
    }

    fn reflected(&self, hit: &kiln_rays::Hit, dir: Vec3, source: &Pages) -> Vec3 {
        let tri = self.ctx.rs.triangle(hit.triangle);
        // The back of a surface is not what its lightmap describes...
        let behind = tri.front_normal.dot(dir) > 0.0;
        if behind && !tri.double_sided {
            return Vec3::ZERO;
        }
        let Some(place) = self.placement_of.get(&tri.node) else { return Vec3::ZERO };
        let layout = &self.ctx.layouts[&place.mesh];
        let prim = &layout.primitives[tri.primitive];
        let Some(uv1) = &prim.uv1 else { return Vec3::ZERO };
        // ... unless it is double-sided: its back twin's texels where it has one, else its own.
        let index = if behind { layout.sides.back_twin(tri.primitive, tri.index).unwrap_or(tri.index) } else { tri.index };
        let idx = &prim.indices[index * 3..index * 3 + 3];
        // The twin's corners are the original's in reversed order (0, 2, 1).
        let b = if index != tri.index { Vec3::new(hit.barycentric.x, hit.barycentric.z, hit.barycentric.y) } else { hit.barycentric };
        let uv = uv1[idx[0] as usize] * b.x + uv1[idx[1] as usize] * b.y + uv1[idx[2] as usize] * b.z;
        let (pw, ph) = self.ctx.page_sizes[place.page];
        // Layout texels to page texels (continuous coordinates, texel centres at +0.5).
        let x = place.x as f32 + uv.x * layout.width as f32;
        let y = place.y as f32 + uv.y * layout.height as f32;
        let value = bilinear(&source[place.page], pw, ph, x, y);
        value * self.albedo_at(tri.material, prim, tri.index, hit.barycentric)
    }

    /// The albedo where a ray hit triangle `index` of `prim` (barycentric `b`): the base
    /// colour factor times COLOR_0 times the base colour texture there (decoded from sRGB),
    /// as a path tracer reflects it; the texture's average where the primitive lacks its UVs.
    fn albedo_at(&self, material: Option<usize>, prim: &kiln_scene::Primitive, index: usize, b: Vec3) -> Vec3 {
        let Some(m) = material else { return Vec3::ONE };
        let mat = &self.ctx.scene.materials[m];
        let corners = [0, 1, 2].map(|k| prim.indices[index * 3 + k]);
        let vertex = prim.colors.as_ref().map_or(Vec3::ONE, |c| {
            let at = |i: u32| c.get(i as usize).map_or(Vec3::ONE, |v| v.truncate());
            at_barycentric(corners.map(at), b)
        });
        let Some(tex) = mat.base_color_texture else { return self.albedo[m] * vertex };
        match corner_uvs(prim, corners, &tex) {
            Some(uvs) => {
                let t = sample(self.ctx.scene, tex.texture, at_barycentric(uvs, b), srgb_texel);
                mat.base_color.truncate() * vertex * Vec3::new(t[0], t[1], t[2])
            }
            None => self.albedo[m] * vertex,
        }
    }
}

/// Albedo for bounces: base colour times the base texture's average (decoded from sRGB).
fn material_albedo(scene: &Scene, m: &kiln_scene::Material) -> Vec3 {
    let base = m.base_color.truncate();
    let Some(t) = m.base_color_texture else { return base };
    let img = &scene.images[scene.textures[t.texture].image];
    let n = (img.width * img.height) as usize;
    if n == 0 {
        return base;
    }
    let decode = |c: u8| super::surface::srgb_to_linear(c as f32 / 255.0);
    let mut sum = Vec3::ZERO;
    for px in img.rgba8.chunks_exact(4) {
        sum += Vec3::new(decode(px[0]), decode(px[1]), decode(px[2]));
    }
    base * sum / n as f32
}
