//! `kiln view`: a window onto a scene (winit + glutin, an OpenGL ES 2 context), with the same
//! renderer as `kiln render`. Orbit and fly camera, keys for the lighting mode, the debug
//! view, shadows and the animation; the frame time is in the title.

use crate::render::RenderArgs;
use anyhow::Context;
use clap::Args;
use glam::{Quat, Vec3};
use glutin::config::{Api, ConfigTemplateBuilder, GlConfig};
use glutin::context::{ContextApi, ContextAttributesBuilder, NotCurrentGlContext, PossiblyCurrentContext, Version};
use glutin::display::{GetGlDisplay, GlDisplay};
use glutin::surface::{GlSurface, Surface, WindowSurface};
use glutin_winit::{DisplayBuilder, GlWindow};
use kiln_gl::{glow, Capabilities};
use kiln_render::frame::exposure::{adapt, METER_INTERVAL_SECONDS};
use kiln_render::{DynamicLighting, FrameSettings, GpuScene, Renderer, ToneMap, View};
use kiln_scene::{Camera, Projection, Scene};
use raw_window_handle::HasWindowHandle;
use std::path::PathBuf;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

#[derive(Args)]
#[command(after_help = KEYS_HELP)]
#[command(mut_arg("size", |a| a.help("Window size in pixels")))]
#[command(mut_arg("time", |a| {
    a.help("Animation time of the first frame, in the file's own time units, as for kiln render; the \
            clips play on from it (Space pauses)")
}))]
#[command(mut_arg("exposure", |a| {
    a.help("Exposure: `auto` meters the frame as kiln render does and then adapts as the eye does \
            (X locks it), or a number of stops EV, locked (X unlocks it)")
}))]
pub struct ViewArgs {
    /// The glTF 2.0 scene (.gltf or .glb), baked or not
    pub scene: PathBuf,
    #[command(flatten)]
    pub files: crate::args::FileAccess,
    // The camera, exposure, animation and dynamic flags of kiln render and kiln web: the
    // window's first frame is the frame kiln render draws with the same flags.
    #[command(flatten)]
    pub frame: crate::args::FrameArgs,
    /// Write the window's pixels to this PNG after --screenshot-after frames and quit, the
    /// animation held at --time (for tests)
    #[arg(long, value_name = "FILE.png", value_parser = crate::output::png_path, help_heading = crate::args::DIAGNOSTICS)]
    pub screenshot: Option<PathBuf>,
    /// Frames to draw before the screenshot
    #[arg(long, alias = "frames", value_name = "N", default_value_t = 5, help_heading = crate::args::DIAGNOSTICS)]
    pub screenshot_after: u32,
}

const KEYS: &str = "keys: mouse drag or arrows orbit, W/S move in and out, A/D/Q/E fly sideways and up, \
L cycles dynamic lighting (world, world-directional, vertex, pixel), V cycles the view, \
H toggles shadows, B toggles the bake, T cycles the tone curve (neutral, ACES, none), X locks the exposure, \
Space pauses, . steps the paused animation, R restarts it, Esc quits";

/// `kiln view --help`'s list of keys.
const KEYS_HELP: &str = "\
Keys:
  mouse drag, arrows   orbit
  W / S                move in and out
  A / D, Q / E         fly sideways, down and up
  L                    cycle the dynamic lighting (world, world-directional, vertex, pixel)
  V                    cycle the view (final, albedo, normals, lightmap, stencil, shadow-volumes,
                       shadow-mask and light of light 0)
  H                    toggle shadows
  B                    toggle the bake
  T                    cycle the tone curve (neutral, aces, none)
  X                    lock the exposure (it adapts otherwise)
  Space                pause; . steps the paused animation; R restarts it
  Esc                  quit

The window starts on the frame kiln render draws with the same flags (camera, exposure, tone
curve, shadows, dynamic lighting, animation time) and orbits about --target, else about the
point ahead of the camera nearest the scene's centre. Without --loop, clips hold their last
pose at their end, as in kiln render; a file's own first clip plays even without --time.";

