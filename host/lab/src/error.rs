//! The error of an OpenSim table (`.mot`, `.sto`) that cannot be read: which file, which line,
//! and what is wrong.

use std::path::{Path, PathBuf};

/// An OpenSim table that cannot be read or does not hold what it should. Displayed as
/// `file:line: message` (`file: message` where no line applies).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FormatError {
    /// The file could not be read at all.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The header never ends.
    #[error("{}: no 'endheader' line: not an OpenSim .mot/.sto file", path.display())]
    NoEndheader { path: PathBuf },
    /// Nothing follows the header.
    #[error("{}: no column labels after 'endheader'", path.display())]
    NoLabels { path: PathBuf },
    /// The label line does not start with `time`.
    #[error("{}:{line}: the first column label must be 'time'", path.display())]
    NoTimeColumn { path: PathBuf, line: usize },
    /// A field of a data row that is not a number.
    #[error("{}:{line}: '{field}' is not a number", path.display())]
    NotANumber {
        path: PathBuf,
        line: usize,
        field: String,
    },
    /// A data row with more or fewer values than there are labels.
    #[error("{}:{line}: {found} values, expected {} (time and {labels} labels)", path.display(), labels + 1)]
    Columns {
        path: PathBuf,
        line: usize,
        found: usize,
        labels: usize,
    },
    /// A row whose time is not after the previous row's.
    #[error("{}:{line}: time {time} does not increase", path.display())]
    TimeNotIncreasing {
        path: PathBuf,
        line: usize,
        time: f64,
    },
    /// Labels but no data.
    #[error("{}: no data rows", path.display())]
    NoRows { path: PathBuf },
}

impl FormatError {
    /// The file the error is in.
    pub fn path(&self) -> &Path {
        match self {
            Self::Read { path, .. }
            | Self::NoEndheader { path }
            | Self::NoLabels { path }
            | Self::NoTimeColumn { path, .. }
            | Self::NotANumber { path, .. }
            | Self::Columns { path, .. }
            | Self::TimeNotIncreasing { path, .. }
            | Self::NoRows { path } => path,
        }
    }

    /// The line the error is at, where one applies.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::NoTimeColumn { line, .. }
            | Self::NotANumber { line, .. }
            | Self::Columns { line, .. }
            | Self::TimeNotIncreasing { line, .. } => Some(*line),
            Self::Read { .. }
            | Self::NoEndheader { .. }
            | Self::NoLabels { .. }
            | Self::NoRows { .. } => None,
        }
    }
}
