//! The Blender-exported scenes (`assets/models/BlenderScenes/`) baked with default settings
//! and seen through `kiln render --view lightmap`, against converged Cycles renders of the
//! same scenes from the same cameras (`assets/references/`, made by
//! `tools/blender/render_references.py`; Blender itself never runs here).
//!
//! Both images hold E/pi. Cycles' is radiometric (Blender's watts); kiln reads the exported
//! photometric lights (683 lm/W) as they are, so kiln's is 683 times Cycles'. The images are
//! compared over 4x4-pixel blocks of the luminance, on pixels that both images cover fully and
//! that lie off silhouettes, creases and depth or normal discontinuities (an independent CPU
//! ray cast of the scene finds those), emitters' own surfaces set aside (the reference marks
//! them): the median and 90th percentile of the blocks' relative error and the ratio of the
//! total light. Issue 13's targets are median <= 2%, p90 <= 5% and total within 3%; where
//! kiln does not meet one yet the test holds today's level (printed, with the reason in
//! README's "Checked against Cycles") so that it cannot get worse unnoticed.

use crate::common::{run_ok, scratch};
use glam::Vec3;
use kiln_scene::pfm::{self, Pfm};
use kiln_testkit::{asset, cast_camera, dilate, OracleCamera, RayScene};
use std::path::{Path, PathBuf};

/// Kiln's E/pi over Cycles': the exported lights are in lm (683 lm/W), Blender's in W.
pub(crate) const UNITS: f32 = 683.0;
/// Block side in pixels (kiln-bench's block comparison, which these checks share with its
/// preview suite).
const BLOCK: usize = kiln_bench::preview::BLOCK;

/// The targets.
const TARGET_MEDIAN: f32 = 0.02;
const TARGET_P90: f32 = 0.05;
const TARGET_TOTAL: f32 = 0.03;

pub(crate) struct Reference {
    pub(crate) scene: PathBuf,
    pub(crate) eye: Vec3,
    pub(crate) target: Vec3,
    pub(crate) fov_y: f32,
    pub(crate) size: (u32, u32),
}

pub(crate) fn references_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/references");
    assert!(dir.join("references.json").is_file(), "{}: the Cycles references are part of the repository", dir.display());
    dir
}

pub(crate) fn reference(name: &str) -> Reference {
    let dir = references_dir();
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("references.json")).unwrap()).unwrap();
    let r = json["references"].as_array().unwrap().iter().find(|r| r["name"] == name).unwrap_or_else(|| panic!("no reference {name}"));
    let v = |k: &str| {
        let a = r[k].as_array().unwrap();
        Vec3::new(a[0].as_f64().unwrap() as f32, a[1].as_f64().unwrap() as f32, a[2].as_f64().unwrap() as f32)
    };
    let size = r["size"].as_array().unwrap();
    Reference {
        scene: asset(Path::new(r["scene"].as_str().unwrap()).strip_prefix("../models").expect("a scene under assets/models")),
        eye: v("eye"),
        target: v("target"),
        fov_y: r["fov_y"].as_f64().unwrap() as f32,
        size: (size[0].as_u64().unwrap() as u32, size[1].as_u64().unwrap() as u32),
    }
}

/// A binary PGM (the reference's mask), top row first.
pub(crate) fn read_pgm(path: &Path) -> (u32, u32, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (header, at) = header_fields(&bytes, 3);
    assert_eq!(header[0], "P5", "{}: binary PGM", path.display());
    let (w, h) = dims(&header[1]);
    assert_eq!(bytes.len() - at, (w * h) as usize, "{}: {w}x{h} bytes", path.display());
    (w, h, bytes[at..].to_vec())
}

fn header_fields(bytes: &[u8], n: usize) -> (Vec<String>, usize) {
    let mut fields = Vec::new();
    let mut at = 0;
    while fields.len() < n {
        let end = at + bytes[at..].iter().position(|&b| b == b'\n').expect("a header line");
        fields.push(std::str::from_utf8(&bytes[at..end]).unwrap().to_string());
        at = end + 1;
    }
    (fields, at)
}

fn dims(s: &str) -> (u32, u32) {
    s.split_once(' ').map(|(w, h)| (w.parse().unwrap(), h.parse().unwrap())).unwrap()
}

