//! The Khronos glTF validator, run through `tools/validate-gltf.mjs` (npm package
//! `gltf-validator`, installed by `tools/test.sh`).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace's root folder, found from this crate's compile-time location.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs the validator script on `files` and returns its report (stdout and stderr), after
/// printing it; panics when the script itself fails. `None` (after saying why) when node or
/// the npm package is missing outside CI; in CI (`CI` set) that is a failure.
pub fn validate_gltf(files: &[&Path]) -> Option<String> {
    let root = repo_root();
    let package = root.join("tools/node_modules/gltf-validator");
    let node = Command::new("node").arg("--version").output().is_ok_and(|o| o.status.success());
    if !node || !package.is_dir() {
        let why = if node {
            format!("{} is missing (npm install --no-save --prefix tools gltf-validator)", package.display())
        } else {
            "node is not installed".to_string()
        };
        if std::env::var_os("CI").is_some() {
            panic!("cannot run the glTF validator in CI: {why}");
        }
        eprintln!("skipping the glTF validator: {why}");
        return None;
    }
    let out = Command::new("node").arg(root.join("tools/validate-gltf.mjs")).args(files).output().expect("run node");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    eprintln!("{text}");
    assert!(out.status.success(), "the glTF validator failed:\n{text}");
    Some(text)
}

/// (numErrors, numWarnings) from the summary line of `file` in a [`validate_gltf`] report.
///
/// # Panics
/// When the report has no summary line for `file`.
pub fn validator_counts(report: &str, file: &Path) -> (u32, u32) {
    let line = report.lines().find(|l| l.starts_with(&format!("{}:", file.display()))).expect("a summary line");
    let get = |key: &str| -> u32 {
        let at = line.find(key).unwrap_or_else(|| panic!("no {key} in {line}")) + key.len();
        line[at..].split_whitespace().next().unwrap().parse().unwrap()
    };
    (get("numErrors="), get("numWarnings="))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_come_from_the_file_s_summary_line() {
        let report = "a.glb: numErrors=0 numWarnings=3\nb.glb: numErrors=2 numWarnings=0\n";
        assert_eq!(validator_counts(report, Path::new("b.glb")), (2, 0));
        assert_eq!(validator_counts(report, Path::new("a.glb")), (0, 3));
        assert!(repo_root().join("tools/validate-gltf.mjs").is_file());
    }
}
