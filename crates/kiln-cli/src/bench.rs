//! `kiln bench`: figures measured side by side in one run, on fixed scenes.

use crate::output;
use clap::Args;
use kiln_gl::Capabilities;
use kiln_render::{FrameSettings, Renderer, View};
use kiln_scene::{Camera, ImportOptions};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct BenchArgs {
    /// glTF files whose import time to measure (default: the shared test assets, when present)
    pub files: Vec<PathBuf>,
    /// Frames rendered per configuration
    #[arg(long, default_value_t = 30)]
    pub frames: u32,
    /// Also write the results as JSON
    #[arg(long)]
    pub json: Option<PathBuf>,
}

fn default_files() -> Vec<PathBuf> {
    let root = PathBuf::from("../shared/assets/models");
    ["BoxTextured/glTF-Binary/BoxTextured.glb", "CornellBox/CornellBox.glb", "MixedLightingExample/MixedLightingExample.gltf"]
        .iter()
        .map(|p| root.join(p))
        .filter(|p| p.exists())
        .collect()
}

pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    let mut results = serde_json::Map::new();
    let files = if a.files.is_empty() { default_files() } else { a.files.clone() };
    println!("{:<60} {:>12} {:>10}", "import", "ms (best/5)", "triangles");
    let mut imports = Vec::new();
    let mut loaded = Vec::new();
    for f in &files {
        let mut best = f64::INFINITY;
        let mut tris = 0;
        for _ in 0..5 {
            let t = Instant::now();
            let s = kiln_scene::load(f, &ImportOptions::default())?;
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
            tris = s.triangle_count();
        }
        println!("{:<60} {:>12.2} {:>10}", f.display(), best, tris);
        loaded.push((f.clone(), kiln_scene::load(f, &ImportOptions::default())?));
        imports.push(serde_json::json!({"file": f.display().to_string(), "best_ms": best, "triangles": tris}));
    }
    results.insert("import".into(), imports.into());

    let (ctx, renderer) = Renderer::headless()?;
    let scene = kiln_scene::procedural::demo_scene();
    let camera = Camera::frame_bounds(&scene.bounds(), 50f32.to_radians(), 640.0 / 480.0, None);
    let mut full_caps = renderer.caps.clone();
    full_caps.forced_minimums = false;
    let mut min_caps = Capabilities::query(ctx.gl(), true);
    min_caps.forced_minimums = true;
    println!("\nGL renderer: {} ({}); CPU threads: {}", renderer.caps.renderer, renderer.caps.version, std::thread::available_parallelism().map_or(1, |n| n.get()));
    println!("{:<44} {:>10} {:>10} {:>8}", "frame, demo scene 640x480", "ms/frame", "fps", "ratio");
    let configs = [
        ("final, lights per pixel (queried limits)", full_caps, View::Final),
        ("final, lights per vertex (GLES2 minimums)", min_caps, View::Final),
        ("albedo view (no lighting)", renderer.caps.clone(), View::Albedo),
    ];
    let mut frames = Vec::new();
    let mut baseline = None;
    for (name, caps, view) in configs {
        let mut r = Renderer::new(ctx.gl().clone(), caps);
        let gpu = r.upload(&scene)?;
        let mut frame = FrameSettings::new(640, 480, camera);
        frame.view = view;
        r.render(&scene, &gpu, &frame)?; // warm-up: compiles programs
        let t = Instant::now();
        for _ in 0..a.frames {
            r.render(&scene, &gpu, &frame)?;
        }
        let ms = t.elapsed().as_secs_f64() * 1e3 / a.frames as f64;
        let base = *baseline.get_or_insert(ms);
        println!("{name:<44} {ms:>10.2} {:>10.1} {:>8.2}", 1e3 / ms, ms / base);
        frames.push(serde_json::json!({"config": name, "ms_per_frame": ms, "fps": 1e3 / ms, "ratio_to_first": ms / base}));
    }
    println!("\n{:<60} {:>10} {:>10}", "frame, imported scene 640x480, framed, final view", "ms/frame", "fps");
    for (f, scene) in &loaded {
        let mut r = Renderer::new(ctx.gl().clone(), renderer.caps.clone());
        let gpu = r.upload(scene)?;
        let camera = Camera::frame_bounds(&scene.bounds(), 50f32.to_radians(), 640.0 / 480.0, None);
        let frame = FrameSettings::new(640, 480, camera);
        r.render(scene, &gpu, &frame)?;
        let t = Instant::now();
        for _ in 0..a.frames {
            r.render(scene, &gpu, &frame)?;
        }
        let ms = t.elapsed().as_secs_f64() * 1e3 / a.frames as f64;
        println!("{:<60} {ms:>10.2} {:>10.1}", f.display(), 1e3 / ms);
        frames.push(serde_json::json!({"config": format!("final view of {}", f.display()), "ms_per_frame": ms, "fps": 1e3 / ms}));
    }
    println!("(each frame includes glReadPixels of the 640x480 image)");
    results.insert("skinning".into(), bench_skinning(&ctx, &renderer.caps, a.frames)?);
    results.insert("frames".into(), frames.into());
    results.insert("gl_renderer".into(), renderer.caps.renderer.clone().into());
    if let Some(path) = &a.json {
        output::write_atomically(path, serde_json::to_string_pretty(&results)?.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Vertices skinned per second by each skinning shader and by the CPU, on the same tube
/// (40 joints, ~100k vertices) in the same pose, and the CPU time to pose a 50-joint skeleton.
fn bench_skinning(ctx: &kiln_gl::HeadlessContext, caps: &Capabilities, frames: u32) -> anyhow::Result<serde_json::Value> {
    use kiln_scene::procedural::skinned_tube;
    let (rings, sides) = (800, 128);
    println!("\n{:<52} {:>10} {:>14} {:>8}", "skinning, 40 joints, 102,400 vertices, 64x64", "ms/frame", "Mvertices/s", "ratio");
    let mut rows = Vec::new();
    let mut baseline = None;
    let configs: [(&str, usize, bool); 5] =
        [("textbook loop (4 influences)", 4, true), ("optimised 2-bone", 2, false), ("4-bone", 4, false), ("8-bone", 8, false), ("CPU (4 influences)", 4, false)];
    for (name, influences, textbook) in configs {
        let mut scene = skinned_tube(40, rings, sides, influences);
        kiln_anim::apply_animation(&mut scene, 0, 0.7, kiln_anim::TimeMode::Clamp);
        let vertices = (rings * sides) as f64;
        let ms = if name.starts_with("CPU") {
            let joints = kiln_anim::joint_matrices(&scene, 0);
            let prim = &scene.meshes[0].primitives[0];
            let t = Instant::now();
            for _ in 0..frames {
                std::hint::black_box(kiln_anim::skin_primitive(prim, &joints));
            }
            t.elapsed().as_secs_f64() * 1e3 / frames as f64
        } else {
            let mut r = Renderer::new(ctx.gl().clone(), caps.clone());
            r.skinning_textbook = textbook;
            let gpu = r.upload(&scene)?;
            let camera = Camera::frame_bounds(&kiln_anim::skinned_bounds(&scene), 50f32.to_radians(), 1.0, None);
            let frame = FrameSettings::new(64, 64, camera);
            r.render(&scene, &gpu, &frame)?;
            let t = Instant::now();
            for _ in 0..frames {
                r.render(&scene, &gpu, &frame)?;
            }
            t.elapsed().as_secs_f64() * 1e3 / frames as f64
        };
        let base = *baseline.get_or_insert(ms);
        let mvps = vertices / (ms * 1e-3) / 1e6;
        println!("{name:<52} {ms:>10.2} {mvps:>14.1} {:>8.2}", base / ms);
        rows.push(serde_json::json!({"config": name, "ms_per_frame": ms, "mvertices_per_s": mvps, "speedup_vs_textbook": base / ms}));
    }
    // Posing: sample 50 rotation channels, rebuild world transforms, 50 joint matrices.
    let mut scene = skinned_tube(50, 2, 3, 1);
    let iterations = 20_000;
    let t = Instant::now();
    for i in 0..iterations {
        kiln_anim::apply_animation(&mut scene, 0, (i % 200) as f32 * 0.01, kiln_anim::TimeMode::Loop);
        std::hint::black_box(kiln_anim::joint_matrices(&scene, 0));
    }
    let us = t.elapsed().as_secs_f64() * 1e6 / iterations as f64;
    println!("pose of a 50-joint skeleton (sample, world transforms, joint matrices): {us:.2} us (target < 20 us)");
    Ok(serde_json::json!({"shaders": rows, "pose_50_joints_us": us}))
}
