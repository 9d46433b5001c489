//! Shader programs: compile, attach, link and use, with one owner per program.
//!
//! Variants are built by composing sources, never by copying them: [`compose_source`] puts
//! `#version 100`, the precision statement and the variant's `#define`s in front of shared
//! chunks. A compile or link failure names the program and stage and carries the driver log
//! with the offending source lines.

use crate::{Gl, GlError};
use glow::HasContext;
use std::cell::RefCell;
use std::collections::HashMap;

/// A programmable stage of the GLES2 pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShaderStage {
    /// The vertex shader.
    Vertex,
    /// The fragment shader.
    Fragment,
}

impl ShaderStage {
    /// `"vertex"` or `"fragment"`, for error messages.
    pub fn name(self) -> &'static str {
        match self {
            ShaderStage::Vertex => "vertex",
            ShaderStage::Fragment => "fragment",
        }
    }

    fn gl(self) -> u32 {
        match self {
            ShaderStage::Vertex => glow::VERTEX_SHADER,
            ShaderStage::Fragment => glow::FRAGMENT_SHADER,
        }
    }
}

/// A complete GLSL ES 1.00 source: version, precision, `#define NAME VALUE` for each define,
/// then the chunks in order. Fragment shaders get highp where the GPU has it in fragments
/// (GL_FRAGMENT_PRECISION_HIGH), mediump otherwise, as GLES2 only guarantees mediump there.
pub fn compose_source(stage: ShaderStage, defines: &[(&str, &str)], chunks: &[&str]) -> String {
    compose_source_with_extensions(stage, &[], defines, chunks)
}

/// [`compose_source`] with `#extension NAME : require` for each of `extensions` right after
/// the version, before any other token, as GLSL ES asks (the caller checked the context has
/// them; a WebGL client must also enable them with `getExtension` before compiling).
pub fn compose_source_with_extensions(stage: ShaderStage, extensions: &[&str], defines: &[(&str, &str)], chunks: &[&str]) -> String {
    let mut s = String::from("#version 100\n");
    for e in extensions {
        s.push_str(&format!("#extension {e} : require\n"));
    }
    match stage {
        ShaderStage::Vertex => s.push_str("precision highp float;\n"),
        ShaderStage::Fragment => {
            s.push_str("#ifdef GL_FRAGMENT_PRECISION_HIGH\nprecision highp float;\n#else\nprecision mediump float;\n#endif\n")
        }
    }
    for (name, value) in defines {
        s.push_str(&format!("#define {name} {value}\n"));
    }
    for chunk in chunks {
        s.push_str(chunk);
        if !chunk.ends_with('\n') {
            s.push('\n');
        }
    }
    s
}

/// A linked program. Uniform locations are looked up once and cached.
pub struct Program {
    gl: Gl,
    /// The GL program object; owned, deleted on drop.
    pub raw: glow::Program,
    /// kiln's name for it (variant included), for error messages and `--gl-debug`.
    pub name: String,
    uniforms: RefCell<HashMap<String, Option<glow::UniformLocation>>>,
}

impl Program {
    /// Compiles and links. `attributes` binds attribute names to fixed locations before the
    /// link, so every program shares one vertex layout (and stays within 8 attributes).
    pub fn new(gl: &Gl, name: &str, vertex: &str, fragment: &str, attributes: &[(u32, &str)]) -> Result<Self, GlError> {
        // SAFETY: `gl` is the current context (its `Rc` is how every kiln resource reaches
        // it), which is all `compile` asks. The shaders and program are created by this
        // context, each deleted once (the shaders here, the program on a failed link or on
        // drop); the source and attribute strings outlive their calls.
        unsafe {
            let vs = compile(gl, name, ShaderStage::Vertex, vertex)?;
            let fs = match compile(gl, name, ShaderStage::Fragment, fragment) {
                Ok(fs) => fs,
                Err(e) => {
                    gl.delete_shader(vs);
                    return Err(e);
                }
            };
            let raw = gl.create_program().map_err(GlError::Unsupported)?;
            gl.attach_shader(raw, vs);
            gl.attach_shader(raw, fs);
            for (loc, attr) in attributes {
                gl.bind_attrib_location(raw, *loc, attr);
            }
            gl.link_program(raw);
            // Shaders are no longer needed once linked (or failed).
            gl.detach_shader(raw, vs);
            gl.detach_shader(raw, fs);
            gl.delete_shader(vs);
            gl.delete_shader(fs);
            if !gl.get_program_link_status(raw) {
                let log = gl.get_program_info_log(raw);
                gl.delete_program(raw);
                return Err(GlError::Link {
                    program: name.into(),
                    summary: first_line(&log),
                    // Link logs name symbols, not lines; the log is the useful part.
                    details: log,
                });
            }
            Ok(Self { gl: gl.clone(), raw, name: name.into(), uniforms: RefCell::default() })
        }
    }

