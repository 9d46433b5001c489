//! kiln's bakes in other engines: headless Chromium opens a page served from 127.0.0.1 (ES
//! modules do not load from file://) that draws a baked Blender scene with three.js or Babylon.js
//! from npm and kiln's loader plugin (js/kiln-three, js/kiln-babylon), a camera by kiln's
//! camera contract and the Khronos PBR Neutral curve at 2^EV, and nothing else; the screenshot
//! is compared with `kiln render` of the same file, camera, exposure and curve.
//!
//! The scene is Workshop.glb (Blender's exporter: photometric lights, an emissive striped panel,
//! an alpha-clipped grille, linked duplicates, a mirrored object), baked with every light
//! `baked`, so the final view is the lightmaps times albedo plus emission: what both engines
//! can draw. The npm packages come from tools/test.sh (`npm ci` in js/kiln-three and
//! js/kiln-babylon).

use crate::common::{headless_page, run_ok, scratch};
use kiln_testkit::{asset, load_png_rgba, repo_root};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex, OnceLock};

const W: u32 = 320;
const H: u32 = 240;
const EYE: &str = "2.7,2.4,2.2";
const TARGET: &str = "-1,0.6,-0.8";
const FOV: &str = "65";
const NEAR: &str = "0.05";
/// What `--exposure auto` picks for this view of the bake (kiln prints it); fixed, so that
/// both sides are exposed alike.
const EV: &str = "-11.1";

/// A static file server on 127.0.0.1 for the pages: `/js/...` from the repository, `/scene/NAME`
/// from `dir`. `/wait` (an image the page loads) is answered only once the page fetched
/// `/done`, so the page's load event, and Chromium's virtual time, wait for its frame.
struct Server {
    port: u16,
}

impl Server {
    fn start(dir: PathBuf) -> Server {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1");
        let port = listener.local_addr().unwrap().port();
        let done = Arc::new((Mutex::new(false), Condvar::new()));
        std::thread::spawn(move || {
            for stream in listener.incoming().flatten() {
                let (dir, done) = (dir.clone(), done.clone());
                std::thread::spawn(move || serve(stream, &dir, &done));
            }
        });
        Server { port }
    }

    fn url(&self, page: &str, query: &str) -> String {
        format!("http://127.0.0.1:{}/js/pages/{page}?{query}", self.port)
    }
}

fn serve(mut stream: TcpStream, dir: &Path, done: &(Mutex<bool>, Condvar)) {
    let mut line = String::new();
    let mut reader = BufReader::new(stream.try_clone().unwrap());
    if reader.read_line(&mut line).is_err() {
        return;
    }
    loop {
        let mut header = String::new();
        if reader.read_line(&mut header).map_or(true, |n| n == 0) || header == "\r\n" {
            break;
        }
    }
    let path = line.split_whitespace().nth(1).unwrap_or("/").split('?').next().unwrap().to_string();
    let (status, kind, body) = match path.as_str() {
        "/done" => {
            *done.0.lock().unwrap() = true;
            done.1.notify_all();
            ("200 OK", "text/plain", b"ok".to_vec())
        }
        "/wait" => {
            let guard = done.0.lock().unwrap();
            let (mut guard, _) = done.1.wait_timeout_while(guard, std::time::Duration::from_secs(120), |d| !*d).unwrap();
            *guard = false;
            ("204 No Content", "text/plain", Vec::new())
        }
        p if p.split('/').any(|s| s == "..") => ("403 Forbidden", "text/plain", Vec::new()),
        p => {
            let file = match p.strip_prefix("/scene/") {
                Some(name) => dir.join(name),
                None if p.starts_with("/js/") => repo_root().join(&p[1..]),
                None => PathBuf::new(),
            };
            let kind = match file.extension().and_then(|e| e.to_str()) {
                Some("js") => "text/javascript",
                Some("html") => "text/html",
                Some("glb") => "model/gltf-binary",
                _ => "application/octet-stream",
            };
            match std::fs::read(&file) {
                Ok(bytes) => ("200 OK", kind, bytes),
                Err(_) => ("404 Not Found", "text/plain", Vec::new()),
            }
        }
    };
    let head = format!("HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n", body.len());
    let _ = stream.write_all(head.as_bytes()).and_then(|_| stream.write_all(&body));
}

/// The light modes the tests bake Workshop's lights in.
const MODES: [&str; 2] = ["baked", "mixed"];

