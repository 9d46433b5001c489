//! `kiln web`: the flags, the scene and first frame they choose (as for `kiln render`), and
//! the folder written. The page itself is the kiln-web library's.

use crate::args;
use crate::render::{self, RenderArgs};
use anyhow::Context;
use clap::Args;
use glam::Vec3;
use kiln_anim::PosedScene;
use kiln_render::{FrameSettings, Renderer};
use std::path::{Path, PathBuf};

#[derive(Args)]
#[command(after_help = EXAMPLES, after_long_help = ABOUT_THE_PAGE)]
#[command(mut_arg("size", |a| {
    a.help("The frame kiln render would draw, and the size the exposure is metered at (the page fills \
            the browser window; a window of this size shows kiln render's frame)")
}))]
#[command(mut_arg("target", |a| {
    a.help("Point the camera looks at, with --eye (default: the centre of the scene's bounds); the page's \
            orbit controls turn about it")
}))]
#[command(mut_arg("time", |a| {
    a.help("Animation time of the first frame, in the file's own time units, as for kiln render; the \
            page plays on from it")
}))]
pub struct WebArgs {
    /// The baked glTF 2.0 scene (.gltf or .glb, from `kiln bake`)
    pub scene: PathBuf,
    /// The folder to write index.html and data.js into (made if missing)
    #[arg(short, long, value_name = "DIR", help_heading = "Output")]
    pub output: PathBuf,
    #[command(flatten)]
    pub files: args::FileAccess,
    // Camera, exposure and tone curve (`auto` is metered on a headless GL context), clock and
    // what moves, as for kiln render.
    #[command(flatten)]
    pub frame: args::FrameArgs,
}

/// `kiln web`'s examples, in `-h` and, after what the page draws, in `--help`.
macro_rules! examples {
    () => {
        "\
Examples:
  kiln bake scene.glb -o baked.glb && kiln web baked.glb -o site
  kiln web baked.glb -o site --eye 4,2,6 --target 0,1,0
  kiln web baked.glb -o site --add fox.glb@1,0,2,90:Walk --loop
Then open site/index.html in a browser (file:// works), or publish the folder as it is."
    };
}
const EXAMPLES: &str = examples!();

/// `kiln web --help`: what the page draws, its keys, and the examples.
const ABOUT_THE_PAGE: &str = concat!(
    "\
The page draws what `kiln render` draws for a baked world: lightmaps on static surfaces, \
world-space maps on dynamic ones, skinned and animated characters (--add) playing their clips, \
dynamic and mixed lights with the OpenGL light model, stencil shadow volumes from dynamic \
casters, base colour and emissive textures, alpha masks, exposure and tone curve. Blended \
surfaces, fog, lights on animated nodes and orthographic cameras are refused with the reason, \
for now.

Open DIR/index.html in a browser (file:// works) or publish DIR as it is on any static web \
server. Keys as in kiln view: drag or arrows orbit, wheel or W/S move in and out, A/D/Q/E fly \
sideways and up, L cycles the dynamic lighting, V the view (final, albedo, normals, lightmap, \
shadow mask of light 0), H toggles shadows, T the tone curve, X locks the exposure (it adapts \
otherwise), Space plays and pauses, . steps, I hides the frame time. The browser window's size \
is the canvas size. document.title says `kiln: ready` once the first frame is drawn, \
`kiln: error: ...` with the cause otherwise.

",
    examples!()
);

impl WebArgs {
    /// The same request as `kiln render` flags, so the scene, camera and frame are chosen by
    /// the very code that chooses them for `kiln render`.
    fn render_args(&self) -> RenderArgs {
        RenderArgs::for_frame(&self.scene, &self.files, &self.frame)
    }
}

/// A page to write: the posed scene, its first frame, and where the folder goes.
pub struct Site<'a> {
    /// The scene, posed, with the clips that posed it (the page plays them on).
    pub posed: &'a PosedScene,
    /// Whether the clips wrap past their end (`--loop`).
    pub looping: bool,
    /// The first frame: size, camera, exposure and everything `kiln render` would draw it with.
    pub frame: FrameSettings,
    /// The point the camera was aimed at, where it was placed by hand (the orbit controls
    /// turn about it); `None` for a file's camera or the framed default.
    pub looked_at: Option<Vec3>,
    /// Meter the exposure (`--exposure auto`) instead of using the frame's.
    pub meter: bool,
    /// The baked file the scene came from (named in data.js).
    pub source: &'a Path,
    /// The folder to write index.html and data.js into (made if missing).
    pub output: &'a Path,
}

pub fn run(a: WebArgs) -> anyhow::Result<()> {
    let r = a.render_args();
    let posed = crate::say::timed("import", || render::posed_scene(&r))?;
    let camera = render::choose_camera(&r, &posed.scene)?;
    let frame = render::frame_settings(&r, &posed.scene, camera);
    // With --eye the camera looks at --target or, as kiln render's does, the bounds' centre.
    let looked_at = a.frame.cam.eye.map(|_| a.frame.cam.target.unwrap_or_else(|| kiln_web::scene_centre(&posed.scene)));
    write_site(&Site {
        posed: &posed,
        looping: a.frame.clock.looping,
        frame,
        looked_at,
        meter: a.frame.look.fixed_ev().is_none(),
        source: &a.scene,
        output: &a.output,
    })
}

/// Writes the page of `site`: index.html (the renderer inlined) and data.js.
pub fn write_site(site: &Site) -> anyhow::Result<()> {
    let scene = &site.posed.scene;
    let mut frame = site.frame.clone();
    let target = kiln_web::orbit_target(&frame.camera, site.looked_at, scene);
    if site.meter {
        frame.exposure_ev = metered_exposure(scene, &frame)?;
    }
    let first =
        kiln_web::FirstFrame { frame: &frame, target, playing: &site.posed.playing, looping: site.looping, auto_exposure: site.meter };
    let data = kiln_web::page_data(scene, &first)?;
    let output = site.output;
    std::fs::create_dir_all(output).with_context(|| format!("{}: cannot make the folder", output.display()))?;
    let data_js = kiln_web::data_js(&file_name(site.source), &data);
    crate::output::write_atomically(&output.join("data.js"), data_js.as_bytes())?;
    let index = kiln_web::index_html();
    crate::output::write_atomically(&output.join("index.html"), index.as_bytes())?;
    crate::say::info!(
        "kiln: web: wrote {} (the renderer, an inline ES module of {} bytes) and data.js ({} KiB); open it in a browser or publish the folder",
        output.join("index.html").display(),
        kiln_web::renderer_module().len(),
        data_js.len() / 1024
    );
    Ok(())
}

/// `--exposure auto`: the EV kiln render picks for the same frame, metered on a headless GL
/// context; 0 EV (with a warning) where there is none.
fn metered_exposure(scene: &kiln_scene::Scene, frame: &kiln_render::FrameSettings) -> anyhow::Result<f32> {
    let (_ctx, mut renderer) = match Renderer::headless() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("kiln: warning: no headless GL context to meter the exposure ({e}); the page uses EV 0 (pass --exposure EV)");
            return Ok(0.0);
        }
    };
    let gpu = renderer.upload(scene)?;
    render::auto_exposure(&mut renderer, scene, &gpu, frame)
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}
