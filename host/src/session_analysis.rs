//! Analysis of a recording: joint angles, the hub's GRF&M, gait events, gait parameters, session
//! health, agreement with a reference GRF, and — through [`kinetics_from_frames`] — the host's
//! musculoskeletal kinetics. Writes what `stride report` reads.

use crate::export::{self, GRF_PREFIX};
use stride_lab::gait::{self, Stance};
use stride_lab::metrics::{agreement, category, resample};
use stride_lab::formats::storage::Table;
use crate::recording::Recording;
use serde_json::json;
use std::path::{Path, PathBuf};
use stride_core::body::{BodyDimensions, Segment};
use stride_core::protocol::{Contact, SegmentFrame};

/// Vertical force above which a reference force plate counts as contact, N.
pub const CONTACT_THRESHOLD_N: f64 = 20.0;
pub const GRAVITY: f64 = 9.80665;

/// What the host's musculoskeletal pipeline produced for a recording.
pub enum Kinetics {
    /// OpenSim tables to write (file name, table): inverse dynamics, muscle forces, joint
    /// reaction forces, predicted GRF&M.
    Tables(Vec<(String, Table)>),
    /// Why there is nothing (shown in the summary and the report).
    NotAvailable(String),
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
    use crate::kinetics::{
        kinematics_from_frames as fit, mapping::Mapping, predict, KineticsOptions,
    };
    let model = match model {
        Some(p) => match stride_msk::model::Model::from_file(p) {
            Ok(m) => m,
            Err(e) => return Kinetics::NotAvailable(format!("kinetics: {e}")),
        },
        None => stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(
            body.height_m as f64,
            body.mass_kg as f64,
        )),
    };
    let mapping = match Mapping::default_for(&model) {
        Ok(m) => m,
        Err(e) => return Kinetics::NotAvailable(format!("kinetics: {e}")),
    };
    let owned: Vec<SegmentFrame> = frames.iter().map(|f| **f).collect();
    let opts = KineticsOptions {
        height_m: (body.height_m > 0.0).then_some(body.height_m as f64),
        ..KineticsOptions::default()
    };
    let mut warnings = Vec::new();
    let time = |f: &SegmentFrame| f.t.micros as f64 * 1e-6;
    let kin = match fit(&model, &mapping, &owned, &time, &opts, &mut warnings) {
        Ok(k) => k,
        Err(e) => return Kinetics::NotAvailable(format!("kinetics: {e}")),
    };
    let k = match predict(
        &model,
        &kin.motion,
        body.mass_kg as f64,
        &opts,
        &mut warnings,
    ) {
        Ok(k) => k,
        Err(e) => return Kinetics::NotAvailable(format!("kinetics: {e}")),
    };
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
    Kinetics::Tables(vec![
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
    pub metrics: serde_json::Value,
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

fn mean_sd(v: &[f64]) -> serde_json::Value {
    if v.is_empty() {
        return serde_json::Value::Null;
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    json!({"mean": m, "sd": sd, "n": v.len()})
}

/// Runs the analysis of `rec` into `out` (which exists). `progress(done, total, stage)`.
pub fn analyze(
    rec: &Recording,
    out: &Path,
    reference: Option<&Path>,
    model: Option<&Path>,
    progress: &mut dyn FnMut(u64, u64, &str),
) -> Result<Outputs, String> {
    let frames = &rec.decoded.frames;
    let cal = export::calibrated(frames);
    if cal.is_empty() {
        return Err(format!(
            "{}: none of its {} frames is calibrated (no N-pose calibration): nothing to analyse",
            rec.path.display(),
            frames.len()
        ));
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
    let mut written = Vec::new();
    let mut notes = Vec::new();
    let werr = |p: &Path, e: std::io::Error| format!("writing {}: {e}", p.display());
    let total = cal.len() as u64 * 3;

    // Joint angles, in chunks so long recordings show progress.
    let mut angles = export::joint_angles(&[]);
    for (k, chunk) in cal.chunks(2400).enumerate() {
        let t = export::joint_angles(chunk);
        angles.time.extend(t.time);
        angles.rows.extend(t.rows);
        progress((k * 2400 + chunk.len()) as u64, total, "joint angles");
    }
    let p = out.join("joint_angles.mot");
    angles.write(&p).map_err(|e| werr(&p, e))?;
    written.push(p);

    let grf = export::hub_grf(&cal);
    let p = out.join("hub_grf.mot");
    grf.write(&p).map_err(|e| werr(&p, e))?;
    written.push(p);
    progress(cal.len() as u64 * 2, total, "hub GRF&M");

    // Gait events from the hub's contact detection.
    let st = [hub_stances(&cal, 0), hub_stances(&cal, 1)];
    let p = out.join("gait_events.csv");
    let mut csv = String::from("foot,heel_strike_s,toe_off_s\n");
    for (foot, name) in [(0, "right"), (1, "left")] {
        for s in &st[foot] {
            csv += &format!("{name},{:.6},{:.6}\n", s.heel_strike, s.toe_off);
        }
    }
    std::fs::write(&p, csv).map_err(|e| werr(&p, e))?;
    written.push(p);

    // Gait parameters.
    let mut params = serde_json::Map::new();
    let t: Vec<f64> = grf.time.clone();
    for (foot, name) in [(0, "right"), (1, "left")] {
        let cyc = gait::cycles(&st[foot]);
        let stride: Vec<f64> = cyc.iter().map(|(a, b)| b - a).collect();
        let stance_pct: Vec<f64> = st[foot]
            .windows(2)
            .map(|w| {
                (w[0].toe_off - w[0].heel_strike) / (w[1].heel_strike - w[0].heel_strike) * 100.0
            })
            .collect();
        let fy_col = grf
            .column(&format!("{}force_vy", GRF_PREFIX[foot]))
            .ok_or("internal: no vertical force column")?;
        let fy = grf.column_values(fy_col);
        let peaks: Vec<f64> = st[foot]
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
            .ok_or("internal: no knee column")?;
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
        params.insert(
            name.into(),
            json!({
                "stances": st[foot].len(),
                "stride_time_s": mean_sd(&stride),
                "stance_percent_of_cycle": mean_sd(&stance_pct),
                "peak_vertical_grf": mean_sd(&peaks),
                "peak_vertical_grf_unit": if bw.is_finite() { "%BW" } else { "N" },
                "knee_flexion_rom_deg": mean_sd(&rom),
            }),
        );
    }
    let strides: Vec<f64> = st
        .iter()
        .flat_map(|s| gait::cycles(s).into_iter().map(|(a, b)| b - a))
        .collect();
    let cadence = if strides.is_empty() {
        serde_json::Value::Null
    } else {
        (120.0 / (strides.iter().sum::<f64>() / strides.len() as f64)).into()
    };

    // Kinetics from the host's pipeline.
    match kinetics_from_frames(&cal, &body, model) {
        Kinetics::Tables(tables) => {
            for (name, table) in tables {
                let p = out.join(&name);
                table.write(&p).map_err(|e| werr(&p, e))?;
                written.push(p);
            }
        }
        Kinetics::NotAvailable(why) => notes.push(why),
    }
    progress(total, total, "kinetics");

    // Agreement with a reference (force plates), over each of its full stances.
    let mut agreement_json = serde_json::Value::Null;
    if let Some(r) = reference {
        let table = Table::read(r).map_err(|e| e.to_string())?;
        let p = out.join("reference_grf.mot");
        std::fs::copy(r, &p).map_err(|e| werr(&p, e))?;
        written.push(p);
        let mut rows = Vec::new();
        let norm = |v: f64| if bw.is_finite() { v / bw * 100.0 } else { v };
        for (foot, name) in [(0, "right"), (1, "left")] {
            let col = |k: &str, tb: &Table| tb.column(&format!("{}force_v{k}", GRF_PREFIX[foot]));
            let (Some(ry), Some(_)) = (col("y", &table), col("y", &grf)) else {
                notes.push(format!(
                    "{}: no {}force_vy column for the {name} foot",
                    r.display(),
                    GRF_PREFIX[foot]
                ));
                continue;
            };
            let ref_st = gait::stances_from_force(
                &table.time,
                &table.column_values(ry),
                CONTACT_THRESHOLD_N,
            );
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
                let (Some(rc), Some(hc)) = (col(k, &table), col(k, &grf)) else {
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
                            resample(&t, &hv, a, b, 101).into_iter().map(norm).collect(),
                        )
                    })
                    .collect();
                if pairs.is_empty() {
                    continue;
                }
                let ag = agreement(&pairs);
                rows.push(json!({
                    "foot": name, "component": comp, "stances": ag.curves,
                    "rho": ag.rho, "category": category(ag.rho),
                    "rmsd": ag.rmsd, "unit": if bw.is_finite() { "%BW" } else { "N" },
                    "rrmsd_percent": ag.rrmsd, "magnitude_percent": ag.magnitude, "phase_percent": ag.phase,
                }));
            }
        }
        if rows.is_empty() {
            notes.push(format!(
                "{}: no full stance of the reference lies inside the recording",
                r.display()
            ));
        }
        agreement_json = rows.into();
    }

    let metrics = json!({
        "frames": frames.len(),
        "calibrated_frames": cal.len(),
        "duration_s": t[t.len() - 1] - t[0],
        "body": {"height_m": finite(body.height_m), "mass_kg": finite(body.mass_kg)},
        "cadence_steps_per_min": cadence,
        "feet": params,
        "agreement_with_reference": agreement_json,
        "notes": notes,
    });
    let p = out.join("metrics.json");
    std::fs::write(
        &p,
        serde_json::to_string_pretty(&metrics).unwrap_or_default(),
    )
    .map_err(|e| werr(&p, e))?;
    written.push(p);

    let p = out.join("session.json");
    std::fs::write(&p, session_json(rec).to_string()).map_err(|e| werr(&p, e))?;
    written.push(p);
    Ok(Outputs {
        written,
        notes,
        metrics,
    })
}

fn finite(v: f32) -> serde_json::Value {
    if v.is_finite() {
        (v as f64).into()
    } else {
        serde_json::Value::Null
    }
}

/// The recording's health and provenance, for the report.
pub fn session_json(rec: &Recording) -> serde_json::Value {
    let h = &rec.health;
    let bins: Vec<_> = h
        .bins
        .iter()
        .map(|b| {
            let flagged: u32 = b.sensors.iter().map(|s| s[0] + s[1] + s[2] + s[3]).sum();
            json!([b.frames, b.lost, b.corrupt, flagged])
        })
        .collect();
    let sensors: Vec<_> = Segment::ALL
        .iter()
        .map(|s| {
            let t = h.totals[s.index()];
            json!({"segment": s.name(), "failed": t[0], "mag_disturbed": t[1], "saturated": t[2], "stale": t[3]})
        })
        .collect();
    json!({
        "recording": rec.path.display().to_string(),
        "device": rec.decoded.device.as_ref().map(|d| json!({
            "board": d.board.as_str(), "firmware": d.firmware_version.as_str(),
            "protocol": d.protocol_version, "frame_rate_hz": d.frame_rate_hz,
            "sample_rate_hz": d.sample_rate_hz, "sensors_present": d.sensors_present,
        })),
        "frames": rec.decoded.frames.len(),
        "lost": rec.stats.lost,
        "corrupt": rec.stats.corrupt,
        "schema_mismatch": rec.stats.schema_mismatch,
        "integrity": rec.describe_integrity(),
        "ended_cleanly": rec.ended_cleanly,
        "notes": rec.notes.iter().map(|(_, n)| n.clone()).collect::<Vec<_>>(),
        "per_second": {"columns": ["frames", "lost", "corrupt", "sensor_flags"], "rows": bins},
        "sensors": sensors,
    })
}
