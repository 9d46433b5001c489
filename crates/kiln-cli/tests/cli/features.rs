//! Import and base-pass features end to end, each against a value worked out by hand:
//! u16 batch splitting, alpha test, blending order, fog, glTF cameras, strips and fans.

use crate::common::{scratch, srgb, GltfBuilder, KilnRun, GL_CONFIGS};
use kiln_testkit::{cast_camera, OracleCamera, RayScene};
use serde_json::json;
use std::path::Path;

/// `kiln render` with the final view linear; the PNG's pixels.
fn render(file: &Path, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Vec<u8> {
    KilnRun::render(file, out).linear().args(extra).env(env).rgba()
}

fn px(rgba: &[u8], width: u32, x: u32, y: u32) -> [u8; 4] {
    let i = ((y * width + x) * 4) as usize;
    [rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3]]
}

/// A quad in the plane z = `z`, facing +z, from (x0, y0) to (x1, y1).
fn quad(g: &mut GltfBuilder, (x0, y0, x1, y1): (f32, f32, f32, f32), z: f32, material: usize) -> usize {
    let pos = g.floats(&[x0, y0, z, x1, y0, z, x1, y1, z, x0, y1, z], 3);
    let uv = g.floats(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0], 2);
    let idx = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let mesh = g
        .push("meshes", json!({"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "indices": idx, "material": material}]}));
    g.push("nodes", json!({"mesh": mesh}))
}

/// Emissive-only material: its final colour is the emissive value, whatever the lighting.
fn glow(g: &mut GltfBuilder, rgb: [f32; 3], alpha: f32, mode: &str) -> usize {
    g.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.0, 0.0, 0.0, alpha]}, "emissiveFactor": rgb, "alphaMode": mode}),
    )
}

