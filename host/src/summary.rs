//! The analysis summary between `stride analyze` (the writer, [`crate::session_analysis`]) and
//! `stride report` (the reader, [`crate::report`]): `metrics.json` ([`Metrics`]) and
//! `session.json` ([`Session`]), one set of types for both sides.
//!
//! The files' keys have always come out in alphabetical order (they were written through
//! `serde_json::Value`, whose maps are sorted), so each struct declares its fields in that order:
//! serde writes them as declared. Non-finite numbers are written as `null` (JSON has no NaN) and
//! read back as NaN; an optional value is `null` when absent, and a missing key is an error.
//!
//! [`read_metrics`] and [`read_session`] name the file and the field (`feet.left.stances`) of
//! whatever is missing or of the wrong type.

use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};

/// `metrics.json`: what the analysis of a recording found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Per foot and component, the hub's GRF against the reference's over its full stances;
    /// None without a reference.
    #[serde(deserialize_with = "null_or")]
    pub agreement_with_reference: Option<Vec<Agreement>>,
    pub body: Body,
    /// None without a complete stride.
    #[serde(deserialize_with = "null_or")]
    pub cadence_steps_per_min: Option<f64>,
    pub calibrated_frames: usize,
    #[serde(deserialize_with = "nan_if_null")]
    pub duration_s: f64,
    pub feet: Feet,
    pub frames: usize,
    pub notes: Vec<String>,
}

/// The recorded body (None where the hub did not say or said something not finite).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    #[serde(deserialize_with = "null_or")]
    pub height_m: Option<f64>,
    #[serde(deserialize_with = "null_or")]
    pub mass_kg: Option<f64>,
}

/// Gait parameters per foot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Feet {
    pub left: FootMetrics,
    pub right: FootMetrics,
}

/// One foot's gait parameters (None where no cycle or stance gave a value).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FootMetrics {
    #[serde(deserialize_with = "null_or")]
    pub knee_flexion_rom_deg: Option<MeanSd>,
    #[serde(deserialize_with = "null_or")]
    pub peak_vertical_grf: Option<MeanSd>,
    /// `%BW`, or `N` without a body mass.
    pub peak_vertical_grf_unit: String,
    #[serde(deserialize_with = "null_or")]
    pub stance_percent_of_cycle: Option<MeanSd>,
    /// Full stances the hub's contact detection found.
    pub stances: usize,
    #[serde(deserialize_with = "null_or")]
    pub stride_time_s: Option<MeanSd>,
}

/// Mean and sample standard deviation of `n` values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeanSd {
    #[serde(deserialize_with = "nan_if_null")]
    pub mean: f64,
    pub n: usize,
    #[serde(deserialize_with = "nan_if_null")]
    pub sd: f64,
}

impl MeanSd {
    /// Of `v`; None if it is empty.
    pub fn of(v: &[f64]) -> Option<MeanSd> {
        if v.is_empty() {
            return None;
        }
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        let sd = if v.len() > 1 {
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        Some(MeanSd {
            mean: m,
            n: v.len(),
            sd,
        })
    }
}

/// One foot's and component's agreement with the reference (see [`stride_lab::metrics`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Agreement {
    /// [`stride_lab::metrics::category`] of `rho`.
    pub category: String,
    /// `vertical`, `anteroposterior` or `mediolateral`.
    pub component: String,
    /// `right` or `left`.
    pub foot: String,
    #[serde(deserialize_with = "nan_if_null")]
    pub magnitude_percent: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub phase_percent: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub rho: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub rmsd: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub rrmsd_percent: f64,
    pub stances: usize,
    /// `rmsd`'s unit: `%BW`, or `N` without a body mass.
    pub unit: String,
}

/// `session.json`: the recording's health and provenance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Session {
    pub corrupt: u64,
    /// What the hub said about itself; None if it never did.
    #[serde(deserialize_with = "null_or")]
    pub device: Option<Device>,
    pub ended_cleanly: bool,
    pub frames: usize,
    /// What the file held and what had to be skipped, in words.
    pub integrity: String,
    pub lost: u64,
    pub notes: Vec<String>,
    pub per_second: PerSecond,
    pub recording: String,
    pub schema_mismatch: u64,
    pub sensors: Vec<SensorTotals>,
}

/// The hub's identity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Device {
    pub board: String,
    pub firmware: String,
    pub frame_rate_hz: u16,
    pub protocol: u8,
    pub sample_rate_hz: u16,
    pub sensors_present: u32,
}

/// Counts per second of the recorder's clock, one row per second in the order of `columns`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerSecond {
    pub columns: Vec<String>,
    /// One row per second in which something arrived, in the order of `columns`.
    pub rows: Vec<Vec<u64>>,
}

