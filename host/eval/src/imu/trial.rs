//! `stride eval imu --trial trial.toml`: a lab trial's real IMUs (its `[imus]` section: a C3D's
//! IMU channels, Xsens exports or a CSV) through the hub's own fusion, against the trial's
//! markers and the lab's own model outputs.
//!
//! 1. **Fusion.** Every sensor's raw samples through stride-core's pipeline at the recording's
//!    rate ([`stride_host::imu_import::replay`]).
//! 2. **Which sensor is where, and when.** Each sensor's sagittal rate (about its flexion
//!    axis) against each lower-limb segment's from the markers, at every lag within ±[`MAX_LAG_S`]: the segment and lag of
//!    best correlation. A sensor the trial places on a segment is checked against it (a
//!    mismatch is a warning); one it does not place is put where it fits best. The IMUs' time
//!    offset is the median lag of the sensors, and is applied.
//! 3. **Calibration from walking** ([`stride_host::imu_import::functional`]): each leg's thigh
//!    and shank sensors give flexion axes, signs, the segments' sagittal inclinations and the
//!    knee's flexion. A cross-check of the offset: the lag at which the IMUs' inclinations
//!    agree best with the markers'.
//! 4. **Agreement**, as `eval kinetics` reports it (ρ, RMSD): knee flexion against the lab's
//!    own model's angles (`LKneeAngles`… in the C3D) where the file has them, else against the
//!    markers' segments; each thigh's and shank's inclination against its marker segment.
//!    Without a standing period the angles are about their means (the sensors' angles on their
//!    segments cannot be seen from walking), so the mean difference is taken out and said.

use crate::trial::LoadedTrial;
use crate::EvalError;
use nalgebra::Vector3;
use std::collections::BTreeMap;
use std::path::Path;
use stride_core::body::{Segment, Side};
use stride_host::imu_import::functional::{flexion_axis_of, sagittal_rate};
use stride_host::imu_import::{calibrate_leg, fuse, segment_of_frame, Leg};
use stride_lab::formats::imu::{c3d_imu, csv_map, xsens_folder, ImuSeries};
use stride_lab::metrics::{agreement, pearson, Agreement};
use stride_lab::signal::{best_lag, correlation_at, parabola_peak};
use stride_sim::imu::Motion;

/// The largest IMU time offset searched, s.
pub const MAX_LAG_S: f64 = 0.5;
/// The lag grid, s (refined between grid points by a parabola).
const LAG_STEP_S: f64 = 0.005;
/// Segments a lower-limb IMU may sit on: the pelvis and the legs.
fn leg_segments() -> impl Iterator<Item = Segment> {
    Segment::ALL
        .into_iter()
        .filter(|s| *s == Segment::Pelvis || s.is_leg())
}

/// Where one sensor was found.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorPlacement {
    pub sensor: String,
    /// The segment the trial file gives, if it gives one.
    pub given: Option<Segment>,
    /// The segment whose rotation matches best at the common time offset.
    pub best: Segment,
    /// The correlation (|ρ|) of the sagittal rates of the sensor and its segment at the common
    /// offset, and the sensor's own lag of best correlation with it (IMU clock behind the
    /// markers' when positive), s.
    pub rho: f64,
    pub lag_s: f64,
    /// The segment used: the given one, else the best.
    pub segment: Segment,
}

/// One sensor's inclination against its marker segment's.
#[derive(Clone, Debug, PartialEq)]
pub struct InclinationAgreement {
    pub sensor: String,
    pub segment: Segment,
    pub rho: f64,
    /// RMSD, degrees (after the mean difference is taken out where the angles are relative).
    pub rmsd_deg: f64,
    /// The mean difference (reference − IMU) taken out, degrees (0 where absolute).
    pub offset_deg: f64,
}

/// One thigh–shank pair's knee flexion against the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct KneeAgreement {
    pub side: Side,
    pub thigh: String,
    pub shank: String,
    pub rho: f64,
    pub rmsd_deg: f64,
    pub offset_deg: f64,
}

