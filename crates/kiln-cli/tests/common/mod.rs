//! Shared helpers for the CLI integration tests: run `kiln`, find the shared test assets.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn kiln() -> Command {
    Command::new(env!("CARGO_BIN_EXE_kiln"))
}

/// The shared test assets beside the checkout, or `None` (tests then skip with a message).
pub fn assets() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets/models");
    if dir.is_dir() {
        Some(dir.canonicalize().unwrap())
    } else {
        eprintln!("skipping: {} is absent", dir.display());
        None
    }
}

/// A fresh, empty folder for one test's files.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kiln-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs kiln with `args` and the extra environment; panics with stderr if it fails.
pub fn run_ok(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = kiln();
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("kiln runs");
    assert!(
        out.status.success(),
        "kiln {} failed:\n{}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The three GL configurations every GPU test runs under: as queried, an honest ES 2.0
/// context, and the GLES2 minimums forced.
pub const GL_CONFIGS: &[(&str, &[(&str, &str)])] = &[
    ("default", &[]),
    ("es2.0", &[("MESA_GLES_VERSION_OVERRIDE", "2.0")]),
    ("minimums", &[("KILN_GLES2_MINIMUMS", "1"), ("MESA_GLES_VERSION_OVERRIDE", "2.0")]),
];
