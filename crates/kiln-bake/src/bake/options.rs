//! What a bake is asked and how it reports: [`BakeOptions`] (with the [`Quality`] presets of
//! `kiln bake --quality`) and the [`Progress`] it reports to. No stage lives here; every stage
//! reads these through [`super::ctx::BakeCtx`].

use kiln_scene::{LightMode, Sky};

/// What `kiln bake` is asked to do.
#[derive(Clone, Debug)]
pub struct BakeOptions {
    /// Lightmap texels per world unit (metre); `None` picks a density that gives the static
    /// surfaces about [`AUTO_TEXELS`] texels in all.
    pub texels_per_unit: Option<f32>,
    /// Largest lightmap page side (a power of two).
    pub max_page: u32,
    /// Empty texels around each chart, filled by dilation.
    pub padding: u32,
    /// Sub-samples per texel side when rasterising (2 gives 4 surface points per texel).
    pub supersample: u32,
    /// Diffuse bounces of indirect light (0: direct light only).
    pub bounces: u32,
    /// After two bounces or more, add the ones not gathered as a geometric series of the
    /// last (its ratio measured from the bounces gathered), so that closed rooms of pale
    /// walls are not darker than a path tracer finds them; no rays, no noise of its own.
    pub bounce_tail: bool,
    /// Cosine-weighted rays per texel and bounce (and for the sky's direct light) that every
    /// texel starts with, shared among its surface points.
    pub indirect_samples: u32,
    /// The most such rays a texel may take while its estimate is not yet within
    /// [`BakeOptions::target_error`] (at most [`BakeOptions::indirect_samples`]: none more).
    pub max_indirect_samples: u32,
    /// Relative standard error of each texel's soft-light estimate (before the denoiser) at
    /// which it stops sampling: texels double their rays until they reach it or
    /// [`BakeOptions::max_indirect_samples`]. Texels darker than a fifth of the mean are held
    /// to the absolute error this allows at that fifth. 0: every texel takes
    /// [`BakeOptions::indirect_samples`].
    pub target_error: f32,
    /// Guide the bounce rays of texels whose light comes from a few directions (a lamp
    /// shade's inside seen through its opening) by what their neighbours' first rays found
    /// (`bake/helpers/sampling.rs`). Less noise from small bright secondary sources, at a cost in
    /// time (learning the directions, and guided rays go where the geometry is, which costs
    /// more than rays that leave an open scene): on at `--quality default` and `final`.
    pub guided: bool,
    /// Emitter samples per texel, shared among its surface points, that every texel starts
    /// with; adaptive bakes double them where a texel's emitter light is not yet within
    /// `target_error`, up to `max_indirect_samples / indirect_samples` times as many.
    pub area_samples: u32,
    /// Seed of every random number the bake draws (the same seed gives the same bytes).
    pub seed: u64,
    /// Every light's mode, overriding its extras.
    pub light_mode: Option<LightMode>,
    /// Levels of the edge-aware denoiser of each bounce's gathered light and of the sky's
    /// direct light (0: none; each level doubles its reach: 2 levels reach 3 texels each way,
    /// 5 levels 15). It keeps to the surface a texel sees and to differences noise cannot explain;
    /// the direct light of lights and emitters is never filtered.
    pub indirect_filter: u32,
    /// World-space maps: texels per unit (`None`: 64 texels along the longer side) and height
    /// above the floor, in scene units; `None` skips them.
    pub world_map: Option<(Option<f32>, f32)>,
    /// Light probes for dynamic geometry (stage "probes", `bake/probes.rs`): `None` bakes
    /// none; `Some(None)` a grid at [`kiln_probes::place::auto_spacing`]; `Some(Some(s))` a
    /// grid `s` metres apart. Nodes marked `"kiln_probe": true` add one each.
    pub probes: Option<Option<f32>>,
    /// Light from infinity around the scene (linear radiance by direction): its direct light
    /// (cosine-weighted rays that escape the scene, [`BakeOptions::indirect_samples`] per
    /// texel) goes into the baked layer, and bounces reflect it. `None`: the sky recorded in
    /// the input's `KILN_lightmaps` (re-baking a baked file keeps its sky), else no sky. A
    /// black sky means none.
    pub sky: Option<Sky>,
    /// The most lit lightmap texels the bake may make (about [`BYTES_PER_TEXEL`] of memory
    /// each, [`DEFAULT_MAX_TEXELS`] by default); more is refused with
    /// [`BakeError::ExceedsLimit`] before it is allocated, as are more than [`MAX_PAGES`] pages.
    ///
    /// [`BYTES_PER_TEXEL`]: super::helpers::limits::BYTES_PER_TEXEL
    /// [`MAX_PAGES`]: super::helpers::limits::MAX_PAGES
    /// [`BakeError::ExceedsLimit`]: crate::BakeError::ExceedsLimit
    pub max_texels: u64,
    /// Texels the automatic density ([`BakeOptions::texels_per_unit`] `None`) aims for over
    /// all static surfaces: [`AUTO_TEXELS`], a quarter of it at `--quality draft`.
    pub auto_texels: f32,
    /// Direction pages beside the baked layer (docs/FORMAT.md), so that normal maps show
    /// under baked light: by default where a static surface's material has a normal map.
    pub directional: Directional,
    /// Reflection probes (stage "reflections", `bake/reflections.rs`): when to capture them,
    /// their size and the points asked for (`kiln bake --reflection-probes`).
    pub reflections: Reflections,
}

/// What reflection probes a bake captures.
#[derive(Clone, Debug, PartialEq)]
pub struct Reflections {
    /// When.
    pub mode: Directional,
    /// Texels on a side of each face of level 0 (a power of two).
    pub size: u32,
    /// Points to capture at (`--reflection-probe X,Y,Z`); each must lie inside the static
    /// bounds. With these or nodes marked `"kiln_reflection_probe": true`, those are the
    /// probes; otherwise they are placed automatically.
    pub points: Vec<glam::Vec3>,
}

