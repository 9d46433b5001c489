//! `kiln bake --report DIR`: pictures of the bake, as Unity's and Godot's lightmap views give
//! them, and a short table.
//!
//! Per page: `pageN-lightmap.png` (the baked layer, exposed to its mean, with every chart's
//! outline in orange), `pageN-density.png` (each texel's world size against the page's
//! median: green as the median, red larger, so coarser, blue smaller), `pageN-inside.png`
//! (covered texels grey, those whose surface points lay inside geometry and were moved out
//! red). `report.md`: charts, utilisation, texel-size spread (stretch), soft-light rays per
//! texel and seconds per stage.

use anyhow::Context;
use kiln_bake::{Baked, PageReport};
use std::fmt::Write as _;
use std::path::Path;

/// Writes the report of `baked` into `dir` (made if missing).
pub fn write_report(dir: &Path, baked: &Baked) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    let layer = baked.output.layers.iter().find(|(k, _)| *k == kiln_scene::LayerKind::Baked).map(|(_, p)| p);
    let mut md = String::from("# kiln bake report\n\n");
    md += "| page | size | charts | covered texels | utilisation | inside geometry | texel size p10 / p90 of median |\n";
    md += "|---|---|---|---|---|---|---|\n";
    for (pi, page) in baked.pages.iter().enumerate() {
        let (w, h) = (page.width, page.height);
        let charts = chart_ids(page);
        let chart_count = charts.iter().filter_map(|c| *c).max().map_or(0, |m| m + 1);
        let covered = page.covered.iter().filter(|&&c| c).count();
        let inside = page.inside.iter().filter(|&&c| c).count();
        let median = median_size(page);
        let mut ratios: Vec<f32> =
            page.texel_size.iter().zip(&page.covered).filter(|(_, &c)| c).map(|(s, _)| s / median.max(1e-12)).collect();
        ratios.sort_by(f32::total_cmp);
        let pct = |q: f32| ratios.get(((ratios.len() as f32 * q) as usize).min(ratios.len().saturating_sub(1))).copied().unwrap_or(1.0);
        let _ = writeln!(
            md,
            "| {pi} | {w}x{h} | {chart_count} | {covered} | {:.1}% | {inside} | {:.2} / {:.2} |",
            100.0 * covered as f64 / (w * h).max(1) as f64,
            pct(0.1),
            pct(0.9)
        );
        // The baked layer, exposed so the mean covered texel is mid-grey, with outlines.
        let texels = layer.map(|l| &l[pi]);
        let lum = |i: usize| texels.map_or(0.0, |t| (t[i][0] * 0.2126 + t[i][1] * 0.7152 + t[i][2] * 0.0722).max(0.0));
        let mean = (0..(w * h) as usize).filter(|&i| page.covered[i]).map(lum).sum::<f32>() / covered.max(1) as f32;
        let scale = if mean > 0.0 { 0.18 / mean } else { 1.0 };
        let img = image::RgbImage::from_fn(w, h, |x, y| {
            let i = (y * w + x) as usize;
            if is_outline(&charts, w, h, x, y) {
                return image::Rgb([255, 140, 0]);
            }
            let c = texels.map_or([0.0; 3], |t| t[i]);
            image::Rgb(c.map(|v| {
                let v = v * scale;
                (srgb(v / (1.0 + v) * 2.0) * 255.0).round() as u8
            }))
        });
        save(&img, &dir.join(format!("page{pi}-lightmap.png")))?;
        let density = image::RgbImage::from_fn(w, h, |x, y| {
            let i = (y * w + x) as usize;
            if !page.covered[i] {
                return image::Rgb([24, 24, 24]);
            }
            // log2 of the ratio: -1 (half the median size) blue, 0 green, +1 red.
            let t = (page.texel_size[i] / median.max(1e-12)).max(1e-6).log2().clamp(-1.0, 1.0);
            let (r, g, b) = if t >= 0.0 { (t, 1.0 - t, 0.0) } else { (0.0, 1.0 + t, -t) };
            image::Rgb([(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8])
        });
        save(&density, &dir.join(format!("page{pi}-density.png")))?;
        let inside_img = image::RgbImage::from_fn(w, h, |x, y| {
            let i = (y * w + x) as usize;
            match (page.covered[i], page.inside[i]) {
                (_, true) => image::Rgb([230, 40, 40]),
                (true, false) => image::Rgb([150, 150, 150]),
                _ => image::Rgb([24, 24, 24]),
            }
        });
        save(&inside_img, &dir.join(format!("page{pi}-inside.png")))?;
    }
    let s = &baked.stats;
    let _ = writeln!(
        md,
        "\n{} texels lit, {} surface points, {} rays (cast by {}), {:.2} s in all.\n",
        s.texels, s.surface_points, s.rays, s.caster, s.seconds
    );
    if !s.soft_samples.is_empty() {
        md += "| soft-light pass | rays per texel |\n|---|---|\n";
        for (name, n) in &s.soft_samples {
            let _ = writeln!(md, "| {name} | {n:.1} |");
        }
        md += "\n";
    }
    if let Some(p) = &s.probes {
        let _ = writeln!(
            md,
            "Light probes: {} ({} dropped inside solids), {} tetrahedra ({} cut by walls), {:.3} s, {} bytes.\n",
            p.probes, p.dropped, p.tetrahedra, p.cut, p.seconds, p.bytes
        );
    }
    let _ = writeln!(md, "Bytes per lightmap texel in the file: {}.\n", texel_bytes(&baked.output));
    md += "| stage | seconds |\n|---|---|\n";
    for (name, secs) in &s.stage_seconds {
        let _ = writeln!(md, "| {name} | {secs:.3} |");
    }
    crate::output::write_atomically(&dir.join("report.md"), md.as_bytes())?;
    crate::say::info!(
        "kiln: wrote the bake report (pages with chart outlines, texel density, texels inside geometry, report.md) into {}",
        dir.display()
    );
    Ok(())
}

