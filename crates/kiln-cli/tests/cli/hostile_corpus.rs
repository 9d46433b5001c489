//! The hostile corpus (`kiln_testkit::hostile`, a few hundred generated files) through the CLI:
//! `kiln info`, `kiln render` (16x12, with `KILN_GL_DEBUG=1`) and `kiln bake` (a tiny budget)
//! on every file, each with a timeout. A run fails the test when it
//!
//! * panics or dies of a signal (exit 101, no exit code, "panicked" in stderr),
//! * runs past [`TIMEOUT`],
//! * accepts a must-reject file, or refuses one without the expected cause,
//! * refuses with anything but one `kiln: error: <file>: ...` line (other lines must be
//!   kiln's own `kiln: ...` notes),
//! * leaves a file in its output folder after refusing, or anything beside its output after
//!   succeeding (the temporary file of the temp+rename), or writes an output that is not a
//!   whole PNG / GLB,
//! * puts the bytes of the secret files beside the corpus ([`SECRET_MARKER`]) in any output.
//!
//! `KILN_HOSTILE_KEEP=DIR` writes the corpus to DIR and keeps it (to look at a case, or to seed
//! a fuzzer); `KILN_HOSTILE_ONLY=substring` runs only the cases whose name holds it.

use kiln_testkit::hostile::{contains, corpus, write_corpus, Case, Expect, SECRET_MARKER};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const KILN: &str = env!("CARGO_BIN_EXE_kiln");
/// No run of a tiny scene, accepted or refused, may take longer (debug build, 2 busy cores).
const TIMEOUT: Duration = Duration::from_secs(40);
/// Address-space cap (KiB) for every run: a hostile file must not make kiln allocate more.
/// (llvmpipe's threads reserve address space per core: render runs with LP_NUM_THREADS=2.)
const MEMORY_CAP_KIB: u64 = 8 << 20;

#[derive(Clone, Copy, PartialEq, Debug)]
enum Cmd {
    Info,
    Render,
    Bake,
}

struct Ran {
    out: Output,
    took: Duration,
    timed_out: bool,
}

/// Runs kiln with a memory cap and a timeout (killed past it).
fn run(args: &[&std::ffi::OsStr], env: &[(&str, &str)]) -> Ran {
    let mut cmd = Command::new("sh");
    cmd.arg("-c").arg(format!("ulimit -v {MEMORY_CAP_KIB} 2>/dev/null; exec \"$0\" \"$@\"")).arg(KILN).args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).stdin(Stdio::null());
    let start = Instant::now();
    let mut child = cmd.spawn().expect("cannot run kiln");
    // Read the pipes on threads so a chatty child cannot block on a full pipe.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let ro = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut so, &mut v).ok();
        v
    });
    let re = std::thread::spawn(move || {
        let mut v = Vec::new();
        std::io::Read::read_to_end(&mut se, &mut v).ok();
        v
    });
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > TIMEOUT {
            timed_out = true;
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let out = Output { status, stdout: ro.join().unwrap(), stderr: re.join().unwrap() };
    Ran { out, took: start.elapsed(), timed_out }
}

fn files_in(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir).map(|r| r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect()).unwrap_or_default()
}

/// What one command did with one case.
#[derive(Default)]
struct Tally {
    accepted: usize,
    refused: usize,
}

/// Checks one run; returns the problems found (empty: fine) and whether kiln accepted.
fn check(case: &Case, cmd: Cmd, input: &Path, out_dir: &Path, output: Option<&Path>, ran: &Ran) -> (Vec<String>, bool) {
    let mut problems = Vec::new();
    let err = String::from_utf8_lossy(&ran.out.stderr);
    let what = format!("{} [{cmd:?}]", case.name);
    let shown = || format!("stderr:\n{}", err.lines().take(8).collect::<Vec<_>>().join("\n"));
    if ran.timed_out {
        problems.push(format!("{what}: still running after {TIMEOUT:?} (a hang); {}", shown()));
        return (problems, false);
    }
    let code = ran.out.status.code();
    if code.is_none() || code == Some(101) || err.contains("panicked") || err.contains("RUST_BACKTRACE") {
        problems.push(format!("{what}: crashed ({:?}); {}", ran.out.status, shown()));
        return (problems, false);
    }
    for name in [String::from_utf8_lossy(&ran.out.stdout).as_ref(), err.as_ref()] {
        if contains(name.as_bytes(), SECRET_MARKER) {
            problems.push(format!("{what}: the secret's bytes appear in kiln's output"));
        }
    }
    let accepted = code == Some(0);
    let left = files_in(out_dir);
    if case.expect == Expect::Accept && !accepted && cmd != Cmd::Bake {
        problems.push(format!("{what}: a valid file was refused; {}", shown()));
    }
    if accepted {
        if let Expect::Reject(why) = &case.expect {
            problems.push(format!("{what}: a must-reject file was accepted (expected an error about {why:?}); {}", shown()));
        }
        if let Some(output) = output {
            let name = output.file_name().unwrap().to_string_lossy().into_owned();
            if left != [name.clone()] {
                problems.push(format!("{what}: after success the output folder holds {left:?}, not just {name}"));
            }
            let bytes = std::fs::read(output).unwrap_or_default();
            let whole = match cmd {
                Cmd::Render => bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.ends_with(&[0xAE, 0x42, 0x60, 0x82]),
                _ => {
                    bytes.starts_with(b"glTF")
                        && bytes.len() >= 12
                        && u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize == bytes.len()
                }
            };
            if !whole {
                problems.push(format!("{what}: the output {} is not a whole file ({} bytes)", output.display(), bytes.len()));
            }
            if contains(&bytes, SECRET_MARKER) {
                problems.push(format!("{what}: the output holds the secret file's bytes (read outside the asset's folder)"));
            }
        }
        // Warnings are fine; an error line on success is not.
        if err.lines().any(|l| l.starts_with("kiln: error")) {
            problems.push(format!("{what}: exit 0 with an error line; {}", shown()));
        }
    } else {
        if code != Some(1) {
            problems.push(format!("{what}: refused with exit status {code:?}, not 1; {}", shown()));
        }
        let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("kiln: error:")).collect();
        let unexplained: Vec<&str> = err.lines().filter(|l| !l.starts_with("kiln: ")).collect();
        if errors.len() != 1 || !unexplained.is_empty() {
            problems.push(format!("{what}: the refusal is not one `kiln: error:` line; {}", shown()));
        } else {
            let line = errors[0];
            let named = line.contains(&input.display().to_string());
            if !named {
                problems.push(format!("{what}: the error line does not name the file {}: {line}", input.display()));
            }
            if let Expect::Reject(why) = &case.expect {
                if !line.contains(why) {
                    problems.push(format!("{what}: the error line does not say {why:?}: {line}"));
                }
            }
            if line.len() > 600 {
                problems.push(format!("{what}: the error line is {} characters long", line.len()));
            }
        }
        if !left.is_empty() {
            problems.push(format!("{what}: refused, but left {left:?} in the output folder"));
        }
    }
    (problems, accepted)
}

