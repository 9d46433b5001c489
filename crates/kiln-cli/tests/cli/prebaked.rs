//! Rendering a baked file: static surfaces show albedo times the lightmap decoded on the CPU
//! (within 2/255); with no dynamic caster, shadow volumes change nothing (static shadows come
//! from the bake and are never drawn twice); a dynamic caster removes only its own light's
//! contribution, keeping the other light and the indirect light exactly.

use crate::common::{run_ok, scratch, srgb, GltfBuilder, KilnRun, GL_CONFIGS};
use glam::{Vec2, Vec3};
use kiln_testkit::{asset, cast_camera, dilate, load_png_rgba, OracleCamera, RayScene};
use serde_json::json;
use std::path::{Path, PathBuf};

const W: u32 = 192;
const H: u32 = 144;
const ALBEDO: f32 = 0.8;

/// A floor and a box, a mixed light and a baked one; baked small and quick.
fn baked_yard(dir: &Path) -> PathBuf {
    let mut g = GltfBuilder::default();
    let m = g.push("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [ALBEDO, ALBEDO, ALBEDO, 1.0], "metallicFactor": 0.0}}));
    let quad = |g: &mut GltfBuilder, p: &[f32], n: [f32; 3]| {
        let pos = g.floats(p, 3);
        let nrm = g.floats(&n.repeat(4), 3);
        let idx = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
        json!({"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx, "material": m})
    };
    let floor = quad(&mut g, &[-3.0, 0.0, -3.0, -3.0, 0.0, 3.0, 3.0, 0.0, 3.0, 3.0, 0.0, -3.0], [0.0, 1.0, 0.0]);
    let mesh = g.push("meshes", json!({"primitives": [floor]}));
    g.push("nodes", json!({"mesh": mesh}));
    // A box: five quads (no bottom), closed enough to shadow.
    let (l, h) = (0.5f32, 1.0f32);
    let faces: [([f32; 12], [f32; 3]); 5] = [
        ([-l, h, -l, -l, h, l, l, h, l, l, h, -l], [0.0, 1.0, 0.0]),
        ([-l, 0.0, l, l, 0.0, l, l, h, l, -l, h, l], [0.0, 0.0, 1.0]),
        ([l, 0.0, -l, -l, 0.0, -l, -l, h, -l, l, h, -l], [0.0, 0.0, -1.0]),
        ([l, 0.0, l, l, 0.0, -l, l, h, -l, l, h, l], [1.0, 0.0, 0.0]),
        ([-l, 0.0, -l, -l, 0.0, l, -l, h, l, -l, h, -l], [-1.0, 0.0, 0.0]),
    ];
    let prims: Vec<_> = faces.iter().map(|(p, n)| quad(&mut g, p, *n)).collect();
    let boxm = g.push("meshes", json!({"primitives": prims}));
    g.push("nodes", json!({"mesh": boxm}));
    g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    g.json["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "point", "intensity": 12.0, "color": [1.0, 0.9, 0.8], "extras": {"light_mode": "mixed"}},
        {"type": "point", "intensity": 8.0, "color": [0.7, 0.8, 1.0], "extras": {"light_mode": "mixed"}}
    ]}});
    g.push("nodes", json!({"translation": [-1.5, 2.5, 1.0], "extensions": {"KHR_lights_punctual": {"light": 0}}}));
    g.push("nodes", json!({"translation": [2.0, 2.0, -1.5], "extensions": {"KHR_lights_punctual": {"light": 1}}}));
    let src = g.write(dir, "yard");
    let out = dir.join("yard.baked.glb");
    KilnRun::bake(&src, &out)
        .args(["--texels-per-unit", "8", "--samples", "16", "--area-samples", "4", "--bounces", "1", "--no-world-maps"])
        .run_ok();
    out
}

/// The exact lookup a filtered lightmap stands for: the bilinear interpolation of the four
/// nearest texels' decoded E/pi (clamped at the page's edges).
fn sample_decoded(texels: &[Vec3], (w, h): (u32, u32), uv: Vec2) -> Vec3 {
    let (fw, fh) = (w as f32, h as f32);
    let (fx, fy) = ((uv.x * fw - 0.5).clamp(0.0, fw - 1.0), (uv.y * fh - 0.5).clamp(0.0, fh - 1.0));
    let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
    let at = |x: u32, y: u32| texels[(y * w + x) as usize];
    (at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx) * (1.0 - ty) + (at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx) * ty
}

