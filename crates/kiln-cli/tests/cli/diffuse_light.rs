//! `kiln render --view diffuse-light` of an unbaked scene against a CPU evaluation of E/pi:
//! a floor (normal-mapped or not, no TANGENT) and a smooth sphere under a point light, both
//! with albedo, emission, metal and a sharp highlight that the view must leave out, shadowed
//! by shadow volumes. The oracle is the light model's irradiance (docs/DESIGN.md's units) at
//! each pixel's shading normal (the normal map's texel in glTF's tangent frame on the floor,
//! the interpolated vertex normal on the sphere), times a shadow ray's visibility, over pi,
//! plus the constant ambient; per vertex where the GLES2 minimums light per vertex.

use crate::common::{run_ok, scratch, srgb, GltfBuilder, GL_CONFIGS};
use crate::light_model::{bumps, floor_camera, gltf_light, irradiance, normal_mapped_floor, Light, AMBIENT, H, W};
use glam::Vec3;
use kiln_scene::pfm;
use kiln_testkit::{cast_camera, load_png_rgba, RayScene};
use serde_json::json;
use std::f32::consts::PI;

const LIGHT: Light = Light::Point(Vec3::new(-2.0, 2.2, -1.0), 12.0, None, None);
const SPHERE_CENTRE: Vec3 = Vec3::new(0.3, 0.6, 0.0);
const SPHERE_RADIUS: f32 = 0.6;
const NORMAL_SCALE: f32 = 0.8;

/// A smooth UV sphere (positions, normals, indices) of `segments` x `rings`.
fn sphere(segments: u16, rings: u16) -> (Vec<f32>, Vec<f32>, Vec<u16>) {
    let (mut p, mut n, mut i) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..=rings {
        let theta = PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = 2.0 * PI * s as f32 / segments as f32;
            let d = Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
            p.extend((SPHERE_CENTRE + d * SPHERE_RADIUS).to_array());
            n.extend(d.to_array());
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (r * row + s, (r + 1) * row + s);
            i.extend([a, b, b + 1, a, b + 1, a + 1]);
        }
    }
    (p, n, i)
}

/// The scene: the light model test's 8 x 8 m floor (its bump map, when `mapped`) given an
/// emission and a sharp highlight, a red half-metal sphere, and the point light.
fn scene_file(dir: &std::path::Path, name: &str, mapped: bool) -> std::path::PathBuf {
    let mut g = GltfBuilder::default();
    normal_mapped_floor(&mut g, NORMAL_SCALE, None);
    let floor = &mut g.json["materials"][0];
    if !mapped {
        floor.as_object_mut().unwrap().remove("normalTexture");
    }
    floor["emissiveFactor"] = json!([0.2, 0.1, 0.05]);
    floor["pbrMetallicRoughness"]["roughnessFactor"] = json!(0.25);
    let m = g.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.3, 0.2, 1.0], "metallicFactor": 0.5, "roughnessFactor": 0.3}}),
    );
    let (p, n, i) = sphere(48, 24);
    let (p, n, i) = (g.floats(&p, 3), g.floats(&n, 3), g.indices_u16(&i));
    let mesh = g.push("meshes", json!({"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": m}]}));
    g.push("nodes", json!({"mesh": mesh}));
    gltf_light(&mut g, LIGHT);
    g.write(dir, name)
}

/// The floor's shading normal at p: the bump map's texel nearest p's UV (NEAREST sampling),
/// xy times the scale, in the frame glTF defines for the floor's UVs (as the light model test
/// writes it); `None` near texel edges, where the GPU's and the CPU's texel may differ.
fn floor_normal(p: Vec3, mapped: bool) -> Option<Vec3> {
    if !mapped {
        return Some(Vec3::Y);
    }
    let (u, v) = ((p.x + 4.0) / 8.0 * 8.0, (p.z + 4.0) / 8.0 * 8.0);
    if (u - u.round()).abs() < 0.15 || (v - v.round()).abs() < 0.15 {
        return None;
    }
    let map = bumps();
    let k = ((v.floor() as usize).min(7) * 8 + (u.floor() as usize).min(7)) * 4;
    let texel = Vec3::new(map[k] as f32, map[k + 1] as f32, map[k + 2] as f32) / 255.0 * 2.0 - Vec3::ONE;
    Some((Vec3::X * texel.x * NORMAL_SCALE + Vec3::NEG_Z * texel.y * NORMAL_SCALE + Vec3::Y * texel.z).normalize())
}

