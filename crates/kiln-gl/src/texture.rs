//! 2D textures under the GLES2 NPOT rules.
//!
//! GLES2 without OES_texture_npot samples a non-power-of-two texture only with CLAMP_TO_EDGE
//! and without mipmaps (otherwise it reads as black). [`upload_plan`] decides, per texture,
//! whether to keep it NPOT with a clamped, unmipmapped sampler (when that is what the sampler
//! asked for anyway) or to resample it to a power of two first.

use crate::{Capabilities, Gl, GlError};
use glow::HasContext;

/// How texture coordinates outside [0, 1] wrap (glTF's sampler wrap modes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrapMode {
    /// Tile (`GL_REPEAT`).
    Repeat,
    /// Tile, mirroring every other copy (`GL_MIRRORED_REPEAT`).
    MirroredRepeat,
    /// Clamp to the edge texel (`GL_CLAMP_TO_EDGE`; the only mode GLES2 allows on NPOT).
    ClampToEdge,
}

/// The minification filter (glTF's `minFilter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MinFilter {
    /// Nearest texel, no mipmaps.
    Nearest,
    /// Bilinear, no mipmaps.
    Linear,
    /// Mipmapped: (within a level, between levels), each `true` for linear.
    Mipmap {
        /// Linear filtering within a level.
        linear: bool,
        /// Linear blending between levels.
        between_levels_linear: bool,
    },
}

/// How a texture is sampled: filters and wrap modes, set on the texture object (GLES2 has no
/// separate sampler objects).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerState {
    /// Bilinear magnification (else nearest).
    pub mag_linear: bool,
    /// The minification filter.
    pub min: MinFilter,
    /// Wrap along u.
    pub wrap_s: WrapMode,
    /// Wrap along v.
    pub wrap_t: WrapMode,
}

impl SamplerState {
    /// Bilinear, clamped, no mipmaps: what render targets and atlas pages use.
    pub const CLAMPED_LINEAR: SamplerState =
        SamplerState { mag_linear: true, min: MinFilter::Linear, wrap_s: WrapMode::ClampToEdge, wrap_t: WrapMode::ClampToEdge };

    /// Clamped, nearest: render targets read back texel for texel (the resolve), where
    /// filtering would change nothing and costs time on software rasterisers.
    pub const CLAMPED_NEAREST: SamplerState =
        SamplerState { mag_linear: false, min: MinFilter::Nearest, wrap_s: WrapMode::ClampToEdge, wrap_t: WrapMode::ClampToEdge };

    /// True when the minification filter reads mipmaps.
    pub fn mipmapped(&self) -> bool {
        matches!(self.min, MinFilter::Mipmap { .. })
    }

    fn repeats(&self) -> bool {
        self.wrap_s != WrapMode::ClampToEdge || self.wrap_t != WrapMode::ClampToEdge
    }
}

/// How a texture of a given size is uploaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UploadPlan {
    /// Resample to this size first (powers of two), or upload as is.
    pub resize_to: Option<(u32, u32)>,
    /// Generate mipmaps after the upload.
    pub mipmaps: bool,
    /// The sampler actually set (NPOT textures kept NPOT are forced to clamp, no mipmaps).
    pub sampler: SamplerState,
}

/// The GLES2 NPOT decision for a `width` x `height` texture sampled with `sampler`.
pub fn upload_plan(width: u32, height: u32, sampler: SamplerState, caps: &Capabilities) -> UploadPlan {
    let max = caps.max_texture_size.max(64);
    let pot = width.is_power_of_two() && height.is_power_of_two();
    if (pot || caps.full_npot()) && width <= max && height <= max {
        return UploadPlan { resize_to: None, mipmaps: sampler.mipmapped(), sampler };
    }
    if !sampler.repeats() && !sampler.mipmapped() && width <= max && height <= max {
        return UploadPlan { resize_to: None, mipmaps: false, sampler };
    }
    // Round to the nearest power of two (not always up) so a 1025-wide texture does not double.
    let round = |n: u32| {
        let up = n.next_power_of_two();
        let down = up / 2;
        (if down > 0 && n - down < up - n { down } else { up }).clamp(1, max)
    };
    UploadPlan { resize_to: Some((round(width), round(height))), mipmaps: sampler.mipmapped(), sampler }
}

