//! Stage 4: diffuse bounces. Each gathers the previous bounce's light off the surfaces its
//! texels see, filters it along each surface, and adds it to the baked layer.

use super::jobs::TexelJob;
use super::layout::Placed;
use super::pages::{bilinear, blank, dilate};
use super::{BakeCtx, BakeError, Lighting, Pages};
use crate::light::cosine_direction;
use crate::rng::Rng;
use glam::Vec3;
use kiln_scene::Scene;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Runs every bounce the options ask for, adding each to `lighting.baked`.
pub(super) fn bounces(ctx: &BakeCtx, jobs: &[TexelJob], lighting: &mut Lighting) -> Result<(), BakeError> {
    let o = ctx.o;
    let lookup = Lookup::new(ctx);
    let texel_size = 1.0 / ctx.texels_per_unit;
    for bounce in 1..=o.bounces {
        dilate(&mut lighting.bounce_source, &lighting.covered, &ctx.page_sizes, o.padding + 1);
        ctx.progress.stage(&format!("bounce {bounce}"), jobs.len() as u64);
        let gathered: Vec<Vec3> = jobs
            .par_iter()
            .enumerate()
            .map(|(ji, job)| {
                if ctx.stopping() {
                    return Vec3::ZERO;
                }
                let g = gather(&lookup, bounce, ji, job, &lighting.bounce_source);
                ctx.progress.advance(1);
                g
            })
            .collect();
        ctx.check_cancelled()?;
        let gathered = filter_indirect(jobs, &gathered, &ctx.page_sizes, o.indirect_filter, texel_size);
        let mut next = blank(&ctx.page_sizes);
        for (job, g) in jobs.iter().zip(&gathered) {
            let i = ctx.texel_index(job.page, job.x, job.y);
            next[job.page][i] = *g;
            lighting.baked[job.page][i] += *g;
        }
        lighting.bounce_source = next;
    }
    Ok(())
}

/// The light one texel (job `ji`) gathers in bounce `bounce` off `source`.
fn gather(lookup: &Lookup, bounce: u32, ji: usize, job: &TexelJob, source: &Pages) -> Vec3 {
    let ctx = lookup.ctx;
    let mut rng = Rng::new(ctx.o.seed, 100 + bounce as u64, ji as u64);
    let m = ctx.o.indirect_samples.div_ceil(job.points.len() as u32).max(1);
    let mut sum = Vec3::ZERO;
    for &(p, n, w) in &job.points {
        let origin = p + n * ctx.eps;
        let mut acc = Vec3::ZERO;
        ctx.count_rays(m as u64);
        // A (0,2)-sequence, randomly shifted per point: stratified for any count (a square
        // grid would leave cells out and bias the estimate).
        let shift = rng.next_f32();
        for s in 0..m {
            let u1 = (s as f32 + rng.next_f32()) / m as f32;
            let u2 = (radical_inverse(s) + shift).fract();
            let dir = cosine_direction(n, u1, u2);
            if let Some(hit) = ctx.intersect(origin, dir, 0.0, f32::MAX) {
                acc += lookup.reflected(&hit, dir, source);
            }
        }
        sum += acc / m as f32 * w;
    }
    sum
}

/// Van der Corput: the bits of `i` mirrored about the binary point.
pub(super) fn radical_inverse(i: u32) -> f32 {
    i.reverse_bits() as f32 * (1.0 / 4_294_967_296.0)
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
        // The back of a surface is not what its lightmap describes.
        if tri.front_normal.dot(dir) > 0.0 && !tri.double_sided {
            return Vec3::ZERO;
        }
        let Some(place) = self.placement_of.get(&tri.node) else { return Vec3::ZERO };
        let layout = &self.ctx.layouts[&place.mesh];
        let prim = &layout.primitives[tri.primitive];
        let Some(uv1) = &prim.uv1 else { return Vec3::ZERO };
        let idx = &prim.indices[tri.index * 3..tri.index * 3 + 3];
        let b = hit.barycentric;
        let uv = uv1[idx[0] as usize] * b.x + uv1[idx[1] as usize] * b.y + uv1[idx[2] as usize] * b.z;
        let (pw, ph) = self.ctx.page_sizes[place.page];
        // Layout texels to page texels (continuous coordinates, texel centres at +0.5).
        let x = place.x as f32 + uv.x * layout.width as f32;
        let y = place.y as f32 + uv.y * layout.height as f32;
        let value = bilinear(&source[place.page], pw, ph, x, y);
        let albedo = tri.material.map_or(Vec3::ONE, |m| self.albedo[m]);
        albedo * value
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

/// Averages each texel's gathered light with its neighbours within `radius` texels that lie
/// on the same surface: close in space (two texel sizes per texel of offset) and facing the
/// same way. Chart borders, creases and other objects stay out of the average.
pub(super) fn filter_indirect(jobs: &[TexelJob], values: &[Vec3], sizes: &[(u32, u32)], radius: u32, texel: f32) -> Vec<Vec3> {
    if radius == 0 {
        return values.to_vec();
    }
    let mut at: Vec<Vec<u32>> = sizes.iter().map(|&(w, h)| vec![u32::MAX; (w * h) as usize]).collect();
    for (i, j) in jobs.iter().enumerate() {
        at[j.page][(j.y * sizes[j.page].0 + j.x) as usize] = i as u32;
    }
    let centres: Vec<(Vec3, Vec3)> = jobs.par_iter().map(centre).collect();
    let r = radius as i32;
    jobs.par_iter()
        .enumerate()
        .map(|(i, j)| {
            let (w, h) = sizes[j.page];
            let (p, n) = centres[i];
            let (mut sum, mut count) = (Vec3::ZERO, 0.0f32);
            for dy in -r..=r {
                for dx in -r..=r {
                    let (x, y) = (j.x as i32 + dx, j.y as i32 + dy);
                    if x < 0 || y < 0 || x >= w as i32 || y >= h as i32 {
                        continue;
                    }
                    let k = at[j.page][(y as u32 * w + x as u32) as usize];
                    if k == u32::MAX {
                        continue;
                    }
                    let (q, m) = centres[k as usize];
                    let reach = texel * 2.0 * (dx.abs().max(dy.abs()) as f32 + 0.5);
                    let d = (q - p).length();
                    // Within both texels' clearance: nothing stands between them.
                    if m.dot(n) > 0.95 && d <= reach && d < j.clearance.min(jobs[k as usize].clearance) {
                        sum += values[k as usize];
                        count += 1.0;
                    }
                }
            }
            if count > 0.0 {
                sum / count
            } else {
                values[i]
            }
        })
        .collect()
}

/// A texel's weighted mean position and its mean normal.
fn centre(j: &TexelJob) -> (Vec3, Vec3) {
    let (mut p, mut n) = (Vec3::ZERO, Vec3::ZERO);
    for &(q, m, w) in &j.points {
        p += q * w;
        n += m * w;
    }
    (p, n.normalize_or_zero())
}
