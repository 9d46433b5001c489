//! `kiln demo`: every technique kiln has in one run, with no input files. A procedural courtyard is
//! written as glTF, baked at world export (cached beside the images and reused while the
//! scene and settings are unchanged), and rendered with a procedural walker: stills, a
//! contact sheet of the debug views, an animated sequence, and the courtyard as a WebGL1 page
//! (`kiln web`).

use crate::output;
use anyhow::Context;
use clap::Args;
use glam::{Mat4, Vec3, Vec4};
use kiln_anim::{Character, Clip, Clock, SceneAssembly};
use kiln_render::{FrameSettings, Renderer, ToneMap, View};
use kiln_scene::{Camera, ImportOptions, Projection, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub struct DemoArgs {
    /// Folder for the images and the baked courtyard (created if missing)
    #[arg(short, long = "output", alias = "out", value_name = "DIR", default_value = "kiln-out")]
    pub out: PathBuf,
    /// Size of the stills in pixels: 16:9 pictures for a screen (kiln render's and kiln view's
    /// default is 640x480); the panels and the walk's frames are smaller
    #[arg(long, value_name = "WxH", default_value = "960x540", value_parser = crate::args::size)]
    pub size: (u32, u32),
    /// Frames of the walk, the animated sequence (12 per second: the default 5 s takes the
    /// walker from the sun past the red wall)
    #[arg(long, value_name = "N", default_value_t = 60)]
    pub frames: u32,
    /// Bake again even if a cached bake matches
    #[arg(long)]
    pub rebake: bool,
    /// Afterwards, open the baked courtyard with the walker in a window (`kiln view`)
    #[arg(long)]
    pub window: bool,
}

/// The demo's camera: from a corner of the courtyard, over the crates, at the walker's loop.
pub fn demo_camera() -> Camera {
    Camera::look_at(
        Vec3::new(5.0, 4.2, 5.4),
        Vec3::new(0.0, 0.6, 0.0),
        Vec3::Y,
        Projection::Perspective { fov_y: 55f32.to_radians(), near: 0.05 },
    )
    .expect("a valid camera")
}

/// Where the window and the page put the walker (as `--add` takes it): walking in place.
const WALKER_SPOT: &str = "0.5,0,0.8,200:walk";

/// Settings of the demo's bake (part of the cache key).
fn bake_options() -> kiln_bake::BakeOptions {
    // An afternoon sky, bluer overhead (E/pi about 0.15 on open ground, against the sun's 0.39
    // and the lamps' 0.5 near them): the shade and the walls' outer faces are not black.
    let sky = kiln_scene::Sky { horizon: Vec3::new(0.22, 0.24, 0.28), zenith: Vec3::new(0.09, 0.15, 0.3) };
    // Light probes at the automatic spacing light the walker (its shade and the red wall's
    // bounce).
    kiln_bake::BakeOptions { indirect_samples: 32, area_samples: 8, bounces: 2, sky: Some(sky), probes: Some(None), ..Default::default() }
}

/// Bakes `courtyard.glb` into `courtyard.baked.glb` unless a bake of the same bytes with the
/// same settings is already there.
fn baked_courtyard(dir: &Path, rebake: bool) -> anyhow::Result<(PathBuf, bool)> {
    let source = dir.join("courtyard.glb");
    let baked = dir.join("courtyard.baked.glb");
    let key_file = dir.join("courtyard.bake-key");
    let bytes = kiln_scene::to_glb(&kiln_scene::showcase::authored_courtyard());
    let options = bake_options();
    // FNV-1a over the scene and the settings: cheap, stable across runs and machines.
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    for b in bytes.iter().chain(format!("{options:?}").as_bytes()) {
        hash = (hash ^ *b as u64).wrapping_mul(0x100_0000_01b3);
    }
    let key = format!("{hash:016x}\n");
    let cached = !rebake && baked.exists() && std::fs::read_to_string(&key_file).is_ok_and(|k| k == key);
    if !cached {
        output::write_atomically(&source, &bytes)?;
        let scene = kiln_scene::load(&source, &ImportOptions::default())?;
        let result = kiln_bake::bake(&scene, &options, &kiln_bake::Silent).map_err(|e| anyhow::anyhow!("baking the courtyard: {e}"))?;
        let glb = kiln_bake::output::write_baked_glb(&source, &result.output).map_err(|e| anyhow::anyhow!("writing the bake: {e}"))?;
        output::write_atomically(&baked, &glb)?;
        output::write_atomically(&key_file, key.as_bytes())?;
        let probes = result.stats.probes.as_ref().map_or(String::new(), |p| format!(" ({} light probes in {:.1} s)", p.probes, p.seconds));
        crate::say::info!(
            "kiln: baked the courtyard: {} texels, {} rays in {:.1} s{probes} -> {}",
            result.stats.texels,
            result.stats.rays,
            result.stats.seconds,
            baked.display()
        );
    }
    Ok((baked, cached))
}

/// The walker's placement and pose at time `t`.
fn pose(scene: &mut Scene, root: usize, animation: usize, t: f32) {
    let (p, yaw) = kiln_scene::procedural::courtyard_path(t);
    let placement = Mat4::from_translation(p) * Mat4::from_rotation_y(yaw);
    let (scale, rotation, translation) = placement.to_scale_rotation_translation();
    scene.nodes[root].local = placement;
    scene.nodes[root].trs = kiln_scene::Trs { translation, rotation, scale };
    kiln_anim::apply_animation(scene, animation, t, kiln_anim::TimeMode::Loop);
}

/// Copies `panels` (RGBA8, all `w` x `h`) into a grid `columns` wide.
fn contact_sheet(panels: &[Vec<u8>], w: u32, h: u32, columns: u32) -> (u32, u32, Vec<u8>) {
    let rows = (panels.len() as u32).div_ceil(columns);
    let (sw, sh) = (columns * w + (columns + 1) * 4, rows * h + (rows + 1) * 4);
    let mut sheet = vec![0u8; (sw * sh * 4) as usize];
    for px in sheet.chunks_exact_mut(4) {
        px.copy_from_slice(&[24, 24, 28, 255]);
    }
    for (i, panel) in panels.iter().enumerate() {
        let (cx, cy) = (4 + (i as u32 % columns) * (w + 4), 4 + (i as u32 / columns) * (h + 4));
        for y in 0..h {
            for x in 0..w {
                let s = ((y * w + x) * 4) as usize;
                let d = (((cy + y) * sw + cx + x) * 4) as usize;
                // Transparent panel pixels (masks) show the sheet's background.
                let a = panel[s + 3] as u32;
                for c in 0..3 {
                    sheet[d + c] = ((panel[s + c] as u32 * a + sheet[d + c] as u32 * (255 - a)) / 255) as u8;
                }
            }
        }
    }
    (sw, sh, sheet)
}

/// The combined world-space map as a picture (E/pi, sRGB), nearest-scaled to a panel.
fn world_map_panel(scene: &Scene, w: u32, h: u32) -> Option<Vec<u8>> {
    let b = scene.baked.as_ref()?;
    let map = b.world_maps.iter().find(|m| m.light.is_none())?;
    let img = &scene.images[map.image];
    let srgb = |c: f32| {
        let c = c.clamp(0.0, 1.0);
        (if c <= 0.0031308 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 } * 255.0) as u8
    };
    let mut out = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let p = img.pixel(x * img.width / w, y * img.height / h);
            let m = p[3] as f32 / 255.0 * map.range;
            out.extend_from_slice(&[srgb(p[0] as f32 / 255.0 * m), srgb(p[1] as f32 / 255.0 * m), srgb(p[2] as f32 / 255.0 * m), 255]);
        }
    }
    Some(out)
}

