//! `kiln render`: one scene, one camera, one PNG.

use crate::args::{self, DIAGNOSTICS};
use crate::{output, say};
use anyhow::{bail, Context};
use clap::Args;
use glam::Vec3;
use kiln_anim::{AssemblyError, AssemblyWarning, Character, Clip, Clock, PointLight, PosedScene, SceneAssembly};
use kiln_render::{Fog, FrameSettings, GpuScene, Renderer, View};
use kiln_scene::{Camera, ImportOptions, Projection, Scene};
use std::path::PathBuf;

#[derive(Args)]
#[command(after_help = EXAMPLES)]
pub struct RenderArgs {
    /// The glTF 2.0 scene (.gltf or .glb), baked or not
    pub scene: PathBuf,
    /// The image to write: a .png, or a .pfm for the final view's linear colour before
    /// exposure and tone curve or the lightmap view's E/pi (written to a temporary file, then
    /// renamed; other extensions are refused)
    #[arg(short, long, value_name = "FILE", value_parser = output::image_path, help_heading = "Output")]
    pub output: PathBuf,
    #[command(flatten)]
    pub files: args::FileAccess,
    #[command(flatten)]
    pub frame: args::FrameArgs,
    /// What to draw: the picture or one of the debug views
    #[arg(long, value_enum, default_value_t = View::Final, help_heading = "Output")]
    pub view: View,
    /// The depth view's range along the view axis (default: the scene's bounds as seen from
    /// the camera)
    #[arg(long, value_name = "NEAR,FAR", value_parser = args::range, help_heading = "Output")]
    pub depth_range: Option<(f32, f32)>,
    /// Fog: linear:START:END[:R,G,B] or exp:DENSITY[:R,G,B] (distances from the eye, colour
    /// linear, default 0.6,0.65,0.7)
    #[arg(long, value_name = "FOG", value_parser = args::fog, help_heading = "Lighting and shadows")]
    pub fog: Option<Fog>,
    /// Add a point light (repeatable; numbered after the scene's own)
    #[arg(
        long = "light-add",
        value_name = "point:X,Y,Z:R,G,B:INTENSITY",
        allow_hyphen_values = true,
        help_heading = "Lighting and shadows"
    )]
    pub light_add: Vec<String>,
    /// The light a per-light view shows (shadow-mask, light), counting from 0 as `kiln info`
    /// lists them
    #[arg(long, value_name = "N", help_heading = "Output")]
    pub light: Option<usize>,
    /// Do not scissor lights to their screen bounds (for comparison)
    #[arg(long, help_heading = DIAGNOSTICS)]
    pub no_scissor: bool,
    /// Cast the volumes of dynamic casters from their full meshes, not from the simplified
    /// shadow proxies kiln makes of them (for comparison)
    #[arg(long, help_heading = DIAGNOSTICS)]
    pub full_shadow_meshes: bool,
    /// End every volume of a light at one extent past the farthest surface, not each
    /// caster's where its own shadow leaves the surfaces drawn (for comparison)
    #[arg(long, help_heading = DIAGNOSTICS)]
    pub global_volume_extent: bool,
    /// Ignore a baked file's lightmaps and light everything dynamically
    #[arg(long, help_heading = "Lighting and shadows")]
    pub no_bake: bool,
    /// Pack the base-colour textures into atlas pages first, so that draws which differed
    /// only in their texture can share one (says what it packed and what it kept out)
    #[arg(long, help_heading = DIAGNOSTICS)]
    pub atlas: bool,
    /// Print what the frame drew (shadowed lights, volume casters, z-fail casters,
    /// silhouette quads, scissor pixels)
    #[arg(long, help_heading = DIAGNOSTICS)]
    pub stats: bool,
    /// Render the frame N times after one warm-up; with --stats, print the median ms/frame
    /// (read back included) and where the time went per pass
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100_000), help_heading = DIAGNOSTICS)]
    pub repeat: u32,
    /// Check glGetError after every step of the frame and stop at the first GL fault
    /// (also KILN_GL_DEBUG=1)
    #[arg(long, help_heading = DIAGNOSTICS)]
    pub gl_debug: bool,
    /// Skinning shaders: unrolled (1, 2, 4 or 8 influences, chosen per primitive) or
    /// textbook, a loop that transforms the vertex by each influence's joint in turn with a
    /// branch per weight (kept for comparison)
    #[arg(long, default_value = "unrolled", value_parser = ["unrolled", "textbook"], help_heading = DIAGNOSTICS)]
    pub skinning: String,
}

