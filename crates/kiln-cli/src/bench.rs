//! `kiln bench`: figures measured side by side in one run, on fixed scenes.

use crate::output;
use anyhow::Context;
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
    /// Also draw the results as PNG charts into this folder: the bake's error against time beside
    /// Cycles', and each frame suite's time split by pass
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Measure nothing: draw the charts of `--plot` from a file an earlier `--json` wrote
    #[arg(long, value_name = "FILE", requires = "plot")]
    pub from_json: Option<PathBuf>,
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
    if let (Some(dir), Some(file)) = (&a.plot, &a.from_json) {
        let text = std::fs::read(file).with_context(|| format!("{}: cannot read the results", file.display()))?;
        let results: serde_json::Map<String, serde_json::Value> =
            serde_json::from_slice(&text).with_context(|| format!("{}: not the JSON that kiln bench --json writes", file.display()))?;
        return plot_into(&results, dir);
    }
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
    match &a.plot {
        Some(dir) => plot_into(&results, dir),
        None => Ok(()),
    }
}

fn plot_into(results: &serde_json::Map<String, serde_json::Value>, dir: &std::path::Path) -> anyhow::Result<()> {
    let written = crate::bench_plot::plot(results, dir)?;
    if written.is_empty() {
        anyhow::bail!("bench --plot: the results hold no suite with charts (bake, render, shadows, prebaked, scale)");
    }
    for path in written {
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
        let ms = mean_frame_ms(&mut r, &scene, &gpu, &frame, frames_per_config)?;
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
        let ms = mean_frame_ms(&mut r, scene, &gpu, &frame, frames_per_config)?;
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
            mean_frame_ms(&mut r, &scene, &gpu, &frame, frames)?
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
    let configs: [(&str, bool, bool, bool); 8] = [
        ("shadows off", false, false, true),
        ("volumes from the walkers only (dynamic casters)", true, false, true),
        ("volumes, z-pass where safe, scissored", true, false, true),
        ("the same, one volume extent per light", true, false, true),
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
        frame.caster_extents = !name.contains("one volume extent");
        let ms = mean_frame_ms(&mut r, &scene, &gpu, &frame, frames)?;
        let base = *baseline.get_or_insert(ms);
        let casters = format!("{} ({} z-fail)", r.stats.volume_casters, r.stats.zfail_casters);
        println!("{name:<52} {ms:>10.2} {:>8.2} {casters:>18}", ms / base);
        let passes = pass_breakdown(&mut r, &scene, &gpu, &frame, frames)?;
        // What kiln does with no flags: volumes, z-pass where the eye cannot be inside, scissored.
        let default = shadows && !zfail && scissor && frame.shadow_proxies && frame.caster_extents && !name.contains("walkers only");
        rows.push(serde_json::json!({"config": name, "default": default, "ms_per_frame": ms, "ratio_to_unshadowed": ms / base, "volume_casters": r.stats.volume_casters, "zfail_casters": r.stats.zfail_casters, "silhouette_quads": r.stats.silhouette_quads, "passes_ms": passes}));
    }
    // The default against shadows off and against one volume extent per light, frames
    // interleaved (the ratios hold on a machine whose load changes during the run).
    let off = FrameSettings { shadows: false, ..picture_settings(640, 480, camera) };
    let on = picture_settings(640, 480, camera);
    let one = FrameSettings { caster_extents: false, ..on.clone() };
    let ms = {
        let r = std::cell::RefCell::new(&mut r);
        let frame = |f: &FrameSettings| r.borrow_mut().render(&scene, &gpu, f).map(drop).map_err(anyhow::Error::from);
        interleaved_frame_ms(&mut [&mut || frame(&off), &mut || frame(&on), &mut || frame(&one)], frames * 2)?
    };
    println!(
        "interleaved medians, ms: shadows off {:.1}, default {:.1} ({:.2}x), one volume extent per light {:.1} ({:.2}x)",
        ms[0],
        ms[1],
        ms[1] / ms[0],
        ms[2],
        ms[2] / ms[0]
    );
    let interleaved = serde_json::json!({"off_ms": ms[0], "default_ms": ms[1], "one_extent_ms": ms[2]});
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
            kiln_shadow::VolumeParts { caps: false, finite: false },
            &mut out,
        );
    }
    let secs = t.elapsed().as_secs_f64();
    let mtps = (tris * reps) as f64 / secs / 1e6;
    println!("silhouette extraction (closed mesh, {tris} triangles, one core): {mtps:.1} M triangles/s (target >= 50)");
    Ok(serde_json::json!({"frames": rows, "interleaved": interleaved, "silhouette_mtriangles_per_s": mtps, "closed": mesh.closed}))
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

