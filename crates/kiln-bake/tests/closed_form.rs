//! Bakes against closed-form answers: a point light and a directional light over a plane
//! (with a box's analytic shadow), a closed emissive box's interreflection series, an
//! emitter's light sampled to its target, and the world-space maps' values at their sample
//! points.

use glam::{Mat4, Vec2, Vec3, Vec4};
use kiln_bake::{bake, BakeOptions, Baked, Silent};
use kiln_scene::procedural::{box_primitive, plane_primitive, SceneBuilder};
use kiln_scene::{LayerKind, LightKind, LightMode, Scene};
use kiln_testkit::texel_centres;

/// For each covered texel of the baked layer: (world position of its centre, E/pi).
fn texels(scene: &Scene, baked: &Baked, mesh_node: usize) -> Vec<(Vec3, f32)> {
    let out = &baked.output;
    let inst = out.instances.iter().find(|i| i.node == mesh_node).expect("the node is lightmapped");
    let mesh = scene.nodes[mesh_node].mesh.unwrap();
    let (pw, ph) = out.page_sizes[inst.page];
    let layer = &out.layers.iter().find(|(k, _)| *k == LayerKind::Baked).unwrap().1[inst.page];
    let world = scene.nodes[mesh_node].world;
    let mut result = Vec::new();
    for (pi, _) in scene.meshes[mesh].primitives.iter().enumerate() {
        let prim = &out.primitives[&(mesh, pi)];
        for t in texel_centres(prim.uv1.as_ref().unwrap(), &prim.indices, (pw, ph), inst.scale_offset) {
            result.push((world.transform_point3(t.at(&prim.positions)), layer[(t.y * pw + t.x) as usize][0]));
        }
    }
    result
}

fn plane_scene(light: LightKind, at: Vec3, intensity: f32, with_box: bool) -> (Scene, usize) {
    let mut b = SceneBuilder::default();
    let white = b.material("white", Vec4::new(0.8, 0.8, 0.8, 1.0));
    let plane = b.mesh("plane", vec![plane_primitive(4.0, 1, Some(white))]);
    let floor = b.node("floor", Mat4::IDENTITY, Some(plane));
    if with_box {
        let cube = b.mesh("box", vec![box_primitive(Vec3::splat(0.5), Some(white))]);
        b.node("box", Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)), Some(cube));
    }
    b.point_light("light", at, Vec3::ONE, intensity);
    let mut scene = b.build();
    scene.lights[0].kind = light;
    scene.lights[0].mode = LightMode::Baked;
    if light == LightKind::Directional {
        // Point the light node's -Z along the wanted direction (`at` is the direction).
        let n = scene.nodes.iter().position(|n| n.light.is_some()).unwrap();
        let q = glam::Quat::from_rotation_arc(Vec3::NEG_Z, at.normalize());
        scene.nodes[n].local = Mat4::from_quat(q);
        scene.nodes[n].trs.rotation = q;
        scene.nodes[n].trs.translation = Vec3::ZERO;
        scene.update_world_transforms();
    }
    (scene, floor)
}

fn direct_only() -> BakeOptions {
    BakeOptions { texels_per_unit: Some(8.0), bounces: 0, supersample: 4, world_map: None, ..Default::default() }
}

/// The segment from p to the light crosses the unit box on the floor (slab test).
fn box_blocks(p: Vec3, dir: Vec3, dist: f32) -> bool {
    let (lo, hi) = (Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5));
    let inv = dir.recip();
    let (t0, t1) = ((lo - p) * inv, (hi - p) * inv);
    let tmin = t0.min(t1).max_element().max(1e-4);
    let tmax = t0.max(t1).min_element().min(dist);
    tmin <= tmax
}

