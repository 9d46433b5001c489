//! `kiln render` against an independent CPU ray cast from the same camera: coverage, the
//! normals view and the depth view must agree on at least 99% of pixels (edge pixels aside),
//! for the static test assets, under each GL configuration.

use crate::common::{run_ok, scratch, GL_CONFIGS};
use glam::Vec3;
use kiln_testkit::{
    asset, assets_dir, cast_camera, compare_masks, decode_normals_view, dilate, load_png_rgba, write_diff_png, OracleCamera, RayScene,
};

struct Case {
    name: &'static str,
    file: &'static str,
    eye: Vec3,
    target: Vec3,
    up: Vec3,
    fov_y: f32,
    near: f32,
    size: (u32, u32),
}

fn v(s: Vec3) -> String {
    format!("{},{},{}", s.x, s.y, s.z)
}

fn check(case: &Case) {
    let file = asset(case.file);
    let dir = scratch(case.name);
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let rays = RayScene::new(&scene);
    let cam = OracleCamera {
        eye: case.eye,
        target: case.target,
        up: case.up,
        fov_y: case.fov_y.to_radians(),
        near: case.near,
        width: case.size.0,
        height: case.size.1,
    };
    let oracle = cast_camera(&rays, &cam);
    let coverage = oracle.coverage();
    let covered = coverage.iter().filter(|c| **c).count();
    assert!(covered > coverage.len() / 20, "{}: the camera sees too little of the scene ({covered} px)", case.name);
    // Edge pixels: silhouettes and creases, widened by one pixel for rasterisation rules.
    let edges = dilate(&oracle.edge_mask(), cam.width, cam.height, 1);
    let shading_edges = dilate(&oracle.normal_edge_mask(10f32.to_radians(), 0.02), cam.width, cam.height, 1);
    let depths: Vec<f32> = oracle.view_depths().into_iter().flatten().collect();
    let lo = depths.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = depths.iter().copied().fold(f32::NEG_INFINITY, f32::max);

    for (config, env) in GL_CONFIGS {
        let render = |view: &str| {
            let out = dir.join(format!("{config}-{view}.png"));
            let size = format!("{}x{}", cam.width, cam.height);
            let range = format!("{lo},{hi}");
            let (eye, target, up) = (v(case.eye), v(case.target), v(case.up));
            let fov = case.fov_y.to_string();
            let near = case.near.to_string();
            let mut args = vec![
                "render",
                file.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--size",
                &size,
                "--eye",
                &eye,
                "--target",
                &target,
                "--up",
                &up,
                "--fov-y",
                &fov,
                "--near",
                &near,
                "--background",
                "transparent",
                "--view",
                view,
            ];
            if view == "depth" {
                args.extend(["--depth-range", &range]);
            }
            run_ok(&args, env);
            let (w, h, rgba) = load_png_rgba(&out);
            assert_eq!((w, h), (cam.width, cam.height));
            (out, rgba)
        };

        // Coverage: alpha > 0 where the GPU drew, against the ray cast's hits.
        let (out, rgba) = render("final");
        let gpu_cov: Vec<bool> = rgba.chunks_exact(4).map(|p| p[3] > 0).collect();
        let agree = compare_masks(&gpu_cov, &coverage, &edges);
        if agree.fraction() < 0.99 {
            write_diff_png(out.with_extension("diff.png"), cam.width, cam.height, &gpu_cov, &coverage).unwrap();
        }
        assert!(agree.fraction() >= 0.99, "{} [{config}] coverage agrees on {agree} (see {})", case.name, out.display());

        // Normals: world-space shading normal as n*0.5+0.5, within 4 degrees of the oracle's.
        let (out, rgba) = render("normals");
        let gpu_n = decode_normals_view(&rgba);
        let oracle_n = oracle.shading_normals();
        let (mut compared, mut agreeing) = (0, 0);
        for i in 0..gpu_n.len() {
            if shading_edges[i] || edges[i] {
                continue;
            }
            if let (Some(g), Some(o)) = (gpu_n[i], oracle_n[i]) {
                compared += 1;
                if g.normalize().dot(o) > 4f32.to_radians().cos() {
                    agreeing += 1;
                }
            }
        }
        let frac = agreeing as f64 / compared.max(1) as f64;
        assert!(compared > covered / 3, "{} [{config}] too few normal pixels compared ({compared})", case.name);
        assert!(frac >= 0.99, "{} [{config}] normals agree on {agreeing}/{compared} (see {})", case.name, out.display());

        // Depth: linear in view-axis distance over [lo, hi], within 2/255 plus quantisation.
        let (out, rgba) = render("depth");
        let oracle_d = oracle.view_depths();
        let (mut compared, mut agreeing) = (0, 0);
        for (i, px) in rgba.chunks_exact(4).enumerate() {
            if shading_edges[i] || edges[i] || px[3] == 0 {
                continue;
            }
            if let Some(d) = oracle_d[i] {
                compared += 1;
                let want = ((d - lo) / (hi - lo)).clamp(0.0, 1.0) * 255.0;
                if (px[0] as f32 - want).abs() <= 2.5 {
                    agreeing += 1;
                }
            }
        }
        let frac = agreeing as f64 / compared.max(1) as f64;
        assert!(compared > covered / 3, "{} [{config}] too few depth pixels compared ({compared})", case.name);
        assert!(frac >= 0.99, "{} [{config}] depth agrees on {agreeing}/{compared} (see {})", case.name, out.display());
    }
}

