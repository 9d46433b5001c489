//! `kiln bake` end to end, through the real binary: determinism across seeds and thread counts,
//! interruption (SIGINT, SIGTERM) leaving nothing behind, the CornellBox's emissive ceiling
//! lighting the room, the Khronos validator on real bakes, no light leaking under a wall one
//! texel thick, `--dump`'s float images against the .glb's RGBM texels, light modes, and bad
//! inputs refused with one line.
//!
//! Every bake is small (a few thousand texels, few samples): the whole file runs in seconds.
//! Texels are decoded as docs/FORMAT.md says, without kiln's own decoder: E/pi =
//! (r, g, b) / 255 * a / 255 * range, and mapped back to the world through TEXCOORD_1 and the
//! node's `scaleOffset`.

use crate::common::{kiln, run_ok, scratch, spawn_streaming, GltfBuilder, Streaming};
use glam::{Mat3, Vec2, Vec3};
use kiln_scene::pfm::{self, Pfm};
use kiln_scene::{LayerKind, Scene};
use kiln_testkit::{asset, validate_gltf, validator_counts};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const PI: f32 = std::f32::consts::PI;

// ---------------------------------------------------------------------------------------------
// Building inputs

/// One triangle list: positions, normals, u16 indices.
#[derive(Default)]
struct Geometry {
    positions: Vec<f32>,
    normals: Vec<f32>,
    indices: Vec<u16>,
}

impl Geometry {
    /// A rectangle centred at `c` spanning c ± u ± v, facing u × v (counter-clockwise seen
    /// from that side).
    fn face(&mut self, c: Vec3, u: Vec3, v: Vec3) {
        let n = u.cross(v).normalize();
        let base = (self.positions.len() / 3) as u16;
        for p in [c - u - v, c + u - v, c + u + v, c - u + v] {
            self.positions.extend(p.to_array());
            self.normals.extend(n.to_array());
        }
        self.indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
    }

    /// The floor y = 0 over [-half, half]^2, facing up.
    fn floor(half: f32) -> Geometry {
        let mut g = Geometry::default();
        g.face(Vec3::ZERO, Vec3::Z * half, Vec3::X * half);
        g
    }

    /// An axis-aligned box from `lo` to `hi`, faces outwards.
    fn cuboid(lo: Vec3, hi: Vec3) -> Geometry {
        let (c, h) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let (x, y, z) = (Vec3::X * h.x, Vec3::Y * h.y, Vec3::Z * h.z);
        let mut g = Geometry::default();
        g.face(c + x, y, z); // y × z = +x
        g.face(c - x, z, y);
        g.face(c + y, z, x); // z × x = +y
        g.face(c - y, x, z);
        g.face(c + z, x, y); // x × y = +z
        g.face(c - z, y, x);
        g
    }
}

/// A scene under construction: the builder plus the KHR_lights_punctual lights.
struct Input {
    b: GltfBuilder,
    lights: Vec<Value>,
}

impl Input {
    fn new() -> Input {
        Input { b: GltfBuilder::default(), lights: Vec::new() }
    }

    fn material(&mut self, name: &str, rgb: [f32; 3]) -> usize {
        self.b.push(
            "materials",
            json!({"name": name, "pbrMetallicRoughness": {"baseColorFactor": [rgb[0], rgb[1], rgb[2], 1.0], "metallicFactor": 0.0}}),
        )
    }

