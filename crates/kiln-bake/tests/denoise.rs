//! The soft light's sampling and denoiser against references: a room lit by a sun through
//! its window (most of its light indirect) baked with default settings against a converged
//! bake of the same scene (many rays, no denoiser), judged by percentiles of the per-texel
//! error; a punctual shadow edge that stays as sharp as direct light alone makes it; and the
//! same bytes whatever the thread count.

use glam::{Mat4, Vec2, Vec3, Vec4};
use kiln_bake::{bake, BakeOptions, Baked, Silent};
use kiln_scene::procedural::{box_primitive, SceneBuilder};
use kiln_scene::{LayerKind, LightKind, LightMode, Scene};
use kiln_testkit::texel_centres;

/// A 4 x 3 x 4 m room of boxes (walls 0.2 m thick standing on a floor slab that runs under
/// them), a 1.5 x 1 m window in its +z wall, a pillar, and a sun shining in through the window.
fn window_room() -> Scene {
    let mut b = SceneBuilder::default();
    let white = b.material("white", Vec4::new(0.7, 0.7, 0.7, 1.0));
    let slab = |b: &mut SceneBuilder, name: &str, lo: Vec3, hi: Vec3| {
        let m = b.mesh(name, vec![box_primitive((hi - lo) * 0.5, Some(white))]);
        b.node(name, Mat4::from_translation((lo + hi) * 0.5), Some(m));
    };
    slab(&mut b, "floor", Vec3::new(-2.2, -0.2, -2.2), Vec3::new(2.2, 0.0, 2.2));
    slab(&mut b, "ceiling", Vec3::new(-2.2, 3.0, -2.2), Vec3::new(2.2, 3.2, 2.2));
    slab(&mut b, "west", Vec3::new(-2.2, 0.0, -2.2), Vec3::new(-2.0, 3.0, 2.2));
    slab(&mut b, "east", Vec3::new(2.0, 0.0, -2.2), Vec3::new(2.2, 3.0, 2.2));
    slab(&mut b, "north", Vec3::new(-2.0, 0.0, -2.2), Vec3::new(2.0, 3.0, -2.0));
    slab(&mut b, "south-left", Vec3::new(-2.0, 0.0, 2.0), Vec3::new(-0.75, 3.0, 2.2));
    slab(&mut b, "south-right", Vec3::new(0.75, 0.0, 2.0), Vec3::new(2.0, 3.0, 2.2));
    slab(&mut b, "sill", Vec3::new(-0.75, 0.0, 2.0), Vec3::new(0.75, 1.0, 2.2));
    slab(&mut b, "lintel", Vec3::new(-0.75, 2.0, 2.0), Vec3::new(0.75, 3.0, 2.2));
    slab(&mut b, "pillar", Vec3::new(0.5, 0.0, -1.0), Vec3::new(1.0, 3.0, -0.5));
    b.point_light("sun", Vec3::ZERO, Vec3::ONE, 3.0);
    let mut scene = b.build();
    scene.lights[0].kind = LightKind::Directional;
    scene.lights[0].mode = LightMode::Baked;
    let n = scene.nodes.iter().position(|n| n.light.is_some()).unwrap();
    let q = glam::Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::new(0.25, -0.55, -1.0).normalize());
    scene.nodes[n].local = Mat4::from_quat(q);
    scene.nodes[n].trs.rotation = q;
    scene.update_world_transforms();
    scene
}

/// Every texel of the baked layer on a face seen from inside the room: (page, x, y, world
/// position, E/pi), in page order (the same for every bake of one scene at one density).
fn room_texels(scene: &Scene, baked: &Baked) -> Vec<(usize, u32, u32, Vec3, f32)> {
    texels_where(scene, baked, &|_, p, n| {
        // Faces seen from the room only: a step off the face is in its air.
        let q = p + n * 0.01;
        let air = q.x.abs() < 2.0 && q.z.abs() < 2.0 && q.y > 0.0 && q.y < 3.0;
        let in_pillar = q.x > 0.5 && q.x < 1.0 && q.z > -1.0 && q.z < -0.5;
        air && !in_pillar
    })
}