/// The soft-light rays per texel of a bake, averaged over its passes.
fn mean_soft_rays(b: &kiln_bake::Baked) -> f64 {
    let s = &b.stats.soft_samples;
    s.iter().map(|(_, n)| n).sum::<f64>() / s.len().max(1) as f64
}

/// Bake speed and noise on the calibration scene, against a converged kiln bake; with Blender
/// on PATH, Cycles' bakes of the same scene measured there and then (`cycles_live`); and how
/// time grows with texels and with scene size.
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
    let reference = bake(&scene, &BakeOptions { indirect_samples: 1024, indirect_filter: 0, target_error: 0.0, ..base.clone() }, &Silent)
        .map_err(anyhow::Error::msg)?;
    let ref_secs = t.elapsed().as_secs_f64();
    let ref_floor = floor_layer(&reference);
    // Lit texels: those the light reaches directly (as the Cycles figures count them).
    let direct = floor_layer(&bake(&scene, &BakeOptions { bounces: 0, ..base.clone() }, &Silent).map_err(anyhow::Error::msg)?);
    println!("converged reference: 1024 rays per texel per bounce, {ref_secs:.1} s");
    println!("{:<34} {:>8} {:>10} {:>12} {:>12}", "kiln", "s", "RMS err", "M rays/s", "k texels/s");
    let mut rows = Vec::new();
    let mut kiln_runs = Vec::new();
    // Fixed ray counts (no target error) with and without the denoiser, then the presets.
    let presets = [kiln_bake::Quality::Draft, kiln_bake::Quality::Default, kiln_bake::Quality::Final];
    let runs = [(16u32, 2u32, None), (32, 2, None), (64, 2, None), (64, 0, None), (128, 0, None)]
        .into_iter()
        .chain(presets.into_iter().map(|q| (q.min_samples(), BakeOptions::default().indirect_filter, Some(q))));
    for (samples, filter, preset) in runs {
        let o = match preset {
            Some(q) => q.apply(base.clone()),
            None => BakeOptions { indirect_samples: samples, indirect_filter: filter, target_error: 0.0, ..base.clone() },
        };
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
        let label = match preset {
            Some(q) => format!("--quality {q:?} ({:.0} rays/texel/bounce)", mean_soft_rays(&b)).to_lowercase(),
            None => format!("{samples} rays/texel/bounce, filter {filter}"),
        };
        println!(
            "{:<34} {secs:>8.2} {:>9.2}% {:>12.1} {:>12.1}",
            label,
            rms * 100.0,
            b.stats.rays as f64 / secs / 1e6,
            b.stats.texels as f64 / secs / 1e3
        );
        let default = preset == Some(kiln_bake::Quality::Default);
        rows.push(serde_json::json!({"samples": samples, "filter_levels": filter, "default": default, "quality": preset.map(|q| format!("{q:?}").to_lowercase()), "mean_rays_per_texel_bounce": mean_soft_rays(&b), "seconds": secs, "rms_error": rms, "rays": b.stats.rays, "texels": b.stats.texels}));
        kiln_runs.push((label, secs, b));
    }
    let cycles = match cycles_live(&kiln_runs, &direct) {
        Ok(v) => v,
        Err(why) => {
            println!("Cycles live: skipped ({why})");
            serde_json::json!({"skipped": why.to_string()})
        }
    };
    println!("\n{:<34} {:>8} {:>12} {:>10}", "scaling (64 rays/texel/bounce)", "s", "texels", "triangles");
    let mut scaling = Vec::new();
    for (tpu, boxes) in [(32.0, 0usize), (64.0, 0), (128.0, 0), (64.0, 50), (64.0, 400)] {
        let s = calibration_scene(boxes);
        let o = BakeOptions { texels_per_unit: Some(tpu), indirect_samples: 64, target_error: 0.0, ..base.clone() };
        let t = Instant::now();
        let b = bake(&s, &o, &Silent).map_err(anyhow::Error::msg)?;
        let secs = t.elapsed().as_secs_f64();
        let triangles: usize =
            s.mesh_instances().iter().map(|i| s.meshes[i.mesh].primitives.iter().map(|p| p.triangle_count()).sum::<usize>()).sum();
        println!("{:<34} {secs:>8.2} {:>12} {:>10}", format!("{tpu} texels/m, {boxes} extra boxes"), b.stats.texels, triangles);
        scaling.push(serde_json::json!({"texels_per_unit": tpu, "extra_boxes": boxes, "seconds": secs, "texels": b.stats.texels, "triangles": triangles}));
    }
    Ok(serde_json::json!({"reference_seconds": ref_secs, "runs": rows, "cycles": cycles, "scaling": scaling}))
}

