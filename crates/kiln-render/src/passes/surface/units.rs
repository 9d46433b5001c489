//! Which texture unit each sampler of a surface program reads: one assignment, used by the
//! pass that binds them and by the WebGL page (through its data), and checked for every
//! variant against the eight fragment units GLES2 guarantees.
//!
//! | unit | sampler | read by |
//! |---|---|---|
//! | 0 | base colour | every program |
//! | 1 | emission | lit programs of materials with an emissive map |
//! | 2 | prebaked light (lightmap or world map) | baked frames |
//! | 3..=6 | the base pass's extra lightmap layers | baked frames' base pass |
//! | 7 | normal map | programs that show it |
//! | 3 + layers | direction page | baked frames' base pass of normal-mapped statics |
//! | 4 + layers | soft direction page | the same, where the file has them and the unit fits ([`soft_direction_fits`]) |
//! | 2, 7 or 4 + layers | metallicRoughnessTexture | lit programs: on 2 without prebaked light, on 7 with it and no normal map, after the direction pages with both |
//! | 3 | occlusionTexture | unbaked frames' base pass (no layers there) |
//! | first free | occlusionTexture | baked frames' base pass with environment specular |
//! | first free after it | reflection probe's cube map | baked frames' base pass with a probe |
//!
//! The normal map meets prebaked light only with a direction page. Without one, the metal
//! texture takes whichever of their units is free, and the worst case (base colour, emission,
//! a lightmap, four layers and the metal texture) is exactly eight; with one, the direction
//! page and the metal texture follow the layers, so a draw shows its normal map under baked
//! light only where they fit below unit 7 ([`directional_fits`]: at most three layers, two
//! with a metal texture), and is drawn with flat baked light otherwise.
//!
//! A reflection probe's cube (and, in a baked frame, the occlusion texture that darkens it)
//! come last: each takes the lowest unit the variant leaves free, below the context's
//! `GL_MAX_TEXTURE_IMAGE_UNITS` ([`environment_unit`]). At GLES2's eight that leaves the
//! cube out of the worst cases above (they use all eight), and those draws are drawn without
//! environment specular (the even-surround term stands in; the surface pass warns once); a
//! context with more units (llvmpipe has 32, most GPUs 16) gives them a ninth.

use super::variant::{OcclusionMap, SurfaceVariant};
use crate::front::Prebaked;
use crate::limits::MAX_EXTRA_LAYERS;

/// The texture units GLES2 guarantees a fragment shader.
pub const GLES2_FRAGMENT_UNITS: u32 = 8;

/// The normal map's texture unit: the last of the eight GLES2 guarantees.
pub const NORMAL_TEXTURE_UNIT: u32 = 3 + MAX_EXTRA_LAYERS as u32;

/// A texture a surface program samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceTexture {
    /// The base colour texture (white where the material has none).
    BaseColor,
    /// The emissive texture.
    Emissive,
    /// The prebaked light: a lightmap page or a world-space map.
    Prebaked,
    /// Extra lightmap layer `k` (0-based) summed on the first.
    Layer(u8),
    /// The lightmap's direction page.
    Direction,
    /// The direction page's soft direction page.
    SoftDirection,
    /// The tangent-space normal map.
    Normal,
    /// glTF's metallicRoughnessTexture.
    MetalRoughness,
    /// glTF's occlusionTexture.
    Occlusion,
    /// A reflection probe's cube map (`samplerCube`).
    Environment,
}

/// The sampler uniforms of the extra lightmap layers.
const LAYER_SAMPLERS: [&str; MAX_EXTRA_LAYERS] = ["u_layers[0]", "u_layers[1]", "u_layers[2]", "u_layers[3]"];

impl SurfaceTexture {
    /// The sampler uniform it is read through.
    pub fn sampler(self) -> &'static str {
        match self {
            SurfaceTexture::BaseColor => "u_baseColorTexture",
            SurfaceTexture::Emissive => "u_emissiveTexture",
            SurfaceTexture::Prebaked => "u_lightmap",
            SurfaceTexture::Layer(k) => LAYER_SAMPLERS[k as usize],
            SurfaceTexture::Direction => "u_lightDirection",
            SurfaceTexture::SoftDirection => "u_softDirection",
            SurfaceTexture::Normal => "u_normalTexture",
            SurfaceTexture::MetalRoughness => "u_metallicRoughnessTexture",
            SurfaceTexture::Occlusion => "u_occlusionTexture",
            SurfaceTexture::Environment => "u_environment",
        }
    }
}

