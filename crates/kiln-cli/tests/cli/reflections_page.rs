//! Reflection probes from the command line: `--view reflections` of a file without them
//! says what it needs; and the page's probes against kiln render's, in headless Chromium: two metal
//! spheres reflecting an in-memory probe (kiln_testkit::reflections), written as a page by
//! kiln-web's library (the probe exists in memory only, so no .glb goes through `kiln web`),
//! in the final view and the reflections view (the page's V key), off geometric and colour
//! edges, and on the pixels the probe changes.

use crate::common::{scratch, KilnRun};
use crate::web::{assert_feature, body_data, chromium, ready_page, screenshot_dom, H, W};
use glam::Vec3;
use kiln_render::{FrameSettings, Renderer, View};
use kiln_scene::reflection::face_coords;
use kiln_scene::{Camera, Projection, Scene};
use kiln_testkit::reflections::{reflected, reflection_camera, reflection_spheres, SPHERES};

/// Pixels left out: on a sphere's silhouette, or within `k` pixels of one whose reflected
/// direction lies on another cube face (k = 2 on the mirror; 8 on the rough sphere, whose
/// coarse levels' texels span several pixels). GLES2 cube filtering is not seamless, and
/// implementations pick faces, filter at their edges and derive the bias path's level their
/// own ways there (SwiftShader against llvmpipe here).
fn left_out(scene: &Scene) -> Vec<bool> {
    let cam = reflection_camera(W, H);
    let probe = &scene.baked.as_ref().unwrap().reflection_probes[0];
    // Per pixel: 0 for nothing, else 1 + sphere * 6 + the face its reflection samples.
    let ids: Vec<usize> =
        (0..W * H).map(|i| reflected(&cam, probe, i % W, i / W).map_or(0, |h| 1 + h.sphere * 6 + face_coords(h.dir).0.index())).collect();
    let sphere_of = |id: usize| if id == 0 { None } else { Some((id - 1) / 6) };
    (0..(W * H) as i64)
        .map(|i| {
            let (x, y, id) = (i % W as i64, i / W as i64, ids[i as usize]);
            let k = match sphere_of(id) {
                Some(s) if SPHERES[s].1 > 0.0 => 8,
                _ => 2,
            };
            let other = |dx: i64, dy: i64| {
                let (nx, ny) = (x + dx, y + dy);
                nx >= 0 && ny >= 0 && nx < W as i64 && ny < H as i64 && {
                    let n = ids[(ny * W as i64 + nx) as usize];
                    // Silhouettes within a pixel; seams within k.
                    if sphere_of(n) != sphere_of(id) {
                        dx.abs() <= 1 && dy.abs() <= 1
                    } else {
                        n != id
                    }
                }
            };
            (-k..=k).any(|dy| (-k..=k).any(|dx| other(dx, dy)))
        })
        .collect()
}

/// Off what [`left_out`] leaves out (the reflections' colour edges within a face stay in,
/// unlike in `web::assert_matches`), at least 98% of the pixels within 8/255 of kiln render,
/// over at least half the frame. Returns the mask.
fn assert_matches(what: &str, page: &[u8], want: &[u8], scene: &Scene) -> Vec<bool> {
    let edges = left_out(scene);
    let diffs: Vec<i32> = (0..(W * H) as usize)
        .filter(|&i| !edges[i])
        .map(|i| (0..3).map(|c| (page[i * 4 + c] as i32 - want[i * 4 + c] as i32).abs()).max().unwrap())
        .collect();
    let close = diffs.iter().filter(|&&d| d <= 8).count();
    let fraction = close as f64 / diffs.len() as f64;
    let worst = diffs.iter().max().copied().unwrap_or(0);
    eprintln!(
        "web, {what}: {close}/{} pixels off silhouettes and seams within 8/255 of kiln render ({:.3}%), worst {worst}/255",
        diffs.len(),
        fraction * 100.0
    );
    assert!(diffs.len() as f64 > 0.5 * (W * H) as f64, "{what}: the edge mask left only {} pixels", diffs.len());
    assert!(fraction >= 0.98, "{what}: only {:.3}% of the pixels are within 8/255 of kiln render", fraction * 100.0);
    edges
}

