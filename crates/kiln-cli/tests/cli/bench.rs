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
