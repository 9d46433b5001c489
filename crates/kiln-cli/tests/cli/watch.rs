//! `kiln bake --watch`, the preview loop, through the real binary: it bakes at once, bakes
//! again when the input changes (a new output appears, written whole), says a file that
//! breaks mid-watch is broken in one line and goes on watching, and stops cleanly at Ctrl-C.

use crate::common::{kiln, scratch, spawn_streaming, Streaming};
use kiln_testkit::asset;
use std::path::Path;
use std::process::Child;
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

/// The longest a step may take: a small bake on a loaded 2-core machine, plus the poll.
const STEP: Duration = Duration::from_secs(120);

/// Waits for the next stderr line that contains `want`, failing on a timeout or on a line
/// that contains `never`; returns the line.
fn wait_for(child: &mut Child, lines: &Receiver<String>, want: &str, never: &str) -> String {
    let started = Instant::now();
    loop {
        let left = STEP.saturating_sub(started.elapsed());
        match lines.recv_timeout(left) {
            Ok(line) if line.contains(never) => {
                let _ = child.kill();
                panic!("while waiting for {want:?}: {line}");
            }
            Ok(line) if line.contains(want) => return line,
            Ok(_) => {}
            Err(e) => {
                let _ = child.kill();
                panic!("no line with {want:?} within {STEP:?}: {e}");
            }
        }
    }
}

/// Replaces `path`'s content the way an editor does: a new file renamed over it.
fn save(path: &Path, bytes: &[u8]) {
    let tmp = path.with_extension("saving");
    std::fs::write(&tmp, bytes).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

#[test]
fn a_watch_rebakes_on_change_survives_a_broken_file_and_stops_at_ctrl_c() {
    let dir = scratch("bake-watch");
    let input = dir.join("scene.glb");
    let output = dir.join("out.glb");
    let lamp = std::fs::read(asset("BlenderScenes/LampTable.glb")).unwrap();
    let workshop = std::fs::read(asset("BlenderScenes/Workshop.glb")).unwrap();
    std::fs::write(&input, &lamp).unwrap();
    let mut command = kiln();
    command.args(["bake", input.to_str().unwrap(), "-o", output.to_str().unwrap(), "--watch"]).args([
        "--texels-per-unit",
        "4",
        "--samples",
        "8",
        "--area-samples",
        "4",
        "--no-world-maps",
        "--threads",
        "2",
    ]);
    let Streaming { mut child, lines, all: reader } = spawn_streaming(command);

    // The first bake, at once, at draft quality (the watch's default).
    let first = wait_for(&mut child, &lines, "kiln: watch: baked ", "error");
    assert!(first.ends_with(output.to_str().unwrap()), "one line naming what it wrote: {first}");
    let lamp_baked = std::fs::read(&output).unwrap();
    assert!(kiln_scene::load(&output, &Default::default()).unwrap().baked.is_some(), "a baked file");

    // Another scene saved over the input: a new bake of it replaces the output.
    save(&input, &workshop);
    wait_for(&mut child, &lines, "kiln: watch: baked ", "error");
    let workshop_baked = std::fs::read(&output).unwrap();
    assert_ne!(workshop_baked, lamp_baked, "the output is the new scene's bake");
    let (baked, source) = (kiln_scene::load(&output, &Default::default()).unwrap(), kiln_scene::load(&input, &Default::default()).unwrap());
    assert!(baked.baked.is_some() && (baked.bounds().max - source.bounds().max).abs().max_element() < 1e-4, "Workshop, baked");

    // A half-written file: one error line naming it, the last good output left alone, and the
    // watch goes on.
    save(&input, &workshop[..workshop.len() / 2]);
    let error = wait_for(&mut child, &lines, "kiln: error: ", "kiln: watch: baked ");
    assert!(error.contains("scene.glb") && error.contains("watching for the next change"), "{error}");
    assert!(child.try_wait().unwrap().is_none(), "the watch ended at a broken file");
    assert_eq!(std::fs::read(&output).unwrap(), workshop_baked, "a failed bake wrote nothing");

    // Fixed again: baked again, to the same bytes as before (same input, same settings).
    save(&input, &lamp);
    wait_for(&mut child, &lines, "kiln: watch: baked ", "error");
    assert_eq!(std::fs::read(&output).unwrap(), lamp_baked, "the same input bakes to the same bytes");

    // Ctrl-C: a clean stop, with success and a last line.
    let status = std::process::Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let signalled = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(signalled.elapsed() < Duration::from_secs(20), "the watch did not stop within 20 s of Ctrl-C");
        std::thread::sleep(Duration::from_millis(20));
    };
    let err = reader.join().unwrap();
    assert!(status.success(), "Ctrl-C ends a watch cleanly: {status}\n{err}");
    assert!(err.trim_end().ends_with("kiln: watch: stopped"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(left.iter().all(|n| !n.ends_with(".tmp")), "no temporary file left: {left:?}");
    eprintln!("{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
