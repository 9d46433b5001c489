//! The frame context: everything the frame's steps read, built once per frame before any GL
//! call (scene, GPU scene, settings, per-frame constants, draw lists, lights).

use crate::draws::{scene_depth_range, Draw, DrawLists};
use crate::gpu_scene::GpuScene;
use crate::lights::{frame_lights, to_rect, to_scissor, FrameLight};
use crate::passes::shadow_volume::EXTRUSION_MARGIN;
use crate::settings::{Casters, DynamicLighting, Fog, FrameSettings, ToneMap, View};
use crate::RenderError;
use glam::{Mat4, Vec3};
use kiln_gl::Rect;
use kiln_scene::{Aabb, Projection, Scene};
use kiln_shadow::Sphere;

/// Per-frame constants every surface pass sets.
#[derive(Clone, Copy, Debug)]
pub struct PassConstants {
    /// World to clip space.
    pub view_proj: Mat4,
    /// The eye in world space.
    pub eye: Vec3,
    /// The view axis (unit, world space).
    pub axis: Vec3,
    /// The depth view's near and far distances.
    pub depth_range: (f32, f32),
    /// Linear multiplier 2^EV.
    pub exposure: f32,
    /// The tone curve (none in the views that show linear light).
    pub tone_map: ToneMap,
    /// Fog, or none.
    pub fog: Option<Fog>,
    /// Constant ambient (zero in a baked frame: indirect light is in the bake).
    pub ambient: Vec3,
    /// 1 when the scene has no lights at all (the final view then uses a headlight).
    pub headlight: f32,
    /// How a baked file's dynamic geometry is lit.
    pub dynamic_lighting: DynamicLighting,
}

/// Which of the frame's draws a step draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawSet {
    /// Opaque and alpha-tested draws.
    Opaque,
    /// Opaque draws of static geometry (lightmapped in a baked file).
    OpaqueStatic,
    /// Opaque draws of dynamic geometry (skinned, animated, marked).
    OpaqueDynamic,
    /// Blended draws, back to front.
    Blended,
}

/// What the steps of one frame read.
pub struct FrameCtx<'a> {
    /// The scene as posed for this frame.
    pub scene: &'a Scene,
    /// Its GPU resources.
    pub gpu: &'a GpuScene,
    /// What the frame was asked to do.
    pub settings: &'a FrameSettings,
    /// Per-frame shader constants.
    pub constants: PassConstants,
    /// The draws, sorted.
    pub draws: DrawLists<'a>,
    /// The lights, in `--light N` order.
    pub lights: Vec<FrameLight>,
    /// The final view of a baked file, lit from its lightmaps.
    pub baked: bool,
    /// The bounds of the opaque surfaces drawn (posed): every surface a shadow can fall on.
    pub surfaces: Aabb,
}

impl<'a> FrameCtx<'a> {
    /// Checks the settings against the scene and gathers what the frame needs.
    pub fn new(scene: &'a Scene, gpu: &'a GpuScene, settings: &'a FrameSettings) -> Result<Self, RenderError> {
        let lights = frame_lights(scene, settings);
        if settings.view.needs_light() {
            match settings.light {
                Some(n) if n < lights.len() => {}
                Some(light) => return Err(RenderError::NoSuchLight { light, count: lights.len() }),
                None => return Err(RenderError::ViewNeedsLight(settings.view)),
            }
        }
        if settings.view == View::Lightmap && gpu.lightmaps.is_none() {
            return Err(RenderError::ViewNeedsBake);
        }
        let baked = settings.view == View::Final && gpu.lightmaps.is_some() && settings.use_bake;
        let camera = &settings.camera;
        let (eye, axis) = (camera.eye(), camera.forward());
        let depth_range = match (settings.view, settings.depth_range) {
            (_, Some(r)) => r,
            // Only the depth view needs the range; posed bounds cost a CPU skinning pass.
            (View::Depth, None) => scene_depth_range(scene, eye, axis, camera.projection.near()),
            _ => (0.0, 1.0),
        };
        let constants = PassConstants {
            view_proj: camera.projection.matrix(settings.width as f32 / settings.height as f32) * camera.view,
            eye,
            axis,
            depth_range,
            exposure: 2f32.powf(settings.exposure_ev),
            tone_map: if settings.view.shows_picture() { settings.tone_map } else { ToneMap::None },
            fog: settings.fog,
            ambient: if baked { Vec3::ZERO } else { settings.ambient },
            headlight: if lights.is_empty() { 1.0 } else { 0.0 },
            dynamic_lighting: settings.dynamic_lighting,
        };
        let draws = DrawLists::collect(scene, gpu, settings.view, eye, axis);
        let surfaces = draws.opaque.iter().fold(Aabb::EMPTY, |b, d| b.union(&d.bounds));
        Ok(Self { scene, gpu, settings, constants, draws, lights, baked, surfaces })
    }