#[test]
fn point_light_over_a_plane_matches_the_closed_form() {
    let (h, i) = (2.0, 8.0);
    let (scene, floor) = plane_scene(LightKind::Point, Vec3::new(0.3, h, -0.2), i, false);
    let baked = bake(&scene, &direct_only(), &Silent).unwrap();
    let t = texels(&scene, &baked, floor);
    assert!(t.len() > 900, "{} texels", t.len());
    let light = Vec3::new(0.3, h, -0.2);
    // E/pi = I cos(theta) / d^2 / pi = I h / d^3 / pi.
    let err: f64 = t
        .iter()
        .map(|(p, v)| {
            let d = (light - *p).length();
            let want = i * h / (d * d * d) / std::f32::consts::PI;
            ((v - want) / want).abs() as f64
        })
        .sum::<f64>()
        / t.len() as f64;
    assert!(err < 0.01, "mean relative error {:.4}", err);
}

fn check_box_shadow(kind: LightKind, light_at: Vec3, intensity: f32) {
    let (scene, floor) = plane_scene(kind, light_at, intensity, true);
    let baked = bake(&scene, &direct_only(), &Silent).unwrap();
    let t = texels(&scene, &baked, floor);
    let (mut umbra, mut lit, mut lit_err) = (0, 0, 0.0f64);
    let texel = 1.0 / 8.0;
    for (p, v) in &t {
        let (dir, dist, unshadowed) = match kind {
            LightKind::Directional => {
                let d = -light_at.normalize();
                (d, f32::MAX, intensity * d.y / std::f32::consts::PI)
            }
            _ => {
                let d = light_at - *p;
                let len = d.length();
                (d / len, len, intensity * (d.y / len) / (len * len) / std::f32::consts::PI)
            }
        };
        // Classify with a margin of a texel and a half: the texel's whole footprint agrees.
        let samples = [Vec3::ZERO, Vec3::X, Vec3::NEG_X, Vec3::Z, Vec3::NEG_Z].map(|o| *p + o * texel * 1.5);
        let blocked: Vec<bool> = samples.iter().map(|q| box_blocks(*q, dir, dist)).collect();
        // Texels under the box itself are inside it: skip them.
        if p.x.abs() < 0.5 + texel * 2.0 && p.z.abs() < 0.5 + texel * 2.0 {
            continue;
        }
        if blocked.iter().all(|b| *b) {
            umbra += 1;
            assert!(*v < 0.01 * unshadowed, "texel at {p} in the umbra holds {v} (unshadowed {unshadowed})");
        } else if blocked.iter().all(|b| !*b) {
            lit += 1;
            lit_err += ((v - unshadowed) / unshadowed).abs() as f64;
        }
    }
    assert!(umbra > 20 && lit > 200, "{umbra} umbra texels, {lit} lit");
    let mean = lit_err / lit as f64;
    assert!(mean < 0.01, "lit texels off by {:.4} on average", mean);
}

#[test]
fn a_box_shadows_a_point_lit_plane_where_geometry_says() {
    check_box_shadow(LightKind::Point, Vec3::new(1.2, 2.5, 0.6), 10.0);
}

#[test]
fn directional_light_over_a_plane_and_its_box_shadow() {
    check_box_shadow(LightKind::Directional, Vec3::new(-1.5, -1.0, -0.5), 2.0);
}

#[test]
fn a_closed_emissive_box_converges_to_the_series() {
    let (emit, albedo) = (0.5f32, 0.6f32);
    let mut b = SceneBuilder::default();
    let m = b.material("walls", Vec4::new(albedo, albedo, albedo, 1.0));
    // The procedural box faces outwards; turn it inside out.
    let mut inside = box_primitive(Vec3::splat(1.0), Some(m));
    for t in inside.indices.chunks_exact_mut(3) {
        t.swap(1, 2);
    }
    inside.normals.iter_mut().for_each(|n| *n = -*n);
    let mesh = b.mesh("room", vec![inside]);
    let node = b.node("room", Mat4::IDENTITY, Some(mesh));
    let mut scene = b.build();
    scene.materials[m].emissive = Vec3::splat(emit);
    for bounces in [0u32, 1, 3] {
        let o = BakeOptions {
            texels_per_unit: Some(4.0),
            bounces,
            bounce_tail: false,
            supersample: 2,
            area_samples: 256,
            indirect_samples: 256,
            world_map: None,
            ..Default::default()
        };
        let baked = bake(&scene, &o, &Silent).unwrap();
        let t = texels(&scene, &baked, node);
        let mean: f32 = t.iter().map(|(_, v)| *v).sum::<f32>() / t.len() as f32;
        let want: f32 = (0..=bounces).map(|k| emit * albedo.powi(k as i32)).sum();
        assert!(((mean - want) / want).abs() < 0.01, "{bounces} bounces: mean {mean}, expected {want}");
    }
    // Two bounces gathered and the rest as their series: the whole sum, emit / (1 - albedo).
    let o = BakeOptions {
        texels_per_unit: Some(4.0),
        bounces: 2,
        area_samples: 256,
        indirect_samples: 256,
        world_map: None,
        ..Default::default()
    };
    let baked = bake(&scene, &o, &Silent).unwrap();
    let t = texels(&scene, &baked, node);
    let mean: f32 = t.iter().map(|(_, v)| *v).sum::<f32>() / t.len() as f32;
    let want = emit / (1.0 - albedo);
    assert!(((mean - want) / want).abs() < 0.01, "2 bounces and the rest: mean {mean}, expected {want}");
}

