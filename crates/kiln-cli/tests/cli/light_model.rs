//! The OpenGL light model in kiln's units against a CPU evaluation of the same formula:
//! rendered pixels within 2/255 of the encoded CPU value at sample points, for point lights
//! (inverse square with the range window, and OpenGL kc/kl/kq from extras), spot lights and
//! directional lights, with and without shadow volumes (single pass and light passes).

use crate::common::{run_ok, scratch, srgb, GltfBuilder, GL_CONFIGS};
use glam::{Quat, Vec3};
use kiln_testkit::{cast_camera, load_png_rgba, OracleCamera, RayScene};
use serde_json::json;

const W: u32 = 96;
const H: u32 = 72;
const ALBEDO: f32 = 0.6;
const AMBIENT: f32 = 0.03;

#[derive(Clone, Copy)]
enum Light {
    /// position, intensity, range, OpenGL attenuation
    Point(Vec3, f32, Option<f32>, Option<[f32; 3]>),
    /// position, direction it points, intensity, inner, outer cone
    Spot(Vec3, Vec3, f32, f32, f32),
    /// direction it points, intensity
    Directional(Vec3, f32),
}

/// Irradiance at p with normal n, written from the definitions in docs/DESIGN.md (light units).
fn irradiance(l: Light, p: Vec3, n: Vec3) -> f32 {
    match l {
        Light::Point(pos, i, range, att) => {
            let d = (pos - p).length();
            let cos = n.dot((pos - p) / d).max(0.0);
            let falloff = match att {
                Some([kc, kl, kq]) => 1.0 / (kc + kl * d + kq * d * d),
                None => {
                    let window = range.map_or(1.0, |r| (1.0 - (d / r).powi(4)).clamp(0.0, 1.0).powi(2));
                    window / (d * d)
                }
            };
            i * cos * falloff
        }
        Light::Spot(pos, dir, i, inner, outer) => {
            let d = (pos - p).length();
            let to_light = (pos - p) / d;
            let cos = n.dot(to_light).max(0.0);
            // Smooth cone edge, as kiln documents: smoothstep from cos(outer) to cos(inner).
            let c = (-to_light).dot(dir.normalize());
            let (e0, e1) = (outer.cos(), inner.cos());
            let t = ((c - e0) / (e1 - e0)).clamp(0.0, 1.0);
            i * cos / (d * d) * t * t * (3.0 - 2.0 * t)
        }
        Light::Directional(dir, i) => i * n.dot(-dir.normalize()).max(0.0),
    }
}

fn gltf_light(g: &mut GltfBuilder, l: Light) {
    let (def, node) = match l {
        Light::Point(pos, i, range, att) => {
            let mut def = json!({"type": "point", "intensity": i, "color": [1.0, 1.0, 1.0]});
            if let Some(r) = range {
                def["range"] = r.into();
            }
            if let Some([kc, kl, kq]) = att {
                def["extras"] = json!({"constant_attenuation": kc, "linear_attenuation": kl, "quadratic_attenuation": kq});
            }
            (def, json!({"translation": pos.to_array()}))
        }
        Light::Spot(pos, dir, i, inner, outer) => {
            let q = Quat::from_rotation_arc(Vec3::NEG_Z, dir.normalize());
            (
                json!({"type": "spot", "intensity": i, "spot": {"innerConeAngle": inner, "outerConeAngle": outer}}),
                json!({"translation": pos.to_array(), "rotation": q.to_array()}),
            )
        }
        Light::Directional(dir, i) => {
            let q = Quat::from_rotation_arc(Vec3::NEG_Z, dir.normalize());
            (json!({"type": "directional", "intensity": i}), json!({"rotation": q.to_array()}))
        }
    };
    g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    g.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [def]}});
    let mut node = node;
    node["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    g.push("nodes", node);
}

