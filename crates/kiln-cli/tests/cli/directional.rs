//! Direction pages (docs/FORMAT.md): a normal-mapped wall baked under a raking light
//! (`--light-mode baked`), rendered, against a CPU reference of the irradiance at each pixel's
//! tilted normal: the light's definition (docs/DESIGN.md, light units) at the normal the map
//! defines, and a uniform sky's closed form for a tilted normal on a wall, πL(1 + cos θ)/2.
//! The same wall baked without direction pages must fail the bounds the directional one holds.

use crate::common::{scratch, GltfBuilder, KilnRun, GL_CONFIGS};
use crate::light_model::ALBEDO;
use glam::{Quat, Vec3};
use kiln_testkit::{cast_camera, OracleCamera, RayScene};
use serde_json::json;
use std::path::{Path, PathBuf};

const W: u32 = 96;
const H: u32 = 72;
const PI: f32 = std::f32::consts::PI;
const EYE: Vec3 = Vec3::new(0.0, 2.0, 4.5);
/// The spot light: at the wall's left, close to it, pointing along it.
const SPOT_AT: Vec3 = Vec3::new(-2.6, 2.0, 0.7);
const SPOT_DIR: Vec3 = Vec3::new(1.0, 0.0, -0.25);
const SPOT_I: f32 = 30.0;
const SPOT_CONE: (f32, f32) = (0.5, 1.2);

/// A 4 x 4 m wall in the plane z = 0 facing +z (x in [-2, 2], y in [0, 4]), u along +x and
/// v down it (so the map's green, up the image, is +y), no TANGENT; the spot beside it.
fn wall(dir: &Path) -> PathBuf {
    let g = wall_and_spot();
    g.write(dir, "wall")
}

/// [`wall`]'s glTF, to add to.
fn wall_and_spot() -> GltfBuilder {
    let mut g = GltfBuilder::default();
    // The light model tests' normal map (texel (i, j) tilts the normal by ((i - 3.5) / 5,
    // (j - 3.5) / 5), up to 35 degrees), at glTF's default scale.
    let m = crate::light_model::bumps_material(&mut g, 1.0);
    let corners = [(-2.0f32, 0.0f32), (2.0, 0.0), (2.0, 4.0), (-2.0, 4.0)];
    let p = g.floats(&corners.iter().flat_map(|&(x, y)| [x, y, 0.0]).collect::<Vec<_>>(), 3);
    let n = g.floats(&[0.0, 0.0, 1.0].repeat(4), 3);
    let uv = g.floats(&corners.iter().flat_map(|&(x, y)| [(x + 2.0) / 4.0, (4.0 - y) / 4.0]).collect::<Vec<_>>(), 2);
    let i = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
    let mesh = g.push(
        "meshes",
        json!({"primitives": [{"attributes": {"POSITION": p, "NORMAL": n, "TEXCOORD_0": uv}, "indices": i, "material": m}]}),
    );
    g.push("nodes", json!({"mesh": mesh}));
    let q = Quat::from_rotation_arc(Vec3::NEG_Z, SPOT_DIR.normalize());
    g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    g.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "spot", "intensity": SPOT_I, "spot": {"innerConeAngle": SPOT_CONE.0, "outerConeAngle": SPOT_CONE.1}}
    ]}});
    g.push(
        "nodes",
        json!({"translation": SPOT_AT.to_array(), "rotation": q.to_array(), "extensions": {"KHR_lights_punctual": {"light": 0}}}),
    );
    g
}

/// The spot's irradiance at p for normal n (docs/DESIGN.md: I cos θ / d², the cone's
/// smoothstep from cos outer to cos inner); nothing shadows the wall.
fn spot(p: Vec3, n: Vec3) -> f32 {
    let d = (SPOT_AT - p).length();
    let to_light = (SPOT_AT - p) / d;
    let c = (-to_light).dot(SPOT_DIR.normalize());
    let (e0, e1) = (SPOT_CONE.1.cos(), SPOT_CONE.0.cos());
    let t = ((c - e0) / (e1 - e0)).clamp(0.0, 1.0);
    SPOT_I * n.dot(to_light).max(0.0) / (d * d) * t * t * (3.0 - 2.0 * t)
}

