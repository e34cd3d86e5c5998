//! The error of a lab file that cannot be read: which file, which line, and what is wrong.

use std::path::Path;

/// A lab file that cannot be read or does not hold what it should, with the file and (when
/// known) the line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct FormatError {
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

impl FormatError {
    pub fn new(file: impl AsRef<Path>, line: Option<usize>, message: impl Into<String>) -> Self {
        Self {
            file: file.as_ref().display().to_string(),
            line,
            message: message.into(),
        }
    }
}
