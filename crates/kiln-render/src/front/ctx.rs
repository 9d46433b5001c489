//! The frame's facts: settings checked against the scene, per-frame constants, the sorted
//! draw lists, the lights and the bounds shadows can fall on.

use super::draws::{scene_depth_range, Draw, DrawLists};
use super::lights::{frame_lights, FrameLight};
use super::sources::BakedFacts;
use crate::settings::{DynamicLighting, Fog, FrameSettings, ToneMap, View};
use crate::RenderError;
use glam::{Mat4, Vec3};
use kiln_probes::{Cursor, ObjectLight, ProbeField};
use kiln_scene::{Aabb, Scene};
use std::collections::HashMap;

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

impl DrawSet {
    /// Is this draw (of the list the set draws from: blended or not) in the set?
    pub fn contains(self, d: &Draw) -> bool {
        match self {
            DrawSet::Opaque | DrawSet::Blended => true,
            DrawSet::OpaqueStatic => !d.dynamic,
            DrawSet::OpaqueDynamic => d.dynamic,
        }
    }
}

/// What the steps of one frame read.
pub struct FrameCtx<'a> {
    /// The scene as posed for this frame.
    pub scene: &'a Scene,
    /// What the frame needs of a baked file's lightmaps (`None`: none were uploaded).
    pub facts: Option<&'a BakedFacts>,
    /// What the frame was asked to do.
    pub settings: &'a FrameSettings,
    /// Per-frame shader constants.
    pub constants: PassConstants,
    /// The draws, sorted.
    pub draws: DrawLists,
    /// The lights, in `--light N` order.
    pub lights: Vec<FrameLight>,
    /// The final view of a baked file, lit from its lightmaps.
    pub baked: bool,
    /// The bounds of the opaque surfaces drawn (posed): every surface a shadow can fall on.
    pub surfaces: Aabb,
    /// Per dynamic node, its light from the probes (`--dynamic-lighting probes`): the SH
    /// blended at the centre of the node's posed bounds, or at two points of a large node
    /// ([`probe_light`]).
    pub probe_light: HashMap<usize, ObjectLight>,
}

/// Each dynamic node's light from `field`: one sample at the centre of the posed bounds of
/// all its draws (an object smaller than the probe spacing sees no more than that), each
/// walk starting from the tetrahedron the node was in last frame (`cursors`), a node new to
/// them from where the previous node's ended.
pub fn probe_light(field: &ProbeField, draws: &DrawLists, cursors: &mut HashMap<usize, Cursor>) -> HashMap<usize, ObjectLight> {
    let mut bounds: std::collections::BTreeMap<usize, Aabb> = std::collections::BTreeMap::new();
    for d in draws.opaque.iter().chain(&draws.blended).filter(|d| d.dynamic) {
        let b = bounds.entry(d.node).or_insert(Aabb::EMPTY);
        *b = b.union(&d.bounds);
    }
    kiln_probes::light_objects(field, bounds.into_iter().map(|(node, b)| (node, b.min, b.max)), cursors).into_iter().collect()
}

impl<'a> FrameCtx<'a> {
    /// Checks the settings against the scene and gathers what the frame needs; `facts` are
    /// those of the baked lightmaps the frame can read (none for an unbaked scene).
    pub fn new(scene: &'a Scene, facts: Option<&'a BakedFacts>, settings: &'a FrameSettings) -> Result<Self, RenderError> {
        let lights = frame_lights(scene, settings);
        if settings.view.needs_light() {
            match settings.light {
                Some(n) if n < lights.len() => {}
                Some(light) => return Err(RenderError::NoSuchLight { light, count: lights.len() }),
                None => return Err(RenderError::ViewNeedsLight(settings.view)),
            }
        }
        if settings.view == View::Lightmap && facts.is_none() {
            return Err(RenderError::ViewNeedsBake);
        }
        if settings.view == View::Probes && facts.is_none_or(|f| f.probes.is_none()) {
            return Err(RenderError::ViewNeedsProbes);
        }
        if settings.view == View::Reflections && (facts.is_none_or(|f| f.reflection_probes.is_empty()) || !settings.use_bake) {
            return Err(RenderError::ViewNeedsReflections);
        }
        let baked = (settings.view.reads_final_light() || settings.view == View::Probes) && facts.is_some() && settings.use_bake;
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
        let draws = DrawLists::collect(scene, settings.view, eye, axis);
        let surfaces = draws.opaque.iter().fold(Aabb::EMPTY, |b, d| b.union(&d.bounds));
        let probes = settings.dynamic_lighting == DynamicLighting::Probes && (baked || settings.view == View::Lightmap);
        let probe_light = match facts {
            Some(f) if probes => {
                let field = f.probes.as_deref().ok_or(RenderError::NoProbes)?;
                let mut cursors = f.probe_cursors.lock().unwrap_or_else(|e| e.into_inner());
                probe_light(field, &draws, &mut cursors)
            }
            _ => HashMap::new(),
        };
        Ok(Self { scene, facts, settings, constants, draws, lights, baked, surfaces, probe_light })
    }

    /// The draws of one set.
    pub fn draws(&self, set: DrawSet) -> Vec<&Draw> {
        let list = if set == DrawSet::Blended { &self.draws.blended } else { &self.draws.opaque };
        list.iter().filter(|d| set.contains(d)).collect()
    }
}
