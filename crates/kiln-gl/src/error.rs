/// Backend failures. `Display` is one line; shader errors carry the driver log and the
/// offending source lines in `details`.
#[derive(Debug, thiserror::Error)]
pub enum GlError {
    /// No EGL display or GLES2 context could be had; the reason names each platform tried.
    #[error("no OpenGL ES 2.0 context: {0}")]
    NoContext(String),
    /// A shader stage failed to compile.
    #[error("{stage} shader of {program:?} failed to compile: {summary}")]
    Compile {
        /// The program's name.
        program: String,
        /// `"vertex"` or `"fragment"`.
        stage: &'static str,
        /// The first non-empty line of the driver log.
        summary: String,
        /// The whole driver log and the source lines it points at.
        details: String,
    },
    /// A program failed to link.
    #[error("program {program:?} failed to link: {summary}")]
    Link {
        /// The program's name.
        program: String,
        /// The first non-empty line of the driver log.
        summary: String,
        /// The whole driver log.
        details: String,
    },
    /// A render target's framebuffer is not complete.
    #[error("framebuffer incomplete: {0}")]
    Framebuffer(String),
    /// Something this GPU cannot do, or a limit it does not reach.
    #[error("{0}")]
    Unsupported(String),
    /// A GL object (buffer, texture) could not be created, or its data did not fit it.
    #[error("could not create a GL object: {0}")]
    Object(String),
    /// `glGetError` (or the KHR_debug log) reported a fault after `during` (`--gl-debug`
    /// checks after every step).
    #[error("GL error {code:#06x} ({name}) after {during}{}", .message.as_deref().map(|m| format!(": {m}")).unwrap_or_default())]
    Fault {
        /// What kiln had just done.
        during: String,
        /// The error code (0 when only the KHR_debug log reported it).
        code: u32,
        /// Its GL name.
        name: &'static str,
        /// The driver's own words, from the KHR_debug message log where the context has it.
        message: Option<String>,
    },
}

/// Reads every pending `glGetError` code; the first one becomes a [`GlError::Fault`] naming
/// `during`.
pub fn check_errors(gl: &glow::Context, during: impl FnOnce() -> String) -> Result<(), GlError> {
    use glow::HasContext;
    let mut first = None;
    // GL keeps one flag per error kind: read until NO_ERROR (bounded, in case a broken
    // driver never clears them).
    for _ in 0..16 {
        // SAFETY: glGetError has no preconditions beyond a current context.
        let code = unsafe { gl.get_error() };
        if code == glow::NO_ERROR {
            break;
        }
        first.get_or_insert(code);
    }
    match first {
        None => Ok(()),
        Some(code) => {
            let name = match code {
                glow::INVALID_ENUM => "GL_INVALID_ENUM",
                glow::INVALID_VALUE => "GL_INVALID_VALUE",
                glow::INVALID_OPERATION => "GL_INVALID_OPERATION",
                glow::INVALID_FRAMEBUFFER_OPERATION => "GL_INVALID_FRAMEBUFFER_OPERATION",
                glow::OUT_OF_MEMORY => "GL_OUT_OF_MEMORY",
                _ => "unknown",
            };
            Err(GlError::Fault { during: during(), code, name, message: None })
        }
    }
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
