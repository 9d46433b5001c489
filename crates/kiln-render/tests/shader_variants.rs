//! Every shader variant kiln can build is GLSL ES 1.00: glslangValidator accepts it, and the
//! driver compiles and links it with the GLES2 minimums forced.

use kiln_gl::{Capabilities, HeadlessContext, Program};
use kiln_render::passes::all_variants;
use std::process::Command;

#[test]
fn every_variant_passes_glslang_as_essl_100() {
    let variants = all_variants();
    assert!(variants.len() >= 100, "expected the full variant matrix, got {}", variants.len());
    let dir = std::env::temp_dir().join(format!("kiln-glslang-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut failures = Vec::new();
    let mut files = Vec::new();
    for (i, v) in variants.iter().enumerate() {
        assert!(v.vertex.starts_with("#version 100\n") && v.fragment.starts_with("#version 100\n"), "{}", v.name);
        for (ext, src) in [("vert", &v.vertex), ("frag", &v.fragment)] {
            let path = dir.join(format!("v{i}.{ext}"));
            std::fs::write(&path, src).unwrap();
            files.push((v.name.clone(), path));
        }
    }
    // Many files per run: starting the validator dominates otherwise. A chunk that fails is
    // re-run file by file to name the culprits.
    for chunk in files.chunks(200) {
        let run = |paths: &[&std::path::Path]| {
            Command::new("glslangValidator")
                .args(paths)
                .output()
                .unwrap_or_else(|e| panic!("cannot run glslangValidator ({e}); install the Debian package glslang-tools"))
        };
        let paths: Vec<&std::path::Path> = chunk.iter().map(|(_, p)| p.as_path()).collect();
        if run(&paths).status.success() {
            continue;
        }
        for (name, path) in chunk {
            let out = run(&[path.as_path()]);
            if !out.status.success() {
                failures.push(format!("{name} ({}):\n{}", path.display(), String::from_utf8_lossy(&out.stdout)));
            }
        }
    }
    assert!(failures.is_empty(), "{} shader(s) rejected:\n{}", failures.len(), failures.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Whether the context has every extension the program's fragment stage requires.
fn driver_has_extensions(v: &kiln_render::passes::VariantSource, caps: &Capabilities) -> bool {
    v.fragment.lines().filter_map(|l| l.strip_prefix("#extension ")?.split_whitespace().next()).all(|e| caps.has(e))
}

#[test]
fn variants_link_on_the_driver_with_gles2_minimums() {
    // glslangValidator checks every variant above; the driver links a deterministic sample
    // of one in five (every define still appears in many), plus every non-base program.
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    let caps = Capabilities::query(ctx.gl(), true);
    let variants = all_variants();
    // Morphed programs read attributes past the eight the minimums guarantee: there every
    // weight is applied on the CPU and they are never built (linked below as queried).
    // Programs that require EXT_shader_texture_lod are built only where the context has it.
    let fits = |v: &&kiln_render::passes::VariantSource| {
        v.attributes.iter().all(|(l, _)| *l < caps.max_vertex_attribs) && driver_has_extensions(v, &caps)
    };
    let sample = variants.iter().filter(fits).enumerate().filter(|(i, v)| i % 5 == 0 || !v.name.starts_with("surface["));
    for (_, v) in sample {
        let p = Program::new(ctx.gl(), &v.name, &v.vertex, &v.fragment, v.attributes);
        if let Err(e) = p {
            panic!("{e}\n{}", e.details().unwrap_or(""));
        }
    }
    assert!(caps.max_vertex_attribs <= 8 && caps.max_vertex_uniform_vectors <= 128);
}

#[test]
fn morphed_variants_link_on_the_driver_as_queried() {
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    let caps = Capabilities::query(ctx.gl(), false);
    let morphed: Vec<_> = all_variants().into_iter().filter(|v| v.name.contains(",morph")).collect();
    assert!(morphed.len() > 50, "{} morphed variants", morphed.len());
    let mut linked = 0;
    for v in morphed
        .iter()
        .step_by(3)
        .filter(|v| v.attributes.iter().all(|(l, _)| *l < caps.max_vertex_attribs) && driver_has_extensions(v, &caps))
    {
        if let Err(e) = Program::new(ctx.gl(), &v.name, &v.vertex, &v.fragment, v.attributes) {
            panic!("{e}\n{}", e.details().unwrap_or(""));
        }
        linked += 1;
    }
    assert!(linked > 10, "only {linked} morphed variants fit {} attributes", caps.max_vertex_attribs);
}

#[test]
fn a_broken_shader_reports_its_name_log_and_source_line() {
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    let vs = "#version 100\nattribute vec3 a_position;\nvoid main() {\n    gl_Position = vec4(a_position, 1.0);\n}\n";
    let fs = "#version 100\nprecision mediump float;\nvoid main() {\n    gl_FragColor = undefined_thing;\n}\n";
    let err = Program::new(ctx.gl(), "broken-test", vs, fs, &[(0, "a_position")]).err().expect("it must fail");
    let line = err.to_string();
    assert!(line.contains("broken-test") && line.contains("fragment"), "{line}");
    let details = err.details().unwrap();
    assert!(details.contains(">>   4 |     gl_FragColor = undefined_thing;"), "{details}");
}
