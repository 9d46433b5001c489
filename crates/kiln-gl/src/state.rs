//! Fixed-function state in one place: a pass states the whole [`RenderState`] it draws with
//! and [`StateCache::apply`] changes only what differs from what GL has (DOOM 3 BFG's
//! `GL_State` in spirit). Nothing else in kiln calls `glEnable`/`glDisable` for these, so no
//! early return can leave a pass's blending or stencil behind for the next one.

use crate::Gl;
use glow::HasContext;

/// A comparison for the depth or stencil test.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compare {
    /// Always passes.
    Always,
    /// Passes when the incoming value is less than the stored one.
    Less,
    /// Passes when less or equal (w = 0 shadow-volume vertices land exactly on depth 1).
    LessEqual,
    /// Passes when equal (light passes over the depth the base pass laid down).
    Equal,
    /// Passes when not equal.
    NotEqual,
}

impl Compare {
    /// The GL enum.
    pub fn gl(self) -> u32 {
        match self {
            Compare::Always => glow::ALWAYS,
            Compare::Less => glow::LESS,
            Compare::LessEqual => glow::LEQUAL,
            Compare::Equal => glow::EQUAL,
            Compare::NotEqual => glow::NOTEQUAL,
        }
    }
}

/// Depth test and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DepthState {
    /// The depth test, or `None` for no test.
    pub test: Option<Compare>,
    /// Depth writes.
    pub write: bool,
}

impl DepthState {
    /// No test, no writes.
    pub const OFF: DepthState = DepthState { test: None, write: false };
}

/// What the stencil test does to a fragment that fails the stencil test, fails the depth
/// test, or passes both (`glStencilOp`'s three arguments).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StencilOps {
    /// On stencil-test failure.
    pub stencil_fail: StencilOp,
    /// On depth-test failure.
    pub depth_fail: StencilOp,
    /// When both pass.
    pub pass: StencilOp,
}

impl StencilOps {
    /// Leave the stencil as it is.
    pub const KEEP: StencilOps = StencilOps { stencil_fail: StencilOp::Keep, depth_fail: StencilOp::Keep, pass: StencilOp::Keep };
}

/// One stencil operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilOp {
    /// Leave the value.
    Keep,
    /// Add one, wrapping (shadow-volume counting must not saturate).
    IncrWrap,
    /// Subtract one, wrapping.
    DecrWrap,
}

impl StencilOp {
    /// The GL enum.
    pub fn gl(self) -> u32 {
        match self {
            StencilOp::Keep => glow::KEEP,
            StencilOp::IncrWrap => glow::INCR_WRAP,
            StencilOp::DecrWrap => glow::DECR_WRAP,
        }
    }
}

/// The stencil test.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StencilState {
    /// The comparison of the reference against the stored value.
    pub compare: Compare,
    /// The reference value.
    pub reference: i32,
    /// Operations for front faces.
    pub front: StencilOps,
    /// Operations for back faces (two-sided stencil: core GLES2).
    pub back: StencilOps,
}

impl StencilState {
    /// A test that changes nothing: `compare reference` against the stored value.
    pub const fn test(compare: Compare, reference: i32) -> StencilState {
        StencilState { compare, reference, front: StencilOps::KEEP, back: StencilOps::KEEP }
    }
}

/// A blend factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Factor {
    /// 0.
    Zero,
    /// 1.
    One,
    /// Source alpha.
    SrcAlpha,
    /// 1 - source alpha.
    OneMinusSrcAlpha,
}

impl Factor {
    /// The GL enum.
    pub fn gl(self) -> u32 {
        match self {
            Factor::Zero => glow::ZERO,
            Factor::One => glow::ONE,
            Factor::SrcAlpha => glow::SRC_ALPHA,
            Factor::OneMinusSrcAlpha => glow::ONE_MINUS_SRC_ALPHA,
        }
    }
}

/// Blending: `equation(src * src_factor, dst * dst_factor)`, colour and alpha separately.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BlendState {
    /// Subtract the source from the destination instead of adding (a mixed light's layer
    /// taken out of dynamic shadows).
    pub reverse_subtract: bool,
    /// Colour factors (source, destination).
    pub color: (Factor, Factor),
    /// Alpha factors (source, destination).
    pub alpha: (Factor, Factor),
}

impl BlendState {
    /// Additive colour, destination alpha kept: light passes into the accumulation target.
    pub const ADDITIVE: BlendState =
        BlendState { reverse_subtract: false, color: (Factor::One, Factor::One), alpha: (Factor::Zero, Factor::One) };
}

/// Which faces are culled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cull {
    /// None: double-sided materials, volumes, full-screen passes.
    Off,
    /// Back faces.
    Back,
}

/// A window-space rectangle in pixels, origin at the bottom left (GL's convention).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Left edge.
    pub x: i32,
    /// Bottom edge.
    pub y: i32,
    /// Width.
    pub width: i32,
    /// Height.
    pub height: i32,
}

impl Rect {
    /// Pixels covered.
    pub fn area(&self) -> u64 {
        self.width.max(0) as u64 * self.height.max(0) as u64
    }
}

/// Everything a draw or clear depends on besides programs, buffers and textures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderState {
    /// Depth test and writes.
    pub depth: DepthState,
    /// The stencil test, or `None`.
    pub stencil: Option<StencilState>,
    /// Stencil write mask (clears respect it too).
    pub stencil_write: u8,
    /// Blending, or `None` to replace.
    pub blend: Option<BlendState>,
    /// Face culling.
    pub cull: Cull,
    /// Counter-clockwise front faces (false: clockwise, for mirroring transforms).
    pub front_ccw: bool,
    /// Colour writes (all four channels).
    pub color_write: bool,
    /// The scissor rectangle, or `None` for the whole target.
    pub scissor: Option<Rect>,
    /// `glPolygonOffset(factor, units)` for filled polygons, or `None`.
    pub polygon_offset: Option<(f32, f32)>,
}

