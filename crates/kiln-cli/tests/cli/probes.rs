//! Light probes end to end: `kiln bake --probe-spacing` writes them, and `kiln render` lights a
//! dynamic white sphere from them (the default where a file has probes): each pixel of the
//! sphere shows the file's SH, blended at the sphere's centre by kiln-probes and evaluated on
//! the CPU for the analytic sphere's normal there, under every GL configuration (the GLES2
//! minimums included: the nine SH vectors ride in the vertex stage's budget).

use crate::common::{run_ok, scratch, srgb, KilnRun, GL_CONFIGS};
use glam::{Mat4, Vec3, Vec4};
use kiln_scene::procedural::{box_primitive, plane_primitive, uv_sphere, SceneBuilder};

const W: u32 = 96;
const H: u32 = 96;
const CENTRE: Vec3 = Vec3::new(0.0, 0.8, 0.0);
const RADIUS: f32 = 0.4;

/// The sphere scene (a grey floor, a red wall, a dynamic white ball) baked with probes 0.8 m
/// apart under a blue sky.
fn baked_sphere_scene(dir: &std::path::Path) -> std::path::PathBuf {
    let mut b = SceneBuilder::default();
    let grey = b.material("grey", Vec4::new(0.5, 0.5, 0.5, 1.0));
    let red = b.material("red", Vec4::new(0.8, 0.1, 0.1, 1.0));
    let white = b.material("white", Vec4::ONE);
    let floor = b.mesh("floor", vec![plane_primitive(6.0, 1, Some(grey))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let wall = b.mesh("wall", vec![box_primitive(Vec3::new(0.1, 1.0, 2.0), Some(red))]);
    b.node("wall", Mat4::from_translation(Vec3::new(-1.2, 1.0, 0.0)), Some(wall));
    let ball = b.mesh("ball", vec![uv_sphere(RADIUS, 24, 48, Some(white))]);
    let sphere = b.node("ball", Mat4::from_translation(CENTRE), Some(ball));
    let mut scene = b.build();
    scene.nodes[sphere].marked_dynamic = true;
    let input = dir.join("in.glb");
    std::fs::write(&input, kiln_scene::to_glb(&scene)).unwrap();
    let baked = dir.join("baked.glb");
    let bake = [
        "bake",
        input.to_str().unwrap(),
        "-o",
        baked.to_str().unwrap(),
        "--probe-spacing",
        "0.8",
        "--texels-per-unit",
        "6",
        "--samples",
        "16",
        "--bounces",
        "1",
        "--no-world-maps",
        "--sky-gradient",
        "0.3,0.35,0.4:0.2,0.4,1.0",
    ];
    let out = run_ok(&bake, &[]);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("light probes:") && said.contains("tetrahedra"), "{said}");
    baked
}

/// Pixel errors (largest channel, of 255) of `rgba` against `sh` evaluated on the CPU at the
/// normal of the analytic sphere (`centre`, `radius`) each pixel of `cam` sees, off its
/// silhouette; sorted.
fn sphere_errors(rgba: &[u8], cam: &kiln_testkit::OracleCamera, centre: Vec3, radius: f32, sh: &kiln_probes::Sh9) -> Vec<f32> {
    let mut errors = Vec::new();
    for y in 0..cam.height {
        for x in 0..cam.width {
            let ray = cam.ray(x, y);
            // The analytic sphere; pixels near its silhouette (where the mesh's facets and
            // the sphere part) are left out.
            let oc = ray.origin - centre;
            let bq = oc.dot(ray.dir);
            let disc = bq * bq - (oc.length_squared() - radius * radius);
            if disc <= 0.0 {
                continue;
            }
            let t = -bq - disc.sqrt();
            let n = (ray.origin + ray.dir * t - centre) / radius;
            if n.dot(-ray.dir) < 0.35 {
                continue;
            }
            let want = sh.eval(n).to_array().map(|c| srgb(c) * 255.0);
            let at = ((y * cam.width + x) * 4) as usize;
            errors.push((0..3).map(|c| (rgba[at + c] as f32 - want[c]).abs()).fold(0.0, f32::max));
        }
    }
    errors.sort_by(f32::total_cmp);
    errors
}

#[test]
fn a_dynamic_sphere_shows_the_probes_sh() {
    let dir = scratch("probes-sphere");
    let baked = baked_sphere_scene(&dir);

    let file = kiln_scene::load(&baked, &Default::default()).unwrap();
    let field = file.baked.as_ref().unwrap().probes.as_ref().expect("the file has probes");
    let sh = field.sh_at(CENTRE, &mut kiln_probes::Cursor::default());
    // Not vacuous: the light has direction (sky above, grey floor below, the red wall).
    let (up, down, west, east) = (sh.eval(Vec3::Y), sh.eval(Vec3::NEG_Y), sh.eval(Vec3::NEG_X), sh.eval(Vec3::X));
    assert!(up.z > 1.5 * down.z && west.x / west.z > 1.1 * east.x / east.z, "up {up}, down {down}, towards the wall {west}, away {east}");

    let eye = Vec3::new(0.3, 1.1, 2.2);
    let cam = kiln_testkit::OracleCamera { eye, target: CENTRE, up: Vec3::Y, fov_y: 40f32.to_radians(), near: 0.05, width: W, height: H };
    for (config, env) in GL_CONFIGS {
        let rgba = KilnRun::render(&baked, &dir.join(format!("{config}.png")))
            .linear()
            .size(W, H)
            .camera(eye, CENTRE, 40.0)
            .args(["--near", "0.05", "--background", "0,0,0"])
            .env(env)
            .rgba();
        let errors = sphere_errors(&rgba, &cam, CENTRE, RADIUS, &sh);
        assert!(errors.len() > 1500, "[{config}] {} sphere pixels", errors.len());
        let p95 = errors[errors.len() * 95 / 100];
        let worst = *errors.last().unwrap();
        eprintln!("[{config}] {} sphere pixels: p95 {p95:.2}/255, worst {worst:.2}/255", errors.len());
        assert!(p95 <= 2.0 && worst <= 5.0, "[{config}] the sphere is off its SH: p95 {p95}/255, worst {worst}/255");
    }
}

#[test]
fn the_probes_view_shades_each_probe_by_its_sh() {
    let dir = scratch("probes-view");
    let baked = baked_sphere_scene(&dir);
    let file = kiln_scene::load(&baked, &Default::default()).unwrap();
    let field = file.baked.as_ref().unwrap().probes.as_ref().expect("the file has probes");
    // A probe on the grid's front face, clear of the ball, seen from in front at arm's
    // length (no other probe between).
    let front = field.positions.iter().map(|p| p.z).fold(f32::MIN, f32::max);
    let near = |p: &Vec3| p.distance(Vec3::new(1.2, 1.0, front));
    let (i, &probe) = field.positions.iter().enumerate().min_by(|a, b| near(a.1).total_cmp(&near(b.1))).unwrap();
    let radius = kiln_render::passes::probes::sphere_radius(field);
    let eye = probe + Vec3::new(0.1, 0.15, 6.0 * radius);
    let cam = kiln_testkit::OracleCamera { eye, target: probe, up: Vec3::Y, fov_y: 40f32.to_radians(), near: 0.01, width: W, height: H };
    for (config, env) in GL_CONFIGS {
        let run = |view: &str| {
            KilnRun::render(&baked, &dir.join(format!("{view}-{config}.png")))
                .linear()
                .size(W, H)
                .camera(eye, probe, 40.0)
                .args(["--near", "0.01", "--background", "0,0,0", "--view", view])
                .env(env)
                .rgba()
        };
        let rgba = run("probes");
        let errors = sphere_errors(&rgba, &cam, probe, radius, &field.sh[i]);
        assert!(errors.len() > 1000, "[{config}] {} pixels of probe {i}'s sphere", errors.len());
        // Lines of the mesh pass in front of the sphere here and there.
        let (p90, p50) = (errors[errors.len() * 90 / 100], errors[errors.len() / 2]);
        eprintln!("[{config}] probe {i}'s sphere, {} pixels: p50 {p50:.2}/255, p90 {p90:.2}/255", errors.len());
        assert!(p50 <= 1.5 && p90 <= 2.5, "[{config}] probe {i}'s sphere is off its SH: p50 {p50}/255, p90 {p90}/255");
        // Not vacuous: the final view has no sphere there, and the edges are drawn.
        let plain = run("final");
        let off = sphere_errors(&plain, &cam, probe, radius, &field.sh[i]);
        assert!(off[off.len() / 2] > 4.0, "[{config}] the final view shows the probe's colour without the probes view");
    }
    // A file without probes says what the view needs.
    let (out, _) = KilnRun::render(&dir.join("in.glb"), &dir.join("no-probes.png")).args(["--view", "probes"]).timed(false);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && said.contains("--view probes needs a file baked with light probes"), "{said}");
}

