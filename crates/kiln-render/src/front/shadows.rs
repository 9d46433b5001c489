//! The frame's shadow volumes, decided before any GL call: once per light and frame, which
//! opaque draws cast, each caster's screen rectangle, how far its volume reaches, z-pass or
//! z-fail, and its silhouette (from the caster mesh, morphed and skinned on the CPU where the
//! draw is). The shadow-volume pass only uploads and draws what [`VolumeSet`] holds.
//!
//! The geometry is kiln-shadow's: light and shadow scissors, per-caster extents, the eye-in-
//! shadow tests and the silhouette extraction. What this module adds is the frame's view of
//! them: the box every count must be exact in (the surfaces drawn and the eye) and the rules
//! that tie a light, its casters and the scissor together.

use super::ctx::FrameCtx;
use super::draws::Draw;
use super::lights::{to_rect, to_scissor};
use crate::settings::{Casters, SHADOW_PROXY_ERROR};
use glam::{Mat4, Vec3, Vec4};
use kiln_gl::{Compare, Cull, DepthState, Rect, RenderState, StencilOp, StencilOps, StencilState};
use kiln_scene::{Projection, Scene};
use kiln_shadow::frame::{eye_sphere, VolumeFrame, VolumeLight, VolumeRules};
use kiln_shadow::{CasterMesh, Sphere};
use std::collections::HashMap;

/// How the stencil counts a volume.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Counting {
    /// Front faces increment, back faces decrement where the depth test passes.
    ZPass,
    /// Back faces increment, front faces decrement where it fails (Carmack's reverse);
    /// needs caps, right with the eye inside a volume.
    ZFail,
}

impl Counting {
    /// The counting state: colour and depth writes off, depth test LESS (the caps of a
    /// caster coincide with its surface and must count as behind it), no culling, and the
    /// two faces' operations set separately in one pass.
    pub fn state(self, scissor: Option<Rect>) -> RenderState {
        let (keep, incr, decr) = (StencilOp::Keep, StencilOp::IncrWrap, StencilOp::DecrWrap);
        let (front, back) = match self {
            Counting::ZPass => (
                StencilOps { stencil_fail: keep, depth_fail: keep, pass: incr },
                StencilOps { stencil_fail: keep, depth_fail: keep, pass: decr },
            ),
            Counting::ZFail => (
                StencilOps { stencil_fail: keep, depth_fail: decr, pass: keep },
                StencilOps { stencil_fail: keep, depth_fail: incr, pass: keep },
            ),
        };
        RenderState {
            depth: DepthState { test: Some(Compare::Less), write: false },
            stencil: Some(StencilState { compare: Compare::Always, reference: 0, front, back }),
            cull: Cull::Off,
            color_write: false,
            scissor,
            ..RenderState::OPAQUE
        }
    }
}

/// Which caster mesh a volume comes from: (the instance's node for skinned and morphed
/// casters, whose pose is their own; mesh; primitive; from the simplified proxy).
pub type CasterKey = (Option<usize>, usize, usize, bool);

/// The CPU side of the scene's shadow casters, kept across frames: each mesh's adjacency
/// (built on first use; proxies are simplified once) and, for skinned and morphed casters,
/// this frame's pose (morph deltas, then joints). A version counts each new pose, so the back end re-uploads positions only then.
pub struct CasterMeshes {
    /// 32-bit indices are available (else a caster needs fewer than 32,768 vertices).
    wide_indices: bool,
    meshes: HashMap<CasterKey, CasterEntry>,
    frame: u64,
}

struct CasterEntry {
    /// `None`: cannot be indexed on this GPU.
    mesh: Option<CasterMesh>,
    /// The frame whose pose a skinned caster holds.
    posed_in_frame: u64,
    version: u64,
}

impl CasterMeshes {
    /// An empty cache for a GPU with (`wide_indices`) or without 32-bit element indices.
    pub fn new(wide_indices: bool) -> Self {
        Self { wide_indices, meshes: HashMap::new(), frame: 0 }
    }

    /// A caster's mesh, as posed in the frame last built, with its pose version.
    pub fn get(&self, key: &CasterKey) -> Option<(&CasterMesh, u64)> {
        let e = self.meshes.get(key)?;
        Some((e.mesh.as_ref()?, e.version))
    }