pub(crate) fn luminance(c: [f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// What the block comparison measured.
#[derive(Debug)]
pub(crate) struct Figures {
    pub(crate) blocks: usize,
    pub(crate) median: f32,
    pub(crate) p90: f32,
    /// Kiln's total light over the reference's, over the compared pixels.
    pub(crate) total: f32,
    /// Per block: (x, y, signed relative error), for the difference image.
    errors: Vec<(usize, usize, f32)>,
}

/// Block statistics of `ours` against `theirs` (same units) over the pixels `use_px` allows:
/// over 4x4 blocks with at least 8 pixels compared, relative to at least 1% of the mean
/// compared pixel so that the few almost black blocks do not dominate
/// (`kiln_bench::preview::block_map`).
pub(crate) fn compare_blocks(w: usize, h: usize, ours: &[f32], theirs: &[f32], use_px: &[bool]) -> Figures {
    let (e, errors) = kiln_bench::preview::block_map(w, h, ours, theirs, use_px).expect("no block compared");
    Figures { blocks: e.blocks, median: e.median, p90: e.p90, total: e.total, errors }
}

fn encode_srgb(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.0031308 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0 + 0.5) as u8
}

/// Writes kiln's and Cycles' images side by side (same exposure) and the block errors below
/// (red: kiln brighter, blue: kiln darker, full colour at 10%; grey: not compared).
pub(crate) fn write_pictures(path: &Path, w: usize, h: usize, ours: &[[f32; 3]], theirs: &[[f32; 3]], figures: &Figures) {
    let mut lum: Vec<f32> = theirs.iter().map(|c| luminance(*c)).filter(|l| *l > 0.0).collect();
    lum.sort_by(f32::total_cmp);
    let scale = 0.5 / lum.get(lum.len() * 95 / 100).copied().unwrap_or(1.0).max(1e-9);
    let mut img = image::RgbImage::new((w * 2) as u32, (h * 2) as u32);
    for y in 0..h {
        for x in 0..w {
            let (o, t) = (ours[y * w + x], theirs[y * w + x]);
            img.put_pixel(x as u32, y as u32, image::Rgb(o.map(|c| encode_srgb(c * scale))));
            img.put_pixel((x + w) as u32, y as u32, image::Rgb(t.map(|c| encode_srgb(c * scale))));
            img.put_pixel(x as u32, (y + h) as u32, image::Rgb([40, 40, 40]));
        }
    }
    for &(bx, by, e) in &figures.errors {
        let a = (e.abs() / 0.1).min(1.0);
        let c = if e > 0.0 {
            [255, (255.0 * (1.0 - a)) as u8, (255.0 * (1.0 - a)) as u8]
        } else {
            [(255.0 * (1.0 - a)) as u8, (255.0 * (1.0 - a)) as u8, 255]
        };
        for y in by * BLOCK..(by + 1) * BLOCK {
            for x in bx * BLOCK..(bx + 1) * BLOCK {
                img.put_pixel(x as u32, (y + h) as u32, image::Rgb(c));
            }
        }
    }
    img.save(path).unwrap();
}

/// Where the bakes and pictures go: a fresh scratch folder, or for diagnosis the folder
/// `KILN_CYCLES_DIR` names, kept between runs (bakes found there are not redone).
pub(crate) fn work_dir(name: &str) -> PathBuf {
    match std::env::var_os("KILN_CYCLES_DIR") {
        Some(d) => {
            let d = PathBuf::from(d);
            std::fs::create_dir_all(&d).unwrap();
            d
        }
        None => scratch(name),
    }
}

/// Bakes the scene with default settings and then `settings` into `dir` as `STEM.TAG.glb`,
/// once; for diagnosis `KILN_CYCLES_BAKE_ARGS` adds flags (e.g. "--bounces 8"; the limits
/// still apply).
pub(crate) fn baked(scene: &Path, dir: &Path, tag: &str, settings: &[&str]) -> PathBuf {
    let out = dir.join(format!("{}.{tag}.glb", scene.file_stem().unwrap().to_str().unwrap()));
    if !out.exists() {
        let t = std::time::Instant::now();
        let extra = std::env::var("KILN_CYCLES_BAKE_ARGS").unwrap_or_default();
        let mut args = vec!["bake", scene.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend(extra.split_whitespace());
        args.extend(settings);
        run_ok(&args, &[]);
        eprintln!("{}: baked in {:.1} s", scene.display(), t.elapsed().as_secs_f32());
    }
    out
}

pub(crate) fn v(s: Vec3) -> String {
    format!("{},{},{}", s.x, s.y, s.z)
}

/// The targets, all asserted.
const TARGETS: (f32, f32, f32) = (TARGET_MEDIAN, TARGET_P90, TARGET_TOTAL);

/// Measures one reference; `limits` are (median, p90, |total - 1|) that must hold: the
/// targets, or where kiln misses one today the level it reaches (a regression guard).
fn check(dir: &Path, name: &str, limits: (f32, f32, f32)) -> Figures {
    let r = reference(name);
    let glb = baked(&r.scene, dir, "baked", &[]);
    let f = measure(dir, name, &glb, &["--view", "lightmap"], "", 0.0);
    assert!(f.median <= limits.0, "{name}: median block error {:.2}% over {:.2}%", f.median * 100.0, limits.0 * 100.0);
    assert!(f.p90 <= limits.1, "{name}: p90 block error {:.2}% over {:.2}%", f.p90 * 100.0, limits.1 * 100.0);
    assert!((f.total - 1.0).abs() <= limits.2, "{name}: total light ratio {:.4} off by more than {:.2}%", f.total, limits.2 * 100.0);
    f
}

/// A file seen from a reference's camera, beside the reference.
pub(crate) struct Look {
    w: usize,
    h: usize,
    /// Kiln's light in Cycles' units, and Cycles'.
    ours: Vec<[f32; 3]>,
    theirs: Vec<[f32; 3]>,
    /// The pixels compared.
    use_px: Vec<bool>,
}

impl Look {
    /// Block errors of `ours` against `theirs` over the pixels compared.
    fn compare(&self, ours: &[[f32; 3]], theirs: &[[f32; 3]]) -> Figures {
        let lo: Vec<f32> = ours.iter().map(|c| luminance(*c)).collect();
        let lt: Vec<f32> = theirs.iter().map(|c| luminance(*c)).collect();
        compare_blocks(self.w, self.h, &lo, &lt, &self.use_px)
    }
}

/// Renders `glb` (with `view` flags) from reference `name`'s camera into `dir` and compares it
/// with the reference's `NAME{suffix}.pfm` (`.direct` for its direct light alone) over
/// blocks, off silhouettes, creases and emitters, after taking `ambient` (kiln's E/pi, as an
/// unbaked frame adds it) off kiln's; prints the figures and writes the pictures.
pub(crate) fn measure(dir: &Path, name: &str, glb: &Path, view: &[&str], suffix: &str, ambient: f32) -> Figures {
    let look = look(dir, name, glb, view, suffix, ambient);
    let f = look.compare(&look.ours, &look.theirs);
    let tag = view.join("").replace(['-', '.', '/', ',', '@'], "");
    let picture = dir.join(format!("{name}{suffix}-{tag}-compare.png"));
    write_pictures(&picture, look.w, look.h, &look.ours, &look.theirs, &f);
    let compared = look.use_px.iter().filter(|u| **u).count();
    let meets = |got: f32, target: f32| if got <= target { "meets" } else { "MISSES" };
    eprintln!(
        "{name}{suffix} {tag}: {} blocks ({compared} px): median {:.2}% ({} {:.0}%), p90 {:.2}% ({} {:.0}%), total ratio {:.4} ({} +-{:.0}%); pictures {}",
        f.blocks,
        f.median * 100.0,
        meets(f.median, TARGET_MEDIAN),
        TARGET_MEDIAN * 100.0,
        f.p90 * 100.0,
        meets(f.p90, TARGET_P90),
        TARGET_P90 * 100.0,
        f.total,
        meets((f.total - 1.0).abs(), TARGET_TOTAL),
        TARGET_TOTAL * 100.0,
        picture.display()
    );
    f
}

/// `kiln render` of `glb` into the `.pfm` `out` from camera (eye, target, vertical field of
/// view in degrees, size) with `flags`: kiln's pixels, in its own units.
pub(crate) fn render_from(glb: &Path, out: &Path, camera: (Vec3, Vec3, f32, (u32, u32)), flags: &[&str]) -> Vec<[f32; 3]> {
    let (eye, target, fov, size) = camera;
    let (wh, eye, target, fov) = (format!("{}x{}", size.0, size.1), v(eye), v(target), fov.to_string());
    let args = ["render", glb.to_str().unwrap(), "-o", out.to_str().unwrap(), "--size", &wh, "--eye", &eye];
    run_ok(&[&args[..], &["--target", &target, "--fov-y", &fov], flags].concat(), &[]);
    let Pfm { width, height, pixels } = pfm::read(out).unwrap();
    assert_eq!((width, height), size, "{}: the render's size", out.display());
    pixels
}

/// `glb` drawn (with `view` flags) from reference `name`'s camera, beside the reference's
/// `NAME{suffix}.pfm`, and the pixels to compare (see [`measure`]).
fn look(dir: &Path, name: &str, glb: &Path, view: &[&str], suffix: &str, ambient: f32) -> Look {
    let r = reference(name);
    let refs = references_dir();
    let Pfm { width: rw, height: rh, pixels: theirs } = pfm::read(&refs.join(format!("{name}{suffix}.pfm"))).unwrap();
    let (mw, mh, mask) = read_pgm(&refs.join(format!("{name}.mask.pgm")));
    assert_eq!((rw, rh), r.size, "{name}: the reference's size");
    assert_eq!((mw, mh), r.size, "{name}: the mask's size");
    let (w, h) = (rw as usize, rh as usize);

    let tag = view.join("").replace(['-', '.', '/', ',', '@'], "");
    let stem = glb.file_stem().unwrap().to_str().unwrap();
    let out = dir.join(format!("{name}{suffix}-{tag}-{stem}.pfm"));
    let ours = render_from(glb, &out, (r.eye, r.target, r.fov_y, r.size), view);
    let ours: Vec<[f32; 3]> = ours.iter().map(|c| c.map(|v| (v - ambient) / UNITS)).collect();

    // Geometry from an independent ray cast: coverage, silhouettes, creases, depth and
    // normal discontinuities, widened by a pixel.
    let scene = kiln_scene::load(&r.scene, &Default::default()).unwrap();
    let rays = RayScene::new(&scene);
    let cam = OracleCamera { eye: r.eye, target: r.target, up: Vec3::Y, fov_y: r.fov_y.to_radians(), near: 0.01, width: rw, height: rh };
    let oracle = cast_camera(&rays, &cam);
    // (Not `edge_mask`: it marks every triangle border of a curved mesh, and the curved
    // props are what this test is for.)
    let edges = dilate(&oracle.normal_edge_mask(20f32.to_radians(), 0.02), rw, rh, 1);
    let coverage = oracle.coverage();
    let use_px: Vec<bool> = (0..w * h).map(|i| coverage[i] && !edges[i] && mask[i] == 255).collect();
    let compared = use_px.iter().filter(|u| **u).count();
    assert!(compared > w * h / 5, "{name}: only {compared} pixels compared");

    Look { w, h, ours, theirs, use_px }
}

#[test]
fn blender_emission_is_brought_to_the_lights_units() {
    // Blender's exporter writes lights in lm (683 lm/W) and emission strength in watts.
    let lamp = kiln_scene::load(asset("BlenderScenes/LampTable.glb"), &Default::default()).unwrap();
    let bulb = lamp.materials.iter().find(|m| m.name.as_deref() == Some("BulbGlow")).unwrap();
    let want = Vec3::new(1.0, 0.9, 0.7) * 10.0 * UNITS;
    assert!((bulb.emissive - want).abs().max_element() < 1e-3 * want.x, "the bulb emits {}, expected {want}", bulb.emissive);
    assert!(lamp.warnings.iter().any(|w| w.contains("emission times 683")), "a warning says so: {:?}", lamp.warnings);
    let room = kiln_scene::load(asset("BlenderScenes/SunRoom.glb"), &Default::default()).unwrap();
    assert!(!room.warnings.iter().any(|w| w.contains("emission")), "no emitters, no warning: {:?}", room.warnings);
}

#[test]
fn lamp_table_against_cycles() {
    let dir = work_dir("cycles-LampTable");
    // The floor in the table's shadow is lit in part by the inside of the lamp shade, seen
    // through its opening: a small bright secondary source that a texel's own cosine-weighted
    // rays rarely find. Unguided, p90 missed (7.0%, noise skewed low); guided bounce rays
    // (BakeOptions::guided, on by default since 2026-12-15) gave 4.95%, and with the renderer
    // filtering light maps in linear light (not RGBM bytes) 4.45% with the default seed and
    // 4.57% with seed 2. What still misses is mostly the lightmap's resolution (200 texels/m
    // gave 4.08% before the filtering fix).
    check(&dir, "LampTable-table", TARGETS);
}

#[test]
fn sun_room_against_cycles() {
    let dir = work_dir("cycles-SunRoom");
    check(&dir, "SunRoom-interior", TARGETS);
    check(&dir, "SunRoom-exterior", TARGETS);
}

#[test]
fn gallery_against_cycles() {
    // A scene the bake was not tuned on (tools/blender/make_gallery_scene.py): a closed room
    // lit by the sun through a window, a spot light on a ball, a point light and an emissive
    // orb, with a torus and an open, curved screen seen from its back.
    let dir = work_dir("cycles-Gallery");
    check(&dir, "Gallery-room", TARGETS);
    // The preview loop (issue 30): a draft of the room (a quarter of the texels, one point
    // each, fewer rays) is within 5% p90 of the default bake, seen from the same camera, and
    // stays near Cycles itself.
    let scene = reference("Gallery-room").scene;
    let view = ["--view", "lightmap"];
    let default = look(&dir, "Gallery-room", &baked(&scene, &dir, "baked", &[]), &view, "", 0.0);
    let draft = look(&dir, "Gallery-room", &baked(&scene, &dir, "draft", &["--quality", "draft"]), &view, "", 0.0);
    let against_default = draft.compare(&draft.ours, &default.ours);
    let against_cycles = draft.compare(&draft.ours, &draft.theirs);
    let say = |f: &Figures| format!("median {:.2}%, p90 {:.2}%, total {:.4}", f.median * 100.0, f.p90 * 100.0, f.total);
    eprintln!("Gallery-room, --quality draft: against the default bake {}; against Cycles {}", say(&against_default), say(&against_cycles));
    assert!(against_default.p90 <= TARGET_P90, "the draft's p90 against the default bake: {:.2}%", against_default.p90 * 100.0);
    assert!((against_default.total - 1.0).abs() <= 0.01, "the draft's total light against the default's: {:.4}", against_default.total);
    assert!(against_cycles.p90 <= TARGET_P90, "the draft's p90 against Cycles: {:.2}%", against_cycles.p90 * 100.0);
}

#[test]
fn workshop_against_cycles() {
    // A second scene the bake was not tuned on (tools/blender/make_workshop_scene.py), with
    // what Blender files are full of: linked duplicates (three stools, one mesh), a mirrored
    // and a stretched object, a parent's rotation, an alpha-clipped grille in a spot light, a
    // textured emitter, a mesh of two materials and walls modelled as overlapping boxes.
    let dir = work_dir("cycles-Workshop");
    check(&dir, "Workshop-room", TARGETS);
}

#[test]
fn crates_against_cycles() {
    // Issue 27's remaining real-scene errors (tools/blender/make_crates_scene.py): a closed
    // room lit by a bulb and by an emissive block standing on the floor (the light beside an
    // emitter where it touches the floor), a thin-walled open crate and a low open tray (the
    // light inside thin open boxes).
    let dir = work_dir("cycles-Crates");
    check(&dir, "Crates-room", TARGETS);
    // Close: the floor round the block's foot and the tray beside it; down into the crate.
    check(&dir, "Crates-block", TARGETS);
    // Measured 2026-12-25: median 2.04%, p90 3.57%, total 1.0203, held a little above. Not the
    // thin walls: a smooth 2-4% excess over the crate and the floor round it, which is the
    // bounce tail's (the bounces after the third, 26.5% of this closed room's baked light,
    // added in the third's shape); 16 exact bounces put the view's total at 1.000.
    check(&dir, "Crates-inside", (0.023, TARGET_P90, TARGET_TOTAL));
}