/// The light position (a point light).
fn light_position() -> Vec3 {
    match LIGHT {
        Light::Point(p, ..) => p,
        _ => unreachable!("a point light"),
    }
}

/// Per pixel, the CPU's E/pi (`None`: left out: background, the sphere's rim, texel edges
/// of the map, and pixels beside a shadow's edge) and whether it is in shadow.
fn oracle(file: &std::path::Path, mapped: bool, per_vertex: bool, shadows: bool) -> Vec<Option<f32>> {
    let scene = kiln_scene::load(file, &Default::default()).unwrap();
    let rays = RayScene::new(&scene);
    let hits = cast_camera(&rays, &floor_camera());
    let lit = |p: Vec3, n: Vec3| {
        let to = light_position() - p;
        !shadows || !rays.occluded(p + n * 1e-3, to.normalize(), to.length())
    };
    let visible: Vec<Option<bool>> = hits.hits.iter().map(|h| h.as_ref().map(|h| lit(h.position, h.geometric_normal))).collect();
    let (w, h) = (W as usize, H as usize);
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let hit = hits.hits[i].as_ref()?;
            if x < 2 || y < 2 || x >= w - 2 || y >= h - 2 {
                return None;
            }
            // Beside a shadow's edge or the sphere's rim the pixel's footprint straddles both.
            let around = [i - 1, i + 1, i - w, i + w];
            if around.iter().any(|&j| visible[j] != visible[i]) {
                return None;
            }
            let tri = rays.triangle(hit.triangle);
            let on_floor = tri.mesh == 0;
            if around.iter().any(|&j| hits.hits[j].as_ref().map(|h| rays.triangle(h.triangle).mesh == 0) != Some(on_floor)) {
                return None;
            }
            let shade = if !visible[i]? { 0.0 } else { 1.0 };
            let e = if per_vertex {
                // Gouraud: irradiance at the corners with their own normals, interpolated.
                (0..3).map(|k| hit.barycentric[k] * irradiance(LIGHT, tri.positions[k], tri.normals[k].normalize())).sum::<f32>()
            } else {
                let n = if on_floor { floor_normal(hit.position, mapped)? } else { hit.shading_normal };
                irradiance(LIGHT, hit.position, n)
            };
            Some(shade * e / PI + AMBIENT)
        })
        .collect()
}

fn render(file: &std::path::Path, out: &std::path::Path, shadows: &str, env: &[(&str, &str)]) {
    let size = format!("{W}x{H}");
    let mut args = vec!["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", &size, "--view", "diffuse-light"];
    args.extend(["--exposure", "0", "--eye", "0,5,4", "--target", "0,0,0", "--near", "0.1", "--shadows", shadows]);
    run_ok(&args, env);
}

/// A sorted list's value at quantile q.
fn quantile(sorted: &[f32], q: f32) -> f32 {
    sorted[((sorted.len() - 1) as f32 * q).round() as usize]
}

