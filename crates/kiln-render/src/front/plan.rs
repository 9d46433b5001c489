//! The frame as a list of steps, decided before any GL call from facts about the frame
//! ([`PlanInput`]), so which passes run, in which order and with which state is testable
//! without a GPU. The executor (`frame/execute.rs`) only walks the list.

use super::ctx::{DrawSet, FrameCtx};
use super::shading::{BakedSource, Shading, SurfaceMode, SurfaceView};
use crate::limits::{MAX_BASE_LIGHTS, MAX_EXTRA_LAYERS};
use crate::settings::{Casters, DynamicLighting, FrameOutput, View};
use kiln_scene::LightMode;

/// Where a step draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// The RGBA8 output the caller reads back or presents.
    Output,
    /// The linear accumulation target the resolve exposes and encodes.
    Accumulation,
}

/// The scissor a surface step draws under.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clip {
    /// The whole target.
    None,
    /// The light's screen bounds.
    Light(usize),
    /// Where the light's volumes from `casters` can shadow the static surfaces, what a
    /// take-out draws (the light's bounds where they shadow nothing on screen).
    Volumes {
        /// The light.
        light: usize,
        /// Which casters.
        casters: Casters,
    },
}

/// One step of the frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// Bind `target` and clear colour (to `clear`), depth and stencil.
    Begin {
        /// The target.
        target: Target,
        /// The colour it starts as.
        clear: [f32; 4],
    },
    /// Draw a set of surfaces with one shading and one state.
    Surfaces {
        /// Which draws.
        draws: DrawSet,
        /// How they are shaded.
        shading: Shading,
        /// How depth, stencil and blending are used.
        mode: SurfaceMode,
        /// The scissor.
        clip: Clip,
    },
    /// Count light `light`'s volumes from `casters` into the stencil (cleared first over the
    /// light's bounds when `clear_stencil`).
    Volumes {
        /// The light.
        light: usize,
        /// Which casters.
        casters: Casters,
        /// Clear the stencil first (the stencil view sums every light's counts instead).
        clear_stencil: bool,
    },
    /// Clear the whole stencil buffer.
    ClearStencil,
    /// Draw light `light`'s volumes translucent in its colour (the shadow-volumes view).
    ShowVolumes {
        /// The light.
        light: usize,
    },
    /// Colour the stencil counts over what is drawn (the stencil view).
    StencilCounts,
    /// Draw the light probes as spheres and their tetrahedra as lines (the probes view).
    ShowProbes,
    /// Expose and encode the accumulation target into the output.
    Resolve,
}

impl Step {
    /// What the step is for, in the words of a frame-time breakdown: `base`, `volumes N`,
    /// `light N`, `take-out N`, `blended`, `resolve`, `clear` and the debug overlays.
    pub fn label(&self) -> String {
        match self {
            Step::Begin { .. } | Step::ClearStencil => "clear".into(),
            Step::Surfaces { draws: DrawSet::Blended, .. } => "blended".into(),
            Step::Surfaces { shading, mode, .. } => match (&shading.baked, mode) {
                (Some(BakedSource::Subtract { light, .. }), _) => format!("take-out {light}"),
                (Some(BakedSource::Light { light, .. }), _) => format!("light {light}"),
                (_, SurfaceMode::Write) => "base".into(),
                _ if shading.light_pass && shading.lights.len() == 1 => format!("light {}", shading.lights[0]),
                _ => "surfaces".into(),
            },
            Step::Volumes { light, .. } => format!("volumes {light}"),
            Step::ShowVolumes { .. } | Step::StencilCounts | Step::ShowProbes => "debug overlay".into(),
            Step::Resolve => "resolve".into(),
        }
    }

    /// Does this step read or write the stencil buffer?
    pub fn uses_stencil(&self) -> bool {
        match self {
            Step::Volumes { .. } | Step::ClearStencil | Step::StencilCounts => true,
            Step::Surfaces { mode, .. } => mode.tests_stencil(),
            _ => false,
        }
    }
}