/// `kiln render --help`'s examples.
const EXAMPLES: &str = "\
Examples:
  kiln render baked.glb -o out.png
  kiln render baked.glb -o out.png --size 1280x720 --eye 4,2,6 --target 0,1,0
  kiln render baked.glb -o mask.png --view shadow-mask --light 0
  kiln render world.glb -o walk.png --add fox.glb@1,0,2,90:Walk --time 0.5
  kiln render baked.glb -o linear.pfm    (linear colour, before exposure)";

impl RenderArgs {
    /// The render options of a scene, its file access and the shared frame flags (those of
    /// `kiln view` and `kiln web`), with render's defaults for the rest: the very code that
    /// chooses render's scene, camera and frame chooses theirs.
    pub fn for_frame(scene: &std::path::Path, files: &args::FileAccess, frame: &args::FrameArgs) -> Self {
        Self { frame: frame.clone(), ..Self::of_file(scene, files) }
    }

    /// `kiln render SCENE` with render's defaults and the file-access rule `files`.
    pub fn of_file(scene: &std::path::Path, files: &args::FileAccess) -> Self {
        use clap::Parser;
        #[derive(Parser)]
        struct Wrapper {
            #[command(flatten)]
            args: RenderArgs,
        }
        let w = Wrapper::parse_from(["kiln", "scene.glb", "-o", "unused.png"]);
        Self { scene: scene.to_path_buf(), files: files.clone(), ..w.args }
    }
}

/// Parses `PATH@X,Y,Z[,YAW[,SCALE]][:ANIMATION[:TIME_OFFSET]]`; the last `@` separates the path.
pub fn parse_add(s: &str) -> anyhow::Result<Character> {
    let usage = "expected PATH@X,Y,Z[,YAW_DEGREES[,SCALE]][:ANIMATION[:TIME_OFFSET]]";
    let (path, rest) = s.rsplit_once('@').ok_or_else(|| anyhow::anyhow!("--add {s:?}: {usage}"))?;
    let mut parts = rest.splitn(3, ':');
    let coords = args::floats(parts.next().unwrap_or(""), &[3, 4, 5]).map_err(|e| anyhow::anyhow!("--add {s:?}: {e} ({usage})"))?;
    let scale = coords.get(4).copied().unwrap_or(1.0);
    if scale <= 0.0 {
        bail!("--add {s:?}: the scale must be positive");
    }
    let clip = parts.next().filter(|a| !a.is_empty()).map_or(Clip::First, |a| Clip::Named(a.to_string()));
    let time_offset = match parts.next() {
        None => 0.0,
        Some(t) => t
            .parse::<f32>()
            .ok()
            .filter(|t| t.is_finite())
            .ok_or_else(|| anyhow::anyhow!("--add {s:?}: time offset {t:?} is not a number"))?,
    };
    Ok(Character {
        yaw_degrees: coords.get(3).copied().unwrap_or(0.0),
        scale,
        clip,
        time_offset,
        ..Character::file(path, Vec3::new(coords[0], coords[1], coords[2]))
    })
}

/// The scene the flags ask for: the world, the characters of `--add`, the clips of
/// `--time`/`--animation`/`--loop` and the lights of `--light-add`.
pub fn assembly(a: &RenderArgs) -> anyhow::Result<SceneAssembly> {
    let clock = Clock { animation: a.frame.clock.animation.clone(), time: a.frame.clock.time, looping: a.frame.clock.looping };
    let mut assembly = SceneAssembly::new(&a.scene).import_options(a.files.import_options()).clock(clock);
    for spec in &a.frame.dynamic.add {
        assembly = assembly.character(parse_add(spec)?);
    }
    for spec in &a.light_add {
        let (position, color, intensity) = parse_light_add(spec)?;
        assembly = assembly.point_light(PointLight { name: format!("--light-add {spec}"), position, color, intensity });
    }
    Ok(assembly)
}