/// The evaluation's result.
#[derive(Clone, Debug)]
pub struct TrialImuReport {
    pub trial: String,
    pub placements: Vec<SensorPlacement>,
    /// The IMUs' time offset applied (the lag at which the sensors fit their segments best
    /// together), s.
    pub time_offset_s: f64,
    /// The lag at which the IMUs' inclinations agree best with the markers' segments', s.
    pub inclination_lag_s: Option<f64>,
    pub inclinations: Vec<InclinationAgreement>,
    pub knees: Vec<KneeAgreement>,
    /// What the knees are compared with: the lab's model's angles or the markers' segments.
    pub knee_reference: String,
    /// `knee_flexion`, `thigh_inclination`, `shank_inclination`: over every curve of the kind.
    pub components: BTreeMap<String, Agreement>,
    /// Whether the angles are absolute (a standing period) or about their means.
    pub absolute: bool,
    /// The components `eval kinetics` reports that this sensor set cannot estimate, each with
    /// why (absent from `components`, never zeros).
    pub not_estimated: Vec<(String, String)>,
    pub notes: Vec<String>,
    /// Placements that contradict the markers.
    pub warnings: Vec<String>,
}

/// A reference curve and the IMUs' estimate of it, on the reference's times.
type CurvePair = (Vec<f64>, Vec<f64>);

/// A segment from a trial file's name for it: the trial's segment keys (`left_shank`), stride's
/// names (`left_lower_leg`) or a model frame (`tibia_l_imu`).
pub fn segment_named(name: &str) -> Option<Segment> {
    let n = name.trim();
    let key = match n {
        "left_thigh" => Some(Segment::LeftUpperLeg),
        "right_thigh" => Some(Segment::RightUpperLeg),
        "left_shank" => Some(Segment::LeftLowerLeg),
        "right_shank" => Some(Segment::RightLowerLeg),
        "trunk" => Some(Segment::Sternum),
        _ => None,
    };
    key.or_else(|| segment_of_frame(n))
}

/// The trial's IMU recording, read.
fn read_imus(trial: &LoadedTrial) -> Result<Vec<ImuSeries>, EvalError> {
    let spec = &trial.spec;
    let imus = spec.imus.as_ref().ok_or_else(|| EvalError::ImuReference {
        folder: trial.path.clone(),
        message: "the trial has no [imus] section (the IMU recording: source = \"…\")".into(),
    })?;
    let source = spec
        .imu_source_path()
        .ok_or_else(|| EvalError::ImuReference {
            folder: trial.path.clone(),
            message: "[imus] names no source and the trial has no c3d".into(),
        })?;
    let ext = source
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    Ok(match ext.as_deref() {
        Some("c3d") => match (&trial.c3d, &spec.files.c3d) {
            // The trial's own C3D, read once with the markers.
            (Some(rec), Some(c3d)) if spec.dir.join(c3d) == source => c3d_imu::imus(rec)?,
            _ => c3d_imu::read(&source)?,
        },
        Some("csv") => {
            let map = imus.map.as_ref().ok_or_else(|| EvalError::ImuReference {
                folder: trial.path.clone(),
                message: format!(
                    "[imus] source {} is a CSV: give map = \"…\" (its sensor map)",
                    source.display()
                ),
            })?;
            csv_map::read(&source, &spec.dir.join(map))?
        }
        _ => xsens_folder::read(&source, None)?,
    })
}

/// A marker segment's sagittal inclination (its proximal axis' forward tilt, degrees) and
/// its rate (rad/s) at recording time `t`.
fn marker_segment(trial: &LoadedTrial, segment: Segment, t: f64) -> (f64, f64) {
    let motion = &trial.motion;
    let h = 0.005;
    // World: X forward, Y up; the segment's Y is proximal.
    let incl = |t: f64| {
        let y = motion.poses(motion.sim_time(t))[segment.index()].rotation * Vector3::y();
        y.x.atan2(y.y)
    };
    let d = (incl(t + h) - incl(t - h) + std::f64::consts::PI)
        .rem_euclid(2.0 * std::f64::consts::PI)
        - std::f64::consts::PI;
    (incl(t).to_degrees(), d / (2.0 * h))
}