#[test]
fn box_textured_matches_the_ray_cast() {
    check(&Case {
        name: "box",
        file: "BoxTextured/glTF-Binary/BoxTextured.glb",
        eye: Vec3::new(1.4, 1.1, 2.0),
        target: Vec3::new(0.1, -0.05, 0.0),
        up: Vec3::Y,
        fov_y: 45.0,
        near: 0.1,
        size: (160, 100),
    });
}

#[test]
fn box_textured_with_a_rolled_camera_and_wide_lens() {
    // A tilted up vector and a wide field of view exercise the whole camera contract.
    check(&Case {
        name: "box-rolled",
        file: "BoxTextured/glTF/BoxTextured.gltf",
        eye: Vec3::new(-1.2, 0.8, 1.3),
        target: Vec3::ZERO,
        up: Vec3::new(0.4, 1.0, 0.0),
        fov_y: 80.0,
        near: 0.05,
        size: (96, 128),
    });
}

#[test]
fn cornell_box_matches_the_ray_cast() {
    check(&Case {
        name: "cornell",
        file: "CornellBox/CornellBox.glb",
        eye: Vec3::new(-278.0, 274.0, 800.0),
        target: Vec3::new(-278.0, 274.0, -280.0),
        up: Vec3::Y,
        fov_y: 40.0,
        near: 1.0,
        size: (128, 128),
    });
}

#[test]
fn cornell_box_from_inside_near_a_wall() {
    check(&Case {
        name: "cornell-inside",
        file: "CornellBox/CornellBox.glb",
        eye: Vec3::new(-450.0, 400.0, -80.0),
        target: Vec3::new(-150.0, 80.0, -400.0),
        up: Vec3::Y,
        fov_y: 60.0,
        near: 5.0,
        size: (160, 120),
    });
}

#[test]
fn mixed_lighting_example_matches_the_ray_cast() {
    check(&Case {
        name: "mixed",
        file: "MixedLightingExample/MixedLightingExample.gltf",
        eye: Vec3::new(1.3, 1.0, 1.6),
        target: Vec3::new(0.0, 0.3, 0.0),
        up: Vec3::Y,
        fov_y: 50.0,
        near: 0.05,
        size: (160, 120),
    });
}

#[test]
fn every_test_asset_renders_and_shows_something() {
    // Skinned assets draw in their bind pose until skinning lands; none may fail to render.
    let assets = assets_dir();
    let dir = scratch("all-assets");
    let mut files = Vec::new();
    for entry in walk(&assets) {
        if matches!(entry.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")) {
            files.push(entry);
        }
    }
    assert!(files.len() >= 10, "expected the repository's test assets, found {files:?}");
    for f in files {
        let out = dir.join(format!("{}.png", f.file_stem().unwrap().to_string_lossy()));
        run_ok(&["render", f.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", "64x48", "--background", "transparent"], &[]);
        let (_, _, rgba) = load_png_rgba(&out);
        let covered = rgba.chunks_exact(4).filter(|p| p[3] > 0).count();
        assert!(covered > 64 * 48 / 50, "{} framed by the default camera covers only {covered} pixels", f.display());
    }
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}