/// Every covered texel of node `node`: (world position, E/pi).
fn node_texels(scene: &Scene, baked: &Baked, node: usize) -> Vec<(Vec3, f32)> {
    texels_where(scene, baked, &|n, _, _| n == node).into_iter().map(|t| (t.3, t.4)).collect()
}

/// Every texel of the baked layer whose centre lies on a triangle for which `keep(node,
/// position, face normal)` holds: (page, x, y, world position, E/pi), in page order.
fn texels_where(scene: &Scene, baked: &Baked, keep: &dyn Fn(usize, Vec3, Vec3) -> bool) -> Vec<(usize, u32, u32, Vec3, f32)> {
    let out = &baked.output;
    let layer = &out.layers.iter().find(|(k, _)| *k == LayerKind::Baked).unwrap().1;
    let mut result = Vec::new();
    for inst in &out.instances {
        let node = &scene.nodes[inst.node];
        let mesh = node.mesh.unwrap();
        let (pw, ph) = out.page_sizes[inst.page];
        for (pi, _) in scene.meshes[mesh].primitives.iter().enumerate() {
            let prim = &out.primitives[&(mesh, pi)];
            for t in texel_centres(prim.uv1.as_ref().unwrap(), &prim.indices, (pw, ph), inst.scale_offset) {
                let p = node.world.transform_point3(t.at(&prim.positions));
                if keep(inst.node, p, node.world.transform_vector3(t.face(&prim.positions)).normalize()) {
                    result.push((inst.page, t.x, t.y, p, layer[inst.page][(t.y * pw + t.x) as usize][0]));
                }
            }
        }
    }
    result
}

/// The light of 4x4-texel blocks of the page (the texels of the room in each).
fn blocks(texels: &[(usize, u32, u32, Vec3, f32)]) -> Vec<f64> {
    let mut sums: std::collections::BTreeMap<(usize, u32, u32), (f64, u32)> = Default::default();
    for &(page, x, y, _, v) in texels {
        let e = sums.entry((page, x / 4, y / 4)).or_default();
        e.0 += v as f64;
        e.1 += 1;
    }
    // Blocks at least half covered (a corner texel alone is a noisy block).
    sums.into_values().filter(|&(_, n)| n >= 8).map(|(s, _)| s).collect()
}

/// Relative errors of `got` against `want`: the median and 90th percentile per texel, the
/// same over 4x4 blocks, and the error of the total light.
struct Errors {
    texel: (f32, f32),
    block: (f32, f32),
    total: f32,
}

fn percentiles(mut e: Vec<f32>) -> (f32, f32) {
    e.sort_by(f32::total_cmp);
    (e[e.len() / 2], e[e.len() * 9 / 10])
}

fn errors(got: &[(usize, u32, u32, Vec3, f32)], want: &[(usize, u32, u32, Vec3, f32)]) -> Errors {
    assert_eq!(got.len(), want.len());
    let rel = |g: f64, w: f64| ((g - w) / w.max(1e-9)).abs() as f32;
    let texel = percentiles(got.iter().zip(want).map(|(g, w)| rel(g.4 as f64, w.4 as f64)).collect());
    let (g, w) = (blocks(got), blocks(want));
    let block = percentiles(g.iter().zip(&w).map(|(g, w)| rel(*g, *w)).collect());
    let total = |v: &[f64]| v.iter().sum::<f64>();
    Errors { texel, block, total: rel(total(&g), total(&w)) }
}

impl std::fmt::Display for Errors {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let pc = |x: f32| x * 100.0;
        write!(
            f,
            "per texel median {:.2}% p90 {:.2}%; 4x4 blocks median {:.2}% p90 {:.2}%; total {:.2}%",
            pc(self.texel.0),
            pc(self.texel.1),
            pc(self.block.0),
            pc(self.block.1),
            pc(self.total)
        )
    }
}

fn base() -> BakeOptions {
    BakeOptions { texels_per_unit: Some(5.0), bounces: 2, world_map: None, ..Default::default() }
}

/// The converged reference: 2048 rays per texel and bounce, no denoiser.
fn reference(scene: &Scene) -> Vec<(usize, u32, u32, Vec3, f32)> {
    let o = BakeOptions { indirect_samples: 2048, max_indirect_samples: 2048, target_error: 0.0, indirect_filter: 0, ..base() };
    room_texels(scene, &bake(scene, &o, &Silent).unwrap())
}

