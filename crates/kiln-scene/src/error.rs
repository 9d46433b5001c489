use std::path::PathBuf;

/// Why a file could not be imported. `Display` gives one line naming the file and the cause.
#[derive(Debug, thiserror::Error)]
#[error("{}: {cause}", file.display())]
pub struct ImportError {
    /// The file that was being imported.
    pub file: PathBuf,
    /// What is wrong with it, one line (for the document's parts, their JSON path first).
    pub cause: String,
}

impl ImportError {
    /// An error about `file`.
    pub fn new(file: impl Into<PathBuf>, cause: impl Into<String>) -> Self {
        Self { file: file.into(), cause: cause.into() }
    }
}
