//! Stage 4: diffuse bounces. Each gathers the previous bounce's light off the surfaces its
//! texels see (adaptively: [`super::sampling`]), denoises it ([`super::denoise`]), and adds it
//! to the baked layer.

use super::denoise::Guides;
use super::jobs::TexelJob;
use super::layout::{MeshLayout, Placed};
use super::pages::{bilinear, blank, dilate};
use super::sampling::{sample_hemispheres, Budget};
use super::surface::{at_barycentric, corner_uvs, sample, srgb_texel};
use super::{BakeCtx, BakeError, Lighting, Pages};
use glam::{Vec2, Vec3};
use kiln_scene::Scene;
use rayon::prelude::*;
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
            ctx.nearest(origin, dir, 0.0, f32::MAX).map_or(Vec3::ZERO, |hit| lookup.reflected(&hit, source))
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
    /// Per triangle (global id), where a ray landing on its front reads: built once, so the
    /// bounces' hits read one small record instead of the scene's maps, indices and UVs.
    landing: Vec<Landing>,
}

/// Where a ray that lands on a triangle's front reads the previous bounce.
#[derive(Clone, Copy)]
struct Landing {
    /// The atlas page, or [`Landing::NOWHERE`] for a triangle with no lightmap texels.
    page: u32,
    /// Its corners' lightmap UVs in its layout.
    corners: [Vec2; 3],
    /// The layout's top-left texel on the page and its size in texels.
    origin: Vec2,
    size: Vec2,
    /// Its albedo, when one colour covers it (no texture, no vertex colours).
    albedo: Option<Vec3>,
}

impl Landing {
    const NOWHERE: u32 = u32::MAX;
}

impl<'a> Lookup<'a> {
    fn new(ctx: &'a BakeCtx<'a>) -> Self {
        let placement_of: BTreeMap<usize, Placed> = ctx.placed.iter().map(|p| (p.node, *p)).collect();
        let albedo: Vec<Vec3> = ctx.scene.materials.iter().map(|m| material_albedo(ctx.scene, m)).collect();
        let mut lookup = Self { ctx, placement_of, albedo, landing: Vec::new() };
        lookup.landing = ctx.rs.triangles().par_iter().map(|tri| lookup.landing_of(tri)).collect();
        lookup
    }

    fn landing_of(&self, tri: &kiln_rays::TriangleInfo) -> Landing {
        let nowhere = Landing { page: Landing::NOWHERE, corners: [Vec2::ZERO; 3], origin: Vec2::ZERO, size: Vec2::ZERO, albedo: None };
        let Some(place) = self.placement_of.get(&tri.node) else { return nowhere };
        let layout = &self.ctx.layouts[&place.mesh];
        let prim = &layout.primitives[tri.primitive];
        let Some(uv1) = &prim.uv1 else { return nowhere };
        let corners = [0, 1, 2].map(|k| uv1[prim.indices[tri.index * 3 + k] as usize]);
        let (origin, size) = (Vec2::new(place.x as f32, place.y as f32), Vec2::new(layout.width as f32, layout.height as f32));
        let albedo = match tri.material {
            None => Some(Vec3::ONE),
            Some(m) if self.ctx.scene.materials[m].base_color_texture.is_none() && prim.colors.is_none() => Some(self.albedo[m]),
            Some(_) => None,
        };
        Landing { page: place.page as u32, corners, origin, size, albedo }
    }

    fn reflected(&self, hit: &kiln_rays::NearHit, source: &Pages) -> Vec3 {
        let b = hit.barycentric;
        let land = &self.landing[hit.triangle as usize];
        if hit.back_face {
            return self.reflected_behind(hit, source);
        }
        if land.page == Landing::NOWHERE {
            return Vec3::ZERO;
        }
        let at = land.origin + (land.corners[0] * b.x + land.corners[1] * b.y + land.corners[2] * b.z) * land.size;
        let (pw, ph) = self.ctx.page_sizes[land.page as usize];
        let value = bilinear(&source[land.page as usize], pw, ph, at.x, at.y);
        value * land.albedo.unwrap_or_else(|| self.albedo_of(hit))
    }

    /// A hit on a triangle's back. That is not what its lightmap describes, unless it is
    /// double-sided: its back twin's texels where it has one, else its own.
    fn reflected_behind(&self, hit: &kiln_rays::NearHit, source: &Pages) -> Vec3 {
        let tri = self.ctx.rs.triangle(hit.triangle);
        if !tri.double_sided {
            return Vec3::ZERO;
        }
        let Some(place) = self.placement_of.get(&tri.node) else { return Vec3::ZERO };
        let layout = &self.ctx.layouts[&place.mesh];
        let prim = &layout.primitives[tri.primitive];
        let Some(uv1) = &prim.uv1 else { return Vec3::ZERO };
        let index = layout.sides.back_twin(tri.primitive, tri.index).unwrap_or(tri.index);
        let idx = &prim.indices[index * 3..index * 3 + 3];
        // The twin's corners are the original's in reversed order (0, 2, 1).
        let b = hit.barycentric;
        let b = if index != tri.index { Vec3::new(b.x, b.z, b.y) } else { b };
        let uv = uv1[idx[0] as usize] * b.x + uv1[idx[1] as usize] * b.y + uv1[idx[2] as usize] * b.z;
        let at = page_point(place, layout, uv);
        let (pw, ph) = self.ctx.page_sizes[place.page];
        bilinear(&source[place.page], pw, ph, at.x, at.y) * self.albedo_of(hit)
    }

    /// The albedo where `hit` landed on a lightmapped triangle, read from its layout.
    fn albedo_of(&self, hit: &kiln_rays::NearHit) -> Vec3 {
        let tri = self.ctx.rs.triangle(hit.triangle);
        let Some(place) = self.placement_of.get(&tri.node) else { return Vec3::ZERO };
        let prim = &self.ctx.layouts[&place.mesh].primitives[tri.primitive];
        self.albedo_at(tri.material, prim, tri.index, hit.barycentric)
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

/// A point of a layout's lightmap UVs in its page's texels (continuous coordinates, texel
/// centres at +0.5).
fn page_point(place: &Placed, layout: &MeshLayout, uv: Vec2) -> Vec2 {
    Vec2::new(place.x as f32, place.y as f32) + uv * Vec2::new(layout.width as f32, layout.height as f32)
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
