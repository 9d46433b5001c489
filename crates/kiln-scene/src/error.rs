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
    /// An error about `file`. The cause is kept to one line: decoders' messages (the JPEG
    /// decoder's) can end in or hold line breaks.
    pub fn new(file: impl Into<PathBuf>, cause: impl Into<String>) -> Self {
        let cause: String = cause.into();
        let cause = if cause.contains(['\n', '\r']) {
            cause.split(['\n', '\r']).map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join(" ")
        } else {
            cause
        };
        Self { file: file.into(), cause }
    }
}
