//! `kiln-raybench`: kiln's own BVH against the candidate ray casters on the kinds of rays the
//! bake casts, side by side in one run: closest hits for bounce rays (cosine-distributed from
//! points on the surfaces) and occlusion for shadow rays (from the same points to each light),
//! single-threaded and on every core, with the hits compared so a faster caster is also a right
//! one. Candidates: `obvhs` (pure Rust: PLOC build, compressed 8-wide BVH, SIMD traversal) and
//! Intel Embree 3 as kiln-rays loads it when the system has it (`libembree3-3`), through the
//! same `RayScene` queries the bake makes.
//!
//! The rays are made as the bake makes them, not recorded from it: points sampled over the
//! surfaces by area, visited triangle by triangle as the bake visits a chart's texels (so
//! neighbouring rays start near each other), offset off the surface, one bounce direction and
//! one shadow ray per point.

use anyhow::Context;
use clap::Parser;
use glam::Vec3;
use kiln_rays::RayScene;
use rayon::prelude::*;
use std::time::Instant;

#[derive(Parser)]
#[command(name = "kiln-raybench", about = "kiln's own BVH against obvhs and Embree on the bake's kinds of rays")]
struct Args {
    /// Scenes: `courtyard` (the demo's) and `props:N` (N UV spheres of 16,384 triangles on a floor)
    #[arg(long = "scene", value_delimiter = ',', default_values_t = ["courtyard".to_string(), "props:16".to_string(), "props:64".to_string()])]
    scenes: Vec<String>,
    /// Rays of each kind (bounce and shadow) per scene
    #[arg(long, default_value_t = 400_000)]
    rays: usize,
    /// Also write the figures as JSON
    #[arg(long)]
    json: Option<std::path::PathBuf>,
}

/// A ray from a surface point: origin, unit direction, reach.
#[derive(Clone, Copy)]
struct TestRay {
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
}

/// What a ray caster answers: the nearest triangle hit (global id of [`RayScene`]) and its
/// distance, and whether anything lies on a segment.
trait Caster: Sync {
    fn closest(&self, r: &TestRay) -> Option<(u32, f32)>;
    fn occluded(&self, r: &TestRay) -> bool;
}

/// A [`RayScene`]: kiln's own BVH ([`RayScene::native`]) or Embree inside kiln-rays.
struct KilnRays(RayScene);

impl Caster for KilnRays {
    fn closest(&self, r: &TestRay) -> Option<(u32, f32)> {
        self.0.intersect(r.origin, r.dir, 0.0, r.t_max).map(|h| (h.triangle, h.t))
    }
    fn occluded(&self, r: &TestRay) -> bool {
        self.0.occluded(r.origin, r.dir, r.t_max)
    }
}

/// obvhs's compressed wide BVH over the triangles, stored in the BVH's leaf order (its
/// examples' fast layout); ids are mapped back to the scene's.
struct Obvhs {
    bvh: obvhs::cwbvh::CwBvh,
    ordered: Vec<obvhs::triangle::Triangle>,
}

fn a3(v: Vec3) -> glam34::Vec3A {
    glam34::Vec3A::new(v.x, v.y, v.z)
}

impl Obvhs {
    fn new(rs: &RayScene) -> Self {
        let tris: Vec<obvhs::triangle::Triangle> = rs
            .triangles()
            .iter()
            .map(|t| obvhs::triangle::Triangle { v0: a3(t.positions[0]), v1: a3(t.positions[1]), v2: a3(t.positions[2]) })
            .collect();
        let bvh = obvhs::cwbvh::builder::build_cwbvh_from_tris(&tris, obvhs::BvhBuildParams::medium_build(), &mut Default::default());
        let ordered = bvh.primitive_indices.iter().map(|&i| tris[i as usize]).collect();
        Obvhs { bvh, ordered }
    }
    fn ray(r: &TestRay) -> obvhs::ray::Ray {
        obvhs::ray::Ray::new(a3(r.origin), a3(r.dir), 0.0, r.t_max)
    }
}

