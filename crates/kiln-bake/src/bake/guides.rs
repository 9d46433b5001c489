//! Stage 4, denoiser guides: what the edge-aware filter ([`super::helpers::denoise`]) and the
//! adaptive sampler's pooled variance ([`super::helpers::sampling`]) need of the texels (a
//! point and normal each, the local texel size, which neighbours see each other), worked out
//! once, before any soft light is gathered. Skipped when there is no soft light (no bounces,
//! sky or emitters), or when nothing would read the guides (no filter, no adaptive sampling).

use super::ctx::{BakeCtx, TexelJob};
use super::helpers::denoise::Guides;
use super::helpers::emitters::Emitters;
use super::helpers::sampling::Budget;

/// The guides for `jobs`, if anything soft is sampled and something reads them.
pub(super) fn guides(ctx: &BakeCtx, jobs: &[TexelJob], emitters: &Emitters) -> Option<Guides> {
    let o = ctx.o;
    // Soft light: the bounces, the sky and emissive surfaces. Adaptive sampling pools
    // variance over the guides' first two levels.
    let soft = o.bounces > 0 || ctx.sky.is_some() || !emitters.area.is_empty();
    let adaptive = Budget::of(o).adaptive();
    (soft && (o.indirect_filter > 0 || adaptive)).then(|| {
        ctx.progress.stage("denoiser guides", 1);
        let g = Guides::new(ctx, jobs, o.indirect_filter.clamp(2, 8));
        ctx.progress.advance(1);
        g
    })
}
