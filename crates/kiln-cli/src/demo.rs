//! `kiln demo`: the built-in scene, rendered in each view, with no input files.

use crate::output;
use anyhow::Context;
use clap::Args;
use kiln_render::{FrameSettings, Renderer, View};
use kiln_scene::Camera;
use std::path::PathBuf;

#[derive(Args)]
pub struct DemoArgs {
    /// Folder for the images (created if missing)
    #[arg(long, default_value = "kiln-out")]
    pub out: PathBuf,
    /// Image size in pixels
    #[arg(long, default_value = "960x540", value_parser = crate::args::size)]
    pub size: (u32, u32),
}

pub fn run(a: DemoArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}: cannot create the folder", a.out.display()))?;
    let scene = kiln_scene::procedural::demo_scene();
    let (_ctx, mut renderer) = Renderer::headless()?;
    let gpu = renderer.upload(&scene)?;
    let (w, h) = a.size;
    let camera = Camera::look_at(
        glam::Vec3::new(4.5, 4.0, 7.5),
        glam::Vec3::new(0.0, 0.8, 0.0),
        glam::Vec3::Y,
        kiln_scene::Projection::Perspective { fov_y: 50f32.to_radians(), near: 0.05 },
    )
    .map_err(anyhow::Error::msg)?;
    for (view, file) in [(View::Final, "demo.png"), (View::Albedo, "albedo.png"), (View::Normals, "normals.png"), (View::Depth, "depth.png")] {
        let mut frame = FrameSettings::new(w, h, camera);
        frame.view = view;
        frame.background = [0.05, 0.05, 0.06, 1.0];
        let pixels = renderer.render(&scene, &gpu, &frame)?;
        let path = a.out.join(file);
        output::write_png(&path, w, h, &pixels)?;
        println!("wrote {} ({view:?} view)", path.display());
    }
    println!("GL: {} ({})", renderer.caps.renderer, renderer.caps.version);
    Ok(())
}
