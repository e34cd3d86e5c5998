//! IMU samples in a CSV file, with a small sensor map (TOML) saying which columns make which
//! sensor — for exports of any system that writes CSV. The map:
//!
//! ```toml
//! header_rows = 2          # rows of column names, joined by "/" (default 1)
//! rate_hz = 204.8          # or: time = "column", time_unit = "s" | "ms" | "us"
//!
//! [sensors.left_foot]      # the sensor's name
//! acc = ["left_sensor/acc_x", "left_sensor/acc_y", "left_sensor/acc_z"]
//! acc_unit = "m/s2"        # or "g"; absent: told from gravity, and said
//! gyr = ["left_sensor/gyr_x", "left_sensor/gyr_y", "left_sensor/gyr_z"]
//! gyr_unit = "deg/s"       # or "rad/s"; absent: told from the peak rate, and said
//! mag = [...]              # optional, in the file's units
//! left_axis = "+y"         # optional: the sensor axis pointing to the subject's left
//! ```
//!
//! The CSV itself is parsed by the `csv` crate. A value that is not a number, a column the map
//! names that the file lacks, and an unknown key in the map are errors naming the file, line
//! and field.

use super::error::ImuFileError;
use super::series::ImuSeries;
use crate::formats::number::parse_f64;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorMap {
    header_rows: Option<usize>,
    rate_hz: Option<f64>,
    time: Option<String>,
    time_unit: Option<String>,
    sensors: BTreeMap<String, SensorColumns>,
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorColumns {
    acc: Option<[String; 3]>,
    acc_unit: Option<String>,
    gyr: Option<[String; 3]>,
    gyr_unit: Option<String>,
    mag: Option<[String; 3]>,
    left_axis: Option<String>,
}

/// The sensors of `csv` as `map` makes them, in the map's name order.
pub fn read(csv: &Path, map: &Path) -> Result<Vec<ImuSeries>, ImuFileError> {
    let map_text = std::fs::read_to_string(map).map_err(|source| ImuFileError::Read {
        path: map.to_path_buf(),
        source,
    })?;
    let m: SensorMap = toml::from_str(&map_text).map_err(|e| {
        let line = e.span().map_or(1, |s| {
            crate::formats::position::line_column(&map_text, s.start).0
        });
        ImuFileError::Line {
            path: map.to_path_buf(),
            line,
            message: e.message().to_string(),
        }
    })?;
    let bad_map = |message: String| ImuFileError::Line {
        path: map.to_path_buf(),
        line: 1,
        message,
    };
    if m.sensors.is_empty() {
        return Err(bad_map(
            "no [sensors.<name>] table: no sensor is mapped".into(),
        ));
    }
    let scale_time = match m.time_unit.as_deref() {
        None | Some("s") => 1.0,
        Some("ms") => 1e-3,
        Some("us") => 1e-6,
        Some(u) => return Err(bad_map(format!("time_unit {u:?}: s, ms or us"))),
    };
    match (&m.time, m.rate_hz) {
        (None, None) => return Err(bad_map("give rate_hz or a time column".into())),
        (_, Some(r)) if !super::xsens_mt::RATE_HZ.contains(&r) => {
            return Err(bad_map(format!("rate_hz {r}: 1 to 10000 Hz")))
        }
        _ => {}
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_path(csv)
        .map_err(|e| csv_error(csv, e))?;
    let mut records = reader.records();
    let header_rows = m.header_rows.unwrap_or(1);
    let mut names: Vec<String> = Vec::new();
    for _ in 0..header_rows {
        let row = records
            .next()
            .ok_or_else(|| ImuFileError::NoHeader {
                path: csv.to_path_buf(),
            })?
            .map_err(|e| csv_error(csv, e))?;
        for (c, f) in row.iter().enumerate() {
            if names.len() <= c {
                names.push(String::new());
            }
            let f = f.trim();
            if !f.is_empty() {
                names[c] = if names[c].is_empty() {
                    f.to_string()
                } else {
                    format!("{}/{f}", names[c])
                };
            }
        }
    }
    let column = |name: &str| -> Result<usize, ImuFileError> {
        names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| ImuFileError::Line {
                path: map.to_path_buf(),
                line: 1,
                message: format!(
                    "column {name:?} is not in {} (its columns: {})",
                    csv.display(),
                    names.join(", ")
                ),
            })
    };
    let three = |c: &Option<[String; 3]>| -> Result<Option<[usize; 3]>, ImuFileError> {
        match c {
            Some([x, y, z]) => Ok(Some([column(x)?, column(y)?, column(z)?])),
            None => Ok(None),
        }
    };
    let time_col = m.time.as_deref().map(column).transpose()?;
    struct Cols {
        acc: Option<[usize; 3]>,
        gyr: Option<[usize; 3]>,
        mag: Option<[usize; 3]>,
    }
    let cols: Vec<(String, Cols)> = m
        .sensors
        .iter()
        .map(|(name, s)| {
            Ok((
                name.clone(),
                Cols {
                    acc: three(&s.acc)?,
                    gyr: three(&s.gyr)?,
                    mag: three(&s.mag)?,
                },
            ))
        })
        .collect::<Result<_, ImuFileError>>()?;
    let mut out: Vec<ImuSeries> = cols
        .iter()
        .map(|(name, _)| ImuSeries::new(csv, name.clone()))
        .collect();
    for (k, record) in records.enumerate() {
        let row = record.map_err(|e| csv_error(csv, e))?;
        let line = row
            .position()
            .map_or(header_rows + k + 1, |p| p.line() as usize);
        let value = |c: usize| -> Result<f64, ImuFileError> {
            let f = row.get(c).unwrap_or("").trim();
            parse_f64(f)
                .filter(|v| v.is_finite())
                .ok_or_else(|| ImuFileError::Line {
                    path: csv.to_path_buf(),
                    line,
                    message: format!("{} {f:?} is not a finite number", names[c]),
                })
        };
        let vec3 = |c: Option<[usize; 3]>| -> Result<Option<[f64; 3]>, ImuFileError> {
            c.map(|c| Ok([value(c[0])?, value(c[1])?, value(c[2])?]))
                .transpose()
        };
        let t = match (time_col, m.rate_hz) {
            (Some(c), _) => value(c)? * scale_time,
            (None, Some(r)) => k as f64 / r,
            (None, None) => 0.0,
        };
        for ((_, c), s) in cols.iter().zip(out.iter_mut()) {
            if let Some(&last) = s.time_s.last() {
                if t <= last {
                    return Err(ImuFileError::Line {
                        path: csv.to_path_buf(),
                        line,
                        message: format!("time {t} s does not follow {last} s"),
                    });
                }
            }
            s.time_s.push(t);
            if let Some(a) = vec3(c.acc)? {
                s.acc.get_or_insert_with(Vec::new).push(a);
            }
            if let Some(g) = vec3(c.gyr)? {
                s.gyr.get_or_insert_with(Vec::new).push(g);
            }
            if let Some(v) = vec3(c.mag)? {
                s.mag.get_or_insert_with(Vec::new).push(v);
            }
        }
    }
    for (s, (name, _)) in out.iter_mut().zip(&cols) {
        if s.time_s.len() < 2 {
            return Err(ImuFileError::NoRows {
                path: csv.to_path_buf(),
            });
        }
        s.rate_hz = m.rate_hz.unwrap_or_else(|| s.measured_rate());
        s.gaps_counted();
        let spec = &m.sensors[name];
        if let Some(a) = &spec.left_axis {
            s.left_axis = Some(super::axis::unit_axis(a).ok_or_else(|| {
                bad_map(format!(
                    "sensors.{name}.left_axis {a:?}: x, -x, y, -y, z or -z"
                ))
            })?);
        }
        match spec.acc_unit.as_deref() {
            None => s.acc_units_from_gravity()?,
            Some("m/s2") | Some("m/s^2") | Some("m/s²") => {}
            Some("g") => {
                if let Some(a) = &mut s.acc {
                    for v in a.iter_mut() {
                        *v = v.map(|x| x * super::series::G);
                    }
                }
            }
            Some(u) => return Err(bad_map(format!("sensors.{name}.acc_unit {u:?}: m/s2 or g"))),
        }
        let deg = std::f64::consts::PI / 180.0;
        let scale = match spec.gyr_unit.as_deref() {
            Some("rad/s") => 1.0,
            Some("deg/s") | Some("°/s") => deg,
            Some(u) => {
                return Err(bad_map(format!(
                    "sensors.{name}.gyr_unit {u:?}: rad/s or deg/s"
                )))
            }
            None => {
                s.gyr_units_from_peak();
                1.0
            }
        };
        if let Some(g) = &mut s.gyr {
            for v in g.iter_mut() {
                *v = v.map(|x| x * scale);
            }
        }
    }
    Ok(out)
}

fn csv_error(path: &Path, e: csv::Error) -> ImuFileError {
    match e.position() {
        Some(p) => ImuFileError::Line {
            path: path.to_path_buf(),
            line: p.line() as usize,
            message: e.to_string(),
        },
        None => match e.into_kind() {
            csv::ErrorKind::Io(source) => ImuFileError::Read {
                path: path.to_path_buf(),
                source,
            },
            other => ImuFileError::Line {
                path: path.to_path_buf(),
                line: 1,
                message: format!("{other:?}"),
            },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(csv_text: &str, map_text: &str) -> (std::path::PathBuf, std::path::PathBuf) {
        let dir = std::env::temp_dir().join(format!(
            "stride-csv-map-{}-{}",
            std::process::id(),
            csv_text.len() + map_text.len()
        ));
        std::fs::create_dir_all(&dir).expect("dir");
        let (c, m) = (dir.join("imu.csv"), dir.join("map.toml"));
        std::fs::write(&c, csv_text).expect("csv");
        std::fs::write(&m, map_text).expect("map");
        (c, m)
    }

    const MAP: &str = "header_rows = 2\nrate_hz = 100.0\n[sensors.foot]\nacc = [\"s/ax\", \"s/ay\", \"s/az\"]\ngyr = [\"s/gx\", \"s/gy\", \"s/gz\"]\n";

    #[test]
    fn columns_named_by_two_header_rows_make_a_sensor_with_its_units_told() {
        let mut csv = "sensor,s,s,s,s,s,s\naxis,ax,ay,az,gx,gy,gz\n".to_string();
        for k in 0..20 {
            csv += &format!("{k},0,9.81,0,{},0,0\n", if k == 10 { 300.0 } else { 1.0 });
        }
        let (c, m) = files(&csv, MAP);
        let s = read(&c, &m).expect("reads");
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].sensor, "foot");
        assert_eq!(s[0].time_s.len(), 20);
        assert!((s[0].time_s[19] - 0.19).abs() < 1e-12);
        let g = s[0].gyr.as_ref().expect("gyr")[10][0];
        assert!((g - 300f64.to_radians()).abs() < 1e-9, "{g}");
        assert!(
            s[0].notes.iter().any(|n| n.contains("°/s")),
            "{:?}",
            s[0].notes
        );
    }

    #[test]
    fn a_missing_column_a_bad_value_and_an_unknown_key_are_named() {
        let csv = "sensor,s,s,s,s,s,s\naxis,ax,ay,az,gx,gy,gz\n0,0,9.81,0,0,0,0\n1,0,x,0,0,0,0\n";
        let (c, m) = files(csv, MAP);
        let e = read(&c, &m).expect_err("bad value").to_string();
        assert!(e.contains("imu.csv:4") && e.contains("s/ay"), "{e}");
        let (c, m) = files(csv, &MAP.replace("s/gz", "s/gw"));
        let e = read(&c, &m).expect_err("no column").to_string();
        assert!(e.contains("\"s/gw\"") && e.contains("s/gz"), "{e}");
        let (c, m) = files(csv, &format!("{MAP}colour = 1\n"));
        let e = read(&c, &m).expect_err("unknown key").to_string();
        assert!(e.contains("map.toml:") && e.contains("colour"), "{e}");
    }
}
