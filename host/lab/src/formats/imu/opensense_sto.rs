//! OpenSense orientation files (`*_orientations.sto`, `DataType=Quaternion`): a header ending
//! in `endheader`, a label row (`time`, then one IMU frame per column, `pelvis_imu`), and rows
//! whose cells are `w,x,y,z` unit quaternions, sensor → the sensors' global frame — as
//! OpenSim's `XsensDataReader` and `STOFileAdapterQuaternion` write them. Each column becomes
//! one sensor with an orientation only, on the file's time column.

use super::error::ImuFileError;
use super::series::ImuSeries;
use crate::formats::number::parse_f64;
use std::path::Path;

/// The orientations file at `path`, one sensor per column (named by its label).
pub fn read(path: &Path) -> Result<Vec<ImuSeries>, ImuFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ImuFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse(path, &text)
}

/// The file's text, `path` naming it in errors.
pub fn parse(path: &Path, text: &str) -> Result<Vec<ImuSeries>, ImuFileError> {
    let line_err = |line: usize, message: String| ImuFileError::Line {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let mut quaternion = false;
    loop {
        let Some((_, l)) = lines.next() else {
            return Err(ImuFileError::NoHeader {
                path: path.to_path_buf(),
            });
        };
        let l = l.trim();
        if l.eq_ignore_ascii_case("DataType=Quaternion") {
            quaternion = true;
        }
        if l == "endheader" {
            break;
        }
    }
    let (label_line, labels) = lines.next().ok_or_else(|| ImuFileError::NoHeader {
        path: path.to_path_buf(),
    })?;
    let labels: Vec<&str> = labels.split('\t').map(str::trim).collect();
    if labels.first() != Some(&"time") || labels.len() < 2 {
        return Err(line_err(
            label_line,
            "the labels must be time and one IMU per column".into(),
        ));
    }
    if !quaternion {
        return Err(line_err(
            1,
            "no DataType=Quaternion in the header: not an OpenSense orientations file".into(),
        ));
    }
    let mut out: Vec<ImuSeries> = labels[1..]
        .iter()
        .map(|l| {
            let mut s = ImuSeries::new(path, l.to_string());
            s.orientation = Some(Vec::new());
            s
        })
        .collect();
    for (n, l) in lines {
        if l.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = l.split('\t').collect();
        if cells.len() != labels.len() {
            return Err(line_err(
                n,
                format!("{} cells, the labels name {}", cells.len(), labels.len()),
            ));
        }
        let t = parse_f64(cells[0])
            .filter(|t| t.is_finite())
            .ok_or_else(|| line_err(n, format!("time {:?} is not a number", cells[0].trim())))?;
        for (c, s) in cells[1..].iter().zip(out.iter_mut()) {
            let v: Vec<f64> = c.split(',').filter_map(parse_f64).collect();
            let q = match v.as_slice() {
                [w, x, y, z] if v.iter().all(|x| x.is_finite()) => [*w, *x, *y, *z],
                _ => {
                    return Err(line_err(
                        n,
                        format!("{}: {:?} is not a quaternion w,x,y,z", s.sensor, c.trim()),
                    ))
                }
            };
            let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !(0.5..1.5).contains(&norm) {
                return Err(line_err(
                    n,
                    format!("{}: the quaternion's norm is {norm:.3}, not 1", s.sensor),
                ));
            }
            if s.time_s.last().is_some_and(|&last| t <= last) {
                return Err(line_err(n, format!("time {t} does not increase")));
            }
            s.time_s.push(t);
            if let Some(o) = &mut s.orientation {
                o.push(q.map(|x| x / norm));
            }
        }
    }
    for s in &mut out {
        if s.time_s.len() < 2 {
            return Err(ImuFileError::NoRows {
                path: path.to_path_buf(),
            });
        }
        s.rate_hz = s.measured_rate();
        s.gaps_counted();
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "DataRate=100.000000\nDataType=Quaternion\nversion=3\nendheader\ntime\tpelvis_imu\tfemur_r_imu\n";

    #[test]
    fn each_column_is_a_sensor_with_its_quaternions() {
        let text =
            format!("{HEAD}0\t1,0,0,0\t0,1,0,0\n0.01\t1,0,0,0\t0,0,1,0\n0.02\t1,0,0,0\t0,0,0,1\n");
        let s = parse(Path::new("o.sto"), &text).expect("reads");
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].sensor, "femur_r_imu");
        assert!((s[0].rate_hz - 100.0).abs() < 1e-6);
        assert_eq!(
            s[1].orientation.as_ref().expect("o")[2],
            [0.0, 0.0, 0.0, 1.0]
        );
        assert!(s[0].acc.is_none() && s[0].gyr.is_none());
    }

    #[test]
    fn a_cell_that_is_no_quaternion_is_named_with_its_line() {
        let text = format!("{HEAD}0\t1,0,0,0\t0,1,0,0\n0.01\t1,0,0\t0,0,1,0\n");
        let e = parse(Path::new("o.sto"), &text)
            .expect_err("3 values")
            .to_string();
        assert!(e.contains("o.sto:7") && e.contains("pelvis_imu"), "{e}");
        let not_quat = HEAD.replace("DataType=Quaternion\n", "");
        let e = parse(
            Path::new("o.sto"),
            &format!("{not_quat}0\t1,0,0,0\t1,0,0,0\n"),
        )
        .expect_err("no data type")
        .to_string();
        assert!(e.contains("Quaternion"), "{e}");
    }
}
