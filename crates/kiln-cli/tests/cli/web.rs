//! `kiln web` in a real browser: headless Chromium (SwiftShader's WebGL1) opens the page from
//! file://, says `kiln: ready`, and its first frame matches `kiln render` of the same baked
//! file, camera, size and exposure away from geometric and colour edges.

use crate::common::{run_ok, scratch, GltfBuilder};
use glam::Vec3;
use kiln_testkit::{cast_camera, dilate, load_png_rgba, OracleCamera, RayScene};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::Command;

pub(crate) const W: u32 = 320;
pub(crate) const H: u32 = 240;
pub(crate) const CAMERA: [&str; 8] = ["--eye", "4,3.5,5", "--target", "0,0.4,0", "--fov-y", "50", "--near", "0.05"];

pub(crate) fn chromium() -> Option<&'static str> {
    for name in ["chromium", "chromium-browser"] {
        if Command::new("sh").args(["-c", &format!("command -v {name}")]).output().is_ok_and(|o| o.status.success()) {
            return Some(name);
        }
    }
    assert!(std::env::var_os("CI").is_none(), "chromium is missing in CI (.ci/run installs the Debian package chromium)");
    eprintln!("skipping: chromium is not installed (apt-get install chromium)");
    None
}

/// A 64x64 texture of soft stripes (sRGB), so filtering differences stay small.
fn write_texture(dir: &Path) {
    let img = image::RgbaImage::from_fn(64, 64, |x, y| {
        let t = ((x as f32 / 64.0 * std::f32::consts::TAU * 2.0).sin() * 0.5 + 0.5) * 0.6 + 0.3;
        image::Rgba([(230.0 * t) as u8, (200.0 - y as f32) as u8, (120.0 + 100.0 * (1.0 - t)) as u8, 255])
    });
    img.save(dir.join("stripes.png")).unwrap();
    // Soft bumps for the normal map (linear data, xyz * 0.5 + 0.5).
    let bumps = image::RgbaImage::from_fn(64, 64, |x, y| {
        let (a, b) = (x as f32 / 64.0 * std::f32::consts::TAU * 2.0, y as f32 / 64.0 * std::f32::consts::TAU);
        let n = Vec3::new(0.35 * a.cos(), 0.35 * b.sin(), 1.0).normalize() * 0.5 + Vec3::splat(0.5);
        image::Rgba([(n.x * 255.0) as u8, (n.y * 255.0) as u8, (n.z * 255.0) as u8, 255])
    });
    bumps.save(dir.join("bumps.png")).unwrap();
}

