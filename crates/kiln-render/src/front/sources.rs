//! Where one draw's light comes from in one surface step: a lightmap page, a world-space
//! map, the OpenGL light model, or nothing (its light is in another layer already).
//!
//! The choice is made without GL ([`source_spec`], from [`BakedFacts`] of the file), so that
//! other renderers of kiln's frame (`kiln web`'s page) take the very same decisions; the
//! surface pass then resolves the named textures to its own.

use super::shading::{BakedSource, Prebaked, Shading, SurfaceView};
use crate::settings::DynamicLighting;
use glam::{Mat4, Vec4};
use kiln_scene::{BakedLighting, LayerKind};
use std::collections::HashMap;

/// What the choice of a draw's light needs to know of a baked file: which nodes are
/// lightmapped where, which lights have layers and world maps of their own, and the combined
/// world map's projection.
#[derive(Clone, Debug, Default)]
pub struct BakedFacts {
    /// Lightmapped nodes: (page, scale-offset).
    pub instances: HashMap<usize, (usize, Vec4)>,
    /// The combined world-space map's projection, when the file has that map.
    pub world_map: Option<Mat4>,
    /// Lights (numbered as `--light N`) with a lightmap layer of their own.
    pub layered: Vec<usize>,
    /// Lights with a world-space map of their own.
    pub light_world_maps: Vec<usize>,
    /// The baked layer has direction pages (normal maps show under baked light).
    pub directional: bool,
    /// The direction pages have soft direction pages beside them (the soft light turned by
    /// where it comes from, not as even).
    pub soft_directional: bool,
    /// The file's reflection probes (`kiln_scene::reflection`): where each is and which
    /// region reads it ([`super::reflection_probe`]); their faces stay in the scene's images.
    pub reflection_probes: Vec<kiln_scene::reflection::ReflectionProbe>,
    /// The file's light probes, if it has them.
    pub probes: Option<std::sync::Arc<kiln_probes::ProbeField>>,
    /// Where each dynamic node's probe lookup ended last frame (`FrameCtx::probe_light`
    /// starts its walk there): the facts live as long as the uploaded scene.
    pub probe_cursors: std::sync::Arc<std::sync::Mutex<HashMap<usize, kiln_probes::Cursor>>>,
}

impl BakedFacts {
    /// The facts of a file's baked lighting.
    pub fn of(b: &BakedLighting) -> Self {
        Self {
            instances: b.instances.iter().map(|i| (i.node, (i.page, i.scale_offset))).collect(),
            world_map: b.world_maps.iter().find(|m| m.light.is_none()).map(|m| m.projection),
            layered: b
                .layers
                .iter()
                .filter_map(|l| match l.kind {
                    LayerKind::Light { light } => Some(light),
                    LayerKind::Baked => None,
                })
                .collect(),
            light_world_maps: b.world_maps.iter().filter_map(|m| m.light).collect(),
            directional: !b.directional.is_empty(),
            soft_directional: !b.directional.is_empty() && !b.soft_directional.is_empty(),
            reflection_probes: b.reflection_probes.clone(),
            probes: b.probes.clone(),
            probe_cursors: Default::default(),
        }
    }
}

/// A prebaked texture, named without GL.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PrebakedTexture {
    /// Page `p` with every layer summed (the lightmap view, and the base pass when every
    /// layer is wanted; RGBM at the total range).
    Total(usize),
    /// Page `p` of the baked layer.
    Baked(usize),
    /// Page `page` of light `light`'s layer.
    Layer {
        /// The light.
        light: usize,
        /// The page.
        page: usize,
    },
    /// The combined world-space map.
    WorldMap,
    /// Light `l`'s world-space map.
    LightWorldMap(usize),
    /// Page `p`'s direction page (of the baked layer; RGBA8 data, not RGBM).
    Direction(usize),
    /// Page `p`'s soft direction page (RGBA8 data).
    SoftDirection(usize),
}

/// Where a prebaked texture is looked up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Placement {
    /// TEXCOORD_1 times this scale-offset.
    Lightmap(Vec4),
    /// The world-space map's projection of the world position.
    World(Mat4),
    /// The object's light probe SH (no texture).
    Probes,
}