    /// Makes it the current program.
    pub fn use_program(&self) {
        // SAFETY: plain state call on the current context with a program this context created
        // and that is alive while `self` is; no client memory.
        unsafe { self.gl.use_program(Some(self.raw)) }
    }

    /// The location of a uniform, `None` when the compiler removed it (or it never existed).
    pub fn uniform(&self, name: &str) -> Option<glow::UniformLocation> {
        if let Some(loc) = self.uniforms.borrow().get(name) {
            return *loc;
        }
        // SAFETY: a query on a live program of the current context; `name` outlives the call.
        let loc = unsafe { self.gl.get_uniform_location(self.raw, name) };
        self.uniforms.borrow_mut().insert(name.into(), loc);
        loc
    }

    // The setters act on the bound program; a uniform the compiler removed is silently
    // skipped (its location is `None`, which glow turns into no call).

    /// Sets a `mat4` uniform (column-major).
    pub fn set_mat4(&self, name: &str, m: &[f32; 16]) {
        // SAFETY: the 16 floats outlive the call, which copies them; the location came from
        // this program.
        unsafe { self.gl.uniform_matrix_4_f32_slice(self.uniform(name).as_ref(), false, m) }
    }
    /// Sets a `mat3` uniform (column-major).
    pub fn set_mat3(&self, name: &str, m: &[f32; 9]) {
        // SAFETY: the 9 floats outlive the call, which copies them; the location came from
        // this program.
        unsafe { self.gl.uniform_matrix_3_f32_slice(self.uniform(name).as_ref(), false, m) }
    }
    /// Sets a `vec4` uniform.
    pub fn set_vec4(&self, name: &str, v: [f32; 4]) {
        // SAFETY: plain call on the current context with values by copy, no client memory;
        // the location came from this program.
        unsafe { self.gl.uniform_4_f32(self.uniform(name).as_ref(), v[0], v[1], v[2], v[3]) }
    }
    /// Sets a `vec4` array uniform from consecutive floats (four per element).
    pub fn set_vec4_array(&self, name: &str, v: &[f32]) {
        // SAFETY: the slice outlives the call, which copies it (glow passes len / 4 elements,
        // so GL never reads past it); the location came from this program.
        unsafe { self.gl.uniform_4_f32_slice(self.uniform(name).as_ref(), v) }
    }
    /// Sets a `vec3` array uniform from consecutive floats (three per element).
    pub fn set_vec3_array(&self, name: &str, v: &[f32]) {
        // SAFETY: the slice outlives the call, which copies it (glow passes len / 3 elements,
        // so GL never reads past it); the location came from this program.
        unsafe { self.gl.uniform_3_f32_slice(self.uniform(name).as_ref(), v) }
    }
    /// Sets a `vec3` uniform.
    pub fn set_vec3(&self, name: &str, v: [f32; 3]) {
        // SAFETY: plain call on the current context with values by copy, no client memory;
        // the location came from this program.
        unsafe { self.gl.uniform_3_f32(self.uniform(name).as_ref(), v[0], v[1], v[2]) }
    }
    /// Sets a `vec2` uniform.
    pub fn set_vec2(&self, name: &str, v: [f32; 2]) {
        // SAFETY: plain call on the current context with values by copy, no client memory;
        // the location came from this program.
        unsafe { self.gl.uniform_2_f32(self.uniform(name).as_ref(), v[0], v[1]) }
    }
    /// Sets a `float` uniform.
    pub fn set_f32(&self, name: &str, v: f32) {
        // SAFETY: plain call on the current context with a value by copy, no client memory;
        // the location came from this program.
        unsafe { self.gl.uniform_1_f32(self.uniform(name).as_ref(), v) }
    }
    /// Sets an `int` uniform, or a sampler's texture unit.
    pub fn set_i32(&self, name: &str, v: i32) {
        // SAFETY: plain call on the current context with a value by copy, no client memory;
        // the location came from this program.
        unsafe { self.gl.uniform_1_i32(self.uniform(name).as_ref(), v) }
    }
}

