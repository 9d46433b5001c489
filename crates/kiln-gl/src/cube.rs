//! Cube map textures (`GL_TEXTURE_CUBE_MAP`), for reflection probes: six square faces per
//! mip level, every level uploaded (no generated mipmaps: each level is prefiltered for its
//! own roughness), clamped at the edges and filtered trilinearly.
//!
//! GLES2 cube maps are not seamless: a fetch near a face's edge filters within that face
//! only, with its edge texels clamped (ES 2.0, section 3.7.7). Callers that compare against
//! a CPU reference leave the texels at face edges out.

use crate::{Gl, GlError};
use glow::HasContext;

/// The texel type of a cube's faces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CubeTexels<'a> {
    /// RGBA8, four bytes per texel.
    Rgba8(&'a [u8]),
    /// RGBA half floats (`f16` bit patterns, four per texel), type HALF_FLOAT_OES; the caller
    /// checked [`crate::Capabilities::half_float_linear_textures`].
    Rgba16F(&'a [u16]),
}

impl CubeTexels<'_> {
    fn texels(&self) -> usize {
        match self {
            CubeTexels::Rgba8(b) => b.len() / 4,
            CubeTexels::Rgba16F(h) => h.len() / 4,
        }
    }
}

/// A cube map texture with a complete mip chain.
pub struct TextureCube {
    gl: Gl,
    /// The GL texture object; owned, deleted on drop.
    pub raw: glow::Texture,
    /// Texels on a side of level 0.
    pub size: u32,
    /// Mip levels uploaded (`log2(size) + 1`).
    pub levels: u32,
}

impl TextureCube {
    /// Uploads `levels[k][f]`, level k's face f in GL's order (`GL_TEXTURE_CUBE_MAP_POSITIVE_X
    /// + f`), each `size >> k` square with row 0 first as [`crate::Texture2D::new_rgba8`]. The
    /// chain must be complete down to 1x1 (GLES2 samples an incomplete mipmapped cube as
    /// black) and `size` a power of two.
    pub fn new(gl: &Gl, size: u32, levels: &[[CubeTexels; 6]]) -> Result<Self, GlError> {
        if !size.is_power_of_two() || levels.len() != size.trailing_zeros() as usize + 1 {
            return Err(GlError::Object(format!(
                "a cube map of side {size} needs a power-of-two side and {} levels, got {}",
                size.max(1).ilog2() + 1,
                levels.len()
            )));
        }
        for (k, faces) in levels.iter().enumerate() {
            let side = (size >> k) as usize;
            if let Some(f) = faces.iter().position(|t| t.texels() != side * side) {
                return Err(GlError::Object(format!("cube level {k} face {f} holds {} texels, expected {side}x{side}", faces[f].texels())));
            }
        }
        // SAFETY: the texture is created by this context and bound before it is filled; each
        // face's data holds exactly side * side texels of its type (checked above) at
        // UNPACK_ALIGNMENT 1 and outlives the call (GL copies it before returning).
        unsafe {
            let raw = gl.create_texture().map_err(GlError::Object)?;
            gl.bind_texture(glow::TEXTURE_CUBE_MAP, Some(raw));
            gl.pixel_store_i32(glow::UNPACK_ALIGNMENT, 1);
            for (k, faces) in levels.iter().enumerate() {
                let side = (size >> k) as i32;
                for (f, texels) in faces.iter().enumerate() {
                    let halves: Vec<u8>;
                    let (ty, bytes) = match texels {
                        CubeTexels::Rgba8(b) => (glow::UNSIGNED_BYTE, *b),
                        CubeTexels::Rgba16F(h) => {
                            halves = h.iter().flat_map(|h| h.to_ne_bytes()).collect();
                            (crate::target::HALF_FLOAT_OES, &halves[..])
                        }
                    };
                    gl.tex_image_2d(
                        glow::TEXTURE_CUBE_MAP_POSITIVE_X + f as u32,
                        k as i32,
                        glow::RGBA as i32,
                        side,
                        side,
                        0,
                        glow::RGBA,
                        ty,
                        glow::PixelUnpackData::Slice(Some(bytes)),
                    );
                }
            }
            gl.tex_parameter_i32(glow::TEXTURE_CUBE_MAP, glow::TEXTURE_MIN_FILTER, glow::LINEAR_MIPMAP_LINEAR as i32);
            gl.tex_parameter_i32(glow::TEXTURE_CUBE_MAP, glow::TEXTURE_MAG_FILTER, glow::LINEAR as i32);
            gl.tex_parameter_i32(glow::TEXTURE_CUBE_MAP, glow::TEXTURE_WRAP_S, glow::CLAMP_TO_EDGE as i32);
            gl.tex_parameter_i32(glow::TEXTURE_CUBE_MAP, glow::TEXTURE_WRAP_T, glow::CLAMP_TO_EDGE as i32);
            Ok(Self { gl: gl.clone(), raw, size, levels: levels.len() as u32 })
        }
    }

    /// Binds to texture unit `unit`.
    pub fn bind(&self, unit: u32) {
        // SAFETY: plain state calls on the current context with a texture this context created
        // and that is alive while `self` is; no client memory.
        unsafe {
            self.gl.active_texture(glow::TEXTURE0 + unit);
            self.gl.bind_texture(glow::TEXTURE_CUBE_MAP, Some(self.raw));
        }
    }
}

impl Drop for TextureCube {
    fn drop(&mut self) {
        // SAFETY: the texture was created by this context (which the `Rc` keeps alive) and is
        // deleted once, here.
        unsafe { self.gl.delete_texture(self.raw) }
    }
}