/// A layer's page decoded to E/pi.
fn decoded_page(scene: &kiln_scene::Scene, image: usize, range: f32) -> Vec<Vec3> {
    let img = &scene.images[image];
    img.rgba8.chunks_exact(4).map(|px| Vec3::from(kiln_scene::rgbm::decode([px[0], px[1], px[2], px[3]], range))).collect()
}

/// Per pixel of the camera, the lightmapped static surface's page and lightmap UV there.
fn page_uvs(scene: &kiln_scene::Scene, cam: &OracleCamera) -> (Vec<Option<(usize, Vec2)>>, Vec<bool>) {
    let baked = scene.baked.as_ref().expect("a baked file");
    let rays = RayScene::new(scene);
    let image = cast_camera(&rays, cam);
    let edges = dilate(&image.edge_mask(), W, H, 2);
    let uvs = image
        .hits
        .iter()
        .map(|h| {
            let h = h.as_ref()?;
            let tri = rays.triangle(h.triangle);
            let inst = baked.instances.iter().find(|i| i.node == tri.node)?;
            let prim = &scene.meshes[tri.mesh].primitives[tri.primitive];
            let uv1 = prim.uv1.as_ref()?;
            let idx = &prim.indices[tri.index * 3..tri.index * 3 + 3];
            let b = h.barycentric;
            let uv = uv1[idx[0] as usize] * b.x + uv1[idx[1] as usize] * b.y + uv1[idx[2] as usize] * b.z;
            let so = inst.scale_offset;
            Some((inst.page, uv * Vec2::new(so.x, so.y) + Vec2::new(so.z, so.w)))
        })
        .collect();
    (uvs, edges)
}

/// The CPU's answer per pixel: the static surface's lightmapped light for the given layers,
/// looked up exactly (decoded, then interpolated), times the surface's albedo.
fn expected(scene: &kiln_scene::Scene, cam: &OracleCamera, layers: &[bool]) -> (Vec<Option<f32>>, Vec<bool>) {
    expected_times(scene, cam, layers, ALBEDO)
}

/// [`expected`] with the light times `albedo` (1: the light alone, the diffuse-light view).
fn expected_times(scene: &kiln_scene::Scene, cam: &OracleCamera, layers: &[bool], albedo: f32) -> (Vec<Option<f32>>, Vec<bool>) {
    let baked = scene.baked.as_ref().expect("a baked file");
    let (uvs, edges) = page_uvs(scene, cam);
    let pages: Vec<Vec<Vec3>> = (0..baked.page_sizes.len())
        .map(|p| {
            let mut sum = vec![Vec3::ZERO; (baked.page_sizes[p].0 * baked.page_sizes[p].1) as usize];
            for (layer, on) in baked.layers.iter().zip(layers) {
                if *on {
                    for (s, v) in sum.iter_mut().zip(decoded_page(scene, layer.pages[p], layer.range)) {
                        *s += v;
                    }
                }
            }
            sum
        })
        .collect();
    let values = uvs
        .iter()
        .map(|at| {
            let (page, uv) = (*at)?;
            let e = sample_decoded(&pages[page], baked.page_sizes[page], uv);
            Some(srgb(albedo * e.x) * 255.0)
        })
        .collect();
    (values, edges)
}

