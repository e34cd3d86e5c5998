//! Xsens MT Manager text exports (`MT_<device>_<trial>_<sensor>.txt`, one file per sensor):
//! `//` comment lines (`// Update Rate: 100.0Hz`), a tab-separated header row, then one row per
//! sample. The columns read, where present:
//!
//! - time: `PacketCounter` (16 bits, wrapping) at the update rate, or `SampleTimeFine` (ticks of
//!   100 µs, 32 bits, wrapping) where every row has one;
//! - `Acc_X/Y/Z`: specific force in the sensor frame (gravity included), m/s² — or in g, which
//!   the magnitude at rest tells and the notes say;
//! - `Gyr_X/Y/Z`: angular rate, sensor frame, rad/s; `Mag_X/Y/Z`: magnetic field, a.u.;
//! - the orientation, sensor frame → Xsens global frame (Z up): `Quat_q0..q3` (w, x, y, z),
//!   else `Mat[r][c]` (the matrix element by element, in any column order), else
//!   `Roll/Pitch/Yaw` (degrees, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`).
//!
//! Columns MT Manager leaves empty in every row (UTC fields in many exports) are ignored; a row
//! missing a value a read column has elsewhere is left out and counted.

use super::error::ImuFileError;
use super::series::ImuSeries;
use crate::formats::number::parse_f64;
use std::path::Path;

/// Rates read, Hz (MTw sensors run at 40–120 Hz, MTi at up to 2 kHz).
pub const RATE_HZ: std::ops::RangeInclusive<f64> = 1.0..=10_000.0;

/// An MT Manager export read from `path`.
pub fn read(path: &Path) -> Result<ImuSeries, ImuFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ImuFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse(path, &text)
}

/// The sensor's name from the file name: the part after its last `_` (`00B42279`).
pub fn sensor_name(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    match stem.rsplit_once('_') {
        Some((_, id)) if !id.is_empty() => id.to_string(),
        _ => stem,
    }
}

/// Which columns hold what.
struct Columns {
    packet: Option<usize>,
    fine: Option<usize>,
    acc: Option<[usize; 3]>,
    gyr: Option<[usize; 3]>,
    mag: Option<[usize; 3]>,
    quat: Option<[usize; 4]>,
    mat: Option<[[usize; 3]; 3]>,
    euler: Option<[usize; 3]>,
}

impl Columns {
    fn find(labels: &[&str]) -> Columns {
        let col = |name: &str| labels.iter().position(|l| l.trim() == name);
        let three = |p: &str| {
            Some([
                col(&format!("{p}X"))?,
                col(&format!("{p}Y"))?,
                col(&format!("{p}Z"))?,
            ])
        };
        let mat = (|| {
            let mut m = [[0usize; 3]; 3];
            for (r, row) in m.iter_mut().enumerate() {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = col(&format!("Mat[{}][{}]", r + 1, c + 1))?;
                }
            }
            Some(m)
        })();
        Columns {
            packet: col("PacketCounter"),
            fine: col("SampleTimeFine"),
            acc: three("Acc_"),
            gyr: three("Gyr_"),
            mag: three("Mag_"),
            quat: (|| {
                Some([
                    col("Quat_q0")?,
                    col("Quat_q1")?,
                    col("Quat_q2")?,
                    col("Quat_q3")?,
                ])
            })(),
            mat,
            euler: (|| Some([col("Roll")?, col("Pitch")?, col("Yaw")?]))(),
        }
    }
}

