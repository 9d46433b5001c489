//! Reflection probes end to end (issue 27, cubic environment mapping): `kiln bake` captures
//! them into the baked file, which reads back whole; a mirror sphere's reflection of the room
//! through the probe agrees with Cycles' glossy passes; points outside the world are refused.

use crate::common::{run_ok, scratch};
use crate::cycles_scenes::{compare_blocks, luminance, read_pgm, references_dir};
use glam::Vec3;
use kiln_scene::pfm::{self, Pfm};
use kiln_scene::reflection::box_projected;

/// MirrorRoom (tools/blender/make_mirror_scene.py): a closed room of coloured walls and a
/// mirror sphere marked dynamic (so neither the bake nor the probe sees it), baked with one
/// probe at the sphere's centre. The reference is Cycles' Glossy Direct + Indirect of the
/// sphere (white, roughness 0, visible to camera rays only). For each pixel wholly on the
/// sphere the test intersects the analytic sphere, reflects the view ray about its normal,
/// box-projects it onto the probe's parallax box and samples level 0 on the CPU
/// (`ReflectionProbe::sample`, the renderer's reference); kiln's radiance is 683 times
/// Cycles' (Blender's photometric export). Compared over 4x4 blocks of luminance.
#[test]
fn a_mirror_sphere_reflects_the_room_as_cycles_renders_it() {
    let refs = references_dir();
    let info: serde_json::Value = serde_json::from_slice(&std::fs::read(refs.join("MirrorRoom-sphere.json")).unwrap()).unwrap();
    let v = |k: &str| Vec3::from_slice(&info[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect::<Vec<_>>());
    let (eye, target, centre) = (v("eye"), v("target"), v("sphere_centre"));
    let radius = info["sphere_radius"].as_f64().unwrap() as f32;
    let fov_y = (info["fov_y"].as_f64().unwrap() as f32).to_radians();
    let dir = scratch("reflections-mirror");
    let baked = dir.join("baked.glb");
    let input = refs.join("../models/BlenderScenes/MirrorRoom.glb");
    let at = format!("{},{},{}", centre.x, centre.y, centre.z);
    let out = run_ok(
        &[
            "bake",
            input.to_str().unwrap(),
            "-o",
            baked.to_str().unwrap(),
            "--reflection-probe",
            &at,
            "--no-world-maps",
            "--quality",
            "draft",
        ],
        &[],
    );
    let said = String::from_utf8_lossy(&out.stderr);
    let line = said.lines().find(|l| l.contains("reflection probes:")).unwrap_or_else(|| panic!("no reflection probes said:\n{said}"));
    assert!(line.contains("1 of 128x128"), "{line}");
    eprintln!("{line}");
    let scene = kiln_scene::load(&baked, &Default::default()).unwrap();
    let lighting = scene.baked.as_ref().unwrap();
    assert_eq!(lighting.reflection_probes.len(), 1);
    let probe = &lighting.reflection_probes[0];
    assert_eq!(probe.levels.len(), 8, "a complete chain from 128 down to 1");
    assert!((probe.position - centre).length() < 1e-5);
    let parallax = probe.parallax.expect("a parallax box: the room");

    let Pfm { width, height, pixels: theirs } = pfm::read(&refs.join("MirrorRoom-sphere.pfm")).unwrap();
    let (_, _, mask) = read_pgm(&refs.join("MirrorRoom-sphere.mask.pgm"));
    let cam = kiln_testkit::OracleCamera { eye, target, up: Vec3::Y, fov_y, near: 0.01, width, height };
    let units = kiln_scene::import::BLENDER_LUMENS_PER_WATT;
    let n = (width * height) as usize;
    let (mut ours, mut rgb, mut use_px) = (vec![0.0f32; n], vec![[0.0f32; 3]; n], vec![false; n]);
    for y in 0..height {
        for x in 0..width {
            let i = (y * width + x) as usize;
            let ray = cam.ray(x, y);
            // The analytic sphere: |o + t d - c| = radius.
            let oc = ray.origin - centre;
            let b = oc.dot(ray.dir);
            let disc = b * b - (oc.length_squared() - radius * radius);
            if disc <= 0.0 || mask[i] != 255 {
                continue;
            }
            let p = ray.origin + ray.dir * (-b - disc.sqrt());
            let n = (p - centre).normalize();
            let r = ray.dir - 2.0 * ray.dir.dot(n) * n;
            let d = box_projected(probe.position, &parallax, p, r);
            rgb[i] = (probe.sample(&scene.images, d, 0.0) / units).to_array();
            ours[i] = luminance(rgb[i]);
            use_px[i] = true;
        }
    }
    // What the probe shows, to look at beside the reference.
    std::fs::write(dir.join("probe-view.pfm"), pfm::encode(width, height, &rgb)).unwrap();
    let theirs: Vec<f32> = theirs.iter().map(|c| luminance(*c)).collect();
    // Both within 5% at p50 and p90 (beyond the done-when's p50: without the box projection
    // p90 is 14%, p50 4.3%, so p90 is what holds the parallax correction to the room's walls).
    let held = |what: &str, ours: &[f32]| {
        let f = compare_blocks(width as usize, height as usize, ours, &theirs, &use_px);
        eprintln!(
            "MirrorRoom reflection, {what}, vs Cycles glossy: {} blocks, p50 {:.2}%, p90 {:.2}%, total {:.3}",
            f.blocks,
            100.0 * f.median,
            100.0 * f.p90,
            f.total
        );
        assert!(f.blocks >= 40, "{what}: {} blocks", f.blocks);
        assert!(f.median <= 0.05 && f.p90 <= 0.05, "{what}: p50 {:.2}%, p90 {:.2}%", 100.0 * f.median, 100.0 * f.p90);
        assert!((f.total - 1.0).abs() <= 0.03, "{what}: total {:.3}", f.total);
    };
    held("the probe on the CPU", &ours);

    // The same sphere on the GPU: `kiln render --view reflections` of the baked file from the
    // reference camera (the sphere is in the file, drawn as a dynamic object reading the
    // probe), against the same reference: the done-when's check end to end, cube upload,
    // box projection, LOD and the environment BRDF (F0 = 1: it is 1) included.
    let camera = (eye, target, fov_y.to_degrees(), (width, height));
    let gpu = crate::cycles_scenes::render_from(&baked, &dir.join("gpu.pfm"), camera, &["--view", "reflections", "--exposure", "0"]);
    let gpu: Vec<f32> = gpu.iter().map(|c| luminance(c.map(|v| v / units))).collect();
    held("kiln render on the GPU", &gpu);
}

/// A point outside the static scene's bounds is one line of error, and nothing is written.
#[test]
fn a_reflection_probe_outside_the_world_is_refused() {
    let dir = scratch("reflections-outside");
    let input = references_dir().join("../models/BlenderScenes/MirrorRoom.glb");
    let out_path = dir.join("baked.glb");
    let out = crate::common::kiln()
        .args(["bake", input.to_str().unwrap(), "-o", out_path.to_str().unwrap(), "--reflection-probe", "0,50,0", "--quality", "draft"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let said = String::from_utf8_lossy(&out.stderr);
    let errors: Vec<&str> = said.lines().filter(|l| l.contains("error")).collect();
    assert_eq!(errors.len(), 1, "{said}");
    assert!(errors[0].contains("--reflection-probe 0,50,0 lies outside"), "{said}");
    assert!(!out_path.exists());
}
