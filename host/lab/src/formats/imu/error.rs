//! What is wrong with an IMU file, and where.

use std::path::PathBuf;

/// An IMU file that cannot be read or does not hold what it should. Displayed as
/// `file:line: message` where a line applies.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImuFileError {
    /// The file or folder could not be read at all.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// No header row before the end of the file.
    #[error("{}: no header row (the column names) after the comment lines", path.display())]
    NoHeader { path: PathBuf },
    /// A line that cannot be read.
    #[error("{}:{line}: {message}", path.display())]
    Line {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// Fewer than two samples.
    #[error("{}: fewer than two samples", path.display())]
    NoRows { path: PathBuf },
    /// Accelerations whose magnitude is neither about 1 g nor about 9.8 m/s².
    #[error("{}: the accelerations' median magnitude is {median:.3}: neither g (about 1) nor m/s² (about 9.8); the unit cannot be told", path.display())]
    AccUnits { path: PathBuf, median: f64 },
    /// A folder without the files a reader looks for.
    #[error("{}: {message}", path.display())]
    Folder { path: PathBuf, message: String },
    /// Channels of a recording that do not make up the sensors they name.
    #[error("{}: {message}", path.display())]
    Channels { path: PathBuf, message: String },
    /// An XML file (an MVNX export) that is not what it should be, at a byte offset.
    #[error("{} (byte {offset}): {message}", path.display())]
    Xml {
        path: PathBuf,
        offset: u64,
        message: String,
    },
    /// A C3D file that cannot be read.
    #[error(transparent)]
    C3d(#[from] crate::formats::c3d::C3dError),
}
