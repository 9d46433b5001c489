//! Replays, on stable Rust, what the fuzzers found: every file under fuzz/artifacts/<target>/
//! (libFuzzer's crash, timeout and out-of-memory files, minimized) and under
//! crates/kiln-cli/tests/fuzz_regressions/<target>/, plus the small seed corpora in
//! fuzz/seeds/<target>/, through the very function the fuzz target runs (fuzz/harness.rs).
//! The bake and frame targets replay the import target's seeds as well.
//! Refusing a file is fine; panicking, or taking long, is not.

include!("../../../../fuzz/harness.rs");

use std::time::{Duration, Instant};

/// Each input must be handled in well under this (the fuzz targets bound their work).
const PER_INPUT: Duration = Duration::from_secs(20);

/// Every regular file under `dir`, recursively, sorted.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.is_file() && !p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.')) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Runs `run` on every input of `target`; returns how many there were and how many `run`
/// returned true for.
fn replay(target: &str, run: fn(&[u8]) -> bool) -> (usize, usize) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dirs = [
        root.join("fuzz/artifacts").join(target),
        root.join("crates/kiln-cli/tests/fuzz_regressions").join(target),
        root.join("fuzz/seeds").join(target),
    ];
    let (mut n, mut yes) = (0, 0);
    for file in dirs.iter().flat_map(|d| files_under(d)) {
        let bytes = std::fs::read(&file).unwrap();
        let start = Instant::now();
        let caught = std::panic::catch_unwind(|| run(&bytes));
        let took = start.elapsed();
        let Ok(ok) = caught else { panic!("{}: the {target} harness panicked on it", file.display()) };
        yes += usize::from(ok);
        assert!(took < PER_INPUT, "{}: the {target} harness took {took:?}", file.display());
        n += 1;
    }
    eprintln!("{target}: {n} inputs replayed, {yes} went through");
    (n, yes)
}

#[test]
fn import_inputs_replay() {
    let (n, imported) = replay("import", |b| import(b).is_some());
    assert!(n > 0 && imported > 0, "the import target's seeds do not import");
}

#[test]
fn baked_inputs_replay() {
    assert!(
        replay("baked", |b| {
            baked(b);
            true
        })
        .0 > 0,
        "no seeds for the baked target"
    );
}

#[test]
fn bake_inputs_replay() {
    // The bake target shares the import target's seeds.
    replay("bake", bake);
    let (_, baked) = replay("import", bake);
    assert!(baked > 0, "the bake target bakes none of the import target's seeds");
}

#[test]
fn frame_inputs_replay() {
    // The frame target shares the import target's seeds too.
    replay("frame", frame);
    let (n, framed) = replay("import", frame);
    assert!(framed * 2 > n, "the frame target gets through only {framed} of the import target's {n} seeds");
}

/// The hostile corpus's self-contained files (GLB, or JSON with data: URIs) through the
/// import and frame harnesses, in process: what the CLI test runs through the binary, here
/// through the CPU side of a frame as well.
#[test]
fn hostile_corpus_through_the_frame_harness() {
    let cases = kiln_testkit::hostile::corpus();
    let (mut n, mut framed) = (0, 0);
    for case in &cases {
        let Some((_, bytes)) = case.files.iter().find(|(name, _)| *name == case.main) else { continue };
        let start = Instant::now();
        let caught = std::panic::catch_unwind(|| frame(bytes));
        let Ok(ok) = caught else { panic!("{}: the frame harness panicked on it", case.name) };
        assert!(start.elapsed() < PER_INPUT, "{}: the frame harness took {:?}", case.name, start.elapsed());
        if ok && matches!(case.expect, kiln_testkit::hostile::Expect::Reject(_)) {
            // Files that need their folder (external buffers) cannot load from bytes alone;
            // a self-contained must-reject file must not get through.
            panic!("{}: a must-reject file went through the import harness", case.name);
        }
        framed += usize::from(ok);
        n += 1;
    }
    eprintln!("hostile corpus: {n} files through the frame harness, {framed} framed");
    assert!(framed > 100, "only {framed} of {n} corpus files got through the frame harness");
}