/// The scratch folder, made once per run.
fn scratch_dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| scratch("engines"))
}

/// Workshop baked with every light in `MODES[mode]` (workshop-MODE.glb in the scratch folder)
/// and `kiln render`'s final view of it (PNG RGBA), made once per run.
fn bake_and_render(mode: usize) -> &'static Vec<u8> {
    static BAKED: [OnceLock<Vec<u8>>; 2] = [OnceLock::new(), OnceLock::new()];
    BAKED[mode].get_or_init(|| {
        let dir = scratch_dir();
        let glb = dir.join(format!("workshop-{}.glb", MODES[mode]));
        let src = asset("BlenderScenes/Workshop.glb");
        let quick = ["--quality", "draft", "--light-mode", MODES[mode], "--no-world-maps", "--texels-per-unit", "12", "--bounces", "2"];
        run_ok(&[&["bake", src.to_str().unwrap(), "-o", glb.to_str().unwrap()][..], &quick[..]].concat(), &[]);
        let png = dir.join(format!("kiln-{}.png", MODES[mode]));
        let size = format!("{W}x{H}");
        run_ok(
            &[
                "render",
                glb.to_str().unwrap(),
                "-o",
                png.to_str().unwrap(),
                "--size",
                &size,
                "--eye",
                EYE,
                "--target",
                TARGET,
                "--fov-y",
                FOV,
                "--near",
                NEAR,
                "--tonemap",
                "neutral",
                "--exposure",
                EV,
                "--background",
                "0,0,0",
            ],
            &[],
        );
        let (w, h, rgba) = load_png_rgba(&png);
        assert_eq!((w, h), (W, H));
        rgba
    })
}

/// Whether the npm packages tools/test.sh installs are there (in CI they must be).
pub(crate) fn npm_packages(package: &str, dependency: &str) -> bool {
    let have = repo_root().join("js").join(package).join("node_modules").join(dependency).join("package.json").is_file();
    if !have {
        assert!(std::env::var_os("CI").is_none(), "js/{package}/node_modules/{dependency} is missing in CI (tools/test.sh runs npm ci)");
        eprintln!("skipping: js/{package}/node_modules is missing (cd js/{package} && npm ci)");
    }
    have
}

