//! How a surface step shades and composites, decided before any GL call: the view, the
//! lights, where prebaked light comes from ([`Shading`]) and how depth, stencil and blending
//! are used ([`SurfaceMode`]). The surface pass turns these into programs and state.

use kiln_gl::{BlendState, Compare, DepthState, Factor, Rect, RenderState, StencilState};

/// The fog a program computes (its value is the shader's `FOG_MODE`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FogMode {
    /// No fog.
    Off = 0,
    /// Linear in distance.
    Linear = 1,
    /// Exponential in distance.
    Exponential = 2,
}

/// What a surface program writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SurfaceView {
    /// Lit colour.
    Final,
    /// Base colour times vertex colour and texture.
    Albedo,
    /// The shading normal as n * 0.5 + 0.5.
    Normals,
    /// View-axis depth over the depth range.
    Depth,
    /// One uniform colour: depth pre-passes and shadow masks.
    Flat,
    /// The decoded lightmap (or world-space map) alone, exposed and encoded.
    Lightmap,
}

/// Where a surface's prebaked light comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Prebaked {
    /// None: the light model or nothing.
    None,
    /// Its own lightmap: TEXCOORD_1 * scale-offset into an RGBM page.
    Lightmap,
    /// The world-space map: (projection * world position).xy into an RGBM map.
    WorldMap,
    /// Light probes: the object's blended L2 SH (`FrameCtx::probe_light`), evaluated per
    /// vertex for the vertex's normal.
    Probes,
}

impl SurfaceView {
    /// Every view.
    pub const ALL: [SurfaceView; 6] =
        [SurfaceView::Final, SurfaceView::Albedo, SurfaceView::Normals, SurfaceView::Depth, SurfaceView::Flat, SurfaceView::Lightmap];
}

/// How a surface step shades: the view, the lights it evaluates and where prebaked light
/// comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Shading {
    /// What the pass writes.
    pub view: SurfaceView,
    /// The lights the OpenGL light model evaluates, by frame light number.
    pub lights: Vec<usize>,
    /// One light's additive share only (no ambient, no emission).
    pub light_pass: bool,
    /// Linear radiance for the accumulation target instead of exposed, encoded colour.
    pub output_linear: bool,
    /// The flat view's colour.
    pub flat_color: [f32; 4],
    /// In a baked file, where each surface's light comes from (`None`: unbaked lighting).
    pub baked: Option<BakedSource>,
    /// The lit view's light without the surface: E/pi at the shading normal from the same
    /// sources, with no albedo, emission, specular or fog (`--view diffuse-light`).
    pub diffuse_light: bool,
    /// The environment specular alone (`--view reflections`): base passes write it, light
    /// passes nothing.
    pub reflections: bool,
}

impl Shading {
    /// A view with no lights, encoded output.
    pub fn new(view: SurfaceView) -> Self {
        Self {
            view,
            lights: Vec::new(),
            light_pass: false,
            output_linear: false,
            flat_color: [0.0; 4],
            baked: None,
            diffuse_light: false,
            reflections: false,
        }
    }

    /// One colour everywhere (depth and coverage, shadow masks).
    pub fn flat(color: [f32; 4]) -> Self {
        Self { flat_color: color, ..Self::new(SurfaceView::Flat) }
    }

    /// The lit view into the accumulation target.
    pub fn linear() -> Self {
        Self { output_linear: true, ..Self::new(SurfaceView::Final) }
    }

    /// A light's additive pass into the accumulation target.
    pub fn light_pass(lights: Vec<usize>, baked: Option<BakedSource>) -> Self {
        Self { lights, light_pass: true, baked, ..Self::linear() }
    }
}

/// The light a surface step takes from a baked file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BakedSource {
    /// The base pass: the baked layer plus the layers of the mixed lights `mixed` on static
    /// surfaces (the page with every layer summed when `mixed` holds every light with a
    /// layer); on dynamic ones the combined world-space map (single-map mode) or nothing.
    Base {
        /// Mixed lights whose layers are summed in.
        mixed: Vec<usize>,
    },
    /// A mixed light's layer on static surfaces, to subtract inside its dynamic shadows.
    Subtract {
        /// The light.
        light: usize,
        /// The base pass's `mixed`: the take-out turns the layer to a normal map only where
        /// the base pass did (where its layers left the units for it), so that it takes out
        /// exactly the light the base pass drew.
        base_mixed: Vec<usize>,
    },
    /// One light's pass: its lightmap layer on static surfaces (when `statics`; a fully baked
    /// light has them in the baked layer), and on dynamic ones its world map (times the
    /// direction factor) or the light model, by `DynamicLighting`.
    Light {
        /// The light.
        light: usize,
        /// Draw static surfaces from the light's layer.
        statics: bool,
    },
}

/// How a surface step uses depth, stencil and blending.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceMode {
    /// Opaque: depth test and write, no blending.
    Write,
    /// A light pass: depth EQUAL, no depth writes, additive, stencil EQUAL 0 if `stencil`.
    EqualAdditive {
        /// Only where no shadow volume counts.
        stencil: bool,
    },
    /// Depth EQUAL and stencil EQUAL 0, replacing colour (the shadow-mask view).
    EqualUnshadowed,
    /// Depth EQUAL, stencil NOT EQUAL 0, subtracting: a mixed light's layer leaves the
    /// pixels in its dynamic shadows.
    EqualSubtractShadowed,
    /// Blended surfaces over what is there, depth tested, not written.
    Blend {
        /// Colour is premultiplied (the accumulation target), else straight alpha.
        premultiplied: bool,
    },
}

impl SurfaceMode {
    /// Does this mode test the stencil?
    pub fn tests_stencil(self) -> bool {
        matches!(self, SurfaceMode::EqualAdditive { stencil: true } | SurfaceMode::EqualUnshadowed | SurfaceMode::EqualSubtractShadowed)
    }

    /// The whole state of a draw in this mode (culling and winding are set per draw).
    pub fn state(self, scissor: Option<Rect>) -> RenderState {
        let equal = DepthState { test: Some(Compare::Equal), write: false };
        let unshadowed = Some(StencilState::test(Compare::Equal, 0));
        let (depth, stencil, blend) = match self {
            SurfaceMode::Write => (RenderState::OPAQUE.depth, None, None),
            SurfaceMode::EqualAdditive { stencil } => (equal, if stencil { unshadowed } else { None }, Some(BlendState::ADDITIVE)),
            SurfaceMode::EqualUnshadowed => (equal, unshadowed, None),
            SurfaceMode::EqualSubtractShadowed => {
                (equal, Some(StencilState::test(Compare::NotEqual, 0)), Some(BlendState { reverse_subtract: true, ..BlendState::ADDITIVE }))
            }
            SurfaceMode::Blend { premultiplied } => {
                let src = if premultiplied { Factor::One } else { Factor::SrcAlpha };
                let blend = BlendState {
                    reverse_subtract: false,
                    color: (src, Factor::OneMinusSrcAlpha),
                    alpha: (Factor::One, Factor::OneMinusSrcAlpha),
                };
                (DepthState { test: Some(Compare::LessEqual), write: false }, None, Some(blend))
            }
        };
        RenderState { depth, stencil, blend, scissor, ..RenderState::OPAQUE }
    }
}
