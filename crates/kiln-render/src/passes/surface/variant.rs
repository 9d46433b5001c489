//! Surface programs: what selects one ([`SurfaceVariant`]), its `#define`s and its composed
//! source, and the list of every variant the shader validation test compiles.

use crate::attributes::MorphLayout;
use crate::front::{AlphaKind, FogMode, Prebaked, SurfaceView};
use crate::limits::{palette_joints_for, MAX_BASE_LIGHTS, MAX_EXTRA_LAYERS};
use crate::passes::{ProgramRecipe, VariantSource};
use crate::shaders::{self, Chunk};

const VERTEX: Chunk = Chunk { name: "surface.vert", source: include_str!("surface.vert") };
const FRAGMENT: Chunk = Chunk { name: "surface.frag", source: include_str!("surface.frag") };

/// What selects a base-pass program.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SurfaceVariant {
    /// What it writes.
    pub view: SurfaceView,
    /// Alpha test or blend.
    pub alpha: AlphaKind,
    /// The fog it computes.
    pub fog: FogMode,
    /// Scene lights evaluated in this pass (else a headlight).
    pub lights: bool,
    /// One light's additive pass (the talk's light pass): its share only, no ambient.
    pub light_pass: bool,
    /// Write linear radiance for the accumulation target instead of exposed, encoded colour.
    pub output_linear: bool,
    /// Lights per pixel (needs the fragment uniform budget) rather than per vertex.
    pub lights_per_pixel: bool,
    /// The material has a base colour texture.
    pub base_texture: bool,
    /// The base colour texture reads TEXCOORD_1 instead of TEXCOORD_0.
    pub base_uv1: bool,
    /// The base colour texture has a KHR_texture_transform matrix.
    pub base_uv_transform: bool,
    /// The material has an emissive texture (read with the base colour's UVs when they share
    /// a TEXCOORD set and transform; otherwise kiln warns and uses the emissive factor alone).
    pub emissive_texture: bool,
    /// The material's tangent-space normal map tilts the shading normal per pixel (read with
    /// the base colour's UVs; needs TANGENT or MikkTSpace tangents).
    pub normal_map: bool,
    /// The material's metallicRoughnessTexture multiplies its factors (B metal, G roughness;
    /// read with the base colour's UVs).
    pub metal_roughness_texture: bool,
    /// Where the occlusion texture that darkens the ambient term is read from.
    pub occlusion: OcclusionMap,
    /// Skinning: 0 (none), 1, 2, 4 or 8 influences per vertex.
    pub skin_influences: u8,
    /// The talk's textbook loop instead of the unrolled blend.
    pub skin_textbook: bool,
    /// Joints in the uniform palette (from the queried vertex uniform budget).
    pub palette_joints: u16,
    /// Prebaked light: the lightmap view, and baked scenes' base and light passes.
    pub prebaked: Prebaked,
    /// Multiply the prebaked light by the per-vertex direction factor of one light.
    pub prebaked_direction: bool,
    /// Lightmap layers summed on top of the first (mixed lights in the base pass), 0..=4.
    pub extra_layers: u8,
    /// Lightmap light turned to the normal-mapped normal (only with `normal_map`;
    /// `shaders/prebaked.glsl`): the baked layer by its direction page, lights' layers by
    /// their lights' directions.
    pub directional: bool,
    /// The main lightmap texture is the baked layer, with its direction page (else, in a
    /// directional program, one light's layer).
    pub direction_page: bool,
    /// With the direction page, the soft direction page: the soft light turned by its L1
    /// gradient (`shaders/prebaked.glsl`), not as even over the hemisphere.
    pub soft_page: bool,
    /// Cycles' bump shadowing term on the normal-mapped diffuse light of the per-pixel light
    /// model and of directional lightmaps (`shaders/bump.glsl`; a material of a file that
    /// follows Blender's conventions).
    pub bump_shadowing: bool,
    /// KHR_materials_unlit in the lit view: the base colour is the radiance (no light, no
    /// prebaked light, no emission); fog still applies.
    pub unlit: bool,
    /// Morph targets applied on the GPU (none: the base streams, CPU-morphed where moved).
    pub morph: MorphLayout,
    /// The lit view's E/pi alone (`--view diffuse-light`): no albedo, emission or specular
    /// (and, in the frame, no fog); an unlit material reflects none.
    pub diffuse_light: bool,
    /// Specular from a reflection probe's cube map (`shaders/environment.glsl`), in place of
    /// baked light's even-surround term; on the unit `units::texture_units` gives it.
    pub environment: bool,
    /// How the cube's mip level is chosen (`shaders/environment.glsl`).
    pub environment_lod: EnvironmentLod,
    /// `--view reflections`: the environment specular alone (zero without a probe, and in
    /// light passes), linear, no fog.
    pub reflections_view: bool,
}