/// A floor, a textured box, a baked light and a mixed one (two lightmap layers in the base
/// pass), baked quickly; without `lit_for_characters` under a sky as well, with it also a
/// dynamic light, a small box of the world's own clip, and the world-space maps that light
/// dynamic geometry; with `probes` also light probes a metre apart.
pub(crate) fn baked_scene(dir: &Path, lit_for_characters: bool, probes: bool) -> PathBuf {
    write_texture(dir);
    let mut g = GltfBuilder::default();
    g.push("images", json!({"uri": "stripes.png"}));
    g.push("samplers", json!({"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}));
    g.push("textures", json!({"source": 0, "sampler": 0}));
    let grey = g.push("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0}}));
    // With characters, the textured material is normal-mapped and part metal too (the stripes'
    // B and G as metal and roughness): the moving box shows both under the light model per
    // pixel (baked surfaces take their maps' light, diffuse only, as kiln does).
    let textured = if lit_for_characters {
        g.push("images", json!({"uri": "bumps.png"}));
        g.push("textures", json!({"source": 1, "sampler": 0}));
        g.push(
            "materials",
            json!({
                "pbrMetallicRoughness": {
                    "baseColorTexture": {"index": 0}, "metallicFactor": 0.8, "roughnessFactor": 0.7,
                    "metallicRoughnessTexture": {"index": 0}
                },
                "normalTexture": {"index": 1}
            }),
        )
    } else {
        g.push("materials", json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}}))
    };
    let quad = |g: &mut GltfBuilder, p: &[f32], n: [f32; 3], m: usize| {
        let pos = g.floats(p, 3);
        let nrm = g.floats(&n.repeat(4), 3);
        let uv = g.floats(&[0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0], 2);
        let idx = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
        json!({"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}, "indices": idx, "material": m})
    };
    let floor = quad(&mut g, &[-3.0, 0.0, -3.0, -3.0, 0.0, 3.0, 3.0, 0.0, 3.0, 3.0, 0.0, -3.0], [0.0, 1.0, 0.0], grey);
    let mesh = g.push("meshes", json!({"primitives": [floor]}));
    g.push("nodes", json!({"mesh": mesh}));
    let (l, h) = (0.5f32, 1.0f32);
    let faces: [([f32; 12], [f32; 3]); 5] = [
        ([-l, h, -l, -l, h, l, l, h, l, l, h, -l], [0.0, 1.0, 0.0]),
        ([-l, 0.0, l, l, 0.0, l, l, h, l, -l, h, l], [0.0, 0.0, 1.0]),
        ([l, 0.0, -l, -l, 0.0, -l, -l, h, -l, l, h, -l], [0.0, 0.0, -1.0]),
        ([l, 0.0, l, l, 0.0, -l, l, h, -l, l, h, l], [1.0, 0.0, 0.0]),
        ([-l, 0.0, -l, -l, 0.0, l, -l, h, l, -l, h, -l], [-1.0, 0.0, 0.0]),
    ];
    let prims: Vec<_> = faces.iter().map(|(p, n)| quad(&mut g, p, *n, textured)).collect();
    let boxm = g.push("meshes", json!({"primitives": prims}));
    g.push("nodes", json!({"mesh": boxm, "translation": [0.3, 0.0, -0.2]}));
    g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    let mut lights = vec![
        json!({"type": "point", "intensity": 12.0, "color": [1.0, 0.9, 0.8], "extras": {"light_mode": "baked"}}),
        json!({"type": "point", "intensity": 8.0, "color": [0.7, 0.8, 1.0], "extras": {"light_mode": "mixed"}}),
    ];
    g.push("nodes", json!({"translation": [-1.5, 2.5, 1.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}));
    g.push("nodes", json!({"translation": [2.0, 2.0, -1.5], "extensions": {"KHR_lights_punctual": {"light": 1}}}));
    if lit_for_characters {
        // A small box that moves (linear translation) and turns (cubic-spline rotation): dynamic
        // geometry of the world's own clip, lit by the world-space maps and casting volumes.
        let mover = g.push("nodes", json!({"mesh": boxm, "translation": [-1.2, 0.0, 1.2], "scale": [0.4, 0.4, 0.4]}));
        let times = g.floats(&[0.0, 1.0, 2.0], 1);
        g.json["accessors"][times]["min"] = json!([0.0]);
        g.json["accessors"][times]["max"] = json!([2.0]);
        let moves = g.floats(&[-1.2, 0.0, 1.2, -0.5, 0.0, 1.6, -1.2, 0.0, 1.2], 3);
        let (s, c) = (0.6f32.sin(), 0.6f32.cos());
        #[rustfmt::skip]
        let turns = g.floats(&[
            0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 1.0,  0.0, 0.8, 0.0, 0.0,
            0.0, 0.3, 0.0, 0.0,  0.0, s, 0.0, c,      0.0, -0.3, 0.0, 0.0,
            0.0, -0.8, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,  0.0, 0.0, 0.0, 0.0,
        ], 4);
        g.push(
            "animations",
            json!({
                "samplers": [
                    {"input": times, "output": moves, "interpolation": "LINEAR"},
                    {"input": times, "output": turns, "interpolation": "CUBICSPLINE"}
                ],
                "channels": [
                    {"sampler": 0, "target": {"node": mover, "path": "translation"}},
                    {"sampler": 1, "target": {"node": mover, "path": "rotation"}}
                ]
            }),
        );
        lights.push(json!({"type": "point", "intensity": 6.0, "color": [1.0, 0.6, 0.4], "extras": {"light_mode": "dynamic"}}));
        g.push("nodes", json!({"translation": [-2.0, 2.2, -1.5], "extensions": {"KHR_lights_punctual": {"light": 2}}}));
    }
    g.json["extensions"] = json!({"KHR_lights_punctual": {"lights": lights}});
    let src = g.write(dir, "scene");
    let out = dir.join("scene.baked.glb");
    let mut quick = vec!["--texels-per-unit", "8", "--samples", "16", "--area-samples", "8", "--bounces", "1"];
    if !lit_for_characters {
        // A sky the frame shows beyond the floor's edge: the page draws it as kiln render does.
        quick.extend(["--no-world-maps", "--sky-gradient", "0.06,0.07,0.08:0.02,0.04,0.1"]);
    }
    quick.extend(["--probe-spacing", if probes { "1" } else { "off" }]);
    // The part-metal material's stripes reach roughness below 0.5, where a bake captures a
    // reflection probe by default: these frames are about the other features (the page's
    // reflections have their own test, reflections_page.rs).
    quick.extend(["--reflection-probes", "off"]);
    run_ok(&[&["bake", src.to_str().unwrap(), "-o", out.to_str().unwrap()][..], &quick[..]].concat(), &[]);
    out
}

/// The EV `kiln: exposure: auto picked EV ...` reports.
pub(crate) fn picked_ev(stderr: &[u8]) -> String {
    let s = String::from_utf8_lossy(stderr);
    let line = s.lines().find(|l| l.contains("auto picked EV")).unwrap_or_else(|| panic!("no exposure line in:\n{s}"));
    line.split_whitespace().nth(5).unwrap().to_string()
}

/// Opens the page headless at `query` (with `extra` flags); returns (document.title, the
/// screenshot's RGBA).
fn screenshot(browser: &str, page: &Path, query: &str, shot: &Path, extra: &[&str]) -> (String, Vec<u8>) {
    let (title, _, rgba) = screenshot_dom(browser, page, query, shot, extra);
    (title, rgba)
}

/// As [`screenshot`], with the page's DOM after its last frame.
pub(crate) fn screenshot_dom(browser: &str, page: &Path, query: &str, shot: &Path, extra: &[&str]) -> (String, String, Vec<u8>) {
    let url = format!("file://{}{query}", page.display());
    let (title, dom) = crate::common::headless_page(browser, &url, (W, H), extra, Some(shot));
    let (w, h, rgba) = load_png_rgba(shot);
    assert_eq!((w, h), (W, H), "the screenshot is the window's size");
    (title, dom, rgba)
}

/// A `data-NAME` attribute the page sets on `<body>` after each frame.
pub(crate) fn body_data(dom: &str, name: &str) -> String {
    let key = format!("data-{name}=\"");
    let at = dom.find(&key).unwrap_or_else(|| panic!("the page set no data-{name}")) + key.len();
    dom[at..].split('"').next().unwrap().to_string()
}

/// The camera after kiln view's keys, as the page's `key()` moves it: (eye, target).
fn after_keys(eye: Vec3, target: Vec3, keys: &[&str]) -> (Vec3, Vec3) {
    let o = eye - target;
    let (mut target, mut dist) = (target, o.length());
    let (mut yaw, mut pitch) = (o.x.atan2(o.z), (o.y / o.length()).asin());
    for k in keys {
        let fly = dist * 0.05;
        let (sy, cy) = yaw.sin_cos();
        match *k {
            "ArrowLeft" => yaw -= 0.08,
            "ArrowRight" => yaw += 0.08,
            "ArrowUp" => pitch = (pitch + 0.08).min(1.5),
            "ArrowDown" => pitch = (pitch - 0.08).max(-1.5),
            "w" => dist = (dist * 0.92).max(1e-3),
            "s" => dist *= 1.08,
            "a" => target -= Vec3::new(cy, 0.0, -sy) * fly,
            "d" => target += Vec3::new(cy, 0.0, -sy) * fly,
            "q" => target.y -= fly,
            "e" => target.y += fly,
            other => panic!("not a camera key: {other}"),
        }
    }
    let dir = Vec3::new(yaw.sin() * pitch.cos(), pitch.sin(), yaw.cos() * pitch.cos());
    (target + dir * dist, target)
}

fn xyz(v: Vec3) -> String {
    format!("{},{},{}", v.x, v.y, v.z)
}

/// Pixels next to a strong colour change in `rgba` (texture and shadow edges).
fn colour_edges(rgba: &[u8]) -> Vec<bool> {
    let px = |x: u32, y: u32| &rgba[((y * W + x) * 4) as usize..][..3];
    let mut mask = vec![false; (W * H) as usize];
    for y in 0..H {
        for x in 0..W {
            let here = px(x, y);
            let neighbours = [(x.saturating_sub(1), y), ((x + 1).min(W - 1), y), (x, y.saturating_sub(1)), (x, (y + 1).min(H - 1))];
            mask[(y * W + x) as usize] = neighbours.iter().any(|&(nx, ny)| {
                let there = px(nx, ny);
                (0..3).any(|c| (here[c] as i32 - there[c] as i32).abs() > 24)
            });
        }
    }
    mask
}

/// Opens `page` headless and checks its title; returns its screenshot.
pub(crate) fn ready_page(browser: &str, page: &Path, query: &str, shot: &Path) -> Vec<u8> {
    let (title, rgba) = screenshot(browser, page, query, shot, &[]);
    assert_eq!(title, "kiln: ready", "the page's title after its first frame ({query})");
    rgba
}

/// The largest channel difference at pixel `i`.
fn diff(a: &[u8], b: &[u8], i: usize) -> i32 {
    (0..3).map(|c| (a[i * 4 + c] as i32 - b[i * 4 + c] as i32).abs()).max().unwrap()
}

/// Compares the page with kiln render's frame off geometric edges (of `scene` as posed) and
/// colour edges (of `want`); asserts at least 98% within 8/255. Returns the edge mask.
pub(crate) fn assert_matches(what: &str, page: &[u8], want: &[u8], scene: &kiln_scene::Scene, camera: &OracleCamera) -> Vec<bool> {
    let oracle = cast_camera(&RayScene::new(scene), camera);
    let geometric = dilate(&oracle.edge_mask(), W, H, 1);
    let colour = dilate(&colour_edges(want), W, H, 1);
    let (mut compared, mut covered, mut close, mut worst) = (0usize, 0usize, 0usize, 0i32);
    let mut edges = vec![false; (W * H) as usize];
    for i in 0..(W * H) as usize {
        if geometric[i] || colour[i] {
            edges[i] = true;
            continue;
        }
        let d = diff(page, want, i);
        compared += 1;
        covered += oracle.hits[i].is_some() as usize;
        close += (d <= 8) as usize;
        worst = worst.max(d);
    }
    let fraction = close as f64 / compared as f64;
    eprintln!("web, {what}: {close}/{compared} pixels off edges within 8/255 of kiln render ({:.3}%), worst {worst}/255", fraction * 100.0);
    assert!(compared as f64 > 0.8 * (W * H) as f64, "{what}: the edge masks left only {compared} pixels");
    assert!(covered as f64 > 0.3 * compared as f64, "{what}: only {covered} compared pixels show the scene");
    assert!(fraction >= 0.98, "{what}: only {:.3}% of the pixels off edges are within 8/255 of kiln render", fraction * 100.0);
    edges
}

/// Where kiln render's `want` differs from `without` (what one feature adds to the frame),
/// off `edges`, the page agrees with `want` on at least 95% of the pixels, and there are at
/// least `min` such pixels.
pub(crate) fn assert_feature(what: &str, page: &[u8], want: &[u8], without: &[u8], edges: &[bool], min: usize) {
    let pixels: Vec<usize> = (0..(W * H) as usize).filter(|&i| !edges[i] && diff(want, without, i) > 8).collect();
    let close = pixels.iter().filter(|&&i| diff(page, want, i) <= 8).count();
    eprintln!("web, {what}: {close}/{} of the pixels it changes within 8/255", pixels.len());
    assert!(pixels.len() >= min, "{what} changes only {} pixels of kiln render's frame", pixels.len());
    assert!(close as f64 >= 0.95 * pixels.len() as f64, "{what}: the page agrees on only {close} of its {} pixels", pixels.len());
}

pub(crate) fn oracle_camera() -> OracleCamera {
    OracleCamera {
        eye: Vec3::new(4.0, 3.5, 5.0),
        target: Vec3::new(0.0, 0.4, 0.0),
        up: Vec3::Y,
        fov_y: 50f32.to_radians(),
        near: 0.05,
        width: W,
        height: H,
    }
}

#[test]
fn the_page_draws_kiln_renders_frame_in_headless_chromium() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("web");
    let file = baked_scene(&dir, false, false);
    let size = format!("{W}x{H}");
    let reference = dir.join("render.png");
    let rendered =
        run_ok(&[&["render", file.to_str().unwrap(), "-o", reference.to_str().unwrap(), "--size", &size][..], &CAMERA[..]].concat(), &[]);
    let site = dir.join("site");
    let web = run_ok(&[&["web", file.to_str().unwrap(), "-o", site.to_str().unwrap(), "--size", &size][..], &CAMERA[..]].concat(), &[]);
    assert_eq!(picked_ev(&web.stderr), picked_ev(&rendered.stderr), "kiln web meters the exposure kiln render picks");
    for f in ["index.html", "data.js"] {
        assert!(site.join(f).is_file(), "kiln web wrote {f}");
    }
    // The renderer is an ES module inside the page, not a file a file:// page could not load.
    let html = std::fs::read_to_string(site.join("index.html")).unwrap();
    assert!(html.contains("<script type=\"module\">") && html.contains("function program("), "kiln.js is not inlined as a module");
    assert!(!site.join("kiln.js").exists(), "no separate kiln.js");
    let index = site.join("index.html");
    let ev: f32 = picked_ev(&web.stderr).parse().unwrap();
    let (_, _, want) = load_png_rgba(&reference);
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();

    // The first frame (?frames=1) is kiln render's, at the EV kiln web embedded.
    let first = ready_page(browser, &index, "?hud=0&frames=1", &dir.join("page-first.png"));
    assert_matches("lightmaps, first frame", &first, &want, &scene, &oracle_camera());
    // Two seconds on (?frames=120, each 1/60 s on the page's own clock) the page has metered
    // eight times and adapted, metering as kiln render does: it stays at kiln render's EV.
    let page = ready_page(browser, &index, "?hud=0&frames=120", &dir.join("page.png"));
    assert_matches("lightmaps, adapted", &page, &want, &scene, &oracle_camera());

    // Fly keys (kiln view's) move the camera: the first frame after them is kiln render's from
    // there at the embedded EV; adaptation then moves to the EV kiln render meters there.
    let keys = ["w", "w", "w", "w", "w", "w", "w", "w", "w", "w", "a", "q", "ArrowLeft", "ArrowUp", "ArrowUp", "d", "s"];
    let (eye, target) = after_keys(Vec3::new(4.0, 3.5, 5.0), Vec3::new(0.0, 0.4, 0.0), &keys);
    let moved = ["--eye", &xyz(eye), "--target", &xyz(target), "--fov-y", "50", "--near", "0.05", "--size", &size];
    let render_at = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let o = run_ok(&[&["render", file.to_str().unwrap(), "-o", out.to_str().unwrap()][..], &moved[..], extra].concat(), &[]);
        (load_png_rgba(&out).2, o)
    };
    let (want_first, _) = render_at("render-moved-first.png", &["--exposure", &ev.to_string()]);
    let (want_adapted, moved_render) = render_at("render-moved.png", &[]);
    let moved_ev: f32 = picked_ev(&moved_render.stderr).parse().unwrap();
    eprintln!("web, fly keys: kiln render meters EV {moved_ev} there, {ev} at the first camera");
    let moved_camera = OracleCamera { eye, target, ..oracle_camera() };
    let query = format!("?hud=0&keys={}", keys.join(","));
    let page = ready_page(browser, &index, &format!("{query}&frames=1"), &dir.join("page-moved-first.png"));
    let edges = assert_matches("fly keys, first frame", &page, &want_first, &scene, &moved_camera);
    assert_feature("fly keys, first frame at the embedded EV", &page, &want_first, &want_adapted, &edges, 2000);
    let page = ready_page(browser, &index, &format!("{query}&frames=180"), &dir.join("page-moved.png"));
    let edges = assert_matches("fly keys, adapted for 3 s", &page, &want_adapted, &scene, &moved_camera);
    assert_feature("fly keys, the adapted EV", &page, &want_adapted, &want_first, &edges, 2000);
}

/// A Blender file's normal maps under baked light (direction pages and soft direction pages,
/// with Cycles' bump shadowing term: NormalWall, baked with one draft bounce to keep the bake
/// short): the page draws kiln render's frame, term and soft pages included (where either
/// changes kiln render's frame, against the same file read as plain glTF or without its soft
/// direction pages, the page agrees).
#[test]
fn the_page_draws_a_blender_files_bump_shadowed_normal_maps_as_kiln_render_does() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("web-normal-wall");
    let file = dir.join("NormalWall.baked.glb");
    let bake = ["--bounces", "1", "--quality", "draft"];
    run_ok(&[&["bake", asset("BlenderScenes/NormalWall.glb").to_str().unwrap(), "-o", file.to_str().unwrap()][..], &bake].concat(), &[]);
    // The same bake without its soft direction pages (the soft light turned as if even).
    let (mut json, bin) = kiln_testkit::gltf::split_glb(&std::fs::read(&file).unwrap());
    let soft = json["extensions"]["KILN_lightmaps"]["directional"].as_object_mut().unwrap().remove("soft");
    assert!(soft.is_some(), "the bake wrote soft direction pages");
    let even_file = dir.join("NormalWall.even.glb");
    std::fs::write(&even_file, kiln_testkit::gltf::glb(&json, &bin)).unwrap();
    let size = format!("{W}x{H}");
    let camera = ["--eye", "0,1.3,3.2", "--target", "0,1,-0.5", "--fov-y", "50", "--near", "0.05", "--size", &size];
    let render = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let run = run_ok(&[&["render", file.to_str().unwrap(), "-o", out.to_str().unwrap()][..], &camera[..], extra].concat(), &[]);
        (load_png_rgba(&out).2, run.stderr)
    };
    let (want, stderr) = render("render.png", &[]);
    // The same file read as plain glTF (no term), at the same exposure.
    let (without, _) = render("render-gltf.png", &["--units", "gltf", "--exposure", &picked_ev(&stderr)]);
    let even_out = dir.join("render-even.png");
    let ev = picked_ev(&stderr);
    run_ok(&[&["render", even_file.to_str().unwrap(), "-o", even_out.to_str().unwrap(), "--exposure", &ev][..], &camera[..]].concat(), &[]);
    let even = load_png_rgba(&even_out).2;
    let site = dir.join("site");
    run_ok(&[&["web", file.to_str().unwrap(), "-o", site.to_str().unwrap()][..], &camera[..]].concat(), &[]);
    let page = ready_page(browser, &site.join("index.html"), "?hud=0&frames=1", &dir.join("page.png"));
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let cam = OracleCamera { eye: Vec3::new(0.0, 1.3, 3.2), target: Vec3::new(0.0, 1.0, -0.5), ..oracle_camera() };
    let edges = assert_matches("bump-shadowed normal maps", &page, &want, &scene, &cam);
    assert_feature("the bump shadowing term", &page, &want, &without, &edges, 500);
    assert_feature("the soft direction pages", &page, &want, &even, &edges, 300);
}