    /// The draws of one set.
    pub fn draws(&self, set: DrawSet) -> Vec<&Draw<'a>> {
        let opaque = self.draws.opaque.iter();
        match set {
            DrawSet::Opaque => opaque.collect(),
            DrawSet::OpaqueStatic => opaque.filter(|d| !d.dynamic).collect(),
            DrawSet::OpaqueDynamic => opaque.filter(|d| d.dynamic).collect(),
            DrawSet::Blended => self.draws.blended.iter().collect(),
        }
    }

    /// Does this draw cast a volume for light `light` among `casters`?
    pub fn casts(&self, casters: Casters, light: usize, d: &Draw) -> bool {
        (casters == Casters::All || d.dynamic) && self.lights[light].reaches(&d.sphere)
    }

    /// Does any opaque draw cast a volume for light `light` among `casters` whose shadow can
    /// reach the screen? (While scissoring; without, any caster in the light's reach counts.)
    pub fn any_caster(&self, casters: Casters, light: usize) -> bool {
        let seen = |d: &Draw| !self.settings.scissor || self.caster_rect(light, d).is_some();
        self.draws.opaque.iter().any(|d| self.casts(casters, light, d) && seen(d))
    }

    /// The screen rectangle where light `light`'s volumes from `casters` can shadow the
    /// scene, inside the light's own rectangle; `None` where they shadow nothing on screen.
    pub fn volume_rect(&self, light: usize, casters: Casters) -> Option<Rect> {
        let spheres: Vec<(Vec3, f32, f32)> = self
            .draws
            .opaque
            .iter()
            .filter(|d| self.casts(casters, light, d))
            .map(|d| (d.sphere.center, d.sphere.radius, self.caster_extent(light, d)))
            .collect();
        self.shadow_rect(light, &spheres)
    }

    /// The screen rectangle where one caster's shadow from light `light` can fall, inside the
    /// light's own rectangle; `None` where it falls nowhere on screen.
    pub fn caster_rect(&self, light: usize, d: &Draw) -> Option<Rect> {
        self.shadow_rect(light, &[(d.sphere.center, d.sphere.radius, self.caster_extent(light, d))])
    }

    /// Where one caster's volume from light `light` ends, margin included: from the light for
    /// a point or spot light, from each caster vertex for a directional one; infinite for a
    /// volume to infinity. The nearer of [`FrameCtx::volume_extent`] and the distance at which
    /// the caster's last shadow ray leaves the box of the light's receivers
    /// ([`kiln_shadow::caster_extent`], the box [`FrameCtx::volume_box`]). The volume shader
    /// ends each vertex nearer still where [`FrameCtx::volume_box_on`].
    pub fn caster_extent(&self, light: usize, d: &Draw) -> f32 {
        let l = &self.lights[light];
        let (lo, hi) = self.volume_box();
        let own = match self.settings.caster_extents {
            true => kiln_shadow::caster_extent(l.world, d.sphere.center, d.sphere.radius, lo, hi),
            false => None,
        };
        let own = own.unwrap_or(f32::INFINITY);
        own.min(self.volume_extent(light)) * EXTRUSION_MARGIN
    }

    /// The box every volume's counts must be exact in: the opaque surfaces drawn and the eye
    /// (its near-plane sphere). Z-pass leaves out the volume's caps, right while the segment
    /// from the eye to every surface stays inside the box, which the caps lie outside.
    pub fn volume_box(&self) -> (Vec3, Vec3) {
        let eye = self.eye_sphere();
        (self.surfaces.min.min(eye.center - eye.radius), self.surfaces.max.max(eye.center + eye.radius))
    }

    /// Does light `light`'s volumes end vertex by vertex inside [`FrameCtx::volume_box`]
    /// (the volume shader's `u_boxOn`)? For per-caster extents, a directional light, or a
    /// point or spot light inside the box.
    pub fn volume_box_on(&self, light: usize) -> bool {
        let l = self.lights[light].world;
        let (lo, hi) = self.volume_box();
        let at = l.truncate();
        self.settings.caster_extents && (l.w == 0.0 || (at.cmpge(lo).all() && at.cmple(hi).all()))
    }

    fn shadow_rect(&self, light: usize, spheres: &[(Vec3, f32, f32)]) -> Option<Rect> {
        let l = &self.lights[light];
        let (w, h) = (self.settings.width, self.settings.height);
        let tight = kiln_shadow::shadow_scissor(&self.constants.view_proj, l.world, spheres, self.receivers(light), w, h)?;
        kiln_shadow::intersect(tight, to_scissor(l.scissor?)).map(to_rect)
    }

    /// The box that can receive light `light`'s shadows: the opaque surfaces drawn, cut to
    /// the box around the light's reach (nothing past it is lit by the light).
    pub fn receivers(&self, light: usize) -> (Vec3, Vec3) {
        let b = self.surfaces;
        let l = &self.lights[light];
        if l.world.w == 0.0 || !l.reach.is_finite() {
            return (b.min, b.max);
        }
        let (c, r) = (l.world.truncate(), Vec3::splat(l.reach));
        let (lo, hi) = (b.min.max(c - r), b.max.min(c + r));
        // A light whose reach misses the scene's box still needs a valid (empty-ish) box.
        (lo.min(hi), hi)
    }

    /// How far from point or spot light `light` its volumes must reach; infinite for a
    /// directional light. No surface drawn lies farther from the light than the far side of
    /// its bounding sphere, and the eye lies inside the same ball: a volume ending there
    /// (closed there for z-fail) counts every visible surface as the infinite one would, since
    /// the segment from the eye to any surface point stays in the ball. Nothing past the
    /// light's reach is lit by it either. Shorter volumes cover fewer pixels and are clipped
    /// less.
    pub fn volume_extent(&self, light: usize) -> f32 {
        let l = &self.lights[light];
        if l.world.w == 0.0 {
            return f32::INFINITY;
        }
        let at = l.world.truncate();
        let eye = self.eye_sphere();
        let farthest = self
            .draws
            .opaque
            .iter()
            .chain(&self.draws.blended)
            .map(|d| d.sphere)
            .chain(std::iter::once(eye))
            .map(|s| (s.center - at).length() + s.radius)
            .fold(0.0f32, f32::max);
        farthest.min(l.reach)
    }

    /// The eye and the near-plane rectangle around it, for the z-fail test.
    pub fn eye_sphere(&self) -> Sphere {
        let s = self.settings;
        let aspect = s.width as f32 / s.height as f32;
        let radius = match s.camera.projection {
            Projection::Perspective { fov_y, near } => {
                let h = near * (fov_y * 0.5).tan();
                (near * near + h * h * (1.0 + aspect * aspect)).sqrt()
            }
            Projection::Orthographic { ymag, near, .. } => (near * near + ymag * ymag * (1.0 + aspect * aspect)).sqrt(),
        };
        Sphere { center: s.camera.eye(), radius: radius * 1.01 }
    }
}
