//! The frame's plan for each kind of frame, checked without GL.

use super::*;

fn light(mode: LightMode) -> LightFacts {
    LightFacts { mode, on_screen: true, casters_all: true, casters_dynamic: true, layered: mode == LightMode::Mixed }
}

fn input(view: View, lights: Vec<LightFacts>) -> PlanInput {
    PlanInput {
        view,
        baked: false,
        shadows: true,
        scissor: true,
        light: None,
        casters: Casters::All,
        dynamic_lighting: DynamicLighting::WorldDirectional,
        background: [0.1, 0.2, 0.3, 1.0],
        output: FrameOutput::Picture,
        any_dynamic: true,
        lights,
    }
}

/// A compact picture of a plan: one word per step.
fn outline(steps: &[Step]) -> Vec<String> {
    steps
        .iter()
        .map(|s| match s {
            Step::Begin { target: Target::Output, .. } => "begin-output".into(),
            Step::Begin { target: Target::Accumulation, .. } => "begin-accum".into(),
            Step::Surfaces { draws, shading, mode, .. } => {
                let what = match (&shading.baked, shading.light_pass) {
                    (Some(BakedSource::Base { .. }), _) => "baked-base".to_string(),
                    (Some(BakedSource::Subtract { light, .. }), _) => format!("subtract{light}"),
                    (Some(BakedSource::Light { light, statics }), _) => {
                        format!("baked-light{light}{}", if *statics { "+static" } else { "" })
                    }
                    (None, true) => format!("light{:?}", shading.lights),
                    (None, false) => format!("{:?}{:?}", shading.view, shading.lights),
                };
                let mode = match mode {
                    SurfaceMode::Write => "write",
                    SurfaceMode::EqualAdditive { stencil: true } => "add@stencil0",
                    SurfaceMode::EqualAdditive { stencil: false } => "add",
                    SurfaceMode::EqualUnshadowed => "replace@stencil0",
                    SurfaceMode::EqualSubtractShadowed => "subtract@stencil!0",
                    SurfaceMode::Blend { .. } => "blend",
                };
                format!("{draws:?}:{what}:{mode}")
            }
            Step::Volumes { light, casters, clear_stencil } => {
                format!("volumes{light}:{casters:?}{}", if *clear_stencil { ":clear" } else { "" })
            }
            Step::ClearStencil => "clear-stencil".into(),
            Step::ShowVolumes { light } => format!("show-volumes{light}"),
            Step::StencilCounts => "stencil-counts".into(),
            Step::ShowProbes => "show-probes".into(),
            Step::Resolve => "resolve".into(),
        })
        .collect()
}

#[test]
fn an_unshadowed_frame_is_one_forward_pass_straight_to_the_output() {
    let mut i = input(View::Final, vec![light(LightMode::Dynamic), light(LightMode::Dynamic)]);
    i.shadows = false;
    let steps = plan(&i);
    assert_eq!(outline(&steps), ["begin-output", "Opaque:Final[0, 1]:write", "Blended:Final[0, 1]:blend"]);
    assert_eq!(steps[0], Step::Begin { target: Target::Output, clear: i.background });
}

#[test]
fn shadowed_lights_get_volumes_then_a_pass_at_stencil_zero() {
    let mut lights = vec![light(LightMode::Dynamic), light(LightMode::Dynamic)];
    lights[1].casters_all = false; // nothing in its reach casts: no stencil for it
    let steps = plan(&input(View::Final, lights));
    assert_eq!(
        outline(&steps),
        [
            "begin-accum",
            "Opaque:Final[1]:write",
            "volumes0:All:clear",
            "Opaque:light[0]:add@stencil0",
            "Blended:Final[0, 1]:blend",
            "resolve"
        ]
    );
    let Step::Surfaces { clip, .. } = &steps[3] else { panic!() };
    assert_eq!(*clip, Clip::Light(0), "the light pass is scissored to its light");
}

#[test]
fn lights_past_the_base_pass_budget_become_additive_passes() {
    let mut i = input(View::Final, vec![light(LightMode::Dynamic); MAX_BASE_LIGHTS + 2]);
    i.shadows = false;
    let o = outline(&plan(&i));
    assert_eq!(o[0], "begin-accum");
    assert_eq!(o[1], format!("Opaque:Final{:?}:write", (0..MAX_BASE_LIGHTS).collect::<Vec<_>>()));
    assert_eq!(o[2..4], [format!("Opaque:light[{}]:add", MAX_BASE_LIGHTS), format!("Opaque:light[{}]:add", MAX_BASE_LIGHTS + 1)]);
    assert_eq!(o.last().unwrap(), "resolve");
}