/// A test asset under assets/models (the rest of `rel` may carry --add's placement).
pub(crate) fn asset(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models").join(rel)
}

/// The character, placed and timed as `--add` and `--time` place it.
const MAN: &str = "CesiumMan/CesiumMan.glb@1.2,0,1.0,30";

/// What the page and kiln render draw the character frames with: the page's size, 0.6 s into
/// the looping clips, a fixed exposure, CesiumMan at [`MAN`], from [`CAMERA`].
fn character_flags() -> Vec<String> {
    let (size, man) = (format!("{W}x{H}"), asset(MAN));
    let flags = ["--size", &size, "--time", "0.6", "--loop", "--exposure", "-0.4", "--add", man.to_str().unwrap()];
    flags.iter().chain(&CAMERA).map(|f| f.to_string()).collect()
}

/// The baked world with its clip and CesiumMan appended, posed at `time` (looping), skinned
/// into plain meshes for the ray-cast edge oracle.
fn posed_world(file: &Path, time: f32) -> kiln_scene::Scene {
    let mut scene = kiln_scene::load(file, &Default::default()).unwrap();
    // --time plays the world's own clip too.
    kiln_anim::apply_animation(&mut scene, 0, time, kiln_anim::TimeMode::Loop);
    let man = kiln_scene::load(asset("CesiumMan/CesiumMan.glb"), &Default::default()).unwrap();
    let placement = glam::Mat4::from_translation(Vec3::new(1.2, 0.0, 1.0)) * glam::Mat4::from_rotation_y(30f32.to_radians());
    let offsets = scene.append(man, placement, "CesiumMan");
    kiln_anim::apply_animation(&mut scene, offsets.animations, time, kiln_anim::TimeMode::Loop);
    kiln_anim::skinned_snapshot(&scene)
}

