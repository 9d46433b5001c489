//! The frame suites: the render modes on the demo scene and imported files, the skinning
//! shaders, shadow volumes and frames over a bake, each configuration side by side.

use crate::timing::{interleaved_frame_ms, mean_frame_ms, pass_breakdown, picture_settings};
use kiln_gl::Capabilities;
use kiln_render::{FrameSettings, Renderer, View};
use kiln_scene::procedural::{add_walkers, shadow_room};
use kiln_scene::{Camera, ImportOptions};
use std::path::PathBuf;
use std::time::Instant;

/// Frame time of the demo scene in three configurations, and of each imported file.
pub(crate) fn bench_render(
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
pub(crate) fn bench_skinning(ctx: &kiln_gl::HeadlessContext, caps: &Capabilities, frames: u32) -> anyhow::Result<serde_json::Value> {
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
    walk(&mut scene, 4);
    scene
}

/// Places `count` walkers into the room ([`add_walkers`]) and poses each mid-walk.
fn walk(scene: &mut kiln_scene::Scene, count: usize) {
    for (animation, t) in add_walkers(scene, count) {
        kiln_anim::apply_animation(scene, animation, t, kiln_anim::TimeMode::Loop);
    }
}

/// The camera of the shadow and prebaked suites: over a corner of the room, at its middle.
pub(crate) fn room_camera() -> anyhow::Result<Camera> {
    use glam::Vec3;
    let perspective = kiln_scene::Projection::Perspective { fov_y: 50f32.to_radians(), near: 0.05 };
    Camera::look_at(Vec3::new(4.5, 5.5, 8.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y, perspective).map_err(anyhow::Error::msg)
}

/// Frame time of the shadow scene with shadows off, z-pass where safe, forced z-fail, each
/// with and without scissoring, side by side; and silhouette extraction throughput.
pub(crate) fn bench_shadows(ctx: &kiln_gl::HeadlessContext, caps: &Capabilities, frames: u32) -> anyhow::Result<serde_json::Value> {
    use glam::Vec3;
    let scene = shadow_scene();
    let camera = room_camera()?;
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

/// Frame time of the shadow room with its walkers, side by side: all lights dynamic with
/// shadow volumes from every caster (the Doom 3 way), mixed lights over a bake (the talk's
/// way: volumes only from the walkers), all lights baked, and vertex-lit without shadows.
pub(crate) fn bench_prebaked(ctx: &kiln_gl::HeadlessContext, caps: &Capabilities, frames: u32) -> anyhow::Result<serde_json::Value> {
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
        walk(scene, 4);
    }
    let dynamic_scene = shadow_scene();
    let camera = room_camera()?;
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
        walk(&mut scene, walkers);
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