/// How one draw takes its light in one step, with textures named by [`PrebakedTexture`].
#[derive(Clone, Debug, PartialEq)]
pub struct SourceSpec {
    /// The prebaked light the program reads.
    pub prebaked: Prebaked,
    /// The RGBM texture (its range: the total range for [`PrebakedTexture::Total`], else the
    /// layers' common range).
    pub texture: Option<PrebakedTexture>,
    /// Further layers with the same placement and range, summed with it.
    pub extra: Vec<PrebakedTexture>,
    /// The direction page of `texture` (a baked layer's page), which a program showing a
    /// normal map reads to evaluate the baked light at the tilted normal.
    pub direction_map: Option<PrebakedTexture>,
    /// The soft direction page beside `direction_map`, where the file has them.
    pub soft_map: Option<PrebakedTexture>,
    /// The file has direction pages: a normal-mapped surface turns this lightmap light to its
    /// tilted normal (the baked layer by its direction page, a light's layer by that light's
    /// own direction).
    pub directional: bool,
    /// The layers summed with the main texture in the pass that decides whether this
    /// lightmap turns to a normal map: the texture units' fit (`units::directional_fits`) is
    /// judged on them. A pass's own `extra`, but a take-out's base pass's, so that both turn
    /// (or stay flat) together.
    pub fit_layers: u8,
    /// Where the textures are looked up.
    pub placement: Placement,
    /// The light (by frame light number) whose direction factor multiplies the prebaked light.
    pub direction: Option<usize>,
    /// Evaluate the step's lights with the OpenGL light model.
    pub light_model: bool,
    /// The light model may run per pixel (else per vertex).
    pub per_pixel: bool,
}

const PLAIN: SourceSpec = SourceSpec {
    prebaked: Prebaked::None,
    texture: None,
    extra: Vec::new(),
    direction_map: None,
    soft_map: None,
    directional: false,
    fit_layers: 0,
    placement: Placement::Lightmap(Vec4::ZERO),
    direction: None,
    light_model: true,
    per_pixel: true,
};

/// `spec` with page `page`'s direction page and soft direction page, where `f` has them.
fn with_direction(f: &BakedFacts, page: usize, spec: SourceSpec) -> SourceSpec {
    SourceSpec {
        direction_map: f.directional.then_some(PrebakedTexture::Direction(page)),
        soft_map: (f.directional && f.soft_directional).then_some(PrebakedTexture::SoftDirection(page)),
        ..spec
    }
}

/// A lightmap page lookup with no light model, turned to normal maps where `f` has direction
/// pages.
fn lightmap(f: &BakedFacts, texture: PrebakedTexture, scale_offset: Vec4) -> SourceSpec {
    SourceSpec {
        prebaked: Prebaked::Lightmap,
        directional: f.directional,
        texture: Some(texture),
        placement: Placement::Lightmap(scale_offset),
        light_model: false,
        ..PLAIN
    }
}

/// A world-space map lookup, if the file has a world map.
fn world_map(f: &BakedFacts, texture: Option<PrebakedTexture>) -> Option<SourceSpec> {
    let projection = f.world_map?;
    Some(SourceSpec {
        prebaked: Prebaked::WorldMap,
        texture: Some(texture?),
        placement: Placement::World(projection),
        light_model: false,
        ..PLAIN
    })
}

/// The probes' light, when the mode asks for it and the file has probes.
fn probes(f: &BakedFacts, dynamic_lighting: DynamicLighting) -> Option<SourceSpec> {
    (dynamic_lighting == DynamicLighting::Probes && f.probes.is_some()).then_some(SourceSpec {
        prebaked: Prebaked::Probes,
        placement: Placement::Probes,
        light_model: false,
        ..PLAIN
    })
}

