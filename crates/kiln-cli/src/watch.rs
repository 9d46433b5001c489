//! `kiln bake --watch`: the preview loop. Bakes once, then again each time the input file
//! changes, until Ctrl-C; each result is written whole (temporary file, then rename), so a
//! viewer that reads the output never sees half a file, and each bake is summed up in one
//! line. A file that cannot be read or baked gets its one-line error and the watch goes on.
//!
//! The input is polled (its modification time, size and, on Unix, inode, every
//! [`POLL`]) rather than watched through inotify (the `notify` crate): one file's metadata
//! four times a second costs nothing beside a bake, a poll by path sees editors that save by
//! writing a new file and renaming it over the old (an inotify watch on the file would follow
//! the old inode away), and it works the same on network and container mounts, where change
//! events often never come.

use crate::bake::{interrupted, BakeArgs};
use crate::{output, say};
use kiln_anim::{AssemblyError, AssemblyWarning, SceneAssembly};
use kiln_bake::Progress;
use std::collections::HashSet;
use std::path::Path;
use std::time::{Duration, Instant, SystemTime};

/// How often the input is looked at.
const POLL: Duration = Duration::from_millis(250);

/// What identifies a version of the input: its modification time, size and file (inode);
/// `None` while it cannot be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Stamp(Option<(SystemTime, u64, u64)>);

impl Stamp {
    fn of(path: &Path) -> Stamp {
        Stamp(std::fs::metadata(path).ok().map(|m| (m.modified().unwrap_or(SystemTime::UNIX_EPOCH), m.len(), inode(&m))))
    }
}

#[cfg(unix)]
fn inode(m: &std::fs::Metadata) -> u64 {
    std::os::unix::fs::MetadataExt::ino(m)
}

#[cfg(not(unix))]
fn inode(_: &std::fs::Metadata) -> u64 {
    0
}

/// The watch's progress: no bar or stage lines (a line per bake is the watch's own), and a
/// bake stops at Ctrl-C.
struct Quiet;

impl Progress for Quiet {
    fn stage(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn cancelled(&self) -> bool {
        interrupted()
    }
}

/// `kiln bake IN -o OUT --watch`: bakes IN into OUT now and after every change, until Ctrl-C
/// (which ends the watch with success). Fails only when the watch cannot start.
pub fn run(a: &BakeArgs) -> anyhow::Result<()> {
    let options = a.options()?;
    output::check_output_folder(&a.output)?;
    crate::bake::start(a);
    say::info!(
        "kiln: watch: baking {} into {} at --quality {} whenever it changes; Ctrl-C stops",
        a.input.display(),
        a.output.display(),
        a.quality_name()
    );
    let mut seen = Stamp::of(&a.input);
    let mut said = HashSet::new();
    bake_once(a, &options, &mut said);
    loop {
        // A change counts once the file has held still for a poll, so a bake does not read a
        // file its writer is still writing (a half-written one would only cost an error line
        // and another bake).
        let now = Stamp::of(&a.input);
        if now != seen {
            if !sleep(POLL) {
                break;
            }
            if Stamp::of(&a.input) != now {
                continue;
            }
            seen = now;
            bake_once(a, &options, &mut said);
        }
        if interrupted() || !sleep(POLL) {
            break;
        }
    }
    say::info!("kiln: watch: stopped");
    Ok(())
}

/// Sleeps `d` in short steps; false when Ctrl-C came meanwhile.
fn sleep(d: Duration) -> bool {
    let end = Instant::now() + d;
    while Instant::now() < end {
        if interrupted() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(25).min(end - Instant::now()));
    }
    !interrupted()
}

/// One bake of the watch, summed up in one line: what it wrote, or why it could not.
fn bake_once(a: &BakeArgs, options: &kiln_bake::BakeOptions, said: &mut HashSet<String>) {
    let started = Instant::now();
    match bake_to_file(a, options, said) {
        Ok(stats) => say::info!(
            "kiln: watch: baked {} texels on {} page(s) in {:.2} s; wrote {}",
            stats.texels,
            stats.pages,
            started.elapsed().as_secs_f64(),
            a.output.display()
        ),
        Err(_) if interrupted() => {}
        Err(e) => {
            let mut chain: Vec<String> = e.chain().map(|c| c.to_string().replace(['\n', '\r'], " ").trim().to_string()).collect();
            chain.dedup();
            eprintln!("kiln: error: {}; watching for the next change", chain.join(": "));
        }
    }
}

/// Reads the input (saying each import warning once per watch, not once per bake), bakes it
/// and writes the result.
fn bake_to_file(a: &BakeArgs, options: &kiln_bake::BakeOptions, said: &mut HashSet<String>) -> anyhow::Result<kiln_bake::BakeStats> {
    let mut warn = |w: AssemblyWarning| {
        let line = crate::render::warning_line(&w, &[]);
        if said.insert(line.clone()) {
            eprintln!("{line}");
        }
    };
    let scene = match SceneAssembly::new(&a.input).import_options(a.files.import_options()).build(&mut warn) {
        Ok(posed) => posed.scene,
        Err(AssemblyError::Import(e)) => return Err(e.into()),
        Err(e) => return Err(e.into()),
    };
    let baked = kiln_bake::bake(&scene, options, &Quiet).map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))?;
    let bytes = kiln_bake::output::write_baked_glb_as(&a.input, &baked.output, &a.files.import_options(), a.lightmap_format.format())
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))?;
    output::write_gltf(&a.output, &bytes)?;
    Ok(baked.stats)
}