/// Per-pixel difference, the largest of R, G, B, in 8-bit steps: sorted.
fn differences(a: &[u8], b: &[u8]) -> Vec<u8> {
    let mut d: Vec<u8> = a.chunks(4).zip(b.chunks(4)).map(|(p, q)| (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap()).collect();
    d.sort_unstable();
    d
}

fn percentile(sorted: &[u8], p: f64) -> u8 {
    sorted[((sorted.len() - 1) as f64 * p / 100.0).round() as usize]
}

/// What a page drew of one variant, against kiln's render: percentiles (50, 90, 97, 99, max)
/// of the per-pixel differences and the share within 8/255.
struct Agreement {
    p: [u8; 5],
    within: f64,
}

/// The variants the pages draw one under the other: through the plugin from KILN_lightmaps, from
/// EXT_lightmap, and without the plugin.
const VARIANTS: [&str; 3] = ["rgbm", "ext", "none"];

/// Opens `page` with the scene baked in `MODES[mode]` and the camera, drawing each of
/// `variants` one under the other; returns the title and each variant's agreement with kiln's
/// render.
fn compare(browser: &str, page: &str, mode: usize, variants: &[&str]) -> (String, Vec<Agreement>) {
    let kiln = bake_and_render(mode);
    let dir = scratch_dir();
    let server = Server::start(dir.clone());
    let n = variants.len() as u32;
    let query = format!(
        "glb=/scene/workshop-{}.glb&size={W}x{H}&eye={EYE}&target={TARGET}&fov={FOV}&near={NEAR}&ev={EV}&variants={}",
        MODES[mode],
        variants.join(",")
    );
    let shot = dir.join(page.replace(".html", &format!("-{}.png", MODES[mode])));
    let (title, _) = headless_page(browser, &server.url(page, &query), (W, H * n), &[], Some(&shot));
    let (w, h, rgba) = load_png_rgba(&shot);
    assert_eq!((w, h), (W, H * n), "the screenshot is the window's size");
    let frame = (W * H * 4) as usize;
    let agreements = (0..n as usize)
        .map(|v| {
            let part = &rgba[v * frame..(v + 1) * frame];
            let d = differences(part, kiln);
            let within = d.iter().filter(|&&x| x <= 8).count() as f64 / d.len() as f64;
            let p = [50.0, 90.0, 97.0, 99.0, 100.0].map(|q| percentile(&d, q));
            eprintln!(
                "{page} {} {}: differences p50 {} p90 {} p97 {} p99 {} max {} (/255), {:.2}% within 8",
                MODES[mode],
                variants[v],
                p[0],
                p[1],
                p[2],
                p[3],
                p[4],
                within * 100.0
            );
            Agreement { p, within }
        })
        .collect();
    eprintln!("{page}: {title}");
    (title, agreements)
}

/// The bounds both engines meet, from their measurements (the rest of the pixels are triangle
/// edges that rasterise differently): from RGBM, measured p50 0, p90 1, p97 1, p99 1-2, max 97,
/// 99.93-99.95% within 8/255; from the 8-bit EXT_lightmap, p50 1, p97 2, p99 2, 99.92-99.95%;
/// without the plugin 0.28% within 8.
fn assert_agreement(engine: &str, title: &str, a: &[Agreement]) {
    assert_eq!(title, format!("{engine}: ok rgbm:16:0 ext:16:0 none:0:0"), "16 lightmapped primitives each way");
    assert!(a[0].within >= 0.995 && a[0].p[2] <= 2, "{engine} from RGBM: {:?}, {:.2}% within 8/255", a[0].p, a[0].within * 100.0);
    assert!(a[1].within >= 0.995 && a[1].p[2] <= 3, "{engine} from EXT_lightmap: {:?}, {:.2}% within 8/255", a[1].p, a[1].within * 100.0);
    assert!(a[2].within < 0.05, "{engine} alone draws the bake unlit, yet {:.2}% of pixels agree", a[2].within * 100.0);
}

/// three.js 0.187 with js/kiln-three draws the bake as `kiln render` does, from the RGBM
/// lightmaps (decoded to half floats) and from the 8-bit EXT_lightmap; without the plugin the
/// same page is far off.
#[test]
fn three_js_with_kiln_three_draws_the_bake_as_kiln_render_does() {
    let Some(browser) = crate::web::chromium() else { return };
    if !npm_packages("kiln-three", "three") {
        return;
    }
    let (title, agreements) = compare(browser, "three.html", 0, &VARIANTS);
    assert_agreement("kiln-three", &title, &agreements);
    mixed_lights_stay_off_the_statics(browser, "three.html", "kiln-three");
}

/// With Workshop's lights mixed, their direct light on the static surfaces is in the lightmaps
/// and the lights stay in the scene, for dynamic objects only: the statics must not take them
/// twice (`kiln render` draws the light layers through its light passes).
fn mixed_lights_stay_off_the_statics(browser: &str, page: &str, engine: &str) {
    let (title, a) = compare(browser, page, 1, &["rgbm"]);
    assert_eq!(title, format!("{engine}: ok rgbm:16:0"));
    assert!(a[0].within >= 0.995 && a[0].p[2] <= 2, "{engine}, mixed lights: {:?}, {:.2}% within 8/255", a[0].p, a[0].within * 100.0);
}

/// Babylon.js 9 with js/kiln-babylon likewise.
#[test]
fn babylon_js_with_kiln_babylon_draws_the_bake_as_kiln_render_does() {
    let Some(browser) = crate::web::chromium() else { return };
    if !npm_packages("kiln-babylon", "@babylonjs/core") {
        return;
    }
    let (title, agreements) = compare(browser, "babylon.html", 0, &VARIANTS);
    assert_agreement("kiln-babylon", &title, &agreements);
    mixed_lights_stay_off_the_statics(browser, "babylon.html", "kiln-babylon");
}

/// The line that marks the ```js block after it as the README's three.js example, which
/// [`the_readme_s_three_js_example_runs_as_written`] runs as it stands.
const THREE_PAGE_MARKER: &str = "<!-- kiln-test: three-page -->";

/// The ```js block right after `marker` in `text`; `None` when there is none or it is unclosed.
fn js_block(text: &str, marker: &str) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    let at = lines.iter().position(|l| l.trim() == marker)?;
    if lines.get(at + 1)?.trim() != "```js" {
        return None;
    }
    let body: Vec<&str> = lines[at + 2..].iter().take_while(|l| l.trim() != "```").copied().collect();
    (at + 2 + body.len() < lines.len()).then(|| body.join("\n"))
}