    /// The caster of one draw's primitive, built on first use and posed for this frame;
    /// `None` where it cannot be indexed here.
    fn posed(&mut self, scene: &Scene, key: CasterKey, joints: &[Mat4], weights: &[f32]) -> Option<&CasterMesh> {
        let (node, mesh, primitive, proxy) = key;
        let p = &scene.meshes[mesh].primitives[primitive];
        let wide = self.wide_indices;
        let entry = self.meshes.entry(key).or_insert_with(|| {
            let m = if proxy {
                CasterMesh::proxy(&p.positions, &p.indices, SHADOW_PROXY_ERROR)
            } else {
                CasterMesh::new(&p.positions, &p.indices)
            };
            let indexable = wide || m.vertex_count() * 2 <= 1 << 16;
            CasterEntry { mesh: indexable.then_some(m), posed_in_frame: 0, version: 0 }
        });
        let mesh = entry.mesh.as_mut()?;
        if node.is_some() && entry.posed_in_frame != self.frame {
            // Morphed, then skinned (glTF 3.7.3), as the surfaces are drawn.
            let (positions, _) = kiln_anim::pose_primitive(p, weights, joints);
            mesh.set_positions(&positions);
            entry.posed_in_frame = self.frame;
            entry.version += 1;
        }
        Some(mesh)
    }
}

/// What a set of volumes is drawn for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumePurpose {
    /// Counted into the stencil.
    Count,
    /// Drawn translucent in the light's colour (the shadow-volumes view).
    Show,
}

/// One light's volumes from one set of casters, as one step draws them.
pub struct VolumeSet {
    /// The light.
    pub light: usize,
    /// Drawn at all: false while scissoring when the light is entirely off screen (nothing is
    /// cleared or counted then).
    pub drawn: bool,
    /// The light's screen rectangle while scissoring (the stencil is cleared inside it).
    pub light_rect: Option<Rect>,
    /// The volume program's `u_light`.
    pub light_world: Vec4,
    /// Volumes end vertex by vertex inside `box_min..box_max` (the shader's `u_boxOn`).
    pub box_on: bool,
    /// The box every count must be exact in ([`FrameCtx::volume_box`]).
    pub box_min: Vec3,
    /// Its far corner.
    pub box_max: Vec3,
    /// The volumes, in draw order.
    pub volumes: Vec<Volume>,
    /// Casters within the light's reach whose shadow cannot reach the screen.
    pub culled: usize,
}

/// One caster's volume for one light.
pub struct Volume {
    /// Its caster mesh.
    pub caster: CasterKey,
    /// Object to world.
    pub world: Mat4,
    /// Z-pass or z-fail.
    pub counting: Counting,
    /// Where it can shadow something on screen (while scissoring).
    pub scissor: Option<Rect>,
    /// Where it ends (the shader's `u_reach`; 0: at infinity).
    pub reach: f32,
    /// The most the transform stretches a length (the shader's `u_stretch`).
    pub stretch: f32,
    /// Silhouette sides, then caps: indices into the caster's doubled vertex buffer.
    pub indices: Vec<u32>,
    /// Side quads: the first `quads * 6` indices (at most all of them) are sides.
    pub quads: usize,
}

impl Volume {
    /// How many of the indices are sides (drawn where they are; caps are pushed back).
    pub fn side_indices(&self) -> usize {
        (self.quads * 6).min(self.indices.len())
    }
}

pub use kiln_shadow::frame::max_stretch;

/// Light `light`'s volumes from `casters`, for counting or showing, with their silhouettes
/// from `meshes`. Counting while scissoring draws only casters whose shadow reaches the
/// screen, each inside its own rectangle.
pub fn volume_set(ctx: &FrameCtx, meshes: &mut CasterMeshes, light: usize, casters: Casters, purpose: VolumePurpose) -> VolumeSet {
    let scissoring = ctx.settings.scissor && purpose == VolumePurpose::Count;
    let light_rect = ctx.lights[light].scissor;
    // The rules' view of this frame and light, made once for all of the light's casters.
    let rules = LightRules { frame: ctx.volume_frame(), light: ctx.volume_light(light), extent: ctx.volume_extent(light) };
    let (box_min, box_max) = rules.frame.volume_box();
    let mut set = VolumeSet {
        light,
        drawn: !(scissoring && light_rect.is_none()),
        light_rect: if scissoring { light_rect } else { None },
        light_world: ctx.lights[light].world,
        box_on: rules.frame.box_on(&rules.light),
        box_min,
        box_max,
        volumes: Vec::new(),
        culled: 0,
    };
    let step_rect = match scissoring {
        true if !set.drawn => return set,
        true => match ctx.volume_rect(light, casters) {
            Some(r) => Some(r),
            None => return set,
        },
        false => None,
    };
    for d in ctx.draws.opaque.iter().filter(|d| ctx.casts(casters, light, d)) {
        let scissor = match step_rect {
            Some(step) => match ctx.caster_rect(light, d).and_then(|r| intersect(r, step)) {
                Some(r) => Some(r),
                None => {
                    set.culled += 1;
                    continue;
                }
            },
            None => None,
        };
        let counting = match purpose {
            VolumePurpose::Show => Counting::ZFail,
            VolumePurpose::Count if rules.frame.needs_zfail(&rules.light, &d.sphere, (d.bounds.min, d.bounds.max)) => Counting::ZFail,
            VolumePurpose::Count => Counting::ZPass,
        };
        if let Some(v) = volume(ctx, meshes, d, &rules, counting, scissor) {
            set.volumes.push(v);
        }
    }
    set
}

