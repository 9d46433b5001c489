//! Stage 5: padding, world maps and the [`BakeOutput`] the writer takes.

use super::buried;
use super::jobs::TexelJob;
use super::pages::{dilate, to_arrays};
use super::world_map::world_maps;
use super::{BakeCtx, BakeStats, Baked, Lighting};
use crate::light::BakeLight;
use crate::output::BakeOutput;
use glam::Vec4;
use kiln_scene::{LayerKind, LightMode, LightmappedInstance};
use std::sync::atomic::Ordering;

/// Finishes the layers and gathers everything into [`Baked`].
pub(super) fn assemble(ctx: &BakeCtx, jobs: &[TexelJob], lighting: Lighting, started: std::time::Instant) -> Baked {
    let (o, sizes) = (ctx.o, &ctx.page_sizes);
    let Lighting { mut baked, lights: mut light_layers, covered, .. } = lighting;
    // Buried faces take the light of the surfaces they meet, before padding spreads it.
    let sources = buried::light_sources(ctx, jobs);
    buried::fill(ctx, jobs, &sources, &mut baked);
    for layer in &mut light_layers {
        buried::fill(ctx, jobs, &sources, layer);
    }
    // Padding: every empty texel near a chart takes its neighbours' light.
    dilate(&mut baked, &covered, sizes, o.padding + 1);
    for layer in &mut light_layers {
        dilate(layer, &covered, sizes, o.padding + 1);
    }
    let world_maps = match o.world_map {
        Some((tpu, height)) => {
            ctx.progress.stage("world-space maps", 1);
            let maps = world_maps(ctx, tpu, height);
            ctx.progress.advance(1);
            maps
        }
        None => Vec::new(),
    };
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
    };
    Baked { output, stats, pages: Vec::new() }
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
