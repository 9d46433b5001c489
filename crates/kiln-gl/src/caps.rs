//! What the context can do, queried once. The renderer reads limits from here, never from GL.

use glow::HasContext;
use std::collections::BTreeSet;

/// GLES2's guaranteed minimums (OpenGL ES 2.0 spec, table 6.20).
pub mod minimums {
    /// `GL_MAX_VERTEX_UNIFORM_VECTORS`: vec4 uniforms in a vertex shader.
    pub const MAX_VERTEX_UNIFORM_VECTORS: u32 = 128;
    /// `GL_MAX_FRAGMENT_UNIFORM_VECTORS`: vec4 uniforms in a fragment shader.
    pub const MAX_FRAGMENT_UNIFORM_VECTORS: u32 = 16;
    /// `GL_MAX_VERTEX_ATTRIBS`: vertex attributes.
    pub const MAX_VERTEX_ATTRIBS: u32 = 8;
    /// `GL_MAX_TEXTURE_IMAGE_UNITS`: textures a fragment shader can sample.
    pub const MAX_TEXTURE_IMAGE_UNITS: u32 = 8;
    /// `GL_MAX_CUBE_MAP_TEXTURE_SIZE`: the largest cube map face side.
    pub const MAX_CUBE_MAP_TEXTURE_SIZE: u32 = 16;
    /// `GL_MAX_VARYING_VECTORS`: vec4 varyings between the stages.
    pub const MAX_VARYING_VECTORS: u32 = 8;
}

/// Extensions GLES2 does not guarantee and that kiln has a fallback for. With the minimums
/// forced they are hidden, so the fallbacks run (u16 index splitting, NPOT resampling).
const OPTIONAL_WITH_FALLBACK: &[&str] = &[
    "GL_OES_element_index_uint",
    "GL_OES_texture_npot",
    "GL_ARB_texture_non_power_of_two",
    "GL_OES_texture_half_float",
    "GL_OES_texture_half_float_linear",
    "GL_EXT_color_buffer_half_float",
    "GL_EXT_shader_texture_lod",
    "GL_OES_standard_derivatives",
];

/// The context's identity strings, extensions and limits, queried once so that every size and
/// feature decision reads the same numbers (and the forced GLES2 minimums apply everywhere).
#[derive(Clone, Debug)]
pub struct Capabilities {
    /// `GL_VERSION`.
    pub version: String,
    /// `GL_RENDERER`.
    pub renderer: String,
    /// `GL_VENDOR`.
    pub vendor: String,
    /// `GL_SHADING_LANGUAGE_VERSION`.
    pub shading_language: String,
    /// `GL_EXTENSIONS`, split (minus the optional ones when the minimums are forced).
    pub extensions: BTreeSet<String>,
    /// `GL_MAX_VERTEX_UNIFORM_VECTORS`: bounds the joint palette per skinned batch.
    pub max_vertex_uniform_vectors: u32,
    /// `GL_MAX_FRAGMENT_UNIFORM_VECTORS`.
    pub max_fragment_uniform_vectors: u32,
    /// `GL_MAX_VERTEX_ATTRIBS`.
    pub max_vertex_attribs: u32,
    /// `GL_MAX_TEXTURE_IMAGE_UNITS`: textures one fragment shader can sample.
    pub max_texture_image_units: u32,
    /// `GL_MAX_VARYING_VECTORS`.
    pub max_varying_vectors: u32,
    /// `GL_MAX_TEXTURE_SIZE`: the largest texture side.
    pub max_texture_size: u32,
    /// `GL_MAX_RENDERBUFFER_SIZE`: the largest renderbuffer side.
    pub max_renderbuffer_size: u32,
    /// `GL_MAX_CUBE_MAP_TEXTURE_SIZE`: the largest cube map face side (reflection probes
    /// larger than it leave out their sharpest levels).
    pub max_cube_map_texture_size: u32,
    /// `GL_MAX_VIEWPORT_DIMS`: the largest viewport, width and height.
    pub max_viewport_dims: [u32; 2],
    /// True when the limits above were clamped to the GLES2 minimums.
    pub forced_minimums: bool,
}