/// Cycles' samples per texel in the live comparison, and its reference's.
const CYCLES_SAMPLES: [u32; 3] = [16, 64, 256];
const CYCLES_REFERENCE_SAMPLES: u32 = 1024;

/// Bakes the calibration scene with Cycles (`tools/blender/bake_lightmap.py`, when `blender`
/// is on PATH) at several sample counts (seed 0) and twice at 1024 samples (seeds 1 and 2:
/// the reference is their mean), and measures Cycles' bakes and kiln's (`kiln_runs`: label,
/// seconds, bake) against that reference: RMS relative difference over the floor texels the
/// light reaches directly (`direct`, kiln's direct-only floor layer), away from the box.
///
/// Every such error holds the reference's own noise too, in quadrature; the two reference
/// bakes measure it (a quarter of their mean squared difference), and it is taken out of every
/// error before errors are compared, so that neither side's figure is mostly the reference's
/// noise. (With one seed for every bake, as before, a Cycles bake was the first samples of the
/// reference itself, its error understated against kiln's.) Prints, for each kiln setting, the
/// time Cycles needs for the same error (interpolated in log-log between its sample counts, or
/// extrapolated along error ~ 1 / sqrt(time)); an error under half the reference's noise is
/// beyond what the reference resolves, and is compared as that half, a lower bound on the ratio.
fn cycles_live(kiln_runs: &[(String, f64, kiln_bake::Baked)], direct: &[f32]) -> anyhow::Result<serde_json::Value> {
    use anyhow::{bail, Context};
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/blender/bake_lightmap.py");
    if !script.is_file() {
        bail!("{} is not there (kiln was built from another checkout)", script.display());
    }
    let found = std::process::Command::new("blender").arg("--version").output();
    match found {
        Ok(o) if o.status.success() => {}
        _ => {
            bail!("blender is not on PATH; install Blender (e.g. apt-get install blender python3-numpy) to bake the same scene with Cycles")
        }
    }
    let dir = std::env::temp_dir().join(format!("kiln-bench-cycles-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let run = |samples: u32, seed: u32| -> anyhow::Result<(f64, Vec<[f32; 3]>, u32)> {
        let name = format!("cycles{samples}-seed{seed}");
        let out = std::process::Command::new("blender")
            .args(["-b", "--factory-startup", "--python-exit-code", "1", "--python"])
            .arg(&script)
            .args([
                "--",
                "--light",
                "point",
                "--passes",
                "DIRECT,INDIRECT",
                "--samples",
                &samples.to_string(),
                "--seed",
                &seed.to_string(),
                "--out",
                &name,
                "--pfm",
                "--outdir",
            ])
            .arg(&dir)
            .output()
            .context("running blender")?;
        if !out.status.success() {
            bail!("blender failed: {}", String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or(""));
        }
        let info: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join(format!("{name}.json")))?)?;
        let secs = info["bake_seconds"].as_f64().context("bake_seconds")?;
        let (w, h, texels) = read_pfm_bottom_up(&dir.join(format!("{name}.pfm")))?;
        if w != h {
            bail!("a {w}x{h} Cycles bake");
        }
        Ok((secs, texels, w))
    };
    println!(
        "\nCycles live (tools/blender/bake_lightmap.py: the same scene, DIRECT+INDIRECT, CPU), against the mean of two Cycles bakes at {CYCLES_REFERENCE_SAMPLES} samples:"
    );
    let (secs_a, ref_a, res) = run(CYCLES_REFERENCE_SAMPLES, 1)?;
    let (secs_b, ref_b, res_b) = run(CYCLES_REFERENCE_SAMPLES, 2)?;
    if res_b != res {
        bail!("Cycles bakes of different sizes");
    }
    let ref_secs = secs_a + secs_b;
    let reference: Vec<[f32; 3]> = ref_a.iter().zip(&ref_b).map(|(a, b)| std::array::from_fn(|c| 0.5 * (a[c] + b[c]))).collect();
    // Cycles' texel (i, j from the bottom) covers Blender (x, y) = ((i + 0.5) / res * 4 - 2,
    // (j + 0.5) / res * 4 - 2): glTF (x, 0, -y).
    let probe = FloorProbe::new(&kiln_runs[0].2).context("the floor's lightmap")?;
    let mut lit = Vec::new();
    for j in 0..res {
        for i in 0..res {
            let x = (i as f32 + 0.5) / res as f32 * 4.0 - 2.0;
            let z = -((j as f32 + 0.5) / res as f32 * 4.0 - 2.0);
            // Off the box (and a texel around it) and the floor's border.
            let margin = 4.0 / res as f32;
            if (x.abs() < 0.5 + margin && z.abs() < 0.5 + margin) || x.abs() > 2.0 - margin || z.abs() > 2.0 - margin {
                continue;
            }
            // Lit directly, here and two texels around (shadow edges aside: a texel the
            // edge crosses holds a fraction of the light that the two bakes sample apart).
            let d = 2.0 * 4.0 / res as f32;
            let lit_directly = [(0.0, 0.0), (d, d), (d, -d), (-d, d), (-d, -d)]
                .iter()
                .all(|(dx, dz)| probe.sample(direct, x + dx, z + dz).is_some_and(|v| v > 0.0));
            let r = reference[(j * res + i) as usize][0];
            if lit_directly && r > 0.0 {
                lit.push(((j * res + i) as usize, x, z));
            }
        }
    }
    if lit.is_empty() {
        bail!("no lit floor texel to compare");
    }
    let rms = |value: &dyn Fn(usize, f32, f32) -> Option<f32>| -> f64 {
        let (mut sum, mut n) = (0.0f64, 0usize);
        for &(k, x, z) in &lit {
            if let Some(v) = value(k, x, z) {
                let r = reference[k][0];
                sum += (((v - r) / r) as f64).powi(2);
                n += 1;
            }
        }
        (sum / n.max(1) as f64).sqrt()
    };
    // The reference's noise: each half's differs from the mean by half their difference.
    let ref_noise = rms(&|k, _, _| Some(ref_a[k][0] - ref_b[k][0] + reference[k][0])) / 2.0;
    println!("Cycles reference: 2 x {CYCLES_REFERENCE_SAMPLES} samples, {ref_secs:.1} s; its own noise {:.2}% RMS", ref_noise * 100.0);
    // Error against the truth: the measured one less the reference's noise, in quadrature.
    let beyond_reference = |e: f64| (e * e - ref_noise * ref_noise).max(0.0).sqrt();
    println!("{:<34} {:>8} {:>10} {:>12}", "Cycles", "s", "RMS err", "less ref.");
    let mut curve = Vec::new();
    let mut raw_curve = Vec::new();
    for samples in CYCLES_SAMPLES {
        let (secs, texels, r) = run(samples, 0)?;
        if r != res {
            bail!("Cycles bakes of different sizes");
        }
        let e = rms(&|k, _, _| Some(texels[k][0]));
        println!("{:<34} {secs:>8.2} {:>9.2}% {:>11.2}%", format!("{samples} samples"), e * 100.0, beyond_reference(e) * 100.0);
        curve.push((secs, beyond_reference(e), samples));
        raw_curve.push(e);
    }
    println!("{:<34} {:>8} {:>10} {:>12} {:>16} {:>8}", "kiln (same reference)", "s", "RMS err", "less ref.", "Cycles s, same", "ratio");
    let mut rows = Vec::new();
    for (label, secs, baked) in kiln_runs {
        let probe = FloorProbe::new(baked).context("the floor's lightmap")?;
        let layer = &baked.output.layers[0].1[probe.page];
        let flat: Vec<f32> = layer.iter().map(|t| t[0]).collect();
        let raw = rms(&|_, x, z| probe.sample(&flat, x, z));
        let e = beyond_reference(raw);
        let unresolved = e < 0.5 * ref_noise;
        let cycles_secs = time_for_error(&curve, e.max(0.5 * ref_noise));
        let bound = if unresolved { ">=" } else { "" };
        println!(
            "{label:<34} {secs:>8.2} {:>9.2}% {:>11.2}% {cycles_secs:>16.2} {bound:>2}{:>5.1}x",
            raw * 100.0,
            e * 100.0,
            cycles_secs / secs
        );
        rows.push(serde_json::json!({
            "kiln": label, "seconds": secs, "rms_error_vs_cycles": e.max(0.5 * ref_noise), "rms_error_vs_cycles_raw": raw,
            "below_reference_noise": unresolved, "cycles_seconds_for_same_error": cycles_secs
        }));
    }
    println!(
        "(errors less the reference's noise; kiln's against Cycles also hold what differs between the two renderers, not only noise; >=: under half the reference's noise, compared as that half)"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let cycles: Vec<_> = curve
        .iter()
        .zip(&raw_curve)
        .map(|((s, e, n), raw)| serde_json::json!({"samples": n, "seconds": s, "rms_error": e, "rms_error_raw": raw}))
        .collect();
    Ok(serde_json::json!({
        "reference_samples": CYCLES_REFERENCE_SAMPLES, "reference_bakes": 2, "reference_seconds": ref_secs,
        "reference_noise": ref_noise, "cycles": cycles, "kiln": rows
    }))
}