/// Where a program reads glTF's occlusion (R, with strength), which darkens the ambient term:
/// only unbaked frames' base pass has one (see `units`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OcclusionMap {
    /// No occlusion texture.
    Off,
    /// Its own texture.
    Texture,
    /// The metallicRoughnessTexture's R: the same texture and UVs (glTF's packed ORM).
    InMetalRoughness,
}

/// How a reflection probe's mip level follows roughness (`shaders/environment.glsl`): what the
/// context offers, best first.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EnvironmentLod {
    /// GLES2 core: the level as a bias on the one the GPU derives from the pixel's footprint
    /// (a mirror minified on screen reads a rougher level than it is).
    #[default]
    Bias,
    /// OES_standard_derivatives: the bias less an estimate of the derived level, from the
    /// screen derivatives of the direction's face coordinates, so the level read is roughness's.
    Derived,
    /// EXT_shader_texture_lod: `textureCubeLodEXT` at roughness's level.
    Exact,
}

impl EnvironmentLod {
    /// Every way, in the order the variants list them.
    pub const ALL: [EnvironmentLod; 3] = [EnvironmentLod::Bias, EnvironmentLod::Derived, EnvironmentLod::Exact];

    /// The best a context with these capabilities offers.
    pub fn of(caps: &kiln_gl::Capabilities) -> Self {
        if caps.shader_texture_lod() {
            EnvironmentLod::Exact
        } else if caps.standard_derivatives() {
            EnvironmentLod::Derived
        } else {
            EnvironmentLod::Bias
        }
    }
}

/// Skinning choices of a variant: (influences, textbook).
const SKIN_MODES: [(u8, bool); 7] = [(1, false), (2, false), (4, false), (8, false), (2, true), (4, true), (8, true)];

