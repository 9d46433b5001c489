//! The probes view (`--view probes`): over the baked frame, before the resolve, every light
//! probe as a small sphere shaded per pixel by its own SH (the `probes.glsl` chunk the
//! surfaces read, so a sphere shows what a small white diffuse object there would), and every
//! edge of the tetrahedral mesh as a line (`GL_LINES`), both depth tested against the scene.
//! A sphere's radius is a fifth of the mesh's median edge, so neighbours never touch.

use crate::passes::ProgramRecipe;
use crate::shaders::{self, Chunk};
use glow::HasContext;
use kiln_gl::{glow, Buffer, Gl, GlError, Program, RenderState, StateCache};
use kiln_probes::{ProbeField, EDGES};

const SPHERE_VERTEX: Chunk = Chunk { name: "probe-sphere.vert", source: include_str!("sphere.vert") };
const SPHERE_FRAGMENT: Chunk = Chunk { name: "probe-sphere.frag", source: include_str!("sphere.frag") };
const LINE_VERTEX: Chunk = Chunk { name: "probe-line.vert", source: include_str!("line.vert") };
const LINE_FRAGMENT: Chunk = Chunk { name: "probe-line.frag", source: include_str!("line.frag") };
const ATTRIBUTES: &[(u32, &str)] = &[(0, "a_position")];

/// The edges' colour: a dim blue-grey, linear, before exposure.
pub const LINE_COLOR: [f32; 4] = [0.02, 0.03, 0.05, 1.0];
/// A sphere's radius over the median edge of the mesh.
pub const RADIUS_OVER_EDGE: f32 = 0.2;
/// Rings and segments of the unit sphere.
const RINGS: u16 = 12;
const SEGMENTS: u16 = 24;

/// The view's programs: the spheres', then the lines'.
pub fn recipes() -> Vec<ProgramRecipe> {
    vec![
        ProgramRecipe::plain("probe-spheres", &[SPHERE_VERTEX], &[shaders::PROBES, SPHERE_FRAGMENT], ATTRIBUTES),
        ProgramRecipe::plain("probe-lines", &[LINE_VERTEX], &[LINE_FRAGMENT], ATTRIBUTES),
    ]
}

/// A unit sphere: positions (its normals too) and u16 triangles.
fn unit_sphere() -> (Vec<f32>, Vec<u16>) {
    let mut p = Vec::new();
    for r in 0..=RINGS {
        let theta = std::f32::consts::PI * r as f32 / RINGS as f32;
        for s in 0..=SEGMENTS {
            let phi = std::f32::consts::TAU * s as f32 / SEGMENTS as f32;
            p.extend([theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin()]);
        }
    }
    let mut t = Vec::new();
    let at = |r: u16, s: u16| r * (SEGMENTS + 1) + s;
    for r in 0..RINGS {
        for s in 0..SEGMENTS {
            t.extend([at(r, s), at(r + 1, s), at(r + 1, s + 1), at(r, s), at(r + 1, s + 1), at(r, s + 1)]);
        }
    }
    (p, t)
}

/// Each edge of `field`'s mesh once, as two xyz endpoints.
pub fn edge_vertices(field: &ProbeField) -> Vec<f32> {
    let mut edges: Vec<(u32, u32)> = field.tets.iter().flat_map(|t| EDGES.map(|(a, b)| (t[a].min(t[b]), t[a].max(t[b])))).collect();
    edges.sort_unstable();
    edges.dedup();
    edges.iter().flat_map(|&(a, b)| [field.positions[a as usize], field.positions[b as usize]]).flat_map(|p| p.to_array()).collect()
}