/// Loads the scene with its characters and poses every clip that plays. Returns the scene.
pub fn build_scene(a: &RenderArgs) -> anyhow::Result<Scene> {
    Ok(posed_scene(a)?.scene)
}

/// The scene as [`build_scene`] poses it, with the clips that pose it (`kiln web`'s page
/// plays them on from there).
pub fn posed_scene(a: &RenderArgs) -> anyhow::Result<PosedScene> {
    build(&assembly(a)?, &a.frame.dynamic.add)
}

/// Builds `assembly`, saying its warnings on stderr as they arise; `adds` are the `--add`
/// specs its characters came from (the warnings name them).
pub fn build(assembly: &SceneAssembly, adds: &[String]) -> anyhow::Result<PosedScene> {
    assembly.build(&mut |w| warn(&w, adds)).map_err(|e| match e {
        AssemblyError::Import(e) => e.into(),
        AssemblyError::NoAnimations { path } => {
            anyhow::anyhow!("{}: --time/--animation given, but the file has no animations", path.display())
        }
        e => e.into(),
    })
}

fn warn(w: &AssemblyWarning, adds: &[String]) {
    eprintln!("{}", warning_line(w, adds));
}

/// An assembly's warning, as the commands say it.
pub fn warning_line(w: &AssemblyWarning, adds: &[String]) -> String {
    match w {
        AssemblyWarning::Import { path, message } => format!("kiln: warning: {}: {message}", path.display()),
        AssemblyWarning::OutOfScale { character, height, world_size } => {
            let (spec, ratio) = (adds.get(*character).map_or("", String::as_str), height / world_size);
            format!(
                "kiln: warning: --add {spec}: the character is {height:.3} units tall in a world {world_size:.3} units across \
                 ({ratio:.3} of it); if its units differ (centimetres in a world of metres), give a scale: PATH@X,Y,Z,YAW,SCALE"
            )
        }
    }
}

/// The scene in `path` alone, its import warnings on stderr (`kiln bake`'s input).
pub fn load_scene(path: &std::path::Path, options: &ImportOptions) -> anyhow::Result<Scene> {
    Ok(build(&SceneAssembly::new(path).import_options(options.clone()), &[])?.scene)
}

/// Parses `point:X,Y,Z:R,G,B:INTENSITY`.
pub fn parse_light_add(s: &str) -> anyhow::Result<(Vec3, Vec3, f32)> {
    let usage = "expected point:X,Y,Z:R,G,B:INTENSITY";
    let parts: Vec<&str> = s.split(':').collect();
    let bad = |e: String| anyhow::anyhow!("--light-add {s:?}: {e} ({usage})");
    match parts.as_slice() {
        ["point", p, c, i] => {
            let position = args::vec3(p).map_err(bad)?;
            let color = args::vec3(c).map_err(bad)?;
            let intensity =
                i.parse::<f32>().ok().filter(|v| v.is_finite() && *v >= 0.0).ok_or_else(|| bad(format!("{i:?} is not an intensity")))?;
            if color.min_element() < 0.0 {
                return Err(bad("colour components must not be negative".into()));
            }
            Ok((position, color, intensity))
        }
        _ => Err(bad("unknown form".into())),
    }
}

