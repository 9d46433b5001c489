//! Headless EGL: Mesa's surfaceless platform first, then the EGL device platform (GPU
//! drivers without a display server), then the default display.

use crate::error::INSTALL_HINT;
use crate::{Gl, GlError};
use khronos_egl as egl;
use std::rc::Rc;

const PLATFORM_SURFACELESS_MESA: egl::Enum = 0x31DD;
const PLATFORM_DEVICE_EXT: egl::Enum = 0x313F;

type Egl = egl::DynamicInstance<egl::EGL1_4>;

/// A GLES2 context with no window. Rendering goes into a [`crate::RenderTarget`].
///
/// Dropping it destroys the context and surface but never calls `eglTerminate`: the display
/// is process-wide and another thread (a test harness) may still be using it.
pub struct HeadlessContext {
    egl: Egl,
    display: egl::Display,
    context: egl::Context,
    surface: Option<egl::Surface>,
    gl: Gl,
    /// Which EGL platform gave the display, for `kiln info --gl` and bench reports.
    pub platform: &'static str,
}

impl HeadlessContext {
    /// Loads libEGL, tries each headless platform in turn and returns the first GLES2 context,
    /// made current on this thread; the error lists why each platform failed.
    pub fn new() -> Result<Self, GlError> {
        // SAFETY: loading libEGL runs its initialisers; that is what it is for.
        let egl =
            unsafe { Egl::load_required() }.map_err(|e| GlError::NoContext(format!("cannot load libEGL.so.1 ({e}); {INSTALL_HINT}")))?;
        let mut reasons = Vec::new();
        for (platform, display) in candidate_displays(&egl, &mut reasons) {
            match create_on(&egl, display) {
                Ok((context, surface)) => {
                    // SAFETY: the context was just made current, so eglGetProcAddress returns
                    // its entry points (or null, which glow treats as missing); `egl` outlives
                    // the loader, which glow calls only during this call.
                    let gl = unsafe {
                        glow::Context::from_loader_function(|name| egl.get_proc_address(name).map_or(std::ptr::null(), |f| f as *const _))
                    };
                    return Ok(Self { egl, display, context, surface, gl: Rc::new(gl), platform });
                }
                Err(e) => reasons.push(format!("{platform}: {e}")),
            }
        }
        Err(GlError::NoContext(format!("{}; {INSTALL_HINT}", reasons.join("; "))))
    }

    /// The address of the GL or EGL entry point `name` (null when the driver lacks it), for
    /// loaders beyond glow's (see [`crate::DebugOutput::enable`]).
    pub fn proc_address(&self, name: &str) -> *const std::ffi::c_void {
        self.egl.get_proc_address(name).map_or(std::ptr::null(), |f| f as *const _)
    }

    /// The GL function table; resources clone it to keep the context alive.
    pub fn gl(&self) -> &Gl {
        &self.gl
    }
}

impl Drop for HeadlessContext {
    fn drop(&mut self) {
        let _ = self.egl.make_current(self.display, None, None, None);
        if let Some(s) = self.surface.take() {
            let _ = self.egl.destroy_surface(self.display, s);
        }
        let _ = self.egl.destroy_context(self.display, self.context);
    }
}

