//! The probes suite (issue 28's cost): the per-object lookup on the CPU in µs per object per
//! frame (kiln-probes' `light_objects`, the walk from last frame's tetrahedron, as kiln
//! render runs it), and the frame over a bake with probes against the world maps, side by
//! side in one run, frames interleaved.

use crate::timing::{interleaved_frame_ms, picture_settings};
use glam::Vec3;
use kiln_gl::Capabilities;
use kiln_render::{DynamicLighting, FrameSettings, Renderer};
use kiln_scene::procedural::{add_walkers, shadow_room};
use kiln_scene::{Camera, ImportOptions};
use std::collections::HashMap;
use std::time::Instant;

/// Objects the lookup moves each frame.
const OBJECTS: usize = 64;
/// Frames of lookups.
const LOOKUP_FRAMES: usize = 2000;

/// The shadow room baked with mixed lights, world maps and probes, with four walkers.
fn baked_room() -> anyhow::Result<kiln_scene::Scene> {
    let dir = std::env::temp_dir().join(format!("kiln-bench-probes-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let source = dir.join("room.glb");
    std::fs::write(&source, kiln_scene::to_glb(&shadow_room()))?;
    let room = kiln_scene::load(&source, &ImportOptions::default())?;
    let o = kiln_bake::BakeOptions {
        light_mode: Some(kiln_scene::LightMode::Mixed),
        indirect_samples: 16,
        area_samples: 4,
        probes: Some(None),
        ..Default::default()
    };
    let baked = kiln_bake::bake(&room, &o, &kiln_bake::Silent).map_err(anyhow::Error::msg)?;
    let path = dir.join("room-probes.glb");
    std::fs::write(&path, kiln_bake::output::write_baked_glb(&source, &baked.output).map_err(anyhow::Error::msg)?)?;
    let mut scene = kiln_scene::load(&path, &ImportOptions::default())?;
    let _ = std::fs::remove_dir_all(&dir);
    for (animation, t) in add_walkers(&mut scene, 4) {
        kiln_anim::apply_animation(&mut scene, animation, t, kiln_anim::TimeMode::Loop);
    }
    Ok(scene)
}

pub(crate) fn bench_probes(ctx: &kiln_gl::HeadlessContext, caps: &Capabilities, frames: u32) -> anyhow::Result<serde_json::Value> {
    let scene = baked_room()?;
    let field = scene.baked.as_ref().and_then(|b| b.probes.clone()).ok_or_else(|| anyhow::anyhow!("the bake placed no probes"))?;
    // Objects circling the room's middle at walking pace (1.4 m/s at 60 fps), each its own
    // radius and height: most frames stay in their tetrahedron, some cross a face.
    let b = kiln_anim::skinned_bounds(&scene);
    let (centre, reach) = (b.center(), (b.max - b.min) * 0.4);
    let mut cursors = HashMap::new();
    let t = Instant::now();
    let mut sink = 0.0f32;
    for frame in 0..LOOKUP_FRAMES {
        let objects = (0..OBJECTS).map(|i| {
            let a = (frame as f32 / 60.0) * 1.4 / reach.x.max(0.5) + i as f32 * 0.7;
            let r = 0.3 + 0.7 * (i as f32 / OBJECTS as f32);
            let p = centre + Vec3::new(r * reach.x * a.cos(), (i % 5) as f32 * 0.2 - 0.4, r * reach.z * a.sin());
            (i, p - Vec3::splat(0.3), p + Vec3::splat(0.3))
        });
        for (_, sh) in kiln_probes::light_objects(&field, objects, &mut cursors) {
            sink += sh.a.0[0].x + sh.b.0[0].x;
        }
    }
    let us = t.elapsed().as_secs_f64() * 1e6 / (LOOKUP_FRAMES * OBJECTS) as f64;
    std::hint::black_box(sink);
    println!(
        "\nprobes: {} probes, {} tetrahedra; lookup {us:.3} µs per object per frame ({OBJECTS} objects, {LOOKUP_FRAMES} frames; goal <= 2)",
        field.positions.len(),
        field.tet_count()
    );

    let camera: Camera = {
        let perspective = kiln_scene::Projection::Perspective { fov_y: 50f32.to_radians(), near: 0.05 };
        Camera::look_at(Vec3::new(4.5, 5.5, 8.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y, perspective).map_err(anyhow::Error::msg)?
    };
    let modes = [DynamicLighting::Probes, DynamicLighting::WorldDirectional, DynamicLighting::World];
    let settings: Vec<FrameSettings> =
        modes.iter().map(|&m| FrameSettings { dynamic_lighting: m, ..picture_settings(640, 480, camera) }).collect();
    let r = Renderer::new(ctx.gl().clone(), caps.clone());
    let gpu = r.upload(&scene)?;
    let r = std::cell::RefCell::new(r);
    let frame = |f: &FrameSettings| r.borrow_mut().render(&scene, &gpu, f).map(drop).map_err(anyhow::Error::from);
    let ms =
        interleaved_frame_ms(&mut [&mut || frame(&settings[0]), &mut || frame(&settings[1]), &mut || frame(&settings[2])], frames * 2)?;
    println!("{:<56} {:>10} {:>8}", "probes: room, 4 walkers, 640x480, interleaved medians", "ms/frame", "ratio");
    let mut rows = Vec::new();
    for (m, &t) in ["probes", "world-directional", "world"].iter().zip(&ms) {
        let name = format!("--dynamic-lighting {m}");
        println!("{name:<56} {t:>10.2} {:>8.2}", t / ms[0]);
        rows.push(serde_json::json!({"config": name, "ms_per_frame": t, "ratio_to_probes": t / ms[0]}));
    }
    Ok(serde_json::json!({
        "probes": field.positions.len(),
        "tetrahedra": field.tet_count(),
        "lookup_us_per_object_frame": us,
        "frames": rows,
    }))
}