#[test]
fn a_running_character_and_a_moving_box_cast_volumes_over_mixed_and_dynamic_light_as_in_kiln_render() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("web-character");
    let file = baked_scene(&dir, true, false);
    let f = file.to_str().unwrap();
    let size = format!("{W}x{H}");
    let man = asset(MAN);
    let add = ["--add", man.to_str().unwrap(), "--loop"];
    let render = |name: &str, extra: &[&str]| -> (Vec<u8>, std::process::Output) {
        let out = dir.join(name);
        let o = run_ok(&[&["render", f, "-o", out.to_str().unwrap(), "--size", &size][..], &CAMERA[..], extra].concat(), &[]);
        (load_png_rgba(&out).2, o)
    };
    let (want, rendered) = render("render.png", &[&add[..], &["--time", "0.6"][..]].concat());
    let ev = picked_ev(&rendered.stderr);
    let site = dir.join("site");
    let web =
        run_ok(&[&["web", f, "-o", site.to_str().unwrap(), "--size", &size, "--time", "0.6"][..], &CAMERA[..], &add[..]].concat(), &[]);
    assert_eq!(picked_ev(&web.stderr), ev, "kiln web meters the exposure kiln render picks");
    let index = site.join("index.html");

    // The first frame, held: the character as --time poses it.
    let page = ready_page(browser, &index, "?hud=0&paused=1&frames=1", &dir.join("page.png"));
    let edges = assert_matches("character, first frame", &page, &want, &posed_world(&file, 0.6), &oracle_camera());
    let (no_shadows, _) = render("no-shadows.png", &[&add[..], &["--time", "0.6", "--exposure", &ev, "--shadows", "off"][..]].concat());
    assert_feature("shadow volumes", &page, &want, &no_shadows, &edges, 200);
    let (no_man, _) = render("no-character.png", &["--time", "0.6", "--loop", "--exposure", &ev]);
    assert_feature("the character and its shadows", &page, &want, &no_man, &edges, 500);

    // 1.7 s later the page has played the clip on and wrapped past its end (2 s long) to 0.3.
    let later = ready_page(browser, &index, "?hud=0&paused=1&seek=1.7&frames=1", &dir.join("page-later.png"));
    let (want_later, _) = render("render-later.png", &[&add[..], &["--time", "2.3", "--exposure", &ev][..]].concat());
    let edges = assert_matches("character, 1.7 s on", &later, &want_later, &posed_world(&file, 2.3), &oracle_camera());
    assert_feature("the pose the page played to", &later, &want_later, &want, &edges, 200);
}