/// Displays to try, in order, each initialised.
fn candidate_displays(egl: &Egl, reasons: &mut Vec<String>) -> Vec<(&'static str, egl::Display)> {
    let mut out = Vec::new();
    let init = |name: &'static str, d: Result<egl::Display, String>, out: &mut Vec<_>, reasons: &mut Vec<String>| match d {
        Ok(d) => match egl.initialize(d) {
            Ok(_) => out.push((name, d)),
            Err(e) => reasons.push(format!("{name}: eglInitialize failed ({e})")),
        },
        Err(e) => reasons.push(format!("{name}: {e}")),
    };
    match egl.upcast::<egl::EGL1_5>() {
        Some(egl15) => {
            // SAFETY: a valid platform enum with the default display and an empty,
            // ATTRIB_NONE-terminated attribute list that outlives the call.
            let d = unsafe { egl15.get_platform_display(PLATFORM_SURFACELESS_MESA, egl::DEFAULT_DISPLAY, &[egl::ATTRIB_NONE]) };
            init("surfaceless", d.map_err(|e| e.to_string()), &mut out, reasons);
            for device in query_devices(egl) {
                // SAFETY: `device` came from eglQueryDevicesEXT for this EGL, and the attribute
                // list is empty, ATTRIB_NONE-terminated and outlives the call.
                let d = unsafe { egl15.get_platform_display(PLATFORM_DEVICE_EXT, device, &[egl::ATTRIB_NONE]) };
                init("device", d.map_err(|e| e.to_string()), &mut out, reasons);
            }
        }
        None => reasons.push("EGL 1.5 (eglGetPlatformDisplay) is not available".into()),
    }
    if out.is_empty() {
        // SAFETY: EGL_DEFAULT_DISPLAY is always a valid native display argument.
        let d = unsafe { egl.get_display(egl::DEFAULT_DISPLAY) }.ok_or_else(|| "eglGetDisplay failed".to_string());
        init("default display", d, &mut out, reasons);
    }
    out
}

/// EGL devices from `eglQueryDevicesEXT`, when the driver has it.
fn query_devices(egl: &Egl) -> Vec<egl::NativeDisplayType> {
    type QueryDevices = unsafe extern "system" fn(i32, *mut *mut std::ffi::c_void, *mut i32) -> u32;
    let Some(f) = egl.get_proc_address("eglQueryDevicesEXT") else { return Vec::new() };
    // SAFETY: eglQueryDevicesEXT has exactly this signature (EGL_EXT_device_enumeration).
    let query: QueryDevices = unsafe { std::mem::transmute(f) };
    let mut devices = [std::ptr::null_mut(); 8];
    let mut n = 0;
    // SAFETY: `devices` has room for the `devices.len()` entries the driver may write, and
    // `n` is a valid out-pointer; both outlive the call.
    if unsafe { query(devices.len() as i32, devices.as_mut_ptr(), &mut n) } == 0 {
        return Vec::new();
    }
    devices[..n.clamp(0, 8) as usize].to_vec()
}

/// Chooses an ES2 config with depth 24 and stencil 8, creates the context and makes it
/// current: on a 1x1 pbuffer when the config allows, else with no surface at all.
fn create_on(egl: &Egl, display: egl::Display) -> Result<(egl::Context, Option<egl::Surface>), String> {
    egl.bind_api(egl::OPENGL_ES_API).map_err(|e| format!("eglBindAPI(GLES) failed ({e})"))?;
    let config_for = |surface_type: egl::Int| {
        let attribs = [
            egl::SURFACE_TYPE,
            surface_type,
            egl::RENDERABLE_TYPE,
            egl::OPENGL_ES2_BIT,
            egl::RED_SIZE,
            8,
            egl::GREEN_SIZE,
            8,
            egl::BLUE_SIZE,
            8,
            egl::ALPHA_SIZE,
            8,
            egl::DEPTH_SIZE,
            24,
            egl::STENCIL_SIZE,
            8,
            egl::NONE,
        ];
        egl.choose_first_config(display, &attribs).ok().flatten()
    };
    let (config, pbuffer) = match config_for(egl::PBUFFER_BIT) {
        Some(c) => (c, true),
        None => (config_for(0).ok_or("no EGL config with OpenGL ES 2, RGBA8, depth 24 and stencil 8")?, false),
    };
    let context = egl
        .create_context(display, config, None, &[egl::CONTEXT_CLIENT_VERSION, 2, egl::NONE])
        .map_err(|e| format!("eglCreateContext(ES 2) failed ({e})"))?;
    let surface = if pbuffer {
        Some(
            egl.create_pbuffer_surface(display, config, &[egl::WIDTH, 1, egl::HEIGHT, 1, egl::NONE])
                .map_err(|e| format!("eglCreatePbufferSurface failed ({e})"))?,
        )
    } else {
        None
    };
    egl.make_current(display, surface, surface, Some(context)).map_err(|e| format!("eglMakeCurrent failed ({e})"))?;
    Ok((context, surface))
}