/// The viewer's exposure: metered and adapted over time unless locked.
struct Exposure {
    /// The EV in use (`None` before the first frame).
    ev: Option<f32>,
    /// What the meter last said.
    target: f32,
    locked: bool,
    tone_map: ToneMap,
    last_meter: Option<Instant>,
}

const VIEWS: [View; 11] = [
    View::Final,
    View::Albedo,
    View::Normals,
    View::Lightmap,
    View::DiffuseLight,
    View::Reflections,
    View::Stencil,
    View::ShadowVolumes,
    View::ShadowMask,
    View::Light,
    View::Probes,
];

struct Gpu {
    window: Window,
    surface: Surface<WindowSurface>,
    context: PossiblyCurrentContext,
    renderer: Renderer,
    scene_gpu: GpuScene,
}

struct Viewer {
    args: ViewArgs,
    scene: Scene,
    /// (animation index, start time) of each clip that plays: the clips kiln render poses
    /// for the same flags, and the world's first clip.
    playing: Vec<(usize, f32)>,
    /// Whether clips wrap past their end (`--loop`) or hold their last pose.
    time_mode: kiln_anim::TimeMode,
    /// The frame kiln render would draw for the same flags; each frame changes what the keys
    /// and the orbit changed.
    base: FrameSettings,
    gpu: Option<Gpu>,
    target: Vec3,
    /// The orbit's up axis (`--up`); yaw turns about it.
    up: Vec3,
    /// The first camera's projection (its field of view and near plane).
    projection: Projection,
    distance: f32,
    yaw: f32,
    pitch: f32,
    /// Seconds played since the first frame (each clip is at its start time plus this).
    time: f32,
    paused: bool,
    view: usize,
    lighting: DynamicLighting,
    shadows: bool,
    bake: bool,
    dragging: Option<(f64, f64)>,
    cursor: (f64, f64),
    frames: u32,
    last: Instant,
    /// When the last frame was drawn (animation time uses `last`, which pauses).
    last_frame: Instant,
    exposure: Exposure,
    error: Option<anyhow::Error>,
}

impl Viewer {
    /// The rotation from the orbit's own frame (up +Y) to the world's (up `--up`).
    fn turn(&self) -> Quat {
        Quat::from_rotation_arc(Vec3::Y, self.up)
    }

    fn camera(&self) -> Camera {
        let dir = Vec3::new(self.yaw.sin() * self.pitch.cos(), self.pitch.sin(), self.yaw.cos() * self.pitch.cos());
        let eye = self.target + self.turn() * dir * self.distance;
        Camera::look_at(eye, self.target, self.up, self.projection).expect("the orbit keeps the eye off the up axis")
    }