impl Drop for Program {
    fn drop(&mut self) {
        // SAFETY: the program was created by this context (which the `Rc` keeps alive) and is
        // deleted once, here.
        unsafe { self.gl.delete_program(self.raw) }
    }
}

/// Creates and compiles one shader; on failure it is deleted and the error carries the log.
///
/// # Safety
/// `gl` must be the context current on this thread. On success the caller owns the shader
/// and must delete it once.
unsafe fn compile(gl: &Gl, program: &str, stage: ShaderStage, source: &str) -> Result<glow::Shader, GlError> {
    // SAFETY: the caller guarantees `gl` is current; the shader is created here, the source
    // string outlives the calls, and on failure the shader is deleted once and not returned.
    let log = unsafe {
        let shader = gl.create_shader(stage.gl()).map_err(GlError::Unsupported)?;
        gl.shader_source(shader, source);
        gl.compile_shader(shader);
        if gl.get_shader_compile_status(shader) {
            return Ok(shader);
        }
        let log = gl.get_shader_info_log(shader);
        gl.delete_shader(shader);
        log
    };
    Err(GlError::Compile {
        program: program.into(),
        stage: stage.name(),
        summary: first_line(&log),
        details: format!("{log}\n{}", excerpt(source, &log)),
    })
}

fn first_line(log: &str) -> String {
    log.lines().find(|l| !l.trim().is_empty()).unwrap_or("(the driver gave no log)").trim().to_string()
}

fn numbered(source: &str) -> String {
    source.lines().enumerate().map(|(i, l)| format!("{:4} | {l}\n", i + 1)).collect()
}

/// Line numbers a driver log points at: Mesa writes `0:12(5): error`, others `ERROR: 0:12: ...`.
pub(crate) fn log_lines(log: &str) -> Vec<usize> {
    let mut lines = Vec::new();
    for l in log.lines() {
        if let Some(pos) = l.find("0:") {
            let digits: String = l[pos + 2..].chars().take_while(|c| c.is_ascii_digit()).collect();
            if let Ok(n) = digits.parse::<usize>() {
                if !lines.contains(&n) {
                    lines.push(n);
                }
            }
        }
    }
    lines
}

/// The source lines a log points at, with one line of context each side.
fn excerpt(source: &str, log: &str) -> String {
    let src: Vec<&str> = source.lines().collect();
    let mut out = String::new();
    for n in log_lines(log) {
        let lo = n.saturating_sub(2);
        let hi = (n + 1).min(src.len());
        for (i, line) in src.iter().enumerate().take(hi).skip(lo) {
            let mark = if i + 1 == n { ">>" } else { "  " };
            out.push_str(&format!("{mark}{:4} | {line}\n", i + 1));
        }
        out.push_str("   ...\n");
    }
    if out.is_empty() {
        numbered(source)
    } else {
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_line_numbers_from_mesa_and_glslang() {
        assert_eq!(log_lines("0:12(5): error: `foo' undeclared\n"), vec![12]);
        assert_eq!(log_lines("ERROR: 0:7: 'x' : undeclared identifier\nERROR: 0:7: more"), vec![7]);
    }

    #[test]
    fn composed_source_starts_with_version_100() {
        let s = compose_source(ShaderStage::Fragment, &[("HAS_TEXTURE", "1")], &["void main(){}"]);
        assert!(s.starts_with("#version 100\n"));
        assert!(s.contains("#define HAS_TEXTURE 1\n"));
        assert!(s.contains("precision mediump float;"));
    }
}
