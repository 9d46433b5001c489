//! What a frame is asked to show: the view, the camera, exposure, fog, shadows and how a
//! baked file's light is used. The enums double as the CLI's option values (with the `clap`
//! feature their doc comments are the help text), so names and help live in one place.

use glam::Vec3;
use kiln_scene::Camera;

/// How far a shadow proxy's surface may move from its mesh's, relative to the mesh's extent
/// (1% of a 1.8 m character: 1.8 cm).
pub const SHADOW_PROXY_ERROR: f32 = 0.01;

/// What the image shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum View {
    /// The lit, shaded, shadowed image (sRGB-encoded, exposure applied)
    Final,
    /// Base colour times vertex colour and texture (sRGB-encoded)
    Albedo,
    /// World-space shading normal as n*0.5+0.5, not sRGB-encoded
    Normals,
    /// View-axis depth mapped linearly over the depth range, not sRGB-encoded
    Depth,
    /// White where --light N reaches the surface, black where it is shadowed, alpha 0 where nothing was drawn
    ShadowMask,
    /// The final image with every light's shadow volumes drawn translucent in its colour
    ShadowVolumes,
    /// Stencil counts (all lights' volumes summed) as colours over the albedo
    Stencil,
    /// One light's contribution only (--light N), shadowed, exposed and encoded
    Light,
    /// The decoded lightmaps of a baked file (all layers summed; world-space map on dynamic geometry), E/pi then exposure and sRGB
    Lightmap,
    /// E/pi at each pixel's shading normal from every light the final view uses, without albedo, emission or specular, then exposure and sRGB
    DiffuseLight,
    /// The final image with the light probes as SH-shaded spheres and their tetrahedra as lines
    Probes,
    /// The reflection probes' environment specular alone (a baked file with probes), radiance then exposure and sRGB
    Reflections,
}

impl View {
    /// Every view, in the order the CLI lists them.
    pub const ALL: [View; 12] = [
        View::Final,
        View::Albedo,
        View::Normals,
        View::Depth,
        View::ShadowMask,
        View::ShadowVolumes,
        View::Stencil,
        View::Light,
        View::Lightmap,
        View::DiffuseLight,
        View::Probes,
        View::Reflections,
    ];

    /// Views that carry data rather than colour: no blending, no sRGB.
    pub fn is_data(self) -> bool {
        matches!(self, View::Normals | View::Depth | View::ShadowMask)
    }

    /// Views that need `FrameSettings::light`.
    pub fn needs_light(self) -> bool {
        matches!(self, View::ShadowMask | View::Light)
    }

    /// Views that show the lit picture: exposure is metered and the tone curve applies
    /// (the others hold linear light or data).
    pub fn shows_picture(self) -> bool {
        matches!(self, View::Final | View::ShadowVolumes | View::Probes)
    }

    /// Views that show light, the picture's or linear: an automatic exposure applies to them.
    pub fn shows_light(self) -> bool {
        self.shows_picture() || matches!(self, View::Lightmap | View::Light | View::DiffuseLight | View::Reflections)
    }

    /// Views drawn from the scene's light as the final view gathers it: the picture and the
    /// diffuse light it is made of (which reads a baked file's light as the picture does).
    pub fn reads_final_light(self) -> bool {
        matches!(self, View::Final | View::DiffuseLight | View::Reflections)
    }

    /// Views that read the stencil buffer whatever the shadow setting.
    pub fn needs_stencil(self) -> bool {
        matches!(self, View::ShadowMask | View::Stencil)
    }
}

/// The talk's fog. Colours are linear.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fog {
    /// Fog factor rising linearly from `start` to `end` (distances from the eye).
    Linear {
        /// Where fog begins.
        start: f32,
        /// Where fog is total.
        end: f32,
        /// The fog colour (linear).
        color: Vec3,
    },
    /// Fog factor 1 - exp(-density * distance).
    Exponential {
        /// Extinction per unit distance.
        density: f32,
        /// The fog colour (linear).
        color: Vec3,
    },
}

/// How dynamic geometry (skinned, animated) is lit in a baked file (the talk's choices).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum DynamicLighting {
    /// The single world-space lightmap: distance and occlusion, no direction
    World,
    /// One world-space map per light times the per-vertex direction factor
    #[default]
    WorldDirectional,
    /// The OpenGL light model per vertex
    Vertex,
    /// The OpenGL light model per pixel
    Pixel,
    /// The baked light probes (L2 SH on a tetrahedral mesh), looked up per object
    Probes,
}

/// The dynamic lighting a scene gets unless asked otherwise: its light probes where its bake
/// has them, else the world maps with the direction factor.
pub fn default_dynamic_lighting(scene: &kiln_scene::Scene) -> DynamicLighting {
    match scene.baked.as_ref().and_then(|b| b.probes.as_ref()) {
        Some(_) => DynamicLighting::Probes,
        None => DynamicLighting::WorldDirectional,
    }
}

/// The tone curve that brings exposed linear light to the screen (values are the shader's
/// `u_toneMap`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum ToneMap {
    /// No curve: exposed colour clamped at 1 (linear contracts, comparisons)
    #[default]
    None = 0,
    /// Khronos PBR Neutral: colour kept below 0.76, highlights rolled off to white
    Neutral = 1,
    /// ACES filmic (Narkowicz's fit): more contrast, desaturated highlights
    Aces = 2,
}

impl ToneMap {
    /// Every curve, in the order of their numbers (the shaders' `u_toneMap` and `TONE_MAP`).
    pub const ALL: [ToneMap; 3] = [ToneMap::None, ToneMap::Neutral, ToneMap::Aces];