/// Every texture `v` samples, with its unit (see the module's table).
pub fn texture_units(v: &SurfaceVariant) -> Vec<(SurfaceTexture, u32)> {
    let prebaked = v.prebaked != Prebaked::None;
    let mut units = vec![(SurfaceTexture::BaseColor, 0)];
    if v.emissive_texture {
        units.push((SurfaceTexture::Emissive, 1));
    }
    if prebaked {
        units.push((SurfaceTexture::Prebaked, 2));
    }
    units.extend((0..v.extra_layers).map(|k| (SurfaceTexture::Layer(k), 3 + u32::from(k))));
    let after_layers = 3 + u32::from(v.extra_layers);
    if v.direction_page {
        units.push((SurfaceTexture::Direction, after_layers));
    }
    if v.soft_page {
        units.push((SurfaceTexture::SoftDirection, after_layers + 1));
    }
    if v.normal_map {
        units.push((SurfaceTexture::Normal, NORMAL_TEXTURE_UNIT));
    }
    if v.metal_roughness_texture {
        let unit = match (prebaked, v.normal_map) {
            (false, _) => 2,
            (true, false) => NORMAL_TEXTURE_UNIT,
            (true, true) => after_layers + u32::from(v.direction_page) + u32::from(v.soft_page),
        };
        units.push((SurfaceTexture::MetalRoughness, unit));
    }
    if v.occlusion == OcclusionMap::Texture && !(v.environment && prebaked) {
        units.push((SurfaceTexture::Occlusion, 3));
    }
    if v.environment {
        let free = |units: &[(SurfaceTexture, u32)]| (0..).find(|u| units.iter().all(|&(_, used)| used != *u)).expect("a free unit");
        if v.occlusion == OcclusionMap::Texture && prebaked {
            let unit = free(&units);
            units.push((SurfaceTexture::Occlusion, unit));
        }
        let unit = free(&units);
        units.push((SurfaceTexture::Environment, unit));
    }
    units
}

/// The unit the environment cube of `v` (a variant with `environment` set) takes, if it is
/// below `max_units` (the context's `GL_MAX_TEXTURE_IMAGE_UNITS`) with everything else `v`
/// reads; `None`: the draw goes without environment specular.
pub fn environment_unit(v: &SurfaceVariant, max_units: u32) -> Option<u32> {
    let units = texture_units(v);
    units.iter().all(|&(_, u)| u < max_units).then(|| units.iter().find(|(t, _)| *t == SurfaceTexture::Environment).map(|&(_, u)| u))?
}

/// Whether a base pass with `extra_layers` layers (and a metal texture or not) has the units
/// for a direction page and a normal map beside its lightmap: they and the metal texture
/// must fall below the normal map's unit.
pub fn directional_fits(extra_layers: u8, metal_roughness_texture: bool) -> bool {
    3 + u32::from(extra_layers) + u32::from(metal_roughness_texture) < NORMAL_TEXTURE_UNIT
}

