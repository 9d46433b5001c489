//! The shadow-volume pass: per light, the casters' volumes into the stencil buffer with
//! two-sided stencil (glStencilOpSeparate), z-pass or z-fail per caster.

use crate::shaders::VariantSource;
use glow::HasContext;
use kiln_gl::{compose_source, glow, Buffer, Capabilities, Gl, GlError, Program, ShaderStage};
use kiln_shadow::{CasterMesh, VolumeParts};

const VERTEX: &str = include_str!("volume.vert");
const FRAGMENT: &str = include_str!("volume.frag");
const ATTRIBUTES: &[(u32, &str)] = &[(0, "a_position")];

pub fn variants() -> Vec<VariantSource> {
    vec![VariantSource {
        name: "shadow-volume".into(),
        vertex: compose_source(ShaderStage::Vertex, &[], &[VERTEX]),
        fragment: compose_source(ShaderStage::Fragment, &[], &[FRAGMENT]),
        attributes: ATTRIBUTES,
    }]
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

/// A caster's volume data on the GPU: the doubled vertex buffer and an index buffer that is
/// refilled per light.
pub struct GpuCaster {
    pub mesh: CasterMesh,
    vertices: Buffer,
    indices: Buffer,
    /// u16 indices when 32-bit ones are unavailable (only for casters under 32,768 vertices).
    wide: bool,
    scratch: Vec<u32>,
    /// The frame whose pose the positions hold (skinned casters re-skin once per frame).
    pub posed_in_frame: u64,
}

impl GpuCaster {
    /// `None` when the caster cannot be indexed on this GPU (too many vertices for u16).
    pub fn new(gl: &Gl, caps: &Capabilities, mesh: CasterMesh) -> Result<Option<Self>, String> {
        let wide = caps.element_index_uint();
        if !wide && mesh.vertex_count() * 2 > 1 << 16 {
            return Ok(None);
        }
        let vertices = Buffer::new(gl, glow::ARRAY_BUFFER, &vertex_bytes(&mesh), glow::DYNAMIC_DRAW)?;
        let indices = Buffer::new(gl, glow::ELEMENT_ARRAY_BUFFER, &[], glow::STREAM_DRAW)?;
        Ok(Some(Self { mesh, vertices, indices, wide, scratch: Vec::new(), posed_in_frame: 0 }))
    }

    /// Re-uploads positions after [`CasterMesh::set_positions`] (skinned casters).
    pub fn upload_positions(&mut self) {
        self.vertices.update(&vertex_bytes(&self.mesh), glow::DYNAMIC_DRAW);
    }

    /// Builds and draws the volume for `light_mesh_space`. Returns the side quad count.
    pub fn draw(&mut self, gl: &Gl, light_mesh_space: glam::Vec4, mirrored: bool, counting: Counting) -> usize {
        self.scratch.clear();
        let parts = VolumeParts { caps: counting == Counting::ZFail };
        let quads = self.mesh.volume_indices(light_mesh_space, mirrored, parts, &mut self.scratch);
        if self.scratch.is_empty() {
            return 0;
        }
        let (bytes, ty): (Vec<u8>, u32) = if self.wide {
            (self.scratch.iter().flat_map(|i| i.to_le_bytes()).collect(), glow::UNSIGNED_INT)
        } else {
            (self.scratch.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), glow::UNSIGNED_SHORT)
        };
        self.indices.update(&bytes, glow::STREAM_DRAW);
        self.vertices.bind();
        unsafe {
            for loc in 1..8 {
                gl.disable_vertex_attrib_array(loc);
            }
            gl.enable_vertex_attrib_array(0);
            gl.vertex_attrib_pointer_f32(0, 4, glow::FLOAT, false, 0, 0);
            self.indices.bind();
            // Sides first, exactly where they are: an offset would push a side that runs
            // close to its caster's own back face behind it, and lose that self-shadow.
            let sides = (quads * 6).min(self.scratch.len());
            gl.disable(glow::POLYGON_OFFSET_FILL);
            if sides > 0 {
                gl.draw_elements(glow::TRIANGLES, sides as i32, ty, 0);
            }
            // Caps coincide with the caster's surface: a small offset keeps them behind it
            // even when the volume comes from CPU-skinned positions and the surface from the
            // GPU's skinning.
            if self.scratch.len() > sides {
                gl.enable(glow::POLYGON_OFFSET_FILL);
                let size = if ty == glow::UNSIGNED_INT { 4 } else { 2 };
                gl.draw_elements(glow::TRIANGLES, (self.scratch.len() - sides) as i32, ty, (sides * size) as i32);
                gl.disable(glow::POLYGON_OFFSET_FILL);
            }
        }
        quads
    }
}

fn vertex_bytes(mesh: &CasterMesh) -> Vec<u8> {
    mesh.volume_vertices().iter().flatten().flat_map(|f| f.to_le_bytes()).collect()
}

pub struct ShadowVolumePass {
    pub program: Program,
}

impl ShadowVolumePass {
    pub fn new(gl: &Gl) -> Result<Self, GlError> {
        let v = &variants()[0];
        Ok(Self { program: Program::new(gl, &v.name, &v.vertex, &v.fragment, v.attributes)? })
    }

    /// Stencil state for counting: colour and depth writes off, depth test LESS (the caps
    /// of a caster coincide with its surface and must count as behind it), no culling, and
    /// the two faces' operations set separately in one pass.
    pub fn begin_counting(&self, gl: &Gl, counting: Counting) {
        unsafe {
            gl.color_mask(false, false, false, false);
            gl.depth_mask(false);
            gl.enable(glow::DEPTH_TEST);
            gl.depth_func(glow::LESS);
            gl.disable(glow::CULL_FACE);
            gl.disable(glow::BLEND);
            gl.enable(glow::STENCIL_TEST);
            gl.stencil_func(glow::ALWAYS, 0, 0xFF);
            gl.stencil_mask(0xFF);
            // The offset the caps use (see `GpuCaster::draw`).
            gl.polygon_offset(1.0, 2.0);
            match counting {
                Counting::ZPass => {
                    gl.stencil_op_separate(glow::FRONT, glow::KEEP, glow::KEEP, glow::INCR_WRAP);
                    gl.stencil_op_separate(glow::BACK, glow::KEEP, glow::KEEP, glow::DECR_WRAP);
                }
                Counting::ZFail => {
                    gl.stencil_op_separate(glow::BACK, glow::KEEP, glow::INCR_WRAP, glow::KEEP);
                    gl.stencil_op_separate(glow::FRONT, glow::KEEP, glow::DECR_WRAP, glow::KEEP);
                }
            }
        }
    }

    pub fn end_counting(&self, gl: &Gl) {
        unsafe {
            gl.disable(glow::POLYGON_OFFSET_FILL);
            gl.color_mask(true, true, true, true);
            gl.depth_mask(true);
            gl.enable(glow::CULL_FACE);
        }
    }
}
