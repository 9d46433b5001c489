//! Cycles, live: Blender bakes the calibration scene with the same light, and kiln's bakes
//! and Cycles' are measured against one Cycles reference.

use kiln_scene::LightmapLookup;

/// Cycles' samples per texel in the live comparison, and its reference's.
const CYCLES_SAMPLES: [u32; 3] = [16, 64, 256];
const CYCLES_REFERENCE_SAMPLES: u32 = 1024;

/// Bakes the calibration scene with Cycles (`tools/blender/bake_lightmap.py`, when `blender`
/// is on PATH) at several sample counts (seed 0) and twice at 1024 samples (seeds 1 and 2:
/// the reference is their mean), and measures Cycles' bakes and kiln's (`kiln_runs`: label,
/// seconds, bake) against that reference: RMS relative difference over the floor texels the
/// light reaches directly (`direct`, kiln's direct-only floor layer), away from the box; kiln's
/// texels as the file holds them (RGBM, decoded).
///
/// Every such error holds the reference's own noise too, in quadrature; the two reference
/// bakes measure it (a quarter of their mean squared difference), and it is taken out of every
/// error before errors are compared, so that neither side's figure is mostly the reference's
/// noise. (With one seed for every bake, as before, a Cycles bake was the first samples of the
/// reference itself, its error understated against kiln's.) Prints, for each kiln setting, the
/// time Cycles needs for the same error (interpolated in log-log between its sample counts, or
/// extrapolated along error ~ 1 / sqrt(time)); an error under half the reference's noise is
/// beyond what the reference resolves, and is compared as that half, a lower bound on the ratio.
pub(crate) fn cycles_live(kiln_runs: &[(String, f64, kiln_bake::Baked)], direct: &[f32]) -> anyhow::Result<serde_json::Value> {
    use anyhow::{bail, Context};
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tools/blender/bake_lightmap.py");
    if !script.is_file() {
        bail!("{} is not there (kiln was built from another checkout)", script.display());
    }
    let found = std::process::Command::new("blender").arg("--version").output();
    match found {
        Ok(o) if o.status.success() => {}
        _ => {
            bail!("blender is not on PATH; install Blender (e.g. apt-get install blender python3-numpy) to bake the same scene with Cycles")
        }
    }
    let dir = std::env::temp_dir().join(format!("kiln-bench-cycles-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let run = |samples: u32, seed: u32| -> anyhow::Result<(f64, Vec<[f32; 3]>, u32)> {
        let name = format!("cycles{samples}-seed{seed}");
        let out = std::process::Command::new("blender")
            .args(["-b", "--factory-startup", "--python-exit-code", "1", "--python"])
            .arg(&script)
            .args([
                "--",
                "--light",
                "point",
                "--passes",
                "DIRECT,INDIRECT",
                "--samples",
                &samples.to_string(),
                "--seed",
                &seed.to_string(),
                "--out",
                &name,
                "--pfm",
                "--outdir",
            ])
            .arg(&dir)
            .output()
            .context("running blender")?;
        if !out.status.success() {
            bail!("blender failed: {}", String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or(""));
        }
        let info: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join(format!("{name}.json")))?)?;
        let secs = info["bake_seconds"].as_f64().context("bake_seconds")?;
        let pfm = kiln_scene::pfm::read(&dir.join(format!("{name}.pfm")))?;
        let (w, h) = (pfm.width, pfm.height);
        if w != h {
            bail!("a {w}x{h} Cycles bake");
        }
        // In the file's order, bottom row first, as the walk over Blender's texels counts them.
        let texels = pfm.pixels.chunks_exact(w.max(1) as usize).rev().flatten().copied().collect();
        Ok((secs, texels, w))
    };
    println!(
        "\nCycles live (tools/blender/bake_lightmap.py: the same scene, DIRECT+INDIRECT, CPU), against the mean of two Cycles bakes at {CYCLES_REFERENCE_SAMPLES} samples:"
    );
    let (secs_a, ref_a, res) = run(CYCLES_REFERENCE_SAMPLES, 1)?;
    let (secs_b, ref_b, res_b) = run(CYCLES_REFERENCE_SAMPLES, 2)?;
    if res_b != res {
        bail!("Cycles bakes of different sizes");
    }
    let ref_secs = secs_a + secs_b;
    let reference: Vec<[f32; 3]> = ref_a.iter().zip(&ref_b).map(|(a, b)| std::array::from_fn(|c| 0.5 * (a[c] + b[c]))).collect();
    // Cycles' texel (i, j from the bottom) covers Blender (x, y) = ((i + 0.5) / res * 4 - 2,
    // (j + 0.5) / res * 4 - 2): glTF (x, 0, -y).
    let probe = floor_lookup(&kiln_runs[0].2.output).context("the floor's lightmap")?;
    let mut lit = Vec::new();
    for j in 0..res {
        for i in 0..res {
            let x = (i as f32 + 0.5) / res as f32 * 4.0 - 2.0;
            let z = -((j as f32 + 0.5) / res as f32 * 4.0 - 2.0);
            // Off the box (and a texel around it) and the floor's border.
            let margin = 4.0 / res as f32;
            if (x.abs() < 0.5 + margin && z.abs() < 0.5 + margin) || x.abs() > 2.0 - margin || z.abs() > 2.0 - margin {
                continue;
            }
            // Lit directly, here and two texels around (shadow edges aside: a texel the
            // edge crosses holds a fraction of the light that the two bakes sample apart).
            let d = 2.0 * 4.0 / res as f32;
            let lit_directly = [(0.0, 0.0), (d, d), (d, -d), (-d, d), (-d, -d)]
                .iter()
                .all(|(dx, dz)| probe.sample(direct, x + dx, z + dz).is_some_and(|v| v > 0.0));
            let r = reference[(j * res + i) as usize][0];
            if lit_directly && r > 0.0 {
                lit.push(((j * res + i) as usize, x, z));
            }
        }
    }
    if lit.is_empty() {
        bail!("no lit floor texel to compare");
    }
    let rms = |value: &dyn Fn(usize, f32, f32) -> Option<f32>| -> f64 {
        let (mut sum, mut n) = (0.0f64, 0usize);
        for &(k, x, z) in &lit {
            if let Some(v) = value(k, x, z) {
                let r = reference[k][0];
                sum += (((v - r) / r) as f64).powi(2);
                n += 1;
            }
        }
        (sum / n.max(1) as f64).sqrt()
    };
    // The reference's noise: each half's differs from the mean by half their difference.
    let ref_noise = rms(&|k, _, _| Some(ref_a[k][0] - ref_b[k][0] + reference[k][0])) / 2.0;
    println!("Cycles reference: 2 x {CYCLES_REFERENCE_SAMPLES} samples, {ref_secs:.1} s; its own noise {:.2}% RMS", ref_noise * 100.0);
    // Error against the truth: the measured one less the reference's noise, in quadrature.
    let beyond_reference = |e: f64| crate::floor::less(e, ref_noise);
    println!("{:<34} {:>8} {:>10} {:>12}", "Cycles", "s", "RMS err", "less ref.");
    let mut curve = Vec::new();
    let mut raw_curve = Vec::new();
    for samples in CYCLES_SAMPLES {
        let (secs, texels, r) = run(samples, 0)?;
        if r != res {
            bail!("Cycles bakes of different sizes");
        }
        let e = rms(&|k, _, _| Some(texels[k][0]));
        println!("{:<34} {secs:>8.2} {:>9.2}% {:>11.2}%", format!("{samples} samples"), e * 100.0, beyond_reference(e) * 100.0);
        curve.push((secs, beyond_reference(e), samples));
        raw_curve.push(e);
    }
    println!("{:<34} {:>8} {:>10} {:>12} {:>16} {:>8}", "kiln (same reference)", "s", "RMS err", "less ref.", "Cycles s, same", "ratio");
    let mut rows = Vec::new();
    for (label, secs, baked) in kiln_runs {
        let probe = floor_lookup(&baked.output).context("the floor's lightmap")?;
        // What the file holds (RGBM decoded), and for comparison the float texels.
        let floor = crate::floor::FloorTexels::of(baked);
        let raw = rms(&|_, x, z| probe.sample(&floor.encoded, x, z));
        let raw_float = rms(&|_, x, z| probe.sample(&floor.float, x, z));
        let e = beyond_reference(raw);
        let unresolved = e < 0.5 * ref_noise;
        let cycles_secs = time_for_error(&curve, e.max(0.5 * ref_noise));
        let bound = if unresolved { ">=" } else { "" };
        println!(
            "{label:<34} {secs:>8.2} {:>9.2}% {:>11.2}% {cycles_secs:>16.2} {bound:>2}{:>5.1}x",
            raw * 100.0,
            e * 100.0,
            cycles_secs / secs
        );
        rows.push(serde_json::json!({
            "kiln": label, "seconds": secs, "rms_error_vs_cycles": e.max(0.5 * ref_noise), "rms_error_vs_cycles_raw": raw, "rms_error_vs_cycles_raw_float": raw_float,
            "below_reference_noise": unresolved, "cycles_seconds_for_same_error": cycles_secs
        }));
    }
    println!(
        "(errors less the reference's noise; kiln's against Cycles also hold what differs between the two renderers, not only noise; >=: under half the reference's noise, compared as that half)"
    );
    let _ = std::fs::remove_dir_all(&dir);
    let cycles: Vec<_> = curve
        .iter()
        .zip(&raw_curve)
        .map(|((s, e, n), raw)| serde_json::json!({"samples": n, "seconds": s, "rms_error": e, "rms_error_raw": raw}))
        .collect();
    Ok(serde_json::json!({
        "reference_samples": CYCLES_REFERENCE_SAMPLES, "reference_bakes": 2, "reference_seconds": ref_secs,
        "reference_noise": ref_noise, "cycles": cycles, "kiln": rows
    }))
}