/// The seconds Cycles needs for RMS error `e`, from its (seconds, error, samples) points:
/// log-log interpolation between them, or error ~ 1 / sqrt(time) past either end.
fn time_for_error(curve: &[(f64, f64, u32)], e: f64) -> f64 {
    let mut pts: Vec<(f64, f64)> = curve.iter().map(|(t, e, _)| (*t, *e)).filter(|(t, e)| *t > 0.0 && *e > 0.0).collect();
    pts.sort_by(|a, b| b.1.total_cmp(&a.1)); // falling error
    if pts.is_empty() || e <= 0.0 {
        return f64::NAN;
    }
    let along_sqrt = |(t, err): (f64, f64)| t * (err / e).powi(2);
    if e >= pts[0].1 {
        return along_sqrt(pts[0]);
    }
    for w in pts.windows(2) {
        let ((t0, e0), (t1, e1)) = (w[0], w[1]);
        if e <= e0 && e >= e1 {
            let f = (e.ln() - e0.ln()) / (e1.ln() - e0.ln());
            return (t0.ln() + f * (t1.ln() - t0.ln())).exp();
        }
    }
    along_sqrt(*pts.last().unwrap())
}

/// A PFM's width, height and RGB texels in the file's order (bottom row first).
fn read_pfm_bottom_up(path: &std::path::Path) -> anyhow::Result<(u32, u32, Vec<[f32; 3]>)> {
    use anyhow::Context;
    let bytes = std::fs::read(path).with_context(|| path.display().to_string())?;
    let mut fields = Vec::new();
    let mut at = 0;
    while fields.len() < 3 {
        let end = at + bytes[at..].iter().position(|&b| b == b'\n').context("a PFM header")?;
        fields.push(String::from_utf8_lossy(&bytes[at..end]).to_string());
        at = end + 1;
    }
    let (w, h) = fields[1].split_once(' ').context("PFM size")?;
    let (w, h): (u32, u32) = (w.trim().parse()?, h.trim().parse()?);
    anyhow::ensure!(fields[0] == "PF" && fields[2].trim().parse::<f32>()? < 0.0, "{}: not a little-endian colour PFM", path.display());
    let data = &bytes[at..];
    anyhow::ensure!(data.len() == (w * h * 12) as usize, "{}: short PFM", path.display());
    let f = |i: usize| f32::from_le_bytes([data[i * 4], data[i * 4 + 1], data[i * 4 + 2], data[i * 4 + 3]]);
    Ok((w, h, (0..(w * h) as usize).map(|i| [f(i * 3), f(i * 3 + 1), f(i * 3 + 2)]).collect()))
}

