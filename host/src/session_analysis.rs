//! Analysis of a recording: joint angles, the hub's GRF&M, gait events, gait parameters, session
//! health, agreement with a reference GRF, and — through [`kinetics_from_frames`] — the host's
//! musculoskeletal kinetics. Writes what `stride report` reads (the summary's types are in
//! [`crate::summary`]).

use crate::export::{self, GRF_PREFIX};
use crate::kinetics::mapping::{Mapping, MappingError};
use crate::kinetics::{imu_kinetics, KineticsError, KineticsOptions};
use crate::recording::Recording;
use crate::summary::{
    self, Agreement, Body, Feet, FootMetrics, MeanSd, Metrics, PerSecond, SensorTotals, Session,
    PER_SECOND_COLUMNS,
};
use std::path::{Path, PathBuf};
use stride_core::body::{BodyDimensions, Segment};
use stride_core::protocol::{Contact, SegmentFrame};
use stride_lab::formats::storage::Table;
use stride_lab::gait::{self, Stance};
use stride_lab::metrics::{agreement, category, resample};
use stride_lab::FormatError;
use stride_msk::OsimError;

/// Vertical force above which a reference force plate counts as contact, N.
pub const CONTACT_THRESHOLD_N: f64 = 20.0;
pub const GRAVITY: f64 = 9.80665;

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