#[test]
fn a_room_lit_through_its_window_converges_at_default_quality() {
    let scene = window_room();
    let want = reference(&scene);
    assert!(want.len() > 1500, "{} texels in the room", want.len());
    let mut rows = Vec::new();
    for (what, o) in [
        ("default", base()),
        ("adaptive, no denoiser", BakeOptions { indirect_filter: 0, ..base() }),
        ("fixed 32 rays, no denoiser", BakeOptions { target_error: 0.0, indirect_filter: 0, ..base() }),
        ("fixed 32 rays, denoiser", BakeOptions { target_error: 0.0, ..base() }),
    ] {
        let t = std::time::Instant::now();
        let baked = bake(&scene, &o, &Silent).unwrap();
        let secs = t.elapsed().as_secs_f64();
        if let Ok(dir) = std::env::var("KILN_TEST_PAGES") {
            save_pages(&baked, &format!("{dir}/{}", what.replace([' ', ','], "_")));
        }
        let e = errors(&room_texels(&scene, &baked), &want);
        let rays: Vec<String> = baked.stats.soft_samples.iter().map(|(n, r)| format!("{n} {r:.0}")).collect();
        eprintln!("{what}: {e}; rays per texel: {}; {secs:.2} s", rays.join(", "));
        rows.push(e);
    }
    let d = &rows[0];
    // The reference has noise of its own (2048 rays: a few % per texel), so per texel the
    // bound is loose; over blocks it is small.
    assert!(d.block.0 < 0.03 && d.block.1 < 0.08 && d.total < 0.015, "default: {d}");
    assert!(d.texel.0 < 0.06 && d.texel.1 < 0.15, "default: {d}");
    // The denoiser takes away much of the noise that is left, per texel...
    assert!(d.texel.1 < 0.7 * rows[1].texel.1, "the denoiser brings p90 per texel only from {} to {}", rows[1].texel.1, d.texel.1);
    assert!(rows[3].texel.1 < 0.7 * rows[2].texel.1, "denoising 32 rays: p90 per texel {} from {}", rows[3].texel.1, rows[2].texel.1);
    // ...without adding much error of its own over blocks.
    assert!(d.block.1 < rows[1].block.1 + 0.01, "the denoiser adds error over blocks: {} against {}", d.block.1, rows[1].block.1);
}

/// A floor lit by a sun with a box's shadow: texels along z = 0 across the shadow's far
/// edge, (x, E/pi).
fn shadow_profile(o: &BakeOptions) -> Vec<(f32, f32)> {
    let mut b = SceneBuilder::default();
    let white = b.material("white", Vec4::new(0.8, 0.8, 0.8, 1.0));
    let plane = b.mesh("plane", vec![kiln_scene::procedural::plane_primitive(4.0, 1, Some(white))]);
    b.node("floor", Mat4::IDENTITY, Some(plane));
    let cube = b.mesh("box", vec![box_primitive(Vec3::splat(0.5), Some(white))]);
    b.node("box", Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)), Some(cube));
    b.point_light("sun", Vec3::ZERO, Vec3::ONE, 3.0);
    let mut scene = b.build();
    scene.lights[0].kind = LightKind::Directional;
    scene.lights[0].mode = LightMode::Baked;
    let n = scene.nodes.iter().position(|n| n.light.is_some()).unwrap();
    // Light travelling along (-0.55, -1, 0): the box's shadow ends at x = -1.05.
    let q = glam::Quat::from_rotation_arc(Vec3::NEG_Z, Vec3::new(-0.55, -1.0, 0.0).normalize());
    scene.nodes[n].local = Mat4::from_quat(q);
    scene.nodes[n].trs.rotation = q;
    scene.update_world_transforms();
    let baked = bake(&scene, o, &Silent).unwrap();
    let mut row: Vec<(f32, f32)> = node_texels(&scene, &baked, 0)
        .into_iter()
        .filter(|(p, _)| p.z.abs() < 0.07 && p.x > -1.8 && p.x < -0.6 && p.y.abs() < 1e-3)
        .map(|(p, v)| (p.x, v))
        .collect();
    row.sort_by(|a, b| a.0.total_cmp(&b.0));
    row
}