#[test]
fn off_screen_lights_are_skipped_only_while_scissoring() {
    let mut lights = vec![light(LightMode::Dynamic)];
    lights[0].on_screen = false;
    let mut i = input(View::Final, lights);
    assert!(!outline(&plan(&i)).iter().any(|s| s.starts_with("volumes") || s.contains("light[")));
    i.scissor = false;
    let steps = plan(&i);
    assert!(outline(&steps).contains(&"volumes0:All:clear".to_string()));
    assert!(steps.iter().all(|s| !matches!(s, Step::Surfaces { clip: Clip::Light(_), .. })), "no scissor when scissoring is off");
}

#[test]
fn the_one_light_view_lays_depth_flat_then_adds_only_that_light() {
    let mut i = input(View::Light, vec![light(LightMode::Dynamic), light(LightMode::Dynamic)]);
    i.light = Some(1);
    assert_eq!(
        outline(&plan(&i)),
        ["begin-accum", "Opaque:Flat[]:write", "volumes1:All:clear", "Opaque:light[1]:add@stencil0", "Blended:Final[1]:blend", "resolve"]
    );
    i.shadows = false;
    assert_eq!(outline(&plan(&i)), ["begin-accum", "Opaque:Flat[1]:write", "Opaque:light[1]:add", "Blended:Final[1]:blend", "resolve"]);
}

#[test]
fn the_shadow_volumes_view_draws_every_lights_volumes_before_the_resolve() {
    let o = outline(&plan(&input(View::ShadowVolumes, vec![light(LightMode::Dynamic), light(LightMode::Dynamic)])));
    assert_eq!(o[o.len() - 3..], ["show-volumes0", "show-volumes1", "resolve"]);
}

#[test]
fn data_views_draw_each_surface_once_with_no_lights() {
    for (view, name) in [(View::Albedo, "Albedo"), (View::Normals, "Normals"), (View::Depth, "Depth"), (View::Lightmap, "Lightmap")] {
        let o = outline(&plan(&input(view, vec![light(LightMode::Dynamic)])));
        assert_eq!(o, ["begin-output".to_string(), format!("Opaque:{name}[]:write"), format!("Blended:{name}[]:blend")]);
    }
}

#[test]
fn the_shadow_mask_is_black_then_white_where_the_stencil_is_zero() {
    let mut i = input(View::ShadowMask, vec![light(LightMode::Dynamic), light(LightMode::Dynamic)]);
    i.light = Some(1);
    let steps = plan(&i);
    assert_eq!(outline(&steps), ["begin-output", "Opaque:Flat[]:write", "volumes1:All:clear", "Opaque:Flat[]:replace@stencil0"]);
    assert_eq!(steps[0], Step::Begin { target: Target::Output, clear: [0.0; 4] }, "the mask's background is transparent");
}

#[test]
fn the_stencil_view_sums_every_lights_volumes() {
    let o = outline(&plan(&input(View::Stencil, vec![light(LightMode::Dynamic), light(LightMode::Dynamic)])));
    assert_eq!(o, ["begin-output", "Opaque:Albedo[]:write", "clear-stencil", "volumes0:All", "volumes1:All", "stencil-counts"]);
}

fn baked(lights: Vec<LightFacts>) -> PlanInput {
    PlanInput { baked: true, casters: Casters::Dynamic, ..input(View::Final, lights) }
}

#[test]
fn a_baked_frame_draws_baked_lights_only_on_dynamic_surfaces() {
    let o = outline(&plan(&baked(vec![light(LightMode::Baked)])));
    assert_eq!(o, ["begin-accum", "Opaque:baked-base:write", "OpaqueDynamic:baked-light0:add", "Blended:Final[0]:blend", "resolve"]);
    let mut single_map = baked(vec![light(LightMode::Baked)]);
    single_map.dynamic_lighting = DynamicLighting::World;
    assert!(!outline(&plan(&single_map)).iter().any(|s| s.contains("baked-light")), "the single map holds every baked light");
}

#[test]
fn the_probes_view_is_the_baked_frame_with_the_probes_over_it_before_the_resolve() {
    let lights = vec![light(LightMode::Baked)];
    let frame = outline(&plan(&baked(lights.clone())));
    let probes = outline(&plan(&PlanInput { view: View::Probes, ..baked(lights) }));
    let at = frame.len() - 1;
    assert_eq!(probes[..at], frame[..at]);
    assert_eq!(probes[at..], ["show-probes", "resolve"]);
}