/// The camera the contract describes (README, "Camera contract").
pub fn choose_camera(a: &RenderArgs, scene: &Scene) -> anyhow::Result<Camera> {
    let (w, h) = a.frame.cam.size;
    let aspect = w as f32 / h as f32;
    if !(a.frame.cam.fov_y > 0.0 && a.frame.cam.fov_y < 180.0) {
        bail!("--fov-y must lie between 0 and 180 degrees");
    }
    if let Some(n) = a.frame.cam.near {
        if !(n > 0.0 && n.is_finite()) {
            bail!("--near must be a positive number");
        }
    }
    let fov_y = a.frame.cam.fov_y.to_radians();
    let instances = scene.camera_instances();
    // A file's own camera is what its author framed: the default unless flags place one.
    let file_camera = match &a.frame.cam.camera {
        Some(_) => None,
        None if a.frame.cam.eye.is_some() => None,
        None => instances.first().copied(),
    };
    if let Some((_, cam)) = file_camera {
        let name = scene.cameras[cam].name.as_deref().unwrap_or("(unnamed)");
        crate::say::info!("kiln: camera: the file's camera {cam} {name:?} (--eye or --camera choose another)");
    }
    if let Some(sel) = a.frame.cam.camera.as_deref().or(file_camera.map(|_| "")) {
        let found = match (file_camera, sel.parse::<usize>()) {
            (Some(first), _) => Some(first),
            (None, Ok(i)) => instances.iter().find(|(_, c)| *c == i).copied(),
            (None, Err(_)) => instances.iter().find(|(_, c)| scene.cameras[*c].name.as_deref() == Some(sel)).copied(),
        };
        let Some((node, cam)) = found else {
            bail!("{}: no camera {sel:?} in the scene (it has {})", a.scene.display(), scene.cameras.len());
        };
        let mut projection = scene.cameras[cam].projection;
        if let (Some(n), Projection::Perspective { near, .. }) = (a.frame.cam.near, &mut projection) {
            *near = n;
        }
        return Ok(Camera::from_world_transform(scene.nodes[node].world, projection));
    }
    // Skinned meshes frame where their pose put them, not where their bind pose was.
    let bounds = kiln_anim::skinned_bounds(scene);
    match a.frame.cam.eye {
        None if a.frame.cam.target.is_some() => bail!("--target needs --eye (without --eye the camera frames the whole scene)"),
        None => Ok(Camera::frame_bounds(&bounds, fov_y, aspect, a.frame.cam.near)),
        Some(eye) => {
            let target = a.frame.cam.target.unwrap_or(if bounds.is_empty() { Vec3::ZERO } else { bounds.center() });
            let near = a.frame.cam.near.unwrap_or_else(|| kiln_scene::camera::default_near(&bounds));
            Camera::look_at(eye, target, a.frame.cam.up, Projection::Perspective { fov_y, near }).map_err(anyhow::Error::msg)
        }
    }
}

/// The frame the flags ask for. A metered exposure starts at 0 EV: callers that draw the
/// picture meter it with [`auto_exposure`].
pub fn frame_settings(a: &RenderArgs, scene: &Scene, camera: Camera) -> FrameSettings {
    let mut f = FrameSettings::new(a.frame.cam.size.0, a.frame.cam.size.1, camera);
    f.view = a.view;
    f.background = a.frame.cam.background.unwrap_or(crate::args::DEFAULT_BACKGROUND);
    f.exposure_ev = a.frame.look.fixed_ev().unwrap_or(0.0);
    f.tone_map = a.frame.look.tonemap;
    f.ambient = kiln_render::default_ambient(scene);
    f.fog = a.fog;
    f.depth_range = a.depth_range;
    f.shadows = a.frame.dynamic.shadows == "volumes";
    f.light = a.light;
    f.force_zfail = a.frame.dynamic.zfail;
    f.shadow_proxies = !a.full_shadow_meshes;
    f.caster_extents = !a.global_volume_extent;
    f.scissor = !a.no_scissor;
    f.dynamic_lighting = a.frame.dynamic.dynamic_lighting.unwrap_or_else(|| kiln_render::default_dynamic_lighting(scene));
    f.use_bake = !a.no_bake;
    // A background asked for wins over the sky; the sky belongs to the bake's light.
    f.sky = crate::args::baked_sky(scene).filter(|_| a.frame.cam.background.is_none() && f.use_bake);
    f.gl_debug |= a.gl_debug;
    f
}