    /// The curve on the CPU, exactly as the shader computes it (tests and tools).
    pub fn apply(self, c: Vec3) -> Vec3 {
        let c = c.max(Vec3::ZERO);
        match self {
            ToneMap::None => c,
            ToneMap::Neutral => {
                const START: f32 = 0.8 - 0.04;
                const DESATURATION: f32 = 0.15;
                let x = c.min_element();
                let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
                let c = c - Vec3::splat(offset);
                let peak = c.max_element();
                if peak < START {
                    return c;
                }
                let d = 1.0 - START;
                let new_peak = 1.0 - d * d / (peak + d - START);
                let c = c * (new_peak / peak);
                let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
                c.lerp(Vec3::splat(new_peak), g)
            }
            ToneMap::Aces => ((c * (2.51 * c + Vec3::splat(0.03))) / (c * (2.43 * c + Vec3::splat(0.59)) + Vec3::splat(0.14)))
                .clamp(Vec3::ZERO, Vec3::ONE),
        }
    }
}

/// What the final view's pixels hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FrameOutput {
    /// The picture: exposed, tone mapped, sRGB-encoded.
    #[default]
    Picture = 0,
    /// The exposure meter: per pixel log2 luminance before exposure, 16 bits over
    /// [-24, 24] in red (high byte) and green (low byte); alpha 0 where nothing was drawn.
    Meter = 1,
    /// Linear colour before exposure and tone mapping as RGBE: mantissas in RGB, the shared
    /// exponent + 128 in alpha (0 where nothing was drawn).
    Linear = 2,
}

/// Which instances cast shadow volumes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Casters {
    /// Every opaque instance (no bake: all shadows are dynamic).
    #[default]
    All,
    /// Only dynamic ones (skinned, animated, or marked): static shadows come from the bake.
    Dynamic,
}

/// Everything one frame is asked to do.
#[derive(Clone, Debug)]
pub struct FrameSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Where the image is seen from.
    pub camera: Camera,
    /// What the image shows.
    pub view: View,
    /// Written as is where nothing is drawn (already-encoded 0..1 values; alpha 0 = transparent).
    pub background: [f32; 4],
    /// Drawn instead of `background` in the final view's picture: a sky's radiance (a baked
    /// file's, so the background matches the light the bake took from it), exposed and tone
    /// mapped with the surfaces.
    pub sky: Option<kiln_scene::Sky>,
    /// Linear colour is multiplied by 2^exposure_ev before sRGB encoding.
    pub exposure_ev: f32,
    /// The tone curve of the final view (the linear debug views never tone map).
    pub tone_map: ToneMap,
    /// What the final view's pixels hold.
    pub output: FrameOutput,
    /// Fog, or none.
    pub fog: Option<Fog>,
    /// View-axis distances mapped to black and white in the depth view; `None` uses the
    /// nearest and farthest corner of the scene bounds (the first clamped to the near plane).
    pub depth_range: Option<(f32, f32)>,
    /// Constant linear ambient term (E/pi units) added to every surface in the final view.
    pub ambient: Vec3,
    /// Stencil shadow volumes for the lights (else every light is unshadowed).
    pub shadows: bool,
    /// Scissor each light's stencil clear, volumes and light pass to its screen bounds.
    pub scissor: bool,
    /// Force z-fail for every caster (else z-pass wherever the conservative test allows).
    pub force_zfail: bool,
    /// Dynamic casters (skinned or animated) cast their volumes from a simplified proxy mesh
    /// (see `kiln_shadow::CasterMesh::proxy`): fewer silhouette edges, shadows within
    /// [`SHADOW_PROXY_ERROR`] of the full mesh's. Static casters always use the full mesh.
    pub shadow_proxies: bool,
    /// End each caster's volume where its own shadow rays leave the box of the surfaces
    /// drawn (`FrameCtx::caster_extent`), else every volume of a light at one extent, past
    /// the farthest surface (for comparison).
    pub caster_extents: bool,
    /// The light a per-light view shows, numbered as `kiln info` lists them.
    pub light: Option<usize>,
    /// Which instances cast shadow volumes (for lights that are not mixed; a baked file's
    /// mixed lights always take volumes from dynamic casters only).
    pub casters: Casters,
    /// How dynamic geometry is lit in a baked file.
    pub dynamic_lighting: DynamicLighting,
    /// Use a baked file's lightmaps (else light it all dynamically, as an unbaked file).
    pub use_bake: bool,
    /// Check `glGetError` after every step of the frame and fail on the first fault.
    pub gl_debug: bool,
}

impl FrameSettings {
    /// Does a caster, dynamic or not, cast from its shadow proxy? (The rule `kiln render`
    /// and `kiln web`'s page both follow.)
    pub fn casts_from_proxy(&self, dynamic: bool) -> bool {
        self.shadow_proxies && dynamic
    }

    /// The defaults: the final view, no exposure, shadows and scissors on, a small ambient.
    pub fn new(width: u32, height: u32, camera: Camera) -> Self {
        Self {
            width,
            height,
            camera,
            view: View::Final,
            background: [0.0, 0.0, 0.0, 0.0],
            sky: None,
            exposure_ev: 0.0,
            tone_map: ToneMap::None,
            output: FrameOutput::Picture,
            fog: None,
            depth_range: None,
            ambient: Vec3::splat(0.03),
            shadows: true,
            scissor: true,
            force_zfail: false,
            shadow_proxies: true,
            caster_extents: true,
            light: None,
            casters: Casters::All,
            dynamic_lighting: DynamicLighting::default(),
            use_bake: true,
            gl_debug: gl_debug_requested(),
        }
    }
}

/// `KILN_GL_DEBUG=1` turns on per-step `glGetError` checks everywhere (the tests set it).
pub fn gl_debug_requested() -> bool {
    std::env::var("KILN_GL_DEBUG").is_ok_and(|v| v == "1")
}
