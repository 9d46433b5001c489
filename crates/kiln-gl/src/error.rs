/// Backend failures. `Display` is one line; shader errors carry the driver log and the
/// offending source lines in `details`.
#[derive(Debug, thiserror::Error)]
pub enum GlError {
    #[error("no OpenGL ES 2.0 context: {0}")]
    NoContext(String),
    #[error("{stage} shader of {program:?} failed to compile: {summary}")]
    Compile { program: String, stage: &'static str, summary: String, details: String },
    #[error("program {program:?} failed to link: {summary}")]
    Link { program: String, summary: String, details: String },
    #[error("framebuffer incomplete: {0}")]
    Framebuffer(String),
    #[error("{0}")]
    Unsupported(String),
}

impl GlError {
    /// The driver log and source excerpt, for shader errors.
    pub fn details(&self) -> Option<&str> {
        match self {
            GlError::Compile { details, .. } | GlError::Link { details, .. } => Some(details),
            _ => None,
        }
    }
}

/// What to install when EGL or a GLES2 driver is missing (Debian/Ubuntu package names).
pub const INSTALL_HINT: &str =
    "install libegl1 libgles2 libegl-mesa0 libgl1-mesa-dri (Debian/Ubuntu) or your GPU vendor's EGL/GLES2 driver";