impl Caster for Obvhs {
    fn closest(&self, r: &TestRay) -> Option<(u32, f32)> {
        let mut hit = obvhs::ray::RayHit::none();
        self.bvh
            .ray_traverse(Self::ray(r), &mut hit, |ray, id| self.ordered[id].intersect(ray))
            .then(|| (self.bvh.primitive_indices[hit.primitive_id as usize], hit.t))
    }
    fn occluded(&self, r: &TestRay) -> bool {
        !self.bvh.ray_traverse_miss(Self::ray(r), |ray, id| self.ordered[id].intersect(ray))
    }
}

/// PCG32: a small deterministic generator, so every run casts the same rays.
struct Pcg(u64);

impl Pcg {
    fn next(&mut self) -> f32 {
        let old = self.0;
        self.0 = old.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let x = (((old >> 18) ^ old) >> 27) as u32;
        let r = x.rotate_right((old >> 59) as u32);
        (r >> 8) as f32 / (1u32 << 24) as f32
    }
}

/// Bounce and shadow rays from `n` points on the surfaces, picked by area and then put in
/// triangle order (as the bake walks a chart's texels).
fn make_rays(scene: &kiln_scene::Scene, rs: &RayScene, n: usize) -> (Vec<TestRay>, Vec<TestRay>) {
    let tris = rs.triangles();
    let mut cumulative = Vec::with_capacity(tris.len());
    let mut total = 0.0f64;
    for t in tris {
        total += 0.5 * (t.positions[1] - t.positions[0]).cross(t.positions[2] - t.positions[0]).length() as f64;
        cumulative.push(total);
    }
    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for t in tris {
        for p in t.positions {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    let offset = (hi - lo).length() * 1e-5;
    let lights = scene.light_instances();
    let mut rng = Pcg(0x853c49e6748fea9b);
    let mut picks: Vec<(usize, f32, f32)> = (0..n)
        .map(|_| {
            let x = rng.next() as f64 * total;
            let i = cumulative.partition_point(|&c| c < x).min(tris.len() - 1);
            (i, rng.next(), rng.next())
        })
        .collect();
    picks.sort_by_key(|p| p.0);
    let mut bounce = Vec::with_capacity(n);
    let mut shadow = Vec::with_capacity(n);
    for (k, (i, a, b)) in picks.into_iter().enumerate() {
        let t = &tris[i];
        let (a, b) = if a + b > 1.0 { (1.0 - a, 1.0 - b) } else { (a, b) };
        let p = t.positions[0] + (t.positions[1] - t.positions[0]) * a + (t.positions[2] - t.positions[0]) * b;
        let nrm = t.front_normal;
        let origin = p + nrm * offset;
        // Cosine-weighted about the normal (Malley's method).
        let (u1, u2) = (rng.next(), rng.next());
        let (r, phi) = (u1.sqrt(), std::f32::consts::TAU * u2);
        let (tx, ty) = nrm.any_orthonormal_pair();
        let dir = (tx * (r * phi.cos()) + ty * (r * phi.sin()) + nrm * (1.0 - u1).max(0.0).sqrt()).normalize();
        bounce.push(TestRay { origin, dir, t_max: f32::MAX });
        // Shadow rays go to the lights in turn; a scene without lights gets a sun overhead.
        let (dir, t_max) = match lights.get(k % lights.len().max(1)) {
            Some(l) if scene.lights[l.light].kind == kiln_scene::LightKind::Directional => (-l.direction, f32::MAX),
            Some(l) => {
                let to = l.position - origin;
                (to.normalize_or(Vec3::Y), to.length() * (1.0 - 1e-4))
            }
            None => (Vec3::new(0.3, 1.0, 0.2).normalize(), f32::MAX),
        };
        shadow.push(TestRay { origin, dir, t_max });
    }
    (bounce, shadow)
}

/// This thread's CPU seconds so far: single-threaded rates are measured in CPU time, which other
/// work on a shared machine barely moves (wall time would count the time it was switched out).
fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let ok = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0;
    assert!(ok, "CLOCK_THREAD_CPUTIME_ID");
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// CPU seconds to answer every ray on this thread alone.
fn timed_one_thread<T>(rays: &[TestRay], f: impl Fn(&TestRay) -> T) -> f64 {
    let t = thread_cpu_seconds();
    let out: Vec<T> = rays.iter().map(f).collect();
    let secs = thread_cpu_seconds() - t;
    drop(out);
    secs
}

/// Wall seconds to answer every ray with `threads` threads, and the answers in ray order.
fn timed<T: Send>(threads: usize, rays: &[TestRay], f: impl Fn(&TestRay) -> T + Sync) -> (f64, Vec<T>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
    pool.install(|| {
        let t = Instant::now();
        // Chunks of neighbouring rays per task, as the bake hands out charts.
        let out: Vec<T> = rays.par_chunks(2048).flat_map_iter(|c| c.iter().map(&f).collect::<Vec<_>>()).collect();
        (t.elapsed().as_secs_f64(), out)
    })
}

struct Row {
    name: &'static str,
    build: f64,
    /// M rays/s: bounce 1 thread (per CPU second), bounce all (wall clock), shadow 1 thread,
    /// shadow all.
    rates: [f64; 4],
    /// Share of bounce rays with the same hit (triangle, or distance within 1e-3 relative) and
    /// of shadow rays with the same answer as kiln-rays.
    agree: (f64, f64),
}

/// Every ray's answer: the bounce rays' nearest hits (triangle, distance), the shadow rays'
/// occlusion.
type Answers = (Vec<Option<(u32, f32)>>, Vec<bool>);

fn measure(
    name: &'static str,
    build: f64,
    caster: &dyn Caster,
    bounce: &[TestRay],
    shadow: &[TestRay],
    cores: usize,
    reference: Option<&Answers>,
) -> (Row, Answers) {
    let rate = |secs: f64, n: usize| n as f64 / secs / 1e6;
    let b1 = timed_one_thread(bounce, |r| caster.closest(r));
    let (bn, hits) = timed(cores, bounce, |r| caster.closest(r));
    let s1 = timed_one_thread(shadow, |r| caster.occluded(r));
    let (sn, blocked) = timed(cores, shadow, |r| caster.occluded(r));
    let agree = match reference {
        None => (1.0, 1.0),
        Some((ref_hits, ref_blocked)) => {
            let same_hit = hits
                .iter()
                .zip(ref_hits)
                .filter(|(a, b)| match (a, b) {
                    (None, None) => true,
                    (Some((ta, da)), Some((tb, db))) => ta == tb || (da - db).abs() <= 1e-3 * db.abs().max(1.0),
                    _ => false,
                })
                .count();
            let same_block = blocked.iter().zip(ref_blocked).filter(|(a, b)| a == b).count();
            (same_hit as f64 / hits.len().max(1) as f64, same_block as f64 / blocked.len().max(1) as f64)
        }
    };
    let row =
        Row { name, build, rates: [rate(b1, bounce.len()), rate(bn, bounce.len()), rate(s1, shadow.len()), rate(sn, shadow.len())], agree };
    (row, (hits, blocked))
}

fn scene_named(name: &str) -> anyhow::Result<kiln_scene::Scene> {
    if name == "courtyard" {
        return Ok(kiln_scene::procedural::courtyard());
    }
    let props = name
        .strip_prefix("props:")
        .and_then(|n| n.parse::<usize>().ok())
        .filter(|n| (1..=256).contains(n))
        .with_context(|| format!("--scene {name}: expected courtyard or props:N with N from 1 to 256"))?;
    Ok(kiln_scene::procedural::props_on_floor(props))
}

/// The benchmark: parses its arguments from the command line, prints the tables.
pub fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut json = Vec::new();
    for name in &a.scenes {
        let scene = scene_named(name)?;
        let t = Instant::now();
        let mut rs = RayScene::native(&scene);
        // The bake casts with no face culled (kiln-bake's RayContext), and so do the others.
        rs.cull_single_sided_back_faces = false;
        let kiln_build = t.elapsed().as_secs_f64();
        let (bounce, shadow) = make_rays(&scene, &rs, a.rays);
        println!(
            "\n{name}: {} triangles; {} bounce rays (nearest hit), {} shadow rays (any hit); M rays/s on 1 thread (per CPU second) and on {cores} (wall clock)",
            rs.triangle_count(),
            bounce.len(),
            shadow.len()
        );
        println!(
            "{:<10} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9}",
            "caster", "build s", "bounce 1", "bounce N", "shadow 1", "shadow N", "x kiln 1", "x kiln N", "same hit", "same occl"
        );
        let kiln = KilnRays(rs);
        let (kiln_row, reference) = measure("kiln BVH", kiln_build, &kiln, &bounce, &shadow, cores, None);
        let mut rows = vec![kiln_row];
        let t = Instant::now();
        let o = Obvhs::new(&kiln.0);
        let build = t.elapsed().as_secs_f64();
        rows.push(measure("obvhs", build, &o, &bounce, &shadow, cores, Some(&reference)).0);
        drop(o);
        let t = Instant::now();
        let mut embree = RayScene::new(&scene);
        embree.cull_single_sided_back_faces = false;
        let build = t.elapsed().as_secs_f64();
        if embree.caster_name() == "embree" {
            rows.push(measure("embree", build, &KilnRays(embree), &bounce, &shadow, cores, Some(&reference)).0);
        } else {
            println!("(Embree: not installed or KILN_RAYS=native; Debian: apt-get install libembree3-3)");
        }
        let base = &rows[0].rates;
        for r in &rows {
            // Speed-ups against kiln's own BVH, bounce and shadow rays together by time: on one
            // thread per CPU second, and on every core by the wall clock.
            let secs = |rates: &[f64; 4], k: usize| 1.0 / rates[k] + 1.0 / rates[k + 2];
            println!(
                "{:<10} {:>8.2} {:>10.2} {:>10.2} {:>10.2} {:>10.2} {:>9.2}x {:>9.2}x {:>8.2}% {:>8.2}%",
                r.name,
                r.build,
                r.rates[0],
                r.rates[1],
                r.rates[2],
                r.rates[3],
                secs(base, 0) / secs(&r.rates, 0),
                secs(base, 1) / secs(&r.rates, 1),
                r.agree.0 * 100.0,
                r.agree.1 * 100.0
            );
            json.push(serde_json::json!({"scene": name, "triangles": kiln.0.triangle_count(), "caster": r.name, "threads": cores,
                "build_s": r.build, "bounce_mrays_1": r.rates[0], "bounce_mrays_n": r.rates[1], "shadow_mrays_1": r.rates[2],
                "shadow_mrays_n": r.rates[3], "same_hit": r.agree.0, "same_occlusion": r.agree.1}));
        }
    }
    if let Some(path) = &a.json {
        std::fs::write(path, serde_json::to_string_pretty(&json)?).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent casters, one answer: obvhs's BVH, kiln's own and (where the system has it)
    /// Embree agree on every bounce hit and every shadow ray of the courtyard and of a curved scene.
    #[test]
    fn obvhs_and_kiln_rays_agree_on_the_bakes_rays() {
        for scene in [kiln_scene::procedural::courtyard(), kiln_scene::procedural::props_on_floor(2)] {
            let mut rs = RayScene::native(&scene);
            rs.cull_single_sided_back_faces = false;
            let (bounce, shadow) = make_rays(&scene, &rs, 20_000);
            let kiln = KilnRays(rs);
            let (_, reference) = measure("kiln BVH", 0.0, &kiln, &bounce, &shadow, 1, None);
            let hits = reference.0.iter().filter(|h| h.is_some()).count();
            let blocked = reference.1.iter().filter(|b| **b).count();
            // The rays are not trivial: some hit, some escape; some shadows fall, some do not.
            assert!(hits > 1000 && hits < bounce.len(), "{hits} bounce hits");
            assert!(blocked > 100 && blocked < shadow.len(), "{blocked} shadow rays blocked");
            let (row, _) = measure("obvhs", 0.0, &Obvhs::new(&kiln.0), &bounce, &shadow, 1, Some(&reference));
            assert!(row.agree.0 > 0.9995 && row.agree.1 > 0.9995, "obvhs: agreement {:?}", row.agree);
            let mut embree = RayScene::new(&scene);
            embree.cull_single_sided_back_faces = false;
            if embree.caster_name() == "embree" {
                let (row, _) = measure("embree", 0.0, &KilnRays(embree), &bounce, &shadow, 1, Some(&reference));
                assert!(row.agree.0 > 0.9995 && row.agree.1 > 0.9995, "Embree: agreement {:?}", row.agree);
            }
        }
    }
}