/// The tilted normal at wall point p, from the map's definition (NEAREST texel), or `None`
/// near a texel's edge (where the rasteriser may pick either).
fn tilted(map: &[u8], p: Vec3) -> Option<Vec3> {
    let (u, v) = ((p.x + 2.0) / 4.0 * 8.0, (4.0 - p.y) / 4.0 * 8.0);
    if (u - u.round()).abs() < 0.15 || (v - v.round()).abs() < 0.15 || !(0.0..8.0).contains(&u) || !(0.0..8.0).contains(&v) {
        return None;
    }
    let k = ((v.floor() as usize) * 8 + u.floor() as usize) * 4;
    let m = Vec3::new(map[k] as f32, map[k + 1] as f32, map[k + 2] as f32) / 255.0 * 2.0 - Vec3::ONE;
    Some((Vec3::X * m.x + Vec3::Y * m.y + Vec3::Z * m.z).normalize())
}

/// The p50 and p90 of the relative error of `rgba` (linear final view, sRGB bytes) against
/// albedo x E/pi at each pixel's tilted normal (the spot's, plus `soft`: the soft light's E/pi
/// at a normal; plus the dielectric's F0 lobe of the spot), over pixels the reference holds
/// brighter than 2% of the frame's brightest; and how many pixels the normal map tilts
/// visibly (10% or more).
fn errors(rgba: &[u8], cam: &OracleCamera, rays: &RayScene, soft: &dyn Fn(Vec3) -> f32) -> (f32, f32, usize) {
    let map = crate::light_model::bumps();
    let hits = cast_camera(rays, cam);
    let mut samples = Vec::new();
    for y in 1..H - 1 {
        for x in 1..W - 1 {
            let Some(hit) = hits.hit(x, y) else { continue };
            let Some(n) = tilted(&map, hit.position) else { continue };
            let e_over_pi = |n: Vec3| spot(hit.position, n) / PI + soft(n);
            // glTF's default roughness (1) makes the punctual light's lobe flat: F0 E / pi.
            let radiance = |n: Vec3| ALBEDO * e_over_pi(n) + 0.04 * spot(hit.position, n) / PI;
            samples.push((radiance(n), radiance(Vec3::Z), rgba[((y * W + x) * 4) as usize]));
        }
    }
    // What the 8-bit output holds: below 1 (the brightest, nearest the spot, clip).
    samples.retain(|s| s.0 < 0.98);
    let brightest = samples.iter().map(|s| s.0).fold(0.0f32, f32::max);
    let linear = kiln_testkit::linear_from_srgb8;
    let mut rel: Vec<f32> = Vec::new();
    let mut tilted_visibly = 0;
    for &(want, flat, got) in &samples {
        // Below 2% of the brightest the sRGB bytes' steps are too coarse to judge by.
        if want < 0.02 * brightest {
            continue;
        }
        rel.push((linear(got) - want).abs() / want);

        tilted_visibly += usize::from((flat - want).abs() > 0.1 * want);
    }
    assert!(rel.len() > 500, "only {} pixels to judge", rel.len());
    rel.sort_by(f32::total_cmp);
    let q = |f: f32| rel[((rel.len() as f32 * f) as usize).min(rel.len() - 1)];
    (q(0.5), q(0.9), tilted_visibly)
}