#[test]
fn the_page_lights_the_character_from_the_probes_as_kiln_render_does() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("web-probes");
    let file = baked_scene(&dir, true, true);
    let f = file.to_str().unwrap();
    // Probes are the default where the file has them, in kiln render and on the page alike.
    // A smooth white sphere beside the character shows the probes' light where no texture's
    // colour edges hide it (the striped mover's light from the probes near the floor is
    // close to the world maps').
    let mut flags = character_flags();
    flags.extend(["--add".to_string(), format!("{}@2.2,0.35,2.4", asset("BlenderScenes/WhiteSphere.glb").display())]);
    let common: Vec<&str> = flags.iter().map(String::as_str).collect();
    let render = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        run_ok(&[&["render", f, "-o", out.to_str().unwrap()][..], &common[..], extra].concat(), &[]);
        load_png_rgba(&out).2
    };
    let want = render("render.png", &[]);
    let world = render("render-world.png", &["--dynamic-lighting", "world"]);
    let site = dir.join("site");
    run_ok(&[&["web", f, "-o", site.to_str().unwrap()][..], &common[..]].concat(), &[]);
    let index = site.join("index.html");
    let posed = posed_world(&file, 0.6);
    let (title, dom, page) = screenshot_dom(browser, &index, "?hud=0&paused=1", &dir.join("page.png"), &[]);
    assert_eq!(title, "kiln: ready");
    assert_eq!(body_data(&dom, "mode"), "final probes on", "the page starts on the probes");
    let edges = assert_matches("probes", &page, &want, &posed, &oracle_camera());
    // Not vacuous: the probes light the character and the moving box unlike the world maps.
    assert_feature("the probes' light", &page, &want, &world, &edges, 80);
    // L goes on from the probes to the world maps, as kiln view's key does.
    let (_, page) = screenshot(browser, &index, "?hud=0&paused=1&keys=l", &dir.join("page-l.png"), &[]);
    assert_matches("probes, then L", &page, &world, &posed, &oracle_camera());
}

