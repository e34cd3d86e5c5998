//! `stride eval imu --gaitmap <folder> --map <toml>`: the hub's foot-worn gait analysis
//! ([`stride_core::foot`]) on real foot sensors against a motion-capture stride reference, as
//! gaitmap's example data give it (`imu_sample.csv` read through a sensor map;
//! `stride_events_sample.csv`: each stride's still instants, initial contact and toe-off in IMU
//! samples; `position_sample.csv` and `orientation_sample.csv`: each stride's heel path and
//! foot orientation from the markers).
//!
//! A reference stride is found when a stride of the same foot has the same swing: its toe-off
//! and initial contact within [`MATCH_S`] of the reference's (the still instants that bound a
//! stride are defined differently by the two — the smallest angular rate here, the smallest
//! marker velocity there — and may lie 0.1–0.2 s apart in a long foot-flat); for the strides
//! found, the events' timing, the stride length and the foot's whole rotation from rest to
//! rest are compared.

use crate::EvalError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use stride_core::foot::{FootTracker, RestParams, Stride};
use stride_core::math::Vec3;
use stride_lab::formats::imu::csv_map;

/// A stride matches a reference stride when its toe-off and initial contact lie this close to
/// the reference's, s (a tenth of a swing: another swing is a stride away).
pub const MATCH_S: f64 = 0.05;

/// One reference stride.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceStride {
    pub foot: String,
    /// Still instant to still instant, initial contact and toe-off, s.
    pub start_s: f64,
    pub end_s: f64,
    pub initial_contact_s: f64,
    pub toe_off_s: f64,
    /// Heel displacement's horizontal length, m; the foot's rotation from start to end, rad.
    pub length_m: Option<f64>,
    pub rotation_rad: Option<f64>,
}

/// A figure's errors over the strides found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Errors {
    pub n: usize,
    /// Mean of the signed errors, of their absolute values, and the largest absolute.
    pub mean: f64,
    pub mean_abs: f64,
    pub max_abs: f64,
}

impl Errors {
    fn of(e: &[f64]) -> Errors {
        let n = e.len();
        if n == 0 {
            return Errors {
                n,
                mean: f64::NAN,
                mean_abs: f64::NAN,
                max_abs: f64::NAN,
            };
        }
        Errors {
            n,
            mean: e.iter().sum::<f64>() / n as f64,
            mean_abs: e.iter().map(|v| v.abs()).sum::<f64>() / n as f64,
            max_abs: e.iter().map(|v| v.abs()).fold(0.0, f64::max),
        }
    }
}

/// The evaluation's figures.
#[derive(Clone, Debug)]
pub struct FootReport {
    pub folder: PathBuf,
    /// Per foot: the strides the hub's code found.
    pub strides: BTreeMap<String, Vec<Stride>>,
    pub reference: Vec<ReferenceStride>,
    /// Reference strides matched, and detected strides that match none.
    pub found: usize,
    pub unmatched_detected: usize,
    pub initial_contact_ms: Errors,
    pub toe_off_ms: Errors,
    pub length_m: Errors,
    pub rotation_deg: Errors,
    pub notes: Vec<String>,
}

impl FootReport {
    /// The share of the reference's strides found.
    pub fn found_fraction(&self) -> f64 {
        self.found as f64 / self.reference.len().max(1) as f64
    }
}

fn problem(folder: &Path, message: impl Into<String>) -> EvalError {
    EvalError::ImuReference {
        folder: folder.to_path_buf(),
        message: message.into(),
    }
}

/// Runs the evaluation on gaitmap's example folder `folder` with the sensor map `map` (sensor
/// names are stride's foot segments, `left_foot` and `right_foot`, each with its `left_axis`).
pub fn evaluate_foot(folder: &Path, map: &Path) -> Result<FootReport, EvalError> {
    let sensors = csv_map::read(&folder.join("imu_sample.csv"), map)?;
    let mut notes = Vec::new();
    let mut strides = BTreeMap::new();
    let mut rate = 0.0;
    for s in &sensors {
        let foot = match s.sensor.as_str() {
            "left_foot" => "left",
            "right_foot" => "right",
            other => {
                return Err(problem(
                    folder,
                    format!("sensor {other:?}: the map's sensors must be left_foot and right_foot"),
                ))
            }
        };
        let left = s.left_axis.ok_or_else(|| {
            problem(
                folder,
                format!("sensor {}: the map gives no left_axis", s.sensor),
            )
        })?;
        let (Some(acc), Some(gyr)) = (&s.acc, &s.gyr) else {
            return Err(problem(
                folder,
                format!("sensor {}: needs acc and gyr", s.sensor),
            ));
        };
        notes.extend(s.notes.iter().map(|n| format!("{}: {n}", s.sensor)));
        rate = s.rate_hz;
        let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32);
        let mut tracker = FootTracker::new(v(left), RestParams::default());
        let mut found = Vec::new();
        for k in 0..s.time_s.len() {
            let dt = if k == 0 {
                1.0 / s.rate_hz
            } else {
                s.time_s[k] - s.time_s[k - 1]
            };
            if let Some(stride) = tracker.push(v(acc[k]), v(gyr[k]), dt as f32) {
                found.push(stride);
            }
        }
        found.extend(tracker.finish());
        strides.insert(foot.to_string(), found);
    }
    let reference = read_reference(folder, rate)?;
    let (mut ic, mut tc, mut len, mut rot) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut found = 0usize;
    let mut used: BTreeMap<String, Vec<bool>> = strides
        .iter()
        .map(|(f, s)| (f.clone(), vec![false; s.len()]))
        .collect();
    for r in &reference {
        let Some(ours) = strides.get(&r.foot) else {
            continue;
        };
        let m = ours.iter().position(|s| {
            (s.toe_off_s as f64 - r.toe_off_s).abs() < MATCH_S
                && (s.initial_contact_s as f64 - r.initial_contact_s).abs() < MATCH_S
        });
        let Some(i) = m else { continue };
        found += 1;
        if let Some(u) = used.get_mut(&r.foot) {
            u[i] = true;
        }
        let s = &ours[i];
        if s.initial_contact_s.is_finite() {
            ic.push((s.initial_contact_s as f64 - r.initial_contact_s) * 1e3);
        }
        if s.toe_off_s.is_finite() {
            tc.push((s.toe_off_s as f64 - r.toe_off_s) * 1e3);
        }
        if let Some(l) = r.length_m {
            len.push(s.length_m as f64 - l);
        }
        if let Some(a) = r.rotation_rad {
            rot.push((s.rotation_rad as f64 - a).to_degrees());
        }
    }
    let unmatched_detected = used.values().flatten().filter(|u| !**u).count();
    Ok(FootReport {
        folder: folder.to_path_buf(),
        strides,
        reference,
        found,
        unmatched_detected,
        initial_contact_ms: Errors::of(&ic),
        toe_off_ms: Errors::of(&tc),
        length_m: Errors::of(&len),
        rotation_deg: Errors::of(&rot),
        notes,
    })
}