/// A draw's light source in a step, or `None` to skip the draw. `baked` is the file's baked
/// lighting (none: unbaked), `node` the draw's instance and `skinned` whether it is skinned
/// (skinned instances never have lightmap UVs of their own).
pub fn source_spec(
    baked: Option<&BakedFacts>,
    dynamic_lighting: DynamicLighting,
    shading: &Shading,
    node: usize,
    skinned: bool,
) -> Option<SourceSpec> {
    let lightmapped = baked.and_then(|f| if skinned { None } else { f.instances.get(&node).copied() });
    let layer = |f: &BakedFacts, light: usize, page: usize| f.layered.contains(&light).then_some(PrebakedTexture::Layer { light, page });
    if shading.view == SurfaceView::Lightmap {
        let f = baked?;
        return Some(match lightmapped {
            Some((page, so)) => SourceSpec { light_model: true, directional: false, ..lightmap(f, PrebakedTexture::Total(page), so) },
            None => probes(f, dynamic_lighting)
                .or_else(|| world_map(f, Some(PrebakedTexture::WorldMap)))
                .unwrap_or(SourceSpec { light_model: false, ..PLAIN }),
        });
    }
    let Some(source) = &shading.baked else { return Some(PLAIN) };
    let f = baked?;
    match source {
        BakedSource::Subtract { light, base_mixed } => {
            let (page, so) = lightmapped?;
            let fit_layers = base_mixed.iter().filter_map(|&n| layer(f, n, page)).count() as u8;
            Some(SourceSpec { fit_layers, ..lightmap(f, layer(f, *light, page)?, so) })
        }
        BakedSource::Base { mixed } => match lightmapped {
            // Every layer of the page is wanted: the summed page is one fetch where the
            // layers would be one each (a pass over every static pixel of the frame). With
            // direction pages the baked layer stays apart (its direction is its own) unless
            // it is the page's only layer.
            Some((page, so)) if f.layered.iter().all(|l| mixed.contains(l)) && (!f.directional || f.layered.is_empty()) => {
                Some(with_direction(f, page, lightmap(f, PrebakedTexture::Total(page), so)))
            }
            Some((page, so)) => {
                let extra: Vec<_> = mixed.iter().filter_map(|&n| layer(f, n, page)).collect();
                let fit_layers = extra.len() as u8;
                Some(SourceSpec { extra, fit_layers, ..with_direction(f, page, lightmap(f, PrebakedTexture::Baked(page), so)) })
            }
            None if dynamic_lighting == DynamicLighting::World => world_map(f, Some(PrebakedTexture::WorldMap)),
            None if dynamic_lighting == DynamicLighting::Probes && f.probes.is_some() => probes(f, dynamic_lighting),
            // The other modes light dynamic surfaces light by light.
            None => Some(SourceSpec { light_model: false, ..PLAIN }),
        },
        BakedSource::Light { light, statics } => match lightmapped {
            Some((page, so)) if *statics => Some(lightmap(f, layer(f, *light, page)?, so)),
            Some(_) => None,
            None => match dynamic_lighting {
                // The single map already holds every baked light.
                DynamicLighting::World => None,
                DynamicLighting::WorldDirectional => {
                    let own = f.light_world_maps.contains(light).then_some(PrebakedTexture::LightWorldMap(*light));
                    Some(SourceSpec { direction: Some(*light), ..world_map(f, own)? })
                }
                DynamicLighting::Vertex => Some(SourceSpec { per_pixel: false, ..PLAIN }),
                DynamicLighting::Pixel => Some(PLAIN),
                // Fully baked lights are in the probes; mixed ones light dynamic surfaces
                // with the light model (their shadows from the stencil), as in the talk.
                DynamicLighting::Probes => f.layered.contains(light).then_some(PLAIN),
            },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base(mixed: Vec<usize>) -> Shading {
        Shading { baked: Some(BakedSource::Base { mixed }), ..Shading::linear() }
    }

    #[test]
    fn the_base_pass_reads_the_summed_page_when_it_wants_every_layer() {
        let facts = BakedFacts { instances: HashMap::from([(3, (1, Vec4::ONE))]), layered: vec![0, 2], ..Default::default() };
        let spec = |mixed| source_spec(Some(&facts), DynamicLighting::default(), &base(mixed), 3, false).unwrap();
        let all = spec(vec![0, 2]);
        assert_eq!((all.texture, all.extra), (Some(PrebakedTexture::Total(1)), vec![]), "one fetch for every layer");
        let some = spec(vec![2]);
        assert_eq!((some.texture, some.extra), (Some(PrebakedTexture::Baked(1)), vec![PrebakedTexture::Layer { light: 2, page: 1 }]));
        assert_eq!(all.direction_map, None, "no direction pages, none read");
    }

    #[test]
    fn direction_pages_keep_the_baked_layer_apart_from_the_mixed_lights() {
        let facts =
            BakedFacts { instances: HashMap::from([(3, (1, Vec4::ONE))]), layered: vec![0], directional: true, ..Default::default() };
        let spec = |mixed| source_spec(Some(&facts), DynamicLighting::default(), &base(mixed), 3, false).unwrap();
        let all = spec(vec![0]);
        assert_eq!((all.texture, all.extra.len()), (Some(PrebakedTexture::Baked(1)), 1), "the direction is the baked layer's");
        assert_eq!(all.direction_map, Some(PrebakedTexture::Direction(1)));
        // A file of baked lights alone reads its one layer as the summed page, with direction.
        let alone = BakedFacts { layered: vec![], ..facts.clone() };
        let spec = source_spec(Some(&alone), DynamicLighting::default(), &base(vec![]), 3, false).unwrap();
        assert_eq!((spec.texture, spec.direction_map), (Some(PrebakedTexture::Total(1)), Some(PrebakedTexture::Direction(1))));
    }

    #[test]
    fn a_take_out_judges_the_units_on_its_base_pass_s_layers() {
        let facts = BakedFacts {
            instances: HashMap::from([(3, (0, Vec4::ONE))]),
            layered: vec![0, 1, 2, 3],
            directional: true,
            ..Default::default()
        };
        let spec = |shading: &Shading| source_spec(Some(&facts), DynamicLighting::default(), shading, 3, false).unwrap();
        let mixed = vec![0, 1, 2, 3];
        let base_pass = spec(&base(mixed.clone()));
        assert_eq!(base_pass.fit_layers, 4, "the base pass sums four layers");
        let take_out = spec(&Shading { baked: Some(BakedSource::Subtract { light: 2, base_mixed: mixed }), ..Shading::linear() });
        assert_eq!((take_out.texture, take_out.extra.len()), (Some(PrebakedTexture::Layer { light: 2, page: 0 }), 0));
        assert_eq!(take_out.fit_layers, base_pass.fit_layers, "it turns (or not) as its base pass did");
        let own = spec(&Shading { baked: Some(BakedSource::Light { light: 2, statics: true }), ..Shading::linear() });
        assert_eq!(own.fit_layers, 0, "a light's own pass judges its one layer");
    }

    #[test]
    fn probes_light_dynamic_surfaces_and_leave_mixed_lights_to_the_light_model() {
        let field = kiln_probes::ProbeField::new(vec![glam::Vec3::ZERO], vec![Default::default()], vec![], vec![], vec![]).unwrap();
        let facts = BakedFacts { layered: vec![1], probes: Some(std::sync::Arc::new(field)), ..Default::default() };
        let dl = DynamicLighting::Probes;
        let dynamic = |shading: &Shading| source_spec(Some(&facts), dl, shading, 5, true);
        assert_eq!(dynamic(&base(vec![1])).map(|s| s.prebaked), Some(Prebaked::Probes), "the base pass reads the probes");
        let light = |light| Shading { baked: Some(BakedSource::Light { light, statics: false }), ..Shading::linear() };
        assert_eq!(dynamic(&light(0)), None, "a fully baked light is in the probes already");
        let mixed = dynamic(&light(1)).expect("a mixed light's pass draws dynamic surfaces");
        assert!(mixed.light_model && mixed.prebaked == Prebaked::None);
        // A file without probes falls back to nothing in the base pass, as the other modes.
        let none = BakedFacts { probes: None, ..facts.clone() };
        assert_eq!(source_spec(Some(&none), dl, &base(vec![]), 5, true).map(|s| s.prebaked), Some(Prebaked::None));
    }
}
