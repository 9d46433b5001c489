//! Environment specular from a reflection probe against a CPU reference written here: per
//! pixel, the ray from the camera meets an analytic sphere; the normal, the reflected vector
//! R = reflect(-v, n), the box projection (`kiln_scene::reflection::box_projected`, the
//! contract's), the probe sampled by the contract's CPU sampler (`ReflectionProbe::sample`,
//! the faces' texels decoded, bilinear in a face, trilinear between levels), times Karis'
//! analytic environment BRDF written out again here.
//!
//! The probe is built in memory (kiln_testkit::reflections): a 16-texel cube (GLES2's minimum cube size) with its own
//! colour and gradients on every face and a tint per mip level, so a wrong face, orientation,
//! projection or level shows. Two metal spheres (white, roughness 0 and 0.55; metallic 1, so
//! no diffuse light adds to them) sit inside the probe's box, lightmapped (a static baked
//! frame) and then unlightmapped and marked dynamic (the light model's path in a baked frame).
//!
//! llvmpipe has no EXT_shader_texture_lod: as queried it draws the derived path (the bias
//! less the shader's estimate of the GPU's level, from OES_standard_derivatives: the level read
//! is roughness's), and with the minimums the bias path: the GPU adds the level the renderer
//! asks for to the level it derives from how fast R changes across the pixel (ES 2.0, 3.7.7). The reference derives that level as the specification
//! says, from R at the neighbouring pixels' centres (the scale factor of the face
//! coordinates, log2 of texels per pixel), and clamps the sum to the chain. llvmpipe derives
//! it per 2x2 quad, which differs where the level changes fast: the rough sphere's bound is
//! the looser.
//!
//! Left out, by rule: pixels whose neighbours (the four beside it) are not on the same sphere
//! (silhouettes: partial coverage), and pixels whose R, or a neighbour's, lies within one
//! texel of the sampled level(s) of a face's edge or on another face than its neighbours'
//! (GLES2 cube filtering is not seamless and GPUs pick faces at edges their own way).

use glam::Vec3;
use kiln_gl::{Capabilities, HeadlessContext};
use kiln_render::{FrameSettings, Renderer, View};
use kiln_scene::reflection::{face_coords, level_for_roughness, ReflectionProbe};
use kiln_scene::{Camera, Image, Projection, Scene};
use kiln_testkit::reflections::{reflected as hit, reflection_spheres as scene, SIZE, SPHERES};
use kiln_testkit::OracleCamera;

const W: u32 = 256;
const H: u32 = 128;

fn camera() -> OracleCamera {
    kiln_testkit::reflections::reflection_camera(W, H)
}

/// Karis' analytic environment BRDF for mobile (EnvBRDFApprox, 2014), F0 * A + B.
fn env_brdf(f0: Vec3, roughness: f32, n_dot_v: f32) -> Vec3 {
    let c0 = [-1.0, -0.0275, -0.572, 0.022];
    let c1 = [1.0, 0.0425, 1.04, -0.04];
    let r: Vec<f32> = (0..4).map(|i| roughness * c0[i] + c1[i]).collect();
    let a004 = (r[0] * r[0]).min((-9.28 * n_dot_v).exp2()) * r[0] + r[1];
    let (a, b) = (-1.04 * a004 + r[2], 1.04 * a004 + r[3]);
    f0 * a + Vec3::splat(b)
}

/// Texels of level 0 per pixel along a step from `a` to `b` (directions on one face), as
/// the specification's scale factor measures it.
fn texels_between(a: Vec3, b: Vec3) -> Option<f32> {
    let (fa, sa, ta) = face_coords(a);
    let (fb, sb, tb) = face_coords(b);
    (fa == fb).then(|| ((sb - sa).powi(2) + (tb - ta).powi(2)).sqrt() * SIZE as f32)
}

