//! Full-viewport passes: the resolve of the accumulation target, flat colour fills (the
//! stencil-count view draws one per count, stencil-tested) and the copy to a window.

use crate::passes::ProgramRecipe;
use crate::settings::{FrameOutput, ToneMap};
use crate::shaders::{self, Chunk};
use glam::Vec3;
use glow::HasContext;
use kiln_gl::{glow, BlendState, Buffer, Compare, Factor, Gl, GlError, Program, RenderState, StateCache, StencilState, Texture2D};

const VERTEX: Chunk = Chunk { name: "fullscreen.vert", source: include_str!("fullscreen.vert") };
const RESOLVE: Chunk = Chunk { name: "resolve.frag", source: include_str!("resolve.frag") };
const FLAT: Chunk = Chunk { name: "flat.frag", source: include_str!("flat.frag") };
const COPY: Chunk = Chunk { name: "copy.frag", source: include_str!("copy.frag") };
const ATTRIBUTES: &[(u32, &str)] = &[(0, "a_position")];

/// What a resolve program writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resolve {
    /// The picture, tone mapped and sRGB-encoded.
    Picture {
        /// Its tone curve.
        curve: ToneMap,
        /// Over the sky ([`SkyView`]) instead of the background.
        sky: bool,
    },
    /// The meter and linear colour (`u_output` picks).
    Linear,
}

/// The resolve program that does `job`.
pub fn resolve_recipe(job: Resolve) -> ProgramRecipe {
    let (name, defines) = match job {
        Resolve::Picture { curve, sky } => {
            let tone = ("TONE_MAP".to_string(), (curve as u8).to_string());
            match sky {
                false => (format!("resolve-{curve:?}"), vec![tone]),
                true => (format!("resolve-{curve:?}-sky"), vec![tone, ("SKY".to_string(), "1".to_string())]),
            }
        }
        Resolve::Linear => ("resolve-linear".to_string(), vec![("LINEAR_OUTPUT".to_string(), "1".to_string())]),
    };
    ProgramRecipe { name, defines, ..ProgramRecipe::plain("", &[VERTEX], &[shaders::COLOR, shaders::TONEMAP, RESOLVE], ATTRIBUTES) }
}

/// The picture's resolves: over the background per tone curve (in `ToneMap` order), then
/// over the sky per tone curve.
fn picture_jobs() -> impl Iterator<Item = Resolve> {
    [false, true].into_iter().flat_map(|sky| ToneMap::ALL.iter().map(move |&curve| Resolve::Picture { curve, sky }))
}

/// The pass's programs: the picture's resolves ([`picture_jobs`] order), the linear
/// resolve, flat and copy, in that order.
pub fn recipes() -> Vec<ProgramRecipe> {
    let mut r: Vec<ProgramRecipe> = picture_jobs().map(resolve_recipe).collect();
    r.push(resolve_recipe(Resolve::Linear));
    r.push(ProgramRecipe::plain("flat", &[VERTEX], &[FLAT], ATTRIBUTES));
    r.push(ProgramRecipe::plain("copy", &[VERTEX], &[COPY], ATTRIBUTES));
    r
}

/// What the resolve writes and how.
pub struct ResolveParams {
    /// The target's size in pixels.
    pub size: [f32; 2],
    /// The exposure the accumulated light was drawn with (taken back out for the meter and
    /// linear output).
    pub exposure_ev: f32,
    /// The tone curve of the picture.
    pub tone_map: ToneMap,
    /// The picture, the meter or linear colour.
    pub output: FrameOutput,
    /// Written where nothing was drawn (the picture only, without `sky`).
    pub background: [f32; 4],
    /// Drawn where nothing was (the picture only), instead of the background.
    pub sky: Option<SkyView>,
}

/// The sky as the resolve draws it: its radiance exposed, and the world direction through
/// each pixel (`forward + x * right + y * up` at NDC `(x, y)`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyView {
    /// The world direction through the image's centre.
    pub forward: Vec3,
    /// What a step of 1 in NDC x adds to the direction.
    pub right: Vec3,
    /// What a step of 1 in NDC y adds to the direction.
    pub up: Vec3,
    /// Exposed radiance towards the horizon (and below it).
    pub horizon: Vec3,
    /// Exposed radiance straight up.
    pub zenith: Vec3,
}

impl SkyView {
    /// `sky` seen by `camera` in an image of aspect `aspect`, exposed by 2^`exposure_ev`.
    /// An orthographic camera sees the sky the same way through every pixel.
    pub fn new(sky: &kiln_scene::Sky, camera: &kiln_scene::Camera, aspect: f32, exposure_ev: f32) -> Self {
        // The view matrix's rows are the camera's axes in world space.
        let axis = |row: usize| camera.view.row(row).truncate().normalize_or_zero();
        let (x, y) = match camera.projection {
            kiln_scene::Projection::Perspective { fov_y, .. } => {
                let t = (fov_y * 0.5).tan();
                (t * aspect, t)
            }
            kiln_scene::Projection::Orthographic { .. } => (0.0, 0.0),
        };
        let exposure = exposure_ev.exp2();
        Self { forward: -axis(2), right: axis(0) * x, up: axis(1) * y, horizon: sky.horizon * exposure, zenith: sky.zenith * exposure }
    }
}