impl SurfaceVariant {
    /// Every combination, for the shader validation test.
    pub fn all() -> Vec<SurfaceVariant> {
        let mut out = Vec::new();
        // (lights, light pass, linear output, per pixel): the lighting set-ups the frame uses.
        let lighting = [
            (false, false, false, false),
            (true, false, false, false),
            (true, false, false, true),
            (false, false, true, false),
            (true, false, true, false),
            (true, false, true, true),
            (true, true, true, false),
            (true, true, true, true),
        ];
        for view in SurfaceView::ALL {
            for alpha in [AlphaKind::Opaque, AlphaKind::Mask, AlphaKind::Blend] {
                for fog in [FogMode::Off, FogMode::Linear, FogMode::Exponential] {
                    for (lights, light_pass, output_linear, lights_per_pixel) in lighting {
                        // Lighting only changes the lit view; the lightmap view also
                        // writes linear light (its float output and meter).
                        let linear_lightmap = view == SurfaceView::Lightmap && output_linear && !lights;
                        if view != SurfaceView::Final && (lights || output_linear) && !linear_lightmap {
                            continue;
                        }
                        // Texture variants: none, TEXCOORD_0, TEXCOORD_1, and each transformed.
                        for (base_texture, base_uv1, base_uv_transform) in
                            [(false, false, false), (true, false, false), (true, true, false), (true, false, true), (true, true, true)]
                        {
                            for emissive_texture in [false, true] {
                                out.push(SurfaceVariant {
                                    view,
                                    alpha,
                                    fog,
                                    lights,
                                    light_pass,
                                    output_linear,
                                    lights_per_pixel,
                                    base_texture,
                                    base_uv1,
                                    base_uv_transform,
                                    emissive_texture,
                                    normal_map: false,
                                    metal_roughness_texture: false,
                                    occlusion: OcclusionMap::Off,
                                    skin_influences: 0,
                                    skin_textbook: false,
                                    palette_joints: 0,
                                    prebaked: if view == SurfaceView::Lightmap { Prebaked::Lightmap } else { Prebaked::None },
                                    prebaked_direction: false,
                                    extra_layers: 0,
                                    directional: false,
                                    direction_page: false,
                                    soft_page: false,
                                    bump_shadowing: false,
                                    unlit: false,
                                    morph: MorphLayout::default(),
                                    diffuse_light: false,
                                    environment: false,
                                    environment_lod: EnvironmentLod::Bias,
                                    reflections_view: false,
                                });
                            }
                        }
                    }
                }
            }
        }
        // The lightmap view of dynamic geometry reads the world-space map.
        let lightmapped: Vec<SurfaceVariant> = out.iter().filter(|v| v.view == SurfaceView::Lightmap).copied().collect();
        out.extend(lightmapped.iter().map(|&v| SurfaceVariant { prebaked: Prebaked::WorldMap, ..v }));
        out.extend(lightmapped.into_iter().map(|v| SurfaceVariant { prebaked: Prebaked::Probes, ..v }));
        // Baked scenes: lit passes (base and light passes into the accumulation target) read
        // lightmaps on static surfaces and world-space maps, with or without direction, on
        // dynamic ones.
        let lit: Vec<SurfaceVariant> =
            out.iter().filter(|v| v.view == SurfaceView::Final && v.output_linear && !v.lights_per_pixel).copied().collect();
        for v in lit {
            let v = SurfaceVariant { lights: false, ..v };
            out.push(SurfaceVariant { prebaked: Prebaked::Lightmap, ..v });
            if !v.light_pass {
                for extra_layers in 1..=MAX_EXTRA_LAYERS as u8 {
                    out.push(SurfaceVariant { prebaked: Prebaked::Lightmap, extra_layers, ..v });
                }
            }
            out.push(SurfaceVariant { prebaked: Prebaked::WorldMap, ..v });
            out.push(SurfaceVariant { prebaked: Prebaked::WorldMap, prebaked_direction: true, ..v });
            out.push(SurfaceVariant { prebaked: Prebaked::Probes, ..v });
        }
        // Normal maps, where a pixel's normal is used: the normals view, and the lit view's
        // per-pixel light model and headlight (prebaked light and per-vertex lights ignore it).
        let mapped: Vec<SurfaceVariant> = out
            .iter()
            .filter(|v| {
                let pixel_normal = match v.view {
                    SurfaceView::Normals => true,
                    SurfaceView::Final => v.prebaked == Prebaked::None && (v.lights_per_pixel || !v.lights),
                    _ => false,
                };
                pixel_normal && v.fog == FogMode::Off && !v.emissive_texture && v.alpha != AlphaKind::Blend
            })
            .copied()
            .collect();
        out.extend(mapped.into_iter().map(|v| SurfaceVariant { normal_map: true, ..v }));
        // Normal maps under baked light: the base pass of lightmapped statics with direction
        // pages, with as many layers as leave the direction page its unit, and light passes
        // of lights' layers.
        let directional: Vec<SurfaceVariant> = out
            .iter()
            .filter(|v| {
                v.view == SurfaceView::Final
                    && v.prebaked == Prebaked::Lightmap
                    && !v.normal_map
                    && super::units::directional_fits(v.extra_layers, false)
                    && v.alpha != AlphaKind::Blend
            })
            .copied()
            .collect();
        out.extend(directional.into_iter().map(|v| SurfaceVariant {
            normal_map: true,
            directional: true,
            direction_page: !v.light_pass,
            ..v
        }));
        // Their soft direction pages, where the unit after the direction page is free too.
        let soft: Vec<SurfaceVariant> =
            out.iter().filter(|v| v.direction_page && super::units::soft_direction_fits(v.extra_layers, false)).copied().collect();
        out.extend(soft.into_iter().map(|v| SurfaceVariant { soft_page: true, ..v }));
        // Blender files' normal maps: the bump shadowing term wherever light meets a mapped
        // normal (the per-pixel light model and directional lightmaps).
        let shadowed: Vec<SurfaceVariant> = out.iter().filter(|v| v.takes_bump_shadowing()).copied().collect();
        out.extend(shadowed.into_iter().map(|v| SurfaceVariant { bump_shadowing: true, ..v }));
        // Unlit materials: the lit view's base pass with nothing lighting it.
        let unlit: Vec<SurfaceVariant> = out
            .iter()
            .filter(|v| {
                v.view == SurfaceView::Final
                    && !v.lights
                    && !v.light_pass
                    && v.prebaked == Prebaked::None
                    && !v.normal_map
                    && !v.emissive_texture
            })
            .copied()
            .collect();
        out.extend(unlit.into_iter().map(|v| SurfaceVariant { unlit: true, ..v }));
        // The diffuse-light view: every lit variant without fog, emissive or metal texture
        // (which it does not read), drawing the light alone.
        let diffuse: Vec<SurfaceVariant> = out
            .iter()
            .filter(|v| v.view == SurfaceView::Final && v.output_linear && v.fog == FogMode::Off && !v.emissive_texture)
            .copied()
            .collect();
        out.extend(diffuse.into_iter().map(|v| SurfaceVariant { diffuse_light: true, ..v }));
        // Environment specular: the base pass of every baked source (and of dynamic surfaces
        // lit by the light model in a baked frame), with the LOD set or biased, and the
        // reflections view over them (and over base passes without a probe).
        let baked_base: Vec<SurfaceVariant> = out
            .iter()
            .filter(|v| {
                v.view == SurfaceView::Final
                    && v.output_linear
                    && !v.light_pass
                    && !v.unlit
                    && !v.diffuse_light
                    && (v.prebaked != Prebaked::None || !v.lights)
                    // Fog is independent of the environment: with it, one lightmapped set.
                    && (v.fog == FogMode::Off || (v.prebaked == Prebaked::Lightmap && v.extra_layers == 0 && !v.emissive_texture))
            })
            .copied()
            .collect();
        for v in baked_base {
            for environment_lod in EnvironmentLod::ALL {
                let e = SurfaceVariant { environment: true, environment_lod, ..v };
                if super::units::environment_unit(&e, super::units::GLES2_FRAGMENT_UNITS).is_some() {
                    out.push(e);
                    if e.fog == FogMode::Off {
                        out.push(SurfaceVariant { reflections_view: true, emissive_texture: false, ..e });
                    }
                }
            }
            if v.fog == FogMode::Off {
                out.push(SurfaceVariant { reflections_view: true, emissive_texture: false, ..v });
            }
        }

        // Metal and roughness textures wherever the lit view draws (with every prebaked source,
        // the eight-unit worst case of four layers and an emissive map among them), and
        // occlusion where the ambient term is: unbaked frames' base pass.
        let textured: Vec<SurfaceVariant> = out
            .iter()
            .filter(|v| {
                v.view == SurfaceView::Final && !v.unlit && v.fog == FogMode::Off && v.base_texture && !v.base_uv1 && !v.base_uv_transform
            })
            .copied()
            .collect();
        // An environment variant only where its cube still has a unit.
        let fits = |v: &SurfaceVariant| !v.environment || super::units::environment_unit(v, super::units::GLES2_FRAGMENT_UNITS).is_some();
        for v in textured {
            let mut push = |v: SurfaceVariant| {
                if fits(&v) {
                    out.push(v);
                }
            };
            let metal_fits = match (v.directional, v.soft_page) {
                (false, _) => true,
                (true, false) => super::units::directional_fits(v.extra_layers, true),
                (true, true) => super::units::soft_direction_fits(v.extra_layers, true),
            };
            if metal_fits {
                push(SurfaceVariant { metal_roughness_texture: true, ..v });
            }
            if (v.prebaked == Prebaked::None || v.environment) && !v.light_pass {
                push(SurfaceVariant { occlusion: OcclusionMap::Texture, ..v });
                if metal_fits {
                    push(SurfaceVariant { metal_roughness_texture: true, occlusion: OcclusionMap::Texture, ..v });
                    push(SurfaceVariant { metal_roughness_texture: true, occlusion: OcclusionMap::InMetalRoughness, ..v });
                }
            }
        }
        out.sort_by_key(|v| v.name());
        out.dedup_by_key(|v| v.name());
        // Skinning touches only the vertex stage's position and normal, so each skinning mode
        // is crossed with what the vertex stage also varies (views, alpha, light paths) and
        // with both palette sizes, not with every fragment-only feature again.
        let unskinned = out.len();
        for i in 0..unskinned {
            let v = out[i];
            if v.fog != FogMode::Off
                || v.base_uv_transform
                || v.emissive_texture
                || v.metal_roughness_texture
                || v.occlusion != OcclusionMap::Off
                || v.base_uv1
                || !v.base_texture
                || v.prebaked == Prebaked::Lightmap
            {
                continue;
            }
            for (skin_influences, skin_textbook) in SKIN_MODES {
                // Eight influences take the tangents' attribute slot.
                if v.normal_map && skin_influences > 4 {
                    continue;
                }
                for palette_joints in [palette_joints_for(128), 64] {
                    out.push(SurfaceVariant { skin_influences, skin_textbook, palette_joints, ..v });
                }
            }
        }
        // Morph targets touch only the vertex stage too: every GPU layout (1 to 4 targets,
        // with and without normal and tangent displacements) over the same vertex-stage
        // variety, unskinned and with four influences.
        for i in 0..unskinned {
            let v = out[i];
            if v.fog != FogMode::Off || v.base_uv_transform || v.emissive_texture || v.metal_roughness_texture || !v.base_texture {
                continue;
            }
            if v.occlusion != OcclusionMap::Off || v.base_uv1 || v.prebaked == Prebaked::Lightmap {
                continue;
            }
            for targets in 1..=crate::attributes::MAX_GPU_MORPH_TARGETS as u8 {
                for (normals, tangents) in [(false, false), (true, false), (true, true)] {
                    let morph = MorphLayout { targets, normals, tangents };
                    out.push(SurfaceVariant { morph, ..v });
                    out.push(SurfaceVariant { morph, skin_influences: 4, palette_joints: 64, ..v });
                }
            }
        }
        out
    }

