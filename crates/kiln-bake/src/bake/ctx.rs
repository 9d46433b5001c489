//! What the stages share. The layout stage makes an [`Atlas`] (a [`MeshLayout`] per mesh,
//! each static instance [`Placed`] on a page); [`BakeCtx`] holds it for every later stage,
//! with the inputs, the scene rays see (and how rays cross alpha-masked and blended
//! surfaces), the lights and the counters every thread adds to. The texels stage makes the
//! [`TexelJob`]s every later stage works through, in one fixed order; the light stages fill
//! [`Lighting`], which the assemble stage turns into the output.

use super::helpers::sides::Sides;
use super::helpers::surface::SeeThrough;
use super::helpers::work::Work;
use super::options::{BakeOptions, Progress};
use crate::error::BakeError;
use crate::light::BakeLight;
use crate::raster::TexelSamples;
use glam::{Mat4, Vec3};
use kiln_rays::RayScene;
use kiln_scene::{LightMode, Primitive, Scene, Sky};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// A mesh's lightmap layout: its primitives with TEXCOORD_1 in one shared rectangle.
pub(super) struct MeshLayout {
    /// The mesh's primitives with TEXCOORD_1; a double-sided one with open pieces has their
    /// back twins after its own triangles ([`super::helpers::sides`]).
    pub primitives: Vec<Primitive>,
    /// Which primitives have back twins.
    pub sides: Sides,
    pub width: u32,
    pub height: u32,
    pub texels: TexelSamples,
}

/// A lightmapped instance placed in the atlas.
#[derive(Clone, Copy)]
pub(super) struct Placed {
    pub node: usize,
    pub mesh: usize,
    pub world: Mat4,
    pub page: usize,
    /// Top-left texel of its layout on the page.
    pub x: u32,
    pub y: u32,
}

/// What the layout stage hands on.
pub(super) struct Atlas {
    pub texels_per_unit: f32,
    pub layouts: BTreeMap<usize, MeshLayout>,
    pub placed: Vec<Placed>,
    pub page_sizes: Vec<(u32, u32)>,
}

/// One texel to light: its atlas position and its surface points in world space.
pub(super) struct TexelJob {
    pub page: usize,
    pub x: u32,
    pub y: u32,
    /// (position, unit normal, weight); the weights sum to 1.
    pub points: Vec<(Vec3, Vec3, f32)>,
    /// In a directional bake, where a point's material has a normal map, each point's mapped
    /// normal ([`super::helpers::bumps`]); `None` where none has one.
    pub bumps: Option<Vec<super::helpers::bumps::Bump>>,
    /// Whether some of its points lay inside geometry and were moved out.
    pub pushed: bool,
    /// Whether its surface lies inside a closed solid (marked by the stage [`super::buried`]):
    /// it takes its light from the nearest texel that does not.
    pub buried: bool,
}

/// The plain bake's [`Work`]: every loop over every texel, here.
static WHOLE: Work<'static> = Work::whole();

/// The scene rays see: static geometry only, with the layouts' primitives (the same
/// triangles as the scene's, so the hits name layout primitives), back twins left out: rays
/// meet the double-sided original from either side.
fn ray_scene(scene: &Scene, dynamic: &[bool], layouts: &BTreeMap<usize, MeshLayout>) -> Scene {
    let mut ray_scene = scene.clone();
    for (n, node) in ray_scene.nodes.iter_mut().enumerate() {
        if dynamic[n] {
            node.mesh = None;
        }
    }
    for (&mesh, l) in layouts {
        ray_scene.meshes[mesh].primitives = l
            .primitives
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let mut p = p.clone();
                p.indices.truncate(3 * l.sides.front_triangles(i, p.triangle_count()));
                p
            })
            .collect();
    }
    ray_scene
}

/// Per page, linear RGB per texel (row-major, row 0 at the top).
pub(super) type Pages = Vec<Vec<Vec3>>;

/// The lightmap layers while they are built: E/pi per page and texel.
pub(super) struct Lighting {
    /// Fully baked lights, emitters and every bounce.
    pub baked: Pages,
    /// With direction pages: the baked punctual lights' irradiance vector per texel (E/pi
    /// on a plane facing each light, by luminance, times its direction, summed).
    pub direction: Option<Pages>,
    /// With direction pages: the soft light's gradient deviation per texel (zero where no
    /// point has a normal map; `super::soft`), filled after the bounces.
    pub soft_direction: Option<Pages>,
    /// One per light in [`BakeCtx::lights`] order: its direct light (zero unless mixed).
    pub lights: Vec<Pages>,
    /// Texels some surface covers (the rest are filled by dilation).
    pub covered: Vec<Vec<bool>>,
    /// The light the next bounce reflects: all direct light at first, then the last bounce.
    pub bounce_source: Pages,
}

