//! Which reflection probe a draw's environment specular reads (`kiln_scene::reflection`),
//! decided on the CPU without GL, so kiln web's page takes the same decision.

use super::draws::Draw;
use super::shading::{BakedSource, Shading, SurfaceView};
use super::sources::BakedFacts;
use kiln_scene::reflection::probe_for;

/// The reflection probe (index into `BakedFacts::reflection_probes`) whose cube map `draw`
/// reflects in a step shaded by `shading`, or `None` for no environment specular. Only the
/// lit view's base pass of a baked frame reads one (the light passes add their lights'
/// shares, and the probe's light is not theirs); the probe is `probe_for` at the centre of
/// the draw's (posed) bounds, static and dynamic draws alike, chosen again every frame.
pub fn reflection_probe(facts: Option<&BakedFacts>, shading: &Shading, draw: &Draw) -> Option<usize> {
    let f = facts?;
    if shading.view != SurfaceView::Final || !matches!(shading.baked, Some(BakedSource::Base { .. })) {
        return None;
    }
    probe_for(&f.reflection_probes, draw.bounds.center())
}