/// Bakes the wall (`args` added) and renders it linear in each GL configuration; the
/// (config, p50, p90, visibly tilted) of each.
fn bake_and_judge(name: &str, bake_args: &[&str], soft: &dyn Fn(Vec3) -> f32) -> Vec<(&'static str, f32, f32, usize)> {
    let dir = scratch(name);
    let input = wall(&dir);
    let baked = dir.join("baked.glb");
    let base = ["--bounces", "0", "--texels-per-unit", "16", "--no-world-maps"];
    let mode = if bake_args.contains(&"--light-mode") { [].as_slice() } else { ["--light-mode", "baked"].as_slice() };
    KilnRun::bake(&input, &baked).args(base).args(mode).args(bake_args).run_ok();
    let scene = kiln_scene::load(&baked, &Default::default()).unwrap();
    let rays = RayScene::new(&scene);
    let cam =
        OracleCamera { eye: EYE, target: Vec3::new(0.0, 2.0, 0.0), up: Vec3::Y, fov_y: 50f32.to_radians(), near: 0.1, width: W, height: H };
    GL_CONFIGS
        .iter()
        .map(|&(config, env)| {
            let out = dir.join(format!("{config}.png"));
            let rgba = KilnRun::render(&baked, &out).linear().size(W, H).camera(EYE, cam.target, 50.0).env(env).rgba();
            let (p50, p90, visible) = errors(&rgba, &cam, &rays, soft);
            eprintln!("{name} [{config}]: p50 {:.2}%, p90 {:.2}% ({visible} pixels visibly tilted)", p50 * 100.0, p90 * 100.0);
            (config, p50, p90, visible)
        })
        .collect()
}

/// A raking spot alone: the punctual light's direction makes the baked light exact at any
/// normal (to the lightmap's bilinear interpolation), in every GL configuration, the GLES2
/// minimums included; without direction pages the same wall is off by far more.
#[test]
fn direction_pages_light_normal_maps_under_a_baked_spot_as_the_cpu_does() {
    for (config, p50, p90, visible) in bake_and_judge("directional-spot", &[], &|_| 0.0) {
        assert!(visible > 300, "[{config}] the map tilts only {visible} pixels visibly");
        assert!(p50 <= 0.02 && p90 <= 0.05, "[{config}] p50 {p50}, p90 {p90}");
    }
    for (config, p50, p90, _) in bake_and_judge("flat-spot", &["--directional", "off"], &|_| 0.0) {
        assert!(p90 > 0.15 && p50 > 0.05, "[{config}] a flat bake scores p50 {p50}, p90 {p90}: the test cannot tell");
    }
}

/// A uniform sky beside the spot: the soft light at a tilted normal is the closed form for a
/// wall's hemisphere, L (1 + cos θ) / 2 as E/pi, within the sampler's noise.
#[test]
fn direction_pages_turn_a_skys_light_by_the_hemisphere_a_tilted_normal_sees() {
    let sky = 0.4;
    let args = ["--sky", "0.4,0.4,0.4", "--quality", "draft"];
    let even = |n: Vec3| sky * (1.0 + n.dot(Vec3::Z)) * 0.5;
    for (config, p50, p90, _) in bake_and_judge("directional-sky", &args, &even) {
        assert!(p50 <= 0.03 && p90 <= 0.07, "[{config}] p50 {p50}, p90 {p90}");
    }
}

/// The spot as a mixed light (kiln's default mode): its direct light is a layer of its own,
/// which the base pass adds turned by the spot's own direction (the layer is that light's
/// E/pi at the surface's normal, shadows included), so the wall matches the CPU as the
/// baked spot's does.
#[test]
fn a_mixed_lights_layer_turns_to_normal_maps_by_its_lights_direction() {
    for (config, p50, p90, visible) in bake_and_judge("directional-mixed", &["--light-mode", "mixed", "--directional", "on"], &|_| 0.0) {
        assert!(visible > 300, "[{config}] the map tilts only {visible} pixels visibly");
        assert!(p50 <= 0.02 && p90 <= 0.05, "[{config}] p50 {p50}, p90 {p90}");
    }
}

