//! Stage 6, bounces: diffuse bounces. Each gathers the previous bounce's light off the
//! surfaces its texels see (adaptively: [`super::helpers::sampling`]), denoises it
//! ([`super::helpers::denoise`]), and adds it to the baked layer. The bounces not gathered
//! follow in [`super::tail`].

use super::ctx::{BakeCtx, Lighting, Pages, Placed, TexelJob};
use super::helpers::denoise::Guides;
use super::helpers::pages::{bilinear, blank, dilate};
use super::helpers::sampling::{filtered, sample_hemispheres, Budget};
use super::helpers::surface::{at_barycentric, corner_uvs, sample, srgb_texel, srgb_to_linear};
use crate::error::BakeError;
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
        let (gathered, samples) = filtered(&estimates, guides, o.indirect_filter);
        per_texel.push(samples);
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

/// Every layer's light summed, spread past chart edges as the bounces read it: what the
/// finished bake's surfaces reflect, which the final gathers (the soft light's direction, the
/// probes) read through a [`Lookup`].
pub(super) fn finished_light(ctx: &BakeCtx, lighting: &Lighting) -> Pages {
    let mut source: Pages = lighting.baked.clone();
    for layer in &lighting.lights {
        for (page, texels) in layer.iter().enumerate() {
            for (t, v) in texels.iter().enumerate() {
                source[page][t] += *v;
            }
        }
    }
    dilate(&mut source, &lighting.covered, &ctx.page_sizes, ctx.o.padding + 1);
    source
}

/// Looks up the previous bounce's light where a ray hit, times the surface's albedo (the
/// final gathers read the finished layers through it: [`finished_light`]).
pub(super) struct Lookup<'a> {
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
    pub(super) fn new(ctx: &'a BakeCtx<'a>) -> Self {
        let placement_of: BTreeMap<usize, Placed> = ctx.placed.iter().map(|p| (p.node, *p)).collect();
        let albedo: Vec<Vec3> = ctx.scene.materials.iter().map(|m| material_albedo(ctx.scene, m)).collect();
        let mut lookup = Self { ctx, placement_of, albedo, landing: Vec::new() };
        lookup.landing = ctx.rs.triangles().par_iter().map(|tri| lookup.landing_of(tri, false).0).collect();
        lookup
    }

    /// Where a ray landing on `tri` reads: on its front, or (`behind`) on its back, where a
    /// double-sided surface's back twin has texels of its own; and whether those are the
    /// twin's (whose corners are the original's in reversed order: 0, 2, 1).
    fn landing_of(&self, tri: &kiln_rays::TriangleInfo, behind: bool) -> (Landing, bool) {
        let nowhere = Landing { page: Landing::NOWHERE, corners: [Vec2::ZERO; 3], origin: Vec2::ZERO, size: Vec2::ZERO, albedo: None };
        let Some(place) = self.placement_of.get(&tri.node) else { return (nowhere, false) };
        let layout = &self.ctx.layouts[&place.mesh];
        let prim = &layout.primitives[tri.primitive];
        let Some(uv1) = &prim.uv1 else { return (nowhere, false) };
        let index = if behind { layout.sides.back_twin(tri.primitive, tri.index).unwrap_or(tri.index) } else { tri.index };
        let corners = [0, 1, 2].map(|k| uv1[prim.indices[index * 3 + k] as usize]);
        let (origin, size) = (Vec2::new(place.x as f32, place.y as f32), Vec2::new(layout.width as f32, layout.height as f32));
        let albedo = match tri.material {
            None => Some(Vec3::ONE),
            Some(m) if self.ctx.scene.materials[m].base_color_texture.is_none() && prim.colors.is_none() => Some(self.albedo[m]),
            Some(_) => None,
        };
        (Landing { page: place.page as u32, corners, origin, size, albedo }, index != tri.index)
    }

    pub(super) fn reflected(&self, hit: &kiln_rays::NearHit, source: &Pages) -> Vec3 {
        if !hit.back_face {
            return self.read(&self.landing[hit.triangle as usize], hit.barycentric, hit, source);
        }
        // The back of a surface is not what its lightmap describes, unless it is double-sided.
        let tri = self.ctx.rs.triangle(hit.triangle);
        if !tri.double_sided {
            return Vec3::ZERO;
        }
        let (land, twin) = self.landing_of(tri, true);
        let b = hit.barycentric;
        self.read(&land, if twin { Vec3::new(b.x, b.z, b.y) } else { b }, hit, source)
    }

    /// The previous bounce's light at weights `b` of `land`, times the albedo where `hit` landed.
    fn read(&self, land: &Landing, b: Vec3, hit: &kiln_rays::NearHit, source: &Pages) -> Vec3 {
        if land.page == Landing::NOWHERE {
            return Vec3::ZERO;
        }
        // Layout texels to page texels (continuous coordinates, texel centres at +0.5).
        let at = land.origin + (land.corners[0] * b.x + land.corners[1] * b.y + land.corners[2] * b.z) * land.size;
        let (pw, ph) = self.ctx.page_sizes[land.page as usize];
        let value = bilinear(&source[land.page as usize], pw, ph, at.x, at.y);
        value * land.albedo.unwrap_or_else(|| self.albedo_of(hit))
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

/// Albedo for bounces: base colour times the base texture's average (decoded from sRGB).
fn material_albedo(scene: &Scene, m: &kiln_scene::Material) -> Vec3 {
    let base = m.base_color.truncate();
    let Some(t) = m.base_color_texture else { return base };
    let img = &scene.images[scene.textures[t.texture].image];
    let n = (img.width * img.height) as usize;
    if n == 0 {
        return base;
    }
    let decode = |c: u8| srgb_to_linear(c as f32 / 255.0);
    let mut sum = Vec3::ZERO;
    for px in img.rgba8.chunks_exact(4) {
        sum += Vec3::new(decode(px[0]), decode(px[1]), decode(px[2]));
    }
    base * sum / n as f32
}
