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
    /// glTF files whose import time to measure (default: three of the repository's test assets, from
    /// $KILN_ASSETS when set, else the assets/ folder of the checkout kiln was built from)
    pub files: Vec<PathBuf>,
    /// Frames rendered per configuration
    #[arg(long, default_value_t = 30)]
    pub frames: u32,
    /// Also write the results as JSON
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Run only these suites (repeatable): import, render, skinning, shadows, bake, prebaked, demo,
    /// and scale (not run by default: it bakes scenes of up to a million triangles, minutes)
    #[arg(long = "suite", value_parser = ["import", "render", "skinning", "shadows", "bake", "prebaked", "demo", "scale"])]
    pub suites: Vec<String>,
    /// The scale suite's scenes: how many props of 16,384 triangles stand on the floor
    #[arg(long, value_delimiter = ',', default_value = "4,16,64")]
    pub scale_props: Vec<usize>,
}

/// The test assets to import: under `$KILN_ASSETS/models` when set, else under the `assets/`
/// folder of the workspace this binary was compiled in, so any working directory will do.
fn default_files() -> anyhow::Result<Vec<PathBuf>> {
    let root = std::env::var_os("KILN_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")))
        .join("models");
    let root = root.canonicalize().unwrap_or(root);
    let files: Vec<PathBuf> =
        ["BoxTextured/glTF-Binary/BoxTextured.glb", "CornellBox/CornellBox.glb", "MixedLightingExample/MixedLightingExample.gltf"]
            .iter()
            .map(|p| root.join(p))
            .collect();
    if let Some(missing) = files.iter().find(|p| !p.exists()) {
        anyhow::bail!(
            "bench: the test asset {} is missing; set KILN_ASSETS to a folder holding models/ (the repository's assets/), or name the files to import",
            missing.display()
        );
    }
    Ok(files)
}

pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    let mut results = serde_json::Map::new();
    let wants = |s: &str| a.suites.is_empty() || a.suites.iter().any(|x| x == s);
    let files = if !wants("import") && !wants("render") {
        Vec::new()
    } else if a.files.is_empty() {
        default_files()?
    } else {
        a.files.clone()
    };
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
    println!(
        "\nGL renderer: {} ({}); CPU threads: {}",
        renderer.caps.renderer,
        renderer.caps.version,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    if wants("render") {
        results.insert("frames".into(), bench_render(&ctx, &renderer, &loaded, a.frames)?.into());
    }
    if wants("skinning") {
        results.insert("skinning".into(), bench_skinning(&ctx, &renderer.caps, a.frames)?);
    }
    if wants("shadows") {
        results.insert("shadows".into(), bench_shadows(&ctx, &renderer.caps, a.frames)?);
    }
    if wants("bake") {
        results.insert("bake".into(), bench_bake()?);
    }
    if wants("prebaked") {
        results.insert("prebaked".into(), bench_prebaked(&ctx, &renderer.caps, a.frames)?);
    }
    if a.suites.iter().any(|x| x == "scale") {
        results.insert("scale".into(), bench_scale(&a.scale_props)?);
    }
    if wants("demo") {
        // `kiln demo` as a newcomer runs it, bake included (a fresh folder: no cached bake).
        let dir = std::env::temp_dir().join(format!("kiln-bench-demo-{}", std::process::id()));
        let t = Instant::now();
        crate::demo::run(crate::demo::DemoArgs { out: dir.clone(), size: (960, 540), frames: 24, rebake: true, window: false })?;
        let secs = t.elapsed().as_secs_f64();
        let _ = std::fs::remove_dir_all(&dir);
        println!("\nkiln demo, from nothing to every image (bake included): {secs:.1} s (target: under 60 s on 2 cores)");
        results.insert("demo_seconds".into(), secs.into());
    }
    results.insert("gl_renderer".into(), renderer.caps.renderer.clone().into());
    if let Some(path) = &a.json {
        output::write_atomically(path, serde_json::to_string_pretty(&results)?.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Frame time of the demo scene in three configurations, and of each imported file.
fn bench_render(
    ctx: &kiln_gl::HeadlessContext,
    renderer: &Renderer,
    loaded: &[(PathBuf, kiln_scene::Scene)],
    frames_per_config: u32,
) -> anyhow::Result<Vec<serde_json::Value>> {
    let scene = kiln_scene::procedural::demo_scene();
    let camera = Camera::frame_bounds(&scene.bounds(), 50f32.to_radians(), 640.0 / 480.0, None);
    let mut full_caps = renderer.caps.clone();
    full_caps.forced_minimums = false;
    let mut min_caps = Capabilities::query(ctx.gl(), true);
    min_caps.forced_minimums = true;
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
        let mut frame = picture_settings(640, 480, camera);
        frame.view = view;
        r.render(&scene, &gpu, &frame)?; // warm-up: compiles programs
        let t = Instant::now();
        for _ in 0..frames_per_config {
            r.render(&scene, &gpu, &frame)?;
        }
        let ms = t.elapsed().as_secs_f64() * 1e3 / frames_per_config as f64;
        let base = *baseline.get_or_insert(ms);
        println!("{name:<44} {ms:>10.2} {:>10.1} {:>8.2}", 1e3 / ms, ms / base);
        let default = frames.is_empty(); // kiln lights per pixel wherever the budget allows
        frames.push(
            serde_json::json!({"config": name, "default": default, "ms_per_frame": ms, "fps": 1e3 / ms, "ratio_to_first": ms / base}),
        );
    }
    println!("\n{:<60} {:>10} {:>10}", "frame, imported scene 640x480, framed, final view", "ms/frame", "fps");
    for (f, scene) in loaded {
        let mut r = Renderer::new(ctx.gl().clone(), renderer.caps.clone());
        let gpu = r.upload(scene)?;
        let camera = Camera::frame_bounds(&scene.bounds(), 50f32.to_radians(), 640.0 / 480.0, None);
        let frame = picture_settings(640, 480, camera);
        r.render(scene, &gpu, &frame)?;
        let t = Instant::now();
        for _ in 0..frames_per_config {
            r.render(scene, &gpu, &frame)?;
        }
        let ms = t.elapsed().as_secs_f64() * 1e3 / frames_per_config as f64;
        println!("{:<60} {ms:>10.2} {:>10.1}", f.display(), 1e3 / ms);
        frames.push(serde_json::json!({"config": format!("final view of {}", f.display()), "ms_per_frame": ms, "fps": 1e3 / ms}));
    }
    println!("(each frame includes glReadPixels of the 640x480 image)");
    Ok(frames)
}

/// Vertices skinned per second by each skinning shader and by the CPU, on the same tube
/// (40 joints, ~100k vertices) in the same pose, and the CPU time to pose a 50-joint skeleton.
fn bench_skinning(ctx: &kiln_gl::HeadlessContext, caps: &Capabilities, frames: u32) -> anyhow::Result<serde_json::Value> {
    use kiln_scene::procedural::skinned_tube;
    let (rings, sides) = (800, 128);
    println!("\n{:<52} {:>10} {:>14} {:>8}", "skinning, 40 joints, 102,400 vertices, 64x64", "ms/frame", "Mvertices/s", "ratio");
    let mut rows = Vec::new();
    let mut baseline = None;
    let configs: [(&str, usize, bool); 5] = [
        ("textbook loop (4 influences)", 4, true),
        ("optimised 2-bone", 2, false),
        ("4-bone", 4, false),
        ("8-bone", 8, false),
        ("CPU (4 influences)", 4, false),
    ];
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
            let frame = picture_settings(64, 64, camera);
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
        let default = !name.contains("textbook") && !name.contains("CPU");
        rows.push(serde_json::json!({"config": name, "default": default, "ms_per_frame": ms, "mvertices_per_s": mvps, "speedup_vs_textbook": base / ms}));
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

/// The shadow benchmark's fixed scene: a walled room with pillars, three point lights and
/// four procedural humanoids mid-walk.
pub fn shadow_scene() -> kiln_scene::Scene {
    let mut scene = shadow_room();
    add_walkers(&mut scene, 4);
    scene
}

/// `count` (up to four) walkers mid-walk, placed around the room.
fn add_walkers(scene: &mut kiln_scene::Scene, count: usize) {
    use glam::{Mat4, Vec3, Vec4};
    let places = [(-1.5, 0.0, 30.0f32), (1.0, 1.5, -60.0), (0.5, -2.0, 150.0), (-2.0, 2.5, 90.0)];
    for (i, (x, z, yaw)) in places.into_iter().take(count).enumerate() {
        let placement = Mat4::from_translation(Vec3::new(x, 0.0, z)) * Mat4::from_rotation_y(yaw.to_radians());
        let offsets = scene.append(kiln_scene::procedural::humanoid(Vec4::new(0.8, 0.5, 0.35, 1.0)), placement, &format!("walker.{i}"));
        kiln_anim::apply_animation(scene, offsets.animations, 0.2 + 0.23 * i as f32, kiln_anim::TimeMode::Loop);
    }
}

/// The room of [`shadow_scene`] without its walkers.
fn shadow_room() -> kiln_scene::Scene {
    use glam::{Mat4, Vec3, Vec4};
    use kiln_scene::procedural::{box_primitive, plane_primitive, SceneBuilder};
    let mut b = SceneBuilder::default();
    let stone = b.material("stone", Vec4::new(0.7, 0.68, 0.64, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(12.0, 24, Some(stone))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let wall = b.mesh("wall", vec![box_primitive(Vec3::new(6.0, 1.5, 0.15), Some(stone))]);
    for (i, (pos, yaw)) in [
        (Vec3::new(0.0, 1.5, -6.0), 0.0f32),
        (Vec3::new(0.0, 1.5, 6.0), 0.0),
        (Vec3::new(-6.0, 1.5, 0.0), 90.0),
        (Vec3::new(6.0, 1.5, 0.0), 90.0),
    ]
    .into_iter()
    .enumerate()
    {
        b.node(&format!("wall.{i}"), Mat4::from_translation(pos) * Mat4::from_rotation_y(yaw.to_radians()), Some(wall));
    }
    let pillar = b.mesh("pillar", vec![box_primitive(Vec3::new(0.25, 1.5, 0.25), Some(stone))]);
    for (i, (x, z)) in [(-3.0, -3.0), (3.0, -3.0), (-3.0, 3.0), (3.0, 3.0)].into_iter().enumerate() {
        b.node(&format!("pillar.{i}"), Mat4::from_translation(Vec3::new(x, 1.5, z)), Some(pillar));
    }
    b.point_light("warm", Vec3::new(-2.0, 2.6, 1.0), Vec3::new(1.0, 0.8, 0.6), 10.0);
    b.point_light("cool", Vec3::new(2.5, 2.4, -1.5), Vec3::new(0.6, 0.75, 1.0), 10.0);
    b.point_light("green", Vec3::new(0.5, 2.8, 3.0), Vec3::new(0.6, 1.0, 0.6), 8.0);
    b.build()
}

/// Frame time of the shadow scene with shadows off, z-pass where safe, forced z-fail, each
/// with and without scissoring, side by side; and silhouette extraction throughput.
fn bench_shadows(ctx: &kiln_gl::HeadlessContext, caps: &Capabilities, frames: u32) -> anyhow::Result<serde_json::Value> {
    use glam::Vec3;
    let scene = shadow_scene();
    let camera = Camera::look_at(
        Vec3::new(4.5, 5.5, 8.0),
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::Y,
        kiln_scene::Projection::Perspective { fov_y: 50f32.to_radians(), near: 0.05 },
    )
    .map_err(anyhow::Error::msg)?;
    let mut r = Renderer::new(ctx.gl().clone(), caps.clone());
    let gpu = r.upload(&scene)?;
    println!("\n{:<52} {:>10} {:>8} {:>18}", "shadows: room, 3 point lights, 4 walkers, 640x480", "ms/frame", "ratio", "volume casters");
    let configs: [(&str, bool, bool, bool); 7] = [
        ("shadows off", false, false, true),
        ("volumes from the walkers only (dynamic casters)", true, false, true),
        ("volumes, z-pass where safe, scissored", true, false, true),
        ("the same, walkers' full meshes (no shadow proxies)", true, false, true),
        ("volumes, z-pass where safe, no scissor", true, false, false),
        ("volumes, z-fail everywhere, scissored", true, true, true),
        ("volumes, z-fail everywhere, no scissor", true, true, false),
    ];
    let mut rows = Vec::new();
    let mut baseline = None;
    for (name, shadows, zfail, scissor) in configs {
        let mut frame = picture_settings(640, 480, camera);
        frame.shadows = shadows;
        frame.force_zfail = zfail;
        frame.scissor = scissor;
        if name.contains("walkers only") {
            frame.casters = kiln_render::Casters::Dynamic;
        }
        frame.shadow_proxies = !name.contains("no shadow proxies");
        r.render(&scene, &gpu, &frame)?;
        let t = Instant::now();
        for _ in 0..frames {
            r.render(&scene, &gpu, &frame)?;
        }
        let ms = t.elapsed().as_secs_f64() * 1e3 / frames as f64;
        let base = *baseline.get_or_insert(ms);
        let casters = format!("{} ({} z-fail)", r.stats.volume_casters, r.stats.zfail_casters);
        println!("{name:<52} {ms:>10.2} {:>8.2} {casters:>18}", ms / base);
        let passes = pass_breakdown(&mut r, &scene, &gpu, &frame, frames)?;
        // What kiln does with no flags: volumes, z-pass where the eye cannot be inside, scissored.
        let default = shadows && !zfail && scissor && frame.shadow_proxies && !name.contains("walkers only");
        rows.push(serde_json::json!({"config": name, "default": default, "ms_per_frame": ms, "ratio_to_unshadowed": ms / base, "volume_casters": r.stats.volume_casters, "zfail_casters": r.stats.zfail_casters, "silhouette_quads": r.stats.silhouette_quads, "passes_ms": passes}));
    }
    // Silhouette extraction alone: a closed sphere of 131,072 triangles, a moving light.
    let (mut positions, mut indices) = (Vec::new(), Vec::new());
    let (rings, sides) = (257u32, 256u32);
    for i in 0..=rings {
        let th = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..sides {
            let ph = std::f32::consts::TAU * j as f32 / sides as f32;
            positions.push(Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()));
        }
    }
    for i in 0..rings {
        for j in 0..sides {
            let (a, b) = (i * sides + j, i * sides + (j + 1) % sides);
            let (c, d) = (a + sides, b + sides);
            indices.extend_from_slice(&[a, b, c, b, d, c]);
        }
    }
    let mesh = kiln_shadow::CasterMesh::new(&positions, &indices);
    let tris = mesh.triangles.len();
    let mut out = Vec::new();
    let reps = 40;
    let t = Instant::now();
    for k in 0..reps {
        out.clear();
        let a = k as f32 * 0.1;
        mesh.volume_indices(
            glam::Vec4::new(3.0 * a.cos(), 2.0, 3.0 * a.sin(), 1.0),
            false,
            kiln_shadow::VolumeParts { caps: false },
            &mut out,
        );
    }
    let secs = t.elapsed().as_secs_f64();
    let mtps = (tris * reps) as f64 / secs / 1e6;
    println!("silhouette extraction (closed mesh, {tris} triangles, one core): {mtps:.1} M triangles/s (target >= 50)");
    Ok(serde_json::json!({"frames": rows, "silhouette_mtriangles_per_s": mtps, "closed": mesh.closed}))
}

/// The Cycles calibration scene of `tools/blender/bake_lightmap.py`: a 4x4 m floor, a 1 m box at
/// its centre, albedo 0.8, one point light of 79.58 W/sr (Blender's 1000 W) at glTF
/// (1.5, 2.0, -0.5), baked; `boxes` more boxes around it grow the scene.
pub fn calibration_scene(boxes: usize) -> kiln_scene::Scene {
    use glam::{Mat4, Vec3, Vec4};
    use kiln_scene::procedural::{box_primitive, plane_primitive, SceneBuilder};
    let mut b = SceneBuilder::default();
    let m = b.material("lambert", Vec4::new(0.8, 0.8, 0.8, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(4.0, 1, Some(m))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let cube = b.mesh("box", vec![box_primitive(Vec3::splat(0.5), Some(m))]);
    b.node("box", Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)), Some(cube));
    let small = b.mesh("small", vec![box_primitive(Vec3::splat(0.05), Some(m))]);
    for i in 0..boxes {
        let a = i as f32 * 2.399; // golden angle: spread without overlap
        let r = 0.9 + 0.9 * (i as f32 / boxes.max(1) as f32);
        b.node(&format!("small.{i}"), Mat4::from_translation(Vec3::new(r * a.cos(), 0.05, r * a.sin())), Some(small));
    }
    b.point_light("lamp", Vec3::new(1.5, 2.0, -0.5), Vec3::ONE, 1000.0 / (4.0 * std::f32::consts::PI));
    let mut s = b.build();
    s.lights[0].mode = kiln_scene::LightMode::Baked;
    s
}

/// Bake speed and noise on the calibration scene, against a converged kiln bake, with
/// Cycles' published figures for the same scene beside it; and how time grows with texels
/// and with scene size.
fn bench_bake() -> anyhow::Result<serde_json::Value> {
    use kiln_bake::{bake, BakeOptions, Silent};
    let scene = calibration_scene(0);
    let base = BakeOptions { texels_per_unit: Some(64.0), bounces: 3, world_map: None, ..Default::default() };
    let floor_layer = |b: &kiln_bake::Baked| -> Vec<f32> {
        // The floor is the first lightmapped instance; its page holds it.
        let inst = b.output.instances.iter().find(|i| i.node == 0).unwrap();
        b.output.layers[0].1[inst.page].iter().map(|t| t[0]).collect()
    };
    println!("\nbake: calibration scene (4x4 m floor at 64 texels/m = 256x256, 1 m box, point light), 3 bounces");
    let t = Instant::now();
    // The reference is unfiltered: the filter's own bias must show in the error.
    let reference =
        bake(&scene, &BakeOptions { indirect_samples: 1024, indirect_filter: 0, ..base.clone() }, &Silent).map_err(anyhow::Error::msg)?;
    let ref_secs = t.elapsed().as_secs_f64();
    let ref_floor = floor_layer(&reference);
    // Lit texels: those the light reaches directly (as the Cycles figures count them).
    let direct = floor_layer(&bake(&scene, &BakeOptions { bounces: 0, ..base.clone() }, &Silent).map_err(anyhow::Error::msg)?);
    println!("converged reference: 1024 rays per texel per bounce, {ref_secs:.1} s");
    println!("{:<34} {:>8} {:>10} {:>12} {:>12} {:>10}", "kiln", "s", "RMS err", "M rays/s", "k texels/s", "vs Cycles");
    let mut rows = Vec::new();
    for (samples, filter) in [(16u32, 2u32), (32, 2), (64, 2), (64, 0), (128, 0)] {
        let o = BakeOptions { indirect_samples: samples, indirect_filter: filter, ..base.clone() };
        let t = Instant::now();
        let b = bake(&scene, &o, &Silent).map_err(anyhow::Error::msg)?;
        let secs = t.elapsed().as_secs_f64();
        let f = floor_layer(&b);
        // RMS relative difference over lit texels (as the Cycles figures are measured).
        let (mut sum, mut n) = (0.0f64, 0usize);
        for ((v, r), d) in f.iter().zip(&ref_floor).zip(&direct) {
            if *d > 0.0 {
                sum += (((v - r) / r) as f64).powi(2);
                n += 1;
            }
        }
        let rms = (sum / n.max(1) as f64).sqrt();
        // Cycles, same scene, same machine class: 9.5 s for 0.79% RMS at 256 samples.
        let vs = 9.5 / secs;
        println!(
            "{:<34} {secs:>8.2} {:>9.2}% {:>12.1} {:>12.1} {:>9.1}x",
            format!("{samples} rays/texel/bounce, filter {filter}"),
            rms * 100.0,
            b.stats.rays as f64 / secs / 1e6,
            b.stats.texels as f64 / secs / 1e3,
            vs
        );
        let default = samples == BakeOptions::default().indirect_samples && filter == BakeOptions::default().indirect_filter;
        rows.push(serde_json::json!({"samples": samples, "filter_radius": filter, "default": default, "seconds": secs, "rms_error": rms, "rays": b.stats.rays, "texels": b.stats.texels, "speedup_vs_cycles_256spp": vs}));
    }
    println!("Cycles (tools/blender/bake_lightmap.py, 2 cores): 256 samples 8.9-10.2 s at 0.79% RMS; 64 samples 1.4-2.8 s at 1.8%");
    println!("\n{:<34} {:>8} {:>12} {:>10}", "scaling (64 rays/texel/bounce)", "s", "texels", "triangles");
    let mut scaling = Vec::new();
    for (tpu, boxes) in [(32.0, 0usize), (64.0, 0), (128.0, 0), (64.0, 50), (64.0, 400)] {
        let s = calibration_scene(boxes);
        let o = BakeOptions { texels_per_unit: Some(tpu), indirect_samples: 64, ..base.clone() };
        let t = Instant::now();
        let b = bake(&s, &o, &Silent).map_err(anyhow::Error::msg)?;
        let secs = t.elapsed().as_secs_f64();
        let triangles: usize =
            s.mesh_instances().iter().map(|i| s.meshes[i.mesh].primitives.iter().map(|p| p.triangle_count()).sum::<usize>()).sum();
        println!("{:<34} {secs:>8.2} {:>12} {:>10}", format!("{tpu} texels/m, {boxes} extra boxes"), b.stats.texels, triangles);
        scaling.push(serde_json::json!({"texels_per_unit": tpu, "extra_boxes": boxes, "seconds": secs, "texels": b.stats.texels, "triangles": triangles}));
    }
    Ok(serde_json::json!({"reference_seconds": ref_secs, "runs": rows, "scaling": scaling}))
}

/// Frame time of the shadow room with its walkers, side by side: all lights dynamic with
/// shadow volumes from every caster (the Doom 3 way), mixed lights over a bake (the talk's
/// way: volumes only from the walkers), all lights baked, and vertex-lit without shadows.
fn bench_prebaked(ctx: &kiln_gl::HeadlessContext, caps: &Capabilities, frames: u32) -> anyhow::Result<serde_json::Value> {
    use glam::Vec3;
    let dir = std::env::temp_dir().join(format!("kiln-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let source = dir.join("room.glb");
    std::fs::write(&source, kiln_scene::to_glb(&shadow_room()))?;
    let mut baked_scenes = Vec::new();
    for mode in [kiln_scene::LightMode::Mixed, kiln_scene::LightMode::Baked] {
        let room = kiln_scene::load(&source, &ImportOptions::default())?;
        let o = kiln_bake::BakeOptions { light_mode: Some(mode), indirect_samples: 16, area_samples: 4, ..Default::default() };
        let baked = kiln_bake::bake(&room, &o, &kiln_bake::Silent).map_err(anyhow::Error::msg)?;
        let path = dir.join(format!("room-{mode:?}.glb"));
        std::fs::write(&path, kiln_bake::output::write_baked_glb(&source, &baked.output).map_err(anyhow::Error::msg)?)?;
        baked_scenes.push(kiln_scene::load(&path, &ImportOptions::default())?);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let mixed_room = baked_scenes[0].clone();
    for scene in &mut baked_scenes {
        add_walkers(scene, 4);
    }
    let dynamic_scene = shadow_scene();
    let camera = Camera::look_at(
        Vec3::new(4.5, 5.5, 8.0),
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::Y,
        kiln_scene::Projection::Perspective { fov_y: 50f32.to_radians(), near: 0.05 },
    )
    .map_err(anyhow::Error::msg)?;
    println!("\n{:<56} {:>10} {:>8}", "prebaked: room, 3 lights, 4 walkers, 640x480", "ms/frame", "ratio");
    let configs: [(&str, &kiln_scene::Scene, bool, bool); 5] = [
        ("all lights dynamic, volumes from every caster (Doom 3)", &dynamic_scene, true, false),
        ("mixed lights over the bake, volumes from walkers (talk)", &baked_scenes[0], true, false),
        ("the same, walkers' full meshes (no shadow proxies)", &baked_scenes[0], true, false),
        ("all lights baked", &baked_scenes[1], true, false),
        ("vertex-lit, no shadows, no bake", &dynamic_scene, false, true),
    ];
    let mut rows = Vec::new();
    let mut baseline = None;
    for (name, scene, shadows, vertex) in configs {
        let mut r = Renderer::new(ctx.gl().clone(), caps.clone());
        r.force_vertex_lighting = vertex;
        let gpu = r.upload(scene)?;
        let mut frame = picture_settings(640, 480, camera);
        frame.shadows = shadows;
        frame.shadow_proxies = !name.contains("no shadow proxies");
        r.render(scene, &gpu, &frame)?;
        let t = Instant::now();
        for _ in 0..frames {
            r.render(scene, &gpu, &frame)?;
        }
        let ms = t.elapsed().as_secs_f64() * 1e3 / frames as f64;
        let base = *baseline.get_or_insert(ms);
        println!("{name:<56} {ms:>10.2} {:>8.2}", ms / base);
        let passes = pass_breakdown(&mut r, scene, &gpu, &frame, frames)?;
        // A baked file with mixed lights draws as the talk's frame by default.
        let default = name.starts_with("mixed");
        rows.push(serde_json::json!({"config": name, "default": default, "ms_per_frame": ms, "ratio_to_all_dynamic": ms / base, "passes_ms": passes}));
    }
    // What each walker adds to the mixed frame: its volumes for each mixed light it can
    // shadow on screen, and the take-out passes over where its shadows fall.
    let mut by_walkers = Vec::new();
    for walkers in [0, 1, 2, 4] {
        let mut scene = mixed_room.clone();
        add_walkers(&mut scene, walkers);
        let mut r = Renderer::new(ctx.gl().clone(), caps.clone());
        let gpu = r.upload(&scene)?;
        let frame = picture_settings(640, 480, camera);
        r.render(&scene, &gpu, &frame)?;
        let t = Instant::now();
        for _ in 0..frames {
            r.render(&scene, &gpu, &frame)?;
        }
        by_walkers.push((walkers, t.elapsed().as_secs_f64() * 1e3 / frames as f64));
    }
    let per_walker = (by_walkers[3].1 - by_walkers[0].1) / 4.0;
    let line: Vec<String> = by_walkers.iter().map(|(n, ms)| format!("{n}: {ms:.1}")).collect();
    println!("mixed frame by walkers, ms: {} ({per_walker:.1} ms per walker)", line.join(", "));
    let by_walkers: Vec<_> = by_walkers.iter().map(|(n, ms)| serde_json::json!({"walkers": n, "ms_per_frame": ms})).collect();
    Ok(serde_json::json!({"frames": rows, "mixed_by_walkers": by_walkers, "mixed_ms_per_walker": per_walker}))
}

/// Where a configuration's frame time goes: the median of each pass over `frames` frames
/// bracketed by glFinish (see `Renderer::profile_passes`), printed under its row.
fn pass_breakdown(
    r: &mut Renderer,
    scene: &kiln_scene::Scene,
    gpu: &kiln_render::GpuScene,
    frame: &FrameSettings,
    frames: u32,
) -> anyhow::Result<serde_json::Value> {
    let passes = r.profile_passes(scene, gpu, frame, frames)?;
    let line: Vec<String> = passes.iter().map(|(l, ms)| format!("{l} {ms:.1}")).collect();
    println!("    passes, ms: {}", line.join(", "));
    Ok(passes.into_iter().map(|(l, ms)| serde_json::json!({"pass": l, "ms": ms})).collect::<Vec<_>>().into())
}

/// Frame settings as `kiln render` draws the final view: the neutral tone curve (the exposure
/// stays 0: a frame's cost does not depend on it).
fn picture_settings(width: u32, height: u32, camera: Camera) -> FrameSettings {
    let mut f = FrameSettings::new(width, height, camera);
    f.tone_map = kiln_render::ToneMap::Neutral;
    f
}

/// `props` UV spheres of 16,384 triangles each on an 8-per-row grid over a floor, under one
/// sun: the bake's scale test (64 props: a million triangles).
pub fn scale_scene(props: usize) -> kiln_scene::Scene {
    use glam::{Mat4, Vec3, Vec4};
    use kiln_scene::procedural::{plane_primitive, uv_sphere, SceneBuilder};
    let mut b = SceneBuilder::default();
    let stone = b.material("stone", Vec4::new(0.7, 0.68, 0.64, 1.0));
    let side = (props as f32).sqrt().ceil().max(1.0);
    let floor = b.mesh("floor", vec![plane_primitive(side * 4.0 + 4.0, 16, Some(stone))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let prop = b.mesh("prop", vec![uv_sphere(0.8, 64, 128, Some(stone))]);
    for i in 0..props {
        let (x, z) = ((i % side as usize) as f32, (i / side as usize) as f32);
        let at = Vec3::new((x - (side - 1.0) * 0.5) * 4.0, 0.8, (z - (side - 1.0) * 0.5) * 4.0);
        b.node(&format!("prop.{i}"), Mat4::from_translation(at), Some(prop));
    }
    let mut scene = b.build();
    let sun = scene.add_point_light("sun", Vec3::ZERO, Vec3::ONE, 3.0);
    scene.lights[scene.nodes[sun].light.unwrap()].kind = kiln_scene::LightKind::Directional;
    // Down and across: the node's -Z is the direction it shines.
    let rotation = glam::Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::new(-0.4, -1.0, -0.3).normalize());
    scene.nodes[sun].trs = kiln_scene::Trs { rotation, ..Default::default() };
    scene.nodes[sun].local = scene.nodes[sun].trs.matrix();
    scene.update_world_transforms();
    scene
}

/// The peak resident memory of this process since the last call (Linux: VmHWM, reset through
/// /proc/self/clear_refs); `None` where the system does not say.
fn peak_rss_since_reset() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: u64 = status.lines().find(|l| l.starts_with("VmHWM:"))?.split_whitespace().nth(1)?.parse().ok()?;
    // Writing 5 resets the high-water mark to the current RSS (Linux 4.0 and later).
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    Some(kb * 1024)
}

/// CPU seconds this process has used, all threads (Linux: /proc/self/stat, in USER_HZ = 100
/// ticks); `None` where the system does not say. Beside wall time it tells a busy machine
/// from a slow bake.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces) in parentheses.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(ticks as f64 / 100.0)
}

/// Records when each bake stage began, for a per-stage breakdown.
#[derive(Default)]
struct StageClock(std::sync::Mutex<Vec<(String, Instant)>>);

impl kiln_bake::Progress for StageClock {
    fn stage(&self, name: &str, _: u64) {
        self.0.lock().unwrap().push((name.to_string(), Instant::now()));
    }
    fn advance(&self, _: u64) {}
}

impl StageClock {
    /// Seconds per stage, in order, the last ending at `end`.
    fn seconds(&self, end: Instant) -> Vec<(String, f64)> {
        let s = self.0.lock().unwrap();
        s.iter().enumerate().map(|(i, (name, at))| (name.clone(), (s.get(i + 1).map_or(end, |n| n.1) - *at).as_secs_f64())).collect()
    }
}

/// Bake time, ray rate and peak memory against triangles and texels, as scenes grow to a
/// million triangles (`kiln bench --suite scale`), at default bake settings.
fn bench_scale(props: &[usize]) -> anyhow::Result<serde_json::Value> {
    println!(
        "
scale: props of 16,384 triangles on a floor, one sun, default bake settings"
    );
    println!(
        "{:<8} {:>10} {:>10} {:>9} {:>9} {:>10} {:>15} {:>9}",
        "props", "triangles", "texels", "seconds", "CPU s", "M rays/s", "per CPU-second", "peak MB"
    );
    let mut rows = Vec::new();
    for &n in props {
        let scene = scale_scene(n);
        let triangles: usize =
            scene.mesh_instances().iter().map(|i| scene.meshes[i.mesh].primitives.iter().map(|p| p.triangle_count()).sum::<usize>()).sum();
        peak_rss_since_reset();
        let (t, cpu) = (Instant::now(), cpu_seconds());
        let clock = StageClock::default();
        let b = kiln_bake::bake(&scene, &kiln_bake::BakeOptions::default(), &clock).map_err(anyhow::Error::msg)?;
        let secs = t.elapsed().as_secs_f64();
        let stages = clock.seconds(Instant::now());
        let cpu = cpu.zip(cpu_seconds()).map(|(a, b)| b - a);
        let peak = peak_rss_since_reset();
        let mrays = b.stats.rays as f64 / secs / 1e6;
        let per_cpu = cpu.map(|c| b.stats.rays as f64 / c.max(0.01) / 1e6);
        let show = |v: Option<f64>, digits: usize| v.map_or("?".to_string(), |v| format!("{v:.digits$}"));
        println!(
            "{n:<8} {triangles:>10} {:>10} {secs:>9.1} {:>9} {mrays:>10.2} {:>15} {:>9}",
            b.stats.texels,
            show(cpu, 1),
            show(per_cpu, 2),
            show(peak.map(|p| p as f64 / 1048576.0), 0)
        );
        let line: Vec<String> = stages.iter().map(|(name, s)| format!("{name} {s:.1}")).collect();
        println!("    stages, s: {}", line.join(", "));
        let stages: Vec<_> = stages.iter().map(|(name, s)| serde_json::json!({"stage": name, "seconds": s})).collect();
        rows.push(serde_json::json!({"props": n, "triangles": triangles, "texels": b.stats.texels, "pages": b.stats.pages, "rays": b.stats.rays, "seconds": secs, "cpu_seconds": cpu, "mrays_per_s": mrays, "peak_rss_bytes": peak, "stages": stages}));
    }
    println!("(targets on 2 cores: a million triangles at 5 M rays/s or more, under 1.5 GB)");
    Ok(rows.into())
}
