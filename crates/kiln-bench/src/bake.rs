//! The bake suites: speed and noise on the Cycles calibration scene against a converged bake
//! (and Cycles itself, with Blender on PATH), and the scale suite's bakes of up to a million
//! triangles.

use crate::cycles::cycles_live;
use crate::floor::{rms_over_lit, FloorBakes, FloorSplit, FloorTexels};
use kiln_scene::procedural::calibration_scene;
use std::time::Instant;

/// The soft-light rays per texel of a bake, averaged over its passes.
fn mean_soft_rays(b: &kiln_bake::Baked) -> f64 {
    let s = &b.stats.soft_samples;
    s.iter().map(|(_, n)| n).sum::<f64>() / s.len().max(1) as f64
}

/// Bake speed and noise on the calibration scene, against a converged kiln bake; with Blender
/// on PATH, Cycles' bakes of the same scene measured there and then (`cycles_live`); and how
/// time grows with texels and with scene size.
pub(crate) fn bench_bake() -> anyhow::Result<serde_json::Value> {
    use kiln_bake::{bake, BakeOptions, Silent};
    let scene = calibration_scene(0);
    let base = BakeOptions { texels_per_unit: Some(64.0), bounces: 3, world_map: None, ..Default::default() };
    println!("\nbake: calibration scene (4x4 m floor at 64 texels/m = 256x256, 1 m box, point light), 3 bounces");
    let t = Instant::now();
    // The reference is unfiltered (the filter's own bias must show in the error), the mean of
    // two seeds (their difference measures its noise).
    let converged = BakeOptions { indirect_samples: 1024, indirect_filter: 0, target_error: 0.0, ..base.clone() };
    let floor_of = |o: &BakeOptions| bake(&scene, o, &Silent).map(|b| FloorTexels::of(&b)).map_err(anyhow::Error::msg);
    let converged_a = floor_of(&converged)?;
    let ref_secs = t.elapsed().as_secs_f64();
    let converged_b = floor_of(&BakeOptions { seed: converged.seed + 1, ..converged.clone() })?;
    let ref_floor: Vec<f32> = converged_a.float.iter().zip(&converged_b.float).map(|(a, b)| 0.5 * (a + b)).collect();
    // The first converged bake through the default filter: the filter's bias alone.
    let filter = BakeOptions::default().indirect_filter;
    let filtered = floor_of(&BakeOptions { indirect_filter: filter, ..converged.clone() })?;
    // Lit texels: those the light reaches directly (as the Cycles figures count them).
    let direct = floor_of(&BakeOptions { bounces: 0, ..base.clone() })?.float;
    println!("converged reference: the mean of two bakes of 1024 rays per texel per bounce, seeds apart, {ref_secs:.1} s each");
    println!("{:<34} {:>8} {:>10} {:>10} {:>12} {:>12}", "kiln", "s", "RMS err", "encoded", "M rays/s", "k texels/s");
    let mut rows = Vec::new();
    let mut kiln_runs = Vec::new();
    let mut split = None;
    // Fixed ray counts (no target error) with and without the denoiser, then the presets.
    let presets = [kiln_bake::Quality::Draft, kiln_bake::Quality::Default, kiln_bake::Quality::Final];
    let runs = [(16u32, 2u32, None), (32, 2, None), (64, 2, None), (64, 0, None), (128, 0, None)]
        .into_iter()
        .chain(presets.into_iter().map(|q| (q.min_samples(), filter, Some(q))));
    for (samples, filter, preset) in runs {
        let o = match preset {
            Some(q) => q.apply(base.clone()),
            None => BakeOptions { indirect_samples: samples, indirect_filter: filter, target_error: 0.0, ..base.clone() },
        };
        let t = Instant::now();
        let b = bake(&scene, &o, &Silent).map_err(anyhow::Error::msg)?;
        let secs = t.elapsed().as_secs_f64();
        let f = FloorTexels::of(&b);
        // RMS relative difference over lit texels (as the Cycles figures are measured), of
        // the float texels and of what the file holds.
        let rms = rms_over_lit(&f.float, &ref_floor, &direct);
        let rms_encoded = rms_over_lit(&f.encoded, &ref_floor, &direct);
        let label = match preset {
            Some(q) => format!("--quality {q:?} ({:.0} rays/texel/bounce)", mean_soft_rays(&b)).to_lowercase(),
            None => format!("{samples} rays/texel/bounce, filter {filter}"),
        };
        println!(
            "{:<34} {secs:>8.2} {:>9.2}% {:>9.2}% {:>12.1} {:>12.1}",
            label,
            rms * 100.0,
            rms_encoded * 100.0,
            b.stats.rays as f64 / secs / 1e6,
            b.stats.texels as f64 / secs / 1e3
        );
        let default = preset == Some(kiln_bake::Quality::Default);
        if default {
            // The default again at the next seed: the two measure its own noise.
            let other = floor_of(&BakeOptions { seed: o.seed + 1, ..o.clone() })?;
            let bakes = FloorBakes { converged: [&converged_a, &converged_b], filtered: &filtered, default: [&f, &other], lit: &direct };
            split = Some(FloorSplit::measure(&bakes));
        }
        rows.push(serde_json::json!({"samples": samples, "filter_levels": filter, "default": default, "quality": preset.map(|q| format!("{q:?}").to_lowercase()), "mean_rays_per_texel_bounce": mean_soft_rays(&b), "seconds": secs, "rms_error": rms, "rms_error_encoded": rms_encoded, "rays": b.stats.rays, "texels": b.stats.texels}));
        kiln_runs.push((label, secs, b));
    }
    let split = split.expect("the presets include the default");
    split.print();
    let cycles = match cycles_live(&kiln_runs, &direct) {
        Ok(v) => v,
        Err(why) => {
            println!("Cycles live: skipped ({why})");
            serde_json::json!({"skipped": why.to_string()})
        }
    };
    println!("\n{:<34} {:>8} {:>12} {:>10}", "scaling (64 rays/texel/bounce)", "s", "texels", "triangles");
    let mut scaling = Vec::new();
    for (tpu, boxes) in [(32.0, 0usize), (64.0, 0), (128.0, 0), (64.0, 50), (64.0, 400)] {
        let s = calibration_scene(boxes);
        let o = BakeOptions { texels_per_unit: Some(tpu), indirect_samples: 64, target_error: 0.0, ..base.clone() };
        let t = Instant::now();
        let b = bake(&s, &o, &Silent).map_err(anyhow::Error::msg)?;
        let secs = t.elapsed().as_secs_f64();
        let triangles = crate::triangles(&s);
        println!("{:<34} {secs:>8.2} {:>12} {:>10}", format!("{tpu} texels/m, {boxes} extra boxes"), b.stats.texels, triangles);
        scaling.push(serde_json::json!({"texels_per_unit": tpu, "extra_boxes": boxes, "seconds": secs, "texels": b.stats.texels, "triangles": triangles}));
    }
    Ok(serde_json::json!({"reference_seconds": ref_secs, "runs": rows, "floor": split.json(), "cycles": cycles, "scaling": scaling}))
}

