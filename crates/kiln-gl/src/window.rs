//! The default framebuffer (a window's): the few raw state calls a presenter needs, here so
//! that raw GL state calls stay inside kiln-gl (clippy.toml's disallowed methods).

use crate::Gl;
use glow::HasContext;

/// `GL_FRAMEBUFFER_SRGB_EXT` (EXT_sRGB_write_control).
const FRAMEBUFFER_SRGB: u32 = 0x8DB9;

/// Binds the default framebuffer and sets the viewport to `width` x `height` pixels. Leaves
/// the state cache's view of other state as it was (it does not track these two).
pub fn bind_default_framebuffer(gl: &Gl, width: u32, height: u32) {
    // SAFETY: binds framebuffer 0 and sets the viewport; no client memory.
    unsafe {
        gl.bind_framebuffer(glow::FRAMEBUFFER, None);
        gl.viewport(0, 0, width as i32, height as i32);
    }
}

/// Turns off the framebuffer's own sRGB encoding where EXT_sRGB_write_control lets it start
/// enabled (GLES windows): kiln's resolve encodes already.
pub fn disable_framebuffer_srgb(gl: &Gl) {
    if gl.supported_extensions().contains("GL_EXT_sRGB_write_control") {
        // SAFETY: a plain state call on the current context, the extension checked above.
        unsafe { gl.disable(FRAMEBUFFER_SRGB) }
    }
}

/// The default framebuffer's RGBA8 pixels, `width` x `height`, row 0 at the bottom.
pub fn read_default_framebuffer(gl: &Gl, width: u32, height: u32) -> Vec<u8> {
    let mut pixels = vec![0u8; (width * height * 4) as usize];
    // SAFETY: `pixels` holds exactly width x height RGBA bytes, PACK_ALIGNMENT-proof at 4 per
    // pixel, and outlives the call.
    unsafe {
        gl.bind_framebuffer(glow::FRAMEBUFFER, None);
        gl.read_pixels(0, 0, width as i32, height as i32, glow::RGBA, glow::UNSIGNED_BYTE, glow::PixelPackData::Slice(Some(&mut pixels)));
    }
    pixels
}