/// What the plan needs to know of one light.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightFacts {
    /// How its light reaches the frame.
    pub mode: LightMode,
    /// Some of its reach is on screen.
    pub on_screen: bool,
    /// Some opaque draw within its reach casts a shadow that can reach the screen.
    pub casters_all: bool,
    /// Some dynamic opaque draw within its reach casts a shadow that can reach the screen.
    pub casters_dynamic: bool,
    /// The baked file has a lightmap layer of its own for it.
    pub layered: bool,
}

impl LightFacts {
    fn has_casters(&self, casters: Casters) -> bool {
        match casters {
            Casters::All => self.casters_all,
            Casters::Dynamic => self.casters_dynamic,
        }
    }
}

/// Everything the plan depends on, free of GL.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanInput {
    /// The view.
    pub view: View,
    /// The final view of a baked file, lit from its lightmaps.
    pub baked: bool,
    /// Stencil shadow volumes on.
    pub shadows: bool,
    /// Lights scissored to their screen bounds.
    pub scissor: bool,
    /// The light a per-light view shows.
    pub light: Option<usize>,
    /// Which instances cast volumes for unbaked lights.
    pub casters: Casters,
    /// How dynamic geometry takes a baked file's light.
    pub dynamic_lighting: DynamicLighting,
    /// The output's background.
    pub background: [f32; 4],
    /// What the final view's pixels hold (anything but the picture needs the resolve).
    pub output: FrameOutput,
    /// Some opaque draw is dynamic.
    pub any_dynamic: bool,
    /// The lights, in `--light N` order.
    pub lights: Vec<LightFacts>,
}

impl PlanInput {
    /// The facts of a frame context.
    pub fn of(ctx: &FrameCtx) -> Self {
        let s = ctx.settings;
        let layered = ctx.facts.map(|f| &f.layered);
        let lights = (0..ctx.lights.len())
            .map(|i| LightFacts {
                mode: ctx.lights[i].mode,
                on_screen: ctx.lights[i].scissor.is_some(),
                casters_all: ctx.any_caster(Casters::All, i),
                casters_dynamic: ctx.any_caster(Casters::Dynamic, i),
                layered: layered.is_some_and(|p| p.contains(&i)),
            })
            .collect();
        Self {
            view: s.view,
            baked: ctx.baked,
            shadows: s.shadows,
            scissor: s.scissor,
            light: s.light,
            casters: s.casters,
            dynamic_lighting: s.dynamic_lighting,
            background: s.background,
            output: s.output,
            any_dynamic: ctx.draws.opaque.iter().any(|d| d.dynamic),
            lights,
        }
    }

    /// The facts of a frame that stands for every frame of a page's life (`kiln web`, whose
    /// page plans nothing itself): no light scissors (kiln render's only skip pixels a light
    /// adds nothing to), every light on screen, and a light has casters when some draw could
    /// ever shadow within its reach (static ones where they stand, dynamic ones wherever they
    /// may go). Counting no volume leaves the stencil at zero, which draws what a pass without
    /// stencil draws, so a stencil pass too many costs time, never pixels.
    pub fn lifelong(ctx: &FrameCtx) -> Self {
        let could_cast = |l: &crate::front::FrameLight, d: &crate::front::Draw| d.dynamic || l.reaches(&d.sphere);
        let draws = &ctx.draws.opaque;
        let layered = ctx.facts.map(|f| &f.layered);
        let lights = ctx
            .lights
            .iter()
            .enumerate()
            .map(|(i, l)| LightFacts {
                mode: l.mode,
                on_screen: true,
                casters_all: draws.iter().any(|d| could_cast(l, d)),
                casters_dynamic: draws.iter().any(|d| d.dynamic),
                layered: layered.is_some_and(|p| p.contains(&i)),
            })
            .collect();
        Self { scissor: false, output: FrameOutput::Picture, lights, ..Self::of(ctx) }
    }

    /// The clip of a light's own pass.
    fn light_clip(&self, light: usize) -> Clip {
        if self.scissor {
            Clip::Light(light)
        } else {
            Clip::None
        }
    }