/// Stencil counts 1..6 in distinct colours; 7 and more (and wrapped negatives) in white.
const COUNT_COLORS: [[f32; 3]; 7] =
    [[0.2, 0.4, 1.0], [0.1, 0.9, 0.3], [1.0, 0.9, 0.1], [1.0, 0.5, 0.0], [1.0, 0.1, 0.1], [0.9, 0.1, 0.9], [1.0, 1.0, 1.0]];

/// The full-screen programs and the one triangle that covers the viewport.
pub struct FullscreenPass {
    /// The picture's resolves, in [`picture_jobs`] order.
    picture: Vec<Program>,
    /// The resolve of the meter and linear colour.
    linear: Program,
    flat: Program,
    copy: Program,
    triangle: Buffer,
}

impl FullscreenPass {
    /// Builds the programs and the triangle.
    pub fn new(gl: &Gl) -> Result<Self, GlError> {
        let build = |r: ProgramRecipe| {
            let s = r.compose();
            Program::new(gl, &s.name, &s.vertex, &s.fragment, s.attributes)
        };
        let mut programs = recipes().into_iter().map(build).collect::<Result<Vec<_>, _>>()?;
        // In `recipes` order: the curves' resolves, then the linear resolve, flat and copy.
        let (copy, flat, linear) = (programs.pop().expect("copy"), programs.pop().expect("flat"), programs.pop().expect("linear"));
        let picture = programs;
        debug_assert_eq!(picture.len(), 2 * ToneMap::ALL.len());
        let corners: [f32; 6] = [-1.0, -1.0, 3.0, -1.0, -1.0, 3.0];
        let bytes: Vec<u8> = corners.iter().flat_map(|f| f.to_le_bytes()).collect();
        let triangle = Buffer::new(gl, glow::ARRAY_BUFFER, &bytes, glow::STATIC_DRAW)?;
        Ok(Self { picture, linear, flat, copy, triangle })
    }

    /// Resolves the exposed, premultiplied `scene` into the bound target as `p` says.
    pub fn resolve(&self, gl: &Gl, state: &mut StateCache, scene: &Texture2D, p: &ResolveParams) {
        state.apply(&RenderState::FULLSCREEN);
        let sky = p.sky.filter(|_| p.output == FrameOutput::Picture);
        let program = match p.output {
            FrameOutput::Picture => &self.picture[p.tone_map as usize + if sky.is_some() { ToneMap::ALL.len() } else { 0 }],
            _ => &self.linear,
        };
        program.use_program();
        scene.bind(0);
        program.set_i32("u_scene", 0);
        program.set_vec2("u_size", p.size);
        program.set_f32("u_exposureEv", p.exposure_ev);
        if p.output != FrameOutput::Picture {
            program.set_f32("u_output", p.output as u8 as f32);
        }
        program.set_vec4("u_background", p.background);
        if let Some(v) = sky {
            program.set_vec3("u_forward", v.forward.to_array());
            program.set_vec3("u_right", v.right.to_array());
            program.set_vec3("u_up", v.up.to_array());
            program.set_vec3("u_skyHorizon", v.horizon.to_array());
            program.set_vec3("u_skyZenith", v.zenith.to_array());
        }
        self.draw(gl);
    }

    /// Copies `image` into the bound target (a window's default framebuffer).
    pub fn copy(&self, gl: &Gl, state: &mut StateCache, image: &Texture2D, size: [f32; 2]) {
        state.apply(&RenderState::FULLSCREEN);
        self.copy.use_program();
        image.bind(0);
        self.copy.set_i32("u_image", 0);
        self.copy.set_vec2("u_size", size);
        self.draw(gl);
    }

    /// The stencil view: one translucent fill per count, tested with stencil EQUAL (LEQUAL
    /// for the last colour: counts of 7 and above).
    pub fn stencil_counts(&self, gl: &Gl, state: &mut StateCache) {
        self.flat.use_program();
        let blend =
            BlendState { reverse_subtract: false, color: (Factor::SrcAlpha, Factor::OneMinusSrcAlpha), alpha: (Factor::Zero, Factor::One) };
        for (i, c) in COUNT_COLORS.iter().enumerate() {
            let count = i as i32 + 1;
            let compare = if count < COUNT_COLORS.len() as i32 { Compare::Equal } else { Compare::LessEqual };
            state.apply(&RenderState { stencil: Some(StencilState::test(compare, count)), blend: Some(blend), ..RenderState::FULLSCREEN });
            self.flat.set_vec4("u_color", [c[0], c[1], c[2], 0.65]);
            self.draw(gl);
        }
    }

    /// Draws the triangle with whichever program is bound.
    fn draw(&self, gl: &Gl) {
        self.triangle.bind();
        // SAFETY: attribute 0 reads two floats per vertex from the bound three-vertex buffer.
        unsafe {
            for loc in 1..8 {
                gl.disable_vertex_attrib_array(loc);
            }
            gl.enable_vertex_attrib_array(0);
            gl.vertex_attrib_pointer_f32(0, 2, glow::FLOAT, false, 0, 0);
            gl.draw_arrays(glow::TRIANGLES, 0, 3);
        }
    }
}