/// `kiln render` from [`camera`]'s view with the final view linear; the PNG's pixels.
fn render(file: &Path, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Vec<u8> {
    let c = camera();
    KilnRun::render(file, out).linear().size(W, H).camera(c.eye, c.target, 50.0).args(["--near", "0.05"]).args(extra).env(env).rgba()
}

fn camera() -> OracleCamera {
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
fn static_surfaces_show_albedo_times_the_decoded_lightmap() {
    hold_statics_to_the_decoded_lightmap("prebaked-static", &[], ALBEDO);
}

/// `--view diffuse-light` of a baked file: on static surfaces, the decoded lightmap (every
/// layer, as the final view's base pass sums them) without the albedo, in every GL
/// configuration, with and without shadow volumes.
#[test]
fn the_diffuse_light_view_shows_the_decoded_lightmap_without_albedo() {
    hold_statics_to_the_decoded_lightmap("prebaked-diffuse-light", &["--view", "diffuse-light"], 1.0);
}

/// Renders the yard (with `view` flags) in every GL configuration, with and without shadow
/// volumes, and holds its static surfaces to `albedo` times the decoded lightmap: 99% of
/// pixels within 2/255 (3 under the minimums), none beyond twice that.
fn hold_statics_to_the_decoded_lightmap(name: &str, view: &[&str], albedo: f32) {
    let dir = scratch(name);
    let file = baked_yard(&dir);
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let layers = scene.baked.as_ref().unwrap().layers.len();
    assert_eq!(layers, 3, "a baked layer and one per mixed light");
    let (want, edges) = expected_times(&scene, &camera(), &vec![true; layers], albedo);
    for (config, env) in GL_CONFIGS {
        for shadows in ["volumes", "off"] {
            let extra = [&["--shadows", shadows][..], view].concat();
            let rgba = render(&file, &dir.join(format!("{config}-{shadows}.png")), &extra, env);
            let (mut n, mut within, mut worst) = (0, 0, 0.0f32);
            // RGBA8 accumulation under the minimums: one linear step, as in the light-model test.
            let tolerance = if *config == "minimums" { 3.0 } else { 2.0 };
            for (i, w) in want.iter().enumerate() {
                let Some(w) = w else { continue };
                if edges[i] || (*config == "minimums" && *w < 60.0) {
                    continue;
                }
                let got = rgba[i * 4] as f32;
                let err = (got - w).abs();
                worst = worst.max(err);
                // Beyond the tolerance only by the GPU's 8-bit filter weights, never by more.
                assert!(err <= 2.0 * tolerance, "[{config}, shadows {shadows}] pixel {} {}: {got} vs {w:.2}", i as u32 % W, i as u32 / W);
                within += (err <= tolerance) as usize;
                n += 1;
            }
            assert!(n > 6000, "[{config}] only {n} pixels compared");
            let frac = within as f64 / n as f64;
            eprintln!("[{config}, shadows {shadows}] {n} pixels, {:.2}% within {tolerance}/255, worst {worst:.2}/255", frac * 100.0);
            assert!(frac >= 0.99, "[{config}, shadows {shadows}] only {:.2}% of pixels within {tolerance}/255", frac * 100.0);
        }
    }
}

/// Dim light far below its layer's range (a shadowed wall beside sunlight: 0.3% to 3% of
/// it), a little noisy as a bake leaves it, seen through the lightmap view against the decoded
/// texels interpolated. Filtering the file's RGBM bytes and decoding afterwards draws thin
/// contour lines where neighbouring texels' multipliers differ (p99 2.8%, max 4.6% here on
/// llvmpipe). kiln uploads half floats where they filter (p99 0.45%) and otherwise the cubed
/// RGBM form (p99 1.9%, max 2.8%, with llvmpipe's 8-bit filtering); the second runs with the
/// half-float filtering extension hidden (and half-float accumulation kept, so that the
/// comparison sees the light map, not an RGBA8 target's steps).
#[test]
fn dim_light_far_below_the_range_filters_without_contour_lines() {
    const RANGE: f32 = 2000.0;
    let dir = scratch("prebaked-dim");
    let mut scene = kiln_scene::load(baked_yard(&dir), &Default::default()).unwrap();
    let mut baked = scene.baked.take().unwrap();
    baked.rgbm_range = RANGE;
    let mut pages = Vec::new();
    for (l, layer) in baked.layers.iter_mut().enumerate() {
        layer.range = RANGE;
        for (p, &image) in layer.pages.iter().enumerate() {
            let (w, h) = baked.page_sizes[p];
            // A gradient over a decade along x, with 1% of hashed noise (so multipliers of
            // neighbours differ as in a bake) on the first layer; the others black.
            let texels: Vec<Vec3> = (0..w * h)
                .map(|i| {
                    let (x, y) = (i % w, i / w);
                    let noise = ((x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663)) % 1000) as f32 / 1000.0 - 0.5;
                    let f = 0.003 * 10f32.powf(x as f32 / w as f32) * (1.0 + 0.3 * y as f32 / h as f32) * (1.0 + 0.02 * noise);
                    if l == 0 {
                        Vec3::new(1.0, 0.85, 0.7) * f * RANGE
                    } else {
                        Vec3::ZERO
                    }
                })
                .collect();
            scene.images[image].rgba8 = texels.iter().flat_map(|v| kiln_scene::rgbm::encode(v.to_array(), RANGE)).collect();
            if l == 0 {
                pages.push(decoded_page(&scene, image, RANGE));
            }
        }
    }
    let sizes = baked.page_sizes.clone();
    scene.baked = Some(baked);
    let cam = camera();
    let (uvs, edges) = page_uvs(&scene, &cam);
    let ctx = kiln_gl::HeadlessContext::new().expect("a headless GLES2 context");
    let camera =
        kiln_scene::Camera::look_at(cam.eye, cam.target, cam.up, kiln_scene::Projection::Perspective { fov_y: cam.fov_y, near: cam.near })
            .unwrap();
    let queried = kiln_gl::Capabilities::query(ctx.gl(), false);
    assert!(queried.half_float_linear_textures() && queried.half_float_target(), "llvmpipe filters and renders half floats");
    let mut bytes_only = queried.clone();
    bytes_only.extensions.remove("GL_OES_texture_half_float_linear");
    for (what, caps, p99, max) in [("half floats", queried, 0.75, 1.0), ("cubed RGBM", bytes_only, 2.2, 3.5)] {
        let mut renderer = kiln_render::Renderer::new(ctx.gl().clone(), caps);
        let gpu = renderer.upload(&scene).unwrap();
        let mut frame = kiln_render::FrameSettings::new(W, H, camera);
        frame.view = kiln_render::View::Lightmap;
        let image = renderer.render_linear(&scene, &gpu, &frame).unwrap();
        let mut errors: Vec<f32> = uvs
            .iter()
            .zip(&edges)
            .zip(&image.pixels)
            .filter_map(|((at, edge), px)| {
                let (page, uv) = (*at)?;
                let want = sample_decoded(&pages[page], sizes[page], uv).x;
                (!edge).then(|| (px[0] / want - 1.0).abs())
            })
            .collect();
        assert!(errors.len() > 6000, "only {} pixels compared", errors.len());
        errors.sort_by(f32::total_cmp);
        let at = |q: f64| errors[((errors.len() - 1) as f64 * q) as usize] * 100.0;
        eprintln!("[{what}] {} pixels: relative error median {:.3}%, p99 {:.3}%, max {:.3}%", errors.len(), at(0.5), at(0.99), at(1.0));
        assert!(at(0.99) < p99 && at(1.0) < max, "[{what}] relative error p99 {:.3}%, max {:.3}%", at(0.99), at(1.0));
    }
}

#[test]
fn without_dynamic_casters_volumes_change_nothing() {
    // The box's shadow is in the bake: a mixed light must not shadow it again.
    let dir = scratch("prebaked-static-shadow");
    let file = baked_yard(&dir);
    for (config, env) in GL_CONFIGS {
        let on = render(&file, &dir.join(format!("{config}-on.png")), &["--shadows", "volumes", "--stats"], env);
        let off = render(&file, &dir.join(format!("{config}-off.png")), &["--shadows", "off"], env);
        assert_eq!(on, off, "[{config}] shadow volumes changed a baked scene without dynamic casters");
    }
}

#[test]
fn a_dynamic_caster_removes_only_its_lights_contribution() {
    let man = asset("CesiumMan/CesiumMan.glb");
    let dir = scratch("prebaked-dynamic");
    let file = baked_yard(&dir);
    let scene = kiln_scene::load(&file, &Default::default()).unwrap();
    let cam = camera();
    // The answer for each combination of the two mixed lights being blocked by the character.
    let (all, edges) = expected(&scene, &cam, &[true, true, true]);
    let (without_first, _) = expected(&scene, &cam, &[true, false, true]);
    let (without_second, _) = expected(&scene, &cam, &[true, true, false]);
    let (without_both, _) = expected(&scene, &cam, &[true, false, false]);
    // The character, posed and placed as --add places it, for the oracle's shadow rays.
    let mut character = kiln_scene::load(&man, &Default::default()).unwrap();
    kiln_anim::apply_animation(&mut character, 0, 0.5, kiln_anim::TimeMode::Clamp);
    let placement = glam::Mat4::from_translation(Vec3::new(0.9, 0.0, 1.4)) * glam::Mat4::from_rotation_y(200f32.to_radians());
    let mut only_character = kiln_scene::Scene::default();
    only_character.append(kiln_anim::skinned_snapshot(&character), placement, "man");
    let blockers = RayScene::new(&only_character);
    let mut world = scene.clone();
    world.append(kiln_anim::skinned_snapshot(&character), placement, "man");
    let world_rays = RayScene::new(&world);
    let static_triangles = RayScene::new(&scene).triangle_count() as u32;
    let image = cast_camera(&world_rays, &cam);
    let lights = [Vec3::new(-1.5, 2.5, 1.0), Vec3::new(2.0, 2.0, -1.5)];
    let spec = format!("{}@0.9,0,1.4,200:0:0", man.display());
    // Each pixel's first hit: which of the lights the character blocks there.
    let blocked: Vec<Option<[bool; 2]>> = image
        .hits
        .iter()
        .map(|h| {
            let h = h.as_ref()?;
            Some(lights.map(|l| {
                let to = l - h.position;
                blockers.occluded(h.position + Vec3::Y * 1e-3, to.normalize(), to.length())
            }))
        })
        .collect();
    // Shadow boundaries, widened by a pixel, are edges too.
    let boundary: Vec<bool> = (0..blocked.len())
        .map(|i| {
            let (x, y) = ((i as u32 % W) as i32, (i as u32 / W) as i32);
            (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx >= 0 && ny >= 0 && nx < W as i32 && ny < H as i32 && blocked[(ny as u32 * W + nx as u32) as usize] != blocked[i]
                })
            })
        })
        .collect();
    for (config, env) in GL_CONFIGS.iter().take(2) {
        let rgba = render(&file, &dir.join(format!("{config}.png")), &["--add", &spec, "--time", "0.5"], env);
        let (mut shadowed, mut lit, mut wrong) = (0, 0, 0);
        for (i, hit) in image.hits.iter().enumerate() {
            let Some(hit) = hit else { continue };
            // Only static surfaces, away from edges: the character (appended last, so its
            // triangles come after the static ones) has no lightmap.
            if edges[i] || boundary[i] || hit.triangle >= static_triangles {
                continue;
            }
            let b = blocked[i].unwrap();
            let in_shadow = b[0] || b[1];
            let want = match b {
                [false, false] => all[i],
                [true, false] => without_first[i],
                [false, true] => without_second[i],
                [true, true] => without_both[i],
            };
            let Some(want) = want else { continue };
            let got = rgba[i * 4] as f32;
            // The character's silhouette edge against the floor: skip pixels next to it.
            let err = (got - want).abs();
            if err > 4.0 {
                wrong += 1;
                if wrong < 5 {
                    eprintln!(
                        "[{config}] pixel {} {} ({}): {got} vs {want:.2}",
                        i as u32 % W,
                        i as u32 / W,
                        if in_shadow { "dynamic shadow" } else { "lit" }
                    );
                }
            }
            if in_shadow {
                shadowed += 1
            } else {
                lit += 1
            }
        }
        assert!(shadowed > 30 && lit > 2000, "[{config}] {shadowed} pixels in the dynamic shadow, {lit} lit");
        eprintln!("[{config}] {shadowed} in the dynamic shadow, {lit} lit, {wrong} off by more than 4/255");
        let total = shadowed + lit;
        assert!(wrong * 100 <= total, "[{config}] {wrong} of {total} pixels off by more than 4/255");
    }
}