/// Looks up the calibration floor's (node 0) lightmap texels at a world (x, z): through its
/// rewritten TEXCOORD_1 and placement, bilinear between texel centres.
struct FloorProbe {
    page: usize,
    size: (u32, u32),
    triangles: Vec<[(glam::Vec2, glam::Vec2); 3]>,
}

impl FloorProbe {
    fn new(b: &kiln_bake::Baked) -> Option<Self> {
        let inst = b.output.instances.iter().find(|i| i.node == 0)?;
        let prim = b.output.primitives.get(&(0, 0))?;
        let uv1 = prim.uv1.as_ref()?;
        let so = inst.scale_offset;
        let triangles = prim
            .indices
            .chunks_exact(3)
            .map(|t| {
                let v = |k: usize| {
                    let i = t[k] as usize;
                    let p = prim.positions[i];
                    (glam::Vec2::new(p.x, p.z), uv1[i] * glam::Vec2::new(so.x, so.y) + glam::Vec2::new(so.z, so.w))
                };
                [v(0), v(1), v(2)]
            })
            .collect();
        Some(Self { page: inst.page, size: b.output.page_sizes[inst.page], triangles })
    }

    /// `texels` (one value per texel of the floor's page) at world (x, z), if the floor is there.
    fn sample(&self, texels: &[f32], x: f32, z: f32) -> Option<f32> {
        let p = glam::Vec2::new(x, z);
        for [(a, ua), (b, ub), (c, uc)] in &self.triangles {
            let d = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
            if d.abs() < 1e-12 {
                continue;
            }
            let l1 = ((p.x - a.x) * (c.y - a.y) - (c.x - a.x) * (p.y - a.y)) / d;
            let l2 = ((b.x - a.x) * (p.y - a.y) - (p.x - a.x) * (b.y - a.y)) / d;
            let l0 = 1.0 - l1 - l2;
            if l0 < -1e-5 || l1 < -1e-5 || l2 < -1e-5 {
                continue;
            }
            let uv = *ua * l0 + *ub * l1 + *uc * l2;
            let (w, h) = self.size;
            let (fx, fy) = (uv.x * w as f32 - 0.5, uv.y * h as f32 - 0.5);
            let (x0, y0) = (fx.floor(), fy.floor());
            let (tx, ty) = (fx - x0, fy - y0);
            let at = |x: f32, y: f32| texels[(y.clamp(0.0, h as f32 - 1.0) as u32 * w + x.clamp(0.0, w as f32 - 1.0) as u32) as usize];
            let top = at(x0, y0) * (1.0 - tx) + at(x0 + 1.0, y0) * tx;
            let bottom = at(x0, y0 + 1.0) * (1.0 - tx) + at(x0 + 1.0, y0 + 1.0) * tx;
            return Some(top * (1.0 - ty) + bottom * ty);
        }
        None
    }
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
    let configs: [(&str, &kiln_scene::Scene, bool, bool); 7] = [
        ("all lights dynamic, volumes from every caster (Doom 3)", &dynamic_scene, true, false),
        ("mixed lights over the bake, volumes from walkers (talk)", &baked_scenes[0], true, false),
        ("the same, walkers' full meshes (no shadow proxies)", &baked_scenes[0], true, false),
        ("all dynamic, one volume extent per light", &dynamic_scene, true, false),
        ("mixed, one volume extent per light", &baked_scenes[0], true, false),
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
        frame.caster_extents = !name.contains("one volume extent");
        let ms = mean_frame_ms(&mut r, scene, &gpu, &frame, frames)?;
        let base = *baseline.get_or_insert(ms);
        println!("{name:<56} {ms:>10.2} {:>8.2}", ms / base);
        let passes = pass_breakdown(&mut r, scene, &gpu, &frame, frames)?;
        // A baked file with mixed lights draws as the talk's frame by default.
        let default = name.starts_with("mixed lights");
        rows.push(serde_json::json!({"config": name, "default": default, "ms_per_frame": ms, "ratio_to_all_dynamic": ms / base, "passes_ms": passes}));
    }
    // The frames that make the ratio, and the same with one volume extent per light,
    // all four interleaved (the ratios hold on a machine whose load changes during the run).
    let per_caster = picture_settings(640, 480, camera);
    let one = FrameSettings { caster_extents: false, ..per_caster.clone() };
    let (dynamic_room, mixed) = (&dynamic_scene, &baked_scenes[0]);
    let (mut rd, mut rm) = (Renderer::new(ctx.gl().clone(), caps.clone()), Renderer::new(ctx.gl().clone(), caps.clone()));
    let (gd, gm) = (rd.upload(dynamic_room)?, rm.upload(mixed)?);
    let ms = {
        let (rd, rm) = (std::cell::RefCell::new(&mut rd), std::cell::RefCell::new(&mut rm));
        let frame = |r: &std::cell::RefCell<&mut Renderer>, s: &kiln_scene::Scene, g: &kiln_render::GpuScene, f: &FrameSettings| {
            r.borrow_mut().render(s, g, f).map(drop).map_err(anyhow::Error::from)
        };
        interleaved_frame_ms(
            &mut [
                &mut || frame(&rd, dynamic_room, &gd, &per_caster),
                &mut || frame(&rm, mixed, &gm, &per_caster),
                &mut || frame(&rd, dynamic_room, &gd, &one),
                &mut || frame(&rm, mixed, &gm, &one),
            ],
            frames * 2,
        )?
    };
    let [dyn_new, mix_new, dyn_old, mix_old] = [ms[0], ms[1], ms[2], ms[3]];
    println!(
        "interleaved medians, ms: all dynamic {dyn_new:.1}, mixed {mix_new:.1}: mixed / all dynamic {:.2}; with one volume extent per light {dyn_old:.1}, {mix_old:.1}: {:.2}",
        mix_new / dyn_new,
        mix_old / dyn_old
    );
    let interleaved = serde_json::json!({"all_dynamic_ms": dyn_new, "all_dynamic_one_extent_ms": dyn_old, "mixed_ms": mix_new, "mixed_one_extent_ms": mix_old, "mixed_over_all_dynamic": mix_new / dyn_new, "mixed_over_all_dynamic_one_extent": mix_old / dyn_old});
    // What each walker adds to the mixed frame: its volumes for each mixed light it can
    // shadow on screen, and the take-out passes over where its shadows fall.
    let mut by_walkers = Vec::new();
    for walkers in [0, 1, 2, 4] {
        let mut scene = mixed_room.clone();
        add_walkers(&mut scene, walkers);
        let mut r = Renderer::new(ctx.gl().clone(), caps.clone());
        let gpu = r.upload(&scene)?;
        let frame = picture_settings(640, 480, camera);
        by_walkers.push((walkers, mean_frame_ms(&mut r, &scene, &gpu, &frame, frames)?));
    }
    let per_walker = (by_walkers[3].1 - by_walkers[0].1) / 4.0;
    let line: Vec<String> = by_walkers.iter().map(|(n, ms)| format!("{n}: {ms:.1}")).collect();
    println!("mixed frame by walkers, ms: {} ({per_walker:.1} ms per walker)", line.join(", "));
    let by_walkers: Vec<_> = by_walkers.iter().map(|(n, ms)| serde_json::json!({"walkers": n, "ms_per_frame": ms})).collect();
    Ok(serde_json::json!({"frames": rows, "interleaved": interleaved, "mixed_by_walkers": by_walkers, "mixed_ms_per_walker": per_walker}))
}