    fn init(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        let (w, h) = self.args.frame.cam.size;
        let attributes =
            Window::default_attributes().with_title("kiln view").with_inner_size(winit::dpi::PhysicalSize::new(w, h)).with_resizable(false);
        let template = ConfigTemplateBuilder::new().with_api(Api::GLES2).with_depth_size(24).with_stencil_size(8);
        let (window, config) = DisplayBuilder::new()
            .with_window_attributes(Some(attributes))
            // Prefer configs that do not encode sRGB: kiln's shaders encode it already.
            .build(event_loop, template, |configs| {
                configs.max_by_key(|c| (!c.srgb_capable(), c.num_samples() == 0)).expect("a GLES2 config")
            })
            .map_err(|e| {
                anyhow::anyhow!(
                    "no window with an OpenGL ES 2 context: {e} (needs a display; install libegl1 libgles2 libegl-mesa0 libgl1-mesa-dri)"
                )
            })?;
        let window = window.context("no window")?;
        let raw = window.window_handle().ok().map(|h| h.as_raw());
        let display = config.display();
        let attrs = ContextAttributesBuilder::new().with_context_api(ContextApi::Gles(Some(Version::new(2, 0)))).build(raw);
        // SAFETY: `raw` is the handle of `window`, which outlives the context (both live in `Gpu`).
        let context = unsafe { display.create_context(&config, &attrs) }.context("creating the OpenGL ES 2 context")?;
        // kiln encodes sRGB itself (GLES2 has no sRGB framebuffers): the surface must not.
        let builder = glutin::surface::SurfaceAttributesBuilder::<WindowSurface>::new().with_srgb(Some(false));
        let surface_attrs = window.build_surface_attributes(builder).context("the window surface")?;
        // SAFETY: the attributes name `window`'s live handle; the surface is dropped with it.
        let surface = unsafe { display.create_window_surface(&config, &surface_attrs) }.context("the window surface")?;
        let context = context.make_current(&surface).context("making the context current")?;
        // SAFETY: the context was just made current on this thread, and the loader returns
        // that display's own entry points.
        let gl = unsafe { glow::Context::from_loader_function_cstr(|s| display.get_proc_address(s)) };
        let gl = std::rc::Rc::new(gl);
        // EXT_sRGB_write_control starts enabled on GLES: turn the framebuffer's own encoding off.
        kiln_gl::disable_framebuffer_srgb(&gl);
        let caps = Capabilities::query(&gl, Capabilities::minimums_requested());
        let mut renderer = Renderer::new(gl, caps);
        // SAFETY: the loader is the current context's display's own.
        renderer.debug_output = unsafe {
            kiln_gl::DebugOutput::load(&renderer.caps.extensions, |name| {
                std::ffi::CString::new(name).map_or(std::ptr::null(), |c| display.get_proc_address(&c))
            })
        };
        crate::render::check_size(self.args.frame.cam.size, &renderer.caps)?;
        let scene_gpu = renderer.upload(&self.scene)?;
        crate::say::info!("kiln view: {} ({})", renderer.caps.renderer, renderer.caps.version);
        crate::say::info!("kiln view: {KEYS}");
        self.gpu = Some(Gpu { window, surface, context, renderer, scene_gpu });
        Ok(())
    }

    fn draw(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        if self.gpu.is_none() {
            return Ok(()); // a redraw before the window is ready, or after it failed
        }
        let started = Instant::now();
        if !self.paused {
            self.time += started.duration_since(self.last).as_secs_f32();
        }
        self.last = started;
        for &(anim, start) in &self.playing {
            kiln_anim::apply_animation(&mut self.scene, anim, start + self.time, self.time_mode);
        }
        let (w, h) = self.args.frame.cam.size;
        let view = VIEWS[self.view];
        let lights = self.scene.light_instances().len();
        let mut frame = self.base.clone();
        frame.camera = self.camera();
        frame.view = view;
        frame.sky = self.base.sky.filter(|_| self.bake);
        frame.shadows = self.shadows;
        frame.use_bake = self.bake;
        frame.dynamic_lighting = self.lighting;
        frame.light = if view.needs_light() { Some(0) } else { None };
        let gpu = self.gpu.as_mut().unwrap();
        let skip = (view.needs_light() && lights == 0)
            || (view == View::Lightmap && gpu.scene_gpu.lightmaps.is_none())
            || (view == View::Probes && !(self.bake && has_probes(&self.scene)))
            || (view == View::Reflections && !(self.bake && self.scene.baked.as_ref().is_some_and(|b| !b.reflection_probes.is_empty())));
        if skip {
            frame.view = View::Final;
        }
        if frame.view.shows_light() {
            let x = &mut self.exposure;
            let due = x.last_meter.is_none_or(|t| started.duration_since(t).as_secs_f32() >= METER_INTERVAL_SECONDS);
            if !x.locked && due {
                x.target = gpu.renderer.auto_exposure(&self.scene, &gpu.scene_gpu, &frame)?.unwrap_or(x.target);
                x.last_meter = Some(started);
            }
            // The first frame starts where `kiln render` would; later ones adapt.
            let dt = started.duration_since(self.last_frame).as_secs_f32();
            let ev = match x.ev {
                None => x.target,
                Some(ev) if !x.locked => adapt(ev, x.target, dt),
                Some(ev) => ev,
            };
            x.ev = Some(ev);
            frame.exposure_ev = ev;
        }
        frame.tone_map = self.exposure.tone_map;
        self.last_frame = started;
        gpu.renderer.render_frame(&self.scene, &gpu.scene_gpu, &frame)?;
        gpu.renderer.present(w, h);
        gpu.surface.swap_buffers(&gpu.context).context("swapping buffers")?;
        self.frames += 1;
        let ms = started.elapsed().as_secs_f64() * 1e3;
        gpu.window.set_title(&format!(
            "kiln view: {} view, {}, shadows {}, bake {}, EV {:+.1}{} {}, t = {:.2}{} — {ms:.1} ms/frame",
            crate::args::value_name(frame.view),
            crate::args::value_name(self.lighting),
            if self.shadows { "on" } else { "off" },
            if self.bake { "on" } else { "off" },
            frame.exposure_ev,
            if self.exposure.locked { " (locked)" } else { "" },
            crate::args::value_name(frame.tone_map),
            self.playing.first().map_or(self.time, |&(_, start)| start + self.time),
            if self.paused { " (paused)" } else { "" }
        ));
        if let Some(path) = &self.args.screenshot {
            if self.frames >= self.args.screenshot_after {
                // The window's own pixels, as a user sees them.
                let pixels = kiln_gl::read_default_framebuffer(gpu.renderer.gl(), w, h);
                let row = (w * 4) as usize;
                let flipped: Vec<u8> = (0..h as usize).rev().flat_map(|y| pixels[y * row..(y + 1) * row].to_vec()).collect();
                crate::output::write_png(path, w, h, &flipped)?;
                crate::say::info!("kiln: wrote {}", path.display());
                event_loop.exit();
                return Ok(());
            }
        }
        gpu.window.request_redraw();
        Ok(())
    }