/// The seconds Cycles needs for RMS error `e`, from its (seconds, error, samples) points:
/// log-log interpolation between them, or error ~ 1 / sqrt(time) past either end.
pub(crate) fn time_for_error(curve: &[(f64, f64, u32)], e: f64) -> f64 {
    let mut pts: Vec<(f64, f64)> = curve.iter().map(|(t, e, _)| (*t, *e)).filter(|(t, e)| *t > 0.0 && *e > 0.0).collect();
    pts.sort_by(|a, b| b.1.total_cmp(&a.1)); // falling error
    if pts.is_empty() || e <= 0.0 {
        return f64::NAN;
    }
    let along_sqrt = |(t, err): (f64, f64)| t * (err / e).powi(2);
    if e >= pts[0].1 {
        return along_sqrt(pts[0]);
    }
    for w in pts.windows(2) {
        let ((t0, e0), (t1, e1)) = (w[0], w[1]);
        if e <= e0 && e >= e1 {
            let f = (e.ln() - e0.ln()) / (e1.ln() - e0.ln());
            return (t0.ln() + f * (t1.ln() - t0.ln())).exp();
        }
    }
    along_sqrt(*pts.last().unwrap())
}

/// The lookup of the calibration floor's (node 0, at the origin) lightmap texels at a world
/// (x, z), through its rewritten TEXCOORD_1 and placement.
pub(crate) fn floor_lookup(output: &kiln_bake::output::BakeOutput) -> Option<LightmapLookup> {
    let instance = output.instances.iter().find(|i| i.node == 0)?;
    let primitive = output.primitives.get(&(0, 0))?;
    LightmapLookup::new(instance, primitive, glam::Mat4::IDENTITY, output.page_sizes[instance.page])
}
