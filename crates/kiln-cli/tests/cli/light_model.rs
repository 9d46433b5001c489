//! The OpenGL light model in kiln's units against a CPU evaluation of the same formula:
//! rendered pixels within 2/255 of the encoded CPU value at sample points, for point lights
//! (inverse square with the range window, and OpenGL kc/kl/kq from extras), spot lights and
//! directional lights, with and without shadow volumes (single pass and light passes); its
//! specular half (normalised Blinn-Phong from glTF's metal and roughness, docs/DESIGN.md's
//! Surfaces) with the metallicRoughnessTexture, normal maps and the occlusion texture.

use crate::common::{run_ok, scratch, srgb, GltfBuilder, GL_CONFIGS};
use glam::{Quat, Vec3};
use kiln_testkit::{cast_camera, load_png_rgba, OracleCamera, RayScene};
use serde_json::json;

pub(crate) const W: u32 = 96;
pub(crate) const H: u32 = 72;
pub(crate) const ALBEDO: f32 = 0.6;
pub(crate) const AMBIENT: f32 = 0.03;
/// The roughness of the light tests' dielectric floor: a broad highlight in every light's test.
const ROUGHNESS: f32 = 0.6;
const PI: f32 = std::f32::consts::PI;
/// Every test's camera.
const EYE: Vec3 = Vec3::new(0.0, 5.0, 4.0);

/// What the light model needs of a surface point, as glTF defines it.
#[derive(Clone, Copy)]
struct Surface {
    base: Vec3,
    metallic: f32,
    roughness: f32,
    /// The occlusion texture's R with its strength applied (1: none).
    occlusion: f32,
}

impl Surface {
    fn dielectric(roughness: f32) -> Self {
        Self { base: Vec3::splat(ALBEDO), metallic: 0.0, roughness, occlusion: 1.0 }
    }

    /// F0 = mix(0.04, base, metallic).
    fn f0(&self) -> Vec3 {
        Vec3::splat(0.04).lerp(self.base, self.metallic)
    }

    /// The diffuse albedo: base * (1 - metallic).
    fn diffuse(&self) -> Vec3 {
        self.base * (1.0 - self.metallic)
    }
}

/// The normalised Blinn-Phong lobe as docs/DESIGN.md (Surfaces) writes it: alpha =
/// max(roughness, 1/8)^2, exponent e = 2 / alpha^2 - 2, (e + 8) / (8 pi) (n.h)^e.
fn lobe(n: Vec3, to_light: Vec3, to_eye: Vec3, roughness: f32) -> f32 {
    let a = roughness.max(0.125).powi(2);
    let e = 2.0 / (a * a) - 2.0;
    let h = (to_light + to_eye).normalize();
    n.dot(h).max(1e-4).powf(e) * (e + 8.0) / (8.0 * PI)
}

/// The unit direction from p towards the light.
fn to_light(l: Light, p: Vec3) -> Vec3 {
    match l {
        Light::Point(pos, ..) | Light::Spot(pos, ..) => (pos - p).normalize(),
        Light::Directional(dir, _) => -dir.normalize(),
    }
}

/// Outgoing linear radiance at p (normal n) seen from the eye: diffuse * (E / pi + ambient *
/// occlusion) + F0 * lobe * E. Occlusion touches the ambient term only.
fn radiance(l: Light, s: Surface, p: Vec3, n: Vec3) -> Vec3 {
    let e = irradiance(l, p, n);
    s.diffuse() * (e / PI + AMBIENT * s.occlusion) + s.f0() * lobe(n, to_light(l, p), (EYE - p).normalize(), s.roughness) * e
}

/// The per-vertex light model (Gouraud, as fixed-function OpenGL): irradiance and the
/// specular lobe (with the roughness factor) at the triangle's corners, interpolated, times
/// the pixel's diffuse albedo and F0.
fn radiance_per_vertex(l: Light, s: Surface, corners: [Vec3; 3], barycentric: Vec3, n: Vec3) -> Vec3 {
    let (mut e, mut spec) = (0.0, 0.0);
    for (k, &c) in corners.iter().enumerate() {
        let ek = irradiance(l, c, n);
        e += barycentric[k] * ek;
        spec += barycentric[k] * ek * lobe(n, to_light(l, c), (EYE - c).normalize(), s.roughness);
    }
    s.diffuse() * (e / PI + AMBIENT * s.occlusion) + s.f0() * spec
}

