//! The preview loop's figures (`kiln bench --suite preview`): `--quality draft` and the default
//! bake of a Blender room (`BlenderScenes/Porch.glb`, 2,316 triangles, a sun, a lamp and a
//! glowing globe) side by side in one run, wall and CPU seconds of each, and how far the
//! draft's light is from the default's where cameras see it: both baked files drawn in the
//! lightmap view (E/pi as the renderer reads it, bilinear over each file's own texels) and
//! compared over 4x4-pixel blocks of the luminance, as the Cycles comparisons are.

use kiln_bake::{BakeOptions, Quality};
use kiln_render::{FrameSettings, Renderer, View};
use kiln_scene::{Camera, ImportOptions, Projection};
use std::path::Path;
use std::time::Instant;

/// Block side in pixels.
pub const BLOCK: usize = 4;
/// A block is compared when at least this many of its pixels are covered in both images.
const MIN_PIXELS: usize = 8;
/// Relative errors divide by at least this fraction of the mean compared pixel, so that the
/// few almost black blocks do not dominate (as the Cycles comparisons do).
const DARK_FLOOR: f32 = 0.01;

/// How two images of E/pi compare over 4x4-pixel blocks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockErrors {
    /// Blocks compared.
    pub blocks: usize,
    /// The median of the blocks' absolute relative errors.
    pub median: f32,
    /// Their 90th percentile.
    pub p90: f32,
    /// The largest.
    pub max: f32,
    /// The total light of `ours` over `theirs`, over the pixels compared.
    pub total: f32,
}

/// `ours` against `theirs` (luminance, row-major, `w` x `h`) over 4x4-pixel blocks of the
/// pixels `use_px` allows; `None` when no block can be compared.
pub fn block_errors(w: usize, h: usize, ours: &[f32], theirs: &[f32], use_px: &[bool]) -> Option<BlockErrors> {
    block_map(w, h, ours, theirs, use_px).map(|(e, _)| e)
}

/// Each compared block's column, row and signed relative error (ours over theirs, minus 1).
pub type BlockMap = Vec<(usize, usize, f32)>;

/// [`block_errors`], with the [`BlockMap`] they come from (for a picture of where the images
/// differ).
pub fn block_map(w: usize, h: usize, ours: &[f32], theirs: &[f32], use_px: &[bool]) -> Option<(BlockErrors, BlockMap)> {
    let compared: Vec<usize> = (0..w * h).filter(|&i| use_px[i]).collect();
    let sum_o: f64 = compared.iter().map(|&i| ours[i] as f64).sum();
    let sum_t: f64 = compared.iter().map(|&i| theirs[i] as f64).sum();
    let floor = DARK_FLOOR * (sum_t / compared.len().max(1) as f64) as f32;
    let mut map = Vec::new();
    for by in 0..h / BLOCK {
        for bx in 0..w / BLOCK {
            let px = (by * BLOCK..(by + 1) * BLOCK).flat_map(|y| (bx * BLOCK..(bx + 1) * BLOCK).map(move |x| y * w + x));
            let (o, t, k) = px.filter(|&i| use_px[i]).fold((0f32, 0f32, 0usize), |(o, t, k), i| (o + ours[i], t + theirs[i], k + 1));
            if k >= MIN_PIXELS {
                map.push((bx, by, ((o - t) / k as f32) / (t / k as f32).max(floor)));
            }
        }
    }
    let mut errors: Vec<f32> = map.iter().map(|b| b.2.abs()).collect();
    errors.sort_by(f32::total_cmp);
    let at = |q: f32| errors[((errors.len() - 1) as f32 * q).round() as usize];
    let figures = (!errors.is_empty()).then(|| BlockErrors {
        blocks: errors.len(),
        median: at(0.5),
        p90: at(0.9),
        max: at(1.0),
        total: (sum_o / sum_t.max(1e-30)) as f32,
    });
    figures.map(|f| (f, map))
}

/// The cameras the draft is judged from: inside the porch towards its back corner, and from
/// outside as docs/blender.md's pictures see it.
const VIEWS: [([f32; 3], [f32; 3]); 2] = [([1.8, 1.6, 1.8], [-1.2, 0.5, -1.2]), ([3.2, 2.4, 4.0], [0.0, 0.7, -0.2])];
/// Their size and vertical field of view.
const SIZE: (u32, u32) = (288, 216);
const FOV_Y_DEGREES: f32 = 60.0;

/// One bake of the room: seconds by the wall clock and of CPU, its texels, and its lightmap
/// view from each of [`VIEWS`] (luminance and coverage per pixel).
struct Run {
    seconds: f64,
    cpu_seconds: Option<f64>,
    texels: u64,
    stages: Vec<(String, f64)>,
    views: Vec<(Vec<f32>, Vec<bool>)>,
}

