//! `kiln bench --suite web`: kiln's own page (`kiln web`) and a three.js page of the same baked
//! world with the same four skinned walkers, in the same headless Chromium at 640x480, each
//! timed by the frame timer both pages load (js/bench/frame-timer.js: gl.finish and a one-pixel
//! read-back bracket each frame the page draws in requestAnimationFrame; the median of N after
//! a warm-up), run A, B, B, A so that a machine whose load drifts slows both alike.
//!
//! The world is the shadow and prebaked suites' room ([`shadow_room`]: floor, walls, pillars,
//! three mixed point lights), baked; the walkers are [`humanoid`]s where [`ROOM_WALKERS`]
//! puts them, each playing its walk. kiln's frame: the lightmaps, the walkers lit by the
//! world-space maps and the three lights, and each light's stencil shadow volumes from the
//! walkers taking that light's layer out of the lightmapped surfaces in their shadow.
//! three.js's frame (js/pages/bench-three.js): kiln-three's lightmaps, the baked layer alone on
//! the statics, the three lights drawn live on everything, each with a PCF shadow map of
//! 1024x1024 (a cube: point lights) that the walkers cast into.

use crate::serve::{js_root, Roots, Server};
use crate::timing::write_frame;
use kiln_scene::procedural::{humanoid, shadow_room, ROOM_WALKERS, WALKER_COLOR};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

const SIZE: (u32, u32) = (640, 480);
/// The shadow and prebaked suites' camera (`room_camera`), by kiln's camera contract.
const EYE: &str = "4.5,5.5,8";
const TARGET: &str = "0,0.5,0";
const FOV: &str = "50";
const NEAR: &str = "0.05";
/// The exposure both pages use: what `kiln render --exposure auto` picks for this view of
/// the bake (fixed, so that kiln's page does not meter and both are exposed alike).
const EV: &str = "-1.3";
/// Frames each page draws before its timed ones (programs compiled, textures uploaded,
/// caches warm).
const WARMUP: u32 = 5;
/// The order the pages run in: A, B, B, A.
const ORDER: [Page; 4] = [Page::Kiln, Page::Three, Page::Three, Page::Kiln];
/// Wall time one Chromium run may take before it counts as hung.
const HANG_SECONDS: u32 = 300;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Page {
    Kiln,
    Three,
}

impl Page {
    fn label(self) -> &'static str {
        match self {
            Page::Kiln => "kiln",
            Page::Three => "three",
        }
    }
}

/// Headless Chromium on PATH.
fn chromium() -> anyhow::Result<&'static str> {
    ["chromium", "chromium-browser"]
        .into_iter()
        .find(|name| Command::new("sh").args(["-c", &format!("command -v {name}")]).output().is_ok_and(|o| o.status.success()))
        .ok_or_else(|| anyhow::anyhow!("bench --suite web: no chromium on PATH; install it (Debian: apt-get install chromium)"))
}

/// What the web suite needs from `kiln`: a function that writes `kiln web`'s folder for the
/// flags it is given (`kiln web FLAGS...`), so the page is the command's own.
pub type WritePage<'a> = dyn FnMut(&[String]) -> anyhow::Result<()> + 'a;

