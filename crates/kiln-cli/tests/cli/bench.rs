//! `kiln bench --json`: the shadow suite's rows side by side, the one default configuration
//! marked, and each row's per-pass breakdown (where the frame's time goes).

use crate::common::{run_ok, scratch};

#[test]
fn the_shadow_suite_marks_its_default_and_breaks_each_frame_down_by_pass() {
    let dir = scratch("bench");
    let (json, charts) = (dir.join("bench.json"), dir.join("charts"));
    // The charts need a TrueType font: .ci/run installs DejaVu Sans; elsewhere without one,
    // only the JSON is checked.
    let font = std::path::Path::new("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf").exists() || std::env::var_os("CI").is_some();
    let mut args = vec!["bench", "--suite", "shadows", "--frames", "1", "--json", json.to_str().unwrap()];
    if font {
        args.extend(["--plot", charts.to_str().unwrap()]);
    }
    run_ok(&args, &[]);
    if font {
        // The breakdown is drawn too, and again from the saved JSON alone.
        let chart = charts.join("frame-shadows.png");
        let drawn = image::open(&chart).unwrap_or_else(|e| panic!("{}: {e}", chart.display()));
        assert_eq!((drawn.width(), drawn.height()), (960, 540));
        std::fs::remove_file(&chart).unwrap();
        run_ok(&["bench", "--plot", charts.to_str().unwrap(), "--from-json", json.to_str().unwrap()], &[]);
        assert_eq!(image::open(&chart).unwrap().to_rgb8(), drawn.to_rgb8(), "the same chart from the saved results");
    }
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows = v["shadows"]["frames"].as_array().expect("shadow rows");
    let defaults: Vec<&str> = rows.iter().filter(|r| r["default"] == true).map(|r| r["config"].as_str().unwrap()).collect();
    assert_eq!(defaults.len(), 1, "one default configuration: {defaults:?}");
    assert!(defaults[0].contains("scissored"), "{defaults:?}");
    for r in rows {
        let passes = r["passes_ms"].as_array().expect("a breakdown per row");
        let labels: Vec<&str> = passes.iter().map(|p| p["pass"].as_str().unwrap()).collect();
        assert!(labels.contains(&"base"), "{labels:?}");
        let shadowed = r["config"] != "shadows off";
        assert_eq!(labels.iter().any(|l| l.starts_with("volumes ")), shadowed, "{}: {labels:?}", r["config"]);
        assert!(passes.iter().all(|p| p["ms"].as_f64().is_some_and(|ms| ms >= 0.0)));
    }
    // Proxies cast fewer silhouettes than the walkers' full meshes, in the same room.
    let by = |name: &str| rows.iter().find(|r| r["config"].as_str().unwrap().contains(name)).unwrap();
    let (full, proxy) = (by("no shadow proxies"), by("z-pass where safe, scissored"));
    assert_eq!(full["volume_casters"], proxy["volume_casters"]);
    assert!(proxy["silhouette_quads"].as_u64().unwrap() * 10 < full["silhouette_quads"].as_u64().unwrap() * 7, "{proxy} against {full}");
}