/// The default face size: 128 texels, a texel 0.7 degrees wide (a 4 m wall seen from 2 m
/// spans about 128 texels, so a mirror shows it about as sharp as a 256-pixel-tall view), and
/// 1.7 MB of RGBM per probe with its mips before PNG.
pub const DEFAULT_REFLECTION_SIZE: u32 = 128;

impl Default for Reflections {
    fn default() -> Self {
        Self { mode: Directional::Auto, size: DEFAULT_REFLECTION_SIZE, points: Vec::new() }
    }
}

/// Whether a bake writes direction pages (`kiln bake --directional`), or captures
/// reflection probes (`--reflection-probes`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Directional {
    /// Where some static surface's material has a normal map (a file without one bakes the
    /// same bytes as without directions).
    #[default]
    Auto,
    /// Always.
    On,
    /// Never.
    Off,
}

/// Presets of the soft light's sampling (`kiln bake --quality`): rays each texel starts with,
/// the most it may take, and the relative error at which it stops; a draft also bakes fewer
/// texels with fewer surface points and emitter samples each (a preview in seconds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quality {
    /// Quick looks: 16 to 64 rays, 10%, at half the automatic density (a quarter of the
    /// texels), one surface point per texel and 8 emitter samples.
    Draft,
    /// 32 to 256 rays, 5%.
    Default,
    /// 64 to 1024 rays, 2%.
    Final,
}

impl Quality {
    /// Rays every texel starts with.
    pub fn min_samples(self) -> u32 {
        match self {
            Quality::Draft => 16,
            Quality::Default => 32,
            Quality::Final => 64,
        }
    }

    /// The most rays a texel may take.
    pub fn max_samples(self) -> u32 {
        match self {
            Quality::Draft => 64,
            Quality::Default => 256,
            Quality::Final => 1024,
        }
    }

    /// The relative standard error a texel stops at.
    pub fn target_error(self) -> f32 {
        match self {
            Quality::Draft => 0.10,
            Quality::Default => 0.05,
            Quality::Final => 0.02,
        }
    }

    /// Whether bounce rays are guided ([`BakeOptions::guided`]): not for drafts, whose first
    /// 16 rays learn too little to guide by and which are for quick looks.
    pub fn guided(self) -> bool {
        self != Quality::Draft
    }

    /// Texels the automatic density aims for ([`BakeOptions::auto_texels`]): a draft bakes a
    /// quarter of them (half the density each way), which is most of its speed; the renderer's
    /// bilinear filter spreads them over the surfaces as it spreads any lightmap.
    pub fn auto_texels(self) -> f32 {
        match self {
            Quality::Draft => AUTO_TEXELS / 4.0,
            _ => AUTO_TEXELS,
        }
    }

    /// Surface points per texel side ([`BakeOptions::supersample`]): one per texel at draft,
    /// whose texels are previews of light, not of where a triangle's edge cuts them.
    pub fn supersample(self) -> u32 {
        match self {
            Quality::Draft => 1,
            _ => 2,
        }
    }

    /// Emitter samples every texel starts with ([`BakeOptions::area_samples`]).
    pub fn area_samples(self) -> u32 {
        match self {
            Quality::Draft => 8,
            _ => 32,
        }
    }

    /// `o` with this preset's sampling, density and surface points.
    pub fn apply(self, o: BakeOptions) -> BakeOptions {
        BakeOptions {
            indirect_samples: self.min_samples(),
            max_indirect_samples: self.max_samples(),
            target_error: self.target_error(),
            guided: self.guided(),
            auto_texels: self.auto_texels(),
            supersample: self.supersample(),
            area_samples: self.area_samples(),
            ..o
        }
    }
}

/// Texels the automatic density aims for over all static surfaces.
pub const AUTO_TEXELS: f32 = 512.0 * 512.0;

/// The default [`BakeOptions::max_texels`]: about 1.5 GB of bake (`bake/helpers/limits.rs`
/// says why).
pub const DEFAULT_MAX_TEXELS: u64 = 1_500_000;

impl Default for BakeOptions {
    fn default() -> Self {
        Self {
            texels_per_unit: None,
            max_page: 1024,
            padding: 2,
            supersample: Quality::Default.supersample(),
            bounces: 3,
            bounce_tail: true,
            indirect_samples: Quality::Default.min_samples(),
            max_indirect_samples: Quality::Default.max_samples(),
            target_error: Quality::Default.target_error(),
            guided: Quality::Default.guided(),
            area_samples: Quality::Default.area_samples(),
            seed: 1,
            light_mode: None,
            indirect_filter: 2,
            world_map: Some((None, 1.0)),
            probes: None,
            sky: None,
            max_texels: DEFAULT_MAX_TEXELS,
            auto_texels: Quality::Default.auto_texels(),
            directional: Directional::Auto,
            reflections: Reflections::default(),
        }
    }
}

/// Where a bake reports progress; `cancelled` lets an interrupt stop it between texels.
pub trait Progress: Sync {
    /// A stage begins: `name` for people, `total` units of work ([`Progress::advance`]).
    fn stage(&self, name: &str, total: u64);
    /// `n` more units of the current stage are done (called from worker threads).
    fn advance(&self, n: u64);
    /// Whether the bake should stop; it then returns [`BakeError::Cancelled`].
    ///
    /// [`BakeError::Cancelled`]: crate::BakeError::Cancelled
    fn cancelled(&self) -> bool {
        false
    }
}

/// Progress that goes nowhere.
pub struct Silent;
impl Progress for Silent {
    fn stage(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
}
