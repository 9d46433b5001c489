//! A shadow caster's volume data on the GPU: the doubled vertex buffer (w = 1 and w <= 0
//! copies) and an index buffer refilled per volume with the silhouette sides and, for
//! z-fail, the caps the front end extracted (`front::shadows`).

use crate::front::shadows::Volume;
use kiln_gl::{glow, Buffer, Gl, GlError, RenderState};
use kiln_shadow::CasterMesh;

/// Offset of the caps behind the caster's surface: they coincide with it, and the volume
/// may come from CPU-skinned positions while the surface comes from the GPU's skinning.
pub const CAP_OFFSET: (f32, f32) = (1.0, 2.0);

/// One caster's buffers.
pub struct GpuCaster {
    vertices: Buffer,
    indices: Buffer,
    /// u32 indices (else u16: the front end keeps such casters under 32,768 vertices).
    wide: bool,
    /// The pose version (`CasterMeshes::get`) the vertex buffer holds.
    version: u64,
}

impl GpuCaster {
    /// Buffers for a caster mesh at pose `version`.
    pub fn new(gl: &Gl, wide: bool, mesh: &CasterMesh, version: u64) -> Result<Self, GlError> {
        let vertices = Buffer::new(gl, glow::ARRAY_BUFFER, &vertex_bytes(mesh), glow::DYNAMIC_DRAW)?;
        let indices = Buffer::new(gl, glow::ELEMENT_ARRAY_BUFFER, &[], glow::STREAM_DRAW)?;
        Ok(Self { vertices, indices, wide, version })
    }

    /// Re-uploads the positions where the mesh's pose is newer than the buffer's.
    pub fn update(&mut self, mesh: &CasterMesh, version: u64) {
        if version != self.version {
            self.vertices.update(&vertex_bytes(mesh), glow::DYNAMIC_DRAW);
            self.version = version;
        }
    }

    /// Draws a volume: its sides under `sides_state`, and its caps (where it has them) under
    /// the same state pushed back by a small offset.
    pub fn draw(&mut self, gl: &Gl, state: &mut kiln_gl::StateCache, sides_state: &RenderState, volume: &Volume) {
        use glow::HasContext;
        let all = &volume.indices;
        if all.is_empty() {
            return;
        }
        let (bytes, ty, size): (Vec<u8>, u32, usize) = if self.wide {
            (all.iter().flat_map(|i| i.to_le_bytes()).collect(), glow::UNSIGNED_INT, 4)
        } else {
            (all.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), glow::UNSIGNED_SHORT, 2)
        };
        self.indices.update(&bytes, glow::STREAM_DRAW);
        self.vertices.bind();
        // Sides first, exactly where they are: an offset would push a side that runs close
        // to its caster's own back face behind it, and lose that self-shadow.
        let sides = volume.side_indices();
        // SAFETY: attribute 0 reads four floats per vertex from the bound vertex buffer, which
        // holds every vertex the indices name; the index ranges lie inside the bound index
        // buffer just filled with the volume's indices.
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
            if all.len() > sides {
                state.apply(&RenderState { polygon_offset: Some(CAP_OFFSET), ..*sides_state });
                gl.draw_elements(glow::TRIANGLES, (all.len() - sides) as i32, ty, (sides * size) as i32);
            }
        }
    }
}

fn vertex_bytes(mesh: &CasterMesh) -> Vec<u8> {
    mesh.volume_vertices().iter().flatten().flat_map(|f| f.to_le_bytes()).collect()
}