/// What one light's volumes are decided by this frame: the frame's view for the rules, the
/// light, and how far its volumes must reach ([`FrameCtx::volume_extent`]).
struct LightRules {
    frame: VolumeFrame,
    light: VolumeLight,
    extent: f32,
}

/// One caster's volume, `None` where it has no volume on this GPU.
fn volume(
    ctx: &FrameCtx,
    meshes: &mut CasterMeshes,
    d: &Draw,
    rules: &LightRules,
    counting: Counting,
    scissor: Option<Rect>,
) -> Option<Volume> {
    let p = &ctx.scene.meshes[d.mesh].primitives[d.primitive];
    let skinned = !d.joints.is_empty() && p.influences.is_some();
    let posed = skinned || !d.weights.is_empty();
    let caster = (posed.then_some(d.node), d.mesh, d.primitive, ctx.settings.casts_from_proxy(d.dynamic));
    let joints: &[Mat4] = if skinned { &d.joints } else { &[] };
    let mesh = meshes.posed(ctx.scene, caster, joints, &d.weights)?;
    // Each volume ends where its last shadow ray leaves the box of the surfaces and the eye
    // (or past the light's reach or the farthest surface, whichever is nearer), and each
    // vertex where the rays near its own leave it (u_boxOn).
    let decided = rules.frame.decide(&rules.light, &d.world, &d.sphere, counting == Counting::ZFail, rules.extent);
    let mut indices = Vec::new();
    let quads = mesh.volume_indices(decided.light_mesh, decided.mirrored, decided.parts, &mut indices);
    Some(Volume {
        caster,
        world: d.world,
        counting,
        scissor,
        reach: decided.reach,
        // Each vertex's spread (its triangles' longest edge, in the vertex buffer) in world
        // space, by the most the transform stretches a length.
        stretch: decided.stretch,
        indices,
        quads,
    })
}

/// Starts a frame's volumes: skinned casters take this frame's pose when first used in it.
pub(crate) fn begin_frame(meshes: &mut CasterMeshes) {
    meshes.frame += 1;
}

/// The overlap of two rectangles.
fn intersect(a: Rect, b: Rect) -> Option<Rect> {
    kiln_shadow::intersect(to_scissor(a), to_scissor(b)).map(to_rect)
}

