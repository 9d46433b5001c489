//! kiln's OpenGL ES 2.0 backend.
//!
//! Everything here speaks GLES2 and nothing newer: `#version 100` shaders, limits queried
//! and honoured, extensions checked before use. On Mesa, which hands out an ES 3.2 context
//! even when 2.0 is asked for, [`Capabilities`] can be forced down to the GLES2 minimums
//! (`KILN_GLES2_MINIMUMS=1`) so the small-GPU paths run on llvmpipe too.
//!
//! Resources ([`Program`], [`Texture2D`], [`TextureCube`], [`RenderTarget`], [`Buffer`]) own their GL object and
//! delete it on drop; they hold an `Rc` of the context, so they cannot outlive it.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]
// The one crate that makes raw GL state calls (clippy.toml keeps them out of every other).
#![allow(clippy::disallowed_methods)]

mod buffer;
mod caps;
mod context;
mod cube;
mod debug;
mod error;
mod gl;
mod program;
mod state;
mod target;
mod texture;
mod window;

pub use buffer::Buffer;
pub use caps::Capabilities;
pub use context::HeadlessContext;
pub use cube::{CubeTexels, TextureCube};
pub use debug::{check_step, DebugMessage, DebugOutput};
pub use error::{check_errors, GlError};
pub use gl::Gl;
pub use glow;
pub use program::{compose_source, compose_source_with_extensions, Program, ShaderStage};
pub use state::{BlendState, Compare, Cull, DepthState, Factor, Rect, RenderState, StateCache, StencilOp, StencilOps, StencilState};
pub use target::{ColorFormat, RenderTarget};
pub use texture::{upload_plan, MinFilter, SamplerState, Texture2D, UploadPlan, WrapMode};
pub use window::{bind_default_framebuffer, disable_framebuffer_srgb, read_default_framebuffer};