#[derive(Clone, Copy)]
pub(crate) enum Light {
    /// position, intensity, range, OpenGL attenuation
    Point(Vec3, f32, Option<f32>, Option<[f32; 3]>),
    /// position, direction it points, intensity, inner, outer cone, and whether the file is
    /// Blender's (its cone then means Blender's)
    Spot(Vec3, Vec3, f32, f32, f32, bool),
    /// direction it points, intensity
    Directional(Vec3, f32),
}

/// Irradiance at p with normal n, written from the definitions in docs/DESIGN.md (light units).
pub(crate) fn irradiance(l: Light, p: Vec3, n: Vec3) -> f32 {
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
        Light::Spot(pos, dir, i, inner, outer, blender) => {
            let d = (pos - p).length();
            let to_light = (pos - p) / d;
            let cos = n.dot(to_light).max(0.0);
            let c = (-to_light).dot(dir.normalize());
            let e0 = outer.cos();
            let cone = if blender {
                // Blender's spot (its exporter writes inner = outer * (1 - blend)): a smooth
                // step over the blend's share of (cos(outer), 1], times the cosine to the axis
                // (tools/blender/spot_falloff.py measured it in Cycles).
                let spread = (1.0 - inner / outer) * (1.0 - e0);
                let t = ((c - e0) / spread).clamp(0.0, 1.0);
                c * t * t * (3.0 - 2.0 * t)
            } else {
                // glTF's, as kiln documents: smoothstep from cos(outer) to cos(inner).
                let t = ((c - e0) / (inner.cos() - e0)).clamp(0.0, 1.0);
                t * t * (3.0 - 2.0 * t)
            };
            i * cos / (d * d) * cone
        }
        Light::Directional(dir, i) => i * n.dot(-dir.normalize()).max(0.0),
    }
}

pub(crate) fn gltf_light(g: &mut GltfBuilder, l: Light) {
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
        Light::Spot(pos, dir, i, inner, outer, blender) => {
            if blender {
                // What kiln reads Blender's conventions from (import/blender.rs).
                g.json["asset"]["generator"] = json!("Khronos glTF Blender I/O v4.2.0");
            }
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
    let material = json!({"pbrMetallicRoughness": {
        "baseColorFactor": [ALBEDO, ALBEDO, ALBEDO, 1.0], "metallicFactor": 0.0, "roughnessFactor": ROUGHNESS
    }});
    let file = textured_floor(&dir, name, material, &[], light);
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let rays = RayScene::new(&scene);
    let runs: Vec<(&str, &str)> = GL_CONFIGS.iter().flat_map(|(config, _)| [(*config, "off"), (*config, "volumes")]).collect();
    let surface = Surface::dielectric(ROUGHNESS);
    hold_to_oracle(name, &file, &runs, |hit, per_vertex| {
        Some(if per_vertex {
            radiance_per_vertex(light, surface, rays.triangle(hit.triangle).positions, hit.barycentric, Vec3::Y)
        } else {
            radiance(light, surface, hit.position, Vec3::Y)
        })
    });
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
    check("spot", Light::Spot(Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.2, -1.0, 0.1), 20.0, 0.3, 0.6, false));
}

#[test]
fn spot_light_cone_of_a_blender_file_is_blender_s() {
    // The same spot in a file from Blender: its cone is Blender's, as the bake bakes it, so a
    // dynamic or mixed spot lights the floor as its baked light does.
    check("spot-blender", Light::Spot(Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.2, -1.0, 0.1), 20.0, 0.3, 0.6, true));
}

#[test]
fn directional_light() {
    check("sun", Light::Directional(Vec3::new(0.3, -1.0, 0.4), 1.2));
}

