//! A shadow caster's volume data on the GPU: the doubled vertex buffer (w = 1 and w <= 0
//! copies) and an index buffer refilled per light with the silhouette sides and, for
//! z-fail, the caps.

use kiln_gl::{glow, Buffer, Capabilities, Gl, GlError, RenderState};
use kiln_shadow::{CasterMesh, VolumeParts};

/// Offset of the caps behind the caster's surface: they coincide with it, and the volume
/// may come from CPU-skinned positions while the surface comes from the GPU's skinning.
pub const CAP_OFFSET: (f32, f32) = (1.0, 2.0);

/// One caster's buffers and its CPU mesh (silhouettes are found on the CPU).
pub struct GpuCaster {
    /// The CPU mesh: adjacency and positions.
    pub mesh: CasterMesh,
    vertices: Buffer,
    indices: Buffer,
    /// u32 indices (else u16, only for casters under 32,768 vertices).
    wide: bool,
    scratch: Vec<u32>,
    /// The frame whose pose the positions hold (skinned casters re-skin once per frame).
    pub posed_in_frame: u64,
}

impl GpuCaster {
    /// `None` when the caster cannot be indexed on this GPU (too many vertices for u16).
    pub fn new(gl: &Gl, caps: &Capabilities, mesh: CasterMesh) -> Result<Option<Self>, GlError> {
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

    /// Builds and draws the volume for a light in mesh space: sides under `sides_state`,
    /// and with `parts.caps` the caps under the same state pushed back by a small offset
    /// (`parts.finite`: the volume ends at a finite distance, so a directional light's back
    /// cap is drawn too). Returns the side quad count.
    pub fn draw(
        &mut self,
        gl: &Gl,
        state: &mut kiln_gl::StateCache,
        sides_state: &RenderState,
        light_mesh_space: glam::Vec4,
        mirrored: bool,
        parts: VolumeParts,
    ) -> usize {
        use glow::HasContext;
        self.scratch.clear();
        let quads = self.mesh.volume_indices(light_mesh_space, mirrored, parts, &mut self.scratch);
        if self.scratch.is_empty() {
            return 0;
        }
        let (bytes, ty, size): (Vec<u8>, u32, usize) = if self.wide {
            (self.scratch.iter().flat_map(|i| i.to_le_bytes()).collect(), glow::UNSIGNED_INT, 4)
        } else {
            (self.scratch.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), glow::UNSIGNED_SHORT, 2)
        };
        self.indices.update(&bytes, glow::STREAM_DRAW);
        self.vertices.bind();
        // Sides first, exactly where they are: an offset would push a side that runs close
        // to its caster's own back face behind it, and lose that self-shadow.
        let sides = (quads * 6).min(self.scratch.len());
        // SAFETY: attribute 0 reads four floats per vertex from the bound vertex buffer, which
        // holds every vertex the indices name; the index ranges lie inside the bound index
        // buffer just filled with `scratch`.
        unsafe {
            for loc in 1..8 {
                gl.disable_vertex_attrib_array(loc);
            }
            gl.enable_vertex_attrib_array(0);
            gl.vertex_attrib_pointer_f32(0, 4, glow::FLOAT, false, 0, 0);
            self.indices.bind();
            if sides > 0 {
                state.apply(sides_state);
                gl.draw_elements(glow::TRIANGLES, sides as i32, ty, 0);
            }
            if self.scratch.len() > sides {
                state.apply(&RenderState { polygon_offset: Some(CAP_OFFSET), ..*sides_state });
                gl.draw_elements(glow::TRIANGLES, (self.scratch.len() - sides) as i32, ty, (sides * size) as i32);
            }
        }
        quads
    }
}

fn vertex_bytes(mesh: &CasterMesh) -> Vec<u8> {
    mesh.volume_vertices().iter().flatten().flat_map(|f| f.to_le_bytes()).collect()
}