impl RenderState {
    /// Opaque drawing: depth test LEQUAL with writes, back faces culled, nothing else.
    pub const OPAQUE: RenderState = RenderState {
        depth: DepthState { test: Some(Compare::LessEqual), write: true },
        stencil: None,
        stencil_write: 0xFF,
        blend: None,
        cull: Cull::Back,
        front_ccw: true,
        color_write: true,
        scissor: None,
        polygon_offset: None,
    };

    /// Full-screen passes: no depth, stencil, blending, culling or scissor.
    pub const FULLSCREEN: RenderState = RenderState { depth: DepthState::OFF, cull: Cull::Off, ..RenderState::OPAQUE };
}

/// The state GL has, as far as kiln set it; applies a [`RenderState`] by changing only what
/// differs. Starts (and after [`StateCache::invalidate`]) unknown, so the first `apply` sets
/// everything.
pub struct StateCache {
    gl: Gl,
    current: Option<RenderState>,
}

impl StateCache {
    /// A cache that knows nothing of the context's state yet.
    pub fn new(gl: &Gl) -> Self {
        Self { gl: gl.clone(), current: None }
    }

    /// Forgets what GL has (someone else may have changed it): the next `apply` sets all.
    pub fn invalidate(&mut self) {
        self.current = None;
    }

    /// The state last applied, if known.
    pub fn current(&self) -> Option<&RenderState> {
        self.current.as_ref()
    }

    /// Makes GL's state `s`.
    pub fn apply(&mut self, s: &RenderState) {
        let old = self.current;
        let changed = |f: &dyn Fn(&RenderState) -> bool| old.as_ref().is_none_or(|o| !f(o));
        let gl = &self.gl;
        // SAFETY: plain state calls on the current context with valid enums; they touch no
        // client memory.
        unsafe {
            if changed(&|o| o.depth == s.depth) {
                toggle(gl, glow::DEPTH_TEST, s.depth.test.is_some());
                if let Some(c) = s.depth.test {
                    gl.depth_func(c.gl());
                }
                gl.depth_mask(s.depth.write);
            }
            if changed(&|o| o.stencil == s.stencil) {
                toggle(gl, glow::STENCIL_TEST, s.stencil.is_some());
                if let Some(st) = s.stencil {
                    gl.stencil_func(st.compare.gl(), st.reference, 0xFF);
                    for (face, ops) in [(glow::FRONT, st.front), (glow::BACK, st.back)] {
                        gl.stencil_op_separate(face, ops.stencil_fail.gl(), ops.depth_fail.gl(), ops.pass.gl());
                    }
                }
            }
            if changed(&|o| o.stencil_write == s.stencil_write) {
                gl.stencil_mask(s.stencil_write as u32);
            }
            if changed(&|o| o.blend == s.blend) {
                toggle(gl, glow::BLEND, s.blend.is_some());
                if let Some(b) = s.blend {
                    gl.blend_equation(if b.reverse_subtract { glow::FUNC_REVERSE_SUBTRACT } else { glow::FUNC_ADD });
                    gl.blend_func_separate(b.color.0.gl(), b.color.1.gl(), b.alpha.0.gl(), b.alpha.1.gl());
                }
            }
            if changed(&|o| o.cull == s.cull) {
                toggle(gl, glow::CULL_FACE, s.cull == Cull::Back);
                gl.cull_face(glow::BACK);
            }
            if changed(&|o| o.front_ccw == s.front_ccw) {
                gl.front_face(if s.front_ccw { glow::CCW } else { glow::CW });
            }
            if changed(&|o| o.color_write == s.color_write) {
                let w = s.color_write;
                gl.color_mask(w, w, w, w);
            }
            if changed(&|o| o.scissor == s.scissor) {
                toggle(gl, glow::SCISSOR_TEST, s.scissor.is_some());
                if let Some(r) = s.scissor {
                    gl.scissor(r.x, r.y, r.width, r.height);
                }
            }
            if changed(&|o| o.polygon_offset == s.polygon_offset) {
                toggle(gl, glow::POLYGON_OFFSET_FILL, s.polygon_offset.is_some());
                if let Some((factor, units)) = s.polygon_offset {
                    gl.polygon_offset(factor, units);
                }
            }
        }
        self.current = Some(*s);
    }

    /// Clears the bound target's colour, depth and stencil under `s` (its masks and scissor
    /// decide what is cleared).
    pub fn clear(&mut self, s: &RenderState, color: Option<[f32; 4]>, depth: bool, stencil: bool) {
        self.apply(s);
        let mut bits = 0;
        // SAFETY: clear-value and clear calls on the current context; no client memory.
        unsafe {
            if let Some(c) = color {
                self.gl.clear_color(c[0], c[1], c[2], c[3]);
                bits |= glow::COLOR_BUFFER_BIT;
            }
            if depth {
                self.gl.clear_depth_f32(1.0);
                bits |= glow::DEPTH_BUFFER_BIT;
            }
            if stencil {
                self.gl.clear_stencil(0);
                bits |= glow::STENCIL_BUFFER_BIT;
            }
            if bits != 0 {
                self.gl.clear(bits);
            }
        }
    }
}

/// `glEnable` or `glDisable`.
///
/// # Safety
/// `cap` must be a valid capability enum and a context must be current.
unsafe fn toggle(gl: &Gl, cap: u32, on: bool) {
    // SAFETY: forwarded from the caller's contract.
    unsafe {
        if on {
            gl.enable(cap);
        } else {
            gl.disable(cap);
        }
    }
}