pub fn run(a: RenderArgs) -> anyhow::Result<()> {
    output::check_output_folder(&a.output)?;
    let mut scene = say::timed("import", || build_scene(&a))?;
    if a.atlas {
        let (atlased, report) = kiln_atlas::build_texture_atlas(&scene, &kiln_atlas::AtlasOptions::default());
        crate::say::info!(
            "kiln: atlas: {} texture(s) in {} page(s), {} kept out",
            report.atlased_textures.len(),
            report.pages,
            report.kept_out.len()
        );
        for (t, why) in &report.kept_out {
            crate::say::info!("kiln: atlas: texture {t} kept out: {why}");
        }
        scene = atlased;
    }
    let camera = choose_camera(&a, &scene)?;
    let (_ctx, mut renderer) = say::timed("GL context", Renderer::headless)?;
    check_size(a.frame.cam.size, &renderer.caps)?;
    renderer.skinning_textbook = a.skinning == "textbook";
    let gpu = say::timed("upload", || renderer.upload(&scene))?;
    let mut frame = frame_settings(&a, &scene, camera);
    if a.frame.look.fixed_ev().is_none() {
        frame.exposure_ev = auto_exposure(&mut renderer, &scene, &gpu, &frame)?;
    }
    if output::is_pfm(&a.output) {
        if !matches!(frame.view, View::Final | View::Lightmap | View::DiffuseLight | View::Reflections) {
            bail!(
                "{}: .pfm output holds the final view's linear colour, the lightmap or diffuse-light view's E/pi \
                 or the reflections view's radiance; drop --view or write a .png",
                a.output.display()
            );
        }
        let image = renderer.render_linear(&scene, &gpu, &frame).context("rendering failed")?;
        return output::write_pfm(&a.output, &image);
    }
    let pixels = if a.repeat > 1 {
        time_frames(&mut renderer, &scene, &gpu, &frame, a.repeat, a.stats).context("rendering failed")?
    } else {
        say::timed("render", || renderer.render(&scene, &gpu, &frame)).context("rendering failed")?
    };
    if a.stats {
        let s = &renderer.stats;
        eprintln!(
            "kiln: stats: shadowed lights {}, volume casters {}, z-fail casters {}, silhouette quads {}, scissor pixels {}",
            s.shadowed_lights, s.volume_casters, s.zfail_casters, s.silhouette_quads, s.scissor_pixels
        );
    }
    for w in &renderer.warnings {
        eprintln!("kiln: warning: {w}");
    }
    say::timed("write", || output::write_png(&a.output, a.frame.cam.size.0, a.frame.cam.size.1, &pixels))
}

/// Refuses a `--size` past the GPU's largest render target before anything is drawn: the
/// texture and renderbuffer sides and the viewport (GL_MAX_VIEWPORT_DIMS), whichever is
/// smallest.
pub fn check_size((w, h): (u32, u32), caps: &kiln_gl::Capabilities) -> anyhow::Result<()> {
    let (max_w, max_h) = caps.max_render_size();
    if w > max_w || h > max_h {
        let [vw, vh] = caps.max_viewport_dims;
        bail!(
            "--size {w}x{h}: larger than this GPU renders, {max_w}x{max_h} at most (GL_MAX_VIEWPORT_DIMS {vw}x{vh}, \
             GL_MAX_RENDERBUFFER_SIZE {}, GL_MAX_TEXTURE_SIZE {}); lower --size",
            caps.max_renderbuffer_size,
            caps.max_texture_size
        );
    }
    Ok(())
}

/// The exposure `auto` picks for a frame: metered for the views that show light (the
/// picture, and the linear lightmap and one-light views, which would blow out in a file's
/// physical units), 0 EV for the data views. Said on stderr, so a user knows what to pass to
/// fix it.
pub fn auto_exposure(renderer: &mut Renderer, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings) -> anyhow::Result<f32> {
    if !frame.view.shows_light() {
        return Ok(0.0);
    }
    let ev = renderer.auto_exposure(scene, gpu, frame).context("metering the exposure failed")?.unwrap_or(0.0);
    crate::say::info!("kiln: exposure: auto picked EV {ev:+.2} (pass --exposure {ev:.2} to keep it)");
    Ok(ev)
}