/// A CSV's rows as strings, the header row first.
fn rows(path: &Path) -> Result<Vec<Vec<String>>, EvalError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_path(path)
        .map_err(|e| problem(path, e.to_string()))?;
    reader
        .records()
        .map(|r| {
            r.map(|r| r.iter().map(|f| f.trim().to_string()).collect())
                .map_err(|e| problem(path, e.to_string()))
        })
        .collect()
}

/// Per (sensor, stride) of a per-sample reference file: the first and the last row's values.
type FirstLast = BTreeMap<(String, String), (Vec<f64>, Vec<f64>)>;

/// The reference strides of `folder`, times from IMU samples at `rate`.
fn read_reference(folder: &Path, rate: f64) -> Result<Vec<ReferenceStride>, EvalError> {
    let path = folder.join("stride_events_sample.csv");
    let table = rows(&path)?;
    let header = table.first().ok_or_else(|| problem(&path, "empty"))?;
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| problem(&path, format!("no column {name}")))
    };
    let (id, foot, start, end, ic, tc) = (
        col("s_id")?,
        col("foot")?,
        col("start")?,
        col("end")?,
        col("ic")?,
        col("tc")?,
    );
    let num = |row: &[String], c: usize, line: usize| -> Result<f64, EvalError> {
        row.get(c)
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| problem(&path, format!("line {line}: {} is not a number", header[c])))
    };
    // Per (sensor, stride): the heel's last position and the first and last orientations.
    let ends = |file: &str, cols: &[&str]| -> Result<FirstLast, EvalError> {
        let p = folder.join(file);
        let t = rows(&p)?;
        let h = t.first().ok_or_else(|| problem(&p, "empty"))?;
        let idx: Vec<usize> = cols
            .iter()
            .map(|c| {
                h.iter()
                    .position(|x| x == c)
                    .ok_or_else(|| problem(&p, format!("no column {c}")))
            })
            .collect::<Result<_, _>>()?;
        let mut out: FirstLast = BTreeMap::new();
        for (line, r) in t.iter().enumerate().skip(1) {
            let v: Vec<f64> = idx
                .iter()
                .map(|&c| {
                    r.get(c).and_then(|x| x.parse().ok()).ok_or_else(|| {
                        problem(&p, format!("line {}: {} is not a number", line + 1, h[c]))
                    })
                })
                .collect::<Result<_, _>>()?;
            let key = (r[0].clone(), r[1].clone());
            let e = out.entry(key).or_insert_with(|| (v.clone(), v.clone()));
            e.1 = v;
        }
        Ok(out)
    };
    let positions = ends("position_sample.csv", &["pos_x", "pos_y", "pos_z"])?;
    let orientations = ends("orientation_sample.csv", &["q_x", "q_y", "q_z", "q_w"])?;
    let mut out = Vec::new();
    for (n, row) in table.iter().enumerate().skip(1) {
        let line = n + 1;
        let f = row.get(foot).cloned().unwrap_or_default();
        let key = (
            format!("{f}_sensor"),
            row.get(id).cloned().unwrap_or_default(),
        );
        let length_m = positions.get(&key).map(|(_, last)| last[0].hypot(last[1]));
        let rotation_rad = orientations.get(&key).map(|(a, b)| {
            let qa = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                a[3], a[0], a[1], a[2],
            ));
            let qb = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                b[3], b[0], b[1], b[2],
            ));
            qa.angle_to(&qb)
        });
        out.push(ReferenceStride {
            foot: f,
            start_s: num(row, start, line)? / rate,
            end_s: num(row, end, line)? / rate,
            initial_contact_s: num(row, ic, line)? / rate,
            toe_off_s: num(row, tc, line)? / rate,
            length_m,
            rotation_rad,
        });
    }
    Ok(out)
}