    /// A readable name for errors and tests.
    pub fn name(&self) -> String {
        format!(
            "surface[{:?},{:?},fog={:?},lights={}{}{},{},{}uv{}{}{}{}{}{}{}{}{}{}{}{}{}]",
            self.view,
            self.alpha,
            self.fog,
            self.lights,
            if self.light_pass { ",light-pass" } else { "" },
            if self.output_linear { ",linear" } else { "" },
            if self.lights_per_pixel { "pixel" } else { "vertex" },
            if self.base_texture { "texture," } else { "" },
            self.base_uv1 as u8,
            if self.base_uv_transform { "+transform" } else { "" },
            if self.emissive_texture { ",emissive-map" } else { "" },
            if self.normal_map { ",normal-map" } else { "" },
            if self.bump_shadowing { ",bump-shadowing" } else { "" },
            if self.metal_roughness_texture { ",metal-rough" } else { "" },
            match self.occlusion {
                OcclusionMap::Off => "",
                OcclusionMap::Texture => ",occlusion",
                OcclusionMap::InMetalRoughness => ",occlusion-in-metal-rough",
            },
            match (self.skin_influences, self.skin_textbook) {
                (0, _) => String::new(),
                (n, false) => format!(",skin{n}/{}", self.palette_joints),
                (n, true) => format!(",textbook{n}/{}", self.palette_joints),
            },
            match (self.prebaked, self.prebaked_direction) {
                (Prebaked::None, _) => "",
                (Prebaked::Lightmap, _) if self.extra_layers > 0 => ",lightmap+layers",
                (Prebaked::Lightmap, _) => ",lightmap",
                (Prebaked::WorldMap, false) => ",world-map",
                (Prebaked::WorldMap, true) => ",world-map-directional",
                (Prebaked::Probes, _) => ",probes",
            },
            if self.extra_layers > 0 { format!("{}", self.extra_layers) } else { String::new() },
            match (self.directional, self.direction_page) {
                (false, _) => "",
                (true, true) if self.soft_page => ",directional-soft",
                (true, true) => ",directional",
                (true, false) => ",directional-layer",
            },
            if self.unlit { ",unlit" } else { "" },
            if self.diffuse_light { ",diffuse-light" } else { "" }
        ) + &match self.morph {
            m if m.targets == 0 => String::new(),
            m => format!(",morph{}{}{}", m.targets, if m.normals { "n" } else { "" }, if m.tangents { "t" } else { "" }),
        } + match (self.environment, self.environment_lod) {
            (false, _) => "",
            (true, EnvironmentLod::Bias) => ",environment",
            (true, EnvironmentLod::Derived) => ",environment-derived",
            (true, EnvironmentLod::Exact) => ",environment-lod",
        } + if self.reflections_view { ",reflections-view" } else { "" }
    }

