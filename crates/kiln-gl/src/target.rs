//! Offscreen render targets: a colour texture (RGBA8, or RGBA16F for linear light
//! accumulation) plus, optionally, a packed depth-stencil renderbuffer on both the depth and the
//! stencil attachment points (stencil shadow volumes need both).

use crate::{Capabilities, Gl, GlError, SamplerState, Texture2D};
use glow::HasContext;

/// DEPTH24_STENCIL8_OES (OES_packed_depth_stencil); same value as ES3's DEPTH24_STENCIL8.
const DEPTH24_STENCIL8_OES: u32 = 0x88F0;
/// HALF_FLOAT_OES (OES_texture_half_float); ES3's HALF_FLOAT has another value.
pub(crate) const HALF_FLOAT_OES: u32 = 0x8D61;

/// What a render target's colour buffer holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorFormat {
    /// 8-bit RGBA; always available.
    Rgba8,
    /// Half-float RGBA; needs [`Capabilities::half_float_target`].
    Rgba16F,
}

/// An offscreen framebuffer with its colour texture and depth/stencil renderbuffers, all
/// owned and deleted on drop.
pub struct RenderTarget {
    gl: Gl,
    /// The GL framebuffer object.
    pub fbo: glow::Framebuffer,
    /// The colour attachment, sampleable by later passes.
    pub color: Texture2D,
    renderbuffers: Vec<glow::Renderbuffer>,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// False when only separate depth and stencil buffers could be had, or no stencil at all.
    pub has_stencil: bool,
}

impl RenderTarget {
    /// An RGBA8 target with depth and stencil.
    pub fn new(gl: &Gl, caps: &Capabilities, width: u32, height: u32) -> Result<Self, GlError> {
        Self::with_format(gl, caps, width, height, ColorFormat::Rgba8, true)
    }

    /// A target with the given colour format, and depth and stencil when `depth_stencil`
    /// (packed when the GPU has OES_packed_depth_stencil, else separate, else depth only; see
    /// [`RenderTarget::has_stencil`]). Sizes of 0 or above the GPU's limits are refused.
    pub fn with_format(
        gl: &Gl,
        caps: &Capabilities,
        width: u32,
        height: u32,
        format: ColorFormat,
        depth_stencil: bool,
    ) -> Result<Self, GlError> {
        let (max_w, max_h) = caps.max_render_size();
        if width == 0 || height == 0 || width > max_w || height > max_h {
            return Err(GlError::Unsupported(format!("a {width}x{height} render target exceeds this GPU's limit of {max_w}x{max_h}")));
        }
        let color = match format {
            ColorFormat::Rgba8 => Texture2D::new_rgba8(gl, width, height, None, SamplerState::CLAMPED_NEAREST, false),
            ColorFormat::Rgba16F => Texture2D::new_empty(gl, width, height, HALF_FLOAT_OES, SamplerState::CLAMPED_NEAREST),
        }?;
        // SAFETY: the framebuffer and renderbuffers are created by this context and bound
        // before they are configured or attached; the colour texture is alive (it moves into
        // the target). No client memory is read.
        unsafe {
            let fbo = gl.create_framebuffer().map_err(GlError::Unsupported)?;
            gl.bind_framebuffer(glow::FRAMEBUFFER, Some(fbo));
            gl.framebuffer_texture_2d(glow::FRAMEBUFFER, glow::COLOR_ATTACHMENT0, glow::TEXTURE_2D, Some(color.raw), 0);
            let mut target = Self { gl: gl.clone(), fbo, color, renderbuffers: Vec::new(), width, height, has_stencil: true };
            let storage = |format: u32| -> Result<glow::Renderbuffer, GlError> {
                let rb = gl.create_renderbuffer().map_err(GlError::Unsupported)?;
                gl.bind_renderbuffer(glow::RENDERBUFFER, Some(rb));
                gl.renderbuffer_storage(glow::RENDERBUFFER, format, width as i32, height as i32);
                Ok(rb)
            };
            if !depth_stencil {
                target.has_stencil = false;
            } else if caps.packed_depth_stencil() {
                let rb = storage(DEPTH24_STENCIL8_OES)?;
                target.renderbuffers.push(rb);
                gl.framebuffer_renderbuffer(glow::FRAMEBUFFER, glow::DEPTH_ATTACHMENT, glow::RENDERBUFFER, Some(rb));
                gl.framebuffer_renderbuffer(glow::FRAMEBUFFER, glow::STENCIL_ATTACHMENT, glow::RENDERBUFFER, Some(rb));
            } else {
                // Core GLES2 formats; many GPUs refuse this pair, so fall back to depth only.
                let depth = storage(glow::DEPTH_COMPONENT16)?;
                let stencil = storage(glow::STENCIL_INDEX8)?;
                target.renderbuffers.extend([depth, stencil]);
                gl.framebuffer_renderbuffer(glow::FRAMEBUFFER, glow::DEPTH_ATTACHMENT, glow::RENDERBUFFER, Some(depth));
                gl.framebuffer_renderbuffer(glow::FRAMEBUFFER, glow::STENCIL_ATTACHMENT, glow::RENDERBUFFER, Some(stencil));
                if gl.check_framebuffer_status(glow::FRAMEBUFFER) != glow::FRAMEBUFFER_COMPLETE {
                    gl.framebuffer_renderbuffer(glow::FRAMEBUFFER, glow::STENCIL_ATTACHMENT, glow::RENDERBUFFER, None);
                    target.has_stencil = false;
                }
            }
            // Storage the driver could not allocate leaves an incomplete framebuffer behind;
            // say why rather than only that.
            let mut out_of_memory = false;
            for _ in 0..16 {
                match gl.get_error() {
                    glow::NO_ERROR => break,
                    glow::OUT_OF_MEMORY => out_of_memory = true,
                    _ => {}
                }
            }
            if out_of_memory {
                return Err(GlError::Unsupported(format!(
                    "cannot allocate a {width}x{height} render target: the GPU is out of memory (GL_OUT_OF_MEMORY)"
                )));
            }
            let status = gl.check_framebuffer_status(glow::FRAMEBUFFER);
            if status != glow::FRAMEBUFFER_COMPLETE {
                return Err(GlError::Framebuffer(format!("status 0x{status:04X} for {width}x{height}")));
            }
            Ok(target)
        }
    }