    /// A node with a mesh of `g`; returns the node index.
    fn mesh_node(&mut self, name: &str, g: &Geometry, material: usize) -> usize {
        let pos = self.b.floats(&g.positions, 3);
        let nrm = self.b.floats(&g.normals, 3);
        let idx = self.b.indices_u16(&g.indices);
        let mesh = self.b.push(
            "meshes",
            json!({"name": name, "primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx, "material": material}]}),
        );
        self.b.push("nodes", json!({"name": name, "mesh": mesh}))
    }

    /// A light definition (`mode` goes into its extras, `None`: no extras); returns its index.
    fn light(&mut self, name: &str, intensity: f32, mode: Option<&str>) -> usize {
        let mut l = json!({"name": name, "type": "point", "color": [1.0, 1.0, 1.0], "intensity": intensity});
        if let Some(m) = mode {
            l["extras"] = json!({"light_mode": m});
        }
        self.lights.push(l);
        self.lights.len() - 1
    }

    /// A node carrying light definition `light` at `at`; returns the node index.
    fn light_node(&mut self, name: &str, light: usize, at: Vec3) -> usize {
        self.b.push("nodes", json!({"name": name, "translation": at.to_array(), "extensions": {"KHR_lights_punctual": {"light": light}}}))
    }

    fn write(mut self, dir: &Path, name: &str) -> PathBuf {
        if !self.lights.is_empty() {
            self.b.json["extensions"] = json!({"KHR_lights_punctual": {"lights": self.lights}});
            self.b.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        }
        self.b.write(dir, name)
    }
}

/// A 4x4 floor, a unit box on it, and `lights` (name, intensity, mode, position) in node order,
/// each its own definition.
fn room(dir: &Path, name: &str, lights: &[(&str, f32, Option<&str>, Vec3)]) -> PathBuf {
    let mut s = Input::new();
    let white = s.material("white", [0.8, 0.8, 0.8]);
    let red = s.material("red", [0.8, 0.2, 0.1]);
    s.mesh_node("floor", &Geometry::floor(2.0), white);
    s.mesh_node("box", &Geometry::cuboid(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 1.0, 0.5)), red);
    for &(n, i, mode, at) in lights {
        let l = s.light(n, i, mode);
        s.light_node(n, l, at);
    }
    s.write(dir, name)
}

// ---------------------------------------------------------------------------------------------
// Running bakes

fn st(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A small bake: 4 texels per unit, 8 samples, one bounce, no world maps.
const SMALL: &[&str] = &["--texels-per-unit", "4", "--samples", "8", "--area-samples", "8", "--bounces", "1", "--no-world-maps"];

/// `kiln bake IN -o OUT ARGS...`, which must succeed; prints how long it took.
fn bake(input: &Path, output: &Path, args: &[&str]) -> Output {
    let started = Instant::now();
    let mut all = vec!["bake", st(input), "-o", st(output)];
    all.extend_from_slice(args);
    let out = run_ok(&all, &[]);
    eprintln!("bake of {} ({}) took {:.2} s", input.display(), args.join(" "), started.elapsed().as_secs_f64());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("kiln: baked "), "no summary line:\n{err}");
    assert!(output.is_file(), "{} was not written", output.display());
    out
}

fn load(path: &Path) -> Scene {
    kiln_scene::load(path, &Default::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Entries of `dir` that look like a temporary file of the atomic writes (`.NAME.PID.tmp`).
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.') || n.ends_with(".tmp"))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Reading bakes (docs/FORMAT.md, by hand)

fn rgbm(px: [u8; 4], range: f32) -> [f32; 3] {
    let m = px[3] as f32 / 255.0 * range;
    [px[0] as f32 / 255.0 * m, px[1] as f32 / 255.0 * m, px[2] as f32 / 255.0 * m]
}

/// The image of `kind`'s layer on `page`.
fn layer_image<'a>(scene: &'a Scene, kind: &LayerKind, page: usize) -> &'a kiln_scene::Image {
    let baked = scene.baked.as_ref().expect("scene.baked");
    let layer = baked.layers.iter().find(|l| l.kind == *kind).unwrap_or_else(|| panic!("no {kind:?} layer"));
    &scene.images[layer.pages[page]]
}

/// A lightmap texel whose centre lies on the node's surface.
#[derive(Clone, Copy, Debug)]
struct Texel {
    page: usize,
    x: u32,
    y: u32,
    position: Vec3,
    normal: Vec3,
}

/// Every texel of `node`'s lightmap rectangle whose centre lies inside one of its triangles,
/// with the world position and normal there: page uv = TEXCOORD_1 * (su, sv) + (ou, ov).
fn texels(scene: &Scene, node: usize) -> Vec<Texel> {
    let baked = scene.baked.as_ref().expect("scene.baked");
    let inst = baked.instances.iter().find(|i| i.node == node).unwrap_or_else(|| panic!("node {node} is not lightmapped"));
    let (pw, ph) = baked.page_sizes[inst.page];
    let so = inst.scale_offset;
    let world = scene.nodes[node].world;
    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    let mut out = Vec::new();
    for prim in &scene.meshes[scene.nodes[node].mesh.unwrap()].primitives {
        for t in kiln_testkit::texel_centres(prim.uv1.as_ref().expect("TEXCOORD_1"), &prim.indices, (pw, ph), so) {
            out.push(Texel {
                page: inst.page,
                x: t.x,
                y: t.y,
                position: world.transform_point3(t.at(&prim.positions)),
                normal: (normal_matrix * t.at(&prim.normals)).normalize(),
            });
        }
    }
    assert!(!out.is_empty(), "node {node} has no texel centre on its surface");
    out
}

/// `kind`'s layer at texel `t`, decoded to E/pi.
fn value(scene: &Scene, kind: &LayerKind, t: &Texel) -> [f32; 3] {
    let layer = scene.baked.as_ref().unwrap().layers.iter().find(|l| l.kind == *kind).unwrap();
    rgbm(layer_image(scene, kind, t.page).pixel(t.x, t.y), layer.range)
}

fn node_named(scene: &Scene, name: &str) -> usize {
    scene.nodes.iter().position(|n| n.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("no node {name:?}"))
}

/// E/pi of a point light of intensity `i` at `light` on an upward surface at `p`.
fn point_on_floor(light: Vec3, i: f32, p: Vec3) -> f32 {
    let d = light - p;
    i * d.y / d.length().powi(3) / PI
}

// ---------------------------------------------------------------------------------------------
// 1. Determinism

#[test]
fn the_same_seed_gives_the_same_bytes_whatever_the_thread_count() {
    let dir = scratch("bake-determinism");
    // The lamp beside the box: the floor's indirect light comes off the box's lit sides.
    let input = room(&dir, "room", &[("lamp", 8.0, None, Vec3::new(1.5, 2.0, 1.0))]);
    let args = |seed: &'static str, threads: &'static str| {
        let mut a = vec!["--texels-per-unit", "4", "--samples", "8", "--area-samples", "8", "--bounces", "1"];
        a.extend(["--world-map-texels-per-unit", "2", "--seed", seed, "--threads", threads]);
        a
    };
    let (one, two, other) = (dir.join("one.glb"), dir.join("two.glb"), dir.join("other.glb"));
    bake(&input, &one, &args("7", "1"));
    bake(&input, &two, &args("7", "2"));
    bake(&input, &other, &args("8", "2"));
    let (a, b, c) = (std::fs::read(&one).unwrap(), std::fs::read(&two).unwrap(), std::fs::read(&other).unwrap());
    assert!(a == b, "seed 7 on 1 and 2 threads gave different files ({} and {} bytes)", a.len(), b.len());
    assert!(a != c, "seeds 7 and 8 gave the same file: the bounces must sample randomly");
    // The seed changes the noise, not the layout: same pages, same instances, close light.
    let (sa, sc) = (load(&one), load(&other));
    let (ba, bc) = (sa.baked.as_ref().unwrap(), sc.baked.as_ref().unwrap());
    assert_eq!(ba.page_sizes, bc.page_sizes);
    assert_eq!(ba.instances, bc.instances);
    assert_eq!(ba.world_maps.len(), 2, "a combined world map and one for the light");
    let floor = node_named(&sa, "floor");
    let mean = |scene: &Scene| {
        let t = texels(scene, floor);
        t.iter().map(|t| value(scene, &LayerKind::Baked, t)[0]).sum::<f32>() / t.len() as f32
    };
    let (ma, mc) = (mean(&sa), mean(&sc));
    // (8 samples per texel off a small lit box side: the two differ by noise, tens of percent.)
    assert!(ma > 0.0 && mc > 0.0 && (0.5..2.0).contains(&(ma / mc)), "mean indirect light on the floor: seed 7 {ma}, seed 8 {mc}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The soft-light rays per texel of the summary's first bounce.
fn bounce_rays(out: &Output) -> f64 {
    let err = String::from_utf8_lossy(&out.stderr);
    let line = err.lines().find(|l| l.contains("soft-light rays per texel:")).unwrap_or_else(|| panic!("no rays line:\n{err}"));
    let n = line.split("bounce 1 ").nth(1).and_then(|r| r.split(|c: char| !c.is_ascii_digit()).next()).unwrap();
    n.parse().unwrap()
}

#[test]
fn quality_presets_and_target_error_set_the_rays_per_texel() {
    let dir = scratch("bake-quality");
    let input = room(&dir, "room", &[("lamp", 8.0, None, Vec3::new(1.5, 2.0, 1.0))]);
    let run = |args: &[&str]| {
        let mut a = vec!["--texels-per-unit", "4", "--bounces", "1", "--no-world-maps"];
        a.extend_from_slice(args);
        bounce_rays(&bake(&input, &dir.join("out.glb"), &a))
    };
    let (draft, default, fine) = (run(&["--quality", "draft"]), run(&[]), run(&["--quality", "final"]));
    eprintln!("rays per texel in bounce 1: draft {draft}, default {default}, final {fine}");
    assert!((16.0..=64.0).contains(&draft) && (32.0..=256.0).contains(&default) && (64.0..=1024.0).contains(&fine));
    assert!(draft < default && default < fine, "draft {draft}, default {default}, final {fine}");
    // No target: every texel takes --samples; a strict one takes up to --max-samples (rounded
    // up to a whole number per surface point; texels that no ray brings light to stop early).
    let fixed = run(&["--target-error", "0", "--samples", "24"]);
    let strict = run(&["--target-error", "0.0001", "--samples", "8", "--max-samples", "40"]);
    assert!((24.0..26.0).contains(&fixed) && (24.0..44.0).contains(&strict), "fixed {fixed}, strict {strict}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn report_writes_pictures_of_each_page_and_a_table() {
    let dir = scratch("bake-report");
    let input = room(&dir, "room", &[("lamp", 8.0, None, Vec3::new(1.5, 2.0, 1.0))]);
    let report = dir.join("report");
    let mut args = SMALL.to_vec();
    args.extend(["--report", st(&report)]);
    bake(&input, &dir.join("out.glb"), &args);
    let pages = load(&dir.join("out.glb")).baked.unwrap().page_sizes;
    for (p, &size) in pages.iter().enumerate() {
        for kind in ["lightmap", "density", "inside"] {
            let path = report.join(format!("page{p}-{kind}.png"));
            let img = image::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!((img.width(), img.height()), size, "{}", path.display());
        }
    }
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    eprintln!("{md}");
    for needle in ["| page | size | charts |", "utilisation", "inside geometry", "| bounce 1 |", "| bounces |"] {
        assert!(md.contains(needle), "report.md lacks {needle:?}:\n{md}");
    }
    // The floor runs under the box: some of its texels lie inside it.
    let row = md.lines().find(|l| l.starts_with("| 0 |")).unwrap();
    let inside: u32 = row.split('|').nth(6).unwrap().trim().parse().unwrap();
    assert!(inside > 0, "{row}");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 2. Interruption

/// Starts a bake that would take minutes, signals it once it is lighting texels, and checks it
/// stops soon with one error line and writes nothing.
fn interrupt_with(signal: &str) {
    let dir = scratch(&format!("bake-interrupt-{signal}"));
    let input = room(&dir, "room", &[("lamp", 8.0, None, Vec3::new(0.3, 2.0, 0.1))]);
    let out_dir = dir.join("out");
    std::fs::create_dir_all(&out_dir).unwrap();
    let output = out_dir.join("room.glb");
    let dump = out_dir.join("dump");
    let mut command = kiln();
    command.args(["bake", st(&input), "-o", st(&output), "--texels-per-unit", "32", "--samples", "65536", "--bounces", "4"]).args([
        "--threads",
        "2",
        "--dump",
        st(&dump),
    ]);
    // Read stderr as it comes; wait for the bake to start lighting texels (the signal
    // handler is installed by then).
    let Streaming { mut child, lines: rx, all: reader } = spawn_streaming(command);
    let started = Instant::now();
    loop {
        match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(line) if line.contains("direct light") || line.contains("bounce") => break,
            Ok(_) => {}
            Err(e) => {
                let _ = child.kill();
                panic!("the bake never started lighting texels: {e}");
            }
        }
    }
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "the deliberately long bake already ended");
    let signalled = Instant::now();
    let status = Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().expect("run kill");
    assert!(status.success(), "kill -{signal} failed");
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if signalled.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("kiln did not stop within 20 s of SIG{signal}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stopped = signalled.elapsed();
    let err = reader.join().unwrap();
    eprintln!(
        "SIG{signal} after {:.1} s; stopped {:.2} s later; stderr:\n{err}",
        (signalled - started).as_secs_f64(),
        stopped.as_secs_f64()
    );
    assert_eq!(status.code(), Some(1), "SIG{signal}: {status} (a handled interrupt exits 1, not by the signal)\n{err}");
    let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("kiln: error:")).collect();
    assert_eq!(errors.len(), 1, "one error line:\n{err}");
    assert!(errors[0].contains("interrupted"), "{err}");
    assert!(!output.exists(), "an interrupted bake wrote {}", output.display());
    assert!(!dump.exists(), "an interrupted bake wrote its --dump folder");
    assert_eq!(temporaries(&out_dir), Vec::<String>::new(), "temporary files left behind");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_stops_a_bake_and_writes_nothing() {
    interrupt_with("INT");
}

#[test]
fn sigterm_stops_a_bake_and_writes_nothing() {
    interrupt_with("TERM");
}

// ---------------------------------------------------------------------------------------------
// 3. CornellBox

/// The CornellBox baked small (it is in millimetres: 0.1 texels per unit is ~55 texels a
/// side).
fn bake_cornell(dir: &Path) -> PathBuf {
    let input = asset("CornellBox/CornellBox.glb");
    let output = dir.join("CornellBox.glb");
    bake(&input, &output, &["--texels-per-unit", "0.1", "--samples", "8", "--area-samples", "8", "--bounces", "1", "--no-world-maps"]);
    output
}

#[test]
fn cornell_box_ceiling_light_lights_the_room() {
    let dir = scratch("bake-cornell");
    let output = bake_cornell(&dir);
    let scene = load(&output);
    let baked = scene.baked.as_ref().expect("the bake has KILN_lightmaps");
    assert_eq!(baked.layers.len(), 1, "no punctual lights: only the baked layer");
    assert_eq!(baked.layers[0].kind, LayerKind::Baked);
    // Every mesh of the room is static and lightmapped.
    assert_eq!(baked.instances.len(), scene.mesh_instances().len());
    let bounds = scene.bounds();
    let size = bounds.extent();
    for inst in &baked.instances {
        let name = scene.nodes[inst.node].name.clone().unwrap_or_default();
        let t = texels(&scene, inst.node);
        let lit = t.iter().filter(|t| value(&scene, &LayerKind::Baked, t)[0] > 0.0).count();
        let fraction = lit as f32 / t.len() as f32;
        eprintln!("{name}: {lit} of {} texels lit ({:.0}%)", t.len(), fraction * 100.0);
        // The boxes' bottoms stand on the floor (dark); everything else sees the light or
        // its first bounce.
        assert!(fraction > 0.75, "{name}: only {lit} of {} texels hold light", t.len());
    }
    // The floor: the room's upward texels at the bottom.
    let room = node_named(&scene, "cornell.box");
    let floor: Vec<(Texel, [f32; 3])> = texels(&scene, room)
        .into_iter()
        .filter(|t| t.normal.y > 0.9 && t.position.y < bounds.min.y + 0.01 * size.y)
        .map(|t| (t, value(&scene, &LayerKind::Baked, &t)))
        .collect();
    assert!(floor.len() > 1000, "{} floor texels", floor.len());
    // Outside the boxes' footprints (their world boxes, a little wider than the rotated boxes
    // stand on): under them the floor touches their bottoms and holds no light, as in a path
    // tracer (it once held light leaked from inside the boxes).
    let footprints: Vec<(Vec3, Vec3)> = ["large.box", "small.box"]
        .iter()
        .map(|name| {
            let node = &scene.nodes[node_named(&scene, name)];
            let corners = scene.meshes[node.mesh.unwrap()]
                .primitives
                .iter()
                .flat_map(|p| p.positions.iter())
                .map(|&q| node.world.transform_point3(q));
            corners.fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), q| (lo.min(q), hi.max(q)))
        })
        .collect();
    let open = |q: Vec3| footprints.iter().all(|(lo, hi)| q.x < lo.x || q.x > hi.x || q.z < lo.z || q.z > hi.z);
    let open_floor: Vec<&(Texel, [f32; 3])> = floor.iter().filter(|(t, _)| open(t.position)).collect();
    let lit = open_floor.iter().filter(|(_, v)| v[0] > 0.0 && v[1] > 0.0 && v[2] > 0.0).count();
    assert!(lit as f32 > 0.95 * open_floor.len() as f32, "{lit} of {} floor texels outside the boxes lit", open_floor.len());
    // Under the light (the ceiling's centre) the floor is brighter than in its corners.
    let light = scene.nodes[node_named(&scene, "Light")].world.transform_point3(Vec3::ZERO);
    let centre = bounds.center();
    let (mut near, mut far) = (Vec::new(), Vec::new());
    for (t, v) in &floor {
        let r = Vec2::new(t.position.x - light.x, t.position.z - light.z).length();
        let corner = (t.position.x - centre.x).abs() > 0.4 * size.x && (t.position.z - centre.z).abs() > 0.4 * size.z;
        if r < 0.1 * size.x {
            near.push(v[1]);
        } else if corner {
            far.push(v[1]);
        }
    }
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len().max(1) as f32;
    eprintln!("floor under the light {:.3} ({} texels), in the corners {:.3} ({})", mean(&near), near.len(), mean(&far), far.len());
    assert!(near.len() > 20 && far.len() > 20);
    assert!(mean(&near) > 1.3 * mean(&far), "under the light {} vs corners {}", mean(&near), mean(&far));

    // `kiln info` lists the bake.
    let info = run_ok(&["info", st(&output)], &[]);
    let text = String::from_utf8_lossy(&info.stdout);
    let (w, h) = baked.page_sizes[0];
    assert!(text.contains(&format!("lightmaps: 1 page(s) {w}x{h}")), "{text}");
    assert!(text.contains("layers: baked"), "{text}");
    assert!(text.contains(&format!("instances: {} lightmapped node(s)", baked.instances.len())), "{text}");
    assert!(text.contains("world maps: 0"), "{text}");
    let input_info = run_ok(&["info", st(&asset("CornellBox/CornellBox.glb"))], &[]);
    assert!(String::from_utf8_lossy(&input_info.stdout).contains("lightmaps: none"));
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 4. The Khronos validator on real bakes

#[test]
fn real_bakes_pass_the_khronos_validator() {
    let dir = scratch("bake-validator");
    // A generated scene with a mixed and a baked light, and world maps.
    let input = room(
        &dir,
        "lights",
        &[("mixed", 6.0, Some("mixed"), Vec3::new(1.0, 2.0, 0.5)), ("baked", 4.0, Some("baked"), Vec3::new(-1.0, 1.5, -0.5))],
    );
    let generated = dir.join("lights.glb");
    let mut args = SMALL[..SMALL.len() - 1].to_vec();
    args.extend(["--world-map-texels-per-unit", "2"]);
    bake(&input, &generated, &args);
    let scene = load(&generated);
    let baked = scene.baked.as_ref().unwrap();
    assert_eq!(baked.layers.len(), 2);
    assert_eq!(baked.world_maps.len(), 3);
    // The input's primitives have no UVs; the baked ones have TEXCOORD_1, so also a
    // TEXCOORD_0 (glTF numbers sets from 0 without gaps), even where the validator is absent.
    let bytes = std::fs::read(&generated).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: Value = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    for (m, mesh) in json["meshes"].as_array().unwrap().iter().enumerate() {
        for (p, prim) in mesh["primitives"].as_array().unwrap().iter().enumerate() {
            let a = &prim["attributes"];
            assert!(a.get("TEXCOORD_1").is_some(), "mesh {m} primitive {p}: {a}");
            assert!(a.get("TEXCOORD_0").is_some(), "mesh {m} primitive {p}: TEXCOORD_1 without TEXCOORD_0: {a}");
        }
    }
    let mut files: Vec<PathBuf> = vec![input.clone(), generated.clone()];
    files.push(bake_cornell(&dir));
    // 40k triangles: a coarse density, few samples.
    let mixed = dir.join("MixedLightingExample.glb");
    let src = asset("MixedLightingExample/MixedLightingExample.gltf");
    bake(
        &src,
        &mixed,
        &["--texels-per-unit", "16", "--samples", "4", "--area-samples", "4", "--bounces", "1", "--world-map-texels-per-unit", "2"],
    );
    let scene = load(&mixed);
    assert_eq!(scene.baked.as_ref().unwrap().layers.len(), 2, "the sun is mixed: a baked and a light layer");
    files.push(mixed);
    let refs: Vec<&Path> = files.iter().map(|p| p.as_path()).collect();
    if let Some(report) = validate_gltf(&refs) {
        assert_eq!(validator_counts(&report, &input).0, 0, "the generated input itself is invalid:\n{report}");
        for f in &files[1..] {
            assert_eq!(validator_counts(&report, f).0, 0, "{} has validator errors:\n{report}", f.display());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 5. No light under a thin wall

#[test]
fn no_light_leaks_under_a_wall_one_texel_thick() {
    let dir = scratch("bake-leak");
    let tpu = 8.0f32;
    let texel = 1.0 / tpu;
    // A wall one texel thick across the whole floor, off the texel grid; the light on its
    // -x side, below its top: the whole +x side is in its shadow.
    let (wall_x, thick) = (0.07f32, texel);
    let light = Vec3::new(-1.0, 0.5, 0.2);
    let intensity = 4.0;
    let mut s = Input::new();
    let white = s.material("white", [0.8, 0.8, 0.8]);
    s.mesh_node("floor", &Geometry::floor(2.0), white);
    let wall = Geometry::cuboid(Vec3::new(wall_x - thick / 2.0, 0.0, -2.0), Vec3::new(wall_x + thick / 2.0, 1.0, 2.0));
    s.mesh_node("wall", &wall, white);
    let l = s.light("lamp", intensity, Some("baked"));
    s.light_node("lamp", l, light);
    let input = s.write(&dir, "wall");
    // Nothing the dark side sees is lit: the wall's far face and its top face away from the
    // light, and the floor is single-sided. So its texels stay exactly dark with direct light
    // alone. With bounces, texels straddling the wall hold some lit-side light, which lookups
    // of the next bounce spread a trace of (an RGBM step or so); the indirect filter stops at
    // each texel's clearance, so it does not carry light across the wall either.
    for (bounces, filter) in [("0", "2"), ("2", "0"), ("2", "2")] {
        let output = dir.join(format!("wall-{bounces}-{filter}.glb"));
        let args = ["--texels-per-unit", "8", "--bounces", bounces, "--indirect-filter", filter, "--samples", "16", "--no-world-maps"];
        bake(&input, &output, &args);
        let scene = load(&output);
        let t = texels(&scene, node_named(&scene, "floor"));
        let (mut lit, mut lit_err, mut lit_sum) = (0, 0.0f64, 0.0f32);
        let (mut dark, mut dark_max, mut band_max) = (0, 0.0f32, 0.0f32);
        for t in &t {
            let v = value(&scene, &LayerKind::Baked, t)[0];
            let x = t.position.x;
            if x > wall_x + thick / 2.0 + 2.0 * texel {
                dark += 1;
                dark_max = dark_max.max(v);
            } else if x > wall_x + thick / 2.0 + 0.5 * texel {
                // The whole texel behind the wall, within 2 texels of it.
                band_max = band_max.max(v);
            } else if x < wall_x - thick / 2.0 - 2.0 * texel {
                lit += 1;
                let want = point_on_floor(light, intensity, t.position);
                assert!(
                    v >= 0.95 * want,
                    "{bounces} bounces: floor texel at {} on the lit side holds {v}, its direct light alone {want}",
                    t.position
                );
                lit_err += ((v - want) / want).abs() as f64;
                lit_sum += v;
            }
        }
        let (mean_err, lit_mean) = (lit_err / lit as f64, lit_sum / lit as f32);
        eprintln!(
            "{bounces} bounces, filter {filter}: lit side mean {lit_mean:.4} ({:.2}% above its direct light); behind the wall: \
             within 2 texels at most {band_max}, beyond at most {dark_max} ({dark} texels)",
            mean_err * 100.0
        );
        assert!(dark > 300 && lit > 300, "{dark} dark, {lit} lit texels");
        if bounces == "0" {
            assert_eq!(dark_max, 0.0, "direct light leaks under the wall beyond 2 texels");
            assert_eq!(band_max, 0.0, "direct light leaks under the wall");
        } else {
            let what = format!("{bounces} bounces, filter {filter}: light leaks under the wall");
            assert!(dark_max <= 1e-3 * lit_mean, "{what}: {dark_max} beyond 2 texels (lit side {lit_mean})");
            assert!(band_max <= 1e-3 * lit_mean, "{what}: {band_max} within 2 texels (lit side {lit_mean})");
        }
        if bounces == "0" {
            assert!(mean_err < 0.03, "lit floor texels off the closed form by {mean_err:.3} on average");
        } else {
            assert!(mean_err > 0.01, "two bounces added no light to the lit side ({mean_err:.4})");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 6. --dump

/// Every texel of `img` decodes to the float value within RGBM precision (half a step of
/// a/255 * range / 255).
fn assert_matches(img: &kiln_scene::Image, (w, h): (u32, u32), floats: &[[f32; 3]], range: f32, what: &str) -> usize {
    assert_eq!((img.width, img.height), (w, h), "{what}: the .glb image and the PFM differ in size");
    let mut nonzero = 0;
    for y in 0..h {
        for x in 0..w {
            let want = floats[(y * w + x) as usize];
            let px = img.pixel(x, y);
            let got = rgbm(px, range);
            let bound = 0.5 * px[3] as f32 / 255.0 * range / 255.0 * 1.001 + 1e-6;
            for c in 0..3 {
                assert!((got[c] - want[c].clamp(0.0, range)).abs() <= bound, "{what} texel ({x}, {y}): PFM {want:?}, .glb {got:?}");
            }
            if want[0] > 0.0 {
                nonzero += 1;
            }
        }
    }
    nonzero
}

#[test]
fn dump_writes_every_layer_and_world_map_as_pfm_matching_the_glb() {
    let dir = scratch("bake-dump");
    let input = room(
        &dir,
        "lights",
        &[("baked", 4.0, Some("baked"), Vec3::new(-1.0, 1.5, -0.5)), ("mixed", 6.0, Some("mixed"), Vec3::new(1.0, 2.0, 0.5))],
    );
    let output = dir.join("lights.glb");
    let dump = dir.join("dump/nested"); // created as needed
    let mut args = SMALL[..SMALL.len() - 1].to_vec();
    args.extend(["--world-map-texels-per-unit", "3", "--dump", st(&dump)]);
    bake(&input, &output, &args);
    let scene = load(&output);
    let baked = scene.baked.as_ref().unwrap();
    let mut expected = Vec::new();
    let mut max = 0.0f32;
    for layer in &baked.layers {
        let (range, mut layer_max) = (layer.range, 0.0f32);
        let name = match layer.kind {
            LayerKind::Baked => "baked".to_string(),
            LayerKind::Light { light } => format!("light{light}"),
        };
        for (p, &image) in layer.pages.iter().enumerate() {
            let file = format!("{name}-page{p}.pfm");
            let Pfm { width: w, height: h, pixels: floats } = pfm::read(&dump.join(&file)).unwrap();
            assert_eq!((w, h), baked.page_sizes[p], "{file}: the page's size");
            let lit = assert_matches(&scene.images[image], (w, h), &floats, range, &file);
            assert!(lit > 100, "{file}: {lit} lit texels");
            layer_max = floats.iter().flatten().fold(layer_max, |m, &v| m.max(v));
            expected.push(file);
        }
        // Each layer's RGBM range is its own brightest value, uncapped (docs/FORMAT.md).
        assert_eq!(range, layer_max, "{:?}: the range fits the layer's brightest value", layer.kind);
        max = max.max(layer_max);
    }
    for m in &baked.world_maps {
        let file = m.light.map_or("world-all.pfm".to_string(), |l| format!("world-light{l}.pfm"));
        let Pfm { width: w, height: h, pixels: floats } = pfm::read(&dump.join(&file)).unwrap();
        let img = &scene.images[m.image];
        assert_matches(img, (img.width, img.height), &floats, m.range, &file);
        assert!(w > 4 && h > 4, "{file}: {w}x{h}");
        let map_max = floats.iter().flatten().fold(0.0f32, |m, &v| m.max(v));
        assert_eq!(m.range, map_max, "{file}: the range fits the map's brightest value");
        max = max.max(map_max);
        expected.push(file);
    }
    assert_eq!(baked.layers.len(), 2);
    assert_eq!(baked.world_maps.len(), 3);
    // Nothing else in the folder, and no temporary files.
    let mut found: Vec<String> = std::fs::read_dir(&dump).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    found.sort();
    expected.sort();
    assert_eq!(found, expected);
    // The file's range is the largest of them.
    assert_eq!(baked.rgbm_range, max, "brightest value {max}");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 7. Light modes

/// A floor and three lights in node order: baked (light 0), dynamic (light 1), mixed
/// (light 2). The definitions are listed in another order (mixed, baked, dynamic) so that
/// a layer numbered by definition instead of by instance shows.
fn modes_scene(dir: &Path) -> (PathBuf, [Vec3; 3], [f32; 3]) {
    let at = [Vec3::new(-1.0, 1.5, -0.5), Vec3::new(0.0, 1.0, 1.2), Vec3::new(1.0, 2.0, 0.5)];
    let intensity = [4.0, 5.0, 6.0];
    let mut s = Input::new();
    let white = s.material("white", [0.8, 0.8, 0.8]);
    s.mesh_node("floor", &Geometry::floor(2.0), white);
    let mixed = s.light("mixed", intensity[2], Some("mixed"));
    let baked = s.light("baked", intensity[0], Some("baked"));
    let dynamic = s.light("dynamic", intensity[1], Some("dynamic"));
    s.light_node("baked", baked, at[0]);
    s.light_node("dynamic", dynamic, at[1]);
    s.light_node("mixed", mixed, at[2]);
    (s.write(dir, "modes"), at, intensity)
}

/// Mean relative error of `kind`'s layer on the floor against the sum of `lights`' direct
/// light (E/pi); also the largest value.
fn floor_error(scene: &Scene, kind: &LayerKind, lights: &[(Vec3, f32)]) -> (f64, f32) {
    let t = texels(scene, node_named(scene, "floor"));
    let mut err = 0.0f64;
    let mut max = 0.0f32;
    for t in &t {
        let v = value(scene, kind, t)[0];
        max = max.max(v);
        let want: f32 = lights.iter().map(|&(p, i)| point_on_floor(p, i, t.position)).sum();
        err += ((v - want) / want).abs() as f64;
    }
    (err / t.len() as f64, max)
}

#[test]
fn light_modes_choose_the_layers() {
    let dir = scratch("bake-modes");
    let (input, at, i) = modes_scene(&dir);
    let args = ["--texels-per-unit", "4", "--world-map-texels-per-unit", "2"];
    let no_bounce = |extra: &[&'static str]| [&args[..], &["--bounces", "0"], extra].concat();
    let kinds = |scene: &Scene| scene.baked.as_ref().unwrap().layers.iter().map(|l| l.kind.clone()).collect::<Vec<_>>();
    let map_lights = |scene: &Scene| scene.baked.as_ref().unwrap().world_maps.iter().map(|m| m.light).collect::<Vec<_>>();

    // As the extras say: the baked light in the baked layer, the mixed one (light 2) in its
    // own layer, the dynamic one nowhere.
    let output = dir.join("modes.glb");
    bake(&input, &output, &no_bounce(&[]));
    let scene = load(&output);
    assert_eq!(kinds(&scene), vec![LayerKind::Baked, LayerKind::Light { light: 2 }]);
    assert_eq!(map_lights(&scene), vec![None, Some(0), Some(2)], "world maps: combined, then each baked or mixed light");
    let (err, _) = floor_error(&scene, &LayerKind::Baked, &[(at[0], i[0])]);
    assert!(err < 0.03, "baked layer off the baked light alone by {err:.3}");
    let (err, _) = floor_error(&scene, &LayerKind::Light { light: 2 }, &[(at[2], i[2])]);
    assert!(err < 0.03, "light layer 2 off the mixed light alone by {err:.3}");

    // --light-mode baked: everything in the baked layer.
    let output = dir.join("all-baked.glb");
    bake(&input, &output, &no_bounce(&["--light-mode", "baked"]));
    let scene = load(&output);
    assert_eq!(kinds(&scene), vec![LayerKind::Baked]);
    assert_eq!(map_lights(&scene), vec![None, Some(0), Some(1), Some(2)]);
    let (err, _) = floor_error(&scene, &LayerKind::Baked, &[(at[0], i[0]), (at[1], i[1]), (at[2], i[2])]);
    assert!(err < 0.03, "baked layer off the three lights by {err:.3}");

    // --light-mode mixed: a light layer each; with no bounces the baked layer is empty.
    let output = dir.join("all-mixed.glb");
    bake(&input, &output, &no_bounce(&["--light-mode", "mixed"]));
    let scene = load(&output);
    assert_eq!(
        kinds(&scene),
        vec![LayerKind::Baked, LayerKind::Light { light: 0 }, LayerKind::Light { light: 1 }, LayerKind::Light { light: 2 }]
    );
    for n in 0..3 {
        let (err, _) = floor_error(&scene, &LayerKind::Light { light: n }, &[(at[n], i[n])]);
        assert!(err < 0.03, "light layer {n} off light {n} by {err:.3}");
    }
    let (_, max) = floor_error(&scene, &LayerKind::Baked, &[(at[0], 1.0)]);
    assert_eq!(max, 0.0, "mixed lights without bounces put nothing in the baked layer");

    // --light-mode dynamic: nothing is baked. kiln still writes the file: one baked layer of
    // zeros (no emissive materials) and a combined world map of zeros.
    let output = dir.join("all-dynamic.glb");
    bake(&input, &output, &[&args[..], &["--light-mode", "dynamic", "--bounces", "2"]].concat());
    let scene = load(&output);
    assert_eq!(kinds(&scene), vec![LayerKind::Baked]);
    assert_eq!(map_lights(&scene), vec![None]);
    let baked = scene.baked.as_ref().unwrap();
    for &image in baked.layers[0].pages.iter().chain(baked.world_maps.iter().map(|m| &m.image)) {
        let img = &scene.images[image];
        assert!(img.rgba8.chunks_exact(4).all(|p| p[..3] == [0, 0, 0]), "dynamic lights left light in image {image}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 8. Bad inputs

/// Packs `NAME.gltf` + `NAME.bin` as a GLB.
fn glb(gltf: &Path) -> Vec<u8> {
    let mut json: Value = serde_json::from_slice(&std::fs::read(gltf).unwrap()).unwrap();
    let bin = std::fs::read(gltf.with_extension("bin")).unwrap();
    json["buffers"] = json!([{"byteLength": bin.len()}]);
    kiln_testkit::gltf::glb(&json, &bin)
}

#[test]
fn bad_inputs_are_refused_with_one_line() {
    let dir = scratch("bake-bad");
    let good = room(&dir, "room", &[("lamp", 8.0, None, Vec3::new(0.3, 2.0, 0.1))]);
    // The packed GLB itself bakes (so the truncated one fails for being truncated).
    let whole = dir.join("whole.glb");
    std::fs::write(&whole, glb(&good)).unwrap();
    bake(&whole, &dir.join("whole-baked.glb"), SMALL);
    let truncated = dir.join("truncated.glb");
    let bytes = glb(&good);
    std::fs::write(&truncated, &bytes[..bytes.len() * 2 / 3]).unwrap();
    // Only a light: nothing static to bake.
    let mut s = Input::new();
    let l = s.light("lamp", 1.0, None);
    s.light_node("lamp", l, Vec3::Y);
    s.b.floats(&[0.0], 1); // a buffer, so the file is complete
    let empty = s.write(&dir, "empty");
    // A light mode that does not exist.
    let bogus = {
        let text = std::fs::read_to_string(&good)
            .unwrap()
            .replace("\"intensity\": 8.0", "\"intensity\": 8.0, \"extras\": {\"light_mode\": \"sometimes\"}");
        assert!(text.contains("sometimes"));
        let p = dir.join("bogus.gltf");
        std::fs::write(&p, text).unwrap();
        p
    };
    let out_dir = dir.join("out");
    std::fs::create_dir_all(&out_dir).unwrap();
    let out = out_dir.join("out.glb");
    let missing_folder = dir.join("no/such/folder/out.glb");
    let missing = dir.join("missing.glb");
    let cases: Vec<(&str, Vec<&str>, PathBuf, &str)> = vec![
        ("missing input", vec![st(&missing)], out.clone(), "missing.glb"),
        ("truncated .glb", vec![st(&truncated)], out.clone(), "truncated.glb"),
        ("no output folder", vec![st(&good)], missing_folder.clone(), "does not exist"),
        ("--texels-per-unit 0", vec![st(&good), "--texels-per-unit", "0"], out.clone(), "--texels-per-unit"),
        ("--texels-per-unit -1", vec![st(&good), "--texels-per-unit=-1"], out.clone(), "--texels-per-unit"),
        ("--texels-per-unit NaN", vec![st(&good), "--texels-per-unit", "NaN"], out.clone(), "--texels-per-unit"),
        ("--max-page 8", vec![st(&good), "--max-page", "8"], out.clone(), "--max-page"),
        ("--supersample 0", vec![st(&good), "--supersample", "0"], out.clone(), "--supersample"),
        ("--target-error -1", vec![st(&good), "--target-error=-1"], out.clone(), "--target-error"),
        ("no static geometry", vec![st(&empty)], out.clone(), "no static geometry"),
        ("unknown light mode", vec![st(&bogus)], out.clone(), "sometimes"),
    ];
    for (what, args, output, needle) in cases {
        let started = Instant::now();
        let mut cmd = kiln();
        cmd.arg("bake").args(&args).args(["-o", st(&output)]).args(["--samples", "4", "--no-world-maps"]);
        let o = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        eprintln!("{what}: {:.2} s: {}", started.elapsed().as_secs_f64(), err.trim());
        assert_eq!(o.status.code(), Some(1), "{what}: {}\n{err}", o.status);
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{what}: one line, got:\n{err}");
        assert!(lines[0].starts_with("kiln: error: "), "{what}: {err}");
        assert!(lines[0].contains(needle), "{what}: {err:?} does not mention {needle:?}");
        assert!(!output.exists(), "{what}: {} was written", output.display());
        assert_eq!(temporaries(&out_dir), Vec::<String>::new(), "{what}: temporary files left");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------------
// 8. Sky

/// Seen looking up from above the floor, every pixel of `baked`'s final view is the sky's
/// radiance in that pixel's direction (the ray through it unprojected on the CPU), exposed;
/// an explicit `--background` replaces it.
fn the_final_view_shows_the_baked_sky(baked: &Path, sky: kiln_scene::Sky, dir: &Path) {
    let (w, h, ev) = (40u32, 30u32, -1.0f32);
    let (eye, target) = (Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.0, 10.0, 4.0));
    let png = dir.join("sky.png");
    let look = ["--eye", "0,3,0", "--target", "0,10,4", "--up", "0,0,1", "--fov-y", "60", "--size", "40x30", "--exposure", "-1"];
    let mut args = vec!["render", st(baked), "-o", st(&png), "--tonemap", "none"];
    args.extend_from_slice(&look);
    run_ok(&args, &[]);
    let (_, _, rgba) = kiln_testkit::load_png_rgba(&png);
    let camera =
        kiln_scene::Camera::look_at(eye, target, Vec3::Z, kiln_scene::Projection::Perspective { fov_y: 60f32.to_radians(), near: 0.05 })
            .unwrap();
    let unproject = camera.view.inverse() * camera.projection.matrix(w as f32 / h as f32).inverse();
    let mut worst = 0.0f32;
    for y in 0..h {
        for x in 0..w {
            // PNG rows run down, NDC y up.
            let ndc = glam::Vec2::new((x as f32 + 0.5) / w as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / h as f32 * 2.0);
            let near = unproject.project_point3(ndc.extend(-1.0));
            let mid = unproject.project_point3(ndc.extend(0.0));
            let want = sky.radiance((mid - near).normalize()) * ev.exp2();
            let px = &rgba[((y * w + x) * 4) as usize..][..4];
            assert_eq!(px[3], 255, "the sky is opaque");
            for c in 0..3 {
                worst = worst.max((px[c] as f32 / 255.0 - crate::common::srgb(want[c])).abs() * 255.0);
            }
        }
    }
    assert!(worst <= 2.0, "the sky's pixels differ from its radiance by up to {worst:.1}/255");
    // A background asked for wins.
    let mut args = vec!["render", st(baked), "-o", st(&png), "--background", "1,0,0"];
    args.extend_from_slice(&look);
    run_ok(&args, &[]);
    let (_, _, rgba) = kiln_testkit::load_png_rgba(&png);
    assert!(rgba.chunks_exact(4).all(|p| p == [255, 0, 0, 255]), "--background replaces the sky");
}

#[test]
fn sky_flags_light_the_bake_and_the_file_records_the_sky() {
    let dir = scratch("bake-sky");
    let input = room(&dir, "room", &[("lamp", 0.0, Some("baked"), Vec3::new(0.3, 2.0, 0.1))]);
    let output = dir.join("sky.glb");
    bake(&input, &output, &["--sky", "0.5,0.5,0.5", "--bounces", "0", "--texels-per-unit", "4", "--no-world-maps"]);
    let scene = load(&output);
    assert_eq!(scene.baked.as_ref().unwrap().sky, Some(kiln_scene::Sky::uniform(Vec3::splat(0.5))));
    let floor = node_named(&scene, "floor");
    let values: Vec<f32> = texels(&scene, floor).iter().map(|t| value(&scene, &LayerKind::Baked, t)[0]).collect();
    assert!(values.iter().all(|v| *v <= 0.5 * 1.01), "no floor texel is brighter than the sky");
    let open = values.iter().filter(|v| **v > 0.45).count();
    assert!(open > values.len() / 3, "{open} of {} floor texels see most of the sky", values.len());
    // Re-baking the baked file keeps its sky; a gradient replaces it.
    let again = dir.join("again.glb");
    bake(&output, &again, &["--bounces", "0", "--texels-per-unit", "4", "--no-world-maps"]);
    assert_eq!(load(&again).baked.unwrap().sky, Some(kiln_scene::Sky::uniform(Vec3::splat(0.5))));
    bake(&output, &again, &["--sky-gradient", "1,1,1:0,0,2", "--bounces", "0", "--texels-per-unit", "4", "--no-world-maps"]);
    let sky = load(&again).baked.unwrap().sky.unwrap();
    assert_eq!((sky.horizon, sky.zenith), (Vec3::ONE, Vec3::new(0.0, 0.0, 2.0)));
    the_final_view_shows_the_baked_sky(&again, sky, &dir);
    // Malformed colours are refused.
    for bad in [&["--sky", "1,2"][..], &["--sky", "1,x,2"], &["--sky", "1,-1,0"], &["--sky-gradient", "1,1,1"]] {
        let mut args = vec!["bake", st(&input), "-o", st(&again)];
        args.extend_from_slice(bad);
        let out = kiln().args(&args).output().unwrap();
        assert!(!out.status.success(), "{bad:?} was accepted");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