    /// The `#define`s that select this variant, in the order the sources are composed with.
    pub fn defines(&self) -> Vec<(String, String)> {
        let max_lights = match (self.lights, self.light_pass) {
            (false, _) => 0,
            (true, true) => 1,
            (true, false) => MAX_BASE_LIGHTS,
        };
        let flag = |b: bool| if b { "1" } else { "0" };
        let prebaked = match self.prebaked {
            Prebaked::None => "0",
            Prebaked::Lightmap => "1",
            Prebaked::WorldMap => "2",
            Prebaked::Probes => "3",
        };
        let defines: [(&str, String); 30] = [
            ("VIEW_FINAL", "0".into()),
            ("VIEW_ALBEDO", "1".into()),
            ("VIEW_NORMALS", "2".into()),
            ("VIEW_DEPTH", "3".into()),
            ("VIEW_FLAT", "4".into()),
            ("VIEW_LIGHTMAP", "5".into()),
            ("PREBAKED", prebaked.into()),
            ("PREBAKED_DIRECTION", flag(self.prebaked_direction).into()),
            ("EXTRA_LAYERS", self.extra_layers.to_string()),
            ("VIEW", view_define(self.view).into()),
            ("ALPHA_MASK", flag(self.alpha == AlphaKind::Mask).into()),
            ("ALPHA_BLEND", flag(self.alpha == AlphaKind::Blend).into()),
            ("FOG_MODE", (self.fog as u8).to_string()),
            ("MAX_LIGHTS", max_lights.to_string()),
            ("LIGHTS_PER_PIXEL", flag(self.lights_per_pixel).into()),
            ("LIGHT_PASS", flag(self.light_pass).into()),
            ("OUTPUT_LINEAR", flag(self.output_linear).into()),
            ("BASE_TEXTURE", flag(self.base_texture).into()),
            ("BASE_UV", if self.base_uv1 { "a_uv1" } else { "a_uv0" }.into()),
            ("BASE_UV_TRANSFORM", flag(self.base_uv_transform).into()),
            ("EMISSIVE_TEXTURE", flag(self.emissive_texture).into()),
            ("SKIN_INFLUENCES", self.skin_influences.to_string()),
            ("SKIN_TEXTBOOK", flag(self.skin_textbook).into()),
            ("PALETTE_JOINTS", self.palette_joints.max(1).to_string()),
            ("NORMAL_MAP", flag(self.normal_map).into()),
            ("METAL_ROUGHNESS_TEXTURE", flag(self.metal_roughness_texture).into()),
            ("OCCLUSION_TEXTURE", (self.occlusion as u8).to_string()),
            ("UNLIT", flag(self.unlit).into()),
            ("DIRECTIONAL_LIGHTMAP", flag(self.directional).into()),
            ("DIRECTION_PAGE", flag(self.direction_page).into()),
        ];
        let mut out: Vec<(String, String)> = defines.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
        // Only morphed programs define these (surface.vert tests `#ifdef MORPH_TARGETS`), and
        // only the diffuse-light view DIFFUSE_LIGHT (surface.frag tests `#ifdef`), so every
        // other program's source stays as it was.
        if self.morph.targets > 0 {
            out.push(("MORPH_TARGETS".into(), self.morph.targets.to_string()));
            out.push(("MORPH_NORMALS".into(), flag(self.morph.normals).into()));
            out.push(("MORPH_TANGENTS".into(), flag(self.morph.tangents).into()));
        }
        if self.diffuse_light {
            out.push(("DIFFUSE_LIGHT".into(), "1".into()));
        }
        // Likewise the environment's and the reflections view's (`#ifdef`).
        if self.environment {
            out.push(("ENVIRONMENT".into(), "1".into()));
        }
        match (self.environment, self.environment_lod) {
            (true, EnvironmentLod::Exact) => out.push(("ENVIRONMENT_LOD".into(), "1".into())),
            (true, EnvironmentLod::Derived) => out.push(("ENVIRONMENT_DERIVED".into(), "1".into())),
            _ => {}
        }
        if self.reflections_view {
            out.push(("REFLECTIONS_VIEW".into(), "1".into()));
        }
        // Likewise the soft direction page's (`#ifdef` in prebaked.glsl).
        if self.soft_page {
            out.push(("SOFT_DIRECTION_PAGE".into(), "1".into()));
        }
        // Likewise BUMP_SHADOWING (tested with `#ifdef` in lights.glsl and prebaked.glsl).
        if self.bump_shadowing {
            out.push(("BUMP_SHADOWING".into(), "1".into()));
        }
        out
    }