#[test]
fn a_node_marked_kiln_probe_adds_a_probe_at_its_world_position() {
    let dir = scratch("probes-marked");
    let mut b = SceneBuilder::default();
    let grey = b.material("grey", Vec4::new(0.5, 0.5, 0.5, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(4.0, 1, Some(grey))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let wall = b.mesh("wall", vec![box_primitive(Vec3::new(0.1, 1.0, 2.0), Some(grey))]);
    b.node("wall", Mat4::from_translation(Vec3::new(-1.0, 1.0, 0.0)), Some(wall));
    // A doorway's probe under a turned, moved parent: the world position counts.
    let parent = b.node("hall", Mat4::from_translation(Vec3::new(0.5, 0.2, -0.3)) * Mat4::from_rotation_y(0.6), None);
    let marked = b.node("doorway", Mat4::from_translation(Vec3::new(0.37, 0.91, 0.13)), None);
    let mut scene = b.build();
    scene.nodes[parent].children.push(marked);
    scene.nodes[marked].parent = Some(parent);
    scene.roots.retain(|&r| r != marked);
    scene.nodes[marked].marked_probe = true;
    let input = dir.join("in.glb");
    std::fs::write(&input, kiln_scene::to_glb(&scene)).unwrap();
    // The file says so in the node's extras, as FORMAT.md documents.
    let text = String::from_utf8_lossy(&std::fs::read(&input).unwrap()).into_owned();
    assert!(text.contains("\"kiln_probe\":true"), "the marked node's extras");
    let want = Mat4::from_translation(Vec3::new(0.5, 0.2, -0.3)) * Mat4::from_rotation_y(0.6) * Vec4::new(0.37, 0.91, 0.13, 1.0);
    let baked = dir.join("baked.glb");
    let bake = |spacing: &str, out: &std::path::Path| {
        let args = ["--probe-spacing", spacing, "--texels-per-unit", "4", "--samples", "8", "--bounces", "1", "--no-world-maps"];
        KilnRun::bake(&input, out).args(args).run_ok();
        let file = kiln_scene::load(out, &Default::default()).unwrap();
        let field = file.baked.as_ref().unwrap().probes.clone().expect("the file has probes");
        field
    };
    let field = bake("1.5", &baked);
    let at = field.positions.iter().filter(|p| p.distance(want.truncate()) < 1e-4).count();
    assert_eq!(at, 1, "one probe at the marked node's world position {want}");
    // The same bake without the mark: the grid alone, one probe fewer.
    scene.nodes[marked].marked_probe = false;
    std::fs::write(&input, kiln_scene::to_glb(&scene)).unwrap();
    let grid = bake("1.5", &dir.join("grid.glb"));
    assert_eq!(field.positions.len(), grid.positions.len() + 1);
    assert!(grid.positions.iter().all(|p| p.distance(want.truncate()) > 0.05), "no grid probe sits there by chance");
}

#[test]
fn a_long_beam_blends_two_samples_along_its_length() {
    let dir = scratch("probes-beam");
    let baked = baked_sphere_scene(&dir);
    let file = kiln_scene::load(&baked, &Default::default()).unwrap();
    let field = file.baked.as_ref().unwrap().probes.as_ref().expect("the file has probes");
    // A white beam 3.6 m long, marked dynamic, from beside the red wall to the
    // floor's far side: longer than the cells around it, so it takes two samples.
    let (centre, half) = (Vec3::new(0.8, 0.5, 0.8), Vec3::new(1.8, 0.05, 0.05));
    let mut b = SceneBuilder::default();
    let white = b.material("white", Vec4::ONE);
    let beam = b.mesh("beam", vec![box_primitive(half, Some(white))]);
    let node = b.node("beam", Mat4::IDENTITY, Some(beam));
    let mut beam = b.build();
    beam.nodes[node].marked_dynamic = true;
    let beam_file = dir.join("beam.glb");
    std::fs::write(&beam_file, kiln_scene::to_glb(&beam)).unwrap();
    let (lo, hi) = (centre - half, centre + half);
    let light = kiln_probes::light_objects(field, [(0, lo, hi)], &mut std::collections::HashMap::new())[0].1;
    assert!(light.ends[0].distance(light.ends[1]) > 1.0, "the beam is large: {:?}", light.ends);
    // The top face's light per vertex (its corners at either end), interpolated along it.
    let end = |x: f32| light.at(Vec3::new(x, hi.y, centre.z)).eval(Vec3::Y).max(Vec3::ZERO);
    let (west, east) = (end(lo.x), end(hi.x));
    assert!((west - east).abs().max_element() > 0.02, "not vacuous: the ends differ, {west} against {east}");
    let (w, h) = (160u32, 96u32);
    let eye = Vec3::new(0.8, 2.3, 2.6);
    let cam = kiln_testkit::OracleCamera { eye, target: centre, up: Vec3::Y, fov_y: 70f32.to_radians(), near: 0.05, width: w, height: h };
    let add = format!("{}@{},{},{}", beam_file.display(), centre.x, centre.y, centre.z);
    for (config, env) in GL_CONFIGS {
        let rgba = KilnRun::render(&baked, &dir.join(format!("{config}.png")))
            .linear()
            .size(w, h)
            .camera(eye, centre, 70.0)
            .args(["--near", "0.05", "--background", "0,0,0", "--add", &add])
            .env(env)
            .rgba();
        let mut errors = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let ray = cam.ray(x, y);
                // The top face, away from its edges.
                let t = (hi.y - ray.origin.y) / ray.dir.y;
                let p = ray.origin + ray.dir * t;
                if t <= 0.0 || (p.x - centre.x).abs() > half.x - 0.05 || (p.z - centre.z).abs() > half.z - 0.012 {
                    continue;
                }
                let s = (p.x - lo.x) / (hi.x - lo.x);
                let want = (west * (1.0 - s) + east * s).to_array().map(|c| srgb(c) * 255.0);
                let at = ((y * w + x) * 4) as usize;
                errors.push((0..3).map(|c| (rgba[at + c] as f32 - want[c]).abs()).fold(0.0, f32::max));
            }
        }
        errors.sort_by(f32::total_cmp);
        assert!(errors.len() > 100, "[{config}] {} pixels of the beam's top", errors.len());
        let (p50, p95) = (errors[errors.len() / 2], errors[errors.len() * 95 / 100]);
        eprintln!("[{config}] the beam's top, {} pixels: p50 {p50:.2}/255, p95 {p95:.2}/255", errors.len());
        assert!(p50 <= 1.5 && p95 <= 3.0, "[{config}] the beam is off its two samples' blend: p50 {p50}, p95 {p95}");
    }
}