#[test]
fn mixed_lights_in_the_base_pass_only_carve_out_dynamic_shadows() {
    let steps = plan(&baked(vec![light(LightMode::Mixed)]));
    assert_eq!(
        outline(&steps),
        [
            "begin-accum",
            "Opaque:baked-base:write",
            "volumes0:Dynamic:clear",
            "OpaqueStatic:subtract0:subtract@stencil!0",
            "OpaqueDynamic:baked-light0:add@stencil0",
            "Blended:Final[0]:blend",
            "resolve"
        ]
    );
    let Step::Surfaces { shading, .. } = &steps[1] else { panic!() };
    assert_eq!(shading.baked, Some(BakedSource::Base { mixed: vec![0] }));
    let Step::Surfaces { clip, .. } = &steps[3] else { panic!() };
    assert_eq!(*clip, Clip::Volumes { light: 0, casters: Casters::Dynamic }, "the take-out covers only the volumes' bounds");
}

#[test]
fn mixed_lights_past_the_layer_budget_draw_their_layer_in_their_own_pass() {
    let steps = plan(&baked(vec![light(LightMode::Mixed); MAX_EXTRA_LAYERS + 1]));
    let Step::Surfaces { shading, .. } = &steps[1] else { panic!() };
    assert_eq!(shading.baked, Some(BakedSource::Base { mixed: (0..MAX_EXTRA_LAYERS).collect() }));
    let o = outline(&steps);
    let last = MAX_EXTRA_LAYERS;
    let at = o.iter().position(|s| *s == format!("volumes{last}:Dynamic:clear")).expect("its volumes");
    assert_eq!(o[at + 1], format!("Opaque:baked-light{last}+static:add@stencil0"));
}

#[test]
fn dynamic_lights_in_a_baked_file_are_drawn_as_unbaked_with_every_caster() {
    let o = outline(&plan(&baked(vec![light(LightMode::Dynamic)])));
    assert_eq!(o[2..4], ["volumes0:All:clear", "Opaque:light[0]:add@stencil0"]);
}

#[test]
fn no_dynamic_casters_means_no_volumes_in_a_baked_frame() {
    let mut l = light(LightMode::Mixed);
    l.casters_dynamic = false;
    let mut i = baked(vec![l]);
    i.any_dynamic = false;
    assert_eq!(outline(&plan(&i)), ["begin-accum", "Opaque:baked-base:write", "Blended:Final[0]:blend", "resolve"]);
}

#[test]
fn stencil_use_is_known_from_the_plan() {
    assert!(plan(&input(View::Final, vec![light(LightMode::Dynamic)])).iter().any(Step::uses_stencil));
    let mut off = input(View::Final, vec![light(LightMode::Dynamic)]);
    off.shadows = false;
    assert!(!plan(&off).iter().any(Step::uses_stencil));
}

#[test]
fn the_meter_and_linear_output_always_go_through_the_resolve() {
    let mut i = input(View::Final, vec![light(LightMode::Dynamic)]);
    i.shadows = false;
    assert_eq!(outline(&plan(&i)).last().unwrap(), "Blended:Final[0]:blend");
    for output in [FrameOutput::Meter, FrameOutput::Linear] {
        i.output = output;
        let o = outline(&plan(&i));
        assert_eq!((o[0].as_str(), o.last().unwrap().as_str()), ("begin-accum", "resolve"));
    }
}

#[test]
fn the_diffuse_light_view_is_the_final_frame_with_its_lit_steps_drawing_light_alone() {
    let lights = vec![light(LightMode::Dynamic), light(LightMode::Mixed), light(LightMode::Baked)];
    for base in [input(View::Final, lights.clone()), baked(lights.clone())] {
        let picture = plan(&base);
        let diffuse = plan(&PlanInput { view: View::DiffuseLight, ..base.clone() });
        // The picture of this frame accumulates too (shadowed lights), so the steps are the
        // same but for the flag, which every lit surface step carries.
        assert!(matches!(picture[0], Step::Begin { target: Target::Accumulation, .. }));
        assert_eq!(outline(&picture), outline(&diffuse), "baked {}", base.baked);
        let mut lit = 0;
        for (p, d) in picture.iter().zip(&diffuse) {
            match (p, d) {
                (Step::Surfaces { shading: ps, .. }, Step::Surfaces { shading: ds, .. }) => {
                    assert!(!ps.diffuse_light);
                    assert_eq!(ds.diffuse_light, ds.view == SurfaceView::Final);
                    assert_eq!(&Shading { diffuse_light: false, ..ds.clone() }, ps);
                    lit += ds.diffuse_light as usize;
                }
                _ => assert_eq!(p, d),
            }
        }
        assert!(lit >= 3, "baked {}: {lit} lit steps", base.baked);
    }
    // Unshadowed, the picture may go straight to the output; the diffuse light still goes
    // through the accumulation target and the resolve (its float output and meter).
    let mut unshadowed = input(View::DiffuseLight, vec![light(LightMode::Dynamic)]);
    unshadowed.shadows = false;
    let o = outline(&plan(&unshadowed));
    assert_eq!(o.first().map(String::as_str), Some("begin-accum"));
    assert_eq!(o.last().map(String::as_str), Some("resolve"));
}
