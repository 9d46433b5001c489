//! Stage 8, assemble: buried texels filled ([`super::buried`]), padding, and what the bake
//! hands back: the [`BakeOutput`] the writer takes, the [`BakeStats`] and the
//! [`PageReport`]s of `kiln bake --report`.

use super::buried;
use super::ctx::{BakeCtx, Lighting, TexelJob};
use super::helpers::denoise::Guides;
use super::helpers::pages::{dilate, to_arrays};
use crate::light::BakeLight;
use crate::output::{BakeOutput, WorldMapData};
use glam::Vec4;
use kiln_scene::{LayerKind, LightMode, LightmappedInstance};
use std::sync::atomic::Ordering;

/// What a bake did, for the summary line.
#[derive(Clone, Debug, Default)]
pub struct BakeStats {
    /// Lightmap texels lit (those some static surface covers).
    pub texels: u64,
    /// Surface points those texels were sampled at.
    pub surface_points: u64,
    /// Rays cast, all stages together.
    pub rays: u64,
    /// Lightmap pages.
    pub pages: usize,
    /// Wall-clock time of the bake.
    pub seconds: f64,
    /// Soft-light rays per texel, on average, of each pass that samples adaptively: the
    /// emitters' samples (when there are emitters; two rays each, a light sample and a
    /// direction), the sky's direct light (when there is a sky), then each bounce.
    pub soft_samples: Vec<(String, f64)>,
    /// Wall-clock seconds of each stage, in order.
    pub stage_seconds: Vec<(String, f64)>,
    /// With `--bounces auto`: the estimated tail of the bounces not gathered, as a share of
    /// the baked layer's light (all channels summed) after it was added; `None` when no tail
    /// was added (an explicit bounce count, fewer than two bounces, or no light to bounce).
    pub bounce_tail: Option<f64>,
    /// The ray caster that cast them: `"embree"` or `"kiln"` (see `kiln_rays::Caster`).
    pub caster: &'static str,
    /// The light probes, when the bake placed them.
    pub probes: Option<ProbeStats>,
    /// The reflection probes, when the bake captured them.
    pub reflections: Option<ReflectionStats>,
}

/// What the reflections stage made, for the report.
#[derive(Clone, Debug, Default)]
pub struct ReflectionStats {
    /// Probes captured.
    pub probes: usize,
    /// Texels on a side of level 0.
    pub size: u32,
    /// Bytes of their PNG faces in the file.
    pub bytes: usize,
    /// The stage's wall-clock seconds.
    pub seconds: f64,
}

/// What the probes stage made, for the report.
#[derive(Clone, Debug, Default)]
pub struct ProbeStats {
    /// Probes kept (after those inside solids were moved or dropped).
    pub probes: usize,
    /// Probes dropped inside solids.
    pub dropped: usize,
    /// Tetrahedra over them, and those cut by walls.
    pub tetrahedra: usize,
    pub cut: usize,
    /// The stage's wall-clock seconds.
    pub seconds: f64,
    /// Bytes of the `KILN_light_probes` extension in the file.
    pub bytes: usize,
}

/// A finished bake: what to write ([`crate::output::write_baked_glb`]) and how it went.
pub struct Baked {
    /// Layers, world maps, UVs and placements, ready for the writer.
    pub output: BakeOutput,
    /// Counts and time.
    pub stats: BakeStats,
    /// Per page, what `kiln bake --report` draws.
    pub pages: Vec<PageReport>,
}

/// One page as the bake saw it, for pictures of the bake.
#[derive(Clone, Debug, Default)]
pub struct PageReport {
    /// Texels across.
    pub width: u32,
    /// Texels down.
    pub height: u32,
    /// Texels some static surface covers (the rest is padding and free space).
    pub covered: Vec<bool>,
    /// Covered texels some of whose surface points lay inside geometry and were moved out,
    /// or whose surface lies inside a closed solid.
    pub inside: Vec<bool>,
    /// The world size of a covered texel's side (0 elsewhere), from its neighbours on the
    /// same surface.
    pub texel_size: Vec<f32>,
}