#[test]
fn meshes_over_65536_vertices_draw_the_same_with_and_without_32_bit_indices() {
    let dir = scratch("big-mesh");
    let n = 260usize; // 261^2 = 68,121 vertices: more than u16 indices reach
    let mut g = GltfBuilder::default();
    let mut pos = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let (x, z) = (j as f32 / n as f32 * 4.0 - 2.0, i as f32 / n as f32 * 4.0 - 2.0);
            pos.extend([x, 0.3 * (x * 2.0).sin() * (z * 1.5).cos(), z]);
        }
    }
    let mut idx = Vec::new();
    for i in 0..n as u32 {
        for j in 0..n as u32 {
            let a = i * (n as u32 + 1) + j;
            let b = a + n as u32 + 1;
            idx.extend([a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    let p = g.floats(&pos, 3);
    let ix = g.indices_u32(&idx);
    let mesh = g.push("meshes", json!({"primitives": [{"attributes": {"POSITION": p}, "indices": ix}]}));
    g.push("nodes", json!({"mesh": mesh}));
    let file = g.write(&dir, "grid");
    let args = [
        "--size",
        "120x90",
        "--eye",
        "2.5,2.5,3",
        "--target",
        "0,0,0",
        "--view",
        "normals",
        "--background",
        "transparent",
        "--near",
        "0.1",
    ];
    let images: Vec<Vec<u8>> = GL_CONFIGS.iter().map(|(name, env)| render(&file, &dir.join(format!("{name}.png")), &args, env)).collect();
    // The ray cast sees the grid too (the split must not drop triangles).
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let oracle = cast_camera(
        &RayScene::new(&scene),
        &OracleCamera {
            eye: glam::Vec3::new(2.5, 2.5, 3.0),
            target: glam::Vec3::ZERO,
            up: glam::Vec3::Y,
            fov_y: 50f32.to_radians(),
            near: 0.1,
            width: 120,
            height: 90,
        },
    );
    let edges = kiln_testkit::dilate(&oracle.edge_mask(), 120, 90, 1);
    for (img, (name, _)) in images.iter().zip(GL_CONFIGS) {
        let cov: Vec<bool> = img.chunks_exact(4).map(|p| p[3] > 0).collect();
        let agree = kiln_testkit::compare_masks(&cov, &oracle.coverage(), &edges);
        assert!(agree.fraction() >= 0.99, "[{name}] coverage {agree}");
        let same = img.iter().zip(&images[0]).filter(|(a, b)| (**a as i32 - **b as i32).abs() <= 2).count();
        assert!(same as f64 >= img.len() as f64 * 0.999, "[{name}] differs from the u32-index render");
    }
}

#[test]
fn alpha_mask_discards_below_the_cutoff() {
    let dir = scratch("mask");
    // 4x1 texture: alpha 0, 100, 160, 255 from left to right; cutoff 0.5 keeps the right half.
    let img = image::RgbaImage::from_fn(4, 1, |x, _| image::Rgba([200, 200, 200, [0, 100, 160, 255][x as usize]]));
    img.save(dir.join("alpha.png")).unwrap();
    let mut g = GltfBuilder::default();
    g.push("images", json!({"uri": "alpha.png"}));
    g.push("samplers", json!({"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}));
    g.push("textures", json!({"source": 0, "sampler": 0}));
    let m = g.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}, "alphaMode": "MASK", "alphaCutoff": 0.5}),
    );
    quad(&mut g, (-1.0, -1.0, 1.0, 1.0), 0.0, m);
    let file = g.write(&dir, "mask");
    for (name, env) in GL_CONFIGS {
        // Camera 2 units away with a 90 degree field of view: the quad fills exactly the image.
        let rgba = render(
            &file,
            &dir.join(format!("{name}.png")),
            &["--size", "64x64", "--eye", "0,0,1", "--target", "0,0,0", "--fov-y", "90", "--background", "transparent"],
            env,
        );
        for x in [4, 12, 20, 28, 36, 44, 52, 60] {
            let a = px(&rgba, 64, x, 32)[3];
            // Texels 0 and 1 (alpha 0 and 100/255) are cut, texels 2 and 3 kept and opaque.
            let want = if x >= 32 { 255 } else { 0 };
            assert_eq!(a, want, "[{name}] alpha at x={x}");
        }
    }
}

#[test]
fn blended_surfaces_are_sorted_back_to_front() {
    let dir = scratch("blend");
    let mut g = GltfBuilder::default();
    let blue = glow(&mut g, [0.0, 0.0, 1.0], 0.5, "BLEND");
    let red = glow(&mut g, [1.0, 0.0, 0.0], 0.5, "BLEND");
    // The near (blue) quad comes first in the file, so drawing in file order would be wrong.
    quad(&mut g, (-1.0, -1.0, 1.0, 1.0), 0.5, blue);
    quad(&mut g, (-2.0, -2.0, 2.0, 2.0), 0.0, red);
    let file = g.write(&dir, "blend");
    for (name, env) in GL_CONFIGS {
        let rgba = render(
            &file,
            &dir.join(format!("{name}.png")),
            &["--size", "32x32", "--eye", "0,0,3", "--target", "0,0,0", "--background", "0,0,0,1"],
            env,
        );
        // Red over black, then blue over that: red 0.5 * 0.5 * 255, blue 0.5 * 255.
        let [r, _, b, a] = px(&rgba, 32, 16, 16);
        assert!((r as i32 - 64).abs() <= 2 && (b as i32 - 128).abs() <= 2 && a == 255, "[{name}] got {r},{b},{a}");
    }
}

#[test]
fn fog_blends_towards_its_colour_with_distance() {
    let dir = scratch("fog");
    let mut g = GltfBuilder::default();
    let m = glow(&mut g, [0.2, 0.2, 0.2], 1.0, "OPAQUE");
    quad(&mut g, (-5.0, -5.0, 5.0, 5.0), 0.0, m);
    let file = g.write(&dir, "fog");
    let base = ["--size", "33x33", "--eye", "0,0,5", "--target", "0,0,0"];
    for (fog, f) in [("linear:0:10:1,1,1", 0.5f32), ("exp:0.1:1,1,1", (-0.5f32).exp())] {
        for (name, env) in GL_CONFIGS {
            let rgba = render(&file, &dir.join(format!("{name}.png")), &[&base[..], &["--fog", fog]].concat(), env);
            // The centre pixel is 5 units from the eye: colour = mix(fog, surface, f).
            let want = srgb(1.0 + (0.2 - 1.0) * f) * 255.0;
            let got = px(&rgba, 33, 16, 16)[0] as f32;
            assert!((got - want).abs() <= 2.0, "[{name}] {fog}: centre {got}, expected {want}");
        }
    }
}

#[test]
fn a_gltf_camera_renders_as_the_same_look_at() {
    let dir = scratch("camera");
    let mut g = GltfBuilder::default();
    let red = glow(&mut g, [0.8, 0.1, 0.1], 1.0, "OPAQUE");
    let green = glow(&mut g, [0.1, 0.8, 0.1], 1.0, "OPAQUE");
    quad(&mut g, (-1.0, -1.0, 0.0, 1.0), 0.0, red);
    quad(&mut g, (0.0, -0.5, 1.5, 0.5), 0.2, green);
    g.push("cameras", json!({"type": "perspective", "name": "shot", "perspective": {"yfov": 0.7, "znear": 0.05, "aspectRatio": 2.0}}));
    // At (1, 1, 4), turned 0.3 rad about +Y: it looks along (-sin 0.3, 0, -cos 0.3).
    let (s, c) = (0.15f32.sin(), 0.15f32.cos());
    g.push("nodes", json!({"camera": 0, "translation": [1.0, 1.0, 4.0], "rotation": [0.0, s, 0.0, c]}));
    let file = g.write(&dir, "cam");
    let d = glam::Vec3::new(-(0.3f32.sin()), 0.0, -(0.3f32.cos()));
    let target = glam::Vec3::new(1.0, 1.0, 4.0) + d;
    let target = format!("{},{},{}", target.x, target.y, target.z);
    let fov = 0.7f32.to_degrees().to_string();
    let a = render(&file, &dir.join("by-name.png"), &["--size", "80x60", "--camera", "shot"], &[]);
    let b = render(&file, &dir.join("by-index.png"), &["--size", "80x60", "--camera", "0"], &[]);
    let c = render(
        &file,
        &dir.join("look-at.png"),
        &["--size", "80x60", "--eye", "1,1,4", "--target", &target, "--fov-y", &fov, "--near", "0.05"],
        &[],
    );
    assert_eq!(a, b);
    let differing = a.chunks_exact(4).zip(c.chunks_exact(4)).filter(|(p, q)| p != q).count();
    assert!(differing <= 8, "{differing} pixels differ between the glTF camera and the same look-at");
    let covered = a.chunks_exact(4).filter(|p| p[0] > 100 || p[1] > 100).count();
    assert!(covered > 500, "the camera does not see the quads ({covered} px)");
}

#[test]
fn strips_and_fans_keep_their_front_faces() {
    let dir = scratch("topology");
    let mut g = GltfBuilder::default();
    let m = glow(&mut g, [1.0, 1.0, 1.0], 1.0, "OPAQUE");
    // Left quad as a strip with u8 indices, right quad as a fan: both face +z, single-sided,
    // so a wrong winding would be culled and leave the background.
    let strip = g.floats(&[-2.0, -1.0, 0.0, -0.2, -1.0, 0.0, -2.0, 1.0, 0.0, -0.2, 1.0, 0.0], 3);
    let strip_idx = g.indices_u8(&[0, 1, 2, 3]);
    let fan = g.floats(&[0.2, -1.0, 0.0, 2.0, -1.0, 0.0, 2.0, 1.0, 0.0, 0.2, 1.0, 0.0], 3);
    let mesh = g.push(
        "meshes",
        json!({"primitives": [
            {"attributes": {"POSITION": strip}, "indices": strip_idx, "mode": 5, "material": m},
            {"attributes": {"POSITION": fan}, "mode": 6, "material": m}
        ]}),
    );
    g.push("nodes", json!({"mesh": mesh}));
    let file = g.write(&dir, "topology");
    for (name, env) in GL_CONFIGS {
        let rgba = render(
            &file,
            &dir.join(format!("{name}.png")),
            &["--size", "64x32", "--eye", "0,0,2.5", "--target", "0,0,0", "--background", "transparent"],
            env,
        );
        for (x, y) in [(12, 16), (20, 10), (44, 16), (52, 22)] {
            assert_eq!(px(&rgba, 64, x, y)[3], 255, "[{name}] ({x},{y}) not covered");
        }
        assert_eq!(px(&rgba, 64, 32, 16)[3], 0, "[{name}] the gap between the quads is covered");
    }
}

#[test]
fn data_uri_images_and_emissive_textures_are_sampled() {
    use base64::Engine;
    let dir = scratch("data-uri");
    // 2x1 PNG: left texel dark red, right texel light blue, nearest-sampled.
    let img = image::RgbaImage::from_fn(2, 1, |x, _| if x == 0 { image::Rgba([128, 0, 0, 255]) } else { image::Rgba([0, 64, 255, 255]) });
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    let uri = format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(&png));
    let mut g = GltfBuilder::default();
    g.push("images", json!({"uri": uri}));
    g.push("samplers", json!({"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33071}));
    g.push("textures", json!({"source": 0, "sampler": 0}));
    let albedo = g.push("materials", json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}}));
    let glowing = g.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1]}, "emissiveFactor": [1, 1, 1], "emissiveTexture": {"index": 0}}),
    );
    quad(&mut g, (-1.0, 0.0, 1.0, 1.0), 0.0, albedo);
    quad(&mut g, (-1.0, -1.0, 1.0, 0.0), 0.0, glowing);
    let file = g.write(&dir, "datauri");
    for (name, env) in GL_CONFIGS {
        let view = ["--size", "64x64", "--eye", "0,0,1", "--target", "0,0,0", "--fov-y", "90"];
        let a = render(&file, &dir.join(format!("{name}-albedo.png")), &[&view[..], &["--view", "albedo"]].concat(), env);
        // The albedo view writes the texture's sRGB values back unchanged.
        assert_eq!(&px(&a, 64, 16, 16)[..3], &[128, 0, 0], "[{name}] left texel");
        assert_eq!(&px(&a, 64, 48, 16)[..3], &[0, 64, 255], "[{name}] right texel");
        // The emissive map times an emissive factor of 1 shows the texture in the final view.
        let f = render(&file, &dir.join(format!("{name}-final.png")), &view, env);
        for (x, want) in [(16, [128u8, 0, 0]), (48, [0, 64, 255])] {
            let got = px(&f, 64, x, 48);
            assert!(got[..3].iter().zip(want).all(|(g, w)| (*g as i32 - w as i32).abs() <= 1), "[{name}] emissive at x={x}: {got:?}");
        }
    }
}

#[test]
fn npot_textures_that_repeat_are_resampled_under_gles2_minimums() {
    // BoxTextured's 211x211 texture repeats and mipmaps: without OES_texture_npot it must be
    // resampled to a power of two, and then look the same as the NPOT original.
    let file = kiln_testkit::asset("BoxTextured/glTF/BoxTextured.gltf");
    let dir = scratch("npot");
    let args = ["--size", "160x120", "--eye", "0.8,0.6,1.6", "--target", "0,0,0", "--view", "albedo"];
    let full = render(&file, &dir.join("full.png"), &args, &[]);
    let min = render(&file, &dir.join("min.png"), &args, &[("KILN_GLES2_MINIMUMS", "1")]);
    let mean = full.iter().zip(&min).map(|(a, b)| (*a as i32 - *b as i32).abs()).sum::<i32>() as f64 / full.len() as f64;
    assert!(mean < 2.0, "mean difference {mean:.2}/255");
    // And it is not black: GLES2 samples an incomplete NPOT texture as black.
    let bright = min.chunks_exact(4).filter(|p| p[0] > 100 || p[1] > 100 || p[2] > 100).count();
    assert!(bright > 160 * 120 / 4, "the resampled texture reads dark ({bright} bright pixels)");
}