fn check(name: &str, light: Light) {
    let dir = scratch(name);
    let mut g = GltfBuilder::default();
    let m = g.push("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [ALBEDO, ALBEDO, ALBEDO, 1.0]}}));
    let p = g.floats(&[-4.0, 0.0, -4.0, -4.0, 0.0, 4.0, 4.0, 0.0, 4.0, 4.0, 0.0, -4.0], 3);
    let n = g.floats(&[0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0], 3);
    let i = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let mesh = g.push("meshes", json!({"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": m}]}));
    g.push("nodes", json!({"mesh": mesh}));
    gltf_light(&mut g, light);
    let file = g.write(&dir, name);
    let cam = OracleCamera {
        eye: Vec3::new(0.0, 5.0, 4.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y: 50f32.to_radians(),
        near: 0.1,
        width: W,
        height: H,
    };
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let rays = RayScene::new(&scene);
    let hits = cast_camera(&rays, &cam);
    for (config, env) in GL_CONFIGS {
        for shadows in ["off", "volumes"] {
            let out = dir.join(format!("{config}-{shadows}.png"));
            run_ok(
                &[
                    "render",
                    crate::common::LINEAR_FINAL[0],
                    crate::common::LINEAR_FINAL[1],
                    crate::common::LINEAR_FINAL[2],
                    crate::common::LINEAR_FINAL[3],
                    file.to_str().unwrap(),
                    "-o",
                    out.to_str().unwrap(),
                    "--size",
                    &format!("{W}x{H}"),
                    "--eye",
                    "0,5,4",
                    "--target",
                    "0,0,0",
                    "--near",
                    "0.1",
                    "--shadows",
                    shadows,
                ],
                env,
            );
            let (_, _, rgba) = load_png_rgba(&out);
            // With the GLES2 minimums kiln lights the single pass per vertex (16 fragment
            // vectors cannot hold 8 lights): the reference is then the formula at the
            // triangle's corners, interpolated (Gouraud) at the pixel.
            let per_vertex = *config == "minimums" && shadows == "off";
            // Under the minimums light passes accumulate in RGBA8 (no half float): one
            // linear 8-bit step, which encodes to at most about 2/255 above 0.05.
            let tolerance = if *config == "minimums" && shadows == "volumes" { 3.0 } else { 2.0 };
            let (mut checked, mut worst) = (0, 0.0f32);
            for y in (4..H - 4).step_by(5) {
                for x in (4..W - 4).step_by(5) {
                    let Some(hit) = hits.hit(x, y) else { continue };
                    let e = if per_vertex {
                        let corners = rays.triangle(hit.triangle).positions;
                        (0..3).map(|k| hit.barycentric[k] * irradiance(light, corners[k], Vec3::Y)).sum()
                    } else {
                        irradiance(light, hit.position, Vec3::Y)
                    };
                    let linear = ALBEDO * (e / std::f32::consts::PI + AMBIENT);
                    if *config == "minimums" && shadows == "volumes" && linear < 0.05 {
                        continue;
                    }
                    let want = srgb(linear) * 255.0;
                    let got = rgba[((y * W + x) * 4) as usize] as f32;
                    worst = worst.max((got - want).abs());
                    assert!(
                        (got - want).abs() <= tolerance,
                        "{name} [{config}, shadows {shadows}] pixel ({x},{y}) at {:?}: {got} vs {want:.2}",
                        hit.position
                    );
                    checked += 1;
                }
            }
            assert!(checked > 40, "{name} [{config}]: only {checked} samples");
            eprintln!("{name} [{config}, shadows {shadows}]: {checked} samples, worst {worst:.2}/255");
        }
    }
}

#[test]
fn point_light_inverse_square() {
    check("point", Light::Point(Vec3::new(0.5, 2.0, -0.5), 8.0, None, None));
}

#[test]
fn point_light_with_a_range_window() {
    check("range", Light::Point(Vec3::new(-0.5, 1.5, 0.5), 6.0, Some(4.0), None));
}

#[test]
fn point_light_with_opengl_attenuation_factors() {
    // OpenGL's linear attenuation (kl alone), plus constant and quadratic terms.
    check("linear-attenuation", Light::Point(Vec3::new(0.0, 1.5, 0.0), 2.0, None, Some([0.0, 1.0, 0.0])));
    check("opengl-attenuation", Light::Point(Vec3::new(1.0, 1.0, 0.5), 3.0, None, Some([0.5, 0.3, 0.2])));
}

#[test]
fn spot_light_cone() {
    check("spot", Light::Spot(Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.2, -1.0, 0.1), 20.0, 0.3, 0.6));
}

#[test]
fn directional_light() {
    check("sun", Light::Directional(Vec3::new(0.3, -1.0, 0.4), 1.2));
}

/// The normal map of the normal-mapped floor: texel (i, j) (column, row) tilts the normal by
/// ((i - 3.5) / 5, (j - 3.5) / 5) in the tangent frame, encoded as glTF says (xyz * 0.5 + 0.5).
fn bumps() -> Vec<u8> {
    (0..8)
        .flat_map(|j| (0..8).map(move |i| Vec3::new((i as f32 - 3.5) / 5.0, (j as f32 - 3.5) / 5.0, 1.0).normalize()))
        .flat_map(|m| {
            let b = (m * 0.5 + Vec3::splat(0.5)) * 255.0;
            [b.x.round() as u8, b.y.round() as u8, b.z.round() as u8, 255]
        })
        .collect()
}