fn save(img: &image::RgbImage, path: &Path) -> anyhow::Result<()> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    crate::output::write_atomically(path, &bytes)
}

fn srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The median world size of the page's covered texels.
fn median_size(page: &PageReport) -> f32 {
    let mut s: Vec<f32> = page.texel_size.iter().zip(&page.covered).filter(|(_, &c)| c).map(|(s, _)| *s).collect();
    s.sort_by(f32::total_cmp);
    s.get(s.len() / 2).copied().unwrap_or(1.0)
}

/// Charts as connected groups of covered texels (8-neighbours; the layout keeps padding
/// between charts), numbered in page order.
fn chart_ids(page: &PageReport) -> Vec<Option<u32>> {
    let (w, h) = (page.width as i64, page.height as i64);
    let mut id: Vec<Option<u32>> = vec![None; page.covered.len()];
    let mut next = 0;
    for start in 0..page.covered.len() {
        if !page.covered[start] || id[start].is_some() {
            continue;
        }
        let mut stack = vec![start];
        id[start] = Some(next);
        while let Some(i) = stack.pop() {
            let (x, y) = (i as i64 % w, i as i64 / w);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w || ny >= h {
                        continue;
                    }
                    let j = (ny * w + nx) as usize;
                    if page.covered[j] && id[j].is_none() {
                        id[j] = Some(next);
                        stack.push(j);
                    }
                }
            }
        }
        next += 1;
    }
    id
}

/// A covered texel with an uncovered (or other chart's) 4-neighbour, or on the page's edge.
fn is_outline(charts: &[Option<u32>], w: u32, h: u32, x: u32, y: u32) -> bool {
    let c = charts[(y * w + x) as usize];
    if c.is_none() {
        return false;
    }
    [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)].iter().any(|&(dx, dy)| {
        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
        nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 || charts[(ny as u32 * w + nx as u32) as usize] != c
    })
}

/// What one lightmap texel costs in the file's `KILN_lightmaps` (before PNG compression): 4
/// bytes of RGBM per layer, 4 of direction where the bake made direction pages and 4 of soft
/// direction where it made soft direction pages.
pub fn texel_bytes(out: &kiln_bake::output::BakeOutput) -> String {
    let layers = out.layers.len() * 4;
    match (&out.direction, &out.soft_direction) {
        (Some(_), Some(_)) => format!("{} ({layers} RGBM in {} layer(s), 4 direction, 4 soft direction)", layers + 8, out.layers.len()),
        (Some(_), None) => format!("{} ({layers} RGBM in {} layer(s), 4 direction)", layers + 4, out.layers.len()),
        _ => format!("{layers} (RGBM in {} layer(s), no direction pages)", out.layers.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_are_counted_and_outlined() {
        // Two 3x3 charts on a 8x4 page, two texels apart.
        let (w, h) = (8u32, 4u32);
        let mut page = PageReport { width: w, height: h, covered: vec![false; 32], inside: vec![false; 32], texel_size: vec![0.0; 32] };
        for y in 0..3 {
            for x in (0..3).chain(5..8) {
                page.covered[(y * w + x) as usize] = true;
                page.texel_size[(y * w + x) as usize] = 0.1;
            }
        }
        let ids = chart_ids(&page);
        assert_eq!(ids.iter().filter_map(|c| *c).max(), Some(1));
        assert!(is_outline(&ids, w, h, 0, 0) && !is_outline(&ids, w, h, 1, 1) && is_outline(&ids, w, h, 2, 1));
        assert!(!is_outline(&ids, w, h, 3, 1), "padding is no outline");
        assert_eq!(median_size(&page), 0.1);
    }
}