/// Finishes the layers and gathers them, the world maps and the page reports into [`Baked`].
pub(super) fn assemble(
    ctx: &BakeCtx,
    jobs: &[TexelJob],
    lighting: Lighting,
    world_maps: Vec<WorldMapData>,
    guides: Option<&Guides>,
    started: std::time::Instant,
) -> Baked {
    let (o, sizes) = (ctx.o, &ctx.page_sizes);
    let Lighting { mut baked, lights: mut light_layers, covered, direction, soft_direction, .. } = lighting;
    // The direction pages go where the layers go: buried texels and padding take their
    // sources' vectors as they take their light.
    let (directional, soft) = (direction.is_some(), soft_direction.is_some());
    light_layers.extend(direction);
    light_layers.extend(soft_direction);
    // Buried faces take the light of the surfaces they meet, before padding spreads it.
    buried::fill_layers(ctx, jobs, &mut baked, &mut light_layers);
    // Padding: every empty texel near a chart takes its neighbours' light.
    dilate(&mut baked, &covered, sizes, o.padding + 1);
    for layer in &mut light_layers {
        dilate(layer, &covered, sizes, o.padding + 1);
    }
    let soft_direction = if soft { light_layers.pop().map(to_arrays) } else { None };
    let direction = if directional { light_layers.pop().map(to_arrays) } else { None };
    let mut layers = vec![(LayerKind::Baked, to_arrays(baked))];
    for (light, layer) in ctx.lights.iter().zip(light_layers) {
        if light.mode == LightMode::Mixed {
            layers.push((LayerKind::Light { light: light.number }, to_arrays(layer)));
        }
    }
    let primitives =
        ctx.layouts.iter().flat_map(|(&mesh, l)| l.primitives.iter().enumerate().map(move |(pi, p)| ((mesh, pi), p.clone()))).collect();
    let stats = BakeStats {
        texels: jobs.len() as u64,
        surface_points: jobs.iter().map(|j| j.points.len() as u64).sum(),
        rays: ctx.rays.load(Ordering::Relaxed),
        pages: sizes.len(),
        seconds: started.elapsed().as_secs_f64(),
        caster: ctx.rs.caster_name(),
        ..Default::default()
    };
    // Every light, dynamic ones too: the renderer must know what the bake did with each.
    let light_modes = BakeLight::all(ctx.scene, o.light_mode).iter().map(|l| l.mode).collect();
    let sides_baked_apart = ctx
        .layouts
        .iter()
        .flat_map(|(&mesh, l)| (0..l.primitives.len()).filter(|&pi| l.sides.has_twins(pi)).map(move |pi| (mesh, pi)))
        .collect();
    let output = BakeOutput {
        page_sizes: sizes.clone(),
        layers,
        instances: instances(ctx),
        primitives,
        sides_baked_apart,
        world_maps,
        light_modes,
        sky: ctx.sky,
        probes: None,
        direction,
        soft_direction,
        reflections: Vec::new(),
    };
    Baked { output, stats, pages: page_reports(ctx, jobs, guides) }
}

/// Each placed instance's page and the scale-offset from its TEXCOORD_1 to page UVs.
fn instances(ctx: &BakeCtx) -> Vec<LightmappedInstance> {
    ctx.placed
        .iter()
        .map(|p| {
            let l = &ctx.layouts[&p.mesh];
            let (pw, ph) = ctx.page_sizes[p.page];
            LightmappedInstance {
                node: p.node,
                page: p.page,
                scale_offset: Vec4::new(
                    l.width as f32 / pw as f32,
                    l.height as f32 / ph as f32,
                    p.x as f32 / pw as f32,
                    p.y as f32 / ph as f32,
                ),
            }
        })
        .collect()
}

/// What `--report` draws of each page: coverage, texels found inside geometry, texel sizes.
fn page_reports(ctx: &BakeCtx, jobs: &[TexelJob], guides: Option<&Guides>) -> Vec<PageReport> {
    let mut pages: Vec<PageReport> = ctx
        .page_sizes
        .iter()
        .map(|&(w, h)| {
            let n = (w * h) as usize;
            PageReport { width: w, height: h, covered: vec![false; n], inside: vec![false; n], texel_size: vec![0.0; n] }
        })
        .collect();
    let sizes = match guides {
        Some(g) => g.texel_sizes().to_vec(),
        None => vec![1.0 / ctx.texels_per_unit; jobs.len()],
    };
    for (j, size) in jobs.iter().zip(sizes) {
        let page = &mut pages[j.page];
        let i = (j.y * page.width + j.x) as usize;
        page.covered[i] = true;
        page.inside[i] = j.pushed || j.buried;
        page.texel_size[i] = size;
    }
    pages
}