/// `kiln bench --suite web` on a tiny setting: both pages report finite medians and a ratio,
/// and both really drew the room with its walkers: each last frame is lit where the room is
/// (65% of the pixels at this camera, measured; black is 0%, a page that draws the wrong view or
/// no world gets far from it) and the two engines' frames agree with each other (98.6% of
/// pixels within 24/255, measured: the same world, camera and exposure; a black or missing
/// frame against a drawn one agrees on about a third).
#[test]
fn the_web_suite_times_kiln_s_page_and_three_js_s_and_both_draw_the_room() {
    let Some(_) = crate::web::chromium() else { return };
    if !crate::engines::npm_packages("kiln-three", "three") {
        return;
    }
    // --plot writes the frames judged below, and the chart needs a TrueType font (.ci/run
    // installs DejaVu Sans).
    if !std::path::Path::new("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf").exists() && std::env::var_os("CI").is_none() {
        eprintln!("skipping: no DejaVu Sans for --plot's chart (apt-get install fonts-dejavu-core)");
        return;
    }
    let dir = scratch("bench-web");
    let (json, charts) = (dir.join("bench.json"), dir.join("charts"));
    run_ok(&["bench", "--suite", "web", "--repeat", "2", "--json", json.to_str().unwrap(), "--plot", charts.to_str().unwrap()], &[]);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let web = &v["web"];
    for key in ["kiln_ms", "three_ms", "ratio"] {
        assert!(web[key].as_f64().is_some_and(|x| x.is_finite() && x > 0.0), "{key}: {web}");
    }
    let runs = web["runs"].as_array().unwrap();
    let pages: Vec<&str> = runs.iter().map(|r| r["page"].as_str().unwrap()).collect();
    assert_eq!(pages, ["kiln", "three", "three", "kiln"], "interleaved A, B, B, A");
    assert!(runs.iter().all(|r| r["frames"].as_array().unwrap().len() == 2), "two timed frames a run: {web}");
    let share = |k: &str| web[k].as_f64().unwrap();
    assert!((0.5..0.85).contains(&share("kiln_lit_share")) && (0.5..0.85).contains(&share("three_lit_share")), "{web}");
    assert!(share("agreement_within_24") >= 0.95, "the two pages drew different pictures: {web}");
    // The frames written are the ones judged, and the chart is drawn.
    for page in ["kiln", "three"] {
        let frame = image::open(charts.join(format!("web-{page}.png"))).unwrap().to_rgba8();
        assert_eq!(frame.dimensions(), (640, 480));
        let lit = frame.pixels().filter(|p| p.0[..3].iter().any(|&c| c > 10)).count() as f64 / (640.0 * 480.0);
        assert!((lit - share(&format!("{page}_lit_share"))).abs() < 1e-9, "{page}: {lit}");
    }
    assert!(charts.join("frame-web.png").is_file());
}

/// `kiln bench --suite surfaces`: four rows of the same room (matte, normal map, packed map,
/// both), each with its passes, a chart, and frames that show what each row draws: the normal
/// map's tiles change the walls and floor (measured: 7.2% of lit pixels move by more than
/// 4/255, the tiles' bevels; their flat tops shade as the matte stone does) and the packed
/// map's roughness (0.3 to 0.7 per tile, against the matte's 1) gives the tiles highlights.
#[test]
fn the_surfaces_suite_times_the_maps_and_its_frames_show_them() {
    let dir = scratch("bench-surfaces");
    let (json, frames) = (dir.join("bench.json"), dir.join("frames"));
    run_ok(&["bench", "--suite", "surfaces", "--frames", "1", "--json", json.to_str().unwrap(), "--plot", frames.to_str().unwrap()], &[]);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows = v["surfaces"]["frames"].as_array().expect("surface rows");
    assert_eq!(rows.len(), 4);
    for r in rows {
        assert!(r["ms_per_frame"].as_f64().is_some_and(|ms| ms > 0.0), "{r}");
        assert!(r["passes_ms"].as_array().is_some_and(|p| !p.is_empty()), "{r}");
    }
    let frame = |i: usize| image::open(frames.join(format!("surfaces-{i}.png"))).unwrap().to_rgb8();
    let changed = |a: &image::RgbImage, b: &image::RgbImage| {
        let lit = a.pixels().zip(b.pixels()).filter(|(p, _)| p.0.iter().any(|&c| c > 8));
        let (n, moved) =
            lit.fold((0usize, 0usize), |(n, m), (p, q)| (n + 1, m + (p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 4)) as usize));
        moved as f64 / n.max(1) as f64
    };
    let (matte, normal, both) = (frame(1), frame(2), frame(4));
    assert!(changed(&matte, &normal) > 0.04, "the normal map moved {:.1}% of lit pixels", changed(&matte, &normal) * 100.0);
    assert!(changed(&normal, &both) > 0.04, "the packed map moved {:.1}% of lit pixels", changed(&normal, &both) * 100.0);
    assert!(frames.join("frame-surfaces.png").exists(), "the suite's chart");
}