/// The normal-mapped floor (8 x 8 m, u along +x, v along +z, no TANGENT) and its node;
/// with `skin_turn`, skinned to one joint turned by that rotation instead of placed rigidly.
fn normal_mapped_floor(g: &mut GltfBuilder, scale: f32, skin_turn: Option<Quat>) {
    let png = kiln_testkit::gltf::png(8, 8, &bumps());
    let uri = format!("data:image/png;base64,{}", base64::Engine::encode(&base64::engine::general_purpose::STANDARD, &png));
    g.push("images", json!({"uri": uri}));
    g.push("samplers", json!({"magFilter": 9728, "minFilter": 9728}));
    g.push("textures", json!({"source": 0, "sampler": 0}));
    let m = g.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [ALBEDO, ALBEDO, ALBEDO, 1.0]}, "normalTexture": {"index": 0, "scale": scale}}),
    );
    let corners = [(-4.0f32, -4.0f32), (-4.0, 4.0), (4.0, 4.0), (4.0, -4.0)];
    let p = g.floats(&corners.iter().flat_map(|&(x, z)| [x, 0.0, z]).collect::<Vec<_>>(), 3);
    let n = g.floats(&[0.0, 1.0, 0.0].repeat(4), 3);
    // u along +x, v along +z.
    let uv = g.floats(&corners.iter().flat_map(|&(x, z)| [(x + 4.0) / 8.0, (z + 4.0) / 8.0]).collect::<Vec<_>>(), 2);
    let i = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let mut attributes = json!({"POSITION": p, "NORMAL": n, "TEXCOORD_0": uv});
    if let Some(turn) = skin_turn {
        // Every vertex on joint 0, whose inverse bind is the identity: the joint's turn is
        // the floor's.
        let joints = g.accessor(&[0u8; 16], json!({"componentType": 5121, "count": 4, "type": "VEC4"}));
        attributes["JOINTS_0"] = joints.into();
        attributes["WEIGHTS_0"] = g.floats(&[1.0, 0.0, 0.0, 0.0].repeat(4), 4).into();
        let ibm = g.accessor(
            &kiln_testkit::gltf::f32s(&glam::Mat4::IDENTITY.to_cols_array()),
            json!({"componentType": 5126, "count": 1, "type": "MAT4"}),
        );
        let mesh = g.push("meshes", json!({"primitives": [{"attributes": attributes, "indices": i, "material": m}]}));
        let joint = g.push("nodes", json!({"rotation": turn.to_array()}));
        g.push("skins", json!({"joints": [joint], "inverseBindMatrices": ibm}));
        g.push("nodes", json!({"mesh": mesh, "skin": 0}));
    } else {
        let mesh = g.push("meshes", json!({"primitives": [{"attributes": attributes, "indices": i, "material": m}]}));
        g.push("nodes", json!({"mesh": mesh}));
    }
}

