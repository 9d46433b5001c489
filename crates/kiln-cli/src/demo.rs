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
    let mut shots: Vec<(View, Option<usize>, String)> = vec![
        (View::Final, None, "demo.png".into()),
        (View::Albedo, None, "albedo.png".into()),
        (View::Normals, None, "normals.png".into()),
        (View::Depth, None, "depth.png".into()),
        (View::ShadowVolumes, None, "shadow-volumes.png".into()),
        (View::Stencil, None, "stencil.png".into()),
    ];
    for l in 0..scene.light_instances().len() {
        shots.push((View::ShadowMask, Some(l), format!("shadow-mask-{l}.png")));
        shots.push((View::Light, Some(l), format!("light-{l}.png")));
    }
    for (view, light, file) in shots {
        let mut frame = FrameSettings::new(w, h, camera);
        frame.view = view;
        frame.light = light;
        frame.background = [0.05, 0.05, 0.06, 1.0];
        let pixels = renderer.render(&scene, &gpu, &frame)?;
        let path = a.out.join(file);
        output::write_png(&path, w, h, &pixels)?;
        match light {
            Some(l) => println!("wrote {} ({view:?} view, light {l})", path.display()),
            None => println!("wrote {} ({view:?} view)", path.display()),
        }
    }
    println!("GL: {} ({})", renderer.caps.renderer, renderer.caps.version);
    Ok(())
}
