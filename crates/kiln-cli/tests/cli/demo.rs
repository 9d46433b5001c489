//! `kiln demo` needs no input, writes every image it promises, and its contact sheet's
//! shadow-mask panels agree with a ray-cast oracle as in the shadow tests; its page of the
//! courtyard draws in a browser.

use crate::common::{run_ok, scratch, ShadowOracle};
use glam::{Mat4, Vec3, Vec4};
use kiln_testkit::{cast_camera, load_png_rgba, OracleCamera, RayScene};
use std::process::Command;

fn distinct_colours(rgba: &[u8]) -> usize {
    let mut colours: Vec<[u8; 4]> = rgba.chunks_exact(4).map(|p| [p[0], p[1], p[2], p[3]]).collect();
    colours.sort_unstable();
    colours.dedup();
    colours.len()
}

#[test]
fn demo_writes_every_output_and_its_shadow_masks_match_the_ray_cast() {
    let dir = scratch("demo");
    let out = run_ok(&["demo", "--out", dir.to_str().unwrap(), "--size", "480x270", "--frames", "4"], &[]);
    // What was written is said on stderr, as by every command (stdout holds only results).
    let stdout = String::from_utf8_lossy(&out.stderr);
    for name in ["demo-1.png", "demo-2.png", "demo-3.png", "contact-sheet.png"] {
        let path = dir.join(name);
        assert!(stdout.contains(&path.display().to_string()), "the demo does not say where {name} went:\n{stdout}");
        let (_, _, rgba) = load_png_rgba(&path);
        assert!(distinct_colours(&rgba) > 200, "{name} is nearly flat");
    }
    for f in 0..4 {
        assert!(dir.join("walk").join(format!("frame-{f:03}.png")).exists());
    }
    // The courtyard as a page (kiln web), which a browser can open.
    let page = dir.join("web").join("index.html");
    assert!(stdout.contains(&page.display().to_string()), "the demo does not say where its page went:\n{stdout}");
    assert!(dir.join("web/data.js").is_file(), "the demo's page lacks data.js");
    assert!(std::fs::read_to_string(&page).unwrap().contains("<script type=\"module\">"), "the page's renderer is not inlined as a module");
    let data = std::fs::read_to_string(dir.join("web/data.js")).unwrap();
    assert!(data.contains("\"op\":\"volumes\"") && data.contains("\"animations\":[{"), "the page draws no volumes or plays no clip");
    if Command::new("sh").args(["-c", "command -v chromium"]).output().is_ok_and(|o| o.status.success()) {
        let url = format!("file://{}?paused=1", page.display());
        let (_, dom) = crate::common::headless_page("chromium", &url, (480, 270), &[], None);
        assert!(dom.contains("<title>kiln: ready</title>"), "the demo's page did not draw:\n{dom}");
    }
    // The walk moves: consecutive frames differ.
    let a = load_png_rgba(dir.join("walk/frame-000.png")).2;
    let b = load_png_rgba(dir.join("walk/frame-003.png")).2;
    assert_ne!(a, b);
    let legend = std::fs::read_to_string(dir.join("contact-sheet.txt")).unwrap();
    for panel in ["final", "lightmap", "stencil", "shadow-volumes", "light-0", "shadow-mask-0", "shadow-mask-2", "world-map"] {
        assert!(legend.lines().any(|l| l == panel), "the contact sheet lacks {panel}");
        let (_, _, rgba) = load_png_rgba(dir.join("panels").join(format!("{panel}.png")));
        assert!(distinct_colours(&rgba) >= 2, "panel {panel} is empty");
    }
    // The baked file is cached: a second run reuses it.
    let again = run_ok(&["demo", "--out", dir.to_str().unwrap(), "--size", "480x270", "--frames", "1"], &[]);
    assert!(String::from_utf8_lossy(&again.stderr).contains("reused the cached bake"));

    // The shadow-mask panels against the ray cast: the baked courtyard plus the walker posed
    // as the demo poses it at the panels' time.
    let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("demo.json")).unwrap()).unwrap();
    let t = manifest["panel_time"].as_f64().unwrap() as f32;
    let (pw, ph) = (manifest["panel_size"][0].as_u64().unwrap() as u32, manifest["panel_size"][1].as_u64().unwrap() as u32);
    let v3 = |v: &serde_json::Value| Vec3::new(v[0].as_f64().unwrap() as f32, v[1].as_f64().unwrap() as f32, v[2].as_f64().unwrap() as f32);
    let cam = OracleCamera {
        eye: v3(&manifest["camera"]["eye"]),
        target: v3(&manifest["camera"]["target"]),
        up: Vec3::Y,
        fov_y: (manifest["camera"]["fov_y_degrees"].as_f64().unwrap() as f32).to_radians(),
        near: manifest["camera"]["near"].as_f64().unwrap() as f32,
        width: pw,
        height: ph,
    };
    let mut scene = kiln_scene::load(dir.join("courtyard.baked.glb"), &Default::default()).unwrap();
    let mut walker = kiln_scene::procedural::humanoid(Vec4::ONE);
    kiln_anim::apply_animation(&mut walker, 0, t, kiln_anim::TimeMode::Loop);
    let (p, yaw) = kiln_scene::procedural::courtyard_path(t);
    scene.append(kiln_anim::skinned_snapshot(&walker), Mat4::from_translation(p) * Mat4::from_rotation_y(yaw), "walker");
    let rays = RayScene::new(&scene);
    let image = cast_camera(&rays, &cam);
    let lights = scene.light_instances();
    assert_eq!(lights.len(), 4, "three coloured lamps and the sun");
    for (l, light) in lights.iter().enumerate() {
        // The sun as a point far along the way to it, as the shadow tests place one.
        let at = match scene.lights[light.light].kind {
            kiln_scene::LightKind::Directional => -light.direction * 1e4,
            _ => light.position,
        };
        let oracle = ShadowOracle::new(&rays, &image, &cam, at, scene.bounds().radius());
        let (_, _, rgba) = load_png_rgba(dir.join("panels").join(format!("shadow-mask-{l}.png")));
        let (compared, agreeing, wrong) = oracle.agreement(&rgba);
        let frac = agreeing as f64 / compared.max(1) as f64;
        if frac < 0.99 {
            let truth: Vec<bool> = oracle.lit.iter().map(|l| *l == Some(true)).collect();
            let gpu: Vec<bool> = rgba.chunks_exact(4).map(|p| p[0] > 127).collect();
            kiln_testkit::write_diff_png(dir.join(format!("shadow-mask-{l}.diff.png")), pw, ph, &gpu, &truth).unwrap();
            let _ = wrong;
        }
        assert!(compared > (pw * ph / 3) as usize, "light {l}: only {compared} pixels compared");
        assert!(frac >= 0.99, "light {l}: the shadow-mask panel agrees with the ray cast on {agreeing}/{compared}");
    }
    // --quiet silences what the demo says (last: it overwrites the panels, smaller).
    let quiet = run_ok(&["demo", "-o", dir.to_str().unwrap(), "--size", "48x27", "--frames", "1", "--quiet"], &[]);
    assert!(quiet.stderr.is_empty() && quiet.stdout.is_empty(), "kiln demo --quiet said:\n{}", String::from_utf8_lossy(&quiet.stderr));
}