/// What `kiln demo` makes: the folder, the stills' size, the walk's frames, and whether to
/// bake again though a cached bake matches.
pub struct Demo {
    pub out: PathBuf,
    pub size: (u32, u32),
    pub frames: u32,
    pub rebake: bool,
}

/// The files of a demo that `kiln view` opens: the baked courtyard and the walker.
pub struct Written {
    pub baked: PathBuf,
    pub walker: PathBuf,
}

/// The walker of the page and the window, as `--add` places it: walking in place.
fn page_walker(path: &Path) -> Character {
    Character { yaw_degrees: 200.0, clip: Clip::Named("walk".into()), ..Character::file(path, Vec3::new(0.5, 0.0, 0.8)) }
}

pub fn run(a: DemoArgs) -> anyhow::Result<()> {
    let written = write(&Demo { out: a.out, size: a.size, frames: a.frames, rebake: a.rebake })?;
    if a.window {
        // The window gets a context of its own: the headless one is released by now.
        crate::view::run(window_args(&written, a.size)?)?;
    }
    Ok(())
}

/// The window of `--window`: `kiln view` on the baked courtyard with the walker, the stills'
/// camera and the walk looping, as these flags ask it.
fn window_args(written: &Written, (w, h): (u32, u32)) -> anyhow::Result<crate::view::ViewArgs> {
    use clap::Parser;
    #[derive(Parser)]
    struct Wrapper {
        #[command(flatten)]
        view: crate::view::ViewArgs,
    }
    let (baked, add, size) =
        (written.baked.display().to_string(), format!("{}@{WALKER_SPOT}", written.walker.display()), format!("{w}x{h}"));
    let flags = ["kiln", &baked, "--add", &add, "--size", &size, "--eye", "5,4.2,5.4", "--target", "0,0.6,0", "--fov-y", "55"];
    Ok(Wrapper::try_parse_from(flags.iter().chain(&["--near", "0.05", "--loop"]))?.view)
}

