//! The shadow-volume pass: per light, the casters' volumes into the stencil buffer with
//! two-sided stencil (`glStencilOpSeparate`), z-pass or z-fail per caster; and the debug
//! view that draws the same volumes translucent.

use crate::context::FrameCtx;
use crate::draws::Draw;
use crate::gpu_scene::CasterRef;
use crate::lights::{to_rect, to_scissor};
use crate::passes::ProgramRecipe;
use crate::settings::Casters;
use crate::shaders::Chunk;
use crate::stats::FrameStats;
use kiln_gl::{
    BlendState, Capabilities, Compare, Cull, DepthState, Factor, Gl, GlError, Program, Rect, RenderState, StateCache, StencilOp,
    StencilOps, StencilState,
};
use kiln_shadow::{eye_may_be_in_box_shadow, eye_may_be_in_shadow, VolumeParts};

const VERTEX: Chunk = Chunk { name: "volume.vert", source: include_str!("volume.vert") };
const FRAGMENT: Chunk = Chunk { name: "volume.frag", source: include_str!("volume.frag") };
const ATTRIBUTES: &[(u32, &str)] = &[(0, "a_position")];

/// Finite volumes end this much past their extent (`FrameCtx::caster_extent`), so that
/// rounding, and the far cap's chords between extruded vertices, never open a gap inside it.
pub const EXTRUSION_MARGIN: f32 = 1.05;

/// The overlap of two rectangles.
fn intersect(a: Rect, b: Rect) -> Option<Rect> {
    kiln_shadow::intersect(to_scissor(a), to_scissor(b)).map(to_rect)
}

/// At least the most `m`'s linear part lengthens a vector (its largest singular value), and
/// exactly that for rotations and uniform scales: the square root of a Gershgorin bound on the
/// largest eigenvalue of `M^T M` (its largest absolute row sum).
pub fn max_stretch(m: &glam::Mat4) -> f32 {
    let l = glam::Mat3::from_mat4(*m);
    let g = l.transpose() * l;
    let rows = [g.row(0), g.row(1), g.row(2)];
    rows.iter().map(|r| r.abs().element_sum()).fold(0.0f32, f32::max).sqrt()
}

/// The pass's one program.
pub fn recipes() -> Vec<ProgramRecipe> {
    vec![ProgramRecipe::plain("shadow-volume", &[VERTEX], &[FRAGMENT], ATTRIBUTES)]
}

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

/// The volume program.
pub struct ShadowVolumePass {
    program: Program,
}

/// What a volume draw needs besides the pass: the context's GL and limits, the state cache
/// and the frame's counters.
pub struct VolumeTarget<'t> {
    /// The context.
    pub gl: &'t Gl,
    /// Its limits (caster index width).
    pub caps: &'t Capabilities,
    /// The state cache.
    pub state: &'t mut StateCache,
    /// Counters for `--stats`.
    pub stats: &'t mut FrameStats,
}

impl ShadowVolumePass {
    /// Builds the program.
    pub fn new(gl: &Gl) -> Result<Self, GlError> {
        let v = recipes()[0].compose();
        Ok(Self { program: Program::new(gl, &v.name, &v.vertex, &v.fragment, v.attributes)? })
    }

    fn bind(&self, ctx: &FrameCtx, light: usize, color: [f32; 4]) {
        let l = &ctx.lights[light];
        self.program.use_program();
        self.program.set_mat4("u_viewProjection", &ctx.constants.view_proj.to_cols_array());
        self.program.set_vec4("u_light", l.world.to_array());
        self.program.set_vec4("u_color", color);
        let (lo, hi) = ctx.volume_box();
        self.program.set_f32("u_boxOn", ctx.volume_box_on(light) as u8 as f32);
        self.program.set_vec3("u_boxMin", lo.to_array());
        self.program.set_vec3("u_boxMax", hi.to_array());
        self.program.set_f32("u_margin", EXTRUSION_MARGIN);
    }

