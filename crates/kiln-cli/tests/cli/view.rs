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
    let file = asset("BoxTextured/glTF-Binary/BoxTextured.glb");
    screenshot_matches_render("view", &file, &["--eye", "1.5,1.2,2", "--target", "0,0,0"]);
}

/// `kiln view` takes kiln render's camera, exposure, tone curve, animation and shadow flags
/// with their meaning: a window held at --time 0.5 with them is kiln render's frame.
#[test]
fn view_takes_the_render_flags_with_their_meaning() {
    let file = asset("CesiumMan/CesiumMan.glb");
    let flags = ["--eye", "0.4,1.6,2.2", "--fov-y", "35", "--time", "0.5", "--exposure", "0.7", "--tonemap", "aces", "--shadows", "off"];
    screenshot_matches_render("view-flags", &file, &flags);
}

/// Runs `kiln view FILE FLAGS --screenshot` under Xvfb and `kiln render FILE FLAGS`, and
/// asks that the two pictures agree.
fn screenshot_matches_render(name: &str, file: &std::path::Path, flags: &[&str]) {
    let Some(xvfb) = xvfb_run() else { return };
    let dir = scratch(name);
    let shot = dir.join("window.png");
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
            "--screenshot-after",
            "3",
            "--screenshot",
            shot.to_str().unwrap(),
        ])
        .args(flags)
        .output()
        .expect("xvfb-run runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "kiln view failed:\n{stderr}");
    assert!(stderr.contains("keys:"), "kiln view says its keys at start:\n{stderr}");
    let headless = dir.join("headless.png");
    // The window's first frame is kiln render's for the same flags (its near plane included).
    run_ok(&[&["render", file.to_str().unwrap(), "-o", headless.to_str().unwrap(), "--size", "200x150"][..], flags].concat(), &[]);
    let (w, h, a) = load_png_rgba(&shot);
    let (_, _, b) = load_png_rgba(&headless);
    assert_eq!((w, h), (200, 150));
    // The scene fills part of the frame: a blank pair of pictures would prove nothing.
    let drawn = b.chunks_exact(4).filter(|p| p[..3] != b[..3]).count();
    assert!(drawn * 20 > (w * h) as usize, "{name}: only {drawn} pixels show the scene");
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