/// Mean milliseconds per frame over `frames` frames, after one warm-up frame (it compiles
/// the programs and makes the targets); read back included.
fn mean_frame_ms(
    r: &mut Renderer,
    scene: &kiln_scene::Scene,
    gpu: &kiln_render::GpuScene,
    frame: &FrameSettings,
    frames: u32,
) -> anyhow::Result<f64> {
    r.render(scene, gpu, frame)?;
    let t = Instant::now();
    for _ in 0..frames {
        r.render(scene, gpu, frame)?;
    }
    Ok(t.elapsed().as_secs_f64() * 1e3 / frames as f64)
}

/// Median milliseconds per frame of several configurations (each a closure that renders one
/// frame), their frames interleaved (A, B, A, B, ...) after a warm-up frame of each, so that
/// a machine whose load changes during the run slows each configuration alike: the ratios
/// between them hold where back-to-back blocks of frames would not.
fn interleaved_frame_ms(configs: &mut [&mut dyn FnMut() -> anyhow::Result<()>], frames: u32) -> anyhow::Result<Vec<f64>> {
    for c in configs.iter_mut() {
        c()?;
    }
    let mut times = vec![Vec::new(); configs.len()];
    for _ in 0..frames.max(1) {
        for (c, t) in configs.iter_mut().zip(&mut times) {
            let start = Instant::now();
            c()?;
            t.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    Ok(times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect())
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
        let scene = kiln_scene::procedural::props_on_floor(n);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_scene_is_lit_by_its_sun() {
        // Its sun was once a dynamic light, which the bake skips: the suite baked darkness.
        let scene = kiln_scene::procedural::props_on_floor(1);
        let o = kiln_bake::BakeOptions { texels_per_unit: Some(4.0), bounces: 0, world_map: None, ..Default::default() };
        let b = kiln_bake::bake(&scene, &o, &kiln_bake::Silent).unwrap();
        let probe = FloorProbe::new(&b).unwrap();
        let (_, sun) = b.output.layers.iter().find(|(k, _)| matches!(k, kiln_scene::LayerKind::Light { .. })).expect("the sun's layer");
        let layer: Vec<f32> = sun[probe.page].iter().map(|t| t[0]).collect();
        // 3 lux along (-0.4, -1, -0.3): E/pi = 3 cos(theta) / pi on open floor, none in the
        // sphere's shadow (its centre's shadow lands at (-0.32, -0.24)).
        let want = 3.0 / 1.25f32.sqrt() / std::f32::consts::PI;
        let got = probe.sample(&layer, 3.0, 3.0).unwrap();
        assert!((got - want).abs() < 0.02 * want, "open floor: {got}, expected {want}");
        assert!(probe.sample(&layer, -0.32, -0.24).unwrap() < 0.01 * want, "in the sphere's shadow");
    }

    #[test]
    fn the_floor_probe_reads_the_light_under_the_lamp() {
        let scene = calibration_scene(0);
        let o = kiln_bake::BakeOptions { texels_per_unit: Some(16.0), bounces: 0, world_map: None, ..Default::default() };
        let b = kiln_bake::bake(&scene, &o, &kiln_bake::Silent).unwrap();
        let probe = FloorProbe::new(&b).unwrap();
        let layer: Vec<f32> = b.output.layers[0].1[probe.page].iter().map(|t| t[0]).collect();
        // 79.58 W/sr at 2 m straight up: E/pi = 79.58 / 4 / pi; the box's shadow at (-1.5, 0.3).
        let want = 1000.0 / (4.0 * std::f32::consts::PI) / 4.0 / std::f32::consts::PI;
        let got = probe.sample(&layer, 1.5, -0.5).unwrap();
        assert!((got - want).abs() < 0.02 * want, "under the lamp: {got}, expected {want}");
        assert!(probe.sample(&layer, -1.5, 0.3).unwrap() < 0.01 * want, "in the box's shadow");
        assert_eq!(time_for_error(&[(1.0, 0.04, 16), (4.0, 0.02, 64)], 0.02), 4.0);
        assert!((time_for_error(&[(1.0, 0.04, 16), (4.0, 0.02, 64)], 0.01) - 16.0).abs() < 1e-9);
    }
}