/// The names of [`PerSecond`]'s columns: the second of the recorder's clock, then its counts.
/// (Before `second` was a column, a row's index was its second; [`PerSecond::second`] reads
/// both.)
pub const PER_SECOND_COLUMNS: [&str; 5] = ["second", "frames", "lost", "corrupt", "sensor_flags"];

impl PerSecond {
    /// Row `i`'s second of the recorder's clock.
    pub fn second(&self, i: usize) -> u64 {
        match self.column("second") {
            Some(k) => self.rows[i].get(k).copied().unwrap_or(i as u64),
            None => i as u64,
        }
    }

    /// Each row's value in the column `name` (0 where a row is short); None without the column.
    pub fn values(&self, name: &str) -> Option<Vec<u64>> {
        let k = self.column(name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r.get(k).copied().unwrap_or(0))
                .collect(),
        )
    }

    fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

/// Frames in which the hub flagged one sensor, by condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorTotals {
    pub failed: u64,
    pub mag_disturbed: u64,
    pub saturated: u64,
    pub segment: String,
    pub stale: u64,
}

/// Why a summary file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SummaryError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Not JSON.
    #[error("{}:{line}: {source}", path.display())]
    Syntax {
        path: PathBuf,
        line: usize,
        source: serde_json::Error,
    },
    /// JSON, but a field is missing or of the wrong type; `field` is its path
    /// (`feet.left.stances`, `agreement_with_reference[2].rho`).
    #[error("{}:{line}: field {field}: {source}", path.display())]
    Field {
        path: PathBuf,
        line: usize,
        field: String,
        source: serde_json::Error,
    },
}

/// Writes `metrics.json` as `stride analyze` always has (pretty-printed).
pub fn metrics_json(m: &Metrics) -> String {
    serde_json::to_string_pretty(m).unwrap_or_default()
}

/// Writes `session.json` as `stride analyze` always has (compact).
pub fn session_json(s: &Session) -> String {
    serde_json::to_string(s).unwrap_or_default()
}

/// Reads a `metrics.json`.
pub fn read_metrics(path: &Path) -> Result<Metrics, SummaryError> {
    read(path)
}

/// Reads a `session.json`.
pub fn read_session(path: &Path) -> Result<Session, SummaryError> {
    read(path)
}

fn read<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, SummaryError> {
    let text = std::fs::read_to_string(path).map_err(|source| SummaryError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path)
}

/// Parses a summary file's `text`; `path` names it in errors.
pub fn parse<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, SummaryError> {
    serde_json::from_str(text).map_err(|source| {
        let path = path.to_path_buf();
        let line = source.line();
        if source.classify() != serde_json::error::Category::Data {
            return SummaryError::Syntax { path, line, source };
        }
        let field = field_at(text, line, source.column(), &source.to_string());
        SummaryError::Field {
            path,
            line,
            field,
            source,
        }
    })
}

/// `null` as None; unlike serde's default for an `Option` field, a missing one is an error.
fn null_or<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    Option::<T>::deserialize(d)
}