/// Per pixel: the reference radiance and its sphere, or `None` (background or left out).
/// `derived`: the renderer cancels the GPU's derived level (OES_standard_derivatives), so the
/// level read is roughness's alone; else it is the bias on the derived level.
fn reference(images: &[Image], probe: &ReflectionProbe, cam: &OracleCamera, derived: bool) -> Vec<Option<(Vec3, usize)>> {
    let last = (probe.levels.len() - 1) as f32;
    (0..W * H)
        .map(|i| {
            let (x, y) = (i % W, i / W);
            if x == 0 || y == 0 || x + 1 == W || y + 1 == H {
                return None;
            }
            let h = hit(cam, probe, x, y)?;
            let around = [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)].map(|(x, y)| hit(cam, probe, x, y));
            if around.iter().any(|a| a.as_ref().is_none_or(|a| a.sphere != h.sphere)) {
                return None;
            }
            // The implicit level as GPUs derive it: per 2x2 quad of pixels, from the quad's
            // first pixel to its neighbours along x and y (coarse derivatives), the larger
            // scale factor, log2.
            let (x0, y0) = (x & !1, y & !1);
            let quad = [(x0, y0), (x0 + 1, y0), (x0, y0 + 1)].map(|(x, y)| hit(cam, probe, x, y));
            if quad.iter().any(|a| a.as_ref().is_none_or(|a| a.sphere != h.sphere)) {
                return None;
            }
            let [q0, qx, qy] = quad.map(|q| q.unwrap().dir);
            let (Some(rx), Some(ry)) = (texels_between(q0, qx), texels_between(q0, qy)) else { return None };
            let implicit = rx.max(ry).max(1e-6).log2();
            let roughness = SPHERES[h.sphere].1;
            let implicit = if derived { 0.0 } else { implicit };
            let lod = (level_for_roughness(roughness, probe.levels.len()) + implicit).clamp(0.0, last);
            // One texel of the coarser level sampled, in face coordinates, from every edge; on
            // the derived path a quarter of the face at most (at the rough sphere's exact level,
            // 2x2 texels a face, that would leave nothing; the level is the same across a
            // quad there, and both samplers clamp within the face alike).
            let coarse = 1u32 << lod.ceil() as u32;
            let margin = if derived { coarse.min(SIZE / 4) } else { coarse } as f32 / SIZE as f32;
            let (_, s, t) = face_coords(h.dir);
            if s.min(t) < margin || s.max(t) > 1.0 - margin {
                return None;
            }
            let l = probe.sample(images, h.dir, lod);
            Some((l * env_brdf(Vec3::ONE, roughness, h.normal.dot(h.view).max(0.0)), h.sphere))
        })
        .collect()
}

fn srgb(l: f32) -> f32 {
    let l = l.clamp(0.0, 1.0);
    255.0 * if l <= 0.0031308 { l * 12.92 } else { 1.055 * l.powf(1.0 / 2.4) - 0.055 }
}

/// Per sphere: p50, p99 and the worst of |rendered − reference| over the channels, in /255
/// of the sRGB-encoded picture, and the pixels compared.
fn errors(rgba: &[u8], want: &[Option<(Vec3, usize)>]) -> [(f32, f32, f32, usize); 2] {
    std::array::from_fn(|s| {
        let mut e: Vec<f32> = want
            .iter()
            .enumerate()
            .filter_map(|(i, w)| {
                let (l, sphere) = (*w)?;
                (sphere == s).then(|| (0..3).map(|c| (rgba[i * 4 + c] as f32 - srgb(l[c])).abs()).fold(0.0, f32::max))
            })
            .collect();
        e.sort_by(f32::total_cmp);
        let at = |q: f64| e[((e.len() - 1) as f64 * q) as usize];
        (at(0.5), at(0.99), at(1.0), e.len())
    })
}

fn render(renderer: &mut Renderer, scene: &Scene, view: View) -> Vec<u8> {
    let cam = camera();
    let camera = Camera::look_at(cam.eye, cam.target, cam.up, Projection::Perspective { fov_y: cam.fov_y, near: cam.near }).unwrap();
    let gpu = renderer.upload(scene).unwrap();
    let mut frame = FrameSettings::new(W, H, camera);
    frame.view = view;
    let rgba = renderer.render(scene, &gpu, &frame).unwrap();
    if let Ok(dir) = std::env::var("KILN_REFLECTIONS_PNG") {
        let name = format!("{dir}/{view:?}-{}.png", renderer.caps.forced_minimums);
        image::save_buffer(name, &rgba, W, H, image::ColorType::Rgba8).unwrap();
    }
    rgba
}

#[test]
fn metal_spheres_reflect_the_probe_as_the_cpu_reference_does() {
    let cam = camera();
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    for minimums in [false, true] {
        let caps = Capabilities::query(ctx.gl(), minimums);
        assert!(
            !caps.shader_texture_lod(),
            "llvmpipe has gained EXT_shader_texture_lod: test the LOD path against level_for_roughness alone"
        );
        // Queried, llvmpipe has OES_standard_derivatives: the derived path; the minimums hide
        // it: the bias path.
        let derived = caps.standard_derivatives();
        assert_eq!(derived, !minimums, "OES_standard_derivatives as queried, hidden at the minimums");
        let mut renderer = Renderer::new(ctx.gl().clone(), caps);
        for lightmapped in [true, false] {
            let scene = scene(lightmapped);
            let b = scene.baked.as_ref().unwrap();
            let want = reference(&scene.images, &b.reflection_probes[0], &cam, derived);
            for view in [View::Final, View::Reflections] {
                let rgba = render(&mut renderer, &scene, view);
                let [mirror, rough] = errors(&rgba, &want);
                if let Ok(dir) = std::env::var("KILN_REFLECTIONS_PNG") {
                    // The error, x10, where compared; blue where left out.
                    let map: Vec<u8> = want
                        .iter()
                        .enumerate()
                        .flat_map(|(i, w)| match w {
                            Some((l, _)) => {
                                let e = (0..3).map(|c| (rgba[i * 4 + c] as f32 - srgb(l[c])).abs()).fold(0.0, f32::max);
                                [(e * 10.0).min(255.0) as u8, 0, 0, 255]
                            }
                            None => [0, 0, if rgba[i * 4 + 3] > 0 { 120 } else { 0 }, 255],
                        })
                        .collect();
                    let name = format!("{dir}/error-{view:?}-{minimums}-{lightmapped}.png");
                    image::save_buffer(name, &map, W, H, image::ColorType::Rgba8).unwrap();
                }
                eprintln!(
                    "[minimums {minimums}, lightmapped {lightmapped}, {view:?}] mirror p50 {:.1} p99 {:.1} max {:.1} /255 over {} px; \
                     rough p50 {:.1} p99 {:.1} max {:.1} over {} px",
                    mirror.0, mirror.1, mirror.2, mirror.3, rough.0, rough.1, rough.2, rough.3
                );
                assert!(mirror.3 > 3000 && rough.3 > 2500, "too few pixels compared: {} and {}", mirror.3, rough.3);
                assert!(mirror.0 <= 2.0 && mirror.1 <= 6.0, "mirror sphere: p50 {:.1}, p99 {:.1} /255", mirror.0, mirror.1);
                assert!(rough.0 <= 3.0 && rough.1 <= 10.0, "rough sphere: p50 {:.1}, p99 {:.1} /255", rough.0, rough.1);
            }
        }
    }
}

