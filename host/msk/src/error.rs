//! The error of OpenSim input (a model, a force set, external loads, a coordinates file): the
//! file, and the line and byte offset of what is wrong where they are known. Displayed as
//! `file:line: message`.

use std::path::{Path, PathBuf};
use stride_lab::signal::spline::SplineError;

/// An error reading or using OpenSim input.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OsimError {
    /// The file could not be read at all.
    #[error("{}: cannot read: {source}", file.display())]
    Read {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is not well-formed XML.
    #[error("{}:{line}: malformed XML: {source}", file.display())]
    Xml {
        file: PathBuf,
        line: usize,
        #[source]
        source: roxmltree::Error,
    },
    /// Elements nested deeper than any model's (`MAX_XML_DEPTH`): refused before parsing, so a
    /// crafted file cannot exhaust the parser's stack.
    #[error("{}:{line}: elements nested {depth} deep (byte {offset}); stride reads XML up to {} deep", file.display(), crate::osim::MAX_XML_DEPTH)]
    TooDeep {
        file: PathBuf,
        line: usize,
        offset: usize,
        depth: usize,
    },
    /// An OpenSim 3.x document: OpenSim 4.0 changed the layout (joints in a JointSet, frames as
    /// sockets); 3.x files (Version 30000–30516) keep each joint inside its body.
    #[error("{}:{line}: OpenSimDocument Version {version} is OpenSim 3.x's layout: only OpenSim 4.x models (Version ≥ 40000) are read; open and save it in OpenSim 4 to convert it", file.display())]
    Version {
        file: PathBuf,
        line: usize,
        version: u32,
    },
    /// Points that make no spline (a function's, or a data column's over time).
    #[error("{}: {}{source}", at(file, *line), prefix(context))]
    Spline {
        file: PathBuf,
        line: Option<usize>,
        /// What the points are (`SimmSpline`, `column ground_force_vx`), or empty.
        context: String,
        #[source]
        source: SplineError,
    },
    /// A socket naming no frame of the model, at the socket's `line` and byte `offset`.
    #[error("{}:{line}: {source}", file.display())]
    Frame {
        file: PathBuf,
        line: usize,
        offset: usize,
        #[source]
        source: crate::osim::FrameError,
    },
    /// An element, a value or a reference that is missing, malformed or not supported; the
    /// message names it. `line` and `offset` (bytes from the file's start) locate it.
    #[error("{}: {message}", at(file, *line))]
    Invalid {
        file: PathBuf,
        line: Option<usize>,
        offset: Option<usize>,
        message: String,
    },
    /// A table (a coordinates file, external loads' data) that cannot be read.
    #[error(transparent)]
    Table(#[from] stride_lab::FormatError),
}

fn at(file: &Path, line: Option<usize>) -> String {
    match line {
        Some(l) => format!("{}:{l}", file.display()),
        None => file.display().to_string(),
    }
}

fn prefix(context: &str) -> String {
    if context.is_empty() {
        String::new()
    } else {
        format!("{context}: ")
    }
}

impl OsimError {
    /// What is wrong in `file`, at `line` when known.
    pub fn new(file: impl AsRef<Path>, line: Option<usize>, message: impl Into<String>) -> Self {
        Self::Invalid {
            file: file.as_ref().to_path_buf(),
            line,
            offset: None,
            message: message.into(),
        }
    }

    /// A file that could not be read.
    pub fn read(file: impl AsRef<Path>, source: std::io::Error) -> Self {
        Self::Read {
            file: file.as_ref().to_path_buf(),
            source,
        }
    }

    /// What is wrong, without the file and line.
    pub fn message(&self) -> String {
        match self {
            Self::Invalid { message, .. } => message.clone(),
            other => other.to_string(),
        }
    }

    /// The file the error is in.
    pub fn file(&self) -> &Path {
        match self {
            Self::Read { file, .. }
            | Self::Xml { file, .. }
            | Self::TooDeep { file, .. }
            | Self::Version { file, .. }
            | Self::Spline { file, .. }
            | Self::Frame { file, .. }
            | Self::Invalid { file, .. } => file,
            Self::Table(e) => e.path(),
        }
    }

    /// The line the error is at, when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Xml { line, .. }
            | Self::TooDeep { line, .. }
            | Self::Version { line, .. }
            | Self::Frame { line, .. } => Some(*line),
            Self::Spline { line, .. } | Self::Invalid { line, .. } => *line,
            Self::Read { .. } => None,
            Self::Table(e) => e.line(),
        }
    }
}