fn bake_and_look(ctx: &kiln_gl::HeadlessContext, caps: &kiln_gl::Capabilities, path: &Path, q: Quality) -> anyhow::Result<Run> {
    let scene = kiln_scene::load(path, &ImportOptions::default())?;
    let clock = crate::bake::StageClock::default();
    let (t, cpu) = (Instant::now(), crate::bake::cpu_seconds());
    let baked = kiln_bake::bake(&scene, &q.apply(BakeOptions::default()), &clock).map_err(anyhow::Error::msg)?;
    let seconds = t.elapsed().as_secs_f64();
    let cpu_seconds = cpu.zip(crate::bake::cpu_seconds()).map(|(a, b)| b - a);
    let stages = clock.seconds(Instant::now());
    let file = std::env::temp_dir().join(format!("kiln-bench-preview-{}-{q:?}.glb", std::process::id()));
    std::fs::write(&file, kiln_bake::output::write_baked_glb(path, &baked.output).map_err(anyhow::Error::msg)?)?;
    let loaded = kiln_scene::load(&file, &ImportOptions::default());
    let _ = std::fs::remove_file(&file);
    let loaded = loaded?;
    let mut r = Renderer::new(ctx.gl().clone(), caps.clone());
    let gpu = r.upload(&loaded)?;
    let mut views = Vec::new();
    for (eye, target) in VIEWS {
        let projection = Projection::Perspective { fov_y: FOV_Y_DEGREES.to_radians(), near: 0.05 };
        let camera = Camera::look_at(eye.into(), target.into(), glam::Vec3::Y, projection).map_err(anyhow::Error::msg)?;
        let mut frame = FrameSettings::new(SIZE.0, SIZE.1, camera);
        frame.view = View::Lightmap;
        let image = r.render_linear(&loaded, &gpu, &frame)?;
        let lum = image.pixels.iter().map(|p| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]).collect();
        views.push((lum, image.pixels.iter().map(|p| p[3] > 0.0).collect()));
    }
    Ok(Run { seconds, cpu_seconds, texels: baked.stats.texels as u64, stages, views })
}

/// Draft and default bakes of the room, side by side, and the draft's error against the
/// default over 4x4-pixel blocks.
pub(crate) fn bench_preview(ctx: &kiln_gl::HeadlessContext, caps: &kiln_gl::Capabilities) -> anyhow::Result<serde_json::Value> {
    let path = crate::assets_root().join("models/BlenderScenes/Porch.glb");
    anyhow::ensure!(path.is_file(), "bench: the test asset {} is missing; set KILN_ASSETS to the repository's assets/", path.display());
    println!("\npreview: Porch.glb (2,316 triangles, a sun, a lamp, a glowing globe), draft against the default bake");
    println!("{:<28} {:>9} {:>9} {:>10}", "bake", "seconds", "CPU s", "texels");
    let mut runs = Vec::new();
    for q in [Quality::Draft, Quality::Default] {
        let run = bake_and_look(ctx, caps, &path, q)?;
        let cpu = run.cpu_seconds.map_or("?".to_string(), |c| format!("{c:.2}"));
        println!("{:<28} {:>9.2} {:>9} {:>10}", format!("--quality {q:?}").to_lowercase(), run.seconds, cpu, run.texels);
        let line: Vec<String> = run.stages.iter().map(|(name, s)| format!("{name} {s:.2}")).collect();
        println!("    stages, s: {}", line.join(", "));
        runs.push((q, run));
    }
    let (draft, default) = (&runs[0].1, &runs[1].1);
    let mut views = Vec::new();
    for (i, ((d, dc), (f, fc))) in draft.views.iter().zip(&default.views).enumerate() {
        let use_px: Vec<bool> = dc.iter().zip(fc).map(|(a, b)| *a && *b).collect();
        let e = block_errors(SIZE.0 as usize, SIZE.1 as usize, d, f, &use_px).ok_or_else(|| anyhow::anyhow!("view {i} sees nothing"))?;
        println!(
            "draft against default, view {i}: {} blocks, median {:.2}%, p90 {:.2}% (target 5%), worst {:.1}%, total {:.4}",
            e.blocks,
            e.median * 100.0,
            e.p90 * 100.0,
            e.max * 100.0,
            e.total
        );
        views.push(serde_json::json!({"eye": VIEWS[i].0, "target": VIEWS[i].1, "blocks": e.blocks, "median": e.median, "p90": e.p90, "max": e.max, "total": e.total}));
    }
    println!("(target: the draft in 5 s or less on 2 cores, p90 within 5% of the default)");
    let rows: Vec<_> = runs
        .iter()
        .map(|(q, r)| serde_json::json!({"quality": format!("{q:?}").to_lowercase(), "seconds": r.seconds, "cpu_seconds": r.cpu_seconds, "texels": r.texels}))
        .collect();
    Ok(serde_json::json!({"scene": "BlenderScenes/Porch.glb", "bakes": rows, "draft_against_default": views}))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_errors_are_relative_per_block_with_a_dark_floor() {
        // 8x4 pixels: two blocks. The left is 10% bright in every pixel, the right exact.
        let theirs = vec![1.0f32; 32];
        let ours: Vec<f32> = (0..32).map(|i| if i % 8 < 4 { 1.1 } else { 1.0 }).collect();
        let e = block_errors(8, 4, &ours, &theirs, &[true; 32]).unwrap();
        assert_eq!(e.blocks, 2);
        assert!((e.max - 0.1).abs() < 1e-5 && (e.p90 - 0.1).abs() < 1e-5, "{e:?}");
        assert!((e.total - 1.05).abs() < 1e-5, "{e:?}");
        // A block with fewer than MIN_PIXELS compared pixels is left out.
        let few: Vec<bool> = (0..32).map(|i| i % 8 >= 4 || i < 2).collect();
        assert_eq!(block_errors(8, 4, &ours, &theirs, &few).unwrap().blocks, 1);
        // A black block is judged against a hundredth of the mean, not against zero.
        let mut dark = theirs.clone();
        (0..32).filter(|i| i % 8 < 4).for_each(|i| dark[i] = 0.0);
        let e = block_errors(8, 4, &[0.005; 32], &dark, &[true; 32]).unwrap();
        assert!((e.max - 1.0).abs() < 1e-4, "{e:?}");
        assert!(block_errors(8, 4, &ours, &theirs, &[false; 32]).is_none());
    }
}
