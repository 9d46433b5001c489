//! `kiln bench --json`: the shadow suite's rows side by side, the one default configuration
//! marked, and each row's per-pass breakdown (where the frame's time goes).

mod common;

use common::{run_ok, scratch};

#[test]
fn the_shadow_suite_marks_its_default_and_breaks_each_frame_down_by_pass() {
    let json = scratch("bench").join("bench.json");
    run_ok(&["bench", "--suite", "shadows", "--frames", "1", "--json", json.to_str().unwrap()], &[]);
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
