//! The world export, end to end, in stages over one [`BakeCtx`]:
//!
//! 1. [`layout`]: lightmap layouts per mesh, instances packed into power-of-two pages;
//! 2. [`jobs`]: the scene rays see, and texels rasterised to surface points (moved out of
//!    geometry they lie inside);
//! 3. [`direct`]: direct light from every punctual light, from emissive triangles
//!    ([`emitters`]) and from the sky, with ray-cast occlusion ([`surface`]: alpha-masked
//!    cut-outs let light through), into the fully baked layer and one layer per mixed light;
//!    The sky's light, soft as indirect light is, is sampled adaptively ([`sampling`]) and
//!    denoised ([`denoise`]);
//! 4. [`bounce`]: diffuse bounces gathered off the previous bounce's light, sampled
//!    adaptively and denoised the same way; then [`tail`]: the bounces not gathered, as a
//!    geometric series of the last;
//! 5. [`assemble`]: dilation, the world maps ([`world_map`]) and the [`BakeOutput`];
//! 6. [`seams`]: the texels along smooth chart seams stitched, so both sides agree.
//!
//! Everything that draws random numbers keys them by texel and sample, and results are
//! gathered in texel order, so the bytes do not depend on the thread count.

mod assemble;
mod bounce;
mod buried;
mod denoise;
mod direct;
mod emitters;
mod jobs;
mod layout;
mod limits;
mod pages;
mod sampling;
mod seams;
mod sides;
mod surface;
mod tail;
mod world_map;

pub use limits::{BYTES_PER_TEXEL, DEFAULT_MAX_TEXELS, MAX_PAGES};
pub use pages::dilate;

use crate::error::BakeError;
use crate::light::BakeLight;
use crate::output::BakeOutput;
use glam::Vec3;
use kiln_rays::RayScene;
use kiln_scene::{LightMode, Scene, Sky};
use layout::{MeshLayout, Placed};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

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
    /// (`bake/sampling.rs`). Less noise from small bright secondary sources, at a cost in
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
    /// Light from infinity around the scene (linear radiance by direction): its direct light
    /// (cosine-weighted rays that escape the scene, [`BakeOptions::indirect_samples`] per
    /// texel) goes into the baked layer, and bounces reflect it. `None`: the sky recorded in
    /// the input's `KILN_lightmaps` (re-baking a baked file keeps its sky), else no sky. A
    /// black sky means none.
    pub sky: Option<Sky>,
    /// The most lit lightmap texels the bake may make (about [`BYTES_PER_TEXEL`] of memory
    /// each, [`DEFAULT_MAX_TEXELS`] by default); more is refused with
    /// [`BakeError::ExceedsLimit`] before it is allocated, as are more than [`MAX_PAGES`] pages.
    pub max_texels: u64,
}

/// Presets of the soft light's sampling (`kiln bake --quality`): rays each texel starts with,
/// the most it may take, and the relative error at which it stops.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quality {
    /// Quick looks: 16 to 64 rays, 10%.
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

    /// `o` with this preset's sampling.
    pub fn apply(self, o: BakeOptions) -> BakeOptions {
        BakeOptions {
            indirect_samples: self.min_samples(),
            max_indirect_samples: self.max_samples(),
            target_error: self.target_error(),
            guided: self.guided(),
            ..o
        }
    }
}

/// Texels the automatic density aims for over all static surfaces.
pub const AUTO_TEXELS: f32 = 512.0 * 512.0;