/// Everything `kiln demo` writes into `d.out`, the bake included unless cached: stills, the
/// contact sheet, the walk, demo.json and the page.
pub fn write(a: &Demo) -> anyhow::Result<Written> {
    let started = Instant::now();
    std::fs::create_dir_all(a.out.join("panels")).with_context(|| format!("{}: cannot create the folder", a.out.display()))?;
    std::fs::create_dir_all(a.out.join("walk")).with_context(|| format!("{}: cannot create the folder", a.out.display()))?;
    let (baked_path, cached) = baked_courtyard(&a.out, a.rebake)?;
    if cached {
        crate::say::info!("kiln: reused the cached bake {}", baked_path.display());
    }
    // The walker is posed frame by frame below, along its path.
    let walker = kiln_scene::procedural::humanoid(Vec4::new(0.85, 0.55, 0.35, 1.0));
    let still = Character { clip: Clip::Still, ..Character::scene(walker, "walker", Vec3::ZERO) };
    let posed = SceneAssembly::new(&baked_path).character(still).build(&mut |_| {})?;
    let (mut scene, offsets) = (posed.scene, posed.characters[0]);
    let (_ctx, mut renderer) = Renderer::headless()?;
    let gpu = renderer.upload(&scene)?;
    let camera = demo_camera();
    let sky = crate::args::baked_sky(&scene);
    let (w, h) = a.size;
    // The walker takes the probes' light, as kiln render's default does for this file.
    let lighting = kiln_render::default_dynamic_lighting(&scene);
    let settings = |view: View, light: Option<usize>, w: u32, h: u32, exposure_ev: f32| {
        let mut frame = FrameSettings::new(w, h, camera);
        frame.dynamic_lighting = lighting;
        frame.view = view;
        frame.light = light;
        frame.background = if view == View::ShadowMask { [0.0; 4] } else { crate::args::DEFAULT_BACKGROUND };
        frame.sky = sky;
        // The same exposure path as `kiln render`: metered once (so the walk does not pump),
        // tone mapped in the views that show the picture.
        if view.shows_picture() {
            frame.exposure_ev = exposure_ev;
            frame.tone_map = ToneMap::Neutral;
        }
        frame
    };
    pose(&mut scene, offsets.root, offsets.animations, 0.6);
    let exposure_ev = crate::render::auto_exposure(&mut renderer, &scene, &gpu, &settings(View::Final, None, w, h, 0.0))?;
    let mut render = |scene: &mut Scene, t: f32, view: View, light: Option<usize>, w: u32, h: u32| -> anyhow::Result<Vec<u8>> {
        pose(scene, offsets.root, offsets.animations, t);
        Ok(renderer.render(scene, &gpu, &settings(view, light, w, h, exposure_ev))?)
    };
    let mut written = Vec::new();
    // Stills of the final frame along the walk.
    for (i, t) in [0.6f32, 3.0, 5.5].into_iter().enumerate() {
        let path = a.out.join(format!("demo-{}.png", i + 1));
        output::write_png(&path, w, h, &render(&mut scene, t, View::Final, None, w, h)?)?;
        written.push(format!("{} (final frame, t = {t} s)", path.display()));
    }
    std::fs::copy(a.out.join("demo-1.png"), a.out.join("demo.png")).context("copying demo.png")?;
    // The contact sheet: every technique's debug view at one moment.
    let (pw, ph) = ((w / 3).max(16), (h / 3).max(16));
    let t = 3.0;
    let lights = scene.light_instances().len();
    let mut views: Vec<(String, View, Option<usize>)> = vec![
        ("final".into(), View::Final, None),
        ("albedo".into(), View::Albedo, None),
        ("lightmap".into(), View::Lightmap, None),
        ("stencil".into(), View::Stencil, None),
        ("shadow-volumes".into(), View::ShadowVolumes, None),
        ("normals".into(), View::Normals, None),
    ];
    for l in 0..lights {
        views.push((format!("light-{l}"), View::Light, Some(l)));
    }
    for l in 0..lights {
        views.push((format!("shadow-mask-{l}"), View::ShadowMask, Some(l)));
    }
    let mut panels = Vec::new();
    let mut legend = String::new();
    for (name, view, light) in &views {
        let pixels = render(&mut scene, t, *view, *light, pw, ph)?;
        output::write_png(&a.out.join("panels").join(format!("{name}.png")), pw, ph, &pixels)?;
        legend.push_str(name);
        legend.push('\n');
        panels.push(pixels);
    }
    if let Some(map) = world_map_panel(&scene, pw, ph) {
        output::write_png(&a.out.join("panels").join("world-map.png"), pw, ph, &map)?;
        legend.push_str("world-map\n");
        panels.push(map);
    }
    let (sw, sh, sheet) = contact_sheet(&panels, pw, ph, 4);
    let sheet_path = a.out.join("contact-sheet.png");
    output::write_png(&sheet_path, sw, sh, &sheet)?;
    output::write_atomically(&a.out.join("contact-sheet.txt"), legend.as_bytes())?;
    written.push(format!("{} (debug views, left to right, top to bottom: {})", sheet_path.display(), legend.trim().replace('\n', ", ")));
    // The animated sequence.
    let (fw, fh) = ((w / 2).max(16), (h / 2).max(16));
    for f in 0..a.frames {
        let t = f as f32 / 12.0;
        output::write_png(
            &a.out.join("walk").join(format!("frame-{f:03}.png")),
            fw,
            fh,
            &render(&mut scene, t, View::Final, None, fw, fh)?,
        )?;
    }
    written.push(format!("{} ({} frames at 12 fps)", a.out.join("walk").display(), a.frames));
    // What a test or another program needs to reproduce any image.
    let (eye, target) = (Vec3::new(5.0, 4.2, 5.4), Vec3::new(0.0, 0.6, 0.0));
    let manifest = serde_json::json!({
        "camera": {"eye": eye.to_array(), "target": target.to_array(), "up": [0, 1, 0], "fov_y_degrees": 55, "near": 0.05},
        "baked": baked_path.display().to_string(),
        "panel_size": [pw, ph],
        "panel_time": t,
        "panels": views.iter().map(|v| v.0.clone()).collect::<Vec<_>>(),
        "walker": "kiln_scene::procedural::humanoid placed by courtyard_path(t), clip 'walk' looping",
    });
    output::write_atomically(&a.out.join("demo.json"), serde_json::to_string_pretty(&manifest)?.as_bytes())?;
    // The courtyard as a WebGL1 page (kiln web): the walker walks in place where the window
    // puts it, with the stills' camera and exposure.
    let walker_path = a.out.join("walker.glb");
    output::write_atomically(&walker_path, &kiln_scene::to_glb(&kiln_scene::procedural::humanoid(Vec4::new(0.85, 0.55, 0.35, 1.0))))?;
    let site = a.out.join("web");
    let spec = format!("{}@{WALKER_SPOT}", walker_path.display());
    let clock = Clock { animation: None, time: Some(0.6), looping: true };
    let page = crate::render::build(&SceneAssembly::new(&baked_path).clock(clock).character(page_walker(&walker_path)), &[spec])?;
    let frame = FrameSettings { ambient: kiln_render::default_ambient(&page.scene), ..settings(View::Final, None, w, h, exposure_ev) };
    crate::web::write_site(&crate::web::Site {
        posed: &page,
        looping: true,
        frame,
        looked_at: Some(Vec3::new(0.0, 0.6, 0.0)),
        meter: false,
        source: &baked_path,
        output: &site,
    })?;
    written.push(format!("{} (the courtyard as a WebGL1 page: open it in a browser)", site.join("index.html").display()));
    for line in &written {
        crate::say::info!("kiln: wrote {line}");
    }
    crate::say::info!("kiln: GL: {} ({}); {:.1} s in all", renderer.caps.renderer, renderer.caps.version, started.elapsed().as_secs_f64());
    Ok(Written { baked: baked_path, walker: walker_path })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_is_kiln_view_with_the_stills_camera() {
        let written = Written { baked: PathBuf::from("out/courtyard.baked.glb"), walker: PathBuf::from("out/walker.glb") };
        let v = window_args(&written, (960, 540)).unwrap();
        let c = demo_camera();
        assert_eq!((v.frame.cam.size, v.frame.cam.near, v.frame.clock.looping), ((960, 540), Some(0.05), true));
        assert!((v.frame.cam.eye.unwrap() - c.eye()).length() < 1e-4, "the window's eye is the stills'");
        assert!((v.frame.cam.fov_y.to_radians() - 55f32.to_radians()).abs() < 1e-6);
        assert_eq!(v.frame.dynamic.add, vec![format!("out/walker.glb@{WALKER_SPOT}")]);
    }

    #[test]
    fn the_page_places_the_walker_where_the_window_does() {
        let path = Path::new("out/walker.glb");
        let (page, window) = (page_walker(path), crate::render::parse_add(&format!("{}@{WALKER_SPOT}", path.display())).unwrap());
        assert_eq!(page.placement(), window.placement());
        assert_eq!((&page.clip, page.time_offset), (&window.clip, window.time_offset));
        assert!(matches!((&page.source, &window.source), (kiln_anim::Source::File(a), kiln_anim::Source::File(b)) if a == b));
    }
}