    /// A light the scissor says is entirely off screen.
    fn skipped(&self, light: usize) -> bool {
        self.scissor && !self.lights[light].on_screen
    }
}

const TRANSPARENT: [f32; 4] = [0.0; 4];

/// The steps of one frame.
pub fn plan(input: &PlanInput) -> Vec<Step> {
    match input.view {
        View::Albedo | View::Normals | View::Depth | View::Lightmap => surfaces_only(input),
        View::ShadowMask => shadow_mask(input),
        View::Stencil => stencil_counts(input),
        View::Final if input.baked => baked_frame(input),
        View::Probes => {
            // The baked frame, then the probes over it before the resolve.
            let mut steps = if input.baked { baked_frame(input) } else { lit_frame(input) };
            let at = steps.iter().rposition(|s| *s == Step::Resolve).unwrap_or(steps.len());
            steps.insert(at, Step::ShowProbes);
            steps
        }
        View::Final | View::ShadowVolumes | View::Light => lit_frame(input),
        View::DiffuseLight if input.baked => diffuse_light(baked_frame(input)),
        View::DiffuseLight => diffuse_light(lit_frame(input)),
        View::Reflections => reflections(baked_frame(input)),
    }
}

/// The reflections view: the baked frame's steps with every lit surface step marked, so its
/// base pass writes the environment specular alone (by the same programs) and its light passes
/// add nothing.
fn reflections(mut steps: Vec<Step>) -> Vec<Step> {
    for step in &mut steps {
        if let Step::Surfaces { shading, .. } = step {
            shading.reflections = shading.view == SurfaceView::Final;
        }
    }
    steps
}

/// The diffuse-light view: the final view's steps (its base pass, light passes, shadows and
/// take-outs, through the accumulation target and the resolve) with every lit surface step
/// drawing the light alone, so it reads every source the picture does by the same programs.
fn diffuse_light(mut steps: Vec<Step>) -> Vec<Step> {
    for step in &mut steps {
        if let Step::Surfaces { shading, .. } = step {
            shading.diffuse_light = shading.view == SurfaceView::Final;
        }
    }
    steps
}

/// Every surface once in a view that needs no lights.
fn surfaces_only(input: &PlanInput) -> Vec<Step> {
    let view = match input.view {
        View::Albedo => SurfaceView::Albedo,
        View::Normals => SurfaceView::Normals,
        View::Lightmap => SurfaceView::Lightmap,
        _ => SurfaceView::Depth,
    };
    // The lightmap view holds light: its linear output and its meter go through the
    // accumulation target and the resolve, as the final view's do.
    if view == SurfaceView::Lightmap && input.output != FrameOutput::Picture {
        let shading = Shading { output_linear: true, ..Shading::new(view) };
        return vec![
            Step::Begin { target: Target::Accumulation, clear: TRANSPARENT },
            surfaces(DrawSet::Opaque, shading.clone(), SurfaceMode::Write, Clip::None),
            surfaces(DrawSet::Blended, shading, SurfaceMode::Blend { premultiplied: true }, Clip::None),
            Step::Resolve,
        ];
    }
    vec![
        Step::Begin { target: Target::Output, clear: input.background },
        surfaces(DrawSet::Opaque, Shading::new(view), SurfaceMode::Write, Clip::None),
        surfaces(DrawSet::Blended, Shading::new(view), SurfaceMode::Blend { premultiplied: false }, Clip::None),
    ]
}

/// Black surfaces, the light's volumes, then white where the stencil count is zero.
fn shadow_mask(input: &PlanInput) -> Vec<Step> {
    let n = input.light.expect("the frame context checks that per-light views name a light");
    vec![
        Step::Begin { target: Target::Output, clear: TRANSPARENT },
        surfaces(DrawSet::Opaque, Shading::flat([0.0, 0.0, 0.0, 1.0]), SurfaceMode::Write, Clip::None),
        Step::Volumes { light: n, casters: input.casters, clear_stencil: true },
        surfaces(DrawSet::Opaque, Shading::flat([1.0; 4]), SurfaceMode::EqualUnshadowed, input.light_clip(n)),
    ]
}