fn frame(view: View) -> FrameSettings {
    let cam = reflection_camera(W, H);
    let camera = Camera::look_at(cam.eye, cam.target, cam.up, Projection::Perspective { fov_y: cam.fov_y, near: cam.near }).unwrap();
    FrameSettings { view, ..FrameSettings::new(W, H, camera) }
}

fn render(renderer: &mut Renderer, scene: &Scene, view: View) -> Vec<u8> {
    let gpu = renderer.upload(scene).unwrap();
    renderer.render(scene, &gpu, &frame(view)).unwrap()
}

#[test]
fn the_page_reflects_the_probe_as_kiln_render_does() {
    let Some(browser) = chromium() else { return };
    let dir = scratch("web-reflections");
    let scene = reflection_spheres(true);
    let (_ctx, mut renderer) = Renderer::headless().expect("a headless GLES2 context");
    // The page reads the cube's levels through the bias path (WebGL1 core): kiln render's
    // frames to match are drawn the same way.
    renderer.set_environment_lod(kiln_render::passes::surface::EnvironmentLod::Bias);
    let want = render(&mut renderer, &scene, View::Final);
    let want_reflections = render(&mut renderer, &scene, View::Reflections);
    let mut without = scene.clone();
    without.baked.as_mut().unwrap().reflection_probes.clear();
    let want_without = render(&mut renderer, &without, View::Final);

    // kiln render's frames beside the page's screenshots, to look at.
    for (name, rgba) in [("render.png", &want), ("render-reflections.png", &want_reflections)] {
        image::save_buffer(dir.join(name), rgba, W, H, image::ColorType::Rgba8).unwrap();
    }
    let site = dir.join("site");
    std::fs::create_dir_all(&site).unwrap();
    let first = frame(View::Final);
    let data = kiln_web::page_data(
        &scene,
        &kiln_web::FirstFrame { frame: &first, target: Vec3::ZERO, playing: &[], looping: false, auto_exposure: false },
    )
    .unwrap();
    assert_eq!(data["reflectionProbes"].as_array().map(Vec::len), Some(1), "the page carries the probe's faces");
    std::fs::write(site.join("data.js"), kiln_web::data_js("reflections", &data)).unwrap();
    std::fs::write(site.join("index.html"), kiln_web::index_html()).unwrap();
    let index = site.join("index.html");
    let page = ready_page(browser, &index, "?hud=0&frames=1", &dir.join("page.png"));
    let edges = assert_matches("reflection probe, final view", &page, &want, &scene);
    assert_feature("reflection probe, what it adds", &page, &want, &want_without, &edges, 3000);
    // V five times: final, albedo, normals, lightmap, diffuse light, reflections.
    let (title, dom, page) = screenshot_dom(browser, &index, "?hud=0&frames=1&keys=v,v,v,v,v", &dir.join("page-reflections.png"), &[]);
    assert_eq!((title.as_str(), body_data(&dom, "mode").as_str()), ("kiln: ready", "reflections"), "the fifth V is the reflections view");
    assert_matches("reflection probe, reflections view", &page, &want_reflections, &scene);
}

#[test]
fn the_reflections_view_of_a_file_without_probes_says_what_it_needs() {
    let dir = scratch("reflections-view");
    let out_png = dir.join("out.png");
    let file = kiln_testkit::asset("BoxTextured/glTF-Binary/BoxTextured.glb");
    let (out, _) = KilnRun::render(&file, &out_png).args(["--view", "reflections"]).timed(false);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && said.contains("--view reflections needs a file baked with reflection probes"), "{said}");
    assert_eq!(said.trim().lines().count(), 1, "one line: {said}");
    assert!(!out_png.exists(), "nothing written");
}