/// The peak resident memory of this process since the last call (Linux: VmHWM, reset through
/// /proc/self/clear_refs); `None` where the system does not say.
fn peak_rss_since_reset() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: u64 = status.lines().find(|l| l.starts_with("VmHWM:"))?.split_whitespace().nth(1)?.parse().ok()?;
    // Writing 5 resets the high-water mark to the current RSS (Linux 4.0 and later).
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    Some(kb * 1024)
}

/// CPU seconds this process has used, all threads (Linux: /proc/self/stat, in USER_HZ = 100
/// ticks); `None` where the system does not say. Beside wall time it tells a busy machine
/// from a slow bake.
pub(crate) fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces) in parentheses.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(ticks as f64 / 100.0)
}

/// Records when each bake stage began, for a per-stage breakdown.
#[derive(Default)]
pub(crate) struct StageClock(std::sync::Mutex<Vec<(String, Instant)>>);

impl kiln_bake::Progress for StageClock {
    fn stage(&self, name: &str, _: u64) {
        self.0.lock().unwrap().push((name.to_string(), Instant::now()));
    }
    fn advance(&self, _: u64) {}
}

impl StageClock {
    /// Seconds per stage, in order, the last ending at `end`.
    pub(crate) fn seconds(&self, end: Instant) -> Vec<(String, f64)> {
        let s = self.0.lock().unwrap();
        s.iter().enumerate().map(|(i, (name, at))| (name.clone(), (s.get(i + 1).map_or(end, |n| n.1) - *at).as_secs_f64())).collect()
    }
}

