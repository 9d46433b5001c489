//! Sharded bakes (`kiln bake --shard I/N`, `kiln merge`, docs/distributed.md): the merged file
//! is the whole bake's bytes for any shard count, on a scene with emitters, a sky, bounces and
//! world maps and on one with baked and mixed lights; mismatched or damaged shards and ledgers
//! are refused with one line naming the file and nothing written; `tools/ray/kiln_ray.py` on a
//! local Ray cluster gives the same bytes. Also `--bounces auto|N` (exact bounces, issue 30).

use crate::common::{kiln, GltfBuilder, KilnRun, Scratch};
use kiln_testkit::asset;
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::Output;

/// A closed room (walls facing in, pale), a box on its floor, an emissive panel on the
/// ceiling, a baked and a mixed point light: `NAME.gltf` in `dir`.
fn closed_room(dir: &Path, name: &str, albedo: f32, emitter: bool) -> PathBuf {
    let mut b = GltfBuilder::default();
    let wall = b.push("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [albedo, albedo, albedo * 0.9, 1.0]}}));
    let red = b.push("materials", json!({"pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.2, 0.1, 1.0]}}));
    let glow =
        b.push("materials", json!({"emissiveFactor": [1.0, 0.9, 0.8], "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.1, 0.1, 1.0]}}));
    let mesh = |b: &mut GltfBuilder, name: &str, faces: &[([f32; 3], [f32; 3], [f32; 3])], material: usize| {
        let (mut pos, mut nrm, mut idx) = (Vec::new(), Vec::new(), Vec::new());
        for &(c, u, v) in faces {
            let (c, u, v) = (glam::Vec3::from(c), glam::Vec3::from(u), glam::Vec3::from(v));
            let n = u.cross(v).normalize();
            let base = (pos.len() / 3) as u16;
            for p in [c - u - v, c + u - v, c + u + v, c - u + v] {
                pos.extend(p.to_array());
                nrm.extend(n.to_array());
            }
            idx.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
        }
        let (p, n, i) = (b.floats(&pos, 3), b.floats(&nrm, 3), b.indices_u16(&idx));
        let m = b.push("meshes", json!({"primitives": [{"attributes": {"POSITION": p, "NORMAL": n}, "indices": i, "material": material}]}));
        b.push("nodes", json!({"name": name, "mesh": m}));
    };
    // The room: 4 x 2.5 x 4, every face towards the inside (u x v points in).
    let (x, y, z) = ([2.0, 0.0, 0.0], [0.0, 1.25, 0.0], [0.0, 0.0, 2.0]);
    let neg = |a: [f32; 3]| a.map(|c| -c);
    mesh(
        &mut b,
        "room",
        &[
            ([0.0, 0.0, 0.0], z, x),
            ([0.0, 2.5, 0.0], x, z),
            ([2.0, 1.25, 0.0], z, y),
            ([-2.0, 1.25, 0.0], y, z),
            ([0.0, 1.25, 2.0], y, x),
            ([0.0, 1.25, -2.0], x, y),
        ],
        wall,
    );
    let (bx, by, bz) = ([0.4, 0.0, 0.0], [0.0, 0.4, 0.0], [0.0, 0.0, 0.4]);
    mesh(
        &mut b,
        "box",
        &[
            ([0.8, 0.4, 0.4], by, bz),
            ([0.0, 0.4, 0.4], bz, by),
            ([0.4, 0.8, 0.4], bz, bx),
            ([0.4, 0.4, 0.8], bx, by),
            ([0.4, 0.4, 0.0], by, bx),
        ],
        red,
    );
    if emitter {
        mesh(&mut b, "panel", &[([-1.0, 2.49, -1.0], neg(bx), bz)], glow);
    }
    let lights = json!([
        {"type": "point", "color": [1.0, 1.0, 1.0], "intensity": 3.0, "extras": {"light_mode": "baked"}},
        {"type": "point", "color": [1.0, 0.9, 0.8], "intensity": 2.0, "extras": {"light_mode": "mixed"}}
    ]);
    b.json["extensions"] = json!({"KHR_lights_punctual": {"lights": lights}});
    b.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    for (l, at) in [(0, [-1.0, 1.8, 0.5]), (1, [1.2, 1.5, -1.0])] {
        b.push("nodes", json!({"translation": at, "extensions": {"KHR_lights_punctual": {"light": l}}}));
    }
    b.write(dir, name)
}

fn st(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs kiln; returns its output whether it succeeded or not.
fn kiln_run(args: &[&str]) -> Output {
    kiln().args(args).output().expect("kiln runs")
}

fn ok(args: &[&str]) -> Output {
    let out = kiln_run(args);
    assert!(out.status.success(), "kiln {} failed:\n{}", args.join(" "), String::from_utf8_lossy(&out.stderr));
    out
}

/// Shards `i` of `n` of the round after `ledger` (none: the first), into `dir`.
fn shard(input: &Path, dir: &Path, i: u32, n: u32, ledger: Option<&Path>, args: &[&str]) -> PathBuf {
    let part = dir.join(format!("s{i}of{n}.part"));
    let spec = format!("{i}/{n}");
    let mut all = vec!["bake", st(input), "-o", st(&part), "--shard", &spec];
    if let Some(l) = ledger {
        all.extend(["--ledger", st(l)]);
    }
    all.extend_from_slice(args);
    ok(&all);
    part
}

/// The sharded bake of `input` in `n` shards, round after round, merged into `out`; returns
/// the rounds it took.
fn sharded(input: &Path, dir: &Path, n: u32, out: &Path, args: &[&str]) -> usize {
    let ledger = dir.join(format!("ledger{n}"));
    let _ = std::fs::remove_file(&ledger);
    for round in 1.. {
        let have = ledger.exists().then_some(ledger.as_path());
        let parts: Vec<PathBuf> = (1..=n).map(|i| shard(input, dir, i, n, have, args)).collect();
        let mut all = vec!["merge"];
        all.extend(parts.iter().map(|p| st(p)));
        all.extend(["--ledger", st(&ledger), "-o", st(out)]);
        let said = String::from_utf8_lossy(&ok(&all).stdout).trim().to_string();
        if said.starts_with("done") {
            return round;
        }
        assert_eq!(said, format!("round {}", round + 1), "merge of round {round}");
        assert!(!out.exists(), "the merge of an unfinished bake wrote {}", out.display());
    }
    unreachable!()
}

/// Emitters (the box's ceiling light), a sky, three bounces and their tail, world maps,
/// adaptive and guided sampling: every per-texel loop kiln has, and a ledger of many rounds.
const CORNELL: &[&str] = &["--texels-per-unit", "0.02", "--sky", "0.2,0.2,0.3", "--samples", "16", "--max-samples", "64"];
/// Baked and mixed lights (a layer of its own), an emitter, two exact bounces, world maps.
const ROOM: &[&str] = &["--texels-per-unit", "3", "--quality", "draft", "--bounces", "2"];

#[test]
fn sharded_bakes_merge_to_the_bytes_of_the_whole_bake() {
    let s = Scratch::new("shards", "bytes");
    let room = closed_room(&s.0, "room", 0.7, true);
    let cornell = asset("CornellBox/CornellBox.glb");
    for (input, args) in [(cornell, CORNELL), (room, ROOM)] {
        let whole = s.0.join("whole.glb");
        KilnRun::bake(&input, &whole).args(args).run_ok();
        let want = std::fs::read(&whole).unwrap();
        for n in [1, 2, 3] {
            let merged = s.out().join(format!("{}-{n}.glb", input.file_stem().unwrap().to_string_lossy()));
            let rounds = sharded(&input, &s.0, n, &merged, args);
            assert!(rounds > 2, "{}: {rounds} rounds: the bake's soft light takes more", input.display());
            let got = std::fs::read(&merged).unwrap();
            assert!(got == want, "{} in {n} shards ({rounds} rounds): {} bytes, the whole bake {}", input.display(), got.len(), want.len());
            eprintln!("{}: {n} shards, {rounds} rounds: the same {} bytes", input.display(), got.len());
        }
    }
}

#[test]
fn a_bake_of_one_round_merges_without_a_ledger() {
    let s = Scratch::new("shards", "one-round");
    let room = closed_room(&s.0, "room", 0.7, false);
    let args = ["--texels-per-unit", "3", "--bounces", "0"];
    let whole = s.0.join("whole.glb");
    KilnRun::bake(&room, &whole).args(args).run_ok();
    let parts: Vec<PathBuf> = (1..=2).map(|i| shard(&room, &s.0, i, 2, None, &args)).collect();
    let merged = s.out().join("merged.glb");
    ok(&["merge", st(&parts[1]), st(&parts[0]), "-o", st(&merged)]);
    assert!(std::fs::read(&merged).unwrap() == std::fs::read(&whole).unwrap(), "direct light only, shards given in reverse");
}

/// A refused command: status 1, one `kiln: error:` line holding `want`, nothing in `out/`.
fn refused(s: &Scratch, args: &[&str], want: &str) {
    let out = kiln_run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("kiln: bake:") && !l.starts_with("kiln: warning")).collect();
    assert!(!out.status.success(), "kiln {} succeeded", args.join(" "));
    assert!(
        lines.len() == 1 && lines[0].starts_with("kiln: error: ") && lines[0].contains(want),
        "kiln {}:\n{err}\nwanted {want:?}",
        args.join(" ")
    );
    let left: Vec<_> = std::fs::read_dir(s.out()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "kiln {} left {left:?}", args.join(" "));
}

#[test]
fn missing_duplicated_foreign_stale_and_damaged_shards_are_refused() {
    let s = Scratch::new("shards", "refused");
    let room = closed_room(&s.0, "room", 0.7, false);
    let other = closed_room(&s.0, "other", 0.5, false);
    // Two rounds: the direct light, then one bounce's rays (not adaptive: one pass).
    let args = ["--texels-per-unit", "2", "--samples", "8", "--target-error", "0", "--bounces", "1", "--no-world-maps"];
    let p: Vec<PathBuf> = (1..=3).map(|i| shard(&room, &s.0, i, 3, None, &args)).collect();
    let (p1, p2, p3) = (st(&p[0]), st(&p[1]), st(&p[2]));
    let out = s.out().join("out.glb");
    let o = st(&out);
    let ledger = s.0.join("ledger");
    let l = st(&ledger);

    refused(&s, &["merge", p1, p3, "--ledger", l, "-o", o], "shard 2/3 of round 1 is missing");
    let copy = s.0.join("copy.part");
    std::fs::copy(&p[0], &copy).unwrap();
    refused(&s, &["merge", p1, p2, st(&copy), p3, "--ledger", l, "-o", o], &format!("{p1} and {} are both shard 1/3", st(&copy)));
    let foreign = shard(&other, &s.out(), 2, 3, None, &args);
    let f = s.0.join("foreign.part");
    std::fs::rename(&foreign, &f).unwrap();
    refused(&s, &["merge", p1, st(&f), p3, "--ledger", l, "-o", o], &format!("{}: a shard of another bake", st(&f)));
    let seeded: Vec<&str> = args.iter().copied().chain(["--seed", "2"]).collect();
    let reseeded = s.0.join("seed.part");
    ok(&[&["bake", st(&room), "-o", st(&reseeded), "--shard", "2/3"], &seeded[..]].concat());
    refused(&s, &["merge", p1, st(&reseeded), p3, "--ledger", l, "-o", o], &format!("{}: a shard of another bake", st(&reseeded)));
    let halves = s.0.join("half.part");
    ok(&[&["bake", st(&room), "-o", st(&halves), "--shard", "2/2"], &args[..]].concat());
    refused(
        &s,
        &["merge", p1, st(&halves), p3, "--ledger", l, "-o", o],
        &format!("{}: shard 2/2 of a bake in 2 shards, but this bake has 3", st(&halves)),
    );
    assert!(!ledger.exists(), "a refused merge wrote the ledger");

    // Damaged files: cut short, a byte changed, not a shard at all, empty.
    let bytes = std::fs::read(&p[1]).unwrap();
    let bad = s.0.join("bad.part");
    for (what, b, want) in [
        ("cut", bytes[..bytes.len() / 2].to_vec(), "a damaged shard file"),
        ("flipped", [&bytes[..100], &[bytes[100] ^ 0x10], &bytes[101..]].concat(), "a damaged shard file (truncated or altered"),
        ("glb", std::fs::read(asset("CornellBox/CornellBox.glb")).unwrap(), "not a kiln shard file"),
        ("empty", Vec::new(), "not a kiln shard file"),
    ] {
        std::fs::write(&bad, b).unwrap();
        eprintln!("damaged: {what}");
        refused(&s, &["merge", p1, st(&bad), p3, "--ledger", l, "-o", o], &format!("{}: {want}", st(&bad)));
    }

    // The first round merges; a shard of it again, the ledger now at round 2, is stale.
    let merged = ok(&["merge", p1, p2, p3, "--ledger", l, "-o", o]);
    assert_eq!(String::from_utf8_lossy(&merged.stdout).trim(), "round 2");
    let ledger_bytes = std::fs::read(&ledger).unwrap();
    refused(&s, &["merge", p1, p2, p3, "--ledger", l, "-o", o], &format!("{p1}: a shard of round 1 but the ledger is at round 2"));
    assert!(std::fs::read(&ledger).unwrap() == ledger_bytes, "a refused merge changed the ledger");
    // The ledger of this bake is refused by a shard of another, or of another shard count.
    let o2 = st(&s.out().join("x.part")).to_string();
    refused(
        &s,
        &[&["bake", st(&other), "-o", &o2, "--shard", "1/3", "--ledger", l], &args[..]].concat(),
        &format!("{l}: the ledger of another bake"),
    );
    refused(
        &s,
        &[&["bake", st(&room), "-o", &o2, "--shard", "1/2", "--ledger", l], &args[..]].concat(),
        &format!("{l}: the ledger of a bake in 3 shards, not 2"),
    );
    std::fs::write(&bad, &ledger_bytes[..40]).unwrap();
    refused(&s, &[&["bake", st(&room), "-o", &o2, "--shard", "1/3", "--ledger", st(&bad)], &args[..]].concat(), "not a kiln ledger file");
    // Merging with another input than the shards baked.
    let round2 = s.0.join("round2");
    std::fs::create_dir_all(&round2).unwrap();
    let q: Vec<PathBuf> = (1..=3).map(|i| shard(&room, &round2, i, 3, Some(&ledger), &args)).collect();
    let (q1, q2, q3) = (st(&q[0]), st(&q[1]), st(&q[2]));
    refused(&s, &["merge", q1, q2, q3, "--ledger", l, "--input", st(&other), "-o", o], "not the input the shards baked");
    // Without a ledger, a bake of more than one round cannot go on.
    std::fs::write(&bad, &ledger_bytes).unwrap();
    refused(&s, &["merge", p1, p2, p3, "-o", o], "give --ledger FILE");
    // Bad --shard values, and --ledger without --shard (clap's own messages).
    for (bad_args, want) in [
        (vec!["--shard", "0/3"], "I/N"),
        (vec!["--shard", "4/3"], "I/N"),
        (vec!["--shard", "1/0"], "I/N"),
        (vec!["--shard", "x"], "I/N"),
        (vec!["--shard", "1/5000"], "I/N"),
        (vec!["--ledger", l], "--shard"),
    ] {
        let run = kiln_run(&[&["bake", st(&room), "-o", o], &bad_args[..]].concat());
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success() && err.contains(want), "{bad_args:?}: {err}");
        assert!(!out.exists());
    }
    // The bake finishes; its ledger has no round left to shard.
    let done = ok(&["merge", q1, q2, q3, "--ledger", l, "-o", o]);
    assert!(String::from_utf8_lossy(&done.stdout).starts_with("done"));
    std::fs::remove_file(&out).unwrap();
    refused(&s, &[&["bake", st(&room), "-o", &o2, "--shard", "1/3", "--ledger", l], &args[..]].concat(), "already holds every round");
}

/// The sum of a layer's linear texels over its pages, from `--dump`.
fn dumped_total(dir: &Path) -> f64 {
    let mut total = 0f64;
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("baked-page") {
            let pfm = kiln_scene::pfm::read(&path).unwrap();
            total += pfm.pixels.iter().map(|p| p.iter().map(|&c| c as f64).sum::<f64>()).sum::<f64>();
        }
    }
    total
}

#[test]
fn bounces_n_gathers_exactly_n_and_auto_adds_the_estimated_tail() {
    let s = Scratch::new("shards", "bounces");
    let room = closed_room(&s.0, "room", 0.6, false);
    let args = ["--texels-per-unit", "3", "--quality", "draft", "--no-world-maps"];
    let bake = |name: &str, extra: &[&str]| -> (Vec<u8>, f64, String) {
        let (out, dump) = (s.0.join(format!("{name}.glb")), s.0.join(name));
        let run = KilnRun::bake(&room, &out).args(args).args(extra).args(["--dump", st(&dump)]).run_ok();
        let summary = String::from_utf8_lossy(&run.stderr).lines().find(|l| l.starts_with("kiln: bounces:")).unwrap_or("").to_string();
        (std::fs::read(&out).unwrap(), dumped_total(&dump), summary)
    };
    let (default, _, default_says) = bake("default", &[]);
    let (auto, auto_total, auto_says) = bake("auto", &["--bounces", "auto"]);
    let (three, three_total, three_says) = bake("three", &["--bounces", "3"]);
    let (_, many_total, _) = bake("twelve", &["--bounces", "12"]);
    assert!(auto == default, "--bounces auto is the default");
    assert!(three != auto, "--bounces 3 is not auto");
    assert_eq!(three_says, "kiln: bounces: exactly 3 gathered, no tail");
    assert_eq!(auto_says, default_says);
    // auto: "3 gathered, plus the rest estimated as a series (X% of the baked light)".
    let share: f64 =
        auto_says.split('(').nth(1).and_then(|t| t.split('%').next()).and_then(|t| t.parse::<f64>().ok()).expect(&auto_says) / 100.0;
    // The same seed gathers the same first three bounces: auto lacks nothing but the tail.
    let tail = (auto_total - three_total) / auto_total;
    eprintln!("tail: {tail:.4} of the light by the dumps, {share:.4} by the summary; 3 bounces {three_total:.1}, auto {auto_total:.1}, 12 {many_total:.1}");
    assert!(share > 0.05, "a closed room of albedo 0.6 keeps much light past 3 bounces: tail {share}");
    assert!((tail - share).abs() < 0.1 * share, "3 exact bounces lack {tail:.4} of auto's light, the summary's tail is {share:.4}");
    // The tail estimates the bounces not gathered: 12 gathered bounces hold about as much.
    assert!(three_total < 0.95 * many_total, "3 bounces {three_total}, 12 bounces {many_total}");
    assert!((auto_total - many_total).abs() < 0.03 * many_total, "auto {auto_total} against 12 gathered bounces {many_total}");
}

/// tools/ray/kiln_ray.py on a local Ray cluster (2 CPUs, 2 shards, one task failing once on
/// purpose and retried): the whole bake's bytes. The venv comes from tools/test.sh
/// (tools/ray/setup.sh).
#[test]
fn ray_runs_the_shards_on_a_local_cluster_to_the_same_bytes() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let python = repo.join("tools/ray/.venv/bin/python");
    assert!(python.exists(), "{} is missing: run tools/ray/setup.sh (tools/test.sh does)", python.display());
    let s = Scratch::new("shards", "ray");
    let room = closed_room(&s.0, "room", 0.7, true);
    let args = ["--texels-per-unit", "2", "--quality", "draft", "--bounces", "1", "--target-error", "0"];
    let whole = s.0.join("whole.glb");
    KilnRun::bake(&room, &whole).args(args).run_ok();
    let out = s.out().join("ray.glb");
    let marker = s.0.join("failed-once");
    let started = std::time::Instant::now();
    let run = std::process::Command::new(&python)
        .arg(repo.join("tools/ray/kiln_ray.py"))
        .args([st(&room), "-o", st(&out), "--shards", "2", "--workers", "2", "--kiln", env!("CARGO_BIN_EXE_kiln"), "--"])
        .args(args)
        .env("KILN_RAY_FAIL_ONCE", &marker)
        .env("RAY_USAGE_STATS_ENABLED", "0")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "kiln_ray.py failed:\n{err}");
    eprintln!(
        "kiln_ray.py took {:.1} s:\n{}",
        started.elapsed().as_secs_f64(),
        err.lines().filter(|l| l.starts_with("kiln_ray")).collect::<Vec<_>>().join("\n")
    );
    assert!(marker.exists(), "the failing task did not run");
    assert!(std::fs::read(&out).unwrap() == std::fs::read(&whole).unwrap(), "Ray's bake differs from the whole bake");
}

/// Direction pages (`--directional on`: the room has no normal map) come from the direct
/// light's loop, whose records then hold each texel's irradiance vector: the sharded bake
/// still merges to the whole bake's bytes, direction pages included.
#[test]
fn sharded_directional_bakes_merge_to_the_bytes_of_the_whole_bake() {
    let s = Scratch::new("shards", "directional");
    let room = closed_room(&s.0, "room", 0.7, true);
    let args: Vec<&str> = [ROOM, &["--directional", "on"]].concat();
    let whole = s.0.join("whole.glb");
    KilnRun::bake(&room, &whole).args(&args).run_ok();
    let want = std::fs::read(&whole).unwrap();
    let scene = kiln_scene::load(&whole, &Default::default()).unwrap();
    assert!(!scene.baked.as_ref().unwrap().directional.is_empty(), "the whole bake has no direction pages");
    for n in [2, 3] {
        let merged = s.out().join(format!("room-{n}.glb"));
        let rounds = sharded(&room, &s.0, n, &merged, &args);
        assert!(std::fs::read(&merged).unwrap() == want, "{n} shards ({rounds} rounds) differ from the whole bake");
    }
}

#[test]
fn sharded_bakes_with_reflection_probes_merge_to_the_bytes_of_the_whole_bake() {
    let s = Scratch::new("shards", "reflections");
    let room = closed_room(&s.0, "room", 0.7, true);
    let args: Vec<&str> = [ROOM, &["--reflection-probes", "on", "--reflection-size", "16"]].concat();
    let whole = s.0.join("whole.glb");
    KilnRun::bake(&room, &whole).args(&args).run_ok();
    let want = std::fs::read(&whole).unwrap();
    let scene = kiln_scene::load(&whole, &Default::default()).unwrap();
    assert!(!scene.baked.as_ref().unwrap().reflection_probes.is_empty(), "the whole bake has no reflection probes");
    for n in [2, 3] {
        let merged = s.out().join(format!("room-{n}.glb"));
        let rounds = sharded(&room, &s.0, n, &merged, &args);
        assert!(std::fs::read(&merged).unwrap() == want, "{n} shards ({rounds} rounds) differ from the whole bake");
    }
}
