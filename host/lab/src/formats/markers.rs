//! A marker file of any format stride reads, chosen by its extension: `.c3d` (C3D), else
//! `.trc`.

use super::c3d::{self, C3dError};
use super::trc::{Markers, TrcError};
use std::path::Path;

/// Why a marker file could not be read: the reader's own error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MarkerFileError {
    /// A `.trc` file.
    #[error(transparent)]
    Trc(#[from] TrcError),
    /// A C3D file.
    #[error(transparent)]
    C3d(#[from] C3dError),
}

/// Whether `path` names a C3D file (by its extension, in any case).
pub fn is_c3d(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
}

/// Reads the marker trajectories of `path`, a `.c3d` or a `.trc` file.
pub fn read_markers(path: &Path) -> Result<Markers, MarkerFileError> {
    if is_c3d(path) {
        Ok(c3d::read_markers(path)?)
    } else {
        Ok(Markers::read(path)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reader_follows_the_extension() {
        assert!(is_c3d(Path::new("walk.C3D")) && !is_c3d(Path::new("walk.trc")));
        // A .trc that is not one is the .trc reader's error, a .c3d the C3D reader's.
        let dir = std::env::temp_dir();
        for (name, c3d) in [("bad-markers.trc", false), ("bad-markers.c3d", true)] {
            let p = dir.join(format!("{}-{name}", std::process::id()));
            std::fs::write(&p, b"neither\n").expect("write");
            let err = read_markers(&p).expect_err("not a marker file");
            let _ = std::fs::remove_file(&p);
            assert_eq!(
                matches!(err, MarkerFileError::C3d(_)),
                c3d,
                "{name}: {err:?}"
            );
        }
    }
}