impl Default for BakeOptions {
    fn default() -> Self {
        Self {
            texels_per_unit: None,
            max_page: 1024,
            padding: 2,
            supersample: 2,
            bounces: 3,
            bounce_tail: true,
            indirect_samples: Quality::Default.min_samples(),
            max_indirect_samples: Quality::Default.max_samples(),
            target_error: Quality::Default.target_error(),
            guided: Quality::Default.guided(),
            area_samples: 32,
            seed: 1,
            light_mode: None,
            indirect_filter: 2,
            world_map: Some((None, 1.0)),
            sky: None,
            max_texels: DEFAULT_MAX_TEXELS,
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

/// What a bake did, for the summary line.
#[derive(Clone, Debug, Default)]
pub struct BakeStats {
    /// Lightmap texels lit (those some static surface covers).
    pub texels: u64,
    /// Surface points those texels were sampled at.
    pub surface_points: u64,
    /// Rays cast, all stages together.
    pub rays: u64,
    /// Lightmap pages.
    pub pages: usize,
    /// Wall-clock time of the bake.
    pub seconds: f64,
    /// Soft-light rays per texel, on average, of each pass that samples adaptively: the
    /// emitters' samples (when there are emitters; two rays each, a light sample and a
    /// direction), the sky's direct light (when there is a sky), then each bounce.
    pub soft_samples: Vec<(String, f64)>,
    /// Wall-clock seconds of each stage, in order.
    pub stage_seconds: Vec<(String, f64)>,
    /// The ray caster that cast them: `"embree"` or `"kiln"` (see `kiln_rays::Caster`).
    pub caster: &'static str,
}

/// A finished bake: what to write ([`crate::output::write_baked_glb`]) and how it went.
pub struct Baked {
    /// Layers, world maps, UVs and placements, ready for the writer.
    pub output: BakeOutput,
    /// Counts and time.
    pub stats: BakeStats,
    /// Per page, what `kiln bake --report` draws.
    pub pages: Vec<PageReport>,
}

/// One page as the bake saw it, for pictures of the bake.
#[derive(Clone, Debug, Default)]
pub struct PageReport {
    /// Texels across.
    pub width: u32,
    /// Texels down.
    pub height: u32,
    /// Texels some static surface covers (the rest is padding and free space).
    pub covered: Vec<bool>,
    /// Covered texels some of whose surface points lay inside geometry and were moved out,
    /// or whose surface lies inside a closed solid.
    pub inside: Vec<bool>,
    /// The world size of a covered texel's side (0 elsewhere), from its neighbours on the
    /// same surface.
    pub texel_size: Vec<f32>,
}

/// Per page, linear RGB per texel (row-major, row 0 at the top).
type Pages = Vec<Vec<Vec3>>;

/// The lightmap layers while they are built: E/pi per page and texel.
struct Lighting {
    /// Fully baked lights, emitters and every bounce.
    baked: Pages,
    /// One per light in [`BakeCtx::lights`] order: its direct light (zero unless mixed).
    lights: Vec<Pages>,
    /// Texels some surface covers (the rest are filled by dilation).
    covered: Vec<Vec<bool>>,
    /// The light the next bounce reflects: all direct light at first, then the last bounce.
    bounce_source: Pages,
}

/// What the stages after the layout share: the inputs, the atlas, the scene rays see, the
/// lights, and the counters every thread adds to.
struct BakeCtx<'a> {
    scene: &'a Scene,
    o: &'a BakeOptions,
    progress: &'a dyn Progress,
    /// Lightmap texels per unit (metre), before each mesh's instance scale.
    texels_per_unit: f32,
    /// Per mesh index: its layout.
    layouts: BTreeMap<usize, MeshLayout>,
    /// Every static instance on its page, in instance order.
    placed: Vec<Placed>,
    /// Page sizes (width, height) in texels.
    page_sizes: Vec<(u32, u32)>,
    /// The static geometry with the layouts' primitives (same triangles, same order).
    ray_scene: Scene,
    /// `ray_scene` for ray casts; back faces are hit too. Cast through [`BakeCtx::occluded`],
    /// [`BakeCtx::transmittance`] and [`BakeCtx::intersect`], which let light through
    /// alpha-masked cut-outs and, the last two, through blended surfaces.
    rs: RayScene,
    /// The alpha-masked and blended triangles of `ray_scene`.
    see_through: surface::SeeThrough,
    /// How far rays start off a surface: a fixed fraction of the scene's size.
    eps: f32,
    /// The baked and mixed lights.
    lights: Vec<BakeLight>,
    /// The sky, if one lights the scene (never black).
    sky: Option<Sky>,
    rays: AtomicU64,
    cancelled: AtomicBool,
}

impl<'a> BakeCtx<'a> {
    fn new(scene: &'a Scene, o: &'a BakeOptions, progress: &'a dyn Progress, dynamic: &[bool], atlas: layout::Atlas) -> Self {
        let ray_scene = jobs::ray_scene(scene, dynamic, &atlas.layouts);
        let mut rs = RayScene::new(&ray_scene);
        rs.cull_single_sided_back_faces = false;
        let eps = 1e-4 * ray_scene.bounds().radius().max(1e-3);
        let see_through = surface::SeeThrough::new(&ray_scene);
        let lights = BakeLight::all(scene, o.light_mode).into_iter().filter(|l| l.mode != LightMode::Dynamic).collect();
        let sky = o.sky.or_else(|| scene.baked.as_ref().and_then(|b| b.sky)).filter(|s| !s.is_black());
        Self {
            scene,
            o,
            progress,
            texels_per_unit: atlas.texels_per_unit,
            layouts: atlas.layouts,
            placed: atlas.placed,
            page_sizes: atlas.page_sizes,
            ray_scene,
            rs,
            see_through,
            eps,
            lights,
            sky,
            rays: AtomicU64::new(0),
            cancelled: AtomicBool::new(false),
        }
    }

    /// Whether a texel's work should be skipped: the caller asked to stop (now or before).
    fn stopping(&self) -> bool {
        if self.cancelled.load(Ordering::Relaxed) || self.progress.cancelled() {
            self.cancelled.store(true, Ordering::Relaxed);
            return true;
        }
        false
    }

    /// After a parallel stage: [`BakeError::Cancelled`] if any texel was skipped.
    fn check_cancelled(&self) -> Result<(), BakeError> {
        if self.cancelled.load(Ordering::Relaxed) {
            return Err(BakeError::Cancelled);
        }
        Ok(())
    }

    /// Adds to the ray count (count per texel, not per ray: one shared atomic per ray would
    /// serialise the threads).
    fn count_rays(&self, n: u64) {
        self.rays.fetch_add(n, Ordering::Relaxed);
    }

    /// Whether any surface lies on the ray within `(0, t_max)` (alpha-masked ones where they
    /// are cut out do not; blended ones do): what separates two texels.
    fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        if !self.see_through.any() {
            return self.rs.occluded(origin, dir, t_max);
        }
        self.rs.occluded_where(origin, dir, t_max, |id, w| !self.see_through.passes(&self.ray_scene, id, w))
    }

    /// The share of light that gets through along the ray within `(0, t_max)`: 0 past
    /// anything opaque, else the product of 1 - alpha of the blended surfaces it crosses, 1
    /// through cut-outs. Each crossing counts once: a ray through the edge two triangles
    /// share meets both, at one distance.
    fn transmittance(&self, origin: Vec3, dir: Vec3, t_max: f32) -> f32 {
        if !self.see_through.any_blended() {
            return if self.occluded(origin, dir, t_max) { 0.0 } else { 1.0 };
        }
        let through = std::cell::Cell::new(1.0f32);
        let crossed = std::cell::RefCell::new(([0f32; 16], 0usize));
        let blocked = self.rs.occluded_where(origin, dir, t_max, |id, w| {
            let t = self.see_through.transmits(&self.ray_scene, id, w);
            if t <= 0.0 || t >= 1.0 {
                return t <= 0.0;
            }
            let p = self.rs.triangle(id).positions;
            let at = (p[0] * w.x + p[1] * w.y + p[2] * w.z - origin).dot(dir);
            let (seen, n) = &mut *crossed.borrow_mut();
            if seen[..*n].iter().any(|s| (s - at).abs() < 4.0 * self.eps) {
                return false;
            }
            if *n < seen.len() {
                seen[*n] = at;
                *n += 1;
            }
            through.set(through.get() * t);
            through.get() < 1e-4
        });
        if blocked {
            0.0
        } else {
            through.get()
        }
    }

    /// The nearest surface that stops the ray within `[t_min, t_max]`: alpha-masked ones
    /// let it through where they are cut out, blended ones with a probability of their
    /// transparency, 1 - alpha (decided by a hash of the ray and the triangle, so the bake
    /// stays deterministic). Averaged over a texel's rays, a blended surface reflects the
    /// share alpha of what reaches it and passes the rest.
    fn intersect(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<kiln_rays::Hit> {
        if !self.see_through.any() {
            return self.rs.intersect(origin, dir, t_min, t_max);
        }
        self.rs.intersect_where(origin, dir, t_min, t_max, |id, w| self.stops(origin, dir, id, w))
    }

    /// [`BakeCtx::intersect`] without the shading (`kiln_rays::RayScene::nearest`).
    fn nearest(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<kiln_rays::NearHit> {
        if !self.see_through.any() {
            return self.rs.nearest(origin, dir, t_min, t_max);
        }
        self.rs.nearest_where(origin, dir, t_min, t_max, |id, w| self.stops(origin, dir, id, w))
    }

    /// Does triangle `id`, at weights `w`, stop the ray from `origin` along `dir`? The rule
    /// [`BakeCtx::intersect`] states.
    fn stops(&self, origin: Vec3, dir: Vec3, id: u32, w: Vec3) -> bool {
        let t = self.see_through.transmits(&self.ray_scene, id, w);
        if t <= 0.0 || t >= 1.0 {
            return t <= 0.0;
        }
        let key =
            [origin.x, origin.y, origin.z, dir.x, dir.y, dir.z].iter().fold(id as u64, |h, c| crate::rng::mix64(h ^ c.to_bits() as u64));
        let u = (key >> 40) as f32 * (1.0 / (1u64 << 24) as f32);
        u >= t
    }

    /// The index of texel `(x, y)` in its page.
    fn texel_index(&self, page: usize, x: u32, y: u32) -> usize {
        (y * self.page_sizes[page].0 + x) as usize
    }
}

/// Bakes `scene`'s static geometry as `o` asks, reporting to `progress`.
///
/// Fails when nothing is static, when a mesh or the atlas does not fit the pages, or when
/// `progress` cancels.
pub fn bake(scene: &Scene, o: &BakeOptions, progress: &dyn Progress) -> Result<Baked, BakeError> {
    let started = std::time::Instant::now();
    let dynamic = scene.dynamic_nodes();
    let statics: Vec<_> = scene.mesh_instances().into_iter().filter(|i| !dynamic[i.node]).collect();
    if statics.is_empty() {
        return Err(BakeError::NoStaticGeometry);
    }
    let mut stage_seconds = Vec::new();
    let mut clock = std::time::Instant::now();
    let mut lap = |name: &str| {
        stage_seconds.push((name.to_string(), clock.elapsed().as_secs_f64()));
        clock = std::time::Instant::now();
    };
    let atlas = layout::lay_out(scene, &statics, o, progress)?;
    lap("layout");
    let ctx = BakeCtx::new(scene, o, progress, &dynamic, atlas);
    let jobs = jobs::texel_jobs(&ctx);
    lap("texels");
    // The denoiser's guides; adaptive sampling pools variance over their first two levels.
    // Soft light: the bounces, the sky and emissive surfaces.
    let emitters = emitters::Emitters::new(&ctx.ray_scene);
    let soft = o.bounces > 0 || ctx.sky.is_some() || !emitters.area.is_empty();
    let adaptive = sampling::Budget::of(o).adaptive();
    let guides = (soft && (o.indirect_filter > 0 || adaptive)).then(|| {
        progress.stage("denoiser guides", 1);
        let g = denoise::Guides::new(&ctx, &jobs, o.indirect_filter.clamp(2, 8));
        progress.advance(1);
        g
    });
    lap("denoiser guides");
    let (mut lighting, sky_samples, emitter_samples) = direct::direct_light(&ctx, &jobs, &emitters, guides.as_ref())?;
    lap("direct light");
    let before_bounces = tail::total(&ctx, &jobs, &lighting.baked);
    let bounce_samples = bounce::bounces(&ctx, &jobs, guides.as_ref(), &mut lighting)?;
    tail::add_remaining_bounces(&ctx, &jobs, &mut lighting, before_bounces);
    lap("bounces");
    let mut baked = assemble::assemble(&ctx, &jobs, lighting, started);
    baked.pages = page_reports(&ctx, &jobs, guides.as_ref());
    seams::stitch(&ctx, &mut baked.output.layers);
    lap("assemble");
    let mut soft = Vec::new();
    if !emitters.area.is_empty() {
        soft.push(("emitter samples".to_string(), emitter_samples));
    }
    if ctx.sky.is_some() {
        soft.push(("skylight".to_string(), sky_samples));
    }
    soft.extend(bounce_samples.into_iter().enumerate().map(|(i, s)| (format!("bounce {}", i + 1), s)));
    baked.stats.soft_samples = soft;
    baked.stats.stage_seconds = stage_seconds;
    baked.stats.seconds = started.elapsed().as_secs_f64();
    Ok(baked)
}

/// What `--report` draws of each page: coverage, texels found inside geometry, texel sizes.
fn page_reports(ctx: &BakeCtx, jobs: &[jobs::TexelJob], guides: Option<&denoise::Guides>) -> Vec<PageReport> {
    let mut pages: Vec<PageReport> = ctx
        .page_sizes
        .iter()
        .map(|&(w, h)| {
            let n = (w * h) as usize;
            PageReport { width: w, height: h, covered: vec![false; n], inside: vec![false; n], texel_size: vec![0.0; n] }
        })
        .collect();
    let sizes = match guides {
        Some(g) => g.texel_sizes().to_vec(),
        None => vec![1.0 / ctx.texels_per_unit; jobs.len()],
    };
    for (j, size) in jobs.iter().zip(sizes) {
        let page = &mut pages[j.page];
        let i = (j.y * page.width + j.x) as usize;
        page.covered[i] = true;
        page.inside[i] = j.pushed || j.buried;
        page.texel_size[i] = size;
    }
    pages
}