#[test]
fn the_lighting_view_and_shadow_keys_switch_to_kiln_renders_frames() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("web-modes");
    let file = baked_scene(&dir, true, false);
    let f = file.to_str().unwrap();
    // One page (world-directional, shadows on); its keys pick the plans kiln web made for the
    // other modes, through the same handler a key press runs (?keys=...). A fixed exposure
    // does not adapt, so each frame is kiln render's with the same flags.
    let flags = character_flags();
    let common: Vec<&str> = flags.iter().map(String::as_str).collect();
    let site = dir.join("site");
    run_ok(&[&["web", f, "-o", site.to_str().unwrap()][..], &common[..]].concat(), &[]);
    let index = site.join("index.html");
    let posed = posed_world(&file, 0.6);
    // L cycles world-directional, vertex, pixel, world (kiln view's order); H turns shadows
    // off; V cycles the views.
    let cases: [(&str, &str, &[&str]); 8] = [
        ("l", "--dynamic-lighting vertex", &["--dynamic-lighting", "vertex"]),
        ("l,l,h", "--dynamic-lighting pixel --shadows off", &["--dynamic-lighting", "pixel", "--shadows", "off"]),
        ("l,l,l", "--dynamic-lighting world", &["--dynamic-lighting", "world"]),
        ("v", "--view albedo", &["--view", "albedo"]),
        ("v,v", "--view normals", &["--view", "normals"]),
        ("v,v,v", "--view lightmap", &["--view", "lightmap"]),
        ("v,v,v,v", "--view diffuse-light", &["--view", "diffuse-light"]),
        ("v,v,v,v,v", "--view shadow-mask --light 0", &["--view", "shadow-mask", "--light", "0"]),
    ];
    for (i, (keys, what, flags)) in cases.iter().enumerate() {
        let want = dir.join(format!("render-{i}.png"));
        run_ok(&[&["render", f, "-o", want.to_str().unwrap()][..], &common[..], flags].concat(), &[]);
        let (title, dom, page) =
            screenshot_dom(browser, &index, &format!("?hud=0&paused=1&keys={keys}"), &dir.join(format!("page-{i}.png")), &[]);
        assert_eq!(title, "kiln: ready", "keys {keys}");
        eprintln!("web, keys {keys}: mode {}", body_data(&dom, "mode"));
        assert_matches(&format!("keys {keys} against {what}"), &page, &load_png_rgba(&want).2, &posed, &oracle_camera());
    }
    // Without a stencil the page says so instead of drawing shadows wrong (?stencil=0 makes
    // the accumulation target without one, so the page's own check meets it).
    let (title, _) = screenshot(browser, &index, "?hud=0&paused=1&stencil=0", &dir.join("page-no-stencil.png"), &[]);
    assert!(title.starts_with("kiln: error: no stencil: the accumulation target"), "title {title:?}");
    // The same page with shadows off (H) needs none and draws.
    let (title, _) = screenshot(browser, &index, "?hud=0&paused=1&stencil=0&keys=h", &dir.join("page-no-stencil-h.png"), &[]);
    assert_eq!(title, "kiln: ready", "shadows off need no stencil");
}

