//! Full-viewport passes: the resolve of the accumulation target and flat colour fills (the
//! stencil-count view draws one per count, stencil-tested).

use crate::shaders::{self, VariantSource};
use glow::HasContext;
use kiln_gl::{compose_source, glow, Buffer, Gl, GlError, Program, ShaderStage};

const VERTEX: &str = include_str!("fullscreen.vert");
const RESOLVE: &str = include_str!("resolve.frag");
const FLAT: &str = include_str!("flat.frag");
const COPY: &str = include_str!("copy.frag");
const ATTRIBUTES: &[(u32, &str)] = &[(0, "a_position")];

pub fn variants() -> Vec<VariantSource> {
    let v = compose_source(ShaderStage::Vertex, &[], &[VERTEX]);
    vec![
        VariantSource {
            name: "resolve".into(),
            vertex: v.clone(),
            fragment: compose_source(ShaderStage::Fragment, &[], &[shaders::COLOR, RESOLVE]),
            attributes: ATTRIBUTES,
        },
        VariantSource {
            name: "flat".into(),
            vertex: v.clone(),
            fragment: compose_source(ShaderStage::Fragment, &[], &[FLAT]),
            attributes: ATTRIBUTES,
        },
        VariantSource {
            name: "copy".into(),
            vertex: v,
            fragment: compose_source(ShaderStage::Fragment, &[], &[COPY]),
            attributes: ATTRIBUTES,
        },
    ]
}

pub struct FullscreenPass {
    pub resolve: Program,
    pub flat: Program,
    pub copy: Program,
    triangle: Buffer,
}

impl FullscreenPass {
    pub fn new(gl: &Gl) -> Result<Self, GlError> {
        let mut v = variants().into_iter();
        let mut build = || {
            let s = v.next().unwrap();
            Program::new(gl, &s.name, &s.vertex, &s.fragment, s.attributes)
        };
        let (resolve, flat, copy) = (build()?, build()?, build()?);
        let corners: [f32; 6] = [-1.0, -1.0, 3.0, -1.0, -1.0, 3.0];
        let bytes: Vec<u8> = corners.iter().flat_map(|f| f.to_le_bytes()).collect();
        let triangle = Buffer::new(gl, glow::ARRAY_BUFFER, &bytes, glow::STATIC_DRAW).map_err(GlError::Unsupported)?;
        Ok(Self { resolve, flat, copy, triangle })
    }

    /// Draws the triangle with whichever program is bound.
    pub fn draw(&self, gl: &Gl) {
        self.triangle.bind();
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