#[test]
fn a_three_page_marker_must_open_a_closed_js_block() {
    let m = THREE_PAGE_MARKER;
    assert_eq!(js_block(&format!("a\n{m}\n```js\nx();\n```\n"), m).as_deref(), Some("x();"));
    assert_eq!(js_block(&format!("{m}\n```sh\nx\n```\n"), m), None);
    assert_eq!(js_block(&format!("{m}\n```js\nx();\n"), m), None);
}

/// README.md's three.js example, exactly as written, as the module of a page served from
/// 127.0.0.1 with an import map for three.js (npm) and kiln-three, next to the porch the
/// README's runnable block bakes (the same command): the page's title reports that the module
/// ran to its end, and its picture is `kiln render`'s with the README's camera and exposure.
#[test]
fn the_readme_s_three_js_example_runs_as_written() {
    let Some(browser) = crate::web::chromium() else { return };
    if !npm_packages("kiln-three", "three") {
        return;
    }
    let readme = std::fs::read_to_string(repo_root().join("README.md")).unwrap();
    let example = js_block(&readme, THREE_PAGE_MARKER).expect("README.md has the three.js example after its marker");
    let dir = scratch("readme-three");
    let glb = dir.join("porch.glb");
    let src = asset("BlenderScenes/Porch.glb");
    // The README's runnable block bakes it so.
    run_ok(&["bake", src.to_str().unwrap(), "-o", glb.to_str().unwrap(), "--quality", "draft", "--texels-per-unit", "10"], &[]);
    std::fs::write(dir.join("readme.js"), &example).unwrap();
    let page = r#"<!doctype html><html><head><meta charset="utf-8"><title>kiln: loading</title>
<style>html, body { margin: 0; background: #000; overflow: hidden } canvas { display: block }</style>
<script src="/js/pages/three-importmap.js"></script></head>
<body><img src="/wait" alt="" style="display: none"><script type="module">
try { await import('/scene/readme.js'); document.title = 'readme: ok'; } catch (e) { document.title = `readme: error ${e?.message ?? e}`; }
fetch('/done').catch(() => {});
</script></body></html>
"#;
    std::fs::write(dir.join("readme.html"), page).unwrap();
    let server = Server::start(dir.clone());
    let shot = dir.join("readme-page.png");
    let url = format!("http://127.0.0.1:{}/scene/readme.html", server.port);
    let (title, _) = headless_page(browser, &url, (640, 480), &[], Some(&shot));
    assert_eq!(title, "readme: ok");
    let kiln_png = dir.join("kiln.png");
    let view = ["--size", "640x480", "--eye", "3.2,2.4,4", "--target", "0,0.7,-0.2", "--fov-y", "50", "--near", "0.01"];
    let look = ["--exposure", "-10.8", "--tonemap", "neutral", "--background", "0,0,0"];
    run_ok(&[&["render", glb.to_str().unwrap(), "-o", kiln_png.to_str().unwrap()][..], &view, &look].concat(), &[]);
    let ((w, h, page_rgba), (_, _, kiln_rgba)) = (load_png_rgba(&shot), load_png_rgba(&kiln_png));
    assert_eq!((w, h), (640, 480));
    let d = differences(&page_rgba, &kiln_rgba);
    let within = d.iter().filter(|&&x| x <= 8).count() as f64 / d.len() as f64;
    eprintln!(
        "README example: p50 {} p97 {} p99 {}, {:.2}% within 8/255",
        percentile(&d, 50.0),
        percentile(&d, 97.0),
        percentile(&d, 99.0),
        within * 100.0
    );
    assert!(within >= 0.97, "the README's page against kiln render: {:.2}% within 8/255", within * 100.0);
}

/// Workshop's bake (every light baked) with `edit` applied to its JSON and binary chunks,
/// written as `NAME.glb` in the scratch folder (the pages open `/scene/NAME.glb`).
fn edited_workshop(name: &str, edit: impl FnOnce(&mut serde_json::Value, &mut Vec<u8>)) {
    bake_and_render(0);
    let dir = scratch_dir();
    let (mut json, mut bin) = kiln_testkit::gltf::split_glb(&std::fs::read(dir.join("workshop-baked.glb")).unwrap());
    edit(&mut json, &mut bin);
    std::fs::write(dir.join(format!("{name}.glb")), kiln_testkit::gltf::glb(&json, &bin)).unwrap();
}

/// Opens `page` on the scratch folder's `NAME.glb` through the plugin from KILN_lightmaps:
/// (title, the console errors the plugin logged, the frame's agreement with kiln's render, the
/// share of its pixels that are not black).
fn open_edited(browser: &str, page: &str, name: &str) -> (String, String, Agreement, f64) {
    let server = Server::start(scratch_dir().clone());
    let query = format!("glb=/scene/{name}.glb&size={W}x{H}&eye={EYE}&target={TARGET}&fov={FOV}&near={NEAR}&ev={EV}&variants=rgbm");
    let shot = scratch_dir().join(page.replace(".html", &format!("-{name}.png")));
    let (title, dom) = headless_page(browser, &server.url(page, &query), (W, H), &[], Some(&shot));
    let errors = dom.split("data-errors=\"").nth(1).and_then(|e| e.split('"').next()).unwrap_or("").to_string();
    let rgba = load_png_rgba(&shot).2;
    let lit = rgba.chunks(4).filter(|p| p[..3].iter().any(|&c| c > 10)).count() as f64 / (W * H) as f64;
    let d = differences(&rgba, bake_and_render(0));
    let within = d.iter().filter(|&&x| x <= 8).count() as f64 / d.len() as f64;
    (title, errors, Agreement { p: [50.0, 90.0, 97.0, 99.0, 100.0].map(|q| percentile(&d, q)), within }, lit)
}

/// The plugins' bad input: a `KILN_lightmaps` of another version is refused with a console
/// error that names it, and the file draws from its `EXT_lightmap` as before (every
/// lightmapped primitive, the same picture); a lightmap page whose PNG is corrupt leaves the
/// materials on it without a lightmap, with a console error naming the page, and the page
/// still draws the rest.
#[test]
fn the_plugins_refuse_another_version_and_a_corrupt_page_and_draw_the_rest() {
    let Some(browser) = crate::web::chromium() else { return };
    edited_workshop("version-2", |json, _| json["extensions"]["KILN_lightmaps"]["version"] = 2.into());
    edited_workshop("corrupt-page", |json, bin| {
        let image = json["extensions"]["KILN_lightmaps"]["layers"][0]["images"][0].as_u64().unwrap() as usize;
        let view = &json["bufferViews"][json["images"][image]["bufferView"].as_u64().unwrap() as usize];
        let (at, len) = (view["byteOffset"].as_u64().unwrap_or(0) as usize, view["byteLength"].as_u64().unwrap() as usize);
        // Past the signature and IHDR, the PNG's chunks are garbage.
        bin[at + 33..at + len].fill(0xab);
    });
    for (page, engine, dependency) in [("three.html", "kiln-three", "three"), ("babylon.html", "kiln-babylon", "@babylonjs/core")] {
        if !npm_packages(engine, dependency) {
            continue;
        }
        let (title, errors, a, _) = open_edited(browser, page, "version-2");
        assert_eq!(title, format!("{engine}: ok rgbm:16:1"), "{errors}");
        assert!(errors.contains("KILN_lightmaps version 2 is not one this plugin reads"), "{errors}");
        assert!(a.within >= 0.995, "{engine}, version 2, drawn from EXT_lightmap: {:?}, {:.2}% within 8/255", a.p, a.within * 100.0);
        let (title, errors, a, lit_pixels) = open_edited(browser, page, "corrupt-page");
        let lit: usize = title
            .strip_prefix(&format!("{engine}: ok rgbm:"))
            .and_then(|t| t.strip_suffix(":1"))
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{title}: {errors}"));
        assert!(lit < 16, "{title}: the corrupt page's surfaces still have a lightmap");
        assert!(errors.contains("lightmap page 0 does not decode"), "{errors}");
        // The surfaces of page 0 (Workshop has one) go without baked light, yet the page
        // draws: the emissive panel and the rest glow on a black frame.
        assert!(a.within < 0.97, "{engine}: the corrupt page changed nothing: {:.2}% within 8/255", a.within * 100.0);
        assert!(lit_pixels > 0.005, "{engine}: the page with a corrupt lightmap drew nothing ({:.2}% of pixels lit)", lit_pixels * 100.0);
        eprintln!(
            "{engine}: corrupt page 0: {lit} of 16 primitives lightmapped, {:.2}% of pixels lit, {:.2}% within 8/255 of kiln render",
            lit_pixels * 100.0,
            a.within * 100.0
        );
    }
}