/// The normal map of the normal-mapped floor: texel (i, j) (column, row) tilts the normal by
/// ((i - 3.5) / 5, (j - 3.5) / 5) in the tangent frame, encoded as glTF says (xyz * 0.5 + 0.5).
pub(crate) fn bumps() -> Vec<u8> {
    (0..8)
        .flat_map(|j| (0..8).map(move |i| Vec3::new((i as f32 - 3.5) / 5.0, (j as f32 - 3.5) / 5.0, 1.0).normalize()))
        .flat_map(|m| {
            let b = (m * 0.5 + Vec3::splat(0.5)) * 255.0;
            [b.x.round() as u8, b.y.round() as u8, b.z.round() as u8, 255]
        })
        .collect()
}

/// A grey (ALBEDO) dielectric whose normal map is [`bumps`] at `scale`, sampled nearest (the
/// CPU references read its texels as they are); returns the material's index.
pub(crate) fn bumps_material(g: &mut GltfBuilder, scale: f32) -> usize {
    let png = kiln_testkit::gltf::png(8, 8, &bumps());
    let uri = format!("data:image/png;base64,{}", base64::Engine::encode(&base64::engine::general_purpose::STANDARD, &png));
    let image = g.push("images", json!({"uri": uri}));
    let sampler = g.push("samplers", json!({"magFilter": 9728, "minFilter": 9728}));
    let texture = g.push("textures", json!({"source": image, "sampler": sampler}));
    g.push(
        "materials",
        json!({
            "pbrMetallicRoughness": {"baseColorFactor": [ALBEDO, ALBEDO, ALBEDO, 1.0], "metallicFactor": 0.0},
            "normalTexture": {"index": texture, "scale": scale}
        }),
    )
}

/// The normal-mapped floor (8 x 8 m, u along +x, v along +z, no TANGENT) and its node;
/// with `skin_turn`, skinned to one joint turned by that rotation instead of placed rigidly.
pub(crate) fn normal_mapped_floor(g: &mut GltfBuilder, scale: f32, skin_turn: Option<Quat>) {
    let m = bumps_material(g, scale);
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
    normal_map_case(false);
}

/// The same floor read with Blender's conventions (`--units blender`): the diffuse light at the
/// tilted normal is times Cycles' bump shadowing term, written here from its paper (Conty
/// Estevez, Lecocq and Stein, "A Microfacet-Based Shadowing Function to Solve the Bump
/// Terminator Problem", Ray Tracing Gems, 2019: g = Ng.L / (N.L Ng.N), 1 from g = 1 up,
/// -g^3 + g^2 + g below), the specular lobe not.
#[test]
fn normal_maps_of_a_blender_file_have_cycles_bump_shadowing() {
    normal_map_case(true);
}

/// The paper's shadowing term for mapped normal `n` on a surface of normal `ng`, light `l`.
fn bump_shadowing(n: Vec3, ng: Vec3, l: Vec3) -> f32 {
    let g = if n.dot(l) * ng.dot(n) > 0.0 { ng.dot(l) / (n.dot(l) * ng.dot(n)) } else { 0.0 };
    match g {
        g if g >= 1.0 => 1.0,
        g if g <= 0.0 => 0.0,
        g => -g * g * g + g * g + g,
    }
}

