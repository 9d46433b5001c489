use crate::Gl;
use glow::HasContext;

/// A vertex or index buffer, filled once (STATIC_DRAW) or refilled per frame.
pub struct Buffer {
    gl: Gl,
    pub raw: glow::Buffer,
    pub target: u32,
    pub len_bytes: usize,
}

impl Buffer {
    /// `target` is `glow::ARRAY_BUFFER` or `glow::ELEMENT_ARRAY_BUFFER`.
    pub fn new(gl: &Gl, target: u32, data: &[u8], usage: u32) -> Result<Self, String> {
        // SAFETY: the buffer is bound before the upload and the slice outlives the call.
        unsafe {
            let raw = gl.create_buffer()?;
            gl.bind_buffer(target, Some(raw));
            gl.buffer_data_u8_slice(target, data, usage);
            Ok(Self { gl: gl.clone(), raw, target, len_bytes: data.len() })
        }
    }

    pub fn bind(&self) {
        unsafe { self.gl.bind_buffer(self.target, Some(self.raw)) }
    }

    /// Replaces the whole contents (size may change).
    pub fn update(&mut self, data: &[u8], usage: u32) {
        unsafe {
            self.gl.bind_buffer(self.target, Some(self.raw));
            self.gl.buffer_data_u8_slice(self.target, data, usage);
        }
        self.len_bytes = data.len();
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        unsafe { self.gl.delete_buffer(self.raw) }
    }
}