/// Issue 28's steps: a sphere moved in 3 cm steps along a path through the sphere scene's
/// probes (across 8 tetrahedra, beside the red wall's bounce) changes its light by at most 2%
/// per step wherever the reference changes by less than 0.5%, and anywhere else too. The reference is the light a
/// probe baked exactly at each point holds (a second bake with a marked node at every point:
/// the estimator itself, with no interpolation); the light compared is the irradiance of the
/// six axis normals, each step's worst.
#[test]
fn a_sphere_moved_across_tetrahedra_changes_light_smoothly() {
    let dir = scratch("probes-steps");
    let mut b = SceneBuilder::default();
    let grey = b.material("grey", Vec4::new(0.5, 0.5, 0.5, 1.0));
    let red = b.material("red", Vec4::new(0.8, 0.1, 0.1, 1.0));
    let floor = b.mesh("floor", vec![plane_primitive(6.0, 1, Some(grey))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let wall = b.mesh("wall", vec![box_primitive(Vec3::new(0.1, 1.0, 2.0), Some(red))]);
    b.node("wall", Mat4::from_translation(Vec3::new(-1.2, 1.0, 0.0)), Some(wall));
    let (from, to, steps) = (Vec3::new(0.2, 0.9, -0.6), Vec3::new(1.0, 1.4, 0.5), 48);
    let path: Vec<Vec3> = (0..=steps).map(|i| from.lerp(to, i as f32 / steps as f32)).collect();
    let markers: Vec<usize> = path.iter().enumerate().map(|(i, p)| b.node(&format!("at.{i}"), Mat4::from_translation(*p), None)).collect();
    let mut scene = b.build();
    let sky = "0.3,0.35,0.4:0.2,0.4,1.0";
    let bake = |scene: &kiln_scene::Scene, name: &str, spacing: &str| {
        let (input, out) = (dir.join(format!("{name}.in.glb")), dir.join(format!("{name}.glb")));
        std::fs::write(&input, kiln_scene::to_glb(scene)).unwrap();
        let args = ["--probe-spacing", spacing, "--texels-per-unit", "6", "--samples", "16", "--bounces", "1", "--no-world-maps"];
        KilnRun::bake(&input, &out).args(args).args(["--sky-gradient", sky]).run_ok();
        let file = kiln_scene::load(&out, &Default::default()).unwrap();
        let field = file.baked.as_ref().unwrap().probes.clone().expect("the file has probes");
        field
    };
    let field = bake(&scene, "grid", "0.8");
    for &m in &markers {
        scene.nodes[m].marked_probe = true;
    }
    // The reference's own grid is coarse: only its probes at the path's points are read.
    let reference = bake(&scene, "reference", "3");
    let normals = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    let light = |sh: &kiln_probes::Sh9| normals.map(|n| sh.eval(n).dot(Vec3::new(0.2126, 0.7152, 0.0722)));
    let truth: Vec<[f32; 6]> = path
        .iter()
        .map(|p| {
            let k = reference.positions.iter().position(|q| q.distance(*p) < 1e-4).expect("a probe at each marked point");
            light(&reference.sh[k])
        })
        .collect();
    let mut cursor = kiln_probes::Cursor::default();
    let (mut tets, mut last_tet) = (0, None);
    let seen: Vec<[f32; 6]> = path
        .iter()
        .map(|p| {
            let sh = field.sh_at(*p, &mut cursor);
            if last_tet != Some(cursor.tet) {
                tets += 1;
                last_tet = Some(cursor.tet);
            }
            light(&sh)
        })
        .collect();
    let change = |a: &[f32; 6], b: &[f32; 6]| (0..6).map(|k| (b[k] - a[k]).abs() / a[k].max(b[k]).max(1e-4)).fold(0.0, f32::max);
    let (mut judged, mut worst, mut worst_anywhere) = (0, 0.0f32, 0.0f32);
    for i in 0..steps {
        let step = change(&seen[i], &seen[i + 1]);
        worst_anywhere = worst_anywhere.max(step);
        if change(&truth[i], &truth[i + 1]) < 0.005 {
            judged += 1;
            worst = worst.max(step);
        }
    }
    eprintln!(
        "steps: {tets} tetrahedra, {judged} of {steps} steps judged, worst {:.2}% there, {:.2}% anywhere",
        worst * 100.0,
        worst_anywhere * 100.0
    );
    // Measured: 8 tetrahedra; the reference's own noise (1,024 directions per probe) moves it
    // 0.2-2.4% between points 3 cm apart, so 6 steps are judged; the probes' light changes
    // by at most 1.08% on any step.
    assert!(tets >= 6, "the path crossed only {tets} tetrahedra");
    assert!(judged >= 4, "only {judged} of {steps} steps have a reference changing by less than 0.5%");
    assert!(worst <= 0.02, "a step changed the light by {:.2}% where the reference changed by less than 0.5%", worst * 100.0);
    // Barycentric blending is continuous across faces: no step jumps, judged or not.
    assert!(worst_anywhere <= 0.02, "a step changed the light by {:.2}%", worst_anywhere * 100.0);
}