/// Texels whose value lies between 10% and 90% of the way from the shadow's level to the
/// lit level.
fn edge_width(row: &[(f32, f32)]) -> usize {
    let mean = |v: &[(f32, f32)]| v.iter().map(|t| t.1).sum::<f32>() / v.len() as f32;
    let (lit, dark) = (mean(&row[..3]), mean(&row[row.len() - 3..]));
    row.iter().filter(|t| t.1 < dark + 0.9 * (lit - dark) && t.1 > dark + 0.1 * (lit - dark)).count()
}

#[test]
fn a_punctual_shadow_edge_stays_as_sharp_as_direct_light_makes_it() {
    let o = BakeOptions { texels_per_unit: Some(8.0), world_map: None, ..Default::default() };
    let direct = shadow_profile(&BakeOptions { bounces: 0, ..o.clone() });
    let full = shadow_profile(&o);
    assert!(direct.len() >= 8, "{} texels across the edge", direct.len());
    let (wd, wf) = (edge_width(&direct), edge_width(&full));
    eprintln!("shadow edge: {wd} texel(s) wide with direct light alone, {wf} with denoised bounces");
    assert!(wd <= 2 && wf <= wd, "the edge is {wf} texels wide after the bounces, {wd} before");
    // The bounces did add light on both sides.
    assert!(full[0].1 > direct[0].1 && full[full.len() - 1].1 > direct[direct.len() - 1].1);
}

