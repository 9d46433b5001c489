//! The command line as a newcomer reads it: every `--help` fits 100 columns, names every flag
//! with a sentence, groups flags under headings and shows examples; the words users know
//! (`--margin`, `-j`, `-o`) are accepted; a value out of range is refused naming the range; and
//! what kiln says names values as the command line spells them.

use crate::common::*;
use kiln_testkit::GltfBuilder;

const COMMANDS: [&str; 7] = ["bake", "render", "view", "web", "demo", "info", "bench"];

/// The widest help line allowed, whatever the terminal.
const WIDTH: usize = 100;

/// `kiln ARGS` on a terminal wider than [`WIDTH`] (help must cap itself), stdout as text.
fn help(args: &[&str]) -> String {
    let out = kiln().args(args).env("COLUMNS", "240").output().unwrap();
    assert!(out.status.success(), "kiln {}: {}\n{}", args.join(" "), out.status, String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// A flag's first line in long help: `  -o, --output <FILE>` or `      --size <WxH>`.
fn is_flag_line(line: &str) -> bool {
    let t = line.trim_start();
    let indent = line.len() - t.len();
    (indent == 2 || indent == 6) && (t.starts_with("--") || (t.starts_with('-') && t.as_bytes().get(2) == Some(&b',')))
}

#[test]
fn every_help_fits_100_columns_and_gives_every_flag_a_sentence() {
    let mut problems = Vec::new();
    let mut pages: Vec<(String, String)> = vec![("kiln --help".into(), help(&["--help"])), ("kiln -h".into(), help(&["-h"]))];
    for c in COMMANDS {
        pages.push((format!("kiln {c} --help"), help(&[c, "--help"])));
        pages.push((format!("kiln {c} -h"), help(&[c, "-h"])));
    }
    for (page, text) in &pages {
        for (n, line) in text.lines().enumerate() {
            if line.chars().count() > WIDTH {
                problems.push(format!("{page}, line {}: {} columns: {line}", n + 1, line.chars().count()));
            }
        }
        if !page.ends_with("--help") {
            continue;
        }
        // A flag's sentence follows it on its line, two spaces on (short lists), or on the
        // lines after it, indented further (long help).
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            if !is_flag_line(line) {
                continue;
            }
            let next = lines.get(i + 1).copied().unwrap_or("");
            // `[default: 1]` and `Possible values:` are clap's, not a sentence.
            let sentence = |l: &str| {
                let t = l.trim();
                l.starts_with("          ") && !t.is_empty() && !t.starts_with('[') && !t.starts_with("Possible values")
            };
            let own = line.trim().split_once("  ").map(|(_, rest)| rest.trim());
            let same_line = own.is_some_and(|rest| !rest.is_empty() && !rest.starts_with('['));
            let described = same_line || (sentence(next) && !is_flag_line(next));
            if !described {
                problems.push(format!("{page}: {} has no help text", line.trim()));
            }
        }
    }
    // The subcommand list says what each one does.
    let top = help(&["--help"]);
    for c in COMMANDS {
        let line = top.lines().find(|l| l.trim_start().starts_with(&format!("{c} "))).unwrap_or("");
        if line.trim() == c || line.is_empty() {
            problems.push(format!("kiln --help: the {c} command has no description"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_big_commands_have_headings_examples_and_real_placeholders() {
    for (command, headings) in [
        ("bake", &["Output:", "Lightmap layout:", "Sampling:", "Light:", "Resources:"][..]),
        ("render", &["Output:", "Camera:", "Exposure:", "Lighting and shadows:", "Animation:", "Diagnostics"][..]),
        ("web", &["Output:", "Camera:", "Exposure:", "Animation:"][..]),
    ] {
        let text = help(&[command, "--help"]);
        for h in headings {
            assert!(text.lines().any(|l| l.starts_with(h)), "kiln {command} --help has no heading {h:?}:\n{text}");
        }
        let examples = text.split("Examples:\n").nth(1).unwrap_or_else(|| panic!("kiln {command} --help has no examples:\n{text}"));
        assert!(examples.lines().any(|l| l.trim_start().starts_with(&format!("kiln {command} "))), "{examples}");
        // Short help shows the examples too.
        assert!(help(&[command, "-h"]).contains("Examples:"), "kiln {command} -h has no examples");
    }
    let render = help(&["render", "--help"]);
    for placeholder in ["--size <WxH>", "--eye <X,Y,Z>", "--exposure <auto|EV>", "-o, --output <FILE>"] {
        assert!(render.contains(placeholder), "kiln render --help lacks {placeholder:?}");
    }
    // The comparison flags sit under the diagnostics heading, after every flag a picture needs.
    let diagnostics = render.split("Diagnostics").nth(1).expect("a diagnostics heading");
    for flag in ["--zfail", "--no-scissor", "--full-shadow-meshes", "--global-volume-extent", "--skinning", "--repeat"] {
        assert!(diagnostics.contains(&format!("      {flag}")), "{flag} is not under the diagnostics heading");
    }
    // Words a user cannot know, and render's help speaking of the page, are gone.
    for (command, text) in [("render", &render), ("bake", &help(&["bake", "--help"]))] {
        for word in ["the talk", "kiln web's", "(kiln web"] {
            assert!(!text.contains(word), "kiln {command} --help still says {word:?}");
        }
    }
    assert!(help(&["view", "--help"]).contains("Keys:"), "kiln view --help does not list its keys");
}

#[test]
fn the_words_users_know_are_accepted() {
    // `--help` after the flags: clap parses the flags first, so an unknown one fails here.
    for args in [
        &["bake", "in.glb", "-o", "out.glb", "--margin", "3", "--max-lightmap-size", "512", "--help"][..],
        &["bake", "in.glb", "-o", "out.glb", "--denoise", "1", "--min-samples", "8", "-j", "2", "--help"][..],
        &["demo", "--out", "old-scripts", "--help"][..],
        &["demo", "-o", "kiln-out", "--help"][..],
    ] {
        let out = kiln().args(args).output().unwrap();
        assert!(out.status.success(), "kiln {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
    }
    // The old spelling stays out of sight.
    assert!(!help(&["demo", "--help"]).contains("--out "), "demo's --out alias is shown");
}

#[test]
fn values_out_of_range_are_refused_naming_the_range() {
    for (flag, value, range) in [
        ("--bounces", "17", "0..=16"),
        ("--padding", "17", "0..=16"),
        ("--margin", "99", "0..=16"),
        ("--indirect-filter", "9", "0..=8"),
        ("--samples", "0", "1..=65536"),
        ("--threads", "0", "1.."),
    ] {
        let out = kiln().args(["bake", "in.glb", "-o", "out.glb", flag, value]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(range), "{flag} {value}: {}\n{err}", out.status);
    }
}

#[test]
fn a_bake_with_nothing_to_bake_says_so_and_names_the_next_command() {
    let s = Scratch::new("help", "unlit");
    let input = GltfBuilder::triangle().write(&s.0, "dark");
    let output = s.out().join("dark baked.glb");
    let out = run_ok(
        &["bake", input.to_str().unwrap(), "-o", output.to_str().unwrap(), "--texels-per-unit", "8", "--samples", "4", "--bounces", "0"],
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    let warning = err.lines().find(|l| l.starts_with("kiln: warning: ")).unwrap_or_else(|| panic!("no warning:\n{err}"));
    assert!(warning.contains("no light, emissive material or sky") && warning.contains("--sky"), "{warning}");
    // The summary ends with what to run next, the path quoted for a shell.
    let last = err.lines().last().unwrap_or("");
    let quoted = format!("'{}'", output.display());
    assert!(last.starts_with("kiln: next: kiln view ") && last.contains(&format!("kiln render {quoted} -o out.png")), "{last}");
    // With a sky there is light: no warning.
    let out = run_ok(
        &["bake", input.to_str().unwrap(), "-o", output.to_str().unwrap(), "--texels-per-unit", "8", "--samples", "4", "--sky", "1,1,1"],
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("kiln: warning:"), "{err}");
}

#[test]
fn errors_spell_values_as_the_command_line_does() {
    let s = Scratch::new("help", "spelling");
    let input = GltfBuilder::triangle().write(&s.0, "tri");
    let png = s.out().join("mask.png");
    let out = kiln().args(["render", input.to_str().unwrap(), "-o", png.to_str().unwrap(), "--view", "shadow-mask"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("--view shadow-mask needs --light N") && !err.contains("ShadowMask"), "{err}");
}