/// What the stages after the layout share: the inputs, the atlas, the scene rays see, the
/// lights, and the counters every thread adds to.
pub(super) struct BakeCtx<'a> {
    pub scene: &'a Scene,
    pub o: &'a BakeOptions,
    pub progress: &'a dyn Progress,
    /// Lightmap texels per unit (metre), before each mesh's instance scale.
    pub texels_per_unit: f32,
    /// Per mesh index: its layout.
    pub layouts: BTreeMap<usize, MeshLayout>,
    /// Every static instance on its page, in instance order.
    pub placed: Vec<Placed>,
    /// Page sizes (width, height) in texels.
    pub page_sizes: Vec<(u32, u32)>,
    /// The static geometry with the layouts' primitives (same triangles, same order).
    pub ray_scene: Scene,
    /// `ray_scene` for ray casts; back faces are hit too. Cast through [`BakeCtx::occluded`],
    /// [`BakeCtx::transmittance`] and [`BakeCtx::intersect`], which let light through
    /// alpha-masked cut-outs and, the last two, through blended surfaces.
    pub rs: RayScene,
    /// The alpha-masked and blended triangles of `ray_scene`.
    pub see_through: SeeThrough,
    /// How far rays start off a surface: a fixed fraction of the scene's size.
    pub eps: f32,
    /// The baked and mixed lights.
    pub lights: Vec<BakeLight>,
    /// The sky, if one lights the scene (never black).
    pub sky: Option<Sky>,
    pub rays: AtomicU64,
    /// How the per-texel loops run: every texel here, or one round of a sharded bake.
    pub work: &'a Work<'a>,
    /// Whether the bake makes direction pages ([`BakeOptions::directional`], resolved).
    pub directional: bool,
    cancelled: AtomicBool,
}

impl<'a> BakeCtx<'a> {
    pub fn new(scene: &'a Scene, o: &'a BakeOptions, progress: &'a dyn Progress, dynamic: &[bool], atlas: Atlas) -> Self {
        let ray_scene = ray_scene(scene, dynamic, &atlas.layouts);
        let mut rs = RayScene::new(&ray_scene);
        rs.cull_single_sided_back_faces = false;
        let eps = 1e-4 * ray_scene.bounds().radius().max(1e-3);
        let see_through = SeeThrough::new(&ray_scene);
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
            work: &WHOLE,
            directional: false,
            cancelled: AtomicBool::new(false),
        }
    }

    /// Whether a texel's work should be skipped: the caller asked to stop (now or before).
    pub fn stopping(&self) -> bool {
        if self.cancelled.load(Ordering::Relaxed) || self.progress.cancelled() {
            self.cancelled.store(true, Ordering::Relaxed);
            return true;
        }
        false
    }

    /// After a parallel stage: [`BakeError::Cancelled`] if any texel was skipped.
    pub fn check_cancelled(&self) -> Result<(), BakeError> {
        if self.cancelled.load(Ordering::Relaxed) {
            return Err(BakeError::Cancelled);
        }
        Ok(())
    }

    /// Adds to the ray count (count per texel, not per ray: one shared atomic per ray would
    /// serialise the threads).
    pub fn count_rays(&self, n: u64) {
        self.rays.fetch_add(n, Ordering::Relaxed);
    }

    /// Whether any surface lies on the ray within `(0, t_max)` (alpha-masked ones where they
    /// are cut out do not; blended ones do): what separates two texels.
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        if !self.see_through.any() {
            return self.rs.occluded(origin, dir, t_max);
        }
        self.rs.occluded_where(origin, dir, t_max, |id, w| !self.see_through.passes(&self.ray_scene, id, w))
    }

    /// The share of light that gets through along the ray within `(0, t_max)`: 0 past
    /// anything opaque, else the product of 1 - alpha of the blended surfaces it crosses, 1
    /// through cut-outs. Each crossing counts once: a ray through the edge two triangles
    /// share meets both, at one distance.
    pub fn transmittance(&self, origin: Vec3, dir: Vec3, t_max: f32) -> f32 {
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
    pub fn intersect(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<kiln_rays::Hit> {
        if !self.see_through.any() {
            return self.rs.intersect(origin, dir, t_min, t_max);
        }
        self.rs.intersect_where(origin, dir, t_min, t_max, |id, w| self.stops(origin, dir, id, w))
    }

    /// [`BakeCtx::intersect`] without the shading (`kiln_rays::RayScene::nearest`).
    pub fn nearest(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<kiln_rays::NearHit> {
        if !self.see_through.any() {
            return self.rs.nearest(origin, dir, t_min, t_max);
        }
        self.rs.nearest_where(origin, dir, t_min, t_max, |id, w| self.stops(origin, dir, id, w))
    }

    /// Does triangle `id`, at weights `w`, stop the ray from `origin` along `dir`? The rule
    /// [`BakeCtx::intersect`] states.
    pub fn stops(&self, origin: Vec3, dir: Vec3, id: u32, w: Vec3) -> bool {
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
    pub fn texel_index(&self, page: usize, x: u32, y: u32) -> usize {
        (y * self.page_sizes[page].0 + x) as usize
    }
}