    /// Binds it as the framebuffer and sets the viewport to its whole size.
    pub fn bind(&self) {
        // SAFETY: plain state calls on the current context with a framebuffer this context
        // created and that is alive while `self` is; no client memory.
        unsafe {
            self.gl.bind_framebuffer(glow::FRAMEBUFFER, Some(self.fbo));
            self.gl.viewport(0, 0, self.width as i32, self.height as i32);
        }
    }

    /// The colour buffer as RGBA8 with row 0 at the top (GL's row 0 is the bottom).
    pub fn read_rgba8(&self) -> Vec<u8> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut pixels = vec![0u8; w * h * 4];
        // SAFETY: `pixels` holds exactly w * h * 4 bytes, which is what an RGBA/UNSIGNED_BYTE
        // read of w x h writes at PACK_ALIGNMENT 1 (set here), and it outlives the call.
        unsafe {
            self.gl.bind_framebuffer(glow::FRAMEBUFFER, Some(self.fbo));
            self.gl.pixel_store_i32(glow::PACK_ALIGNMENT, 1);
            self.gl.read_pixels(0, 0, w as i32, h as i32, glow::RGBA, glow::UNSIGNED_BYTE, glow::PixelPackData::Slice(Some(&mut pixels)));
        }
        let row = w * 4;
        let mut flipped = vec![0u8; pixels.len()];
        for y in 0..h {
            flipped[y * row..(y + 1) * row].copy_from_slice(&pixels[(h - 1 - y) * row..(h - y) * row]);
        }
        flipped
    }
}

impl Drop for RenderTarget {
    fn drop(&mut self) {
        // SAFETY: the framebuffer and renderbuffers were created by this context (which the
        // `Rc` keeps alive) and are deleted once, here (the renderbuffers are drained); the
        // colour texture deletes itself.
        unsafe {
            self.gl.delete_framebuffer(self.fbo);
            for rb in self.renderbuffers.drain(..) {
                self.gl.delete_renderbuffer(rb);
            }
        }
    }
}
