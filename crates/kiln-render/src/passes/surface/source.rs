//! A draw's light source with its textures on this GPU: the GL-free choice
//! ([`crate::front::source_spec`]) resolved to the GPU scene's lightmap textures.

use crate::front::{reflection_probe, source_spec, Draw, FrameCtx, Placement, Prebaked, PrebakedTexture, Shading};
use crate::gpu_scene::{GpuLightmaps, GpuReflectionProbe, GpuScene};
use glam::Vec4;
use kiln_gl::Texture2D;
use kiln_scene::reflection::ReflectionProbe;

/// How one draw takes its light in one step, with its textures on this GPU.
pub(super) struct SurfaceSource<'g> {
    pub prebaked: Prebaked,
    /// The RGBM texture and its range.
    pub texture: Option<(&'g Texture2D, f32)>,
    /// Further layers with the same placement and range, summed with it.
    pub extra: Vec<&'g Texture2D>,
    pub placement: Placement,
    /// The light whose direction factor multiplies the prebaked light.
    pub direction: Option<Vec4>,
    /// The direction page of `texture` (RGBA8 data), where the file has one.
    pub direction_map: Option<&'g Texture2D>,
    /// Its soft direction page, where the file has them.
    pub soft_map: Option<&'g Texture2D>,
    /// The file has direction pages: the lightmap light may turn to a normal map.
    pub directional: bool,
    /// The layers the units' fit for a normal map is judged on (`SourceSpec::fit_layers`).
    pub fit_layers: u8,
    /// The main texture is one light's layer (turned by that light's direction).
    pub main_layer: bool,
    /// The light of the main texture (when it is a light's layer, else zero) and of each extra
    /// layer, as the light model's positions (w = 1) or directions towards it (w = 0).
    pub layer_lights: Vec<Vec4>,
    /// Evaluate the step's lights with the OpenGL light model.
    pub light_model: bool,
    pub per_pixel: bool,
    /// The reflection probe its specular reads, if any.
    pub reflection: Option<SurfaceReflection<'g>>,
}

/// A reflection probe as the file describes it, with its cube on this GPU.
pub(super) struct SurfaceReflection<'g> {
    pub probe: &'g ReflectionProbe,
    pub gpu: &'g GpuReflectionProbe,
}

/// A named texture of the GPU scene's lightmaps, with its RGBM range.
fn resolve(l: &GpuLightmaps, t: PrebakedTexture) -> Option<(&Texture2D, f32)> {
    Some(match t {
        PrebakedTexture::Total(p) => (l.total.get(p)?, l.total_range),
        PrebakedTexture::Baked(p) => (l.baked_pages.get(p)?, l.range),
        PrebakedTexture::Layer { light, page } => (l.light_pages.get(&light)?.get(page)?, l.range),
        PrebakedTexture::WorldMap => (&l.world_map.as_ref()?.0, l.range),
        PrebakedTexture::LightWorldMap(light) => (l.light_world_maps.get(&light)?, l.range),
        // Data, not RGBM: the range is not read.
        PrebakedTexture::Direction(p) => (l.directions.get(p)?, 1.0),
        PrebakedTexture::SoftDirection(p) => (l.soft_directions.get(p)?, 1.0),
    })
}

/// The light of a light's layer, as the light model places it; zero for other textures.
fn layer_light(ctx: &FrameCtx, t: PrebakedTexture) -> Vec4 {
    match t {
        PrebakedTexture::Layer { light, .. } => ctx.lights.get(light).map_or(Vec4::ZERO, |l| l.world),
        _ => Vec4::ZERO,
    }
}

/// The draw's light source in this step, or `None` to skip the draw.
pub(super) fn surface_source<'g>(gpu: &'g GpuScene, ctx: &FrameCtx, shading: &Shading, d: &Draw) -> Option<SurfaceSource<'g>> {
    let lm = gpu.lightmaps.as_ref();
    let spec = source_spec(ctx.facts, ctx.constants.dynamic_lighting, shading, d.node, !d.joints.is_empty())?;
    let texture = match spec.texture {
        Some(t) => Some(resolve(lm?, t)?),
        None => None,
    };
    let extra = spec.extra.iter().map(|&t| resolve(lm?, t).map(|(t, _)| t)).collect::<Option<Vec<_>>>()?;
    Some(SurfaceSource {
        prebaked: spec.prebaked,
        texture,
        extra,
        placement: spec.placement,
        direction: spec.direction.map(|light| ctx.lights[light].world),
        direction_map: spec.direction_map.and_then(|t| Some(resolve(lm?, t)?.0)),
        soft_map: spec.soft_map.and_then(|t| Some(resolve(lm?, t)?.0)),
        directional: spec.directional,
        fit_layers: spec.fit_layers,
        main_layer: matches!(spec.texture, Some(PrebakedTexture::Layer { .. })),
        layer_lights: spec.texture.iter().chain(&spec.extra).map(|t| layer_light(ctx, *t)).collect(),
        light_model: spec.light_model,
        per_pixel: spec.per_pixel,
        reflection: reflection_probe(ctx.facts, shading, d).and_then(|i| {
            let l = lm?;
            Some(SurfaceReflection { probe: l.facts.reflection_probes.get(i)?, gpu: l.reflections.get(i)? })
        }),
    })
}