#[test]
fn the_page_says_why_it_cannot_draw() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("web-error");
    let site = dir.join("site");
    // An unbaked file is refused with its reason, before anything is written.
    let baked = baked_scene(&dir, false, false);
    let out = crate::common::kiln().args(["web", dir.join("scene.gltf").to_str().unwrap(), "-o", site.to_str().unwrap()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && stderr.contains("bake the file first"), "{stderr}");
    assert!(!site.exists(), "nothing written for a refused file");
    // So is a character that is not there, or a clip the file lacks: one line, nothing written.
    for (flag, value) in [("--add", "missing.glb@0,0,0"), ("--animation", "walk")] {
        let out = crate::common::kiln().args(["web", baked.to_str().unwrap(), "-o", site.to_str().unwrap(), flag, value]).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.trim().lines().count() == 1 && stderr.starts_with("kiln: error:"), "{flag}: {stderr}");
        assert!(!site.exists(), "nothing written for {flag} {value}");
    }
    run_ok(&[&["web", baked.to_str().unwrap(), "-o", site.to_str().unwrap(), "--exposure", "0"][..], &CAMERA[..]].concat(), &[]);
    let (title, _) = screenshot(browser, &site.join("index.html"), "?hud=0", &dir.join("page.png"), &["--disable-3d-apis"]);
    assert!(title.starts_with("kiln: error: no WebGL"), "title {title:?}");
}
