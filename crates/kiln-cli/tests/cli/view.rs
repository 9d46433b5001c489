//! `kiln view` in a real window under Xvfb: a screenshot after a few frames matches the
//! headless render of the same camera.

use crate::common::{run_ok, scratch};
use kiln_testkit::{asset, load_png_rgba};
use std::process::Command;

fn xvfb_run() -> Option<&'static str> {
    let found = Command::new("sh").args(["-c", "command -v xvfb-run"]).output().is_ok_and(|o| o.status.success());
    if found {
        return Some("xvfb-run");
    }
    assert!(std::env::var_os("CI").is_none(), "xvfb-run is missing in CI (.ci/run installs the Debian package xvfb)");
    eprintln!("skipping: xvfb-run is not installed (apt-get install xvfb)");
    None
}

#[test]
fn a_window_screenshot_matches_the_headless_render() {
    let Some(xvfb) = xvfb_run() else { return };
    let file = asset("BoxTextured/glTF-Binary/BoxTextured.glb");
    let dir = scratch("view");
    let shot = dir.join("window.png");
    let camera = ["--eye", "1.5,1.2,2", "--target", "0,0,0"];
    let out = Command::new(xvfb)
        .args([
            "-a",
            "-s",
            "-screen 0 800x600x24",
            env!("CARGO_BIN_EXE_kiln"),
            "view",
            file.to_str().unwrap(),
            "--size",
            "200x150",
            "--frames",
            "3",
            "--screenshot",
            shot.to_str().unwrap(),
        ])
        .args(camera)
        .output()
        .expect("xvfb-run runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "kiln view failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("keys:"), "kiln view prints its keys at start:\n{stdout}");
    let headless = dir.join("headless.png");
    // The viewer's near plane is 1/1000 of the orbit distance.
    let near = (1.5f32 * 1.5 + 1.2 * 1.2 + 2.0 * 2.0).sqrt() * 1e-3;
    run_ok(
        &[
            &["render", file.to_str().unwrap(), "-o", headless.to_str().unwrap(), "--size", "200x150", "--near", &near.to_string()][..],
            &camera[..],
        ]
        .concat(),
        &[],
    );
    let (w, h, a) = load_png_rgba(&shot);
    let (_, _, b) = load_png_rgba(&headless);
    assert_eq!((w, h), (200, 150));
    let (mut close, mut total_diff) = (0, 0u64);
    for (p, q) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let d = (0..3).map(|c| (p[c] as i32 - q[c] as i32).unsigned_abs()).max().unwrap();
        total_diff += d as u64;
        close += (d <= 3) as usize;
    }
    let n = (w * h) as usize;
    assert!(close as f64 >= 0.99 * n as f64, "only {close} of {n} pixels within 3/255 of the headless render");
    assert!((total_diff as f64 / n as f64) < 1.0, "mean difference {:.2}/255", total_diff as f64 / n as f64);
}