/// Whether such a base pass also has the unit for the soft direction page, after the
/// direction page (and before the metal texture): else its soft light turns as if even.
pub fn soft_direction_fits(extra_layers: u8, metal_roughness_texture: bool) -> bool {
    directional_fits(extra_layers + 1, metal_roughness_texture)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// No variant reads more than GLES2's eight fragment units or two samplers from one unit,
    /// and the worst case is there to be checked.
    #[test]
    fn every_variant_fits_the_gles2_texture_units() {
        let mut most = 0;
        for v in SurfaceVariant::all() {
            let units = texture_units(&v);
            let mut seen: Vec<u32> = units.iter().map(|&(_, u)| u).collect();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), units.len(), "{}: two samplers on one unit: {units:?}", v.name());
            assert!(seen.iter().all(|&u| u < GLES2_FRAGMENT_UNITS), "{}: {units:?}", v.name());
            // The occlusion texture only where nothing else uses unit 3, or on a free unit
            // beside an environment cube.
            if v.occlusion != OcclusionMap::Off {
                assert!((v.prebaked == Prebaked::None || v.environment) && !v.light_pass, "{}", v.name());
            }
            most = most.max(units.len());
        }
        assert_eq!(most, GLES2_FRAGMENT_UNITS as usize, "the eight-unit case is not among the variants");
    }

    /// The soft direction page takes the unit after the direction page where that is below
    /// the normal map's (with the metal texture after it); where it is not, the draw keeps its
    /// direction page and turns the soft light as if even.
    #[test]
    fn the_soft_direction_page_follows_the_direction_page_or_is_left_out() {
        assert!(soft_direction_fits(0, false) && soft_direction_fits(2, false) && soft_direction_fits(1, true));
        assert!(!soft_direction_fits(3, false) && !soft_direction_fits(2, true));
        assert!(directional_fits(3, false) && directional_fits(2, true), "the direction page itself still fits there");
        let all = SurfaceVariant::all();
        let soft: Vec<&SurfaceVariant> = all.iter().filter(|v| v.soft_page).collect();
        for layers in 0..=2u8 {
            assert!(soft.iter().any(|v| v.extra_layers == layers), "no soft variant with {layers} layers");
        }
        for v in soft {
            assert!(v.direction_page && soft_direction_fits(v.extra_layers, v.metal_roughness_texture), "{}", v.name());
            let units = texture_units(v);
            let unit_of = |t| units.iter().find(|(s, _)| *s == t).map(|&(_, u)| u);
            assert_eq!(unit_of(SurfaceTexture::SoftDirection), unit_of(SurfaceTexture::Direction).map(|u| u + 1), "{}", v.name());
            assert!(unit_of(SurfaceTexture::SoftDirection).unwrap() < NORMAL_TEXTURE_UNIT, "{}", v.name());
        }
    }

    /// A normal-mapped static's base pass in a file with soft direction pages reads them
    /// while the unit fits, and with three mixed layers (no unit left) keeps its direction
    /// page alone (the soft light turned as if even).
    #[test]
    fn a_base_pass_short_of_units_reads_the_direction_page_alone() {
        use super::super::{DrawTraits, SourceBits, VariantChoice};
        use crate::front::{AlphaKind, Shading, SurfaceView};
        let choice = VariantChoice {
            fog: crate::front::FogMode::Off,
            base_lights_per_pixel: true,
            skinning_textbook: false,
            palette_joints: 0,
            texture_units: GLES2_FRAGMENT_UNITS,
            environment_lod: Default::default(),
        };
        let shading = Shading { output_linear: true, ..Shading::new(SurfaceView::Final) };
        let material = kiln_scene::Material {
            normal_texture: Some(kiln_scene::TextureRef { texture: 0, tex_coord: 0, transform: None }),
            ..Default::default()
        };
        let draw = DrawTraits { alpha: AlphaKind::Opaque, skin_influences: 0, tangents: true, morph: Default::default() };
        let pick = |extra_layers: u8| {
            let bits = SourceBits {
                prebaked: Prebaked::Lightmap,
                direction: false,
                extra_layers,
                fit_layers: extra_layers,
                direction_map: true,
                soft_map: true,
                directional: true,
                main_layer: false,
                light_model: false,
                per_pixel: false,
                environment: false,
            };
            choice.variant(&shading, &bits, draw, &material, &mut Vec::new())
        };
        for layers in 0..=3u8 {
            let v = pick(layers);
            assert!(v.direction_page && v.normal_map, "{layers} layers: {}", v.name());
            assert_eq!(v.soft_page, layers < 3, "{layers} layers: {}", v.name());
            assert!(SurfaceVariant::all().contains(&v), "{} is not among the variants", v.name());
        }
    }

    /// The cube takes a free unit where one is left below the context's limit, and none in
    /// the eight-unit worst cases at GLES2's minimum, which a context with more units serves.
    #[test]
    fn the_environment_cube_takes_a_free_unit_or_none() {
        let all = SurfaceVariant::all();
        let plain =
            all.iter().find(|v| v.environment && v.prebaked == Prebaked::Lightmap && v.extra_layers == 0 && !v.emissive_texture).unwrap();
        let units = texture_units(plain);
        let cube = environment_unit(plain, GLES2_FRAGMENT_UNITS).expect("a lightmapped base pass has room for the cube");
        assert!(units.iter().filter(|(t, _)| *t != SurfaceTexture::Environment).all(|&(_, u)| u != cube), "{units:?}");
        // The worst case without a cube (eight units) has none at the minimum, a ninth beyond.
        let full = all
            .iter()
            .find(|v| !v.environment && v.view == crate::front::SurfaceView::Final && texture_units(v).len() == 8)
            .expect("an eight-unit variant");
        let with_cube = SurfaceVariant { environment: true, ..*full };
        assert_eq!(environment_unit(&with_cube, GLES2_FRAGMENT_UNITS), None, "{}", full.name());
        assert_eq!(environment_unit(&with_cube, 16), Some(8), "{}", full.name());
        // A baked draw's own occlusion texture takes the first free unit, the cube the next.
        let occluded = SurfaceVariant { occlusion: OcclusionMap::Texture, metal_roughness_texture: false, ..*plain };
        let units = texture_units(&occluded);
        let unit_of = |t| units.iter().find(|(s, _)| *s == t).map(|&(_, u)| u).unwrap();
        assert!(unit_of(SurfaceTexture::Occlusion) < unit_of(SurfaceTexture::Environment), "{units:?}");
    }
}
