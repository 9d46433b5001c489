use std::path::PathBuf;

/// Why a file could not be imported. `Display` gives one line naming the file and the cause.
#[derive(Debug, thiserror::Error)]
#[error("{}: {cause}", file.display())]
pub struct ImportError {
    pub file: PathBuf,
    pub cause: String,
}

impl ImportError {
    pub fn new(file: impl Into<PathBuf>, cause: impl Into<String>) -> Self {
        Self { file: file.into(), cause: cause.into() }
    }
}
