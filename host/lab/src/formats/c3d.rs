//! C3D motion-capture files, read with the `c3dio` crate (biomechanics-foundation): the marker
//! trajectories in metres, with missing samples (a negative residual, as the C3D format marks
//! them) as gaps, and each frame's time in the file's own clock (its first frame counted from
//! the start of the capture).
//!
//! Analog channels, force platforms (types 1–4), events and subject parameters are not read
//! here yet.

use super::trc::Markers;
use crate::landmarks::V3;
use std::path::{Path, PathBuf};

/// What is wrong with a C3D file, and where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum C3dError {
    /// The file could not be parsed (c3dio's error).
    #[error("{}: not a readable C3D file ({source})", path.display())]
    Parse {
        path: PathBuf,
        source: Box<c3dio::C3dParseError>,
    },
    /// POINT:UNITS names a unit of length stride does not know.
    #[error("{}: POINT:UNITS {units:?} is not mm, cm or m", path.display())]
    Units { path: PathBuf, units: String },
    /// POINT:RATE is not a positive rate.
    #[error("{}: POINT:RATE {rate} is not a frame rate", path.display())]
    Rate { path: PathBuf, rate: f32 },
    /// The file holds no marker points.
    #[error("{}: no marker points (POINT:USED is 0)", path.display())]
    NoPoints { path: PathBuf },
}

/// Reads the marker trajectories of a C3D file.
pub fn read_markers(path: &Path) -> Result<Markers, C3dError> {
    let c3d = c3dio::C3d::load_path(path.to_path_buf()).map_err(|e| C3dError::Parse {
        path: path.to_path_buf(),
        source: Box::new(e),
    })?;
    let points = &c3d.points;
    let units: String = points.units.iter().collect::<String>().trim().to_string();
    let scale = match units.to_ascii_lowercase().as_str() {
        "mm" => 1e-3,
        "cm" => 1e-2,
        "m" => 1.0,
        _ => {
            return Err(C3dError::Units {
                path: path.to_path_buf(),
                units,
            })
        }
    };
    let rate = points.frame_rate;
    if !(rate.is_finite() && rate > 0.0) {
        return Err(C3dError::Rate {
            path: path.to_path_buf(),
            rate,
        });
    }
    let (frames, cols) = (points.points.rows(), points.points.cols());
    if cols == 0 {
        return Err(C3dError::NoPoints {
            path: path.to_path_buf(),
        });
    }
    let rate_hz = f64::from(rate);
    let first = f64::from(points.first_frame.max(1) - 1);
    let names: Vec<String> = (0..cols)
        .map(|c| {
            let label = points.labels.get(c).map(|l| l.trim()).unwrap_or("");
            if label.is_empty() {
                format!("point{}", c + 1)
            } else {
                label.to_string()
            }
        })
        .collect();
    let time = (0..frames).map(|k| (first + k as f64) / rate_hz).collect();
    let frames = (0..frames)
        .map(|k| {
            (0..cols)
                .map(|c| {
                    let m = &points.points[(k, c)];
                    let v = V3::new(
                        f64::from(m.point[0]),
                        f64::from(m.point[1]),
                        f64::from(m.point[2]),
                    ) * scale;
                    (m.residual >= 0.0 && v.iter().all(|x| x.is_finite())).then_some(v)
                })
                .collect()
        })
        .collect();
    Ok(Markers {
        rate_hz,
        names,
        time,
        frames,
    })
}