impl Capabilities {
    /// Queries the current context. `force_minimums` clamps the limits to what every GLES2 GPU
    /// guarantees and hides the optional extensions that kiln has a fallback for.
    pub fn query(gl: &glow::Context, force_minimums: bool) -> Self {
        // SAFETY: plain queries on the current context with valid enums; glow copies the
        // returned strings, so no client memory is kept.
        unsafe {
            let int = |p| gl.get_parameter_i32(p).max(0) as u32;
            let ext_string = gl.get_parameter_string(glow::EXTENSIONS);
            let mut caps = Self {
                version: gl.get_parameter_string(glow::VERSION),
                renderer: gl.get_parameter_string(glow::RENDERER),
                vendor: gl.get_parameter_string(glow::VENDOR),
                shading_language: gl.get_parameter_string(glow::SHADING_LANGUAGE_VERSION),
                extensions: ext_string.split_whitespace().map(String::from).collect(),
                max_vertex_uniform_vectors: int(glow::MAX_VERTEX_UNIFORM_VECTORS),
                max_fragment_uniform_vectors: int(glow::MAX_FRAGMENT_UNIFORM_VECTORS),
                max_vertex_attribs: int(glow::MAX_VERTEX_ATTRIBS),
                max_texture_image_units: int(glow::MAX_TEXTURE_IMAGE_UNITS),
                max_varying_vectors: int(glow::MAX_VARYING_VECTORS),
                max_texture_size: int(glow::MAX_TEXTURE_SIZE),
                max_renderbuffer_size: int(glow::MAX_RENDERBUFFER_SIZE),
                max_cube_map_texture_size: int(glow::MAX_CUBE_MAP_TEXTURE_SIZE),
                max_viewport_dims: {
                    let mut dims = [0i32; 2];
                    gl.get_parameter_i32_slice(glow::MAX_VIEWPORT_DIMS, &mut dims);
                    dims.map(|d| d.max(0) as u32)
                },
                forced_minimums: false,
            };
            if force_minimums {
                caps.force_minimums();
            }
            // Tests of the paths for small GPUs: a smaller texture limit than the driver's.
            if let Some(n) = std::env::var("KILN_MAX_TEXTURE_SIZE").ok().and_then(|v| v.parse::<u32>().ok()) {
                caps.max_texture_size = caps.max_texture_size.min(n.max(1));
            }
            caps
        }
    }

    /// `KILN_GLES2_MINIMUMS=1` (or `true`) in the environment.
    pub fn minimums_requested() -> bool {
        matches!(std::env::var("KILN_GLES2_MINIMUMS").as_deref(), Ok("1") | Ok("true") | Ok("yes"))
    }

    /// Clamps the limits to the GLES2 [`minimums`] and hides the optional extensions kiln has
    /// a fallback for, so the small-GPU paths run on any driver.
    pub fn force_minimums(&mut self) {
        use minimums::*;
        self.max_vertex_uniform_vectors = self.max_vertex_uniform_vectors.min(MAX_VERTEX_UNIFORM_VECTORS);
        self.max_fragment_uniform_vectors = self.max_fragment_uniform_vectors.min(MAX_FRAGMENT_UNIFORM_VECTORS);
        self.max_vertex_attribs = self.max_vertex_attribs.min(MAX_VERTEX_ATTRIBS);
        self.max_texture_image_units = self.max_texture_image_units.min(MAX_TEXTURE_IMAGE_UNITS);
        self.max_varying_vectors = self.max_varying_vectors.min(MAX_VARYING_VECTORS);
        self.max_cube_map_texture_size = self.max_cube_map_texture_size.min(MAX_CUBE_MAP_TEXTURE_SIZE);
        for e in OPTIONAL_WITH_FALLBACK {
            self.extensions.remove(*e);
        }
        self.forced_minimums = true;
    }

    /// The largest render target kiln can draw into, width and height: the smallest of the
    /// texture, renderbuffer and viewport limits (a side past any of them makes an incomplete
    /// framebuffer or a clipped picture).
    pub fn max_render_size(&self) -> (u32, u32) {
        let side = self.max_renderbuffer_size.min(self.max_texture_size);
        // A driver that reports no viewport limit (0) is not believed to have none at all.
        let [vw, vh] = self.max_viewport_dims.map(|d| if d == 0 { side } else { d });
        (side.min(vw), side.min(vh))
    }