/// Why there are no kinetics for a recording (shown in the summary and the report).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KineticsUnavailable {
    #[error("kinetics: {0}")]
    Model(#[from] OsimError),
    #[error("kinetics: {0}")]
    Mapping(#[from] MappingError),
    #[error("kinetics: {0}")]
    Run(#[from] KineticsError),
}

/// What the host's musculoskeletal pipeline produced for a recording.
pub enum Kinetics {
    /// OpenSim tables to write (file name, table): inverse dynamics, muscle forces, joint
    /// reaction forces, predicted GRF&M.
    Tables(Vec<(String, Table)>),
    /// Why there is nothing.
    NotAvailable(KineticsUnavailable),
}

/// Kinetics from the recording's calibrated frames with the host pipeline
/// ([`crate::kinetics`]): the model (`model`, else stride's built-in lower-limb model scaled to
/// the recorded body) fitted to the segment orientations, inverse dynamics, muscle recruitment
/// with foot contact actuators (predicted GRF&M) and joint reaction forces. Writes the fitted
/// coordinates, muscle forces, joint reactions and the predicted GRF&M as OpenSim tables.
pub fn kinetics_from_frames(
    frames: &[&SegmentFrame],
    body: &BodyDimensions,
    model: Option<&Path>,
) -> Kinetics {
    match kinetics_tables(frames, body, model) {
        Ok(tables) => Kinetics::Tables(tables),
        Err(why) => Kinetics::NotAvailable(why),
    }
}

fn kinetics_tables(
    frames: &[&SegmentFrame],
    body: &BodyDimensions,
    model: Option<&Path>,
) -> Result<Vec<(String, Table)>, KineticsUnavailable> {
    let model = match model {
        Some(p) => stride_msk::model::Model::from_file(p)?,
        None => stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(
            body.height_m as f64,
            body.mass_kg as f64,
        )),
    };
    let mapping = Mapping::default_for(&model)?;
    let owned: Vec<SegmentFrame> = frames.iter().map(|f| **f).collect();
    let opts = KineticsOptions {
        height_m: (body.height_m > 0.0).then_some(body.height_m as f64),
        ..KineticsOptions::default()
    };
    let mut warnings = Vec::new();
    let time = |f: &SegmentFrame| f.t.micros as f64 * 1e-6;
    let (kin, k) = imu_kinetics(
        &model,
        &mapping,
        &owned,
        &time,
        body.mass_kg as f64,
        &opts,
        &mut warnings,
    )?;
    let table = |name: &str, labels: Vec<String>, rows: Vec<Vec<f64>>, deg: bool| Table {
        name: name.into(),
        in_degrees: deg,
        labels,
        time: k.times.clone(),
        rows,
    };
    let coords = Table {
        name: "Coordinates".into(),
        in_degrees: true,
        labels: model.coordinates.iter().map(|c| c.name.clone()).collect(),
        time: kin.motion.times.clone(),
        rows: kin
            .motion
            .q
            .iter()
            .map(|q| {
                q.iter()
                    .zip(&model.coordinates)
                    .map(|(v, c)| {
                        if c.motion == stride_msk::model::MotionType::Rotational {
                            v.to_degrees()
                        } else {
                            *v
                        }
                    })
                    .collect()
            })
            .collect(),
    };
    let mut jr_labels = Vec::new();
    for j in &k.joints {
        for c in [
            "force_ap", "force_pd", "force_ml", "moment_x", "moment_y", "moment_z",
        ] {
            jr_labels.push(format!("{j}_{c}"));
        }
    }
    let jr_rows = k
        .reactions
        .iter()
        .map(|r| {
            r.iter()
                .flat_map(|j| j.force.into_iter().chain(j.moment))
                .collect()
        })
        .collect();
    let mut grf_labels = Vec::new();
    for p in GRF_PREFIX {
        for c in [
            "force_vx", "force_vy", "force_vz", "force_px", "force_py", "force_pz", "torque_x",
            "torque_y", "torque_z",
        ] {
            grf_labels.push(format!("{p}{c}"));
        }
    }
    let grf_rows = k
        .feet
        .iter()
        .map(|feet| {
            feet.iter()
                .flat_map(|f| {
                    let cop = if f.cop.x.is_finite() {
                        f.cop
                    } else {
                        nalgebra::Vector3::zeros()
                    };
                    [
                        f.force.x,
                        f.force.y,
                        f.force.z,
                        cop.x,
                        cop.y,
                        cop.z,
                        0.0,
                        f.free_moment,
                        0.0,
                    ]
                })
                .collect()
        })
        .collect();
    Ok(vec![
        ("model_coordinates.mot".into(), coords),
        (
            "muscle_forces.sto".into(),
            table(
                "MuscleForces",
                k.muscle_names.clone(),
                k.muscle_forces.clone(),
                false,
            ),
        ),
        (
            "joint_reactions.sto".into(),
            table("JointReactions", jr_labels, jr_rows, false),
        ),
        (
            "predicted_grf.mot".into(),
            table("PredictedGRF", grf_labels, grf_rows, false),
        ),
    ])
}

/// What was written.
pub struct Outputs {
    pub written: Vec<PathBuf>,
    pub notes: Vec<String>,
    pub metrics: Metrics,
}

/// One foot's stances from the hub's contact states.
pub fn hub_stances(frames: &[&SegmentFrame], foot: usize) -> Vec<Stance> {
    let t: Vec<f64> = frames.iter().map(|f| f.t.micros as f64 * 1e-6).collect();
    let c: Vec<bool> = frames
        .iter()
        .map(|f| f.feet[foot].contact == Contact::Stance)
        .collect();
    gait::stances(&t, &c)
}

/// The files of one analysis folder, in the order they are written.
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
    model: Option<&Path>,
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

    let angles = joint_angles(&cal, total, progress);
    folder.write("joint_angles.mot", |p| angles.write(p))?;
    let grf = export::hub_grf(&cal);
    folder.write("hub_grf.mot", |p| grf.write(p))?;
    progress(cal.len() as u64 * 2, total, "hub GRF&M");

    // Gait events from the hub's contact detection, and the gait parameters over them.
    let st = [hub_stances(&cal, 0), hub_stances(&cal, 1)];
    folder.write("gait_events.csv", |p| {
        std::fs::write(p, gait_events_csv(&st))
    })?;
    let feet = Feet {
        right: foot_metrics(&st[0], 0, &grf, &angles, bw)?,
        left: foot_metrics(&st[1], 1, &grf, &angles, bw)?,
    };
    let strides: Vec<f64> = st
        .iter()
        .flat_map(|s| gait::cycles(s).into_iter().map(|(a, b)| b - a))
        .collect();
    let cadence = if strides.is_empty() {
        None
    } else {
        Some(120.0 / (strides.iter().sum::<f64>() / strides.len() as f64))
    };

    // Kinetics from the host's pipeline.
    match kinetics_from_frames(&cal, &body, model) {
        Kinetics::Tables(tables) => {
            for (name, table) in tables {
                folder.write(&name, |p| table.write(p))?;
            }
        }
        Kinetics::NotAvailable(why) => notes.push(why.to_string()),
    }
    progress(total, total, "kinetics");

    let agreement_rows = match reference {
        Some(r) => Some(reference_agreement(r, &grf, bw, &mut folder, &mut notes)?),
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
        std::fs::write(p, summary::metrics_json(&metrics))
    })?;
    folder.write("session.json", |p| {
        std::fs::write(p, summary::session_json(&session_summary(rec)))
    })?;
    Ok(Outputs {
        written: folder.written,
        notes,
        metrics,
    })
}

