//! Where one draw's light comes from in one surface step: a lightmap page, a world-space
//! map, the OpenGL light model, or nothing (its light is in another layer already).

use super::{BakedSource, Prebaked, Shading, SurfaceView};
use crate::context::FrameCtx;
use crate::draws::Draw;
use crate::gpu_scene::GpuLightmaps;
use crate::settings::DynamicLighting;
use glam::{Mat4, Vec4};
use kiln_gl::Texture2D;

/// How one draw takes its light in one step.
pub(super) struct SurfaceSource<'g> {
    pub prebaked: Prebaked,
    /// The RGBM texture and its range.
    pub texture: Option<(&'g Texture2D, f32)>,
    /// Further layers with the same placement and range, summed with it.
    pub extra: Vec<&'g Texture2D>,
    pub placement: Placement,
    /// The light whose direction factor multiplies the prebaked light.
    pub direction: Option<Vec4>,
    /// Evaluate the step's lights with the OpenGL light model.
    pub light_model: bool,
    pub per_pixel: bool,
}

/// Where a prebaked texture is looked up.
#[derive(Clone, Copy)]
pub(super) enum Placement {
    /// TEXCOORD_1 times this scale-offset.
    Lightmap(Vec4),
    /// The world-space map's projection of the world position.
    World(Mat4),
}

const PLAIN: SurfaceSource<'static> = SurfaceSource {
    prebaked: Prebaked::None,
    texture: None,
    extra: Vec::new(),
    placement: Placement::Lightmap(Vec4::ZERO),
    direction: None,
    light_model: true,
    per_pixel: true,
};

/// A lightmap page lookup with no light model.
fn lightmap<'g>(texture: &'g Texture2D, range: f32, scale_offset: Vec4) -> SurfaceSource<'g> {
    SurfaceSource {
        prebaked: Prebaked::Lightmap,
        texture: Some((texture, range)),
        placement: Placement::Lightmap(scale_offset),
        light_model: false,
        ..PLAIN
    }
}

/// A world-space map lookup, if the file has a world map.
fn world_map<'g>(l: &'g GpuLightmaps, texture: Option<&'g Texture2D>) -> Option<SurfaceSource<'g>> {
    let (_, projection) = l.world_map.as_ref()?;
    Some(SurfaceSource {
        prebaked: Prebaked::WorldMap,
        texture: Some((texture?, l.range)),
        placement: Placement::World(*projection),
        light_model: false,
        ..PLAIN
    })
}

/// The draw's light source in this step, or `None` to skip the draw.
pub(super) fn surface_source<'g>(ctx: &FrameCtx<'g>, shading: &Shading, d: &Draw) -> Option<SurfaceSource<'g>> {
    let lm = ctx.gpu.lightmaps.as_ref();
    // Skinned instances never have lightmap UVs of their own.
    let lightmapped = lm.and_then(|l| if d.joints.is_empty() { l.instances.get(&d.node).copied() } else { None });
    if shading.view == SurfaceView::Lightmap {
        let l = lm?;
        return Some(match lightmapped {
            Some((page, so)) => SurfaceSource { light_model: true, ..lightmap(&l.total[page], l.total_range, so) },
            None => world_map(l, l.world_map.as_ref().map(|w| &w.0)).unwrap_or(SurfaceSource { light_model: false, ..PLAIN }),
        });
    }
    let Some(baked) = &shading.baked else { return Some(PLAIN) };
    let l = lm?;
    match baked {
        BakedSource::Subtract { light } => {
            let (page, so) = lightmapped?;
            Some(lightmap(&l.light_pages.get(light)?[page], l.range, so))
        }
        BakedSource::Base { mixed } => match lightmapped {
            Some((page, so)) => {
                let extra = mixed.iter().filter_map(|n| l.light_pages.get(n).map(|p| &p[page])).collect();
                Some(SurfaceSource { extra, ..lightmap(&l.baked_pages[page], l.range, so) })
            }
            None if ctx.constants.dynamic_lighting == DynamicLighting::World => world_map(l, l.world_map.as_ref().map(|w| &w.0)),
            // The other modes light dynamic surfaces light by light.
            None => Some(SurfaceSource { light_model: false, ..PLAIN }),
        },
        BakedSource::Light { light, statics } => match lightmapped {
            Some((page, so)) if *statics => Some(lightmap(&l.light_pages.get(light)?[page], l.range, so)),
            Some(_) => None,
            None => match ctx.constants.dynamic_lighting {
                // The single map already holds every baked light.
                DynamicLighting::World => None,
                DynamicLighting::WorldDirectional => {
                    let s = world_map(l, l.light_world_maps.get(light))?;
                    Some(SurfaceSource { direction: Some(ctx.lights[*light].world), ..s })
                }
                DynamicLighting::Vertex => Some(SurfaceSource { per_pixel: false, ..PLAIN }),
                DynamicLighting::Pixel => Some(PLAIN),
            },
        },
    }
}
