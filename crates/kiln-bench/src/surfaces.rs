//! The surfaces suite (issue 27's cost): what normal maps and the metal-roughness-occlusion
//! texture add to a frame lit by dynamic lights per pixel, on the same room in one run, frames
//! interleaved. Specular (normalised Blinn-Phong from metal and roughness) is part of every
//! lit program, so its cost is in every row; the rows' differences are the maps' fetches and
//! the tangent frame.

use crate::frames::room_camera;
use crate::timing::{interleaved_frame_ms, pass_breakdown, picture_settings, write_frame};
use kiln_gl::Capabilities;
use kiln_render::{FrameSettings, Renderer};
use kiln_scene::procedural::{shadow_room, tile_normal_map, tile_orm_map, SceneBuilder};
use kiln_scene::Scene;

/// The room's stone as authored: `normal` gives it a tiled normal map, `orm` a packed
/// occlusion-roughness-metal map (both 512 texels of 8 tiles, a quarter of them over each 0.5 m
/// cell of the floor, whose UVs run 0..1 per cell: 25 cm tiles).
fn authored_room(normal: bool, orm: bool) -> Scene {
    let room = shadow_room();
    let materials = room.materials.len();
    let mut b = SceneBuilder::from_scene(room);
    let normal_map = normal.then(|| b.texture(tile_normal_map(512, 8, 6.0), 0.25));
    let orm_map = orm.then(|| b.texture(tile_orm_map(512, 8, 0.55, (0.3, 0.7), 0.0), 0.25));
    for i in 0..materials {
        let m = b.material_mut(i);
        m.normal_texture = normal_map;
        m.metallic_roughness_texture = orm_map;
        m.occlusion_texture = orm_map;
        m.roughness = 1.0;
    }
    // The builder gives the normal-mapped stone its tangents, as the importer would.
    b.build()
}

/// Frame time of the room (3 point lights per pixel, no shadows, 640x480) with its stone
/// matte, normal-mapped, with the packed map, and with both, interleaved; printed with each
/// row's ratio to the matte frame; with `frames_dir`, writes each configuration's frame there.
pub(crate) fn bench_surfaces(
    ctx: &kiln_gl::HeadlessContext,
    caps: &Capabilities,
    frames: u32,
    frames_dir: Option<&std::path::Path>,
) -> anyhow::Result<serde_json::Value> {
    let configs = [
        ("base colour and factors (matte stone)", false, false),
        ("+ normal map (tangent frame, one fetch)", true, false),
        ("+ metal-roughness-occlusion map (one fetch)", false, true),
        ("normal map and metal-roughness-occlusion map", true, true),
    ];
    let camera = room_camera()?;
    let frame = FrameSettings { shadows: false, ..picture_settings(640, 480, camera) };
    let mut drawn = Vec::new();
    for (_, normal, orm) in configs {
        let scene = authored_room(normal, orm);
        let r = Renderer::new(ctx.gl().clone(), caps.clone());
        let gpu = r.upload(&scene)?;
        drawn.push((r, scene, gpu));
    }
    let ms = {
        let mut renders: Vec<Box<dyn FnMut() -> anyhow::Result<()> + '_>> = drawn
            .iter_mut()
            .map(|(r, scene, gpu)| {
                let frame = &frame;
                Box::new(move || r.render(scene, gpu, frame).map(drop).map_err(anyhow::Error::from))
                    as Box<dyn FnMut() -> anyhow::Result<()>>
            })
            .collect();
        let mut refs: Vec<&mut dyn FnMut() -> anyhow::Result<()>> = renders.iter_mut().map(|b| b.as_mut() as _).collect();
        interleaved_frame_ms(&mut refs, frames * 2)?
    };
    println!("\n{:<52} {:>10} {:>8}", "surfaces: room, 3 point lights per pixel, 640x480", "ms/frame", "ratio");
    let mut rows = Vec::new();
    for (((name, normal, orm), &t), (r, scene, gpu)) in configs.into_iter().zip(&ms).zip(&mut drawn) {
        println!("{name:<52} {t:>10.2} {:>8.2}", t / ms[0]);
        let passes = pass_breakdown(r, scene, gpu, &frame, frames)?;
        rows.push(serde_json::json!({"config": name, "default": false, "normal_map": normal, "orm_map": orm, "ms_per_frame": t, "ratio_to_matte": t / ms[0], "passes_ms": passes}));
    }
    println!("(interleaved medians; specular is in every row: every lit program has it)");
    if let Some(out) = frames_dir {
        std::fs::create_dir_all(out).map_err(|e| anyhow::anyhow!("{}: cannot create the folder for the frames ({e})", out.display()))?;
        for (i, (r, scene, gpu)) in drawn.iter_mut().enumerate() {
            let path = out.join(format!("surfaces-{}.png", i + 1));
            write_frame(&path, &r.render(scene, gpu, &frame)?, (frame.width, frame.height))?;
            println!("kiln: wrote {} ({})", path.display(), configs[i].0);
        }
    }
    Ok(serde_json::json!({ "frames": rows }))
}