/// The spheres' radius for `field` ([`RADIUS_OVER_EDGE`] of the median edge; a tenth of a
/// metre for a field without tetrahedra).
pub fn sphere_radius(field: &ProbeField) -> f32 {
    let mut lengths: Vec<f32> =
        edge_vertices(field).chunks_exact(6).map(|e| glam::Vec3::from_slice(&e[0..3]).distance(glam::Vec3::from_slice(&e[3..6]))).collect();
    if lengths.is_empty() {
        return 0.1;
    }
    let mid = lengths.len() / 2;
    RADIUS_OVER_EDGE * *lengths.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// The view's programs, its sphere, and the last field's lines.
pub struct ProbesPass {
    spheres: Program,
    lines: Program,
    sphere: (Buffer, Buffer, i32),
    /// The field the line buffer holds (its address), the buffer, its vertex count and the
    /// spheres' radius.
    edges: Option<(usize, Buffer, i32, f32)>,
}

impl ProbesPass {
    /// Builds the programs and the sphere.
    pub fn new(gl: &Gl) -> Result<Self, GlError> {
        let build = |r: &ProgramRecipe| {
            let v = r.compose();
            Program::new(gl, &v.name, &v.vertex, &v.fragment, v.attributes)
        };
        let r = recipes();
        let (p, t) = unit_sphere();
        let vertices = Buffer::new(gl, glow::ARRAY_BUFFER, &f32_bytes(&p), glow::STATIC_DRAW)?;
        let indices =
            Buffer::new(gl, glow::ELEMENT_ARRAY_BUFFER, &t.iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<u8>>(), glow::STATIC_DRAW)?;
        Ok(Self { spheres: build(&r[0])?, lines: build(&r[1])?, sphere: (vertices, indices, t.len() as i32), edges: None })
    }

    /// Draws `field`'s probes and edges into the bound target, seen through `view_proj`.
    pub fn draw(&mut self, gl: &Gl, state: &mut StateCache, field: &ProbeField, view_proj: &glam::Mat4) -> Result<(), GlError> {
        let key = field as *const ProbeField as usize;
        if self.edges.as_ref().is_none_or(|e| e.0 != key) {
            let v = edge_vertices(field);
            let buffer = Buffer::new(gl, glow::ARRAY_BUFFER, &f32_bytes(&v), glow::STATIC_DRAW)?;
            self.edges = Some((key, buffer, (v.len() / 3) as i32, sphere_radius(field)));
        }
        let (_, edges, edge_vertices, radius) = self.edges.as_ref().expect("made above");
        state.apply(&RenderState::OPAQUE);
        let vp = view_proj.to_cols_array();
        self.spheres.use_program();
        self.spheres.set_mat4("u_viewProjection", &vp);
        self.spheres.set_f32("u_radius", *radius);
        bind_positions(gl, &self.sphere.0);
        self.sphere.1.bind();
        for (p, sh) in field.positions.iter().zip(&field.sh) {
            self.spheres.set_vec3("u_center", p.to_array());
            let flat: Vec<f32> = sh.0.iter().flat_map(|c| c.to_array()).collect();
            self.spheres.set_vec3_array("u_sh", &flat);
            // SAFETY: the bound index buffer holds `self.sphere.2` u16 indices into the bound
            // vertex buffer.
            unsafe { gl.draw_elements(glow::TRIANGLES, self.sphere.2, glow::UNSIGNED_SHORT, 0) };
        }
        // Lines neither write depth nor hide the spheres they end in.
        state.apply(&RenderState {
            depth: kiln_gl::DepthState { write: false, ..RenderState::OPAQUE.depth },
            cull: kiln_gl::Cull::Off,
            ..RenderState::OPAQUE
        });
        self.lines.use_program();
        self.lines.set_mat4("u_viewProjection", &vp);
        self.lines.set_vec4("u_color", LINE_COLOR);
        bind_positions(gl, edges);
        // SAFETY: the bound buffer holds `edge_vertices` xyz vertices, two per line.
        unsafe { gl.draw_arrays(glow::LINES, 0, *edge_vertices) };
        Ok(())
    }
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Attribute 0 from `buffer` (xyz floats), the others off.
fn bind_positions(gl: &Gl, buffer: &Buffer) {
    buffer.bind();
    // SAFETY: attribute 0 reads three floats per vertex from offset 0 of the bound buffer.
    unsafe {
        for loc in 1..8 {
            gl.disable_vertex_attrib_array(loc);
        }
        gl.enable_vertex_attrib_array(0);
        gl.vertex_attrib_pointer_f32(0, 3, glow::FLOAT, false, 0, 0);
    }
}