fn check(mapped: bool) {
    let name = if mapped { "diffuse-light-mapped" } else { "diffuse-light-plain" };
    let dir = scratch(name);
    let file = scene_file(&dir, name, mapped);
    for (config, env) in GL_CONFIGS {
        for shadows in ["volumes", "off"] {
            // Under the minimums the single pass lights per vertex (without the normal map,
            // as documented); light passes (shadowed lights) are per pixel.
            let per_vertex = *config == "minimums" && shadows == "off";
            let want = oracle(&file, mapped, per_vertex, shadows == "volumes");
            let out = dir.join(format!("{config}-{shadows}.png"));
            render(&file, &out, shadows, env);
            let rgba = load_png_rgba(&out).2;
            // RGBA8 accumulation under the minimums: one linear step, as in the light model test.
            let tolerance = if *config == "minimums" { 3.0 } else { 2.0 };
            let mut errors = Vec::new();
            let mut shadowed = 0;
            for (i, e) in want.iter().enumerate() {
                let Some(e) = *e else { continue };
                if *config == "minimums" && e < 0.05 {
                    continue;
                }
                shadowed += (e <= AMBIENT + 1e-6) as usize;
                let target = srgb(e) * 255.0;
                for c in 0..3 {
                    errors.push((rgba[i * 4 + c] as f32 - target).abs());
                }
            }
            errors.sort_by(f32::total_cmp);
            let (p50, p99, worst) = (quantile(&errors, 0.5), quantile(&errors, 0.99), *errors.last().unwrap());
            eprintln!(
                "{name} [{config}, shadows {shadows}]: {} samples ({shadowed} shadowed): p50 {p50:.2}, p99 {p99:.2}, worst {worst:.2} /255",
                errors.len() / 3
            );
            assert!(errors.len() > 3 * 1500, "{name} [{config}, shadows {shadows}]: only {} samples", errors.len() / 3);
            assert!(
                shadows == "off" || *config == "minimums" || shadowed > 50,
                "{name} [{config}]: only {shadowed} samples in the sphere's shadow"
            );
            assert!(p50 <= 1.0 && p99 <= tolerance, "{name} [{config}, shadows {shadows}]: p50 {p50:.2}, p99 {p99:.2} /255");
            assert!(worst <= 2.0 * tolerance, "{name} [{config}, shadows {shadows}]: worst {worst:.2}/255");
        }
    }
    // The float output: E/pi unscaled, whatever exposure the PNG was drawn with.
    let want = oracle(&file, mapped, false, true);
    // The map must show: samples whose light it moves by more than 6/255.
    let flat = oracle(&file, false, false, true);
    let tilted =
        want.iter().zip(&flat).filter(|(a, b)| matches!((a, b), (Some(a), Some(b)) if (srgb(*a) - srgb(*b)).abs() * 255.0 > 6.0)).count();
    eprintln!("{name}: {tilted} samples tilted by the normal map");
    assert_eq!(tilted > 500, mapped, "{name}: {tilted} samples tilted by the normal map");
    let out = dir.join("linear.pfm");
    let size = format!("{W}x{H}");
    let args = [
        &["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", &size][..],
        &["--view", "diffuse-light", "--eye", "0,5,4", "--target", "0,0,0", "--near", "0.1"],
    ]
    .concat();
    run_ok(&args, &[]);
    let image = pfm::read(&out).unwrap();
    let mut rel: Vec<f32> = Vec::new();
    for (i, e) in want.iter().enumerate() {
        let Some(e) = *e else { continue };
        let got = image.pixels[i];
        rel.extend(got.iter().map(|g| (g - e).abs() / e));
    }
    rel.sort_by(f32::total_cmp);
    let (p50, p99) = (quantile(&rel, 0.5), quantile(&rel, 0.99));
    eprintln!("{name} .pfm: {} samples: relative error p50 {:.3}%, p99 {:.3}%", rel.len() / 3, p50 * 100.0, p99 * 100.0);
    assert!(p50 <= 0.005 && p99 <= 0.02, "{name} .pfm: p50 {:.3}%, p99 {:.3}%", p50 * 100.0, p99 * 100.0);
}

#[test]
fn diffuse_light_is_irradiance_over_pi_without_the_surface() {
    check(false);
}

#[test]
fn diffuse_light_is_irradiance_over_pi_at_the_normal_mapped_normal() {
    check(true);
}