/// Bake time, ray rate and peak memory against triangles and texels, as scenes grow to a
/// million triangles (`kiln bench --suite scale`), at default bake settings.
pub(crate) fn bench_scale(props: &[usize]) -> anyhow::Result<serde_json::Value> {
    println!(
        "
scale: props of 16,384 triangles on a floor (each a mesh of its own), one sun, default bake settings"
    );
    println!(
        "{:<8} {:>10} {:>10} {:>9} {:>9} {:>10} {:>15} {:>9}",
        "props", "triangles", "texels", "seconds", "CPU s", "M rays/s", "per CPU-second", "peak MB"
    );
    let mut rows = Vec::new();
    for &n in props {
        let scene = kiln_scene::procedural::distinct_props_on_floor(n);
        let triangles = crate::triangles(&scene);
        peak_rss_since_reset();
        let (t, cpu) = (Instant::now(), cpu_seconds());
        let clock = StageClock::default();
        let b = kiln_bake::bake(&scene, &kiln_bake::BakeOptions::default(), &clock).map_err(anyhow::Error::msg)?;
        let secs = t.elapsed().as_secs_f64();
        let stages = clock.seconds(Instant::now());
        let cpu = cpu.zip(cpu_seconds()).map(|(a, b)| b - a);
        let peak = peak_rss_since_reset();
        let mrays = b.stats.rays as f64 / secs / 1e6;
        let per_cpu = cpu.map(|c| b.stats.rays as f64 / c.max(0.01) / 1e6);
        let show = |v: Option<f64>, digits: usize| v.map_or("?".to_string(), |v| format!("{v:.digits$}"));
        println!(
            "{n:<8} {triangles:>10} {:>10} {secs:>9.1} {:>9} {mrays:>10.2} {:>15} {:>9}",
            b.stats.texels,
            show(cpu, 1),
            show(per_cpu, 2),
            show(peak.map(|p| p as f64 / 1048576.0), 0)
        );
        let line: Vec<String> = stages.iter().map(|(name, s)| format!("{name} {s:.1}")).collect();
        println!("    stages, s: {}", line.join(", "));
        let stages: Vec<_> = stages.iter().map(|(name, s)| serde_json::json!({"stage": name, "seconds": s})).collect();
        rows.push(serde_json::json!({"props": n, "triangles": triangles, "texels": b.stats.texels, "pages": b.stats.pages, "rays": b.stats.rays, "seconds": secs, "cpu_seconds": cpu, "mrays_per_s": mrays, "peak_rss_bytes": peak, "stages": stages}));
    }
    // Side by side in this run: the layout (charts, packing, texel raster: the "lightmap UVs"
    // stage) of the largest scene, and its ray rate against the smallest's.
    let rate = |r: &serde_json::Value| r["mrays_per_s"].as_f64().unwrap_or(0.0);
    if let (Some(small), Some(large)) = (rows.first(), rows.last()) {
        let layout = large["stages"]
            .as_array()
            .and_then(|s| s.iter().find(|s| s["stage"] == "lightmap UVs"))
            .and_then(|s| s["seconds"].as_f64())
            .unwrap_or(f64::NAN);
        println!(
            "layout of {} triangles: {layout:.1} s (target 10 s); ray rate against {} triangles: {:.2}x (target 0.5)",
            large["triangles"],
            small["triangles"],
            rate(large) / rate(small).max(1e-9)
        );
    }
    println!("(targets on 2 cores: a million triangles under 1.5 GB)");
    Ok(rows.into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cycles::{floor_lookup, time_for_error};

    #[test]
    fn the_scale_scene_is_lit_by_its_sun() {
        // Its sun was once a dynamic light, which the bake skips: the suite baked darkness.
        let scene = kiln_scene::procedural::props_on_floor(1);
        let o = kiln_bake::BakeOptions { texels_per_unit: Some(4.0), bounces: 0, world_map: None, ..Default::default() };
        let b = kiln_bake::bake(&scene, &o, &kiln_bake::Silent).unwrap();
        let probe = floor_lookup(&b.output).unwrap();
        let (_, sun) = b.output.layers.iter().find(|(k, _)| matches!(k, kiln_scene::LayerKind::Light { .. })).expect("the sun's layer");
        let layer: Vec<f32> = sun[probe.page()].iter().map(|t| t[0]).collect();
        // 3 lux along (-0.4, -1, -0.3): E/pi = 3 cos(theta) / pi on open floor, none in the
        // sphere's shadow (its centre's shadow lands at (-0.32, -0.24)).
        let want = 3.0 / 1.25f32.sqrt() / std::f32::consts::PI;
        let got = probe.sample(&layer, 3.0, 3.0).unwrap();
        assert!((got - want).abs() < 0.02 * want, "open floor: {got}, expected {want}");
        assert!(probe.sample(&layer, -0.32, -0.24).unwrap() < 0.01 * want, "in the sphere's shadow");
    }

    #[test]
    fn the_floor_probe_reads_the_light_under_the_lamp() {
        let scene = calibration_scene(0);
        let o = kiln_bake::BakeOptions { texels_per_unit: Some(16.0), bounces: 0, world_map: None, ..Default::default() };
        let b = kiln_bake::bake(&scene, &o, &kiln_bake::Silent).unwrap();
        let probe = floor_lookup(&b.output).unwrap();
        let layer: Vec<f32> = b.output.layers[0].1[probe.page()].iter().map(|t| t[0]).collect();
        // 79.58 W/sr at 2 m straight up: E/pi = 79.58 / 4 / pi; the box's shadow at (-1.5, 0.3).
        let want = 1000.0 / (4.0 * std::f32::consts::PI) / 4.0 / std::f32::consts::PI;
        let got = probe.sample(&layer, 1.5, -0.5).unwrap();
        assert!((got - want).abs() < 0.02 * want, "under the lamp: {got}, expected {want}");
        assert!(probe.sample(&layer, -1.5, 0.3).unwrap() < 0.01 * want, "in the box's shadow");
        assert_eq!(time_for_error(&[(1.0, 0.04, 16), (4.0, 0.02, 64)], 0.02), 4.0);
        assert!((time_for_error(&[(1.0, 0.04, 16), (4.0, 0.02, 64)], 0.01) - 16.0).abs() < 1e-9);
    }
}
