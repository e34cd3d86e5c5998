//! A C3D file loaded once: its bytes parsed by c3dio, checked for truncation, and its
//! parameter records kept for what c3dio does not hand on ([`super::records`]).

use super::error::C3dError;
use super::records::Records;
use std::path::{Path, PathBuf};

/// A parsed C3D file.
pub(crate) struct C3dFile {
    pub path: PathBuf,
    pub c3d: c3dio::C3d,
    pub records: Records,
}

/// Reads and parses `path`.
pub(crate) fn load(path: &Path) -> Result<C3dFile, C3dError> {
    let bytes = std::fs::read(path).map_err(|source| C3dError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    from_bytes(path, &bytes)
}

/// A C3D file's bytes as read; `path` names it in errors.
pub(crate) fn from_bytes(path: &Path, bytes: &[u8]) -> Result<C3dFile, C3dError> {
    let c3d = parse(path, bytes)?;
    let records = Records::read(path, bytes)?;
    check_frames(path, &c3d, &records)?;
    Ok(C3dFile {
        path: path.to_path_buf(),
        c3d,
        records,
    })
}

/// c3dio's parse of `bytes`. c3dio 0.8 indexes its buffers unchecked in places (a header
/// pointing past the end, a frame count below the first frame), so a damaged file can make it
/// panic rather than return its error; that panic is caught here and reported as the file's
/// error, as any other damage.
fn parse(path: &Path, bytes: &[u8]) -> Result<c3dio::C3d, C3dError> {
    let parsed = std::panic::catch_unwind(|| c3dio::C3d::from_bytes(bytes).map_err(Box::new));
    match parsed {
        Ok(Ok(c3d)) => Ok(c3d),
        Ok(Err(source)) => Err(C3dError::Parse {
            path: path.to_path_buf(),
            source,
        }),
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "the parser stopped".to_string());
            Err(C3dError::Damaged {
                path: path.to_path_buf(),
                message,
            })
        }
    }
}

/// c3dio reads as many whole frames as the data section holds; fewer than POINT:FRAMES (or the
/// header's first..last frames, or POINT:LONG_FRAMES) means the file was cut short.
fn check_frames(path: &Path, c3d: &c3dio::C3d, records: &Records) -> Result<(), C3dError> {
    let header = usize::from(c3d.points.last_frame)
        .checked_sub(usize::from(c3d.points.first_frame))
        .map_or(0, |n| n + 1);
    let frames = records
        .get("POINT", "FRAMES")
        .and_then(|r| match &r.values {
            // An unsigned count stored as a 16-bit integer.
            super::records::Values::Ints(v) => v.first().map(|&n| usize::from(n as u16)),
            _ => r.reals()?.first().map(|&n| n as usize),
        })
        .unwrap_or(header);
    let long = records
        .get("POINT", "LONG_FRAMES")
        .and_then(|r| r.reals()?.first().map(|&n| n as usize))
        .unwrap_or(0);
    let expected = frames.max(long);
    let read = c3d
        .points
        .rows()
        .max(match c3d.analog.samples_per_channel_per_frame {
            0 => 0,
            n => c3d.analog.rows() / usize::from(n),
        });
    if read < expected {
        return Err(C3dError::Truncated {
            path: path.to_path_buf(),
            frames_read: read,
            frames_expected: expected,
        });
    }
    Ok(())
}
