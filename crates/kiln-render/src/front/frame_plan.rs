//! The frame as the back end runs it: the plan's steps, each with the scissor it resolves to
//! and the shadow volumes it draws.

use super::ctx::FrameCtx;
use super::plan::{self, Clip, PlanInput, Step};
use super::shadows::{self, CasterMeshes, VolumePurpose, VolumeSet};
use super::sources::BakedFacts;
use crate::settings::FrameSettings;
use crate::RenderError;
use kiln_gl::Rect;
use kiln_scene::Scene;

/// A frame as the back end runs it: its facts, its steps, and what each step needs that the
/// steps alone do not say (the scissor it resolves to, the volumes it draws).
pub struct FramePlan<'a> {
    /// The frame's facts.
    pub ctx: FrameCtx<'a>,
    /// The steps, in order.
    pub steps: Vec<PlannedStep>,
}

/// One step with its resolved scissor and volumes.
pub struct PlannedStep {
    /// The step.
    pub step: Step,
    /// The scissor of a surface step (`None`: the whole target).
    pub scissor: Option<Rect>,
    /// The volumes a volume step counts or shows.
    pub volumes: Option<VolumeSet>,
}

impl<'a> FramePlan<'a> {
    /// Plans a frame: its facts, its steps, each step's scissor and shadow volumes.
    /// Silhouettes come from `casters`, which keeps caster meshes across frames.
    pub fn new(
        scene: &'a Scene,
        facts: Option<&'a BakedFacts>,
        settings: &'a FrameSettings,
        casters: &mut CasterMeshes,
    ) -> Result<Self, RenderError> {
        let ctx = FrameCtx::new(scene, facts, settings)?;
        shadows::begin_frame(casters);
        let steps = plan::plan(&PlanInput::of(&ctx))
            .into_iter()
            .map(|step| {
                let (scissor, volumes) = match step {
                    Step::Surfaces { clip, .. } => (clip_rect(&ctx, clip), None),
                    Step::Volumes { light, casters: set, .. } => {
                        (None, Some(shadows::volume_set(&ctx, casters, light, set, VolumePurpose::Count)))
                    }
                    Step::ShowVolumes { light } => {
                        (None, Some(shadows::volume_set(&ctx, casters, light, settings.casters, VolumePurpose::Show)))
                    }
                    _ => (None, None),
                };
                PlannedStep { step, scissor, volumes }
            })
            .collect();
        Ok(Self { ctx, steps })
    }
}

/// The rectangle a clip stands for.
fn clip_rect(ctx: &FrameCtx, clip: Clip) -> Option<Rect> {
    match clip {
        Clip::None => None,
        Clip::Light(light) => ctx.lights[light].scissor,
        Clip::Volumes { light, casters } => {
            ctx.take_out_rect(light, casters).or_else(|| ctx.volume_rect(light, casters)).or(ctx.lights[light].scissor)
        }
    }
}