/// Four mixed lights fill the base pass's units, so it draws their layers flat (no unit is
/// left for the normal map); a dynamic box's shadow volume then takes the spot's layer out
/// of the wall, and must take out exactly what the base pass drew: flat too. Inside the
/// box's shadow (a ray-cast oracle) the spot leaves nothing. (Turned to the normal map, as
/// the take-out once did on its own, it left the bumps' slopes away from the spot lit.)
#[test]
fn a_shadows_take_out_turns_as_its_base_pass_did() {
    let dir = scratch("directional-take-out");
    let mut g = wall_and_spot();
    // Three more mixed lights behind the wall: layers of their own that light nothing seen.
    let lights = g.json["extensions"]["KHR_lights_punctual"]["lights"].as_array_mut().unwrap();
    lights.extend((0..3).map(|_| json!({"type": "point", "intensity": 5.0})));
    for (k, at) in [[-1.0, 1.0, -2.0], [1.0, 3.0, -2.0], [0.0, 2.0, -3.0]].into_iter().enumerate() {
        g.push("nodes", json!({"translation": at, "extensions": {"KHR_lights_punctual": {"light": k + 1}}}));
    }
    let grey = g.push("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0]}}));
    // Between the spot and the wall: its shadow falls at about x = 0.4..1.8.
    let box_at = Vec3::new(-1.3, 2.0, 0.45);
    crate::shadows::add_box(&mut g, box_at, Vec3::splat(0.15), &[], grey);
    let last = g.json["nodes"].as_array().unwrap().len() - 1;
    g.json["nodes"][last]["extras"] = json!({"dynamic": true});
    let input = g.write(&dir, "wall-box");
    let baked = dir.join("baked.glb");
    let args = ["--bounces", "0", "--texels-per-unit", "16", "--no-world-maps", "--light-mode", "mixed", "--directional", "on"];
    KilnRun::bake(&input, &baked).args(args).run_ok();
    let scene = kiln_scene::load(&baked, &Default::default()).unwrap();
    let layers = scene.baked.as_ref().map_or(0, |b| b.layers.len());
    assert_eq!(layers, 5, "the baked layer and one layer per mixed light");
    let rays = RayScene::new(&scene);
    let cam =
        OracleCamera { eye: EYE, target: Vec3::new(0.0, 2.0, 0.0), up: Vec3::Y, fov_y: 50f32.to_radians(), near: 0.1, width: W, height: H };
    let image = cast_camera(&rays, &cam);
    let oracle = crate::common::ShadowOracle::new(&rays, &image, &cam, SPOT_AT, 4.0);
    for &(config, env) in GL_CONFIGS {
        let out = dir.join(format!("{config}.png"));
        let rgba = KilnRun::render(&baked, &out).linear().size(W, H).camera(EYE, cam.target, 50.0).env(env).rgba();
        let (mut shadowed, mut lit) = (Vec::new(), Vec::new());
        for (i, hit) in image.hits.iter().enumerate() {
            let (Some(hit), Some(sees)) = (hit, oracle.lit[i]) else { continue };
            // The wall's own pixels, away from shadow edges and where the spot is not faint.
            if hit.position.z.abs() > 1e-3 || oracle.excluded[i] || spot(hit.position, Vec3::Z) < 0.1 {
                continue;
            }
            let got = kiln_testkit::linear_from_srgb8(rgba[i * 4]);
            if sees {
                lit.push(got)
            } else {
                shadowed.push(got)
            }
        }
        assert!(shadowed.len() > 100 && lit.len() > 500, "[{config}] {} shadowed, {} lit pixels", shadowed.len(), lit.len());
        lit.sort_by(f32::total_cmp);
        shadowed.sort_by(f32::total_cmp);
        let lit_p50 = lit[lit.len() / 2];
        let worst = shadowed[shadowed.len() * 99 / 100];
        eprintln!("[{config}] shadowed p99 {worst:.4} against the lit wall's median {lit_p50:.4} ({} pixels)", shadowed.len());
        assert!(worst <= 0.02 * lit_p50, "[{config}] the take-out leaves {worst:.4} of the spot's light in its shadow (lit: {lit_p50:.4})");
    }
}

/// The moments over the wall's own hemisphere (facing +z) of `--sky-gradient 0,0,0:Z,Z,Z`
/// (radiance Z times the sine of the elevation, none below the horizon), by the midpoint
/// rule: ∫ L cos θ, ∫ L ω, ∫ L; and E/pi at normal `n`, the integral of L max(n.ω, 0) / pi.
fn sky_from_above(zenith: f32, n: Vec3) -> (f32, Vec3, f32, f32) {
    let (rings, steps) = (90, 180);
    let (mut e, mut v, mut r, mut at) = (0.0f64, [0.0f64; 3], 0.0f64, 0.0f64);
    for i in 0..rings {
        let theta = (i as f32 + 0.5) / rings as f32 * PI * 0.5;
        for j in 0..steps {
            let phi = (j as f32 + 0.5) / steps as f32 * PI * 2.0;
            let w = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
            let l = (zenith * w.y.max(0.0) * theta.sin() * (PI * 0.5 / rings as f32) * (PI * 2.0 / steps as f32)) as f64;
            e += l * w.z as f64;
            r += l;
            for k in 0..3 {
                v[k] += l * w[k] as f64;
            }
            at += l * n.dot(w).max(0.0) as f64;
        }
    }
    (e as f32, Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32), r as f32, at as f32 / PI)
}

