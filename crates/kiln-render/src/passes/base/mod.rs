//! The base pass: every surface once, with depth, in the chosen view. Opaque and alpha-tested
//! surfaces first (front to back), then blended ones back to front with depth writes off.

use crate::frame::MAX_BASE_LIGHTS;
use crate::shaders::{self, VariantSource};
use kiln_gl::{compose_source, Gl, GlError, Program, ShaderStage};
use std::collections::HashMap;

const VERTEX: &str = include_str!("base.vert");
const FRAGMENT: &str = include_str!("base.frag");

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AlphaKind {
    Opaque,
    Mask,
    Blend,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FogMode {
    Off = 0,
    Linear = 1,
    Exponential = 2,
}

/// What the base pass writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseView {
    /// Lit colour.
    Final,
    Albedo,
    Normals,
    Depth,
    /// One uniform colour: depth pre-passes and shadow masks.
    Flat,
    /// The decoded lightmap (or world-space map) alone, exposed and encoded.
    Lightmap,
}

/// Where a surface's prebaked light comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Prebaked {
    None,
    /// Its own lightmap: TEXCOORD_1 * scale-offset into an RGBM page.
    Lightmap,
    /// The world-space map: (projection * world position).xy into an RGBM map.
    WorldMap,
}

impl BaseView {
    pub const ALL: [BaseView; 6] =
        [BaseView::Final, BaseView::Albedo, BaseView::Normals, BaseView::Depth, BaseView::Flat, BaseView::Lightmap];

    fn shader_value(self) -> &'static str {
        match self {
            BaseView::Final => "VIEW_FINAL",
            BaseView::Albedo => "VIEW_ALBEDO",
            BaseView::Normals => "VIEW_NORMALS",
            BaseView::Depth => "VIEW_DEPTH",
            BaseView::Flat => "VIEW_FLAT",
            BaseView::Lightmap => "VIEW_LIGHTMAP",
        }
    }
}

/// What selects a base-pass program.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BaseVariant {
    pub view: BaseView,
    pub alpha: AlphaKind,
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
}

/// The most mixed-light layers the base pass sums: with base colour, emission and the baked
/// layer that is seven of the eight texture units GLES2 guarantees.
pub const MAX_EXTRA_LAYERS: usize = 4;

/// Skinning choices of a variant: (influences, textbook).
const SKIN_MODES: [(u8, bool); 7] = [(1, false), (2, false), (4, false), (8, false), (2, true), (4, true), (8, true)];

impl BaseVariant {
    /// Every combination, for the shader validation test.
    pub fn all() -> Vec<BaseVariant> {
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
        for view in BaseView::ALL {
            for alpha in [AlphaKind::Opaque, AlphaKind::Mask, AlphaKind::Blend] {
                for fog in [FogMode::Off, FogMode::Linear, FogMode::Exponential] {
                    for (lights, light_pass, output_linear, lights_per_pixel) in lighting {
                        // Lighting only changes the lit view.
                        if view != BaseView::Final && (lights || output_linear) {
                            continue;
                        }
                        // Texture variants: none, TEXCOORD_0, TEXCOORD_1, and each transformed.
                        for (base_texture, base_uv1, base_uv_transform) in
                            [(false, false, false), (true, false, false), (true, true, false), (true, false, true), (true, true, true)]
                        {
                            for emissive_texture in [false, true] {
                                out.push(BaseVariant {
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
                                    skin_influences: 0,
                                    skin_textbook: false,
                                    palette_joints: 0,
                                    prebaked: if view == BaseView::Lightmap { Prebaked::Lightmap } else { Prebaked::None },
                                    prebaked_direction: false,
                                    extra_layers: 0,
                                });
                            }
                        }
                    }
                }
            }
        }
        // The lightmap view of dynamic geometry reads the world-space map.
        let lightmapped: Vec<BaseVariant> = out.iter().filter(|v| v.view == BaseView::Lightmap).copied().collect();
        out.extend(lightmapped.into_iter().map(|v| BaseVariant { prebaked: Prebaked::WorldMap, ..v }));
        // Baked scenes: lit passes (base and light passes into the accumulation target) read
        // lightmaps on static surfaces and world-space maps, with or without direction, on
        // dynamic ones.
        let lit: Vec<BaseVariant> =
            out.iter().filter(|v| v.view == BaseView::Final && v.output_linear && !v.lights_per_pixel).copied().collect();
        for v in lit {
            let v = BaseVariant { lights: false, ..v };
            out.push(BaseVariant { prebaked: Prebaked::Lightmap, ..v });
            if !v.light_pass {
                for extra_layers in 1..=MAX_EXTRA_LAYERS as u8 {
                    out.push(BaseVariant { prebaked: Prebaked::Lightmap, extra_layers, ..v });
                }
            }
            out.push(BaseVariant { prebaked: Prebaked::WorldMap, ..v });
            out.push(BaseVariant { prebaked: Prebaked::WorldMap, prebaked_direction: true, ..v });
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
                || v.base_uv1
                || !v.base_texture
                || v.prebaked == Prebaked::Lightmap
            {
                continue;
            }
            for (skin_influences, skin_textbook) in SKIN_MODES {
                for palette_joints in [crate::frame::palette_joints_for(128), 64] {
                    out.push(BaseVariant { skin_influences, skin_textbook, palette_joints, ..v });
                }
            }
        }
        out
    }