/// Linear interpolation of `(t, v)` at `x`, `None` outside.
fn at(t: &[f64], v: &[f64], x: f64) -> Option<f64> {
    let k = t.partition_point(|&s| s <= x);
    if k == 0 || k >= t.len() {
        return None;
    }
    let f = (x - t[k - 1]) / (t[k] - t[k - 1]);
    Some(v[k - 1] + f * (v[k] - v[k - 1]))
}

/// Reference and estimate on the reference's times where both exist, with the mean
/// difference taken out when `relative`: (reference, estimate, offset).
fn paired(
    t_ref: &[f64],
    reference: &[Option<f64>],
    t_est: &[f64],
    estimate: &[f64],
    relative: bool,
) -> (Vec<f64>, Vec<f64>, f64) {
    let (mut r, mut e) = (Vec::new(), Vec::new());
    for (t, m) in t_ref.iter().zip(reference) {
        if let (Some(m), Some(x)) = (m, at(t_est, estimate, *t)) {
            r.push(*m);
            e.push(x);
        }
    }
    let offset = if relative && !r.is_empty() {
        r.iter().zip(&e).map(|(a, b)| a - b).sum::<f64>() / r.len() as f64
    } else {
        0.0
    };
    let e = e.iter().map(|x| x + offset).collect();
    (r, e, offset)
}