/// A sky bright at the zenith and black at the horizon beside the spot: the wall's soft light
/// all comes from above, which the soft direction page turns by its L1 gradient. Against the
/// Rust decoder (`kiln_scene::directional`, the GLSL's twin) fed the sky's exact moments,
/// tightly: the page, the bake's gather and the shader are the format's equation. Against the
/// numerical integral at each tilted normal (an independent reference), within what L1 can
/// do for light this one-sided at the map's tilts (up to 45 degrees: it cannot follow E to
/// zero where a normal turns from the sky), where the even hemisphere's rule misses by far
/// more. In every GL configuration (the GLES2 minimums too: the page takes unit 4 there).
#[test]
fn soft_direction_pages_turn_a_sky_from_above_by_where_its_light_comes_from() {
    let zenith = 0.8;
    let args = ["--sky-gradient", "0,0,0:0.8,0.8,0.8", "--quality", "draft"];
    let (e, v, r, _) = sky_from_above(zenith, Vec3::Z);
    let deviation = kiln_scene::directional::soft_deviation(e, v, r, Vec3::Z);
    let decoded = |n: Vec3| e / PI * kiln_scene::directional::soft_turn(deviation, n, Vec3::Z);
    for (config, p50, p90, _) in bake_and_judge("soft-sky-decoder", &args, &decoded) {
        assert!(p50 <= 0.02 && p90 <= 0.05, "[{config}] against the decoder: p50 {p50}, p90 {p90}");
    }
    let exact = |n: Vec3| sky_from_above(zenith, n).3;
    for (config, p50, p90, _) in bake_and_judge("soft-sky-exact", &args, &exact) {
        assert!(p50 <= 0.05 && p90 <= 0.16, "[{config}] against the integral: p50 {p50}, p90 {p90}");
    }
    // The even rule over the same sky, at the map's 64 normals: E at n0 turned by
    // (1 + cos) / 2 misses by far more than the page's turn does.
    let map = crate::light_model::bumps();
    let (mut even, mut turned): (Vec<f32>, Vec<f32>) = (0..64)
        .map(|k| {
            let n = (Vec3::new(map[k * 4] as f32, map[k * 4 + 1] as f32, map[k * 4 + 2] as f32) / 255.0 * 2.0 - Vec3::ONE).normalize();
            let want = exact(n);
            ((e / PI * (1.0 + n.z) * 0.5 - want).abs() / want, (decoded(n) - want).abs() / want)
        })
        .unzip();
    even.sort_by(f32::total_cmp);
    turned.sort_by(f32::total_cmp);
    eprintln!(
        "at the map's normals: the even rule p50 {:.1}% p90 {:.1}%, the page's turn p50 {:.1}% p90 {:.1}%",
        even[32] * 100.0,
        even[57] * 100.0,
        turned[32] * 100.0,
        turned[57] * 100.0
    );
    assert!(even[57] > 3.0 * turned[57] && even[32] > 3.0 * turned[32], "the even rule is not far worse: the test cannot tell");
}