    pub fn name(&self) -> String {
        format!(
            "base[{:?},{:?},fog={:?},lights={}{}{},{},{}uv{}{}{}{}{}{}]",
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
            },
            if self.extra_layers > 0 { format!("{}", self.extra_layers) } else { String::new() }
        )
    }

    pub fn source(&self) -> VariantSource {
        let max_lights = match (self.lights, self.light_pass) {
            (false, _) => "0".to_string(),
            (true, true) => "1".to_string(),
            (true, false) => MAX_BASE_LIGHTS.to_string(),
        };
        let (influences, palette) = (self.skin_influences.to_string(), self.palette_joints.max(1).to_string());
        let extra = self.extra_layers.to_string();
        let fog = (self.fog as u8).to_string();
        let defines = [
            ("VIEW_FINAL", "0"),
            ("VIEW_ALBEDO", "1"),
            ("VIEW_NORMALS", "2"),
            ("VIEW_DEPTH", "3"),
            ("VIEW_FLAT", "4"),
            ("VIEW_LIGHTMAP", "5"),
            (
                "PREBAKED",
                match self.prebaked {
                    Prebaked::None => "0",
                    Prebaked::Lightmap => "1",
                    Prebaked::WorldMap => "2",
                },
            ),
            ("PREBAKED_DIRECTION", if self.prebaked_direction { "1" } else { "0" }),
            ("EXTRA_LAYERS", extra.as_str()),
            ("VIEW", self.view.shader_value()),
            ("ALPHA_MASK", if self.alpha == AlphaKind::Mask { "1" } else { "0" }),
            ("ALPHA_BLEND", if self.alpha == AlphaKind::Blend { "1" } else { "0" }),
            ("FOG_MODE", fog.as_str()),
            ("MAX_LIGHTS", max_lights.as_str()),
            ("LIGHTS_PER_PIXEL", if self.lights_per_pixel { "1" } else { "0" }),
            ("LIGHT_PASS", if self.light_pass { "1" } else { "0" }),
            ("OUTPUT_LINEAR", if self.output_linear { "1" } else { "0" }),
            ("BASE_TEXTURE", if self.base_texture { "1" } else { "0" }),
            ("BASE_UV", if self.base_uv1 { "a_uv1" } else { "a_uv0" }),
            ("BASE_UV_TRANSFORM", if self.base_uv_transform { "1" } else { "0" }),
            ("EMISSIVE_TEXTURE", if self.emissive_texture { "1" } else { "0" }),
            ("SKIN_INFLUENCES", influences.as_str()),
            ("SKIN_TEXTBOOK", if self.skin_textbook { "1" } else { "0" }),
            ("PALETTE_JOINTS", palette.as_str()),
        ];
        // The light chunk goes only into the stage that evaluates it: a uniform declared in
        // both stages must match in precision, and fragment shaders may lack highp.
        let (vertex_lights, fragment_lights) = match (self.lights, self.lights_per_pixel) {
            (true, true) => ("", shaders::LIGHTS),
            (true, false) => (shaders::LIGHTS, ""),
            (false, _) => ("", ""),
        };
        VariantSource {
            name: self.name(),
            vertex: compose_source(ShaderStage::Vertex, &defines, &[vertex_lights, shaders::SKINNING, VERTEX]),
            fragment: compose_source(ShaderStage::Fragment, &defines, &[shaders::COLOR, shaders::FOG, fragment_lights, FRAGMENT]),
            attributes: crate::passes::attributes::bindings(self.skin_influences),
        }
    }
}

/// Compiled base-pass programs, built on first use.
#[derive(Default)]
pub struct BasePass {
    programs: HashMap<BaseVariant, Program>,
}

impl BasePass {
    pub fn program(&mut self, gl: &Gl, variant: BaseVariant) -> Result<&Program, GlError> {
        if !self.programs.contains_key(&variant) {
            let src = variant.source();
            let p = Program::new(gl, &src.name, &src.vertex, &src.fragment, src.attributes)?;
            self.programs.insert(variant, p);
        }
        Ok(&self.programs[&variant])
    }
}
