//! The repository's test assets (`assets/models/` at the workspace root).
//!
//! Tests find them through these functions, which panic when a file is missing: a test whose
//! input is gone must fail, not pass by skipping its checks.

use std::path::{Path, PathBuf};

/// The workspace's `assets/models` folder, found from this crate's compile-time location, so
/// it is the same whatever the working directory of the test.
///
/// # Panics
/// When the folder is absent, naming the path looked at.
pub fn assets_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models");
    match dir.canonicalize() {
        Ok(d) if d.is_dir() => d,
        _ => panic!("the test assets folder {} is missing: it is part of the repository (see assets/README.md)", dir.display()),
    }
}

/// The test asset at `rel` under `assets/models` (for example `"Fox/Fox.glb"`).
///
/// # Panics
/// When the file or folder is absent, naming the path looked at.
pub fn asset(rel: impl AsRef<Path>) -> PathBuf {
    let path = assets_dir().join(rel.as_ref());
    assert!(path.exists(), "the test asset {} is missing: it is part of the repository (see assets/README.md)", path.display());
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_repository_assets() {
        assert!(asset("Fox/Fox.glb").is_file());
        assert!(asset("BoxTextured/glTF").is_dir());
    }

    #[test]
    #[should_panic(expected = "NoSuchModel/none.glb is missing")]
    fn a_missing_asset_panics_naming_it() {
        asset("NoSuchModel/none.glb");
    }
}