fn normal_map_case(blender: bool) {
    let name = if blender { "normal-map-blender" } else { "normal-map" };
    let dir = scratch(name);
    let scale = 0.8;
    let mut g = GltfBuilder::default();
    normal_mapped_floor(&mut g, scale, None);
    let light = Light::Point(Vec3::new(0.5, 1.2, -0.5), 3.0, None, None);
    gltf_light(&mut g, light);
    let file = g.write(&dir, name);
    let cam = floor_camera();
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let hits = cast_camera(&RayScene::new(&scene), &cam);
    let map = bumps();
    // The single pass lights per vertex under the GLES2 minimums (no normal map there, as
    // documented); its light passes are per pixel.
    let runs = [("default", "off"), ("default", "volumes"), ("es2.0", "off"), ("minimums", "volumes")];
    let units: &[&str] = if blender { &["--units", "blender"] } else { &[] };
    for (config, shadows) in runs {
        let rgba = render_floor_with(&file, &dir.join(format!("{config}-{shadows}.png")), config, shadows, units);
        let tolerance = if config == "minimums" { 3.0 } else { 2.0 };
        let (mut checked, mut tilted, mut shadowed, mut worst) = (0, 0, 0, 0.0f32);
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
                // glTF's default roughness (1): the lobe is flat, 0.04 E / pi.
                let surface = Surface::dielectric(1.0);
                let mut linear = radiance(light, surface, hit.position, tilted_normal).x;
                let term = bump_shadowing(tilted_normal, normal, to_light(light, hit.position));
                if blender {
                    let e = irradiance(light, hit.position, tilted_normal);
                    linear -= surface.diffuse().x * e / PI * (1.0 - term);
                    if (srgb(linear) - srgb(radiance(light, surface, hit.position, tilted_normal).x)) * 255.0 < -6.0 {
                        shadowed += 1;
                    }
                }
                let want = srgb(linear) * 255.0;
                if (srgb(radiance(light, surface, hit.position, Vec3::Y).x) * 255.0 - want).abs() > 6.0 {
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
        assert!(!blender || shadowed > 10, "[{config}]: only {shadowed} samples visibly shadowed by the bumps");
        eprintln!(
            "normal map [{config}, shadows {shadows}]: {checked} samples ({tilted} tilted, {shadowed} shadowed), worst {worst:.2}/255"
        );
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

/// The oracles' camera over the 8 x 8 m floor.
pub(crate) fn floor_camera() -> OracleCamera {
    OracleCamera { eye: EYE, target: Vec3::ZERO, up: Vec3::Y, fov_y: 50f32.to_radians(), near: 0.1, width: W, height: H }
}

/// `kiln render` of `file` from the floor camera, linear, into `out`, in one GL configuration
/// with or without shadow volumes; its pixels.
fn render_floor(file: &std::path::Path, out: &std::path::Path, config: &str, shadows: &str) -> Vec<u8> {
    render_floor_with(file, out, config, shadows, &[])
}

/// [`render_floor`] with `extra` flags.
fn render_floor_with(file: &std::path::Path, out: &std::path::Path, config: &str, shadows: &str, extra: &[&str]) -> Vec<u8> {
    let env = GL_CONFIGS.iter().find(|(c, _)| *c == config).unwrap().1;
    let size = format!("{W}x{H}");
    let mut args = vec!["render", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", &size];
    args.extend(crate::common::LINEAR_FINAL);
    args.extend(["--eye", "0,5,4", "--target", "0,0,0", "--near", "0.1", "--shadows", shadows]);
    args.extend(extra);
    run_ok(&args, env);
    load_png_rgba(out).2
}

/// Renders `file` in each (GL configuration, shadows) run and holds every pixel to
/// `want(hit, per_vertex)` (linear RGB; `None` leaves the pixel out), all three channels,
/// within 2/255 (3 in the minimums' light passes, which accumulate in RGBA8, and only above
/// 0.05 there). The minimums' single pass lights per vertex. Returns each run's pixels.
fn hold_to_oracle(
    name: &str,
    file: &std::path::Path,
    runs: &[(&str, &str)],
    want: impl Fn(&kiln_testkit::Hit, bool) -> Option<Vec3>,
) -> Vec<Vec<u8>> {
    let dir = file.parent().unwrap();
    let scene = kiln_scene::load(file, &Default::default()).unwrap();
    let hits = cast_camera(&RayScene::new(&scene), &floor_camera());
    let mut images = Vec::new();
    for &(config, shadows) in runs {
        let rgba = render_floor(file, &dir.join(format!("{name}-{config}-{shadows}.png")), config, shadows);
        // With the GLES2 minimums kiln lights the single pass per vertex (16 fragment vectors
        // cannot hold 8 lights), and light passes accumulate in RGBA8 (no half float): one
        // linear 8-bit step, which encodes to at most about 2/255 above 0.05.
        let minimums = config == "minimums";
        let tolerance = if minimums && shadows == "volumes" { 3.0 } else { 2.0 };
        let (mut checked, mut worst) = (0, 0.0f32);
        for y in 2..H - 2 {
            for x in 2..W - 2 {
                let Some(hit) = hits.hit(x, y) else { continue };
                let Some(linear) = want(hit, minimums && shadows == "off") else { continue };
                for c in 0..3 {
                    if minimums && shadows == "volumes" && linear[c] < 0.05 {
                        continue;
                    }
                    let (got, want) = (rgba[((y * W + x) * 4) as usize + c] as f32, srgb(linear[c]) * 255.0);
                    worst = worst.max((got - want).abs());
                    assert!(
                        (got - want).abs() <= tolerance,
                        "{name} [{config}, shadows {shadows}] pixel ({x},{y}) channel {c} at {:?}: {got} vs {want:.2}",
                        hit.position
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "{name} [{config}, shadows {shadows}]: only {checked} samples");
        eprintln!("{name} [{config}, shadows {shadows}]: {checked} samples, worst {worst:.2}/255");
        images.push(rgba);
    }
    images
}

/// A flat 8 x 8 m floor (u along +x, v along +z) of `material` with `images` as its textures
/// (NEAREST, in order), lit by `light`.
fn textured_floor(dir: &std::path::Path, name: &str, material: serde_json::Value, images: &[Vec<u8>], light: Light) -> std::path::PathBuf {
    let mut g = GltfBuilder::default();
    g.push("samplers", json!({"magFilter": 9728, "minFilter": 9728}));
    for (i, rgba) in images.iter().enumerate() {
        let png = kiln_testkit::gltf::png(8, 8, rgba);
        let uri = format!("data:image/png;base64,{}", base64::Engine::encode(&base64::engine::general_purpose::STANDARD, &png));
        g.push("images", json!({"uri": uri}));
        g.push("textures", json!({"source": i, "sampler": 0}));
    }
    let m = g.push("materials", material);
    let corners = [(-4.0f32, -4.0f32), (-4.0, 4.0), (4.0, 4.0), (4.0, -4.0)];
    let p = g.floats(&corners.iter().flat_map(|&(x, z)| [x, 0.0, z]).collect::<Vec<_>>(), 3);
    let n = g.floats(&[0.0, 1.0, 0.0].repeat(4), 3);
    let uv = g.floats(&corners.iter().flat_map(|&(x, z)| [(x + 4.0) / 8.0, (z + 4.0) / 8.0]).collect::<Vec<_>>(), 2);
    let i = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let attributes = json!({"POSITION": p, "NORMAL": n, "TEXCOORD_0": uv});
    let mesh = g.push("meshes", json!({"primitives": [{"attributes": attributes, "indices": i, "material": m}]}));
    g.push("nodes", json!({"mesh": mesh}));
    gltf_light(&mut g, light);
    g.write(dir, name)
}

/// The texel (column, row) of an 8 x 8 map the floor point p reads, or `None` within 0.15
/// texel of a texel edge (the maps sample NEAREST).
fn floor_texel(p: Vec3) -> Option<usize> {
    let (u, v) = ((p.x + 4.0) / 8.0 * 8.0, (p.z + 4.0) / 8.0 * 8.0);
    if (u - u.round()).abs() < 0.15 || (v - v.round()).abs() < 0.15 {
        return None;
    }
    Some((v.floor() as usize).min(7) * 8 + (u.floor() as usize).min(7))
}

/// A polished copper floor (metallic 1, roughness 0.35, no textures) under a point light:
/// kiln's pixels agree with a CPU Blinn-Phong of the same equations within 2/255 per pixel,
/// and per vertex (the GLES2 minimums' single pass) with the same equations at the corners;
/// the brightest pixel is where the CPU puts the highlight; without the specular half the
/// floor would be black (a metal has no diffuse albedo), so specular that is off fails.
#[test]
fn specular_highlights_sit_where_a_cpu_blinn_phong_puts_them() {
    let name = "specular";
    let dir = scratch(name);
    let copper = Surface { base: Vec3::new(0.95, 0.64, 0.54), metallic: 1.0, roughness: 0.35, occlusion: 1.0 };
    let light = Light::Point(Vec3::new(1.0, 2.0, -1.5), 0.65, None, None);
    let material = json!({"pbrMetallicRoughness": {
        "baseColorFactor": [copper.base.x, copper.base.y, copper.base.z, 1.0], "metallicFactor": 1.0, "roughnessFactor": copper.roughness
    }});
    let file = textured_floor(&dir, name, material, &[], light);
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let rays = RayScene::new(&scene);
    let runs = [("default", "off"), ("default", "volumes"), ("es2.0", "off"), ("minimums", "volumes"), ("minimums", "off")];
    let images = hold_to_oracle(name, &file, &runs, |hit, per_vertex| {
        Some(if per_vertex {
            radiance_per_vertex(light, copper, rays.triangle(hit.triangle).positions, hit.barycentric, Vec3::Y)
        } else {
            radiance(light, copper, hit.position, Vec3::Y)
        })
    });
    // The highlight: the CPU's brightest pixel against each per-pixel run's.
    let hits = cast_camera(&rays, &floor_camera());
    let pixels = || (0..H).flat_map(|y| (0..W).map(move |x| (x, y))).filter_map(|(x, y)| hits.hit(x, y).map(|h| ((x, y), h.position)));
    let brightest = |f: &dyn Fn((u32, u32), Vec3) -> f32| pixels().max_by(|a, b| f(a.0, a.1).total_cmp(&f(b.0, b.1))).unwrap().0;
    let peak_at = brightest(&|_, p| radiance(light, copper, p, Vec3::Y).x);
    let peak = radiance(light, copper, hits.hit(peak_at.0, peak_at.1).unwrap().position, Vec3::Y).x;
    eprintln!("specular: the CPU highlight peaks at {peak} in pixel {peak_at:?}");
    assert!(peak > 0.2 && peak < 0.9, "the CPU highlight peaks at {peak}: not a measurable highlight");
    // It is not where a diffuse peak would be (below the light): the position tests specular.
    let below = brightest(&|_, p| -(p - Vec3::new(1.0, 0.0, -1.5)).length());
    let apart = |a: (u32, u32), b: (u32, u32)| ((a.0 as f32 - b.0 as f32).powi(2) + (a.1 as f32 - b.1 as f32).powi(2)).sqrt();
    assert!(apart(peak_at, below) > 8.0, "highlight {peak_at:?} and the point below the light {below:?} are too close to tell apart");
    for (run, rgba) in runs.iter().zip(&images).filter(|(run, _)| **run != ("minimums", "off")) {
        let got = brightest(&|(x, y), _| rgba[((y * W + x) * 4) as usize] as f32);
        assert!(apart(got, peak_at) <= 1.5, "{run:?}: the highlight peaks at pixel {got:?}, the CPU's at {peak_at:?}");
    }
    // A metal has no diffuse albedo: without the specular half the floor would be black.
    let lit = images[0].chunks_exact(4).filter(|p| p[0] > 60).count();
    assert!(lit > 100, "only {lit} pixels show the highlight");
}

/// The metal-roughness test's maps, texel (i, j) (column, row): B (metal) rises along
/// columns, G (roughness, 0.39 to 0.94) along rows, R (occlusion) scattered.
fn metal_rough_occlusion() -> Vec<u8> {
    (0..8)
        .flat_map(|j: u32| (0..8).map(move |i: u32| [((i * 3 + j * 5) % 8 * 32 + 16) as u8, (100 + j * 20) as u8, (i * 36) as u8, 255]))
        .flatten()
        .collect()
}

/// A normal-mapped floor whose metallicRoughnessTexture varies metal (B) and roughness (G) per
/// texel, with an occlusion texture (its own, or the same texture's R: glTF's packed ORM),
/// under a point light whose range leaves part of the floor to the ambient light alone.
/// Against the CPU light model at each texel's values: within 2/255, the GLES2 minimums
/// included (the single pass per vertex there: factor roughness, flat normal, as documented).
/// The oracle tells apart what a renderer could get wrong: the texture's channels, and
/// occlusion on the direct light (it darkens the ambient term only).
fn metal_roughness_texture_case(packed: bool) {
    let name = if packed { "metal-rough-orm" } else { "metal-rough" };
    let dir = scratch(name);
    let (scale, strength, base) = (0.6, 0.8, Vec3::new(0.8, 0.7, 0.5));
    let orm = metal_rough_occlusion();
    let occlusion_map: Vec<u8> = orm.chunks_exact(4).flat_map(|t| [t[0], t[0], t[0], 255]).collect();
    let mut images = vec![bumps(), orm.clone()];
    if !packed {
        images.push(occlusion_map);
    }
    let material = json!({
        "pbrMetallicRoughness": {
            "baseColorFactor": [base.x, base.y, base.z, 1.0], "metallicFactor": 1.0, "roughnessFactor": 1.0,
            "metallicRoughnessTexture": {"index": 1}
        },
        "normalTexture": {"index": 0, "scale": scale},
        "occlusionTexture": {"index": if packed { 1 } else { 2 }, "strength": strength}
    });
    let light = Light::Point(Vec3::new(0.3, 1.0, -0.3), 1.0, Some(3.5), None);
    let file = textured_floor(&dir, name, material, &images, light);
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let rays = RayScene::new(&scene);
    let map = bumps();
    let surface_at = |k: usize| Surface {
        base,
        metallic: orm[k + 2] as f32 / 255.0,
        roughness: orm[k + 1] as f32 / 255.0,
        occlusion: 1.0 + strength * (orm[k] as f32 / 255.0 - 1.0),
    };
    let tilted = |k: usize| {
        let m = Vec3::new(map[k] as f32, map[k + 1] as f32, map[k + 2] as f32) / 255.0 * 2.0 - Vec3::ONE;
        (Vec3::X * m.x * scale + Vec3::NEG_Z * m.y * scale + Vec3::Y * m.z).normalize()
    };
    // What the wrong models would draw, counted where they differ visibly from the right one.
    let differs = |a: Vec3, b: Vec3| (0..3).any(|c| (srgb(a[c]) - srgb(b[c])).abs() * 255.0 > 6.0);
    let (mut by_factor, mut occluding_direct, mut ignoring_occlusion) = (0, 0, 0);
    let hits = cast_camera(&rays, &floor_camera());
    for h in hits.hits.iter().flatten() {
        let Some(k) = floor_texel(h.position).map(|t| t * 4) else { continue };
        let (s, n, p) = (surface_at(k), tilted(k), h.position);
        let right = radiance(light, s, p, n);
        by_factor += differs(right, radiance(light, Surface { metallic: 1.0, roughness: 1.0, ..s }, p, n)) as u32;
        occluding_direct += differs(right, radiance(light, Surface { occlusion: 1.0, ..s }, p, n) * s.occlusion) as u32;
        ignoring_occlusion += differs(right, radiance(light, Surface { occlusion: 1.0, ..s }, p, n)) as u32;
    }
    eprintln!("{name}: the factors alone differ on {by_factor} pixels, occluded direct light on {occluding_direct}, no occlusion on {ignoring_occlusion}");
    assert!(by_factor > 500 && occluding_direct > 300 && ignoring_occlusion > 300);
    let runs = [("default", "off"), ("default", "volumes"), ("es2.0", "off"), ("minimums", "volumes"), ("minimums", "off")];
    hold_to_oracle(name, &file, &runs, |hit, per_vertex| {
        let k = floor_texel(hit.position)? * 4;
        Some(if per_vertex {
            let s = Surface { roughness: 1.0, ..surface_at(k) };
            radiance_per_vertex(light, s, rays.triangle(hit.triangle).positions, hit.barycentric, Vec3::Y)
        } else {
            radiance(light, surface_at(k), hit.position, tilted(k))
        })
    });
}

#[test]
fn metal_roughness_textures_and_occlusion_in_the_light_model() {
    metal_roughness_texture_case(false);
}

#[test]
fn packed_occlusion_metal_roughness_textures_in_the_light_model() {
    metal_roughness_texture_case(true);
}