    fn key(&mut self, key: &Key) {
        let step = 0.08;
        let fly = self.distance * 0.05;
        let (sy, cy) = self.yaw.sin_cos();
        let right = self.turn() * Vec3::new(cy, 0.0, -sy);
        match key {
            Key::Named(NamedKey::Escape) => self.error = Some(anyhow::anyhow!("quit")),
            Key::Named(NamedKey::ArrowLeft) => self.yaw -= step,
            Key::Named(NamedKey::ArrowRight) => self.yaw += step,
            Key::Named(NamedKey::ArrowUp) => self.pitch = (self.pitch + step).min(1.5),
            Key::Named(NamedKey::ArrowDown) => self.pitch = (self.pitch - step).max(-1.5),
            Key::Named(NamedKey::Space) => self.paused = !self.paused,
            Key::Character(c) => match c.as_str() {
                "w" => self.distance = (self.distance * 0.92).max(1e-3),
                "s" => self.distance *= 1.08,
                "a" => self.target -= right * fly,
                "d" => self.target += right * fly,
                "q" => self.target -= self.up * fly,
                "e" => self.target += self.up * fly,
                "r" => self.time = 0.0,
                "l" => {
                    self.lighting = match self.lighting {
                        DynamicLighting::World => DynamicLighting::WorldDirectional,
                        DynamicLighting::WorldDirectional => DynamicLighting::Vertex,
                        DynamicLighting::Vertex => DynamicLighting::Pixel,
                        DynamicLighting::Pixel if has_probes(&self.scene) => DynamicLighting::Probes,
                        DynamicLighting::Pixel | DynamicLighting::Probes => DynamicLighting::World,
                    }
                }
                "v" => self.view = (self.view + 1) % VIEWS.len(),
                "h" => self.shadows = !self.shadows,
                "t" => {
                    self.exposure.tone_map = match self.exposure.tone_map {
                        ToneMap::Neutral => ToneMap::Aces,
                        ToneMap::Aces => ToneMap::None,
                        ToneMap::None => ToneMap::Neutral,
                    }
                }
                "x" => self.exposure.locked = !self.exposure.locked,
                "b" => self.bake = !self.bake,
                "." => {
                    self.paused = true;
                    self.time += 1.0 / 30.0;
                }
                _ => {}
            },
            _ => {}
        }
    }
}