/// Times both pages, `frames` frames each per run, prints the medians and their ratio, and
/// returns them; with `frames_dir`, writes each page's last timed frame there as
/// `web-kiln.png` and `web-three.png`.
pub(crate) fn bench_web(frames: u32, write_page: &mut WritePage, frames_dir: Option<&Path>) -> anyhow::Result<Value> {
    let browser = chromium()?;
    let js = js_root();
    if !js.join("kiln-three/node_modules/three/package.json").is_file() {
        anyhow::bail!(
            "bench --suite web: {} is missing; run `npm ci` in js/kiln-three (tools/test.sh does)",
            js.join("kiln-three/node_modules/three").display()
        );
    }
    let dir = std::env::temp_dir().join(format!("kiln-bench-web-{}", std::process::id()));
    let result = measure(browser, &js, &dir, frames.max(1), write_page, frames_dir);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn measure(
    browser: &str,
    js: &Path,
    dir: &Path,
    frames: u32,
    write_page: &mut WritePage,
    frames_dir: Option<&Path>,
) -> anyhow::Result<Value> {
    let t = std::time::Instant::now();
    let (baked, walker) = world(dir)?;
    println!("\nweb: baked the room in {:.1} s", t.elapsed().as_secs_f64());
    let kiln_dir = dir.join("kiln");
    write_page(&kiln_flags(&baked, &walker, &kiln_dir))?;
    let server = Server::start(Roots { js: js.to_path_buf(), scene: dir.to_path_buf(), kiln: kiln_dir, size: SIZE })?;
    let mut runs: Vec<(Page, Value)> = Vec::new();
    let mut last_frames: [Option<Vec<u8>>; 2] = [None, None];
    for page in ORDER {
        let t = std::time::Instant::now();
        let (result, frame) = open(browser, &server, page, frames)?;
        println!(
            "web: the {} page: median {:.2} ms ({:.1} s in Chromium)",
            page.label(),
            result["median_ms"].as_f64().unwrap_or(f64::NAN),
            t.elapsed().as_secs_f64()
        );
        last_frames[page as usize] = Some(frame);
        runs.push((page, result));
    }
    let times = |page: Page| -> Vec<f64> {
        runs.iter().filter(|r| r.0 == page).flat_map(|r| r.1["frames"].as_array().into_iter().flatten().filter_map(Value::as_f64)).collect()
    };
    let (kiln_ms, three_ms) = (median(times(Page::Kiln)), median(times(Page::Three)));
    let ratio = kiln_ms / three_ms;
    let [Some(kiln_frame), Some(three_frame)] = last_frames else { unreachable!("each page ran") };
    let (kiln_lit, three_lit) = (lit_share(&kiln_frame), lit_share(&three_frame));
    let agreement = agreement(&kiln_frame, &three_frame);
    let info = |page: Page, key: &str| runs.iter().find(|r| r.0 == page).and_then(|r| r.1[key].as_str()).unwrap_or("?").to_string();
    println!("\nweb: room, 3 mixed point lights, 4 skinned walkers, 640x480, headless Chromium ({})", info(Page::Kiln, "renderer"));
    println!("{:<72} {:>10} {:>10}", "page (median of both runs' frames, gl.finish + one-pixel read brackets)", "ms/frame", "lit");
    println!("{:<72} {kiln_ms:>10.2} {:>9.1}%", "kiln web: lightmaps, world maps, stencil shadow volumes (WebGL1)", kiln_lit * 100.0);
    println!(
        "{:<72} {three_ms:>10.2} {:>9.1}%",
        "three.js 0.187 + kiln-three: lightmaps, 3 live lights, PCF shadow maps 1024",
        three_lit * 100.0
    );
    println!("kiln / three.js: {ratio:.2} (target: 0.5 or less); the frames agree on {:.1}% of pixels within 24/255", agreement * 100.0);
    if let Some(out) = frames_dir {
        std::fs::create_dir_all(out).map_err(|e| anyhow::anyhow!("{}: cannot create the folder for the frames ({e})", out.display()))?;
        for (page, frame) in [(Page::Kiln, &kiln_frame), (Page::Three, &three_frame)] {
            let path = out.join(format!("web-{}.png", page.label()));
            write_frame(&path, frame, SIZE)?;
            println!("kiln: wrote {} (the last timed frame of the {} page)", path.display(), page.label());
        }
    }
    let rounds: Vec<Value> =
        runs.iter().map(|(p, r)| json!({"page": p.label(), "median_ms": r["median_ms"], "frames": r["frames"]})).collect();
    Ok(json!({
        "kiln_ms": kiln_ms, "three_ms": three_ms, "ratio": ratio, "target_ratio": 0.5,
        "frames_per_run": frames, "warmup": WARMUP, "size": [SIZE.0, SIZE.1],
        "kiln_lit_share": kiln_lit, "three_lit_share": three_lit, "agreement_within_24": agreement,
        "kiln_webgl": info(Page::Kiln, "webgl"), "three_webgl": info(Page::Three, "webgl"), "renderer": info(Page::Kiln, "renderer"),
        "runs": rounds,
    }))
}

/// The room baked with its lights mixed, as a draft, and the walker's file, in `dir`.
fn world(dir: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    std::fs::create_dir_all(dir)?;
    let source = dir.join("room.glb");
    std::fs::write(&source, kiln_scene::to_glb(&shadow_room()))?;
    let room = kiln_scene::load(&source, &kiln_scene::ImportOptions::default())?;
    // A draft bake: the frame's cost does not depend on the light's noise, and the suite
    // (and its test, a debug build) should not spend minutes baking.
    let o = kiln_bake::BakeOptions {
        light_mode: Some(kiln_scene::LightMode::Mixed),
        texels_per_unit: Some(8.0),
        supersample: 1,
        bounces: 1,
        area_samples: 2,
        ..kiln_bake::Quality::Draft.apply(Default::default())
    };
    let baked = kiln_bake::bake(&room, &o, &kiln_bake::Silent).map_err(anyhow::Error::msg)?;
    let baked_path = dir.join("room.baked.glb");
    std::fs::write(&baked_path, kiln_bake::output::write_baked_glb(&source, &baked.output).map_err(anyhow::Error::msg)?)?;
    let walker = dir.join("walker.glb");
    std::fs::write(&walker, kiln_scene::to_glb(&humanoid(WALKER_COLOR)))?;
    Ok((baked_path, walker))
}

/// `kiln web`'s flags for kiln's page: the camera, the fixed exposure, a black background
/// (three's clear colour) and the walkers, clips looping from time 0.
fn kiln_flags(baked: &Path, walker: &Path, out: &Path) -> Vec<String> {
    let mut flags: Vec<String> = [baked.to_str().unwrap_or_default(), "-o", out.to_str().unwrap_or_default()].map(String::from).to_vec();
    let size = format!("{}x{}", SIZE.0, SIZE.1);
    let view = ["--size", &size, "--eye", EYE, "--target", TARGET, "--fov-y", FOV, "--near", NEAR, "--exposure", EV];
    flags.extend(view.map(String::from));
    flags.extend(["--background", "0,0,0", "--time", "0", "--loop"].map(String::from));
    for w in ROOM_WALKERS {
        flags.push("--add".into());
        flags.push(format!("{}@{},0,{},{}:walk:{}", walker.display(), w.x, w.z, w.yaw_degrees, w.time));
    }
    flags
}

/// The page's address: its timer's settings and, for three's page, the world and walkers.
fn url(server: &Server, page: Page, frames: u32) -> String {
    let timer = format!("label={}&warmup={WARMUP}&bench={frames}", page.label());
    let root = format!("http://127.0.0.1:{}", server.port);
    match page {
        Page::Kiln => format!("{root}/kiln/index.html?{timer}&hud=0"),
        Page::Three => {
            let walkers: Vec<String> = ROOM_WALKERS.iter().map(|w| format!("{},{},{},{}", w.x, w.z, w.yaw_degrees, w.time)).collect();
            format!(
                "{root}/js/pages/bench-three.html?{timer}&world=/scene/room.baked.glb&walker=/scene/walker.glb&size={}x{}&eye={EYE}&target={TARGET}&fov={FOV}&near={NEAR}&ev={EV}&walkers={}",
                SIZE.0,
                SIZE.1,
                walkers.join(";")
            )
        }
    }
}

/// Opens `page` in headless Chromium and waits for its report: (the result, its last frame
/// as RGBA8, top row first).
fn open(browser: &str, server: &Server, page: Page, frames: u32) -> anyhow::Result<(Value, Vec<u8>)> {
    let window = format!("--window-size={},{}", SIZE.0, SIZE.1);
    let out = Command::new("timeout")
        .args(["--kill-after=10", &HANG_SECONDS.to_string(), browser])
        .args(["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-sandbox"])
        .args(["--hide-scrollbars", "--force-device-scale-factor=1", &window, "--dump-dom", &url(server, page, frames)])
        .output()
        .map_err(|e| anyhow::anyhow!("bench --suite web: cannot run {browser} ({e})"))?;
    let report = server.take(page.label());
    let name = page.label();
    let Some(result) = report.result else {
        let why = if matches!(out.status.code(), Some(124 | 137)) {
            format!("ran past {HANG_SECONDS} s")
        } else {
            format!("exited with {}", out.status)
        };
        anyhow::bail!(
            "bench --suite web: the {name} page sent no times ({browser} {why}): {}",
            String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("")
        );
    };
    if let Some(e) = result["error"].as_str() {
        anyhow::bail!("bench --suite web: the {name} page failed: {e}");
    }
    let (w, h) = (result["width"].as_u64().unwrap_or(0) as usize, result["height"].as_u64().unwrap_or(0) as usize);
    let frame = report
        .frame
        .filter(|f| (w, h) == (SIZE.0 as usize, SIZE.1 as usize) && f.len() == w * h * 4)
        .ok_or_else(|| anyhow::anyhow!("bench --suite web: the {name} page drew {w}x{h}, not {}x{}, or sent no frame", SIZE.0, SIZE.1))?;
    // readPixels gives the bottom row first.
    let frame: Vec<u8> = frame.chunks_exact(w * 4).rev().flatten().copied().collect();
    Ok((result, frame))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The share of pixels brighter than black: a channel over 10/255.
fn lit_share(rgba: &[u8]) -> f64 {
    let n = rgba.len() / 4;
    rgba.chunks_exact(4).filter(|p| p[..3].iter().any(|&c| c > 10)).count() as f64 / n.max(1) as f64
}

/// The share of pixels where the two frames' largest channel difference is 24/255 or less.
fn agreement(a: &[u8], b: &[u8]) -> f64 {
    let n = a.len() / 4;
    a.chunks_exact(4).zip(b.chunks_exact(4)).filter(|(p, q)| (0..3).all(|c| p[c].abs_diff(q[c]) <= 24)).count() as f64 / n.max(1) as f64
}

/// Writes an RGBA8 frame as PNG, through a temporary file (no half-written output).
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kiln_s_page_places_the_walkers_where_the_bench_s_other_suites_do() {
        let flags = kiln_flags(Path::new("room.baked.glb"), Path::new("walker.glb"), Path::new("out"));
        let adds: Vec<&String> = flags.iter().skip_while(|f| *f != "--add").skip(1).step_by(2).collect();
        assert_eq!(adds.len(), 4, "{flags:?}");
        assert_eq!(adds[1], "walker.glb@1,0,1.5,-60:walk:0.43");
    }

    #[test]
    fn frames_that_differ_do_not_agree_and_black_is_not_lit() {
        let black = vec![0u8; 16];
        let grey = [[100u8, 100, 100, 255], [0, 0, 0, 255], [100, 100, 100, 255], [100, 100, 100, 255]].concat();
        assert_eq!(lit_share(&black), 0.0);
        assert_eq!(lit_share(&grey), 0.75);
        assert_eq!(agreement(&black, &grey), 0.25);
        assert_eq!(median(vec![3.0, 1.0, f64::NAN, 2.0]), 2.0);
    }
}