/// A box baked as static geometry, and the same box marked dynamic and lit from the
/// world-space maps: with the direction factor (world-directional) they agree within 10% on
/// the faces the light reaches; the single map has no direction, so a face turned away from
/// the light is lit all the same — the artefact of a map that keeps no direction.
#[test]
fn dynamic_geometry_lit_by_world_maps_matches_its_own_bake() {
    let dir = scratch("prebaked-world-maps");
    let write = |name: &str, dynamic: bool| {
        let mut g = GltfBuilder::default();
        let m =
            g.push("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [ALBEDO, ALBEDO, ALBEDO, 1.0], "metallicFactor": 0.0}}));
        let quad = |g: &mut GltfBuilder, p: [f32; 12], n: [f32; 3]| {
            let pos = g.floats(&p, 3);
            let nrm = g.floats(&n.repeat(4), 3);
            let idx = g.indices_u16(&[0, 1, 2, 0, 2, 3]);
            json!({"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx, "material": m})
        };
        let floor = quad(&mut g, [-4.0, 0.0, -4.0, -4.0, 0.0, 4.0, 4.0, 0.0, 4.0, 4.0, 0.0, -4.0], [0.0, 1.0, 0.0]);
        let fm = g.push("meshes", json!({"primitives": [floor]}));
        g.push("nodes", json!({"mesh": fm}));
        // A small box floating at the map height, so the map measures where it stands.
        let (l, y0, y1) = (0.15f32, 0.35f32, 0.65f32);
        let faces = [
            ([-l, y1, -l, -l, y1, l, l, y1, l, l, y1, -l], [0.0, 1.0, 0.0]),
            ([-l, y0, l, l, y0, l, l, y1, l, -l, y1, l], [0.0, 0.0, 1.0]),
            ([l, y0, -l, -l, y0, -l, -l, y1, -l, l, y1, -l], [0.0, 0.0, -1.0]),
            ([l, y0, l, l, y0, -l, l, y1, -l, l, y1, l], [1.0, 0.0, 0.0]),
            ([-l, y0, -l, -l, y0, l, -l, y1, l, -l, y1, -l], [-1.0, 0.0, 0.0]),
            ([-l, y0, -l, l, y0, -l, l, y0, l, -l, y0, l], [0.0, -1.0, 0.0]),
        ];
        let prims: Vec<_> = faces.iter().map(|(p, n)| quad(&mut g, *p, *n)).collect();
        let bm = g.push("meshes", json!({"primitives": prims}));
        let mut node = json!({"mesh": bm});
        if dynamic {
            node["extras"] = json!({"dynamic": true});
        }
        g.push("nodes", node);
        g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        g.json["extensions"] =
            json!({"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 10.0, "extras": {"light_mode": "baked"}}]}});
        g.push("nodes", json!({"translation": [2.5, 2.0, 1.5], "extensions": {"KHR_lights_punctual": {"light": 0}}}));
        let src = g.write(&dir, name);
        let out = dir.join(format!("{name}.glb"));
        KilnRun::bake(&src, &out)
            .args(["--texels-per-unit", "32", "--bounces", "0", "--world-map-texels-per-unit", "16", "--world-map-height", "0.5"])
            .run_ok();
        out
    };
    let static_file = write("static-box", false);
    let dynamic_file = write("dynamic-box", true);
    // Look at the box's +X, +Z (lit) and top faces, and its -X face turned away from the light.
    let view = |file: &Path, png: &str, extra: &[&str]| {
        let out = dir.join(png);
        let mut args = vec![
            "render",
            "--exposure",
            "0",
            "--tonemap",
            "none",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--size",
            "96x96",
            "--eye",
            "1.0,1.1,1.3",
            "--target",
            "0,0.5,0",
            "--fov-y",
            "30",
            "--background",
            "transparent",
        ];
        args.extend_from_slice(extra);
        run_ok(&args, &[]);
        load_png_rgba(&out).2
    };
    let baked = view(&static_file, "static.png", &[]);
    let directional = view(&dynamic_file, "directional.png", &["--dynamic-lighting", "world-directional"]);
    // Box pixels: the centre of the image, where the box sits; compare mean linear light.
    let linear = kiln_testkit::linear_from_srgb8;
    let mean = |img: &[u8], x0: u32, x1: u32, y0: u32, y1: u32| {
        let (mut sum, mut n) = (0.0, 0);
        for y in y0..y1 {
            for x in x0..x1 {
                sum += linear(img[((y * 96 + x) * 4) as usize]);
                n += 1;
            }
        }
        sum / n as f32
    };
    // The box's right half in this view is its +X face (lit), the left half its +Z face (lit).
    for (what, (x0, x1)) in [("+Z face", (36, 44)), ("+X face", (52, 60))] {
        let (b, d) = (mean(&baked, x0, x1, 50, 60), mean(&directional, x0, x1, 50, 60));
        assert!(b > 0.02, "{what}: the baked box is dark ({b})");
        assert!(((d - b) / b).abs() < 0.10, "{what}: world-directional {d} vs baked {b}");
    }
    // The missing-direction artefact: render the box from behind, where its -X face, turned
    // away from the light, is dark when baked but lit by the single world map.
    let behind = |file: &Path, png: &str, extra: &[&str]| {
        let out = dir.join(png);
        let mut args = vec![
            "render",
            "--exposure",
            "0",
            "--tonemap",
            "none",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--size",
            "96x96",
            "--eye",
            "-1.4,0.6,-0.2",
            "--target",
            "0,0.5,0",
            "--fov-y",
            "30",
        ];
        args.extend_from_slice(extra);
        run_ok(&args, &[]);
        load_png_rgba(&out).2
    };
    let b = mean(&behind(&static_file, "static-back.png", &[]), 44, 52, 44, 52);
    let d = mean(&behind(&dynamic_file, "directional-back.png", &["--dynamic-lighting", "world-directional"]), 44, 52, 44, 52);
    let s = mean(&behind(&dynamic_file, "single-back.png", &["--dynamic-lighting", "world"]), 44, 52, 44, 52);
    assert!(b < 0.01 && d < 0.01, "the face turned away from the light should be dark: baked {b}, world-directional {d}");
    assert!(s > 0.05, "the single world-space map should light the face turned away from the light (it has no direction), got {s}");
}
