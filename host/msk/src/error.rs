//! Errors that name the file and line.

use std::fmt;
use std::path::Path;

/// An error reading or using OpenSim input, with the file and (when known) the line.
#[derive(Debug, Clone)]
pub struct OsimError {
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

impl OsimError {
    pub fn new(file: impl AsRef<Path>, line: Option<usize>, message: impl Into<String>) -> Self {
        Self {
            file: file.as_ref().display().to_string(),
            line,
            message: message.into(),
        }
    }
}

impl fmt::Display for OsimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}: {}", self.file, l, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for OsimError {}

impl From<stride_lab::FormatError> for OsimError {
    fn from(e: stride_lab::FormatError) -> Self {
        Self {
            file: e.file,
            line: e.line,
            message: e.message,
        }
    }
}