#[test]
fn world_space_maps_hold_the_direct_light_at_their_sample_points() {
    let light = Vec3::new(0.4, 2.5, -0.3);
    let (scene, _) = plane_scene(LightKind::Point, light, 9.0, false);
    let height = 0.8;
    let o = BakeOptions { world_map: Some((Some(4.0), height)), bounces: 0, ..direct_only() };
    let baked = bake(&scene, &o, &Silent).unwrap();
    let maps = &baked.output.world_maps;
    assert_eq!(maps.len(), 2, "a combined map and one for the light");
    for map in maps {
        let inv = map.projection.inverse();
        let mut checked = 0;
        for y in 0..map.height {
            for x in 0..map.width {
                let uv = Vec2::new((x as f32 + 0.5) / map.width as f32, (y as f32 + 0.5) / map.height as f32);
                // Back from (u, v) to the world: the floor is y = 0, the map measures at `height`.
                let w = inv * Vec4::new(uv.x, uv.y, 0.0, 1.0);
                let p = Vec3::new(w.x, height, w.z);
                let d2 = (light - p).length_squared();
                let want = 9.0 / d2 / std::f32::consts::PI; // no cosine: distance and occlusion only
                let got = map.texels[(y * map.width + x) as usize][0];
                assert!(((got - want) / want).abs() < 0.01, "map {:?} texel ({x},{y}) at {p}: {got} vs {want}", map.light);
                checked += 1;
            }
        }
        assert!(checked >= 64);
    }
}

#[test]
fn the_same_seed_gives_the_same_bake_whatever_the_thread_count() {
    let (scene, _) = plane_scene(LightKind::Point, Vec3::new(0.3, 2.0, 0.1), 8.0, true);
    let o = BakeOptions { texels_per_unit: Some(4.0), bounces: 1, indirect_samples: 16, ..Default::default() };
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| bake(&scene, &o, &Silent).unwrap());
    let two = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap().install(|| bake(&scene, &o, &Silent).unwrap());
    assert_eq!(one.output.layers, two.output.layers);
    let other = bake(&scene, &BakeOptions { seed: 2, ..o.clone() }, &Silent).unwrap();
    assert_ne!(one.output.layers, other.output.layers, "the seed must matter once bounces sample randomly");
}