/// A file without reflection probes draws its metals with the even-surround term, as before;
/// with one, the environment replaces it, and the reflections view needs one.
#[test]
fn without_a_probe_nothing_changes_and_the_view_says_what_it_needs() {
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    let mut renderer = Renderer::new(ctx.gl().clone(), Capabilities::query(ctx.gl(), false));
    let mut scene = scene(true);
    let with = render(&mut renderer, &scene, View::Final);
    scene.baked.as_mut().unwrap().reflection_probes.clear();
    let without = render(&mut renderer, &scene, View::Final);
    assert_ne!(with, without, "the probe changed nothing");
    // Without the probe, the metal shows F0 x E/pi of its lightmap (0.5): sRGB 188.
    let centre = |rgba: &[u8]| {
        let cam = camera();
        let p = cam.project(SPHERES[0].0).unwrap();
        let i = (p.y as u32 * W + p.x as u32) as usize * 4;
        [rgba[i], rgba[i + 1], rgba[i + 2]]
    };
    assert!(centre(&without).iter().all(|&c| c.abs_diff(188) <= 2), "{:?}", centre(&without));
    let cam = camera();
    let camera = Camera::look_at(cam.eye, cam.target, cam.up, Projection::Perspective { fov_y: cam.fov_y, near: cam.near }).unwrap();
    let gpu = renderer.upload(&scene).unwrap();
    let mut frame = FrameSettings::new(W, H, camera);
    frame.view = View::Reflections;
    let err = renderer.render(&scene, &gpu, &frame).unwrap_err().to_string();
    assert!(err.contains("reflection probes"), "{err}");
}

/// The occlusion texture (R 0.6, strength 0.5: occlusion 0.8) darkens the environment
/// specular by exactly that factor, on its own unit beside the cube, and with the GLES2
/// minimums too.
#[test]
fn occlusion_darkens_the_environment() {
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    let linear = kiln_testkit::linear_from_srgb8;
    for minimums in [false, true] {
        let mut renderer = Renderer::new(ctx.gl().clone(), Capabilities::query(ctx.gl(), minimums));
        let open = scene(true);
        let mut occluded = open.clone();
        let image = occluded.images.len();
        occluded.images.push(Image { name: "occlusion".into(), width: 1, height: 1, rgba8: vec![153, 255, 255, 255] });
        occluded.textures.push(kiln_scene::Texture { image, sampler: Default::default() });
        for m in &mut occluded.materials {
            m.occlusion_texture = Some(kiln_scene::TextureRef { texture: occluded.textures.len() - 1, tex_coord: 0, transform: None });
            m.occlusion_strength = 0.5;
        }
        let (a, b) = (render(&mut renderer, &open, View::Final), render(&mut renderer, &occluded, View::Final));
        // Every bright channel of the spheres (dim ones are steps of 8 bits).
        let mut ratios: Vec<f32> = Vec::new();
        for i in (0..(W * H) as usize).filter(|&i| a[i * 4 + 3] > 0) {
            for c in (0..3).filter(|&c| a[i * 4 + c] > 100) {
                ratios.push(linear(b[i * 4 + c]) / linear(a[i * 4 + c]));
            }
        }
        ratios.sort_by(f32::total_cmp);
        let (p1, p50, p99) = (ratios[ratios.len() / 100], ratios[ratios.len() / 2], ratios[ratios.len() * 99 / 100]);
        eprintln!("[minimums {minimums}] occluded / open over {} channels: p1 {p1:.3} p50 {p50:.3} p99 {p99:.3}", ratios.len());
        assert!(ratios.len() > 5000 && (p50 - 0.8).abs() < 0.01 && p1 > 0.76 && p99 < 0.84, "p1 {p1} p50 {p50} p99 {p99}");
    }
}
