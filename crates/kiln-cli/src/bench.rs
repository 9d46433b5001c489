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
    results.insert("frames".into(), frames.into());
    results.insert("gl_renderer".into(), renderer.caps.renderer.clone().into());
    if let Some(path) = &a.json {
        output::write_atomically(path, serde_json::to_string_pretty(&results)?.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