    /// Counts light `light`'s volumes from `casters` into the stencil, rasterised only
    /// inside `scissor`. While scissoring, each caster's volume is scissored further to where
    /// its own shadow can fall, and a caster whose shadow cannot reach the screen is skipped.
    pub fn count(&self, mut t: VolumeTarget, ctx: &FrameCtx, light: usize, casters: Casters, scissor: Option<Rect>) -> Result<(), GlError> {
        self.bind(ctx, light, [0.0; 4]);
        let eye = ctx.eye_sphere();
        let world = ctx.lights[light].world;
        for d in ctx.draws.opaque.iter().filter(|d| ctx.casts(casters, light, d)) {
            let scissor = match scissor {
                Some(step) => match ctx.caster_rect(light, d).and_then(|r| intersect(r, step)) {
                    Some(r) => Some(r),
                    None => {
                        t.stats.culled_casters += 1;
                        continue;
                    }
                },
                None => None,
            };
            // Both tests are conservative, so z-pass is safe where either says so.
            let eye_in_shadow =
                eye_may_be_in_shadow(world, d.sphere, eye) && eye_may_be_in_box_shadow(world, d.bounds.min, d.bounds.max, eye);
            let counting = if ctx.settings.force_zfail || eye_in_shadow { Counting::ZFail } else { Counting::ZPass };
            let Some(quads) = self.draw_caster(&mut t, ctx, d, light, &counting.state(scissor), counting)? else {
                continue;
            };
            t.stats.silhouette_quads += quads;
            t.stats.volume_casters += 1;
            t.stats.zfail_casters += (counting == Counting::ZFail) as usize;
        }
        Ok(())
    }

    /// The shadow-volumes view: light `light`'s volumes translucent in its colour, depth
    /// tested against the scene, both faces, premultiplied into the accumulation target.
    pub fn show(&self, mut t: VolumeTarget, ctx: &FrameCtx, light: usize) -> Result<(), GlError> {
        let l = &ctx.lights[light];
        let c = l.color / l.color.max_element().max(1e-6);
        let a = 0.18;
        self.bind(ctx, light, [c.x * a, c.y * a, c.z * a, a]);
        let state = RenderState {
            depth: DepthState { test: Some(Compare::LessEqual), write: false },
            blend: Some(BlendState {
                reverse_subtract: false,
                color: (Factor::One, Factor::OneMinusSrcAlpha),
                alpha: (Factor::Zero, Factor::One),
            }),
            cull: Cull::Off,
            ..RenderState::OPAQUE
        };
        for d in ctx.draws.opaque.iter().filter(|d| ctx.casts(ctx.settings.casters, light, d)) {
            self.draw_caster(&mut t, ctx, d, light, &state, Counting::ZFail)?;
        }
        Ok(())
    }

    /// One caster's volume and its side quad count; `None` when it has no volume on this GPU.
    fn draw_caster(
        &self,
        t: &mut VolumeTarget,
        ctx: &FrameCtx,
        d: &Draw,
        light: usize,
        sides: &RenderState,
        counting: Counting,
    ) -> Result<Option<usize>, GlError> {
        let mut casters = ctx.gpu.casters.borrow_mut();
        let proxy = ctx.settings.casts_from_proxy(d.dynamic);
        let r = CasterRef { node: d.node, mesh: d.mesh, primitive: d.primitive, joints: &d.joints, proxy };
        let Some(caster) = ctx.gpu.caster(t.gl, t.caps, &mut casters, ctx.scene, r)? else { return Ok(None) };
        self.program.set_mat4("u_model", &d.world.to_cols_array());
        // Each volume ends where its last shadow ray leaves the box of the surfaces and the
        // eye (or past the light's reach or the farthest surface, whichever is nearer), and
        // each vertex where the rays near its own leave it (u_boxOn).
        let extent = ctx.caster_extent(light, d);
        self.program.set_f32("u_reach", if extent.is_finite() { extent } else { 0.0 });
        // Each vertex's spread (its triangles' longest edge, in the vertex buffer) in world
        // space, by the most the transform stretches a length.
        self.program.set_f32("u_stretch", max_stretch(&d.world));
        let light_mesh = d.world.inverse() * ctx.lights[light].world;
        let finite = extent.is_finite() || ctx.volume_box_on(light);
        let parts = VolumeParts { caps: counting == Counting::ZFail, finite };
        Ok(Some(caster.draw(t.gl, t.state, sides, light_mesh, d.world.determinant() < 0.0, parts)))
    }
}

#[cfg(test)]
mod tests {
    use super::max_stretch;
    use glam::{Mat4, Quat, Vec3};

    #[test]
    fn the_stretch_bound_is_exact_for_similarities_and_safe_for_the_rest() {
        assert!((max_stretch(&Mat4::IDENTITY) - 1.0).abs() < 1e-6);
        let turned =
            Mat4::from_scale_rotation_translation(Vec3::splat(2.0), Quat::from_euler(glam::EulerRot::XYZ, 0.3, 1.1, -0.7), Vec3::ONE);
        assert!((max_stretch(&turned) - 2.0).abs() < 1e-5);
        let squashed = Mat4::from_rotation_y(0.8) * Mat4::from_scale(Vec3::new(1.0, 3.0, 2.0));
        let s = max_stretch(&squashed);
        assert!(s >= 3.0 - 1e-5 && s <= 14f32.sqrt(), "{s}");
    }
}
