//! KHR_debug: the driver's own account of what went wrong, read after every frame step when
//! `--gl-debug` is on.
//!
//! glow's `get_debug_message_log` calls the unsuffixed `glGetDebugMessageLog` (core in GL 4.3
//! and GLES 3.2, absent from a GLES2 context's entry points) and returns entries whose fields
//! are private, so kiln loads the `KHR`-suffixed entry points itself, which is what
//! GL_KHR_debug names on OpenGL ES, falling back to the unsuffixed names a GL 4.3 driver has.

use crate::GlError;
use glow::HasContext;
use std::collections::BTreeSet;
use std::ffi::c_void;

const DEBUG_OUTPUT: u32 = 0x92E0;
const DEBUG_OUTPUT_SYNCHRONOUS: u32 = 0x8242;
const MAX_DEBUG_MESSAGE_LENGTH: u32 = 0x9143;
const DONT_CARE: u32 = 0x1100;
const TYPE_ERROR: u32 = 0x824C;
const SEVERITY_NOTIFICATION: u32 = 0x826B;

type Control = unsafe extern "system" fn(u32, u32, u32, i32, *const u32, u8);
type GetLog = unsafe extern "system" fn(u32, i32, *mut u32, *mut u32, *mut u32, *mut u32, *mut i32, *mut u8) -> u32;

/// One message from the driver's log.
#[derive(Clone, Debug, PartialEq)]
pub struct DebugMessage {
    /// `GL_DEBUG_SOURCE_*`.
    pub source: u32,
    /// `GL_DEBUG_TYPE_*`.
    pub kind: u32,
    /// The driver's message id.
    pub id: u32,
    /// `GL_DEBUG_SEVERITY_*`.
    pub severity: u32,
    /// The message.
    pub text: String,
}

impl DebugMessage {
    /// A `GL_DEBUG_TYPE_ERROR` message: an API call failed.
    pub fn is_error(&self) -> bool {
        self.kind == TYPE_ERROR
    }

    /// What the message is about, in words: "error", "performance", ...
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            0x824C => "error",
            0x824D => "deprecated behaviour",
            0x824E => "undefined behaviour",
            0x824F => "portability",
            0x8250 => "performance",
            0x8268 => "marker",
            _ => "other",
        }
    }

    /// How serious the driver thinks it is.
    pub fn severity_name(&self) -> &'static str {
        match self.severity {
            0x9146 => "high",
            0x9147 => "medium",
            0x9148 => "low",
            _ => "notification",
        }
    }
}

/// The KHR_debug message log of one context.
pub struct DebugOutput {
    control: Control,
    get_log: GetLog,
    max_length: u32,
}

impl std::fmt::Debug for DebugOutput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DebugOutput").field("max_length", &self.max_length).finish()
    }
}

impl DebugOutput {
    /// Loads the message log's entry points when the context advertises `GL_KHR_debug`
    /// (`extensions`, as [`crate::Capabilities::extensions`] has them); `None` without the
    /// extension or the entry points. Nothing is logged until [`DebugOutput::enable`].
    /// `proc_address` is the context's loader (eglGetProcAddress or the window system's).
    ///
    /// # Safety
    /// `proc_address` must return the entry points of the context this log will be read on
    /// (or null).
    pub unsafe fn load(extensions: &BTreeSet<String>, mut proc_address: impl FnMut(&str) -> *const c_void) -> Option<Self> {
        if !extensions.contains("GL_KHR_debug") {
            return None;
        }
        let mut load = |names: [&str; 2]| names.into_iter().map(&mut proc_address).find(|p| !p.is_null());
        let control = load(["glDebugMessageControlKHR", "glDebugMessageControl"])?;
        let get_log = load(["glGetDebugMessageLogKHR", "glGetDebugMessageLog"])?;
        // SAFETY: KHR_debug gives these entry points exactly these signatures, and the
        // pointers are non-null.
        let (control, get_log) =
            unsafe { (std::mem::transmute::<*const c_void, Control>(control), std::mem::transmute::<*const c_void, GetLog>(get_log)) };
        Some(Self { control, get_log, max_length: 0 })
    }