/// Runs the evaluation on the trial file `path`.
pub fn evaluate_trial_imus(path: &Path) -> Result<TrialImuReport, EvalError> {
    let trial = LoadedTrial::load(path)?;
    let raw = read_imus(&trial)?;
    let fused = fuse(&raw).map_err(|e| EvalError::ImuReference {
        folder: trial.path.clone(),
        message: e.to_string(),
    })?;
    let mut notes = fused.notes.clone();
    let mut warnings = Vec::new();
    let (t0, t1) = trial.motion.recording_span();
    let t_ref: Vec<f64> = trial
        .markers
        .time
        .iter()
        .copied()
        .filter(|t| (t0..=t1).contains(t))
        .collect();
    let reference: BTreeMap<Segment, Vec<(f64, f64)>> = leg_segments()
        .map(|s| {
            (
                s,
                t_ref
                    .iter()
                    .map(|&t| marker_segment(&trial, s, t))
                    .collect(),
            )
        })
        .collect();
    // 2. Placement and lag, by angular speed.
    let given: BTreeMap<String, Segment> = match &trial.spec.imus {
        Some(imus) => imus
            .sensors
            .iter()
            .map(|(sensor, seg)| {
                segment_named(seg)
                    .map(|s| (sensor.clone(), s))
                    .ok_or_else(|| EvalError::ImuReference {
                        folder: trial.path.clone(),
                        message: format!("[imus.sensors] {sensor:?} = {seg:?}: no segment stride knows (left_thigh, left_shank, left_foot, pelvis, …)"),
                    })
            })
            .collect::<Result<_, _>>()?,
        None => BTreeMap::new(),
    };
    let min_samples = t_ref.len() / 2;
    // Each sensor's sagittal rate (about its flexion axis, whose sign one sensor cannot tell:
    // |ρ| is compared) against each segment's. One clock for every sensor: the common lag is
    // the one at which the sensors, each on the segment it fits best there, fit best together,
    // so a mirror segment half a gait cycle away (the other leg) cannot take a sensor at a lag
    // of its own. (The signed sagittal rate tells a shank from its foot by 0.07–0.11 in ρ on
    // kineticstoolkit's walk; the angular speed, tried first, put two shank sensors on the foot.)
    let rates: Vec<Vec<f64>> = fused
        .series
        .iter()
        .map(|s| {
            flexion_axis_of(s)
                .map(|j| sagittal_rate(s, j))
                .map_err(|e| EvalError::ImuReference {
                    folder: trial.path.clone(),
                    message: e.to_string(),
                })
        })
        .collect::<Result<_, _>>()?;
    let r_rates: BTreeMap<Segment, Vec<f64>> = reference
        .iter()
        .map(|(s, r)| (*s, r.iter().map(|x| x.1).collect()))
        .collect();
    let rho = |i: usize, seg: Segment, lag: f64| -> Option<f64> {
        let s = &fused.series[i];
        correlation_at(
            &t_ref,
            &r_rates[&seg],
            &s.time_s,
            &rates[i],
            lag,
            min_samples,
        )
        .map(|r| r.0.abs())
    };
    let score = |lag: f64| -> Option<f64> {
        let mut total = 0.0;
        for i in 0..fused.series.len() {
            // Every segment, whatever the trial gives: the clock is found from the motion alone,
            // so a placement given wrongly shows against it.
            total += leg_segments()
                .filter_map(|seg| rho(i, seg, lag))
                .fold(None, |m: Option<f64>, r| Some(m.map_or(r, |m| m.max(r))))?;
        }
        Some(total / fused.series.len() as f64)
    };
    let steps = (2.0 * MAX_LAG_S / LAG_STEP_S).round() as usize;
    let grid: Vec<(f64, Option<f64>)> = (0..=steps)
        .map(|k| {
            let lag = -MAX_LAG_S + k as f64 * LAG_STEP_S;
            (lag, score(lag))
        })
        .collect();
    let (k_best, lag_best, score_best) = grid
        .iter()
        .enumerate()
        .filter_map(|(k, (lag, score))| score.map(|v| (k, *lag, v)))
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .ok_or_else(|| EvalError::ImuReference {
            folder: trial.path.clone(),
            message: format!(
                "the IMUs' recording does not overlap the markers' within ±{MAX_LAG_S} s"
            ),
        })?;
    let neighbour = |k: Option<usize>| k.and_then(|k| grid.get(k)).and_then(|g| g.1);
    let time_offset_s = match (
        neighbour(k_best.checked_sub(1)),
        neighbour(Some(k_best + 1)),
    ) {
        (Some(l), Some(r)) => lag_best + parabola_peak(l, score_best, r, LAG_STEP_S),
        _ => lag_best,
    };
    let mut placements = Vec::new();
    for (i, s) in fused.series.iter().enumerate() {
        let fits: Vec<(Segment, f64)> = leg_segments()
            .filter_map(|seg| rho(i, seg, time_offset_s).map(|r| (seg, r)))
            .collect();
        let Some(&(best_seg, best_rho)) = fits.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else {
            return Err(EvalError::ImuReference {
                folder: trial.path.clone(),
                message: format!(
                    "sensor {}: its recording does not overlap the markers'",
                    s.sensor
                ),
            });
        };
        let g = given.get(&s.sensor).copied();
        let segment = g.unwrap_or(best_seg);
        let at_segment = fits
            .iter()
            .find(|f| f.0 == segment)
            .map_or(f64::NAN, |f| f.1);
        if g.is_some_and(|g| g != best_seg) {
            warnings.push(format!(
                "sensor {} is given to {} but turns most like {} (sagittal rate |ρ| {:.2} there, {:.2} on {}): check the placement",
                s.sensor,
                segment.name(),
                best_seg.name(),
                best_rho,
                at_segment,
                segment.name()
            ));
        }
        // The sensor's own lag on its segment, for the spread (either sign of its axis).
        let flipped: Vec<f64> = rates[i].iter().map(|x| -x).collect();
        let own = [&rates[i], &flipped]
            .into_iter()
            .filter_map(|r| {
                best_lag(
                    &t_ref,
                    &r_rates[&segment],
                    &s.time_s,
                    r,
                    (-MAX_LAG_S, MAX_LAG_S),
                    LAG_STEP_S,
                    min_samples,
                )
            })
            .max_by(|a, b| a.rho.total_cmp(&b.rho));
        placements.push(SensorPlacement {
            sensor: s.sensor.clone(),
            given: g,
            best: best_seg,
            rho: at_segment,
            lag_s: own.map_or(f64::NAN, |l| l.lag_s),
            segment,
        });
    }
    let lags: Vec<f64> = placements
        .iter()
        .map(|p| p.lag_s)
        .filter(|l| l.is_finite())
        .collect();
    let (lo, hi) = lags
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(*x), h.max(*x))
        });
    notes.push(format!(
        "IMU clock {:.1} ms behind the markers' (the lag at which the sensors' sagittal rates fit their segments' best together; each sensor alone: {:.0}–{:.0} ms): applied",
        time_offset_s * 1e3,
        lo * 1e3,
        hi * 1e3
    ));
    // 3. Legs, on the markers' clock.
    let shifted: Vec<ImuSeries> = fused
        .series
        .iter()
        .map(|s| {
            let mut s = s.clone();
            s.time_s.iter_mut().for_each(|t| *t -= time_offset_s);
            s
        })
        .collect();
    let on = |seg: Segment| -> Vec<&ImuSeries> {
        placements
            .iter()
            .zip(&shifted)
            .filter(|(p, _)| p.segment == seg)
            .map(|(_, s)| s)
            .collect()
    };
    let mut legs: Vec<(Side, Leg)> = Vec::new();
    for side in Side::BOTH {
        for thigh in on(side.thigh()) {
            for shank in on(side.shank()) {
                let leg = calibrate_leg(thigh, shank).map_err(|e| EvalError::ImuReference {
                    folder: trial.path.clone(),
                    message: e.to_string(),
                })?;
                notes.extend(leg.notes.iter().cloned());
                legs.push((side, leg));
            }
        }
    }
    if legs.is_empty() {
        return Err(EvalError::ImuReference {
            folder: trial.path.clone(),
            message: format!(
                "no leg with a thigh and a shank sensor (placed: {})",
                placements
                    .iter()
                    .map(|p| format!("{} on {}", p.sensor, p.segment.name()))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    }
    let absolute = legs.iter().all(|(_, l)| l.absolute);
    let relative = !absolute;
    // Each sensor's inclination, from the first leg it is in.
    let mut incl_of: BTreeMap<String, (Segment, &[f64], &[f64])> = BTreeMap::new();
    for (side, leg) in &legs {
        incl_of.entry(leg.thigh_sensor.clone()).or_insert((
            side.thigh(),
            &leg.time_s,
            &leg.thigh_deg,
        ));
        incl_of.entry(leg.shank_sensor.clone()).or_insert((
            side.shank(),
            &leg.time_s,
            &leg.shank_deg,
        ));
    }
    let mut inclinations = Vec::new();
    let mut by_kind: BTreeMap<&str, Vec<CurvePair>> = BTreeMap::new();
    for (sensor, (seg, t, incl)) in &incl_of {
        let r: Vec<Option<f64>> = reference[seg].iter().map(|x| Some(x.0)).collect();
        let (m, e, offset) = paired(&t_ref, &r, t, incl, relative);
        inclinations.push(InclinationAgreement {
            sensor: sensor.clone(),
            segment: *seg,
            rho: pearson(&m, &e),
            rmsd_deg: stride_lab::metrics::rmsd(&m, &e),
            offset_deg: offset,
        });
        let kind = if matches!(seg, Segment::LeftUpperLeg | Segment::RightUpperLeg) {
            "thigh_inclination"
        } else {
            "shank_inclination"
        };
        by_kind.entry(kind).or_default().push((m, e));
    }
    // The offset cross-check: the lag at which the inclinations agree best.
    let inclination_lag_s = {
        let mut best: Option<(f64, f64)> = None;
        let steps = (2.0 * 0.1 / LAG_STEP_S).round() as i32;
        for i in 0..=steps {
            let dl = -0.1 + f64::from(i) * LAG_STEP_S;
            let mut rhos = Vec::new();
            for (seg, t, incl) in incl_of.values() {
                let r: Vec<Option<f64>> = reference[seg].iter().map(|x| Some(x.0)).collect();
                let ts: Vec<f64> = t.iter().map(|x| x - dl).collect();
                let (m, e, _) = paired(&t_ref, &r, &ts, incl, true);
                rhos.push(pearson(&m, &e));
            }
            let mean = rhos.iter().sum::<f64>() / rhos.len().max(1) as f64;
            if mean.is_finite() && best.is_none_or(|b| mean > b.1) {
                best = Some((time_offset_s + dl, mean));
            }
        }
        best.map(|b| b.0)
    };
    // Knees.
    let model_knee = |side: Side| -> Option<Vec<Option<f64>>> {
        let rec = trial.c3d.as_ref()?;
        let name = match side {
            Side::Left => "LKneeAngles",
            Side::Right => "RKneeAngles",
        };
        let angles = rec.angles.get(name)?;
        // On the markers' clock (the C3D's frames are the markers' frames).
        let times = &rec.markers.time;
        Some(
            t_ref
                .iter()
                .map(|t| {
                    let k = times.partition_point(|x| x < &(t - 1e-9));
                    angles.get(k).copied().flatten().map(|a| a[0])
                })
                .collect(),
        )
    };
    let has_model = Side::BOTH.iter().all(|s| model_knee(*s).is_some());
    let knee_reference = if has_model {
        "the lab's own model's knee angles in the C3D (LKneeAngles / RKneeAngles, flexion)"
            .to_string()
    } else {
        "the knee flexion of the markers' segments (shank − thigh sagittal inclination)".to_string()
    };
    let mut knees = Vec::new();
    for (side, leg) in &legs {
        let r: Vec<Option<f64>> = match model_knee(*side).filter(|_| has_model) {
            Some(r) => r,
            None => reference[&side.shank()]
                .iter()
                .zip(&reference[&side.thigh()])
                .map(|(s, t)| Some(s.0 - t.0))
                .collect(),
        };
        let (m, e, offset) = paired(&t_ref, &r, &leg.time_s, &leg.knee_deg, relative);
        knees.push(KneeAgreement {
            side: *side,
            thigh: leg.thigh_sensor.clone(),
            shank: leg.shank_sensor.clone(),
            rho: pearson(&m, &e),
            rmsd_deg: stride_lab::metrics::rmsd(&m, &e),
            offset_deg: offset,
        });
        by_kind.entry("knee_flexion").or_default().push((m, e));
    }
    let components = by_kind
        .into_iter()
        .map(|(k, pairs)| (k.to_string(), agreement(&pairs)))
        .collect();
    let on_any = |seg: Segment| placements.iter().any(|p| p.segment == seg);
    let mut not_estimated = Vec::new();
    if !on_any(Segment::Pelvis) {
        not_estimated.push(("hip_flexion".to_string(), "no pelvis sensor".to_string()));
    }
    if !(on_any(Segment::LeftFoot) && on_any(Segment::RightFoot)) {
        not_estimated.push((
            "ankle_flexion".to_string(),
            "a foot without a sensor".to_string(),
        ));
    }
    if !(on_any(Segment::Pelvis) && on_any(Segment::LeftFoot) && on_any(Segment::RightFoot)) {
        for c in ["grf_vertical", "grf_ap", "grf_ml"] {
            not_estimated.push((
                c.to_string(),
                "the ground reaction needs the pelvis and both feet sensed".to_string(),
            ));
        }
    }
    if relative {
        notes.push("the angles are relative (no standing period): each RMSD is after the mean difference is taken out, and that offset is given".into());
    }
    Ok(TrialImuReport {
        trial: trial.spec.name.clone(),
        placements,
        time_offset_s,
        inclination_lag_s,
        inclinations,
        knees,
        knee_reference,
        components,
        absolute,
        not_estimated,
        notes,
        warnings,
    })
}