/// Renders `frame` `n` times after a warm-up and returns the last image; with `stats`, says
/// the median time per frame (read back included) and, from `n` more frames with each step
/// bracketed by `glFinish`, the median time of each pass.
fn time_frames(r: &mut Renderer, scene: &Scene, gpu: &GpuScene, frame: &FrameSettings, n: u32, stats: bool) -> anyhow::Result<Vec<u8>> {
    let mut pixels = r.render(scene, gpu, frame)?;
    let mut totals = Vec::with_capacity(n as usize);
    for _ in 0..n {
        let t = std::time::Instant::now();
        pixels = r.render(scene, gpu, frame)?;
        totals.push(t.elapsed().as_secs_f64() * 1e3);
    }
    if !stats {
        return Ok(pixels);
    }
    eprintln!("kiln: stats: {:.3} ms/frame (median of {n}, read back included)", median(&mut totals));
    let per_pass = r.profile_passes(scene, gpu, frame, n)?;
    let parts: Vec<String> = per_pass.iter().map(|(l, ms)| format!("{l} {ms:.3} ms")).collect();
    eprintln!("kiln: stats: per pass (median, glFinish brackets): {}", parts.join(", "));
    Ok(pixels)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use kiln_anim::Source;

    fn caps(side: u32, viewport: [u32; 2]) -> kiln_gl::Capabilities {
        kiln_gl::Capabilities {
            version: "OpenGL ES 2.0 test".into(),
            renderer: "test".into(),
            vendor: "test".into(),
            shading_language: "OpenGL ES GLSL ES 1.00".into(),
            extensions: Default::default(),
            max_vertex_uniform_vectors: 128,
            max_fragment_uniform_vectors: 16,
            max_vertex_attribs: 8,
            max_texture_image_units: 8,
            max_varying_vectors: 8,
            max_texture_size: side,
            max_renderbuffer_size: side,
            max_cube_map_texture_size: side,
            max_viewport_dims: viewport,
            forced_minimums: false,
        }
    }

    #[test]
    fn sizes_past_the_viewport_limit_are_refused_naming_it() {
        let c = caps(16384, [8192, 4096]);
        assert!(check_size((8192, 4096), &c).is_ok());
        let e = check_size((16384, 16384), &c).unwrap_err().to_string();
        assert!(
            e.starts_with("--size 16384x16384: larger than this GPU renders, 8192x4096 at most (GL_MAX_VIEWPORT_DIMS 8192x4096,")
                && e.ends_with("lower --size")
                && !e.contains('\n'),
            "{e}"
        );
        assert!(check_size((100, 4097), &c).unwrap_err().to_string().contains("GL_MAX_VIEWPORT_DIMS 8192x4096"));
        // The texture limit still counts, and a viewport limit of 0 is not believed.
        let e = check_size((5000, 10), &caps(4096, [0, 0])).unwrap_err().to_string();
        assert!(e.contains("4096x4096 at most") && e.contains("GL_MAX_TEXTURE_SIZE 4096"), "{e}");
    }

    #[test]
    fn add_takes_an_optional_yaw_and_scale() {
        let a = parse_add("fox.glb@1,0,2").unwrap();
        assert_eq!((a.position, a.yaw_degrees, a.scale, &a.clip), (Vec3::new(1.0, 0.0, 2.0), 0.0, 1.0, &Clip::First));
        let a = parse_add("dir@x/fox.glb@1,0,2,90,0.01:Walk:0.5").unwrap();
        assert!(matches!(&a.source, Source::File(p) if p == &PathBuf::from("dir@x/fox.glb")));
        assert_eq!((a.yaw_degrees, a.scale, &a.clip, a.time_offset), (90.0, 0.01, &Clip::Named("Walk".into()), 0.5));
        assert!(parse_add("fox.glb@1,0,2,90,0").is_err(), "a zero scale is refused");
        assert!(parse_add("fox.glb@1,0,2,90,1,7").is_err());
    }
}
