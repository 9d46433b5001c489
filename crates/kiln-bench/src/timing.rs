//! Frame timing shared by the frame suites.

use kiln_render::{FrameSettings, Renderer};
use kiln_scene::Camera;
use std::time::Instant;

/// Mean milliseconds per frame over `frames` frames, after one warm-up frame (it compiles
/// the programs and makes the targets); read back included.
pub(crate) fn mean_frame_ms(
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
pub(crate) fn interleaved_frame_ms(configs: &mut [&mut dyn FnMut() -> anyhow::Result<()>], frames: u32) -> anyhow::Result<Vec<f64>> {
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
pub(crate) fn pass_breakdown(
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
pub(crate) fn picture_settings(width: u32, height: u32, camera: Camera) -> FrameSettings {
    let mut f = FrameSettings::new(width, height, camera);
    f.tone_map = kiln_render::ToneMap::Neutral;
    f
}

/// Writes an RGBA8 frame of `size` as a PNG (through a temporary file, so a failed write
/// leaves nothing behind): the frames `--plot` keeps for looking at.
pub(crate) fn write_frame(path: &std::path::Path, rgba: &[u8], size: (u32, u32)) -> anyhow::Result<()> {
    let tmp = path.with_extension("png.part");
    image::save_buffer_with_format(&tmp, rgba, size.0, size.1, image::ExtendedColorType::Rgba8, image::ImageFormat::Png)
        .map_err(|e| anyhow::anyhow!("{}: cannot write the frame ({e})", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| anyhow::anyhow!("{}: cannot write the frame ({e})", path.display()))
}