impl FrameCtx<'_> {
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
        self.shadow_rect(light, &self.caster_spheres(light, casters))
    }

    /// The screen rectangle where light `light`'s volumes from `casters` can shadow a static
    /// surface, inside the light's own rectangle: their cones cut to each static draw's own
    /// box ([`kiln_shadow::shadow_footprint`]), tighter than [`FrameCtx::volume_rect`], whose
    /// one box of every surface also holds the air between a walker and its shadow. What a
    /// take-out pass, which draws static surfaces only, needs; `None` where they shadow none.
    pub fn take_out_rect(&self, light: usize, casters: Casters) -> Option<Rect> {
        let shadows: Vec<_> =
            self.draws.opaque.iter().filter(|d| self.casts(casters, light, d)).map(|d| self.footprint_caster(light, d)).collect();
        self.footprint(light, &shadows, |d| !d.dynamic)
    }

    /// Where `shadows` from light `light` can fall on the opaque draws that `receives`, each
    /// cut to its own box, inside the light's rectangle.
    fn footprint(&self, light: usize, shadows: &[kiln_shadow::FootprintCaster], receives: impl Fn(&Draw) -> bool) -> Option<Rect> {
        let l = &self.lights[light];
        let (lo, hi) = self.receivers(light);
        let boxes: Vec<(Vec3, Vec3)> = self
            .draws
            .opaque
            .iter()
            .filter(|d| receives(d))
            .map(|d| (d.bounds.min.max(lo), d.bounds.max.min(hi)))
            .filter(|(a, b)| a.cmple(*b).all())
            .collect();
        let (w, h) = (self.settings.width, self.settings.height);
        let tight = kiln_shadow::shadow_footprint(&self.constants.view_proj, l.world, shadows, (lo, hi), &boxes, w, h)?;
        kiln_shadow::intersect(tight, to_scissor(l.scissor?)).map(to_rect)
    }

    /// One caster as [`kiln_shadow::shadow_footprint`] takes it: its sphere, box and reach.
    fn footprint_caster(&self, light: usize, d: &Draw) -> kiln_shadow::FootprintCaster {
        kiln_shadow::FootprintCaster {
            centre: d.sphere.center,
            radius: d.sphere.radius,
            min: d.bounds.min,
            max: d.bounds.max,
            extent: self.caster_extent(light, d),
        }
    }

    /// The bounding spheres of light `light`'s casters among `casters`, with where each one's
    /// volume ends.
    fn caster_spheres(&self, light: usize, casters: Casters) -> Vec<(Vec3, f32, f32)> {
        self.draws
            .opaque
            .iter()
            .filter(|d| self.casts(casters, light, d))
            .map(|d| (d.sphere.center, d.sphere.radius, self.caster_extent(light, d)))
            .collect()
    }

    /// The screen rectangle where one caster's shadow from light `light` can fall, inside the
    /// light's own rectangle: its cones cut to each opaque draw's own box (itself included, for
    /// its own shadows); `None` where it falls on nothing on screen.
    pub fn caster_rect(&self, light: usize, d: &Draw) -> Option<Rect> {
        self.footprint(light, &[self.footprint_caster(light, d)], |_| true)
    }

    /// Where one caster's volume from light `light` ends, margin included: from the light for
    /// a point or spot light, from each caster vertex for a directional one; infinite for a
    /// volume to infinity. The nearer of [`FrameCtx::volume_extent`] and the distance at which
    /// the caster's last shadow ray leaves the box of the light's receivers
    /// ([`kiln_shadow::caster_extent`], the box [`FrameCtx::volume_box`]). The volume shader
    /// ends each vertex nearer still where [`FrameCtx::volume_box_on`].
    pub fn caster_extent(&self, light: usize, d: &Draw) -> f32 {
        self.volume_frame().caster_reach(&self.volume_light(light), &d.sphere, self.volume_extent(light))
    }

    /// Light `light` as its volumes see it.
    pub fn volume_light(&self, light: usize) -> VolumeLight {
        let l = &self.lights[light];
        VolumeLight { world: l.world, reach: l.reach }
    }

    /// What the volume rules need of this frame: the eye, the opaque surfaces' box, the
    /// settings.
    pub fn volume_frame(&self) -> VolumeFrame {
        let rules = VolumeRules { force_zfail: self.settings.force_zfail, caster_extents: self.settings.caster_extents };
        VolumeFrame { eye: self.eye_sphere(), surfaces_min: self.surfaces.min, surfaces_max: self.surfaces.max, rules }
    }

    /// The box every volume's counts must be exact in: the opaque surfaces drawn and the eye
    /// (its near-plane sphere). Z-pass leaves out the volume's caps, right while the segment
    /// from the eye to every surface stays inside the box, which the caps lie outside.
    pub fn volume_box(&self) -> (Vec3, Vec3) {
        self.volume_frame().volume_box()
    }

    /// Does light `light`'s volumes end vertex by vertex inside [`FrameCtx::volume_box`]
    /// (the volume shader's `u_boxOn`)? For per-caster extents, a directional light, or a
    /// point or spot light inside the box.
    pub fn volume_box_on(&self, light: usize) -> bool {
        self.volume_frame().box_on(&self.volume_light(light))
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
        let spheres = self.draws.opaque.iter().chain(&self.draws.blended).map(|d| d.sphere);
        kiln_shadow::frame::volume_extent(&self.volume_light(light), spheres, self.eye_sphere())
    }

    /// The eye and the near-plane rectangle around it, for the z-fail test.
    pub fn eye_sphere(&self) -> Sphere {
        let s = self.settings;
        let aspect = s.width as f32 / s.height as f32;
        let (near, half_height) = match s.camera.projection {
            Projection::Perspective { fov_y, near } => (near, near * (fov_y * 0.5).tan()),
            Projection::Orthographic { ymag, near, .. } => (near, ymag),
        };
        eye_sphere(s.camera.eye(), near, half_height, aspect)
    }
}