/// A wall 1 m high, 0.2 m thick and 8 m long standing on an 8x8 m floor under a uniform sky,
/// direct light only: the floor's E/pi at `p` is the sky's radiance times the share of
/// cosine-weighted directions the wall leaves open, found here with a slab test over a fine
/// grid of directions (independent of the bake's rays).
fn open_share_beside_the_wall(p: Vec3) -> f32 {
    let (lo, hi) = (Vec3::new(0.0, 0.0, -4.0), Vec3::new(0.2, 1.0, 4.0));
    let n = 160;
    let mut open = 0;
    for i in 0..n {
        for j in 0..n {
            let dir = kiln_bake::cosine_direction(Vec3::Y, (i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            let inv = dir.recip();
            let (t0, t1) = ((lo - p) * inv, (hi - p) * inv);
            let blocked = t0.min(t1).max_element().max(0.0) <= t0.max(t1).min_element();
            open += !blocked as u32;
        }
    }
    open as f32 / (n * n) as f32
}

/// The same for a point `p` of the wall's face towards -x: the floor hides what lies below the
/// horizon (within its 8 m).
fn open_share_of_the_wall(p: Vec3) -> f32 {
    let n = 160;
    let mut open = 0;
    for i in 0..n {
        for j in 0..n {
            let dir = kiln_bake::cosine_direction(Vec3::NEG_X, (i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            let hits_floor = dir.y < 0.0 && {
                let q = p + dir * (-p.y / dir.y);
                q.x.abs() <= 4.0 && q.z.abs() <= 4.0
            };
            open += !hits_floor as u32;
        }
    }
    open as f32 / (n * n) as f32
}

/// A uniform white sky as the only light, no bounces: corners darken by the sky they hide,
/// in closed form.
fn sky_only(tpu: f32) -> BakeOptions {
    BakeOptions {
        texels_per_unit: Some(tpu),
        bounces: 0,
        world_map: None,
        sky: Some(kiln_scene::Sky::uniform(Vec3::ONE)),
        ..Default::default()
    }
}

#[test]
fn the_foot_of_a_wall_darkens_as_the_closed_form_says_without_a_line() {
    let mut b = SceneBuilder::default();
    let white = b.material("white", Vec4::new(0.8, 0.8, 0.8, 1.0));
    let plane = b.mesh("plane", vec![kiln_scene::procedural::plane_primitive(8.0, 1, Some(white))]);
    let floor = b.node("floor", Mat4::IDENTITY, Some(plane));
    let wall = b.mesh("wall", vec![box_primitive(Vec3::new(0.1, 0.5, 4.0), Some(white))]);
    let wall = b.node("wall", Mat4::from_translation(Vec3::new(0.1, 0.5, 0.0)), Some(wall));
    let scene = b.build();
    let tpu = 10.0;
    let baked = bake(&scene, &sky_only(tpu), &Silent).unwrap();
    // Floor texels along the middle of the wall, wholly on the open side (x < 0), up to 1.5 m out.
    let texel = 1.0 / tpu;
    let mut rows: Vec<(f32, f32, f32)> = node_texels(&scene, &baked, floor)
        .into_iter()
        .filter(|(p, _)| p.z.abs() < 1.0 && p.x < -0.5 * texel && p.x > -1.5)
        .map(|(p, v)| (-p.x, v, open_share_beside_the_wall(p)))
        .collect();
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(rows.len() > 200, "{} texels", rows.len());
    let rel = |r: &(f32, f32, f32)| (r.1 - r.2) / r.2;
    let mut all: Vec<f32> = rows.iter().map(|r| rel(r).abs()).collect();
    all.sort_by(f32::total_cmp);
    // The two texel columns against the wall: where a dark or bright line would show.
    let foot: Vec<&(f32, f32, f32)> = rows.iter().filter(|r| r.0 < 2.0 * texel).collect();
    let foot_mean = foot.iter().map(|r| rel(r)).sum::<f32>() / foot.len() as f32;
    let foot_worst = foot.iter().map(|r| rel(r).abs()).fold(0.0, f32::max);
    eprintln!(
        "floor beside the wall: median {:.2}%, p90 {:.2}%; the two columns at its foot: mean {:+.2}%, worst {:.2}% (closed form there {:.3})",
        all[all.len() / 2] * 100.0,
        all[all.len() * 9 / 10] * 100.0,
        foot_mean * 100.0,
        foot_worst * 100.0,
        foot[0].2
    );
    assert!(all[all.len() / 2] < 0.02 && all[all.len() * 9 / 10] < 0.05, "the floor's light off the closed form");
    assert!(foot_mean.abs() < 0.03 && foot_worst < 0.08, "a line along the wall's foot: mean {foot_mean}, worst {foot_worst}");
    // The wall's face towards the open side, its lowest texels included (their points lie on
    // the corner's line: rays from there must not slip under the floor).
    let face: Vec<(f32, f32, f32)> =
        texels_where(&scene, &baked, &|node, p, n| node == wall && n.x < -0.99 && p.z.abs() < 1.0 && p.y < 0.5)
            .into_iter()
            .map(|t| (t.3.y, t.4, open_share_of_the_wall(t.3)))
            .collect();
    let low: Vec<&(f32, f32, f32)> = face.iter().filter(|r| r.0 < 1.5 * texel).collect();
    let worst = |v: &[&(f32, f32, f32)]| v.iter().map(|r| rel(r).abs()).fold(0.0, f32::max);
    let all_face: Vec<&(f32, f32, f32)> = face.iter().collect();
    eprintln!(
        "wall face: {} texels, worst {:.2}%; its lowest {} texels: worst {:.2}% (closed form {:.3})",
        face.len(),
        worst(&all_face) * 100.0,
        low.len(),
        worst(&low) * 100.0,
        low[0].2
    );
    assert!(low.len() >= 20 && worst(&low) < 0.08, "a line along the wall's foot on the wall");
    // As the renderer reads it: bilinear lookups just above the foot, where the texels along
    // the edge (whose one point lies on the corner's line) take part.
    let lookups: Vec<f32> = (0..40)
        .map(|i| {
            let p = Vec3::new(0.0, 0.2 * texel, -1.0 + i as f32 * 0.05);
            let v = lookup(&scene, &baked, wall, p, Vec3::NEG_X);
            (v - open_share_of_the_wall(p)) / open_share_of_the_wall(p)
        })
        .collect();
    let mean = lookups.iter().sum::<f32>() / lookups.len() as f32;
    let worst = lookups.iter().map(|e| e.abs()).fold(0.0, f32::max);
    eprintln!("bilinear lookups a fifth of a texel above the foot: mean {:+.2}%, worst {:.2}%", mean * 100.0, worst * 100.0);
    assert!(mean.abs() < 0.03 && worst < 0.08, "a line along the wall's foot as the renderer reads it: mean {mean}, worst {worst}");
}

/// Two walls modelled as boxes, as Blender scenes have them: the end of wall B is pressed
/// against wall A's face, so its texels see only the inside of A. Along the corner line the
/// depth test cannot tell B's end from the faces that meet there, and a rasteriser shows it
/// in dots: it must hold the corner's light, not black.
#[test]
fn a_wall_end_pressed_against_another_wall_holds_the_corner_light() {
    let mut b = SceneBuilder::default();
    let white = b.material("white", Vec4::new(0.8, 0.8, 0.8, 1.0));
    let slab = |b: &mut SceneBuilder, name: &str, lo: Vec3, hi: Vec3| {
        let m = b.mesh(name, vec![box_primitive((hi - lo) * 0.5, Some(white))]);
        b.node(name, Mat4::from_translation((lo + hi) * 0.5), Some(m))
    };
    slab(&mut b, "floor", Vec3::new(-2.5, -0.2, -2.0), Vec3::new(1.0, 0.0, 2.0));
    let a = slab(&mut b, "wall A", Vec3::new(-2.2, 0.0, -2.0), Vec3::new(-2.0, 2.0, 2.0));
    let wall_b = slab(&mut b, "wall B", Vec3::new(-2.0, 0.0, -0.1), Vec3::new(0.0, 2.0, 0.1));
    let scene = b.build();
    let tpu = 20.0;
    let texel = 1.0 / tpu;
    let baked = bake(&scene, &sky_only(tpu), &Silent).unwrap();
    // B's end (facing -x into A), its texels nearest the corner on B's +z side.
    let end =
        texels_where(&scene, &baked, &|node, p, n| node == wall_b && n.x < -0.99 && p.z > 0.1 - 1.5 * texel && p.y > 0.3 && p.y < 1.7);
    // The corner's own light: A's face and B's +z face within a texel and a half of the line.
    let corner = texels_where(&scene, &baked, &|node, p, n| {
        let on_a = node == a && n.x > 0.99 && p.z > 0.1 && p.z < 0.1 + 1.5 * texel;
        let on_b = node == wall_b && n.z > 0.99 && p.x < -2.0 + 1.5 * texel;
        (on_a || on_b) && p.y > 0.2 && p.y < 1.8
    });
    assert!(end.len() >= 20 && corner.len() >= 40, "{} end texels, {} corner texels", end.len(), corner.len());
    let corner_at = |y: f32| {
        let near: Vec<f32> = corner.iter().filter(|t| (t.3.y - y).abs() < texel).map(|t| t.4).collect();
        near.iter().sum::<f32>() / near.len().max(1) as f32
    };
    // No texel of the end is black: each holds at least a third of the corner's light.
    let darkest = end.iter().map(|t| t.4 / corner_at(t.3.y)).fold(f32::MAX, f32::min);
    // As the renderer reads it on the corner's line, a fifth of a texel in from the edge, on
    // B's end against the faces that meet there: A's and B's side.
    let mut worst = 0f32;
    for i in 0..13 {
        let y = 0.3 + 0.1 * i as f32;
        let on_end = lookup(&scene, &baked, wall_b, Vec3::new(-2.0, y, 0.1 - 0.2 * texel), Vec3::NEG_X);
        let on_a = lookup(&scene, &baked, a, Vec3::new(-2.0, y, 0.1 + 0.2 * texel), Vec3::X);
        let on_side = lookup(&scene, &baked, wall_b, Vec3::new(-2.0 + 0.2 * texel, y, 0.1), Vec3::Z);
        let line = 0.5 * (on_a + on_side);
        worst = worst.max((on_end - line).abs() / line);
    }
    eprintln!(
        "B's end beside the corner: {} texels, the darkest {:.2} of the corner's light ({:.3}); on the corner's line, off the faces that meet there by {:.1}% at worst",
        end.len(),
        darkest,
        corner_at(1.0),
        worst * 100.0
    );
    assert!(darkest > 0.33, "B's end is dark by the corner: {darkest:.2} of the corner's light");
    assert!(worst < 0.25, "a dot on the corner's line: B's end is off the faces that meet there by {:.0}%", worst * 100.0);
}

/// The baked layer's bilinear lookup at world point `p` on the face of node `node` facing
/// `facing`, as the renderer does it (TEXCOORD_1 through the instance's scale-offset).
fn lookup(scene: &Scene, baked: &Baked, node: usize, p: Vec3, facing: Vec3) -> f32 {
    let out = &baked.output;
    let inst = out.instances.iter().find(|i| i.node == node).unwrap();
    let n = &scene.nodes[node];
    let local = n.world.inverse().transform_point3(p);
    let mesh = n.mesh.unwrap();
    let prim = &out.primitives[&(mesh, 0)];
    let uv1 = prim.uv1.as_ref().unwrap();
    for t in prim.indices.chunks_exact(3) {
        let v = [0, 1, 2].map(|k| prim.positions[t[k] as usize]);
        let face = (v[1] - v[0]).cross(v[2] - v[0]);
        if face.normalize().dot(facing) < 0.99 {
            continue;
        }
        // Barycentric by sub-areas.
        let area = |a: Vec3, b: Vec3, c: Vec3| (b - a).cross(c - a).dot(face);
        let total = area(v[0], v[1], v[2]);
        let l = [area(local, v[1], v[2]) / total, area(v[0], local, v[2]) / total, area(v[0], v[1], local) / total];
        if l.iter().all(|&x| x >= -1e-6) {
            let uv = uv1[t[0] as usize] * l[0] + uv1[t[1] as usize] * l[1] + uv1[t[2] as usize] * l[2];
            let so = inst.scale_offset;
            let page_uv = uv * Vec2::new(so.x, so.y) + Vec2::new(so.z, so.w);
            let (w, h) = out.page_sizes[inst.page];
            let layer = &out.layers.iter().find(|(k, _)| *k == LayerKind::Baked).unwrap().1[inst.page];
            let (fx, fy) = (page_uv.x * w as f32 - 0.5, page_uv.y * h as f32 - 0.5);
            let (x0, y0) = (fx.floor().max(0.0) as u32, fy.floor().max(0.0) as u32);
            let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
            let at = |x: u32, y: u32| layer[(y.min(h - 1) * w + x.min(w - 1)) as usize][0];
            return (at(x0, y0) * (1.0 - tx) + at(x0 + 1, y0) * tx) * (1.0 - ty)
                + (at(x0, y0 + 1) * (1.0 - tx) + at(x0 + 1, y0 + 1) * tx) * ty;
        }
    }
    panic!("{p} is not on node {node}'s face towards {facing}");
}

/// Writes each page of the baked layer as a PNG (E/pi scaled so 1 is white, sRGB-ish gamma),
/// for looking at.
fn save_pages(baked: &Baked, stem: &str) {
    let out = &baked.output;
    let layer = &out.layers.iter().find(|(k, _)| *k == LayerKind::Baked).unwrap().1;
    for (p, texels) in layer.iter().enumerate() {
        let (w, h) = out.page_sizes[p];
        let img = image::RgbImage::from_fn(w, h, |x, y| {
            let v = texels[(y * w + x) as usize];
            image::Rgb(v.map(|c| ((c * 4.0).clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0) as u8))
        });
        let img = image::imageops::resize(&img, w * 3, h * 3, image::imageops::FilterType::Nearest);
        img.save(format!("{stem}-page{p}.png")).unwrap();
    }
}

/// The figures of the README's table: each `--quality` on the window room against the
/// converged bake (run with `--ignored --nocapture`, in release).
#[test]
#[ignore]
fn quality_table() {
    let scene = window_room();
    let want = reference(&scene);
    for q in [kiln_bake::Quality::Draft, kiln_bake::Quality::Default, kiln_bake::Quality::Final] {
        let o = q.apply(base());
        let t = std::time::Instant::now();
        let baked = bake(&scene, &o, &Silent).unwrap();
        let secs = t.elapsed().as_secs_f64();
        let e = errors(&room_texels(&scene, &baked), &want);
        let rays: Vec<String> = baked.stats.soft_samples.iter().map(|(n, r)| format!("{n} {r:.0}")).collect();
        eprintln!("{q:?}: {e}; rays per texel: {}; {secs:.2} s, {} texels", rays.join(", "), baked.stats.texels);
    }
}