/// Albedo, then every light's volumes summed into the stencil, then the counts coloured.
fn stencil_counts(input: &PlanInput) -> Vec<Step> {
    let mut steps = vec![
        Step::Begin { target: Target::Output, clear: input.background },
        surfaces(DrawSet::Opaque, Shading::new(SurfaceView::Albedo), SurfaceMode::Write, Clip::None),
        Step::ClearStencil,
    ];
    steps.extend((0..input.lights.len()).map(|light| Step::Volumes { light, casters: input.casters, clear_stencil: false }));
    steps.push(Step::StencilCounts);
    steps
}

/// An unbaked frame: a base pass with depth, ambient, emission and the lights that need no
/// stencil; per shadowed light its volumes and its additive pass where the count is zero;
/// blended surfaces; the resolve.
fn lit_frame(input: &PlanInput) -> Vec<Step> {
    let only = if input.view == View::Light { input.light } else { None };
    let wanted = |i: usize| only.is_none_or(|n| n == i);
    let count = input.lights.len();
    // A light is shadowed when shadows are on and some caster lies within its reach.
    let shadowed: Vec<bool> = (0..count).map(|i| input.shadows && wanted(i) && input.lights[i].has_casters(input.casters)).collect();
    let mut base_lights: Vec<usize> = (0..count).filter(|&i| !shadowed[i] && wanted(i)).collect();
    let extra_lights = base_lights.split_off(base_lights.len().min(MAX_BASE_LIGHTS));
    let additive: Vec<usize> = (0..count).filter(|&i| shadowed[i]).chain(extra_lights).collect();
    let accumulate = !additive.is_empty() || input.view != View::Final || input.output != FrameOutput::Picture;
    let mut steps = vec![if accumulate {
        Step::Begin { target: Target::Accumulation, clear: TRANSPARENT }
    } else {
        Step::Begin { target: Target::Output, clear: input.background }
    }];
    // The one-light view's base pass lays down depth and coverage only.
    let base = match only {
        Some(_) => Shading { lights: base_lights.clone(), output_linear: accumulate, ..Shading::flat([0.0, 0.0, 0.0, 1.0]) },
        None => Shading { lights: base_lights.clone(), output_linear: accumulate, ..Shading::new(SurfaceView::Final) },
    };
    steps.push(surfaces(DrawSet::Opaque, base, SurfaceMode::Write, Clip::None));
    if only.is_some() && !base_lights.is_empty() {
        // The one light needs no stencil: draw it additively.
        steps.push(surfaces(DrawSet::Opaque, Shading::light_pass(base_lights, None), additive_mode(false), Clip::None));
    }
    for i in additive {
        if input.skipped(i) {
            continue;
        }
        if shadowed[i] {
            steps.push(Step::Volumes { light: i, casters: input.casters, clear_stencil: true });
        }
        steps.push(surfaces(DrawSet::Opaque, Shading::light_pass(vec![i], None), additive_mode(shadowed[i]), input.light_clip(i)));
    }
    // Blended surfaces: forward, lit by the base pass's lights, not shadowed.
    let blend_lights = (0..count).filter(|&i| wanted(i)).take(MAX_BASE_LIGHTS).collect();
    let blended = Shading { lights: blend_lights, output_linear: accumulate, ..Shading::new(SurfaceView::Final) };
    steps.push(surfaces(DrawSet::Blended, blended, SurfaceMode::Blend { premultiplied: accumulate }, Clip::None));
    if input.view == View::ShadowVolumes {
        steps.extend((0..count).map(|light| Step::ShowVolumes { light }));
    }
    if accumulate {
        steps.push(Step::Resolve);
    }
    steps
}