/// An RGBA8 texture.
pub struct Texture2D {
    gl: Gl,
    /// The GL texture object; owned, deleted on drop.
    pub raw: glow::Texture,
    /// Width in texels (level 0).
    pub width: u32,
    /// Height in texels (level 0).
    pub height: u32,
}

fn gl_wrap(w: WrapMode) -> i32 {
    (match w {
        WrapMode::Repeat => glow::REPEAT,
        WrapMode::MirroredRepeat => glow::MIRRORED_REPEAT,
        WrapMode::ClampToEdge => glow::CLAMP_TO_EDGE,
    }) as i32
}

fn gl_min(m: MinFilter) -> i32 {
    (match m {
        MinFilter::Nearest => glow::NEAREST,
        MinFilter::Linear => glow::LINEAR,
        MinFilter::Mipmap { linear: false, between_levels_linear: false } => glow::NEAREST_MIPMAP_NEAREST,
        MinFilter::Mipmap { linear: true, between_levels_linear: false } => glow::LINEAR_MIPMAP_NEAREST,
        MinFilter::Mipmap { linear: false, between_levels_linear: true } => glow::NEAREST_MIPMAP_LINEAR,
        MinFilter::Mipmap { linear: true, between_levels_linear: true } => glow::LINEAR_MIPMAP_LINEAR,
    }) as i32
}

impl Texture2D {
    /// Uploads RGBA8 pixels (row 0 first; GL's row 0 is the bottom, so UV v=0 meets row 0 as
    /// glTF expects). The caller has applied [`upload_plan`]'s resize; `mipmaps` generates levels.
    pub fn new_rgba8(
        gl: &Gl,
        width: u32,
        height: u32,
        pixels: Option<&[u8]>,
        sampler: SamplerState,
        mipmaps: bool,
    ) -> Result<Self, GlError> {
        if let Some(p) = pixels {
            if p.len() != (width * height * 4) as usize {
                return Err(GlError::Object(format!("texture data is {} bytes, expected {}", p.len(), width * height * 4)));
            }
        }
        Self::upload(gl, width, height, glow::UNSIGNED_BYTE, pixels, sampler, mipmaps)
    }

    /// Uploads RGBA half floats (`f16` bit patterns, four per texel, row 0 first as
    /// [`Self::new_rgba8`]), type HALF_FLOAT_OES; the caller checked
    /// [`crate::Capabilities::half_float_linear_textures`] before asking for linear filtering.
    pub fn new_rgba16f(gl: &Gl, width: u32, height: u32, halves: &[u16], sampler: SamplerState) -> Result<Self, GlError> {
        if halves.len() != (width * height * 4) as usize {
            return Err(GlError::Object(format!("texture data is {} halves, expected {}", halves.len(), width * height * 4)));
        }
        let bytes: Vec<u8> = halves.iter().flat_map(|h| h.to_ne_bytes()).collect();
        Self::upload(gl, width, height, crate::target::HALF_FLOAT_OES, Some(&bytes), sampler, false)
    }

    /// An RGBA texture of component type `ty` from `data`, already checked to hold exactly
    /// `width * height` texels of it (or none), with `sampler`'s state.
    fn upload(
        gl: &Gl,
        width: u32,
        height: u32,
        ty: u32,
        data: Option<&[u8]>,
        sampler: SamplerState,
        mipmaps: bool,
    ) -> Result<Self, GlError> {
        // SAFETY: the texture is created by this context and bound before it is filled;
        // `data`, when given, holds exactly width * height texels of type `ty` (the callers
        // check) at UNPACK_ALIGNMENT 1, and outlives the call (GL copies it before returning).
        unsafe {
            let raw = gl.create_texture().map_err(GlError::Object)?;
            gl.bind_texture(glow::TEXTURE_2D, Some(raw));
            gl.pixel_store_i32(glow::UNPACK_ALIGNMENT, 1);
            gl.tex_image_2d(
                glow::TEXTURE_2D,
                0,
                glow::RGBA as i32,
                width as i32,
                height as i32,
                0,
                glow::RGBA,
                ty,
                glow::PixelUnpackData::Slice(data),
            );
            let min = if mipmaps { sampler.min } else { strip_mipmaps(sampler.min) };
            gl.tex_parameter_i32(glow::TEXTURE_2D, glow::TEXTURE_MIN_FILTER, gl_min(min));
            gl.tex_parameter_i32(
                glow::TEXTURE_2D,
                glow::TEXTURE_MAG_FILTER,
                if sampler.mag_linear { glow::LINEAR } else { glow::NEAREST } as i32,
            );
            gl.tex_parameter_i32(glow::TEXTURE_2D, glow::TEXTURE_WRAP_S, gl_wrap(sampler.wrap_s));
            gl.tex_parameter_i32(glow::TEXTURE_2D, glow::TEXTURE_WRAP_T, gl_wrap(sampler.wrap_t));
            if mipmaps {
                gl.generate_mipmap(glow::TEXTURE_2D);
            }
            Ok(Self { gl: gl.clone(), raw, width, height })
        }
    }