/// The export's text, `path` naming it in errors.
pub fn parse(path: &Path, text: &str) -> Result<ImuSeries, ImuFileError> {
    let err = |line: usize, message: String| ImuFileError::Line {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut rate = None;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (header_line, header) = loop {
        let Some((n, l)) = lines.next() else {
            return Err(ImuFileError::NoHeader {
                path: path.to_path_buf(),
            });
        };
        if let Some(c) = l.trim_start().strip_prefix("//") {
            if let Some(v) = c.trim().strip_prefix("Update Rate:") {
                let v = v.trim().trim_end_matches("Hz").trim();
                rate = Some((n, v.to_string()));
            }
            continue;
        }
        if l.trim().is_empty() {
            continue;
        }
        break (n, l);
    };
    let labels: Vec<&str> = header.split('\t').collect();
    let cols = Columns::find(&labels);
    if cols.packet.is_none() && cols.fine.is_none() {
        return Err(err(
            header_line,
            "no PacketCounter or SampleTimeFine column: not an MT Manager export".into(),
        ));
    }
    if cols.acc.is_none()
        && cols.gyr.is_none()
        && cols.quat.is_none()
        && cols.mat.is_none()
        && cols.euler.is_none()
    {
        return Err(err(
            header_line,
            "no Acc_, Gyr_, Quat_, Mat[..] or Roll/Pitch/Yaw columns: nothing to read".into(),
        ));
    }
    // Every field of every row, empty where the export left it so.
    let mut rows: Vec<(usize, Vec<Option<f64>>)> = Vec::new();
    for (n, l) in lines {
        if l.trim().is_empty() || l.trim_start().starts_with("//") {
            continue;
        }
        let fields: Vec<&str> = l.split('\t').collect();
        if fields.len() > labels.len() {
            return Err(err(
                n,
                format!("{} fields, the header has {}", fields.len(), labels.len()),
            ));
        }
        let mut values = vec![None; labels.len()];
        for (c, f) in fields.iter().enumerate() {
            if f.trim().is_empty() {
                continue;
            }
            let v = parse_f64(f).filter(|v| v.is_finite()).ok_or_else(|| {
                err(
                    n,
                    format!("{} {:?} is not a finite number", labels[c].trim(), f.trim()),
                )
            })?;
            values[c] = Some(v);
        }
        rows.push((n, values));
    }
    if rows.is_empty() {
        return Err(ImuFileError::NoRows {
            path: path.to_path_buf(),
        });
    }
    // A column counts only where some row has a value in it.
    let used = |c: usize| rows.iter().any(|(_, v)| v[c].is_some());
    let all_used = |cs: &[usize]| cs.iter().all(|&c| used(c));
    let acc = cols.acc.filter(|c| all_used(c));
    let gyr = cols.gyr.filter(|c| all_used(c));
    let mag = cols.mag.filter(|c| all_used(c));
    let quat = cols.quat.filter(|c| all_used(c));
    let mat = cols.mat.filter(|m| m.iter().all(|r| all_used(r)));
    let euler = cols.euler.filter(|c| all_used(c));
    let fine = cols
        .fine
        .filter(|&c| rows.iter().all(|(_, v)| v[c].is_some()));
    let packet = cols.packet.filter(|&c| used(c));
    if acc.is_none() && gyr.is_none() && quat.is_none() && mat.is_none() && euler.is_none() {
        return Err(err(
            header_line,
            "the Acc_, Gyr_ and orientation columns are empty in every row".into(),
        ));
    }
    let rate_hz = match &rate {
        Some((n, v)) => {
            let r = parse_f64(v)
                .filter(|r| RATE_HZ.contains(r))
                .ok_or_else(|| {
                    err(
                        *n,
                        format!("Update Rate {v:?}: a rate of 1 to 10000 Hz was expected"),
                    )
                })?;
            Some(r)
        }
        None => None,
    };
    let mut out = ImuSeries::new(path, sensor_name(path));
    let mut counter = Unwrap::default();
    let mut ticks = Unwrap::default();
    let mut left_out = 0usize;
    for (n, v) in &rows {
        let three = |c: Option<[usize; 3]>| c.map(|c| Some([v[c[0]]?, v[c[1]]?, v[c[2]]?]));
        let (a, g, m) = (three(acc), three(gyr), three(mag));
        let q = if let Some(c) = quat {
            Some(
                Some([v[c[0]], v[c[1]], v[c[2]], v[c[3]]])
                    .and_then(|q| Some([q[0]?, q[1]?, q[2]?, q[3]?])),
            )
        } else if let Some(m) = mat {
            let e = |r: usize, c: usize| v[m[r][c]];
            Some((|| {
                let r = nalgebra::Matrix3::new(
                    e(0, 0)?,
                    e(0, 1)?,
                    e(0, 2)?,
                    e(1, 0)?,
                    e(1, 1)?,
                    e(1, 2)?,
                    e(2, 0)?,
                    e(2, 1)?,
                    e(2, 2)?,
                );
                Some(quat_of(&r))
            })())
        } else {
            euler.map(|c| Some(quat_of_euler(v[c[0]]?, v[c[1]]?, v[c[2]]?)))
        };
        let time = match (fine, packet) {
            (Some(c), _) => v[c].map(|t| ticks.next(t, 1u64 << 32) as f64 * 1e-4),
            (None, Some(c)) => match (v[c], rate_hz) {
                (Some(p), Some(r)) => Some(counter.next(p, 1 << 16) as f64 / r),
                (Some(_), None) => {
                    return Err(err(
                        header_line,
                        "no '// Update Rate:' line and no SampleTimeFine column: the sample times are unknown".into(),
                    ))
                }
                (None, _) => None,
            },
            (None, None) => None,
        };
        let complete = time.is_some()
            && a.is_none_or(|x| x.is_some())
            && g.is_none_or(|x| x.is_some())
            && m.is_none_or(|x| x.is_some())
            && q.is_none_or(|x| x.is_some());
        if !complete {
            left_out += 1;
            continue;
        }
        let t = time.unwrap_or_default();
        if out.time_s.last().is_some_and(|&last| t <= last) {
            return Err(err(
                *n,
                format!(
                    "time {t:.4} s does not follow {:.4} s (a counter going back or repeating)",
                    out.time_s.last().copied().unwrap_or_default()
                ),
            ));
        }
        out.time_s.push(t);
        if let Some(Some(a)) = a {
            out.acc.get_or_insert_with(Vec::new).push(a);
        }
        if let Some(Some(g)) = g {
            out.gyr.get_or_insert_with(Vec::new).push(g);
        }
        if let Some(Some(m)) = m {
            out.mag.get_or_insert_with(Vec::new).push(m);
        }
        if let Some(Some(q)) = q {
            out.orientation
                .get_or_insert_with(Vec::new)
                .push(normalised(q).ok_or_else(|| {
                    err(
                        *n,
                        "the orientation is not a rotation (zero quaternion or singular matrix)"
                            .into(),
                    )
                })?);
        }
    }
    if out.time_s.len() < 2 {
        return Err(ImuFileError::NoRows {
            path: path.to_path_buf(),
        });
    }
    out.rate_hz = match rate_hz {
        Some(r) => r,
        None => out.measured_rate(),
    };
    if left_out > 0 {
        out.notes.push(format!(
            "{left_out} rows left out: a value missing where the column has values elsewhere"
        ));
    }
    out.gaps_counted();
    out.acc_units_from_gravity()?;
    Ok(out)
}

/// A wrapping counter made monotonic.
#[derive(Default)]
struct Unwrap {
    last: Option<u64>,
    offset: u64,
}

impl Unwrap {
    fn next(&mut self, v: f64, modulus: u64) -> u64 {
        let raw = v.max(0.0) as u64 % modulus;
        if let Some(last) = self.last {
            if raw + self.offset < last && last - (raw + self.offset) > modulus / 2 {
                self.offset += modulus;
            }
        }
        let value = raw + self.offset;
        self.last = Some(value);
        value
    }
}

/// The unit quaternion (w, x, y, z) of a rotation matrix, or the zero quaternion where the
/// matrix is not a rotation.
fn quat_of(r: &nalgebra::Matrix3<f64>) -> [f64; 4] {
    let det = r.determinant();
    let orthonormal = (r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-2;
    if !(det > 0.5 && orthonormal) {
        return [0.0; 4];
    }
    let rot = nalgebra::Rotation3::from_matrix(r);
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
    [q.w, q.i, q.j, q.k]
}

/// Xsens' Euler angles (degrees): `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
fn quat_of_euler(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let q = nalgebra::UnitQuaternion::from_euler_angles(
        roll.to_radians(),
        pitch.to_radians(),
        yaw.to_radians(),
    );
    [q.w, q.i, q.j, q.k]
}

fn normalised(q: [f64; 4]) -> Option<[f64; 4]> {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    (n > 0.5 && n < 1.5).then(|| q.map(|v| v / n))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "// Start Time: Unknown\n// Update Rate: 100.0Hz\n// Firmware Version: 4.0.2\nPacketCounter\tSampleTimeFine\tUTC_Valid\tAcc_X\tAcc_Y\tAcc_Z\tMat[1][1]\tMat[2][1]\tMat[3][1]\tMat[1][2]\tMat[2][2]\tMat[3][2]\tMat[1][3]\tMat[2][3]\tMat[3][3]\n";

    fn row(packet: u32, acc: [f64; 3]) -> String {
        format!(
            "{packet:05}\t\t\t{}\t{}\t{}\t1\t0\t0\t0\t0\t1\t0\t-1\t0\n",
            acc[0], acc[1], acc[2]
        )
    }

    #[test]
    fn an_export_gives_times_from_its_counter_and_the_matrix_as_a_quaternion() {
        let mut text = HEADER.to_string();
        // The counter wraps from 65535 to 0.
        for p in [65534u32, 65535, 0, 1] {
            text += &row(p, [9.81, 0.0, 0.0]);
        }
        let s = parse(Path::new("MT_012005D6_009-001_00B42279.txt"), &text).expect("reads");
        assert_eq!(s.sensor, "00B42279");
        assert_eq!(s.rate_hz, 100.0);
        let dt: Vec<f64> = s.time_s.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(dt.iter().all(|d| (d - 0.01).abs() < 1e-9), "{dt:?}");
        assert!(s.gyr.is_none() && s.mag.is_none());
        // Columns of R: x → x, y → z, z → −y: a quarter turn about +X.
        let q = s.orientation.as_ref().expect("orientation")[0];
        let half = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (q[0] - half).abs() < 1e-9 && (q[1] - half).abs() < 1e-9,
            "{q:?}"
        );
        assert!(s.notes.iter().any(|n| n.contains("m/s²")), "{:?}", s.notes);
    }

    #[test]
    fn accelerations_in_g_are_scaled_and_said() {
        let mut text = HEADER.to_string();
        for p in 0..50u32 {
            text += &row(p, [1.0, 0.0, 0.0]);
        }
        let s = parse(Path::new("x_A.txt"), &text).expect("reads");
        assert!((s.acc.as_ref().expect("acc")[0][0] - 9.80665).abs() < 1e-9);
        assert!(s.notes.iter().any(|n| n.contains("in g")), "{:?}", s.notes);
    }

    #[test]
    fn damage_is_named_with_its_line() {
        let mut text = HEADER.to_string();
        text += &row(1, [9.81, 0.0, 0.0]);
        text += "00002\t\t\tabc\t0\t0\t1\t0\t0\t0\t0\t1\t0\t-1\t0\n";
        let e = parse(Path::new("s_A.txt"), &text)
            .expect_err("a bad number")
            .to_string();
        assert!(e.contains("s_A.txt:6") && e.contains("Acc_X"), "{e}");
        let e = parse(Path::new("s_A.txt"), "// nothing\n")
            .expect_err("no header")
            .to_string();
        assert!(e.contains("header"), "{e}");
        let back = format!(
            "{HEADER}{}{}",
            row(5, [9.81, 0.0, 0.0]),
            row(4, [9.81, 0.0, 0.0])
        );
        let e = parse(Path::new("s_A.txt"), &back)
            .expect_err("backwards")
            .to_string();
        assert!(
            e.contains("s_A.txt:6") && e.contains("does not follow"),
            "{e}"
        );
        let no_rate = HEADER.replace("// Update Rate: 100.0Hz\n", "") + &row(1, [9.81, 0.0, 0.0]);
        let e = parse(Path::new("s_A.txt"), &no_rate)
            .expect_err("no rate")
            .to_string();
        assert!(e.contains("Update Rate"), "{e}");
    }
}