    /// Turns synchronous debug output on with every message enabled, and empties the log of
    /// what came before (context creation notes are not kiln's). The context must be current.
    pub fn enable(&mut self, gl: &glow::Context) {
        // SAFETY: plain state calls and a query with enums KHR_debug defines, on the current
        // context; DONT_CARE with no ids enables every message.
        self.max_length = unsafe {
            gl.enable(DEBUG_OUTPUT_SYNCHRONOUS);
            gl.enable(DEBUG_OUTPUT);
            (self.control)(DONT_CARE, DONT_CARE, DONT_CARE, 0, std::ptr::null(), 1);
            gl.get_parameter_i32(MAX_DEBUG_MESSAGE_LENGTH).clamp(64, 1 << 16) as u32
        };
        let _ = self.drain();
    }

    /// Whether [`DebugOutput::enable`] ran.
    pub fn enabled(&self) -> bool {
        self.max_length > 0
    }

    /// Every message logged since the last drain, oldest first.
    pub fn drain(&self) -> Vec<DebugMessage> {
        if !self.enabled() {
            return Vec::new();
        }
        let batch = 16u32;
        let mut out = Vec::new();
        // Bounded: a driver that never empties its log must not hang kiln.
        for _ in 0..64 {
            let n = batch as usize;
            let (mut sources, mut kinds, mut ids, mut severities, mut lengths) =
                (vec![0u32; n], vec![0u32; n], vec![0u32; n], vec![0u32; n], vec![0i32; n]);
            let mut text = vec![0u8; n * self.max_length as usize];
            // SAFETY: every array holds `batch` entries and `text` holds `text.len()` bytes, as
            // the call is told; the entry point is the current context's (see `enable`).
            let got = unsafe {
                (self.get_log)(
                    batch,
                    text.len() as i32,
                    sources.as_mut_ptr(),
                    kinds.as_mut_ptr(),
                    ids.as_mut_ptr(),
                    severities.as_mut_ptr(),
                    lengths.as_mut_ptr(),
                    text.as_mut_ptr(),
                )
            } as usize;
            let got = got.min(n);
            let mut at = 0usize;
            for i in 0..got {
                let len = (lengths[i].max(0) as usize).min(text.len().saturating_sub(at));
                // The length counts the terminating NUL.
                let bytes = &text[at..at + len];
                let bytes = bytes.split(|&b| b == 0).next().unwrap_or(&[]);
                out.push(DebugMessage {
                    source: sources[i],
                    kind: kinds[i],
                    id: ids[i],
                    severity: severities[i],
                    text: String::from_utf8_lossy(bytes).trim().to_string(),
                });
                at += len;
            }
            if got < n {
                break;
            }
        }
        out
    }
}

/// After a step: drains the debug log and reads `glGetError`. An error (a `glGetError` code, or
/// a KHR_debug error message) becomes a [`GlError::Fault`] naming `during` and carrying the
/// driver's message; other messages above notification severity are returned, for the caller
/// to warn about once.
pub fn check_step(gl: &glow::Context, debug: Option<&DebugOutput>, during: impl Fn() -> String) -> Result<Vec<String>, GlError> {
    let messages = debug.map(DebugOutput::drain).unwrap_or_default();
    let error_text = messages.iter().find(|m| m.is_error()).map(|m| m.text.clone());
    match crate::check_errors(gl, &during) {
        Err(GlError::Fault { during, code, name, message }) => {
            return Err(GlError::Fault { during, code, name, message: message.or(error_text) });
        }
        Err(other) => return Err(other),
        Ok(()) => {
            if let Some(text) = error_text {
                return Err(GlError::Fault { during: during(), code: 0, name: "KHR_debug", message: Some(text) });
            }
        }
    }
    Ok(messages
        .iter()
        .filter(|m| m.severity != SEVERITY_NOTIFICATION)
        .map(|m| format!("GL driver ({}, {} severity): {}", m.kind_name(), m.severity_name(), m.text))
        .collect())
}
