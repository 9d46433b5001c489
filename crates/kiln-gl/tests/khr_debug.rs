//! KHR_debug on a real context: a provoked GL error comes back as a fault that names the step
//! and quotes the driver's message; a clean step passes. Where the context lacks GL_KHR_debug
//! (not Mesa, which has it on every GLES2 context), the fault still comes from glGetError.

use glow::HasContext;
use kiln_gl::{check_step, Capabilities, DebugOutput, GlError, HeadlessContext};

fn context() -> (HeadlessContext, Option<DebugOutput>, Capabilities) {
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    let caps = Capabilities::query(ctx.gl(), false);
    // SAFETY: the loader is the context's own.
    let mut debug = unsafe { DebugOutput::load(&caps.extensions, |n| ctx.proc_address(n)) };
    if let Some(d) = debug.as_mut() {
        d.enable(ctx.gl());
    }
    (ctx, debug, caps)
}

#[test]
fn a_provoked_error_is_a_fault_quoting_the_driver() {
    let (ctx, debug, caps) = context();
    let gl = ctx.gl();
    if caps.renderer.contains("llvmpipe") || caps.vendor.contains("Mesa") {
        assert!(debug.is_some(), "Mesa advertises GL_KHR_debug on GLES2; its entry points were not found");
    }
    assert!(check_step(gl, debug.as_ref(), || "a clean step".into()).is_ok());
    // An enum no GL call takes: GL_INVALID_ENUM, and a debug message saying so.
    // SAFETY: a deliberately invalid enum; GL reports it and does nothing else.
    #[allow(clippy::disallowed_methods)] // kiln-gl's own test, provoking an error on purpose
    unsafe {
        gl.enable(0x1234_5678)
    };
    let err = check_step(gl, debug.as_ref(), || "the provoking pass".into()).expect_err("the error was not reported");
    let text = err.to_string();
    let GlError::Fault { during, code, message, .. } = err else { panic!("not a fault: {text}") };
    assert_eq!(during, "the provoking pass");
    assert_eq!(code, glow::INVALID_ENUM, "{text}");
    assert!(text.contains("GL_INVALID_ENUM") && text.contains("after the provoking pass"), "{text}");
    if debug.is_some() {
        let message = message.unwrap_or_else(|| panic!("no driver message in the fault: {text}"));
        assert!(
            message.contains("GL_INVALID_ENUM") || message.to_lowercase().contains("enum"),
            "the message does not name the error: {message}"
        );
        assert!(text.ends_with(&message), "{text}");
    }
    // The log and the error flag are empty again.
    assert!(check_step(gl, debug.as_ref(), || "the next pass".into()).is_ok());
}

#[test]
fn messages_inserted_by_the_application_come_back_as_notes() {
    let (ctx, debug, _) = context();
    let Some(debug) = debug else { return };
    let gl = ctx.gl();
    type Insert = unsafe extern "system" fn(u32, u32, u32, u32, i32, *const u8);
    let p = ctx.proc_address("glDebugMessageInsertKHR");
    assert!(!p.is_null());
    // SAFETY: KHR_debug's signature for glDebugMessageInsertKHR.
    let insert = unsafe { std::mem::transmute::<*const std::ffi::c_void, Insert>(p) };
    let text = b"kiln test: a slow path";
    // SAFETY: source APPLICATION, type PERFORMANCE, severity MEDIUM; the text and its length.
    unsafe { insert(0x824A, 0x8250, 7, 0x9147, text.len() as i32, text.as_ptr()) };
    let notes = check_step(gl, Some(&debug), || "a pass".into()).expect("a performance note is not an error");
    assert_eq!(notes, ["GL driver (performance, medium severity): kiln test: a slow path"]);
}