/// `null` as NaN, a number as itself.
fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The path of the field a data error at (`line`, `column`) of `text` is about: the key path
/// of the value being read there, and for a missing field the object's path with the field's
/// name (from serde's "missing field `…`").
fn field_at(text: &str, line: usize, column: usize, message: &str) -> String {
    enum Level {
        Object { key: Option<String>, in_key: bool },
        Array { index: usize },
    }
    // The byte offset of the error: serde_json's column counts bytes from 1.
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let end = (start + column.saturating_sub(1)).min(text.len());
    let mut stack: Vec<Level> = Vec::new();
    let mut chars = text[..end].chars();
    while let Some(c) = chars.next() {
        match c {
            '{' => stack.push(Level::Object {
                key: None,
                in_key: true,
            }),
            '[' => stack.push(Level::Array { index: 0 }),
            '}' | ']' => {
                stack.pop();
            }
            ':' => {
                if let Some(Level::Object { in_key, .. }) = stack.last_mut() {
                    *in_key = false;
                }
            }
            ',' => match stack.last_mut() {
                Some(Level::Object { in_key, .. }) => *in_key = true,
                Some(Level::Array { index }) => *index += 1,
                None => {}
            },
            '"' => {
                let mut s = String::new();
                while let Some(c) = chars.next() {
                    match c {
                        '"' => break,
                        '\\' => {
                            if let Some(e) = chars.next() {
                                s.push(e);
                            }
                        }
                        c => s.push(c),
                    }
                }
                if let Some(Level::Object { key, in_key: true }) = stack.last_mut() {
                    *key = Some(s);
                }
            }
            _ => {}
        }
    }
    let missing = message
        .strip_prefix("missing field `")
        .and_then(|r| r.split('`').next());
    // A missing field is the object's own: its last key is the one before it.
    if missing.is_some() {
        if let Some(Level::Object { key, .. }) = stack.last_mut() {
            *key = None;
        }
    }
    let mut path = String::new();
    for level in &stack {
        match level {
            Level::Object {
                key: Some(k),
                in_key: false,
            } => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Level::Object { .. } => {}
            Level::Array { index } => path.push_str(&format!("[{index}]")),
        }
    }
    if let Some(name) = missing {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(name);
    }
    if path.is_empty() {
        "(the top level)".into()
    } else {
        path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics() -> Metrics {
        let foot = |stances| FootMetrics {
            knee_flexion_rom_deg: MeanSd::of(&[49.0, 50.5]),
            peak_vertical_grf: MeanSd::of(&[120.0]),
            peak_vertical_grf_unit: "%BW".into(),
            stance_percent_of_cycle: None,
            stances,
            stride_time_s: MeanSd::of(&[1.1, 1.0, 1.2]),
        };
        Metrics {
            agreement_with_reference: Some(vec![Agreement {
                category: "excellent".into(),
                component: "vertical".into(),
                foot: "right".into(),
                magnitude_percent: -1.25e-14,
                phase_percent: f64::NAN,
                rho: 0.99,
                rmsd: 2.5,
                rrmsd_percent: 3.0,
                stances: 4,
                unit: "%BW".into(),
            }]),
            body: Body {
                height_m: Some(1.75),
                mass_kg: None,
            },
            cadence_steps_per_min: Some(108.87828483096979),
            calibrated_frames: 4439,
            duration_s: 18.491,
            feet: Feet {
                left: foot(15),
                right: foot(14),
            },
            frames: 4800,
            notes: vec!["a \"quoted\" note".into()],
        }
    }

    #[test]
    fn the_files_keep_their_keys_sorted_as_they_always_were() {
        // As written before the types: through serde_json::Value, whose maps sort their keys.
        let m = metrics();
        let value = serde_json::to_value(&m).expect("value");
        assert_eq!(
            metrics_json(&m),
            serde_json::to_string_pretty(&value).expect("text")
        );
        let s = Session {
            corrupt: 1,
            device: Some(Device {
                board: "qemu".into(),
                firmware: "0.1.0".into(),
                frame_rate_hz: 240,
                protocol: 1,
                sample_rate_hz: 1000,
                sensors_present: 131071,
            }),
            ended_cleanly: true,
            frames: 10,
            integrity: "fine".into(),
            lost: 2,
            notes: vec![],
            per_second: PerSecond {
                columns: PER_SECOND_COLUMNS.map(String::from).to_vec(),
                rows: vec![vec![0, 1, 2, 3, 4]],
            },
            recording: "walk.rec".into(),
            schema_mismatch: 0,
            sensors: vec![SensorTotals {
                failed: 0,
                mag_disturbed: 3,
                saturated: 0,
                segment: "pelvis".into(),
                stale: 0,
            }],
        };
        let value = serde_json::to_value(&s).expect("value");
        assert_eq!(session_json(&s), value.to_string());
    }

    #[test]
    fn metrics_read_back_as_written_with_nan_for_null() {
        let m = metrics();
        let back: Metrics = parse(&metrics_json(&m), Path::new("metrics.json")).expect("reads");
        let a = &back.agreement_with_reference.as_ref().expect("rows")[0];
        assert!(a.phase_percent.is_nan());
        let mut m2 = m.clone();
        m2.agreement_with_reference = None;
        let mut b2 = back.clone();
        b2.agreement_with_reference = None;
        assert_eq!(b2, m2);
    }

    #[test]
    fn a_missing_or_wrong_field_is_named_with_the_file() {
        let text = metrics_json(&metrics());
        let wrong = text.replacen("\"stances\": 15", "\"stances\": \"many\"", 1);
        let e = parse::<Metrics>(&wrong, Path::new("out/metrics.json")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("out/metrics.json:") && msg.contains("field feet.left.stances:"),
            "{msg}"
        );
        let missing = text.replacen("\"mass_kg\": null", "\"mass\": null", 1);
        let msg = parse::<Metrics>(&missing, Path::new("m.json"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("field body.mass_kg:"), "{msg}");
        let row = text.replacen("\"rho\": 0.99", "\"rho\": true", 1);
        let msg = parse::<Metrics>(&row, Path::new("m.json"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("field agreement_with_reference[0].rho:"),
            "{msg}"
        );
        let msg = parse::<Metrics>("{\"frames\": ", Path::new("m.json"))
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("m.json:1: "), "{msg}");
    }
}