/// A normal-mapped floor without TANGENT (so kiln makes MikkTSpace tangents) under a point
/// light, against the normal map's definition evaluated on the CPU: the texel nearest the
/// pixel's UV (the map samples NEAREST; samples near texel edges are left out), its xy scaled
/// by normalTexture.scale, in the frame glTF defines for these UVs (tangent along +u, the
/// map's green up the image, towards -v), then the light model at the tilted normal.
#[test]
fn normal_maps_tilt_the_per_pixel_light_model() {
    let name = "normal-map";
    let dir = scratch(name);
    let scale = 0.8;
    let mut g = GltfBuilder::default();
    normal_mapped_floor(&mut g, scale, None);
    let light = Light::Point(Vec3::new(0.5, 1.2, -0.5), 3.0, None, None);
    gltf_light(&mut g, light);
    let file = g.write(&dir, name);
    let cam = OracleCamera {
        eye: Vec3::new(0.0, 5.0, 4.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y: 50f32.to_radians(),
        near: 0.1,
        width: W,
        height: H,
    };
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let hits = cast_camera(&RayScene::new(&scene), &cam);
    let map = bumps();
    // The single pass lights per vertex under the GLES2 minimums (no normal map there, as
    // documented); its light passes are per pixel.
    let runs = [("default", "off"), ("default", "volumes"), ("es2.0", "off"), ("minimums", "volumes")];
    for (config, shadows) in runs {
        let env = GL_CONFIGS.iter().find(|(c, _)| *c == config).unwrap().1;
        let out = dir.join(format!("{config}-{shadows}.png"));
        let size = format!("{W}x{H}");
        let mut args = vec!["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", &size];
        args.extend(crate::common::LINEAR_FINAL);
        args.extend(["--eye", "0,5,4", "--target", "0,0,0", "--near", "0.1", "--shadows", shadows]);
        run_ok(&args, env);
        let (_, _, rgba) = load_png_rgba(&out);
        let tolerance = if config == "minimums" { 3.0 } else { 2.0 };
        let (mut checked, mut tilted, mut worst) = (0, 0, 0.0f32);
        for y in (2..H - 2).step_by(3) {
            for x in (2..W - 2).step_by(3) {
                let Some(hit) = hits.hit(x, y) else { continue };
                let (u, v) = ((hit.position.x + 4.0) / 8.0 * 8.0, (hit.position.z + 4.0) / 8.0 * 8.0);
                if (u - u.round()).abs() < 0.15 || (v - v.round()).abs() < 0.15 {
                    continue;
                }
                let k = ((v.floor() as usize).min(7) * 8 + (u.floor() as usize).min(7)) * 4;
                let texel = Vec3::new(map[k] as f32, map[k + 1] as f32, map[k + 2] as f32) / 255.0 * 2.0 - Vec3::ONE;
                let (t, b, normal) = (Vec3::X, Vec3::NEG_Z, Vec3::Y);
                let tilted_normal = (t * texel.x * scale + b * texel.y * scale + normal * texel.z).normalize();
                let e = irradiance(light, hit.position, tilted_normal);
                let flat = irradiance(light, hit.position, Vec3::Y);
                let linear = ALBEDO * (e / std::f32::consts::PI + AMBIENT);
                let want = srgb(linear) * 255.0;
                if (srgb(ALBEDO * (flat / std::f32::consts::PI + AMBIENT)) * 255.0 - want).abs() > 6.0 {
                    tilted += 1;
                }
                // RGBA8 accumulation under the minimums: as in check(), only above 0.05.
                if config == "minimums" && linear < 0.05 {
                    continue;
                }
                let got = rgba[((y * W + x) * 4) as usize] as f32;
                worst = worst.max((got - want).abs());
                assert!(
                    (got - want).abs() <= tolerance,
                    "[{config}, shadows {shadows}] pixel ({x},{y}) at {:?}: {got} vs {want:.2}",
                    hit.position
                );
                checked += 1;
            }
        }
        assert!(checked > 80 && tilted > 20, "[{config}]: only {checked} samples, {tilted} of them visibly tilted");
        eprintln!("normal map [{config}, shadows {shadows}]: {checked} samples ({tilted} tilted), worst {worst:.2}/255");
    }
}

/// A skinned normal-mapped floor turned by its joint draws as the same floor turned rigidly:
/// the tangents go through the skin as positions do (the rigid path is held to the CPU
/// definition above). The turn moves the map under an off-centre light, so a tangent left
/// unskinned shows.
#[test]
fn skinned_normal_maps_turn_with_their_joints() {
    let dir = scratch("normal-map-skinned");
    let turn = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(0.25);
    let render = |name: &str, skinned: bool| {
        let mut g = GltfBuilder::default();
        normal_mapped_floor(&mut g, 1.0, skinned.then_some(turn));
        if !skinned {
            let node = g.json["nodes"].as_array().unwrap().len() - 1;
            g.json["nodes"][node]["rotation"] = json!(turn.to_array());
        }
        gltf_light(&mut g, Light::Point(Vec3::new(1.0, 1.5, -0.5), 4.0, None, None));
        let file = g.write(&dir, name);
        let out = dir.join(format!("{name}.png"));
        let size = format!("{W}x{H}");
        let mut args = vec!["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", &size];
        args.extend(crate::common::LINEAR_FINAL);
        args.extend(["--eye", "0,5,4", "--target", "0,0,0", "--near", "0.1"]);
        run_ok(&args, &[]);
        load_png_rgba(&out).2
    };
    let (rigid, skinned) = (render("rigid", false), render("skinned", true));
    let worst = rigid.iter().zip(&skinned).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
    assert!(worst <= 2, "skinned and rigid normal-mapped floors differ by {worst}/255");
    let lit = rigid.chunks_exact(4).filter(|p| p[0] > 40).count();
    assert!(lit > 1000, "only {lit} lit pixels: the floor is not in view");
}
