//! The command blocks of README.md and docs/*.md marked runnable (docs/writing-docs.md): each
//! file's blocks run in order with `sh -e` in a fresh folder of their own, as a reader in the
//! repository's root runs them (`assets/` is there), with `kiln` the binary under test. A
//! block that fails fails the test with its text and its output.

use crate::common::scratch;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The line that marks the ```sh block right after it as runnable.
const MARKER: &str = "<!-- kiln-test: run -->";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// The docs a reader follows: README.md and docs/*.md, by name.
fn docs() -> Vec<PathBuf> {
    let mut files = vec![repo().join("README.md")];
    let mut pages: Vec<PathBuf> = std::fs::read_dir(repo().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    pages.sort();
    files.extend(pages);
    files
}

/// The runnable blocks of `text`, each with the line its fence opens on; an error for a
/// marker not followed by a ```sh fence (a marker that would run nothing).
fn runnable_blocks(text: &str) -> Result<Vec<(usize, String)>, String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut blocks = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if line.trim() != MARKER {
            continue;
        }
        if lines.get(i + 1).map(|l| l.trim()) != Some("```sh") {
            return Err(format!("line {}: {MARKER} is not followed by a ```sh fence", i + 1));
        }
        let body: Vec<&str> = lines[i + 2..].iter().take_while(|l| l.trim() != "```").copied().collect();
        if i + 2 + body.len() >= lines.len() {
            return Err(format!("line {}: the block is never closed", i + 2));
        }
        blocks.push((i + 2, body.join("\n")));
    }
    Ok(blocks)
}

#[test]
fn a_marker_must_open_a_closed_sh_block() {
    assert_eq!(runnable_blocks("a\n<!-- kiln-test: run -->\n```sh\nkiln info x\n```\n").unwrap(), vec![(3, "kiln info x".to_string())]);
    assert!(runnable_blocks("<!-- kiln-test: run -->\n```\nkiln info x\n```\n").is_err(), "a block that is not sh");
    assert!(runnable_blocks("<!-- kiln-test: run -->\n\n```sh\nx\n```\n").is_err(), "a gap between marker and fence");
    assert!(runnable_blocks("<!-- kiln-test: run -->\n```sh\nkiln info x\n").is_err(), "an unclosed block");
}

#[test]
fn every_runnable_command_block_in_the_docs_runs() {
    // `kiln` on PATH is the binary under test.
    let bin = scratch("doc-blocks-bin");
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_kiln"), bin.join("kiln")).unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let mut ran = Vec::new();
    for file in docs() {
        let name = file.strip_prefix(repo()).unwrap().display().to_string();
        let blocks = runnable_blocks(&std::fs::read_to_string(&file).unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"));
        if blocks.is_empty() {
            continue;
        }
        let dir = scratch(&format!("doc-blocks-{}", name.replace(['/', '.'], "-")));
        std::os::unix::fs::symlink(repo().join("assets"), dir.join("assets")).unwrap();
        for (line, block) in blocks {
            let started = std::time::Instant::now();
            let out = Command::new("sh").args(["-e", "-c", &block]).current_dir(&dir).env("PATH", &path).output().expect("sh runs");
            assert!(
                out.status.success(),
                "{name}:{line}: the block failed:\n{block}\n--- stdout:\n{}\n--- stderr:\n{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            ran.push(format!("{name}:{line} {:.1} s", started.elapsed().as_secs_f64()));
        }
    }
    eprintln!("ran {} doc blocks: {}", ran.len(), ran.join(", "));
    // The README and the Blender guide carry runnable blocks: a test that found none would
    // prove nothing.
    for page in ["README.md", "docs/blender.md"] {
        assert!(ran.iter().any(|r| r.starts_with(&format!("{page}:"))), "{page} has no runnable block");
    }
}
