use crate::{Gl, GlError};
use glow::HasContext;

/// A vertex or index buffer, filled once (STATIC_DRAW) or refilled per frame.
pub struct Buffer {
    gl: Gl,
    /// The GL buffer object; owned, deleted on drop.
    pub raw: glow::Buffer,
    /// The binding point it is used on (`ARRAY_BUFFER` or `ELEMENT_ARRAY_BUFFER`).
    pub target: u32,
    /// Size of the current contents in bytes.
    pub len_bytes: usize,
}

impl Buffer {
    /// Creates a buffer and uploads `data` with the `usage` hint (e.g. `glow::STATIC_DRAW`).
    /// `target` is `glow::ARRAY_BUFFER` or `glow::ELEMENT_ARRAY_BUFFER`. Leaves it bound.
    pub fn new(gl: &Gl, target: u32, data: &[u8], usage: u32) -> Result<Self, GlError> {
        // SAFETY: the buffer is created by this context and bound before the upload; the slice
        // outlives the call, and GL copies it before returning.
        unsafe {
            let raw = gl.create_buffer().map_err(GlError::Object)?;
            gl.bind_buffer(target, Some(raw));
            gl.buffer_data_u8_slice(target, data, usage);
            Ok(Self { gl: gl.clone(), raw, target, len_bytes: data.len() })
        }
    }

    /// Binds it to its target.
    pub fn bind(&self) {
        // SAFETY: plain state call on the current context with a buffer this context created
        // and that is alive while `self` is; no client memory.
        unsafe { self.gl.bind_buffer(self.target, Some(self.raw)) }
    }

    /// Replaces the whole contents (size may change).
    pub fn update(&mut self, data: &[u8], usage: u32) {
        // SAFETY: the buffer is bound before the upload and the slice outlives the call (GL
        // copies it before returning).
        unsafe {
            self.gl.bind_buffer(self.target, Some(self.raw));
            self.gl.buffer_data_u8_slice(self.target, data, usage);
        }
        self.len_bytes = data.len();
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the buffer was created by this context (which the `Rc` keeps alive) and is
        // deleted once, here.
        unsafe { self.gl.delete_buffer(self.raw) }
    }
}