#[test]
fn a_6830_lux_sun_bakes_and_writes_without_clipping() {
    // Blender's physical units: a 6,830 lux sun straight down gives E/pi = 6830/pi on a floor.
    let sun = 6830.0;
    let (scene, floor) = plane_scene(LightKind::Directional, Vec3::NEG_Y, sun, false);
    let baked = bake(&scene, &direct_only(), &Silent).unwrap();
    let want = sun / std::f32::consts::PI;
    let t = texels(&scene, &baked, floor);
    assert!(t.len() > 900);
    for (p, v) in &t {
        assert!(((v - want) / want).abs() < 0.01, "texel at {p}: {v}, expected {want}");
    }
    // Through the file: the RGBM range fits the layer, so the decoded texels hold it too.
    let dir = std::env::temp_dir().join(format!("kiln-sun-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("sun.glb");
    std::fs::write(&input, kiln_scene::to_glb(&scene)).unwrap();
    let reloaded = kiln_scene::load(&input, &Default::default()).unwrap();
    let baked = bake(&reloaded, &direct_only(), &Silent).unwrap();
    let out = dir.join("sun.baked.glb");
    std::fs::write(&out, kiln_bake::output::write_baked_glb(&input, &baked.output).unwrap()).unwrap();
    let back = kiln_scene::load(&out, &Default::default()).unwrap();
    let lm = back.baked.as_ref().unwrap();
    let layer = lm.layers.iter().find(|l| l.kind == LayerKind::Baked).unwrap();
    assert!(layer.range >= want, "range {} below the sun's {want}", layer.range);
    let inst = lm.instances.iter().find(|i| i.node == floor).unwrap();
    let (pw, ph) = lm.page_sizes[inst.page];
    let img = &back.images[layer.pages[inst.page]];
    let (mut lit, mut worst) = (0, 0.0f32);
    for (written, px) in baked.output.layers[0].1[inst.page].iter().zip(img.rgba8.chunks_exact(4)) {
        if written[0] > 0.5 * want {
            let d = kiln_scene::rgbm::decode([px[0], px[1], px[2], px[3]], layer.range);
            worst = worst.max(((d[0] - want) / want).abs());
            lit += 1;
        }
    }
    assert!(lit as u32 > pw * ph / 4, "{lit} sunlit texels");
    assert!(worst < 0.01, "a decoded sunlit texel is {:.2}% off 6830/pi", worst * 100.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A floor lit straight from above (E/pi = 2/pi) under 1 m quads at `heights` whose material
/// has alpha mode `mode` and a base colour texture of alpha `alpha` everywhere; E/pi of the
/// floor texels under the quads.
fn under_quads(mode: kiln_scene::AlphaMode, alpha: u8, heights: &[f32]) -> Vec<f32> {
    let (mut scene, floor) = plane_scene(LightKind::Directional, Vec3::NEG_Y, 2.0, false);
    scene.images.push(kiln_scene::Image::solid("alpha", [255, 255, 255, alpha]));
    scene.textures.push(kiln_scene::Texture { image: scene.images.len() - 1, sampler: Default::default() });
    let texture = kiln_scene::TextureRef { texture: scene.textures.len() - 1, tex_coord: 0, transform: None };
    scene.materials.push(kiln_scene::Material { base_color_texture: Some(texture), alpha_mode: mode, ..Default::default() });
    let quad = plane_primitive(1.0, 1, Some(scene.materials.len() - 1));
    scene.meshes.push(kiln_scene::Mesh { name: Some("quad".into()), primitives: vec![quad], weights: Vec::new() });
    let mesh = scene.meshes.len() - 1;
    for &h in heights {
        let (s, r, t) = (Vec3::ONE, glam::Quat::IDENTITY, Vec3::Y * h);
        let local = Mat4::from_translation(t);
        scene.nodes.push(kiln_scene::Node { name: Some("quad".into()), local, world: local, mesh: Some(mesh), ..Default::default() });
        scene.nodes.last_mut().unwrap().trs = kiln_scene::Trs { translation: t, rotation: r, scale: s };
        scene.roots.push(scene.nodes.len() - 1);
    }
    scene.update_world_transforms();
    let baked = bake(&scene, &direct_only(), &Silent).unwrap();
    texels(&scene, &baked, floor).into_iter().filter(|(p, _)| p.x.abs() < 0.35 && p.z.abs() < 0.35).map(|(_, v)| v).collect()
}

#[test]
fn light_passes_where_a_masked_surface_is_cut_out() {
    let open = 2.0 / std::f32::consts::PI;
    let mask = kiln_scene::AlphaMode::Mask(0.5);
    let through = under_quads(mask, 0, &[1.0]);
    assert!(through.len() > 16, "{} texels under the quad", through.len());
    for v in &through {
        assert!((v - open).abs() < 0.01 * open, "under a fully cut-out quad: {v}, expected {open}");
    }
    for v in under_quads(mask, 255, &[1.0]) {
        assert!(v < 1e-4, "under an opaque masked quad: {v}");
    }
}

/// An alpha-blended pane (glass as game assets and Blender's Alpha Blend mode make it) passes
/// 1 - alpha of the light, as Cycles' transparency does; two panes pass the product.
#[test]
fn blended_panes_pass_light_in_proportion_to_their_transparency() {
    let open = 2.0 / std::f32::consts::PI;
    let alpha = 77.0 / 255.0;
    for (heights, want) in [(&[1.0][..], 1.0 - alpha), (&[1.0, 1.5][..], (1.0 - alpha) * (1.0 - alpha))] {
        let under = under_quads(kiln_scene::AlphaMode::Blend, 77, heights);
        assert!(under.len() > 16, "{} texels under the panes", under.len());
        for v in &under {
            assert!(
                (v / open - want).abs() < 0.01,
                "under {} blended panes: {:.4} of the light, expected {want:.4}",
                heights.len(),
                v / open
            );
        }
    }
}

/// A 1 m square emitter at height `h`, facing down, with a 64x1 emissive texture: white
/// where u < 0.5 (x < 0), black elsewhere (clamped at the edges); factor x strength = 2.
fn half_lit_emitter(h: f32) -> (Scene, usize) {
    let (mut scene, floor) = plane_scene(LightKind::Point, Vec3::new(0.0, 3.0, 0.0), 0.0, false);
    let rgba: Vec<u8> = (0..64).flat_map(|x| if x < 32 { [255, 255, 255, 255] } else { [0, 0, 0, 255] }).collect();
    scene.images.push(kiln_scene::Image { name: "half".into(), width: 64, height: 1, rgba8: rgba });
    let sampler =
        kiln_scene::Sampler { wrap_s: kiln_scene::Wrap::ClampToEdge, wrap_t: kiln_scene::Wrap::ClampToEdge, ..Default::default() };
    scene.textures.push(kiln_scene::Texture { image: scene.images.len() - 1, sampler });
    let texture = kiln_scene::TextureRef { texture: scene.textures.len() - 1, tex_coord: 0, transform: None };
    scene.materials.push(kiln_scene::Material { emissive: Vec3::splat(2.0), emissive_texture: Some(texture), ..Default::default() });
    let corners = [Vec3::new(-0.5, h, -0.5), Vec3::new(0.5, h, -0.5), Vec3::new(0.5, h, 0.5), Vec3::new(-0.5, h, 0.5)];
    let quad = kiln_scene::Primitive {
        positions: corners.to_vec(),
        normals: vec![Vec3::NEG_Y; 4],
        uv0: Some(corners.iter().map(|c| Vec2::new(c.x + 0.5, c.z + 0.5)).collect()),
        indices: vec![0, 1, 2, 0, 2, 3],
        material: Some(scene.materials.len() - 1),
        bounds: kiln_scene::Aabb { min: corners[0], max: corners[2] },
        ..Default::default()
    };
    scene.meshes.push(kiln_scene::Mesh { name: Some("panel".into()), primitives: vec![quad], weights: Vec::new() });
    let mesh = scene.meshes.len() - 1;
    scene.nodes.push(kiln_scene::Node { name: Some("panel".into()), mesh: Some(mesh), ..Default::default() });
    scene.roots.push(scene.nodes.len() - 1);
    scene.update_world_transforms();
    (scene, floor)
}

/// E/pi on the floor at `p` under [`half_lit_emitter`], integrated numerically: the
/// emitter's radiance where the texture is bilinear between texel centres (white up to
/// u = 31.5/64, black from 32.5/64), times cos cos / r^2 = h^2 / r^4 over its area.
fn half_lit_integral(p: Vec3, h: f32) -> f32 {
    let n = 128;
    let cell = 1.0 / n as f32;
    let mut e = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let q = Vec3::new(-0.5 + (i as f32 + 0.5) * cell, h, -0.5 + (j as f32 + 0.5) * cell);
            let white = (32.5 - 64.0 * (q.x + 0.5)).clamp(0.0, 1.0);
            let r2 = (q - p).length_squared();
            e += (2.0 * white * h * h / (r2 * r2) * cell * cell) as f64;
        }
    }
    (e / std::f64::consts::PI) as f32
}

#[test]
fn an_emissive_texture_shapes_the_light_its_surface_sheds() {
    let h = 0.5;
    let (scene, floor) = half_lit_emitter(h);
    let o = BakeOptions { area_samples: 4096, supersample: 2, ..direct_only() };
    let baked = bake(&scene, &o, &Silent).unwrap();
    let (mut err, mut n, mut white_side, mut black_side) = (0.0f64, 0, Vec::new(), Vec::new());
    for (p, v) in texels(&scene, &baked, floor) {
        if p.x.abs() > 1.0 || p.z.abs() > 1.0 {
            continue;
        }
        // The texel holds the mean of its four surface points (supersample 2).
        let q = 1.0 / 8.0 / 4.0;
        let want =
            [(-q, -q), (q, -q), (-q, q), (q, q)].iter().map(|&(dx, dz)| half_lit_integral(p + Vec3::new(dx, 0.0, dz), h)).sum::<f32>()
                / 4.0;
        err += ((v - want).abs() / want) as f64;
        n += 1;
        if p.z.abs() < 0.3 && (0.3..0.6).contains(&p.x.abs()) {
            if p.x < 0.0 {
                white_side.push((v, want))
            } else {
                black_side.push((v, want))
            }
        }
    }
    let mean = err / n as f64;
    assert!(n > 100 && mean < 0.03, "mean relative error {mean:.4} over {n} texels");
    // Under the black half's far side the floor gets several times less than under the white
    // half; a uniform emitter (the texture ignored) would light both alike.
    let avg = |s: &[(f32, f32)]| s.iter().fold((0.0, 0.0), |a, &(v, w)| (a.0 + v, a.1 + w));
    let ((wv, ww), (bv, bw)) = (avg(&white_side), avg(&black_side));
    assert!(!white_side.is_empty() && !black_side.is_empty());
    assert!(bv / wv < 0.5, "black side {bv}, white side {wv}");
    assert!(((bv / wv) / (bw / ww) - 1.0).abs() < 0.05, "ratio {} vs the integral's {}", bv / wv, bw / ww);
}

/// The floor's texels under a sky, for bakes with a sky.
fn sky_bake(sky: kiln_scene::Sky, with_box: bool, bounces: u32) -> (Vec<(Vec3, f32)>, Baked) {
    let (scene, floor) = plane_scene(LightKind::Point, Vec3::new(0.0, 3.0, 0.0), 0.0, with_box);
    // Unfiltered: the test checks the sky's integral, not the filter's blur.
    let o = BakeOptions { sky: Some(sky), bounces, indirect_samples: 256, indirect_filter: 0, ..direct_only() };
    let baked = bake(&scene, &o, &Silent).unwrap();
    (texels(&scene, &baked, floor), baked)
}

#[test]
fn an_open_plane_under_a_uniform_sky_holds_its_radiance() {
    let l = Vec3::new(0.3, 0.5, 0.7);
    for bounces in [0, 2] {
        let (t, baked) = sky_bake(kiln_scene::Sky::uniform(l), false, bounces);
        assert!(t.len() > 900);
        for (p, v) in &t {
            assert!((v - l.x).abs() < 1e-4 * l.x, "{bounces} bounces: texel at {p} holds {v}, expected {}", l.x);
        }
        assert_eq!(baked.output.sky, Some(kiln_scene::Sky::uniform(l)), "the sky is recorded for the file");
    }
    // A gradient sky: E/pi = H + (Z - H) E[cos theta] = H + (Z - H) 2/3 under cosine weighting.
    let (hz, zn) = (0.2f32, 1.4f32);
    let (t, _) = sky_bake(kiln_scene::Sky { horizon: Vec3::splat(hz), zenith: Vec3::splat(zn) }, false, 0);
    let mean = t.iter().map(|(_, v)| *v).sum::<f32>() / t.len() as f32;
    let want = hz + (zn - hz) * 2.0 / 3.0;
    assert!(((mean - want) / want).abs() < 0.005, "gradient sky: mean {mean}, expected {want}");
}

#[test]
fn a_box_on_the_plane_shades_it_from_the_sky() {
    let (t, _) = sky_bake(kiln_scene::Sky::uniform(Vec3::ONE), true, 0);
    // The unoccluded share of cosine-weighted directions, from the texel centre, found
    // independently with the box's slab test over a fine grid of directions.
    let open_share = |p: Vec3| {
        let n = 96;
        let mut open = 0;
        for i in 0..n {
            for j in 0..n {
                let dir = kiln_bake::cosine_direction(Vec3::Y, (i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                open += !box_blocks(p + Vec3::Y * 1e-4, dir, f32::MAX) as u32;
            }
        }
        open as f32 / (n * n) as f32
    };
    let (mut near, mut err) = (0, 0.0f32);
    for (p, v) in &t {
        assert!(*v <= 1.0 + 1e-4, "texel at {p}: {v} is above the sky's radiance");
        let outside = p.x.abs().max(p.z.abs());
        if (0.6..0.9).contains(&outside) && p.x.abs().min(p.z.abs()) < 0.4 {
            let want = open_share(*p);
            assert!(want < 0.85, "a texel at {p} next to the box sees {want} of the sky");
            err += (v - want).abs();
            near += 1;
        }
        if outside > 1.9 {
            assert!(*v > 0.93, "a texel at {p}, far from the box, holds {v}");
        }
    }
    assert!(near > 20, "{near} texels next to the box");
    assert!(err / (near as f32) < 0.02, "mean error {} next to the box", err / near as f32);
}

#[test]
fn emitter_light_is_sampled_until_each_texel_is_within_the_target() {
    // Under a small emitter every texel starts with 32 emitter samples; the adaptive default
    // takes more where its light is still noisy (half of the points drawn on the panel are
    // black, so each sample is a coin toss), up to 8x as many. Measured: p90 of the texels'
    // relative error 14% against 39% for 32 fixed samples (7% with no cap on the doublings,
    // 3% with 4,096 fixed samples); 13% once filtered as soft light is.
    let h = 0.5;
    let (scene, floor) = half_lit_emitter(h);
    let p90 = |o: &BakeOptions| {
        let baked = bake(&scene, o, &Silent).unwrap();
        let q = 1.0 / 8.0 / 4.0;
        let offsets = [(-q, -q), (q, -q), (-q, q), (q, q)];
        let pairs: Vec<(f32, f32)> = texels(&scene, &baked, floor)
            .into_iter()
            .map(|(p, v)| (v, offsets.iter().map(|&(dx, dz)| half_lit_integral(p + Vec3::new(dx, 0.0, dz), h)).sum::<f32>() / 4.0))
            .collect();
        // The texels the target holds to their own light: those brighter than a fifth of the
        // mean (darker ones are held to that fifth's absolute error).
        let mean = pairs.iter().map(|p| p.1).sum::<f32>() / pairs.len() as f32;
        let mut errors: Vec<f32> = pairs.iter().filter(|p| p.1 > 0.2 * mean).map(|&(v, want)| (v - want).abs() / want).collect();
        assert!(errors.len() > 100);
        errors.sort_by(f32::total_cmp);
        errors[errors.len() * 9 / 10]
    };
    // The sampling alone first (no filter), then with the default filter on top.
    let base = BakeOptions { supersample: 2, indirect_filter: 0, ..direct_only() };
    let adaptive = p90(&base);
    let fixed = p90(&BakeOptions { target_error: 0.0, ..base.clone() });
    let filtered = p90(&BakeOptions { indirect_filter: BakeOptions::default().indirect_filter, ..base.clone() });
    eprintln!("emitter light, p90 relative error per texel: adaptive {adaptive:.4}, 32 fixed samples {fixed:.4}, adaptive and filtered {filtered:.4}");
    assert!(adaptive < 0.2, "adaptive p90 {adaptive}");
    assert!(adaptive < fixed * 0.5, "adaptive p90 {adaptive} against 32 fixed samples' {fixed}");
    assert!(filtered <= adaptive * 1.02, "the filter added error: p90 {filtered} against {adaptive}");
}