    /// Whether the extension `ext` (e.g. `"GL_OES_texture_npot"`) is advertised.
    pub fn has(&self, ext: &str) -> bool {
        self.extensions.contains(ext)
    }

    /// 32-bit indices (OES_element_index_uint); without it meshes are split to u16 batches.
    pub fn element_index_uint(&self) -> bool {
        self.has("GL_OES_element_index_uint")
    }

    /// Full NPOT support: repeat wrap and mipmaps on NPOT textures (OES_texture_npot).
    pub fn full_npot(&self) -> bool {
        self.has("GL_OES_texture_npot") || self.has("GL_ARB_texture_non_power_of_two")
    }

    /// DEPTH24_STENCIL8_OES renderbuffers (OES_packed_depth_stencil).
    pub fn packed_depth_stencil(&self) -> bool {
        self.has("GL_OES_packed_depth_stencil")
    }

    /// RGBA16F colour attachments (OES_texture_half_float + EXT_color_buffer_half_float):
    /// light passes then accumulate linear light without 8-bit banding.
    pub fn half_float_target(&self) -> bool {
        self.has("GL_OES_texture_half_float") && self.has("GL_EXT_color_buffer_half_float")
    }

    /// RGBA16F textures that filter linearly (OES_texture_half_float + its `_linear`): light
    /// maps then filter in linear light, exactly, instead of as RGBM bytes.
    pub fn half_float_linear_textures(&self) -> bool {
        self.has("GL_OES_texture_half_float") && self.has("GL_OES_texture_half_float_linear")
    }

    /// Explicit LOD in fragment shaders (EXT_shader_texture_lod: `textureCubeLodEXT`), so a
    /// reflection probe's mip level follows roughness exactly; without it, a bias.
    pub fn shader_texture_lod(&self) -> bool {
        self.has("GL_EXT_shader_texture_lod")
    }

    /// `dFdx`/`dFdy` in fragment shaders (OES_standard_derivatives): without an explicit LOD,
    /// a reflection probe's bias can then cancel the level the GPU derives, so the level read
    /// is still the one roughness asks for.
    pub fn standard_derivatives(&self) -> bool {
        self.has("GL_OES_standard_derivatives")
    }

    /// A human-readable report, one fact per line.
    pub fn report(&self) -> String {
        format!(
            "GL_VERSION: {}\nGL_RENDERER: {}\nGL_VENDOR: {}\nGL_SHADING_LANGUAGE_VERSION: {}\n\
             MAX_VERTEX_UNIFORM_VECTORS: {}\nMAX_FRAGMENT_UNIFORM_VECTORS: {}\nMAX_VERTEX_ATTRIBS: {}\n\
             MAX_TEXTURE_IMAGE_UNITS: {}\nMAX_VARYING_VECTORS: {}\nMAX_TEXTURE_SIZE: {}\n\
             MAX_RENDERBUFFER_SIZE: {}\nMAX_VIEWPORT_DIMS: {}x{}\nGLES2 minimums forced: {}\nOES_element_index_uint: {}\nNPOT (full): {}\nOES_packed_depth_stencil: {}\n\
             half-float render targets: {}\nhalf-float filtered textures: {}\nextensions ({}): {}",
            self.version,
            self.renderer,
            self.vendor,
            self.shading_language,
            self.max_vertex_uniform_vectors,
            self.max_fragment_uniform_vectors,
            self.max_vertex_attribs,
            self.max_texture_image_units,
            self.max_varying_vectors,
            self.max_texture_size,
            self.max_renderbuffer_size,
            self.max_viewport_dims[0],
            self.max_viewport_dims[1],
            self.forced_minimums,
            self.element_index_uint(),
            self.full_npot(),
            self.packed_depth_stencil(),
            self.half_float_target(),
            self.half_float_linear_textures(),
            self.extensions.len(),
            self.extensions.iter().cloned().collect::<Vec<_>>().join(" ")
        )
    }
}