/// A baked file's frame: the base pass lays down depth and the baked layer on static
/// surfaces (the combined world map on dynamic ones in the single-map mode) plus the first
/// mixed lights' layers; each of those lights then only carves dynamic casters' shadows out
/// of its layer; fully baked lights cost nothing but, outside the single-map mode, a pass over
/// dynamic surfaces; dynamic lights are drawn as in an unbaked file.
fn baked_frame(input: &PlanInput) -> Vec<Step> {
    let in_base: Vec<usize> = (0..input.lights.len())
        .filter(|&i| input.lights[i].mode == LightMode::Mixed && input.lights[i].layered)
        .take(MAX_EXTRA_LAYERS)
        .collect();
    let base = Shading { baked: Some(BakedSource::Base { mixed: in_base.clone() }), ..Shading::linear() };
    let mut steps = vec![
        Step::Begin { target: Target::Accumulation, clear: TRANSPARENT },
        surfaces(DrawSet::Opaque, base, SurfaceMode::Write, Clip::None),
    ];
    for (i, light) in input.lights.iter().enumerate() {
        if input.skipped(i) {
            continue;
        }
        let clip = input.light_clip(i);
        let dynamic_pass = |stencil| {
            let shading = Shading::light_pass(vec![i], Some(BakedSource::Light { light: i, statics: false }));
            surfaces(DrawSet::OpaqueDynamic, shading, additive_mode(stencil), clip)
        };
        match light.mode {
            LightMode::Baked => {
                // The single map and the probes hold fully baked lights already.
                if !matches!(input.dynamic_lighting, DynamicLighting::World | DynamicLighting::Probes) && input.any_dynamic {
                    steps.push(dynamic_pass(false));
                }
            }
            LightMode::Mixed if in_base.contains(&i) => {
                // Static surfaces have this light already: take it out of the dynamic
                // casters' shadows, then light dynamic surfaces where they are unshadowed.
                let stencil = input.shadows && light.casters_dynamic;
                if stencil {
                    steps.push(Step::Volumes { light: i, casters: Casters::Dynamic, clear_stencil: true });
                    let take_out = Shading::light_pass(vec![i], Some(BakedSource::Subtract { light: i, base_mixed: in_base.clone() }));
                    let clip = if input.scissor { Clip::Volumes { light: i, casters: Casters::Dynamic } } else { Clip::None };
                    steps.push(surfaces(DrawSet::OpaqueStatic, take_out, SurfaceMode::EqualSubtractShadowed, clip));
                }
                if input.any_dynamic {
                    steps.push(dynamic_pass(stencil));
                }
            }
            LightMode::Mixed => {
                // Static shadows are in the layer; volumes only from dynamic casters.
                let shading = Shading::light_pass(vec![i], Some(BakedSource::Light { light: i, statics: true }));
                counted_light_pass(input, &mut steps, i, Casters::Dynamic, shading);
            }
            LightMode::Dynamic => counted_light_pass(input, &mut steps, i, Casters::All, Shading::light_pass(vec![i], None)),
        }
    }
    let blend_lights = (0..input.lights.len()).take(MAX_BASE_LIGHTS).collect();
    let blended = Shading { lights: blend_lights, ..Shading::linear() };
    steps.push(surfaces(DrawSet::Blended, blended, SurfaceMode::Blend { premultiplied: true }, Clip::None));
    steps.push(Step::Resolve);
    steps
}

/// One light's additive pass over the opaque surfaces, at stencil 0 when shadows are on and
/// some of `casters` lie within its reach (their volumes counted first).
fn counted_light_pass(input: &PlanInput, steps: &mut Vec<Step>, light: usize, casters: Casters, shading: Shading) {
    let stencil = input.shadows && input.lights[light].has_casters(casters);
    if stencil {
        steps.push(Step::Volumes { light, casters, clear_stencil: true });
    }
    steps.push(surfaces(DrawSet::Opaque, shading, additive_mode(stencil), input.light_clip(light)));
}

fn surfaces(draws: DrawSet, shading: Shading, mode: SurfaceMode, clip: Clip) -> Step {
    Step::Surfaces { draws, shading, mode, clip }
}

fn additive_mode(stencil: bool) -> SurfaceMode {
    SurfaceMode::EqualAdditive { stencil }
}

#[cfg(test)]
mod tests;
