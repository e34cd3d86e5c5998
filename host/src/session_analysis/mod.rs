//! Analysis of a recording: joint angles, the hub's GRF&M, gait events, gait parameters, session
//! health, agreement with a reference GRF, and — through [`kinetics_from_frames`] — the host's
//! musculoskeletal kinetics. Writes what `stride report` reads (the summary's types are in
//! [`crate::summary`]).
//!
//! - [`gait`]: joint angles, stances, gait events and parameters;
//! - [`kinetics`]: the host pipeline's kinetics as OpenSim tables;
//! - [`agreement`]: the hub's GRF against a reference;
//! - [`session`]: the recording's health and provenance.

mod agreement;
pub mod gait;
pub mod kinetics;
pub mod session;

pub use gait::hub_stances;
pub use kinetics::{
    kinetics_from_frames, load_model, Kinetics, KineticsUnavailable, ModelUnusable, UserModel,
};
pub use session::session_summary;

use crate::export;
use crate::recording::Recording;
use crate::summary::{self, Body, Feet, Metrics};
use std::path::{Path, PathBuf};
use stride_core::body::BodyDimensions;
use stride_lab::atomic;
use stride_lab::gait as lab_gait;
use stride_lab::FormatError;

/// Vertical force above which a reference force plate counts as contact, N.
pub const CONTACT_THRESHOLD_N: f64 = 20.0;
pub const GRAVITY: f64 = stride_core::imu::STANDARD_GRAVITY_F64;

/// Why a recording could not be analysed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnalysisError {
    #[error(
        "{}: none of its {frames} frames is calibrated (no N-pose calibration): nothing to analyse",
        path.display()
    )]
    NotCalibrated { path: PathBuf, frames: usize },
    #[error("writing {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The reference GRF file.
    #[error(transparent)]
    Reference(#[from] FormatError),
    /// A table this analysis wrote itself lacks a column it needs.
    #[error("internal: no {0} column")]
    MissingColumn(&'static str),
}

/// What was written.
pub struct Outputs {
    pub written: Vec<PathBuf>,
    pub notes: Vec<String>,
    pub metrics: Metrics,
}

/// The files of one analysis folder, in the order they are written (each atomically, by
/// [`stride_lab::atomic`]).
struct Folder<'a> {
    out: &'a Path,
    written: Vec<PathBuf>,
}

impl Folder<'_> {
    /// Writes `name` with `write` and lists it.
    fn write(
        &mut self,
        name: &str,
        write: impl FnOnce(&Path) -> std::io::Result<()>,
    ) -> Result<(), AnalysisError> {
        let path = self.out.join(name);
        write(&path).map_err(|source| AnalysisError::Write {
            path: path.clone(),
            source,
        })?;
        self.written.push(path);
        Ok(())
    }
}

/// Runs the analysis of `rec` into `out` (which exists). `progress(done, total, stage)`.
pub fn analyze(
    rec: &Recording,
    out: &Path,
    reference: Option<&Path>,
    model: Option<&UserModel>,
    progress: &mut dyn FnMut(u64, u64, &str),
) -> Result<Outputs, AnalysisError> {
    let frames = &rec.decoded.frames;
    let cal = export::calibrated(frames);
    if cal.is_empty() {
        return Err(AnalysisError::NotCalibrated {
            path: rec.path.clone(),
            frames: frames.len(),
        });
    }
    let body = rec
        .decoded
        .device
        .as_ref()
        .map(|d| d.body)
        .unwrap_or(BodyDimensions {
            height_m: f32::NAN,
            mass_kg: f32::NAN,
        });
    let bw = body.mass_kg as f64 * GRAVITY;
    let mut folder = Folder {
        out,
        written: Vec::new(),
    };
    let mut notes = Vec::new();
    let total = cal.len() as u64 * 3;

    let angles = gait::joint_angles(&cal, total, progress);
    folder.write("joint_angles.mot", |p| angles.write(p))?;
    let grf = export::hub_grf(&cal);
    folder.write("hub_grf.mot", |p| grf.write(p))?;
    progress(cal.len() as u64 * 2, total, "hub GRF&M");

    // Gait events from the hub's contact detection, and the gait parameters over them.
    let st = [hub_stances(&cal, 0), hub_stances(&cal, 1)];
    folder.write("gait_events.csv", |p| {
        atomic::write_bytes(p, gait::gait_events_csv(&st))
    })?;
    let feet = Feet {
        right: gait::foot_metrics(&st[0], 0, &grf, &angles, bw)?,
        left: gait::foot_metrics(&st[1], 1, &grf, &angles, bw)?,
    };
    let strides: Vec<f64> = st
        .iter()
        .flat_map(|s| lab_gait::cycles(s).into_iter().map(|(a, b)| b - a))
        .collect();
    let cadence = if strides.is_empty() {
        None
    } else {
        Some(120.0 / (strides.iter().sum::<f64>() / strides.len() as f64))
    };

    // Kinetics from the host's pipeline.
    match kinetics_from_frames(&cal, &body, model) {
        Kinetics::Tables(tables, warned) => {
            for (name, table) in tables {
                folder.write(&name, |p| table.write(p))?;
            }
            notes.extend(warned);
        }
        Kinetics::NotAvailable(why) => notes.push(why.to_string()),
    }
    progress(total, total, "kinetics");

    let agreement_rows = match reference {
        Some(r) => Some(agreement::reference_agreement(
            r,
            &grf,
            bw,
            &mut folder,
            &mut notes,
        )?),
        None => None,
    };

    let t = &grf.time;
    let metrics = Metrics {
        agreement_with_reference: agreement_rows,
        body: Body {
            height_m: finite(body.height_m),
            mass_kg: finite(body.mass_kg),
        },
        cadence_steps_per_min: cadence,
        calibrated_frames: cal.len(),
        duration_s: t[t.len() - 1] - t[0],
        feet,
        frames: frames.len(),
        notes: notes.clone(),
    };
    folder.write("metrics.json", |p| {
        atomic::write_bytes(p, summary::metrics_json(&metrics))
    })?;
    folder.write("session.json", |p| {
        atomic::write_bytes(p, summary::session_json(&session_summary(rec)))
    })?;
    Ok(Outputs {
        written: folder.written,
        notes,
        metrics,
    })
}

/// Forces' unit: %BW with a body weight, else N.
fn unit(bw: f64) -> &'static str {
    if bw.is_finite() {
        "%BW"
    } else {
        "N"
    }
}

fn finite(v: f32) -> Option<f64> {
    v.is_finite().then_some(v as f64)
}