    /// An RGBA texture of component type `ty` (e.g. HALF_FLOAT_OES) with no contents, for
    /// render targets.
    pub fn new_empty(gl: &Gl, width: u32, height: u32, ty: u32, sampler: SamplerState) -> Result<Self, GlError> {
        // Render targets are read texel for texel or filtered at one level, never repeated:
        // the minification filter follows the magnification one, and both wraps clamp.
        let min = if sampler.mag_linear { MinFilter::Linear } else { MinFilter::Nearest };
        let target = SamplerState { min, wrap_s: WrapMode::ClampToEdge, wrap_t: WrapMode::ClampToEdge, ..sampler };
        Self::upload(gl, width, height, ty, None, target, false)
    }

    /// Binds to texture unit `unit`.
    pub fn bind(&self, unit: u32) {
        // SAFETY: plain state calls on the current context with a texture this context created
        // and that is alive while `self` is; no client memory.
        unsafe {
            self.gl.active_texture(glow::TEXTURE0 + unit);
            self.gl.bind_texture(glow::TEXTURE_2D, Some(self.raw));
        }
    }
}

fn strip_mipmaps(m: MinFilter) -> MinFilter {
    match m {
        MinFilter::Mipmap { linear: true, .. } => MinFilter::Linear,
        MinFilter::Mipmap { linear: false, .. } => MinFilter::Nearest,
        other => other,
    }
}

impl Drop for Texture2D {
    fn drop(&mut self) {
        // SAFETY: the texture was created by this context (which the `Rc` keeps alive) and is
        // deleted once, here.
        unsafe { self.gl.delete_texture(self.raw) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caps(npot: bool) -> Capabilities {
        Capabilities {
            version: String::new(),
            renderer: String::new(),
            vendor: String::new(),
            shading_language: String::new(),
            extensions: if npot { ["GL_OES_texture_npot".to_string()].into() } else { Default::default() },
            max_vertex_uniform_vectors: 128,
            max_fragment_uniform_vectors: 16,
            max_vertex_attribs: 8,
            max_texture_image_units: 8,
            max_varying_vectors: 8,
            max_texture_size: 4096,
            max_renderbuffer_size: 4096,
            max_cube_map_texture_size: 4096,
            max_viewport_dims: [4096; 2],
            forced_minimums: false,
        }
    }

    const REPEAT_MIPS: SamplerState = SamplerState {
        mag_linear: true,
        min: MinFilter::Mipmap { linear: true, between_levels_linear: true },
        wrap_s: WrapMode::Repeat,
        wrap_t: WrapMode::Repeat,
    };

    #[test]
    fn pot_textures_keep_their_sampler_and_mipmaps() {
        let p = upload_plan(256, 64, REPEAT_MIPS, &caps(false));
        assert_eq!(p.resize_to, None);
        assert!(p.mipmaps);
    }

    #[test]
    fn npot_clamped_without_mipmaps_stays_npot() {
        let p = upload_plan(300, 200, SamplerState::CLAMPED_LINEAR, &caps(false));
        assert_eq!(p.resize_to, None);
        assert!(!p.mipmaps);
    }

    #[test]
    fn npot_that_repeats_or_mipmaps_is_resampled_to_pot() {
        let p = upload_plan(300, 200, REPEAT_MIPS, &caps(false));
        assert_eq!(p.resize_to, Some((256, 256)));
        assert!(p.mipmaps);
        let p = upload_plan(1025, 700, REPEAT_MIPS, &caps(false));
        assert_eq!(p.resize_to, Some((1024, 512)));
        // With OES_texture_npot the texture is left alone.
        assert_eq!(upload_plan(300, 200, REPEAT_MIPS, &caps(true)).resize_to, None);
    }
}