impl ApplicationHandler for Viewer {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_none() {
            if let Err(e) = self.init(event_loop) {
                self.error = Some(e);
                event_loop.exit();
                return;
            }
            self.gpu.as_ref().unwrap().window.request_redraw();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.draw(event_loop) {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                self.key(&event.logical_key);
                if self.error.as_ref().is_some_and(|e| e.to_string() == "quit") {
                    self.error = None;
                    event_loop.exit();
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Left, .. } => {
                self.dragging = (state == ElementState::Pressed).then_some(self.cursor);
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let Some((x, y)) = self.dragging {
                    self.yaw -= ((position.x - x) * 0.01) as f32;
                    self.pitch = (self.pitch + ((position.y - y) * 0.01) as f32).clamp(-1.5, 1.5);
                    self.dragging = Some((position.x, position.y));
                }
                self.cursor = (position.x, position.y);
            }
            _ => {}
        }
    }
}

pub fn run(a: ViewArgs) -> anyhow::Result<()> {
    let render_args = RenderArgs::for_frame(&a.scene, &a.files, &a.frame);
    let posed = crate::render::posed_scene(&render_args)?;
    let mut scene = posed.scene;
    let time_mode = if a.frame.clock.looping { kiln_anim::TimeMode::Loop } else { kiln_anim::TimeMode::Clamp };
    // The clips kiln render poses; and a window plays the world's own first clip even
    // without --time or --animation (from its start), where kiln render would draw the file's
    // rest pose.
    let mut playing = posed.playing;
    let world_clips = posed.characters.first().map_or(scene.animations.len(), |c| c.animations);
    if world_clips > 0 && !playing.iter().any(|&(i, _)| i < world_clips) {
        let start = scene.animations[0].start;
        kiln_anim::apply_animation(&mut scene, 0, start, time_mode);
        playing.insert(0, (0, start));
    }
    let first = crate::render::choose_camera(&render_args, &scene)?;
    let base = crate::render::frame_settings(&render_args, &scene, first);
    // The orbit turns about the point kiln web's page turns about: the look-at target, else
    // the point ahead of the camera nearest the centre of the scene's bounds.
    let looked_at = a.frame.cam.eye.map(|_| a.frame.cam.target.unwrap_or_else(|| kiln_web::scene_centre(&scene)));
    let target = kiln_web::orbit_target(&first, looked_at, &scene);
    let eye = first.eye();
    let up = a.frame.cam.up.try_normalize().unwrap_or(Vec3::Y);
    let local = Quat::from_rotation_arc(Vec3::Y, up).inverse() * (eye - target);
    let distance = local.length().max(1e-3);
    let (yaw, pitch) = (local.x.atan2(local.z), (local.y / distance).clamp(-1.0, 1.0).asin().clamp(-1.5, 1.5));
    let event_loop = EventLoop::new().map_err(|e| anyhow::anyhow!("no window system ({e}); kiln render works without one"))?;
    let exposure = Exposure {
        ev: a.frame.look.fixed_ev(),
        target: a.frame.look.fixed_ev().unwrap_or(0.0),
        locked: a.frame.look.fixed_ev().is_some(),
        tone_map: a.frame.look.tonemap,
        last_meter: None,
    };
    let mut viewer = Viewer {
        paused: a.screenshot.is_some(),
        time: 0.0,
        playing,
        time_mode,
        shadows: base.shadows,
        lighting: base.dynamic_lighting,
        base,
        args: a,
        scene,
        gpu: None,
        target,
        up,
        projection: first.projection,
        distance,
        yaw,
        pitch,
        view: 0,
        bake: true,
        dragging: None,
        cursor: (0.0, 0.0),
        frames: 0,
        exposure,
        last_frame: Instant::now(),
        last: Instant::now(),
        error: None,
    };
    event_loop.run_app(&mut viewer).context("the window's event loop")?;
    match viewer.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Whether a baked scene has light probes (the L key then offers them).
fn has_probes(scene: &Scene) -> bool {
    scene.baked.as_ref().is_some_and(|b| b.probes.is_some())
}
