//! `--quality draft`, the preview loop's preset: a quarter of the automatic texels, one
//! surface point each, 8 emitter samples to start with; the default preset keeps its own.
//! (How close a draft's light stays to the default bake's is measured against Cycles and the
//! default bake in kiln-cli's `cycles_scenes` tests and `kiln bench --suite preview`.)

use kiln_bake::{bake, BakeOptions, Quality, Silent, AUTO_TEXELS};
use kiln_scene::procedural::calibration_scene;

#[test]
fn a_draft_bakes_a_quarter_of_the_texels_with_one_point_each() {
    let scene = calibration_scene(0);
    let base = BakeOptions { bounces: 0, world_map: None, ..Default::default() };
    let run = |q: Quality| bake(&scene, &q.apply(base.clone()), &Silent).unwrap().stats;
    let (draft, default) = (run(Quality::Draft), run(Quality::Default));
    eprintln!(
        "draft: {} texels, {} points; default: {} texels, {} points",
        draft.texels, draft.surface_points, default.texels, default.surface_points
    );
    // The automatic density aims at AUTO_TEXELS in all (charts and padding make it inexact).
    let near = |got: u64, want: f32| (got as f32 - want).abs() < 0.15 * want;
    assert!(near(default.texels, AUTO_TEXELS), "default: {} texels", default.texels);
    assert!(near(draft.texels, AUTO_TEXELS / 4.0), "draft: {} texels", draft.texels);
    // One surface point per texel at draft (a texel a triangle only touches has one anyway),
    // four inside the charts at the default.
    assert!(draft.surface_points < draft.texels * 11 / 10, "draft: {} points for {} texels", draft.surface_points, draft.texels);
    assert!(default.surface_points > default.texels * 3, "default: {} points for {} texels", default.surface_points, default.texels);
    // The default preset is what BakeOptions::default() holds: its bakes keep their bytes.
    let d = Quality::Default.apply(BakeOptions::default());
    let o = BakeOptions::default();
    assert_eq!((d.supersample, d.area_samples, d.auto_texels), (o.supersample, o.area_samples, o.auto_texels));
    assert_eq!((d.supersample, d.area_samples, d.auto_texels), (2, 32, AUTO_TEXELS));
    let q = Quality::Draft.apply(BakeOptions::default());
    assert_eq!((q.supersample, q.area_samples, q.indirect_samples, q.max_indirect_samples, q.guided), (1, 8, 16, 64, false));
}