/// Joint angles, in chunks so long recordings show progress.
fn joint_angles(
    cal: &[&SegmentFrame],
    total: u64,
    progress: &mut dyn FnMut(u64, u64, &str),
) -> Table {
    let mut angles = export::joint_angles(&[]);
    for (k, chunk) in cal.chunks(2400).enumerate() {
        let t = export::joint_angles(chunk);
        angles.time.extend(t.time);
        angles.rows.extend(t.rows);
        progress((k * 2400 + chunk.len()) as u64, total, "joint angles");
    }
    angles
}

/// `gait_events.csv`: each foot's heel strikes and toe offs.
fn gait_events_csv(st: &[Vec<Stance>; 2]) -> String {
    let mut csv = String::from("foot,heel_strike_s,toe_off_s\n");
    for (foot, name) in [(0, "right"), (1, "left")] {
        for s in &st[foot] {
            csv += &format!("{name},{:.6},{:.6}\n", s.heel_strike, s.toe_off);
        }
    }
    csv
}

/// One foot's gait parameters over its stances `st`: stride time, stance as a share of the
/// cycle, peak vertical GRF (%BW with a body weight `bw`, else N), knee flexion range.
fn foot_metrics(
    st: &[Stance],
    foot: usize,
    grf: &Table,
    angles: &Table,
    bw: f64,
) -> Result<FootMetrics, AnalysisError> {
    let t = &grf.time;
    let cyc = gait::cycles(st);
    let stride: Vec<f64> = cyc.iter().map(|(a, b)| b - a).collect();
    let stance_pct: Vec<f64> = st
        .windows(2)
        .map(|w| (w[0].toe_off - w[0].heel_strike) / (w[1].heel_strike - w[0].heel_strike) * 100.0)
        .collect();
    let fy_col = grf
        .column(&format!("{}force_vy", GRF_PREFIX[foot]))
        .ok_or(AnalysisError::MissingColumn("vertical force"))?;
    let fy = grf.column_values(fy_col);
    let peaks: Vec<f64> = st
        .iter()
        .filter_map(|s| {
            t.iter()
                .zip(&fy)
                .filter(|(ti, _)| **ti >= s.heel_strike && **ti <= s.toe_off)
                .map(|(_, f)| *f)
                .reduce(f64::max)
        })
        .map(|f| if bw.is_finite() { f / bw * 100.0 } else { f })
        .collect();
    let knee = angles
        .column(if foot == 0 {
            "knee_angle_r"
        } else {
            "knee_angle_l"
        })
        .ok_or(AnalysisError::MissingColumn("knee"))?;
    let kv = angles.column_values(knee);
    let rom: Vec<f64> = gait::normalised(&angles.time, &kv, &cyc)
        .iter()
        .map(|c| {
            let (lo, hi) = c
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            hi - lo
        })
        .collect();
    Ok(FootMetrics {
        knee_flexion_rom_deg: MeanSd::of(&rom),
        peak_vertical_grf: MeanSd::of(&peaks),
        peak_vertical_grf_unit: unit(bw).into(),
        stance_percent_of_cycle: MeanSd::of(&stance_pct),
        stances: st.len(),
        stride_time_s: MeanSd::of(&stride),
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

/// Agreement of the hub's GRF with a reference (force plates) over each of the reference's
/// full stances inside the recording; copies the reference into the folder.
fn reference_agreement(
    r: &Path,
    grf: &Table,
    bw: f64,
    folder: &mut Folder,
    notes: &mut Vec<String>,
) -> Result<Vec<Agreement>, AnalysisError> {
    let t = &grf.time;
    let table = Table::read(r)?;
    folder.write("reference_grf.mot", |p| std::fs::copy(r, p).map(|_| ()))?;
    let mut rows = Vec::new();
    let norm = |v: f64| if bw.is_finite() { v / bw * 100.0 } else { v };
    for (foot, name) in [(0, "right"), (1, "left")] {
        let col = |k: &str, tb: &Table| tb.column(&format!("{}force_v{k}", GRF_PREFIX[foot]));
        let (Some(ry), Some(_)) = (col("y", &table), col("y", grf)) else {
            notes.push(format!(
                "{}: no {}force_vy column for the {name} foot",
                r.display(),
                GRF_PREFIX[foot]
            ));
            continue;
        };
        let ref_st =
            gait::stances_from_force(&table.time, &table.column_values(ry), CONTACT_THRESHOLD_N);
        let inside: Vec<(f64, f64)> = ref_st
            .iter()
            .map(|s| (s.heel_strike, s.toe_off))
            .filter(|(a, b)| *a >= t[0] && *b <= t[t.len() - 1])
            .collect();
        for (comp, k) in [
            ("vertical", "y"),
            ("anteroposterior", "x"),
            ("mediolateral", "z"),
        ] {
            let (Some(rc), Some(hc)) = (col(k, &table), col(k, grf)) else {
                continue;
            };
            let (rv, hv) = (table.column_values(rc), grf.column_values(hc));
            let pairs: Vec<(Vec<f64>, Vec<f64>)> = inside
                .iter()
                .map(|&(a, b)| {
                    (
                        resample(&table.time, &rv, a, b, 101)
                            .into_iter()
                            .map(norm)
                            .collect(),
                        resample(t, &hv, a, b, 101).into_iter().map(norm).collect(),
                    )
                })
                .collect();
            if pairs.is_empty() {
                continue;
            }
            let ag = agreement(&pairs);
            rows.push(Agreement {
                category: category(ag.rho).into(),
                component: comp.into(),
                foot: name.into(),
                magnitude_percent: ag.magnitude,
                phase_percent: ag.phase,
                rho: ag.rho,
                rmsd: ag.rmsd,
                rrmsd_percent: ag.rrmsd,
                stances: ag.curves,
                unit: unit(bw).into(),
            });
        }
    }
    if rows.is_empty() {
        notes.push(format!(
            "{}: no full stance of the reference lies inside the recording",
            r.display()
        ));
    }
    Ok(rows)
}

fn finite(v: f32) -> Option<f64> {
    v.is_finite().then_some(v as f64)
}

/// The recording's health and provenance, for the report (`session.json`).
pub fn session_summary(rec: &Recording) -> Session {
    let h = &rec.health;
    let rows = h
        .bins
        .iter()
        .map(|b| {
            let flagged: u32 = b.sensors.iter().map(|s| s[0] + s[1] + s[2] + s[3]).sum();
            [b.frames, b.lost, b.corrupt, flagged].map(u64::from)
        })
        .collect();
    let sensors = Segment::ALL
        .iter()
        .map(|s| {
            let t = h.totals[s.index()];
            SensorTotals {
                failed: t[0],
                mag_disturbed: t[1],
                saturated: t[2],
                segment: s.name().into(),
                stale: t[3],
            }
        })
        .collect();
    Session {
        corrupt: rec.stats.corrupt,
        device: rec.decoded.device.as_ref().map(|d| summary::Device {
            board: d.board.as_str().into(),
            firmware: d.firmware_version.as_str().into(),
            frame_rate_hz: d.frame_rate_hz,
            protocol: d.protocol_version,
            sample_rate_hz: d.sample_rate_hz,
            sensors_present: d.sensors_present,
        }),
        ended_cleanly: rec.ended_cleanly,
        frames: rec.decoded.frames.len(),
        integrity: rec.describe_integrity(),
        lost: rec.stats.lost,
        notes: rec.notes.iter().map(|(_, n)| n.clone()).collect(),
        per_second: PerSecond {
            columns: PER_SECOND_COLUMNS.map(String::from).to_vec(),
            rows,
        },
        recording: rec.path.display().to_string(),
        schema_mismatch: rec.stats.schema_mismatch,
        sensors,
    }
}