fn run_case(case: &Case, dir: &Path, out_root: &Path, tallies: &Mutex<[Tally; 3]>) -> Vec<String> {
    let input = dir.join(&case.main);
    let mut problems = Vec::new();
    for (i, cmd) in [Cmd::Info, Cmd::Render, Cmd::Bake].into_iter().enumerate() {
        let out_dir = out_root.join(format!("{}-{cmd:?}", case.name));
        std::fs::create_dir_all(&out_dir).unwrap();
        let (ran, output) = match cmd {
            Cmd::Info => (run(&["info".as_ref(), input.as_os_str()], &[]), None),
            Cmd::Render => {
                let png = out_dir.join("out.png");
                let args: Vec<&std::ffi::OsStr> =
                    vec!["render".as_ref(), input.as_os_str(), "-o".as_ref(), png.as_os_str(), "--size".as_ref(), "16x12".as_ref()];
                (run(&args, &[("KILN_GL_DEBUG", "1"), ("LP_NUM_THREADS", "2")]), Some(png))
            }
            Cmd::Bake => {
                let glb = out_dir.join("out.glb");
                let tpu = case.texels_per_unit.to_string();
                let args: Vec<&std::ffi::OsStr> = [
                    "bake".as_ref(),
                    input.as_os_str(),
                    "-o".as_ref(),
                    glb.as_os_str(),
                    "--texels-per-unit".as_ref(),
                    tpu.as_ref(),
                    "--max-texels".as_ref(),
                    "40000".as_ref(),
                ]
                .into_iter()
                .chain(
                    ["--samples", "2", "--bounces", "1", "--area-samples", "1", "--supersample", "1", "--threads", "1"]
                        .iter()
                        .map(std::ffi::OsStr::new),
                )
                .collect();
                (run(&args, &[]), Some(glb))
            }
        };
        let (mut p, accepted) = check(case, cmd, &input, &out_dir, output.as_deref(), &ran);
        if ran.took > Duration::from_secs(15) {
            eprintln!("slow: {} [{cmd:?}] {:.1?}", case.name, ran.took);
        }
        {
            let mut t = tallies.lock().unwrap();
            if accepted {
                t[i].accepted += 1;
            } else {
                t[i].refused += 1;
            }
        }
        problems.append(&mut p);
        let _ = std::fs::remove_dir_all(&out_dir);
    }
    problems
}

#[test]
fn hostile_corpus_through_info_render_and_bake() {
    let start = Instant::now();
    let mut cases = corpus();
    if let Ok(only) = std::env::var("KILN_HOSTILE_ONLY") {
        cases.retain(|c| c.name.contains(&only));
    }
    let keep = std::env::var_os("KILN_HOSTILE_KEEP").map(PathBuf::from);
    let root = keep.clone().unwrap_or_else(|| std::env::temp_dir().join(format!("kiln-hostile-{}", std::process::id())));
    let dirs = write_corpus(&root, &cases).expect("cannot write the corpus");
    let out_root = root.join("out");
    std::fs::create_dir_all(&out_root).unwrap();

    let next = AtomicUsize::new(0);
    let problems = Mutex::new(Vec::new());
    let tallies = Mutex::new([Tally::default(), Tally::default(), Tally::default()]);
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get()).clamp(2, 4);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = cases.get(i) else { break };
                let mut p = run_case(case, &dirs[i], &out_root, &tallies);
                problems.lock().unwrap().append(&mut p);
            });
        }
    });
    let problems = problems.into_inner().unwrap();
    let t = tallies.into_inner().unwrap();
    let rejects = cases.iter().filter(|c| matches!(c.expect, Expect::Reject(_))).count();
    eprintln!(
        "hostile corpus: {} files ({rejects} must-reject) in {:.1?} on {workers} workers; accepted/refused: info {}/{}, render {}/{}, bake {}/{}",
        cases.len(),
        start.elapsed(),
        t[0].accepted,
        t[0].refused,
        t[1].accepted,
        t[1].refused,
        t[2].accepted,
        t[2].refused
    );
    if problems.is_empty() && keep.is_none() {
        let _ = std::fs::remove_dir_all(&root);
    }
    assert!(
        problems.is_empty(),
        "{} problems in the hostile corpus (files kept in {}):\n{}",
        problems.len(),
        root.display(),
        problems.join("\n")
    );
}
