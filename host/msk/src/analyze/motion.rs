//! OpenSim's processing of a coordinates file for inverse dynamics and static optimisation: the
//! coordinates, speeds and accelerations at the analysed frames ([`Motion`]).

use crate::error::OsimError;
use crate::function::CubicSpline;
use crate::model::{Model, MotionType};
use std::path::Path;
use stride_lab::formats::storage::{coordinate_label, Table};
use stride_lab::signal::{lowpass_iir, pad, quintic_derivatives};

/// Coordinates, speeds and accelerations at the analysed frames (model coordinate order, SI).
#[derive(Clone, Debug)]
pub struct Motion {
    pub times: Vec<f64>,
    pub q: Vec<Vec<f64>>,
    pub u: Vec<Vec<f64>>,
    pub a: Vec<Vec<f64>>,
}

/// OpenSim's processing of a coordinates file for ID/SO (see [`stride_lab::signal`]): degrees to
/// radians for rotational coordinates if `inDegrees=yes`, optional padding + zero-phase low-pass,
/// quintic-spline derivatives; frames are the samples in `[start, end]`.
/// Coordinates missing from the file take their default value (as OpenSim does), with a warning.
pub fn coordinates_motion(
    model: &Model,
    table: &Table,
    file: &Path,
    lowpass_hz: Option<f64>,
    start: Option<f64>,
    end: Option<f64>,
    warnings: &mut Vec<String>,
) -> Result<Motion, OsimError> {
    let n = table.time.len();
    if n < 2 {
        return Err(OsimError::new(file, None, "needs at least 2 rows"));
    }
    // A model with nothing to move, or a file with none of its coordinates, analyses nothing:
    // said, not answered with tables of defaults.
    if model.coordinates.is_empty() {
        return Err(OsimError::new(
            file,
            None,
            format!(
                "model {} has no coordinates (no joint that moves): nothing to analyse",
                model.name
            ),
        ));
    }
    if !model
        .coordinates
        .iter()
        .any(|c| table.labels.iter().any(|l| coordinate_label(l) == c.name))
    {
        let names: Vec<&str> = model
            .coordinates
            .iter()
            .take(5)
            .map(|c| c.name.as_str())
            .collect();
        return Err(OsimError::new(
            file,
            None,
            format!(
                "no column is one of model {}'s {} coordinates ({}{}): is it this model's coordinates file?",
                model.name,
                model.coordinates.len(),
                names.join(", "),
                if model.coordinates.len() > 5 { ", …" } else { "" }
            ),
        ));
    }
    // Uniform time grid (resampled with natural cubic splines if it is not; OpenSim resamples too).
    let (t0, t1) = (table.time[0], table.time[n - 1]);
    let dt_mean = (t1 - t0) / (n - 1) as f64;
    let uniform = table
        .time
        .windows(2)
        .all(|w| ((w[1] - w[0]) - dt_mean).abs() <= 1e-3 * dt_mean);
    let (times, cols): (Vec<f64>, Vec<Vec<f64>>) = if uniform {
        (
            table.time.clone(),
            (0..table.labels.len())
                .map(|c| table.column_values(c))
                .collect(),
        )
    } else {
        let dt = table
            .time
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let m = ((t1 - t0) / dt).floor() as usize + 1;
        if m > 1_000_000 {
            return Err(OsimError::new(
                file,
                None,
                "time steps too uneven to resample",
            ));
        }
        warnings.push(format!(
            "{}: non-uniform sampling, resampled at {dt} s",
            file.display()
        ));
        let ts: Vec<f64> = (0..m).map(|i| t0 + i as f64 * dt).collect();
        let mut cols = Vec::new();
        for c in 0..table.labels.len() {
            let s = CubicSpline::natural(table.time.clone(), table.column_values(c)).map_err(
                |source| OsimError::Spline {
                    file: file.to_path_buf(),
                    line: None,
                    context: String::new(),
                    source,
                },
            )?;
            cols.push(ts.iter().map(|&t| s.eval(t).0).collect());
        }
        (ts, cols)
    };
    let n = times.len();
    let dt = (times[n - 1] - times[0]) / (n - 1) as f64;
    if let Some(fc) = lowpass_hz {
        if !(fc > 0.0 && fc.is_finite()) {
            return Err(OsimError::new(
                file,
                None,
                format!("low-pass cut-off {fc} Hz must be positive"),
            ));
        }
    }
    let padn = if lowpass_hz.is_some() { n / 2 } else { 0 };
    let nc = model.coordinates.len();
    let frames: Vec<usize> = (0..n)
        .filter(|&i| {
            start.is_none_or(|s| times[i] >= s - 1e-9) && end.is_none_or(|e| times[i] <= e + 1e-9)
        })
        .collect();
    if frames.is_empty() {
        return Err(OsimError::new(
            file,
            None,
            format!(
                "no samples between {} and {} s (file covers {} to {} s)",
                start.map_or("its start".to_string(), |s| s.to_string()),
                end.map_or("its end".to_string(), |e| e.to_string()),
                times[0],
                times[n - 1]
            ),
        ));
    }
    let mut q = vec![vec![0.0; nc]; frames.len()];
    let mut u = q.clone();
    let mut a = q.clone();
    for (ci, c) in model.coordinates.iter().enumerate() {
        let col = table
            .labels
            .iter()
            .position(|l| coordinate_label(l) == c.name);
        let Some(col) = col else {
            warnings.push(format!(
                "{}: no column for coordinate {}; using its default value {}",
                file.display(),
                c.name,
                c.default_value
            ));
            for qf in q.iter_mut() {
                qf[ci] = c.default_value;
            }
            continue;
        };
        let scale = if table.in_degrees && c.motion == MotionType::Rotational {
            std::f64::consts::PI / 180.0
        } else {
            1.0
        };
        let x: Vec<f64> = cols[col].iter().map(|v| v * scale).collect();
        if x.iter().any(|v| !v.is_finite()) {
            return Err(OsimError::new(
                file,
                None,
                format!("column {} has non-finite values", table.labels[col]),
            ));
        }
        let y = match lowpass_hz {
            Some(fc) => lowpass_iir(&pad(&x, padn), dt, fc),
            None => x,
        };
        let (d1, d2) = quintic_derivatives(&y, dt);
        for (f, &i) in frames.iter().enumerate() {
            q[f][ci] = y[i + padn];
            u[f][ci] = d1[i + padn];
            a[f][ci] = d2[i + padn];
        }
    }
    Ok(Motion {
        times: frames.iter().map(|&i| times[i]).collect(),
        q,
        u,
        a,
    })
}