    /// Whether light meets this program's mapped normal where the bump shadowing term can
    /// apply: the lit view's per-pixel light model, or lightmaps turned by direction.
    pub fn takes_bump_shadowing(&self) -> bool {
        self.normal_map && self.view == SurfaceView::Final && !self.unlit && ((self.lights && self.lights_per_pixel) || self.directional)
    }

    /// The program as a recipe: [`Self::defines`] and each stage's chunks.
    pub fn recipe(&self) -> ProgramRecipe {
        // The light chunk goes only into the stage that evaluates it: a uniform declared in
        // both stages must match in precision, and fragment shaders may lack highp.
        let (mut vertex, mut fragment) = (Vec::new(), vec![shaders::COLOR, shaders::TONEMAP, shaders::FOG, shaders::SPECULAR]);
        if self.bump_shadowing {
            fragment.push(shaders::BUMP);
        }
        match (self.lights, self.lights_per_pixel) {
            (true, true) => fragment.push(shaders::LIGHTS),
            (true, false) => vertex.extend([shaders::SPECULAR, shaders::LIGHTS]),
            (false, _) => {}
        }
        if self.prebaked == Prebaked::Probes {
            vertex.extend([shaders::PROBES, shaders::PROBE_ENDS]);
        }
        if self.morph.targets > 0 {
            vertex.push(shaders::MORPH);
        }
        vertex.extend([shaders::SKINNING, VERTEX]);
        fragment.push(shaders::PREBAKED);
        if self.environment {
            fragment.push(shaders::ENVIRONMENT);
        }
        fragment.push(FRAGMENT);
        ProgramRecipe {
            name: self.name(),
            defines: self.defines(),
            extensions: match (self.environment, self.environment_lod) {
                (true, EnvironmentLod::Exact) => vec!["GL_EXT_shader_texture_lod"],
                (true, EnvironmentLod::Derived) => vec!["GL_OES_standard_derivatives"],
                _ => Vec::new(),
            },
            vertex,
            fragment,
            attributes: crate::attributes::bindings_with_morph(self.skin_influences, self.morph),
        }
    }

    /// The composed `#version 100` source.
    pub fn source(&self) -> VariantSource {
        self.recipe().compose()
    }
}

/// The shader's `VIEW` value for a view.
fn view_define(view: SurfaceView) -> &'static str {
    match view {
        SurfaceView::Final => "VIEW_FINAL",
        SurfaceView::Albedo => "VIEW_ALBEDO",
        SurfaceView::Normals => "VIEW_NORMALS",
        SurfaceView::Depth => "VIEW_DEPTH",
        SurfaceView::Flat => "VIEW_FLAT",
        SurfaceView::Lightmap => "VIEW_LIGHTMAP",
    }
}
