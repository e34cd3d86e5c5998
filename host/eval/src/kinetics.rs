//! `stride eval kinetics`: the seed's validation on a trial with markers and force plates.
//!
//! - IMC-PGRF (stride): virtual IMUs from the trial's markers → the hub (fusion, calibration on
//!   the synthetic N-pose) → frames → the host pipeline ([`stride_host::kinetics`]): the model fitted to
//!   the segment orientations, pelvis tracked from foot contacts, accelerations fitted to the
//!   sensors', inverse dynamics, recruitment with foot contact actuators → predicted GRF&M, joint
//!   reaction forces and net moments.
//! - OMC-MGRF (reference): the same model driven by the trial's optical IK (`.mot`) with the
//!   measured forces (its ExternalLoads `.xml`), the same recruitment (pelvis residuals absorb the
//!   plates' inconsistency with the motion) and the same reaction code.
//!
//! GRF&M and JRF&M are compared over each full stance of the plates (the joints of the stance
//! side), resampled to 101 points; forces in %BW, moments in %BW·BH. Ground moments are about
//! the floor point below each run's own pelvis origin. Joint angles are the model coordinates of
//! both runs over the overlapping time (unfiltered optical IK against the fitted coordinates).

use super::grf::{
    cell, component_row, percent_bw, plate_stance, push_stance_curves, read_forces, seed_figures,
    stances, Component, GrfEvalError, GrfReport, GROUND_COMPONENTS,
};
use stride_host::kinetics::mapping::{Landmarks, Mapping};
use stride_host::kinetics::{
    kinematics_from_frames, measured, predict, predict_with_known, Kinetics, KineticsOptions,
};
use stride_lab::metrics::{agreement, resample};
use stride_msk::analyze::coordinates_motion;
use stride_msk::external::ExternalLoads;
use stride_msk::kinematics::body_poses;
use stride_msk::model::{Model, MotionType};
use stride_lab::formats::storage::Table;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use stride_lab::trial::TrialSpec;

/// The evaluation's results: the components (GRF&M, JRF&M, joint angles) and run facts.
pub struct KineticsReport {
    pub report: GrfReport,
    pub model: String,
    pub frames: usize,
    /// Frames of the recording (not the synthetic lead-in) whose recruitment needed residuals
    /// beyond 10 N / 10 N·m, and the recording's frames.
    pub residual_frames: usize,
    pub trial_frames: usize,
    /// Reserve actuators used where the model's muscles cannot balance a coordinate (none on a
    /// model whose muscles move every coordinate both ways): per run, the frames that needed
    /// them and each reserve's peak moment (N·m) — [prediction, reference run].
    pub reserves: [ReserveUse; 2],
    /// Over the recording's frames: the shares of the recruitment criterion taken by the
    /// muscles, the contact actuators and the pelvis residuals, and the residuals' RMS force
    /// and moment (N, N·m: whether the bounded residuals act as cheap helpers).
    pub criterion_share: [f64; 3],
    pub residual_rms: (f64, f64),
    /// Per residual actuator: (name, RMS over the recording, N or N·m).
    pub residual_each: Vec<(String, f64)>,
    /// Per pelvis residual, its mean over single support ([`single_support_residuals`]): the
    /// prediction's, the reference run's, and the IMU-driven motion's with the plates carried
    /// by its feet (empty without that run): how far each motion's balance is from the plates.
    pub single_support_residuals: Vec<(String, f64)>,
    pub reference_single_support_residuals: Vec<(String, f64)>,
    pub carried_single_support_residuals: Vec<(String, f64)>,
    /// The split between the feet in double support against the plates.
    pub double_support: DoubleSupportSplit,
    /// Mean orientation-fit RMS error, degrees.
    pub fit_error_deg: f64,
    /// Wall time per frame of the whole host pipeline (orientation fit, filtering, acceleration
    /// fit, geometry,
    /// inverse dynamics, contacts, recruitment, reactions), ms, single thread.
    pub ms_per_frame: f64,
    pub stage_ms: [(&'static str, f64); 6],
    pub warnings: Vec<String>,
    /// Gait events against the plates' (20 N).
    pub events: Vec<EventTiming>,
    /// Per joint: its proximodistal reaction force taken apart by source.
    pub pd_breakdown: Vec<PdBreakdown>,
    /// The joints' proximodistal forces from the IMU-driven motion (with the optical pelvis
    /// translation) and the *measured* forces against OMC-MGRF: the ceiling the motion sets for
    /// any ground reaction prediction. Empty where the model's root does not translate along
    /// ground's axes.
    pub ceiling: Vec<(&'static str, stride_lab::metrics::Agreement)>,
    /// The coordinates the ceiling run took from the optical IK besides the pelvis translation
    /// ([`evaluate_with`]).
    pub ceiling_optical: Vec<String>,
    /// Each joint's proximodistal force from the IMU-driven motion (its own pelvis
    /// translation) with the plates' loads carried by the feet from the optical motion
    /// ([`stride_host::kinetics::measured_carried`]) against OMC-MGRF: what the motion allows a
    /// prediction whose ground reaction were exact on the model's own feet.
    pub ceiling_carried: Vec<(&'static str, stride_lab::metrics::Agreement)>,
    /// The contact model on the optical IK's motion (the seed's OMC-PGRF) against OMC-MGRF:
    /// the six ground reaction components over stance, then each joint's proximodistal force.
    /// What the prediction loses on exact kinematics, apart from what the IMU-driven motion
    /// loses ([`Self::ceiling_carried`] is the converse: exact loads on the IMU motion).
    pub optical_predicted: Vec<(&'static str, stride_lab::metrics::Agreement)>,
    /// The same run with the reference run's pelvis residuals applied to the model as known
    /// loads: what the plates and the model's dynamics disagree on, which no prediction from
    /// motion alone can know, put back. Against [`Self::optical_predicted`] it splits what the
    /// contact model loses from what the data's own inconsistency costs.
    pub optical_predicted_consistent: Vec<(&'static str, stride_lab::metrics::Agreement)>,
    /// The floor velocity that run took its contact speeds against
    /// ([`floor_velocity_from_stances`]), m/s in ground.
    pub optical_floor_velocity: Vector3<f64>,
    /// Whether the reference's kinematics were solved for this model: the trial's IK on its
    /// `[files] model`, or stride's marker IK. The trial's IK taken by coordinate name onto
    /// another model places the feet only approximately, which the contact prediction on that
    /// motion feels most.
    pub ik_model: bool,
    /// Where the reference's kinematics came from ([`ReferenceIk`]), as printed.
    pub reference_kinematics: String,
    /// The predicted centres of pressure against the carried plates' (None without that run).
    pub cop_carried: Option<CopAgainstCarried>,
    /// The centre of pressure's travel along the feet against the carried plates' (None
    /// without that run).
    pub cop_along: Option<CopAlongFoot>,
    /// The same for the contact model on the optical motion (OMC-PGRF) against the plates on
    /// that motion's feet.
    pub optical_cop_along: Option<CopAlongFoot>,
    /// Every rotational coordinate the IMU-driven fit moves and the optical IK has: the mean
    /// and RMS of (IMC − OMC) and ρ over the recording, degrees. A systematic offset (a
    /// segment's registration, the model's default pose) shows in the mean.
    pub coordinate_offsets: Vec<CoordinateOffset>,
    /// (name, time, IMC, OMC) series for plotting.
    pub predicted: Kinetics,
    pub reference: Kinetics,
}

/// One source's gait events against the plates' (20 N), ms: mean |Δ| and mean Δ (source −
/// plates; a negative heel strike is early) of heel strike and toe off, over the stances matched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventTiming {
    pub source: &'static str,
    pub heel_strike_ms: f64,
    pub toe_off_ms: f64,
    pub heel_strike_bias_ms: f64,
    pub toe_off_bias_ms: f64,
    pub stances: usize,
}

/// How the predicted load is split between the feet in double support (both plates over
/// 20 N), against the plates: per foot — trailing (its COP behind the other's on the plates)
/// and leading — the mean and RMS error of its vertical force (%BW), and the mean error of its
/// centre of pressure along ground's X relative to the whole-body one (m; positive: in front
/// of where the plates put it; relative, so the IMU-driven model's placement on the floor does
/// not enter).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DoubleSupportSplit {
    pub samples: usize,
    /// [trailing, leading]: (mean error, RMS error) of the vertical force, %BW.
    pub vertical: [(f64, f64); 2],
    /// [trailing, leading]: mean COP error along ground's X, m.
    pub cop_ap: [f64; 2],
    /// In single support (one plate over 20 N, the other under): the mean vertical force the
    /// prediction puts on the foot the plates see in the air, %BW, and the samples.
    pub swing_load: f64,
    pub single_samples: usize,
}

/// [`DoubleSupportSplit`] from the plates (`plate_t`, per foot force and COP) and the prediction
/// (`pred_t`, per frame per foot force and COP), each plate sample compared with the nearest
/// predicted frame (none beyond half a frame outside the prediction's span).
pub fn double_support_split(
    plate_t: &[f64],
    plate_f: &[Vec<Vector3<f64>>; 2],
    plate_p: &[Vec<Vector3<f64>>; 2],
    pred_t: &[f64],
    pred: &[[(Vector3<f64>, Vector3<f64>); 2]],
    bw: f64,
) -> DoubleSupportSplit {
    let mut out = DoubleSupportSplit::default();
    if pred_t.len() < 2 {
        return out;
    }
    let dt = (pred_t[pred_t.len() - 1] - pred_t[0]) / (pred_t.len() - 1) as f64;
    let mut sums = [[0.0f64; 3]; 2];
    let mut swing = 0.0;
    for (i, &t) in plate_t.iter().enumerate() {
        if t < pred_t[0] - 0.5 * dt || t > pred_t[pred_t.len() - 1] + 0.5 * dt {
            continue;
        }
        let (f0, f1) = (plate_f[0][i], plate_f[1][i]);
        let k = nearest(pred_t, t);
        if (f0.y > 20.0) != (f1.y > 20.0) {
            let air = usize::from(f0.y > 20.0);
            swing += pred[k][air].0.y / bw * 100.0;
            out.single_samples += 1;
            continue;
        }
        if f0.y <= 20.0 {
            continue;
        }
        let trailing = usize::from(plate_p[1][i].x < plate_p[0][i].x);
        let whole = |f: [f64; 2], x: [f64; 2]| (f[0] * x[0] + f[1] * x[1]) / (f[0] + f[1]);
        let plate_cop = whole([f0.y, f1.y], [plate_p[0][i].x, plate_p[1][i].x]);
        let [(pf0, pp0), (pf1, pp1)] = pred[k];
        let loaded = |f: Vector3<f64>, p: Vector3<f64>| f.y > 1.0 && p.x.is_finite();
        let pred_cop =
            (loaded(pf0, pp0) && loaded(pf1, pp1)).then(|| whole([pf0.y, pf1.y], [pp0.x, pp1.x]));
        for (role, foot) in [(0, trailing), (1, 1 - trailing)] {
            let (pf, pp) = pred[k][foot];
            let e = (pf.y - plate_f[foot][i].y) / bw * 100.0;
            sums[role][0] += e;
            sums[role][1] += e * e;
            // A foot the prediction leaves unloaded has no COP: it counts as on the plates'.
            sums[role][2] +=
                pred_cop.map_or(0.0, |c| (pp.x - c) - (plate_p[foot][i].x - plate_cop));
        }
        out.samples += 1;
    }
    if out.samples > 0 {
        let n = out.samples as f64;
        out.vertical = sums.map(|r| (r[0] / n, (r[1] / n).sqrt()));
        out.cop_ap = sums.map(|r| r[2] / n);
    }
    if out.single_samples > 0 {
        out.swing_load = swing / out.single_samples as f64;
    }
    out
}

/// One run's use of the reserve actuators ([`stride_host::kinetics::Kinetics::reserve_peaks`]).
#[derive(Clone, Debug, Default)]
pub struct ReserveUse {
    pub frames: usize,
    /// Peak moment, N·m, by coordinate.
    pub peaks: Vec<(String, f64)>,
}

impl ReserveUse {
    /// Over the frames from `t0` on; the peaks largest first.
    fn of(k: &Kinetics, t0: f64) -> Self {
        let mut peaks = k.reserve_peaks.clone();
        peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
        Self {
            frames: k.reserve_times.iter().filter(|&&t| t >= t0).count(),
            peaks,
        }
    }
}

/// The predicted centres of pressure against the plates' carried onto the model's own feet
/// ([`stride_host::kinetics::measured_carried`]): both in the IMU-driven world, so the model's place
/// on the floor does not enter. Per phase — [single support (the one loaded foot), the trailing
/// foot in double support, the leading foot] — mean and RMS of (predicted − carried) along the
/// walk (ground's X, positive: in front) and across it (positive: lateral), m, and the frames.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CopAgainstCarried {
    /// Per phase: [mean AP, RMS AP, mean lateral, RMS lateral].
    pub phases: [[f64; 4]; 3],
    pub frames: [usize; 3],
}

/// The phases of [`CopAgainstCarried`].
pub const COP_PHASES: [&str; 3] = ["single support", "trailing foot", "leading foot"];

/// [`CopAgainstCarried`] from per-frame feet (right, left) of the prediction and of the carried
/// plates, each carried frame matched with the predicted frame nearest in time. A foot counts
/// as loaded over 20 N on the plates; frames where the prediction leaves it unloaded (no
/// centre of pressure) are left out.
pub fn cop_against_carried(
    pred_t: &[f64],
    pred: &[[stride_host::kinetics::FootReaction; 2]],
    carried_t: &[f64],
    carried: &[[stride_host::kinetics::FootReaction; 2]],
) -> CopAgainstCarried {
    let mut sums = [[0.0f64; 4]; 3];
    let mut n = [0usize; 3];
    if pred_t.is_empty() {
        return CopAgainstCarried::default();
    }
    for (&t, c) in carried_t.iter().zip(carried) {
        let k = nearest(pred_t, t);
        let loaded = [c[0].force.y > 20.0, c[1].force.y > 20.0];
        let roles: Vec<(usize, usize)> = match loaded {
            [true, true] => {
                let trailing = usize::from(c[1].cop.x < c[0].cop.x);
                vec![(1, trailing), (2, 1 - trailing)]
            }
            [true, false] => vec![(0, 0)],
            [false, true] => vec![(0, 1)],
            [false, false] => Vec::new(),
        };
        for (phase, side) in roles {
            let (p, m) = (pred[k][side].cop, c[side].cop);
            if !(p.x.is_finite() && m.x.is_finite()) {
                continue;
            }
            let ap = p.x - m.x;
            // Ground's Z points right: lateral is +Z for the right foot, −Z for the left.
            let lateral = (p.z - m.z) * if side == 0 { 1.0 } else { -1.0 };
            let s = &mut sums[phase];
            s[0] += ap;
            s[1] += ap * ap;
            s[2] += lateral;
            s[3] += lateral * lateral;
            n[phase] += 1;
        }
    }
    let mut out = CopAgainstCarried {
        frames: n,
        ..Default::default()
    };
    for (o, (s, &n)) in out.phases.iter_mut().zip(sums.iter().zip(&n)) {
        if n > 0 {
            let n = n as f64;
            *o = [s[0] / n, (s[1] / n).sqrt(), s[2] / n, (s[3] / n).sqrt()];
        } else {
            *o = [f64::NAN; 4];
        }
    }
    out
}

/// The index of the time in the non-empty, ascending `times` nearest to `t`.
fn nearest(times: &[f64], t: f64) -> usize {
    let k = times.partition_point(|x| *x < t).min(times.len() - 1);
    if k > 0 && (t - times[k - 1]).abs() < (times[k] - t).abs() {
        k - 1
    } else {
        k
    }
}

/// A run's pelvis residuals as known generalised forces for [`predict_with_known`], per frame
/// of `times` (the run's nearest frame) and per model coordinate; none where the external
/// loads have no data, since there the residuals carry the whole body rather than a mismatch.
fn residuals_as_known(
    model: &Model,
    run: &Kinetics,
    times: &[f64],
    loads: &ExternalLoads,
) -> Vec<Vec<f64>> {
    if run.times.is_empty() {
        return Vec::new();
    }
    times
        .iter()
        .map(|&t| {
            let mut g = vec![0.0; model.coordinates.len()];
            if loads.covers(t) {
                let row = &run.residuals[nearest(&run.times, t)];
                for (&c, &r) in run.residual_coordinates.iter().zip(row) {
                    g[c] += r;
                }
            }
            g
        })
        .collect()
}

/// Where the centre of pressure travels along each loaded foot, predicted and carried (the
/// plates' on the model's own foot), as a fraction of the foot's length from its heel (0) to
/// its toe tip (1): the 5th, 50th and 95th percentiles over the frames both load the foot
/// (20 N). A healthy walk rolls from near the heel at heel strike to the forefoot at push-off;
/// a prediction whose range is narrower than the plates' puts the ground reaction's lever arms
/// about the ankle, knee and hip short at both ends of stance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CopAlongFoot {
    pub carried: [f64; 3],
    pub predicted: [f64; 3],
    pub frames: usize,
}

/// A foot's line for [`cop_along_foot`]: its heel point, its forward direction in the floor
/// plane, its length (m).
pub type FootLine = (Vector3<f64>, Vector3<f64>, f64);

/// The percentiles of [`CopAlongFoot`].
pub const COP_ALONG_PERCENTILES: [f64; 3] = [5.0, 50.0, 95.0];

/// [`CopAlongFoot`] from the predicted feet and each predicted frame's [`FootLine`]s
/// ([`stride_host::kinetics::contact::FootGeometry::heel_line`]), against the carried plates' feet,
/// each carried frame matched with the predicted frame nearest in time. None when no frame
/// loads a foot in both.
pub fn cop_along_foot(
    pred_t: &[f64],
    pred: &[[stride_host::kinetics::FootReaction; 2]],
    lines: &[[FootLine; 2]],
    carried_t: &[f64],
    carried: &[[stride_host::kinetics::FootReaction; 2]],
) -> Option<CopAlongFoot> {
    if pred_t.is_empty() || pred.len() != pred_t.len() || lines.len() != pred_t.len() {
        return None;
    }
    let (mut c_along, mut p_along) = (Vec::new(), Vec::new());
    for (&t, c) in carried_t.iter().zip(carried) {
        let k = nearest(pred_t, t);
        for side in 0..2 {
            let (m, p) = (&c[side], &pred[k][side]);
            let (heel, forward, length) = lines[k][side];
            if m.force.y <= 20.0 || p.force.y <= 20.0 || length <= 0.0 {
                continue;
            }
            let along = |cop: Vector3<f64>| (cop - heel).dot(&forward) / length;
            let (a, b) = (along(m.cop), along(p.cop));
            if a.is_finite() && b.is_finite() {
                c_along.push(a);
                p_along.push(b);
            }
        }
    }
    if c_along.is_empty() {
        return None;
    }
    let pct = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        COP_ALONG_PERCENTILES.map(|q| v[((v.len() - 1) as f64 * q / 100.0).round() as usize])
    };
    Some(CopAlongFoot {
        frames: c_along.len(),
        carried: pct(&mut c_along),
        predicted: pct(&mut p_along),
    })
}

/// Each of `times`' [`FootLine`]s (right, left) where `motion` has its feet at that time. None
/// when the model has no feet to place contacts on, or the motion no frames.
fn foot_lines(
    model: &Model,
    ankle_height: f64,
    motion: &stride_msk::analyze::Motion,
    times: &[f64],
) -> Option<Vec<[FootLine; 2]>> {
    let geometry = stride_host::kinetics::contact::foot_geometry(model, ankle_height).ok()?;
    if motion.times.is_empty() || motion.q.len() != motion.times.len() {
        return None;
    }
    let mut default = Vec::new();
    body_poses(model, &model.default_q(), &mut default);
    let mut poses = Vec::new();
    Some(
        times
            .iter()
            .map(|&t| {
                body_poses(model, &motion.q[nearest(&motion.times, t)], &mut poses);
                geometry.map(|g| {
                    let (heel, forward) = g.heel_line(&default[g.calcn], &poses[g.calcn]);
                    (heel, forward, g.length)
                })
            })
            .collect(),
    )
}

/// Each pelvis residual's mean (N or N·m, by name without `residual_`) over the frames of `k`
/// that the plates see in single support (one foot over 20 N at the plate sample nearest in
/// time; frames outside the plates' time range left out). The reference run's means say how far
/// the model's own balance is from the plates' (its dynamic inconsistency with the subject);
/// a prediction balances the same model without them, so the difference is how far its centre
/// of pressure must stand from theirs. Empty when no frame is in single support.
pub fn single_support_residuals(
    k: &Kinetics,
    plate_t: &[f64],
    plate_f: &[Vec<Vector3<f64>>; 2],
) -> Vec<(String, f64)> {
    let (Some(&t0), Some(&t1)) = (plate_t.first(), plate_t.last()) else {
        return Vec::new();
    };
    let mut sums = vec![0.0; k.residual_names.len()];
    let mut n = 0usize;
    for (t, r) in k.times.iter().zip(&k.residuals) {
        if *t < t0 || *t > t1 || r.len() != sums.len() {
            continue;
        }
        let j = nearest(plate_t, *t);
        let loaded = |side: usize| plate_f[side].get(j).is_some_and(|f| f.y > 20.0);
        if loaded(0) == loaded(1) {
            continue;
        }
        for (s, v) in sums.iter_mut().zip(r) {
            *s += v;
        }
        n += 1;
    }
    if n == 0 {
        return Vec::new();
    }
    k.residual_names
        .iter()
        .zip(sums)
        .map(|(name, s)| {
            (
                name.trim_start_matches("residual_").to_string(),
                s / n as f64,
            )
        })
        .collect()
}

/// A joint's proximodistal reaction force (IMC-PGRF against OMC-MGRF, over the stances of its
/// side) taken apart: each source's term ([`stride_host::kinetics::reaction::ForceSources`]: the
/// subtree's inertia and weight, the ground reaction, the muscles) compared on its own, and the
/// total's RMSD in double and in single support (double: the plates see the other foot loaded
/// over 20 N). Tells whether a joint force's error comes from the predicted ground reaction,
/// the recruited muscles or the motion, and in which phase.
#[derive(Clone, Debug)]
pub struct PdBreakdown {
    pub joint: &'static str,
    /// (source, agreement in %BW): inertia, ground, muscles.
    pub sources: [(&'static str, stride_lab::metrics::Agreement); 3],
    /// RMSD of the total, %BW, over the double-support and the single-support samples.
    pub rmsd_double: f64,
    pub rmsd_single: f64,
    /// The total's agreement with the reference (OMC-MGRF) put in place of the prediction over
    /// one phase at a time ([`PHASES`]): how much of the joint's ρ each phase costs, measured
    /// rather than read off the curves.
    pub with_reference: [(&'static str, stride_lab::metrics::Agreement); 3],
}

/// The phases of [`PdBreakdown::with_reference`]: initial double support (the other foot over
/// 20 N on the plates in the first half of stance, the leading foot's hand-over), terminal
/// double support (the same in the second half, the trailing foot's), single support.
pub const PHASES: [&str; 3] = [
    "initial double support",
    "terminal double support",
    "single support",
];

/// Each stance's phase ([`PHASES`] index) per sample, from the other foot's vertical force on
/// the plates resampled onto the stance (`other`, N).
pub fn stance_phases(other: &[f64]) -> Vec<usize> {
    let n = other.len();
    other
        .iter()
        .enumerate()
        .map(|(i, &f)| match (f > 20.0, 2 * i < n) {
            (true, true) => 0,
            (true, false) => 1,
            (false, _) => 2,
        })
        .collect()
}

/// The agreement of `curves` (per stance: measured, predicted) with the prediction replaced by
/// the measured curve wherever `phases` (per stance, per sample) equals `phase`.
pub fn with_reference_over(
    curves: &[(Vec<f64>, Vec<f64>)],
    phases: &[Vec<usize>],
    phase: usize,
) -> stride_lab::metrics::Agreement {
    let swapped: Vec<(Vec<f64>, Vec<f64>)> = curves
        .iter()
        .zip(phases)
        .map(|((m, p), ph)| {
            let q = m
                .iter()
                .zip(p)
                .zip(ph)
                .map(|((m, p), &k)| if k == phase { *m } else { *p })
                .collect();
            (m.clone(), q)
        })
        .collect();
    agreement(&swapped)
}

/// One coordinate of the IMU-driven fit against the optical IK over the recording, degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct CoordinateOffset {
    pub name: String,
    pub mean: f64,
    pub rms: f64,
    pub rho: f64,
}

/// [`CoordinateOffset`] of each of `coords` (model coordinate indices) between the fitted
/// coordinates (`times`, `q`, rad) and the optical IK table (`ik`, degrees or radians as it
/// says), over their common time at 100 Hz; coordinates the table lacks are left out.
pub fn coordinate_offsets(
    model: &Model,
    coords: &[usize],
    times: &[f64],
    q: &[Vec<f64>],
    ik: &Table,
) -> Vec<CoordinateOffset> {
    let mut out = Vec::new();
    if times.len() < 2 || ik.time.len() < 2 {
        return out;
    }
    let t0 = ik.time[0].max(times[0]);
    let t1 = ik.time[ik.time.len() - 1].min(times[times.len() - 1]);
    if t1 <= t0 {
        return out;
    }
    let scale = if ik.in_degrees {
        1.0
    } else {
        180.0 / std::f64::consts::PI
    };
    let n = ((t1 - t0) * 100.0) as usize + 1;
    for &c in coords {
        let name = &model.coordinates[c].name;
        let Some(col) = ik.column(name) else {
            continue;
        };
        let meas: Vec<f64> = ik.column_values(col).iter().map(|v| v * scale).collect();
        let pred: Vec<f64> = q.iter().map(|r| r[c].to_degrees()).collect();
        let m = resample(&ik.time, &meas, t0, t1, n);
        let p = resample(times, &pred, t0, t1, n);
        let d: Vec<f64> = p.iter().zip(&m).map(|(a, b)| a - b).collect();
        let mean = d.iter().sum::<f64>() / n as f64;
        let rms = (d.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt();
        out.push(CoordinateOffset {
            name: name.clone(),
            mean,
            rms,
            rho: stride_lab::metrics::pearson(&m, &p),
        });
    }
    out
}

/// The seed's IMC-PGRF figures (Karatsidis et al., Tables 2 and 3): ρ and RMSD.
fn seed(name: &str) -> Option<(f64, f64)> {
    Some(match name {
        "ankle_force_ap" => (0.84, 22.2),
        "ankle_force_ml" => (0.93, 24.3),
        "ankle_force_pd" => (0.93, 88.5),
        "ankle_moment_eversion" => (0.76, 0.6),
        "ankle_moment_plantar_flexion" => (0.93, 1.6),
        "ankle_moment_axial" => (0.67, 0.5),
        "knee_force_ap" => (0.82, 30.6),
        "knee_force_ml" => (0.91, 12.0),
        "knee_force_pd" => (0.90, 63.1),
        "knee_moment_abduction" => (0.81, 1.1),
        "knee_moment_flexion" => (0.58, 1.9),
        "knee_moment_axial" => (0.73, 0.3),
        "hip_force_ap" => (0.71, 17.6),
        "hip_force_ml" => (0.73, 27.0),
        "hip_force_pd" => (0.78, 102.8),
        "hip_moment_abduction" => (0.83, 1.4),
        "hip_moment_flexion" => (0.92, 2.2),
        "hip_moment_external_rotation" => (0.50, 0.5),
        "subtalar_eversion" => (0.81, 9.7),
        "ankle_flexion" => (0.95, 4.1),
        "knee_flexion" => (0.99, 4.4),
        "hip_abduction" => (0.91, 4.1),
        "hip_rotation" => (0.68, 6.5),
        "hip_flexion" => (0.99, 5.7),
        other => return seed_figures(other),
    })
}

/// Joint components: (joint, force names [AP, PD, ML] in frame-axis order X, Y, Z; moment names
/// about X, Y, Z).
const JOINTS: [(&str, [&str; 3], [&str; 3]); 3] = [
    (
        "ankle",
        ["ankle_force_ap", "ankle_force_pd", "ankle_force_ml"],
        [
            "ankle_moment_eversion",
            "ankle_moment_axial",
            "ankle_moment_plantar_flexion",
        ],
    ),
    (
        "knee",
        ["knee_force_ap", "knee_force_pd", "knee_force_ml"],
        [
            "knee_moment_abduction",
            "knee_moment_axial",
            "knee_moment_flexion",
        ],
    ),
    (
        "hip",
        ["hip_force_ap", "hip_force_pd", "hip_force_ml"],
        [
            "hip_moment_abduction",
            "hip_moment_external_rotation",
            "hip_moment_flexion",
        ],
    ),
];

/// The seed's table order for the joint rows.
fn joint_order() -> Vec<&'static str> {
    let mut v = Vec::new();
    for (_, f, m) in JOINTS {
        v.extend([f[0], f[2], f[1]]);
        v.extend([m[0], m[2], m[1]]);
    }
    v
}

/// Joint angles: (report name, coordinate base name, sign).
const ANGLES: [(&str, &str, f64); 6] = [
    ("subtalar_eversion", "subtalar_angle", -1.0),
    ("ankle_flexion", "ankle_angle", 1.0),
    ("knee_flexion", "knee_angle", -1.0),
    ("hip_abduction", "hip_adduction", -1.0),
    ("hip_rotation", "hip_rotation", 1.0),
    ("hip_flexion", "hip_flexion", 1.0),
];

/// The six ground reaction components (`grf_*` in %BW, `grm_*` in %BW·BH about the pelvis'
/// ground projection) of a prediction against the plates over every stance, with the seed's
/// figures. `reference_pelvis` is the optical motion's pelvis origin on its times (the
/// plates' moments are taken about it); `pelvis` the prediction's, one per frame.
fn ground_components(
    forces: &super::grf::Force,
    stance: &[(usize, f64, f64)],
    (reference_times, reference_pelvis): (&[f64], &[Vector3<f64>]),
    predicted: &Kinetics,
    pelvis: &[Vector3<f64>],
    bw: f64,
    bwbh: f64,
) -> Vec<Component> {
    let mut curves: Vec<Vec<(Vec<f64>, Vec<f64>)>> = vec![Vec::new(); 6];
    let normalised = |f: Vector3<f64>, m: Vector3<f64>| percent_bw(f, m, bw, bwbh);
    for &(side, t0, t1) in stance {
        let (tm, meas) = plate_stance(
            forces,
            (side, t0, t1),
            |t| interp(reference_times, reference_pelvis, t),
            bw,
            bwbh,
        );
        let mut pred: Vec<Vec<f64>> = vec![Vec::new(); 6];
        let mut tp = Vec::new();
        for (k, &t) in predicted.times.iter().enumerate() {
            if t < t0 - 0.02 || t > t1 + 0.02 {
                continue;
            }
            let foot = predicted.feet[k][side];
            let pel = pelvis[k];
            let m = if foot.cop.x.is_finite() {
                (foot.cop - Vector3::new(pel.x, 0.0, pel.z)).cross(&foot.force)
                    + Vector3::new(0.0, foot.free_moment, 0.0)
            } else {
                Vector3::zeros()
            };
            for (s, v) in pred.iter_mut().zip(normalised(foot.force, m)) {
                s.push(v);
            }
            tp.push(t);
        }
        push_stance_curves(&mut curves, (&tm, &meas), (&tp, &pred), (t0, t1));
    }
    GROUND_COMPONENTS
        .iter()
        .zip(curves)
        .map(|(name, c)| Component::ground_reaction(name, c, seed(name)))
        .collect()
}

/// The floor's velocity as the optical stance feet show it: the mean horizontal velocity of
/// each foot's calcaneus over the middle 40 % of its plate stances (foot flat), m/s in ground,
/// with the number of frames averaged. A treadmill's belt shows as about −1 m/s along X; a lab
/// floor as a few cm/s. `ankle_height` as [`KineticsOptions::ankle_height`]. None without a
/// model foot or a frame in any stance.
pub fn floor_velocity_from_stances(
    model: &Model,
    ankle_height: f64,
    times: &[f64],
    q: &[Vec<f64>],
    stance: &[(usize, f64, f64)],
) -> Option<(Vector3<f64>, usize)> {
    let feet = stride_host::kinetics::contact::foot_geometry(model, ankle_height).ok()?;
    let mut poses = Vec::new();
    let mut at = |k: usize, body: usize| {
        body_poses(model, &q[k], &mut poses);
        poses[body].trans
    };
    let (mut sum, mut n) = (Vector3::zeros(), 0usize);
    for &(side, t0, t1) in stance {
        let (a, b) = (t0 + 0.3 * (t1 - t0), t0 + 0.7 * (t1 - t0));
        let body = feet[side].calcn;
        for k in 1..times.len() {
            if times[k - 1] < a || times[k] > b {
                continue;
            }
            let dt = times[k] - times[k - 1];
            if dt <= 0.0 {
                continue;
            }
            let v = (at(k, body) - at(k - 1, body)) / dt;
            sum += Vector3::new(v.x, 0.0, v.z);
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64, n))
}

/// Row `t`'s value of column `c`, linear between the rows around `t` (clamped at the ends).
fn interp_scalar(times: &[f64], rows: &[Vec<f64>], c: usize, t: f64) -> f64 {
    let i = times.partition_point(|&x| x < t);
    if i == 0 {
        return rows[0][c];
    }
    if i >= times.len() {
        return rows[times.len() - 1][c];
    }
    let (ta, tb) = (times[i - 1], times[i]);
    let w = if tb > ta { (t - ta) / (tb - ta) } else { 0.0 };
    rows[i - 1][c] * (1.0 - w) + rows[i][c] * w
}

fn input(e: impl std::fmt::Display) -> GrfEvalError {
    GrfEvalError::Input(e.to_string())
}

/// Pelvis origin per frame of a run.
fn pelvis_origins(model: &Model, q: &[Vec<f64>]) -> Vec<Vector3<f64>> {
    let root = model
        .joints
        .iter()
        .find(|j| j.parent_body == 0)
        .map_or(1, |j| j.child_body);
    let mut poses = Vec::new();
    q.iter()
        .map(|qq| {
            body_poses(model, qq, &mut poses);
            poses[root].trans
        })
        .collect()
}

fn interp(t: &[f64], v: &[Vector3<f64>], x: f64) -> Vector3<f64> {
    let cols: Vec<Vec<f64>> = (0..3).map(|k| v.iter().map(|p| p[k]).collect()).collect();
    let r: Vec<f64> = cols.iter().map(|c| resample(t, c, x, x, 1)[0]).collect();
    Vector3::new(r[0], r[1], r[2])
}

/// Runs the evaluation. `model_path` overrides the trial's model.
pub fn evaluate(
    spec_path: &Path,
    model_path: Option<&Path>,
    seed_value: u64,
    opts: &KineticsOptions,
) -> Result<KineticsReport, GrfEvalError> {
    evaluate_with(
        spec_path,
        model_path,
        seed_value,
        opts,
        &EvalChoices::default(),
    )
}

/// Where the optical reference's kinematics come from (`--reference-ik`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ReferenceIk {
    /// The trial's IK on the model it was solved for; on another model that carries at least
    /// [`STRIDE_IK_MIN_MARKERS`] of the trial's markers, stride's marker IK on that model (so
    /// the reference stands on that model's feet); on one that does not, `Placed`; the trial's
    /// IK by coordinate name where neither can be done.
    #[default]
    Auto,
    /// The trial's IK `.mot`, on any model (coordinates taken by name).
    Trial,
    /// stride's marker IK ([`stride_msk::ik`]) of the trial's markers on the model's own
    /// markers, with the trial's `[ik]` weights and held coordinates.
    Stride,
    /// stride's marker IK with the trial's markers placed on the model's bodies first
    /// ([`stride_msk::ik::place_markers`], from the trial's IK pose taken by coordinate name):
    /// for a model without the trial's markers, such as the built-in one.
    Placed,
}

/// The fewest shared markers for which `Auto` solves its own IK: three per segment of a
/// pelvis, two thighs and two shanks, the feet and trunk aside.
pub const STRIDE_IK_MIN_MARKERS: usize = 12;

/// The evaluation's own choices beyond the host pipeline's options.
#[derive(Clone, Debug, Default)]
pub struct EvalChoices {
    /// Model coordinates of the ceiling run taken from the optical IK (a diagnostic: which
    /// coordinates' errors hold the joint reactions back). A name the model lacks is an error.
    pub ceiling_optical: Vec<String>,
    pub reference_ik: ReferenceIk,
}

/// The optical reference's coordinates and where they come from.
struct ReferenceKinematics {
    table: Table,
    /// The file they were read from, or the marker file stride's IK solved.
    path: PathBuf,
    /// Whether they were solved for this model.
    own: bool,
    /// Said in the report.
    source: String,
}

/// The reference's kinematics as `choice` says ([`ReferenceIk`]).
fn reference_kinematics(
    spec: &TrialSpec,
    spec_path: &Path,
    model: &Model,
    model_name: &str,
    trial_model: bool,
    choice: ReferenceIk,
    warnings: &mut Vec<String>,
) -> Result<ReferenceKinematics, GrfEvalError> {
    let markers_path = spec.markers_path();
    let markers = stride_lab::formats::trc::Markers::read(&markers_path).map_err(input)?;
    let shared = model
        .markers
        .iter()
        .filter(|m| markers.index(&m.name).is_some())
        .count();
    let ik_path = spec.ik_path();
    let assign = marker_bodies(spec, model);
    let placeable = ik_path.is_some() && assign.len() >= STRIDE_IK_MIN_MARKERS;
    let source = match choice {
        ReferenceIk::Trial => ReferenceIk::Trial,
        ReferenceIk::Stride => ReferenceIk::Stride,
        ReferenceIk::Placed => ReferenceIk::Placed,
        ReferenceIk::Auto if trial_model && ik_path.is_some() => ReferenceIk::Trial,
        ReferenceIk::Auto if shared >= STRIDE_IK_MIN_MARKERS => ReferenceIk::Stride,
        ReferenceIk::Auto if placeable => ReferenceIk::Placed,
        ReferenceIk::Auto => ReferenceIk::Trial,
    };
    let trial_ik = || -> Result<(PathBuf, Table), GrfEvalError> {
        let path = ik_path.clone().ok_or_else(|| {
            GrfEvalError::Input(format!(
                "{}: the optical reference needs [files] ik = \"….mot\", or a model carrying at least {STRIDE_IK_MIN_MARKERS} of the trial's markers for stride's own IK ({model_name} carries {shared})",
                spec_path.display()
            ))
        })?;
        let table = Table::read(&path).map_err(input)?;
        Ok((path, table))
    };
    if source == ReferenceIk::Trial {
        let (path, table) = trial_ik()?;
        let source = if trial_model {
            format!("the trial's IK {}", path.display())
        } else {
            format!(
                "the trial's IK {} taken by coordinate name (solved for another model; {model_name} carries {shared} of the trial's markers)",
                path.display()
            )
        };
        return Ok(ReferenceKinematics {
            table,
            path,
            own: trial_model,
            source,
        });
    }
    // stride's marker IK: on the model's own markers, or on the trial's markers placed on the
    // model's bodies from the trial's IK pose (coordinates by name).
    let placed_model;
    let (ik_model, how) = if source == ReferenceIk::Placed {
        let (path, table) = trial_ik()?;
        let q = poses_at(model, &table, &markers.time);
        let seen: Vec<usize> = (0..q.len()).filter(|&k| q[k].is_some()).collect();
        if seen.is_empty() {
            return Err(GrfEvalError::Input(format!(
                "{}: covers none of the times of {}, so the trial's markers cannot be placed on {model_name}",
                path.display(),
                markers_path.display()
            )));
        }
        let mut m = model.clone();
        m.markers = stride_msk::ik::place_markers(
            model,
            &assign,
            &markers.names,
            &seen
                .iter()
                .map(|&k| markers.frames[k].clone())
                .collect::<Vec<_>>(),
            &seen
                .iter()
                .filter_map(|&k| q[k].clone())
                .collect::<Vec<_>>(),
        );
        placed_model = m;
        let cols: Vec<Option<usize>> = model
            .coordinates
            .iter()
            .map(|c| table.column(&c.name))
            .collect();
        let flipped: Vec<&str> = sign_conventions(model, &table, &cols)
            .iter()
            .zip(&model.coordinates)
            .filter(|(s, _)| **s < 0.0)
            .map(|(_, c)| c.name.as_str())
            .collect();
        let signs = if flipped.is_empty() {
            String::new()
        } else {
            format!(
                "; {} taken with the opposite sign, their values lying outside the model's range",
                flipped.join(", ")
            )
        };
        (
            &placed_model,
            format!(
                "the trial's markers placed on its bodies from the pose of the trial's IK {} ({} frames{signs})",
                path.display(),
                seen.len()
            ),
        )
    } else {
        (model, "its own markers".to_string())
    };
    let (settings, unknown) =
        stride_msk::ik::MarkerIkSettings::from_user(model, &spec.ik.weights, &spec.ik.fixed);
    for name in unknown {
        warnings.push(format!(
            "{}: ik.fixed.{name}: {model_name} has no such coordinate; left free",
            spec_path.display()
        ));
    }
    let sol = stride_msk::ik::solve(
        ik_model,
        &markers.names,
        &markers.time,
        &markers.frames,
        &settings,
    )
    .map_err(|e| {
        GrfEvalError::Input(format!(
            "{}: stride's marker IK on {model_name}: {e}",
            markers_path.display()
        ))
    })?;
    let (rms, worst, worst_name) = sol.summary();
    let source = format!(
        "stride's marker IK of {} on {model_name} ({how}): {} markers, {} frames ({} held: too few markers), marker error RMS {:.1} mm, worst {:.1} mm ({worst_name})",
        markers_path.display(),
        sol.markers.len(),
        sol.rms_m.len(),
        sol.held_frames.len(),
        rms * 1e3,
        worst * 1e3,
    );
    Ok(ReferenceKinematics {
        table: sol.table,
        path: markers_path,
        own: true,
        source,
    })
}

/// The trial's markers of the pelvis, trunk, thighs, shanks and feet (its `[segments]`) with
/// the model body each belongs to ([`Mapping::default_for`]); the head's and arms' are left
/// out (the gait models carry them on no body that follows them).
fn marker_bodies(spec: &TrialSpec, model: &Model) -> Vec<(String, usize)> {
    use stride_core::body::Segment;
    let Ok(mapping) = Mapping::default_for(model) else {
        return Vec::new();
    };
    let keys = [
        ("pelvis", Segment::Pelvis),
        ("trunk", Segment::Sternum),
        ("right_thigh", Segment::RightUpperLeg),
        ("right_shank", Segment::RightLowerLeg),
        ("right_foot", Segment::RightFoot),
        ("left_thigh", Segment::LeftUpperLeg),
        ("left_shank", Segment::LeftLowerLeg),
        ("left_foot", Segment::LeftFoot),
    ];
    let mut out: Vec<(String, usize)> = Vec::new();
    for (key, segment) in keys {
        let Some(t) = mapping.targets.iter().find(|t| t.segment == segment) else {
            continue;
        };
        for name in spec.segment(key) {
            if !out.iter().any(|(n, _)| n == name) {
                out.push((name.clone(), t.body));
            }
        }
    }
    out
}

/// The model's coordinates per time of `times`, from an IK table's row at that time (within
/// half a row's spacing; coordinates by name, others at their defaults); None where it has no
/// row.
fn poses_at(model: &Model, table: &Table, times: &[f64]) -> Vec<Option<Vec<f64>>> {
    let half = if table.time.len() > 1 {
        0.5 * (table.time[table.time.len() - 1] - table.time[0]) / (table.time.len() - 1) as f64
    } else {
        0.0
    };
    let cols: Vec<Option<usize>> = model
        .coordinates
        .iter()
        .map(|c| table.column(&c.name))
        .collect();
    let signs = sign_conventions(model, table, &cols);
    times
        .iter()
        .map(|&t| {
            if table.time.is_empty() {
                return None;
            }
            let r = nearest(&table.time, t);
            if (table.time[r] - t).abs() > half + 1e-9 {
                return None;
            }
            let mut q = model.default_q();
            for (c, col) in cols.iter().enumerate() {
                if let Some(col) = col {
                    let v = table.rows[r][*col] * signs[c];
                    q[c] = if table.in_degrees
                        && model.coordinates[c].motion == MotionType::Rotational
                    {
                        v.to_radians()
                    } else {
                        v
                    };
                }
            }
            Some(q)
        })
        .collect()
}

/// Per model coordinate, the sign that brings an IK table's column into the model's
/// convention: −1 for a rotational coordinate whose values lie mostly outside the model's
/// range while their negatives lie inside (gait2392 flexes the knee negative, Rajagopal's
/// models positive), else 1.
fn sign_conventions(model: &Model, table: &Table, cols: &[Option<usize>]) -> Vec<f64> {
    model
        .coordinates
        .iter()
        .zip(cols)
        .map(|(c, col)| {
            let Some(col) = col else { return 1.0 };
            if c.motion != MotionType::Rotational || table.rows.is_empty() {
                return 1.0;
            }
            let [lo, hi] = c.range;
            let slack = 5f64.to_radians();
            let inside = |sign: f64| {
                table
                    .rows
                    .iter()
                    .filter(|row| {
                        let v = row[*col] * sign;
                        let v = if table.in_degrees { v.to_radians() } else { v };
                        v >= lo - slack && v <= hi + slack
                    })
                    .count() as f64
                    / table.rows.len() as f64
            };
            if inside(1.0) < 0.5 && inside(-1.0) > 0.9 {
                -1.0
            } else {
                1.0
            }
        })
        .collect()
}

/// [`evaluate`] with the evaluation's choices: where the reference kinematics come from, and
/// the named coordinates of the ceiling run (the IMU-driven motion with the measured forces)
/// taken from the optical IK instead — which coordinates' errors hold the joint reactions
/// back, measured rather than guessed (on subject01 walk1 with gait2392, `pelvis_tilt`,
/// `hip_flexion_r` and `hip_flexion_l` alone raise the hip PD ceiling 0.924 → 0.991).
pub fn evaluate_with(
    spec_path: &Path,
    model_path: Option<&Path>,
    seed_value: u64,
    opts: &KineticsOptions,
    choices: &EvalChoices,
) -> Result<KineticsReport, GrfEvalError> {
    let ceiling_optical = choices.ceiling_optical.as_slice();
    let spec = TrialSpec::load(spec_path).map_err(input)?;
    // The model: --model (a file, or `builtin`), else the trial's, else stride's built-in
    // lower-limb model scaled to the subject.
    let chosen: Option<PathBuf> = model_path
        .map(Path::to_path_buf)
        .or_else(|| spec.model_path());
    let builtin = |height: f64| {
        stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(
            height,
            spec.subject.mass_kg,
        ))
    };
    let (model, model_name) = match &chosen {
        Some(p) if p.as_os_str() != "builtin" => {
            (Model::from_file(p).map_err(input)?, p.display().to_string())
        }
        _ => {
            // The height from the trial (or its head marker, as the virtual IMUs use).
            let markers = stride_lab::formats::trc::Markers::read(&spec.markers_path()).map_err(input)?;
            let height = stride_sim::mocap::MarkerMotion::from_trial(&spec, spec_path, &markers)
                .map_err(input)?
                .height_m;
            (builtin(height), "built-in lower-limb model".to_string())
        }
    };
    let trial_model = chosen.is_some() && chosen == spec.model_path();
    let loads_path = spec.external_loads_path().ok_or_else(|| {
        GrfEvalError::Input(format!(
            "{}: the optical reference needs [files] external_loads = \"….xml\"",
            spec_path.display()
        ))
    })?;
    let loads = ExternalLoads::from_file(&loads_path, &model).map_err(input)?;
    let swap: Vec<usize> = ceiling_optical
        .iter()
        .map(|n| {
            model.coordinate_index(n).ok_or_else(|| {
                GrfEvalError::Input(format!(
                    "--ceiling-optical {n}: model {model_name} has no such coordinate"
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let forces = read_forces(&spec)?;
    let mass = spec.subject.mass_kg;
    let bw = mass * 9.80665;
    let mut warnings = Vec::new();

    // IMC-PGRF.
    let (motion, frames) = super::grf::run_trial(&spec, spec_path, seed_value)?;
    let height = motion.height_m;
    let bwbh = bw * height;
    let offset = motion.trial_t0 - motion.sim_time(0.0);
    let to_trial = |f: &stride_core::protocol::SegmentFrame| f.t.micros as f64 * 1e-6 + offset;
    let mut mapping = Mapping::default_for(&model).map_err(input)?;
    // The trial names the markers that define stride's pelvis and trunk; where the model has
    // them too, its bodies are registered to those definitions.
    let pelvis = spec.segment("pelvis");
    let trunk = spec.segment("trunk"); // [sternum, right acromion, left acromion]
    let landmarks = Landmarks {
        pelvis: (pelvis.len() >= 3)
            .then(|| [pelvis[0].clone(), pelvis[1].clone(), pelvis[2].clone()]),
        shoulders: (trunk.len() >= 3).then(|| [trunk[1].clone(), trunk[2].clone()]),
    };
    if opts.landmark_registration {
        for note in mapping.register_to_landmarks(&model, &landmarks, height) {
            warnings.push(note);
        }
    }
    let mut opts = opts.clone();
    opts.height_m = opts.height_m.or(Some(height));
    let opts = &opts;
    let clock = std::time::Instant::now();
    let imc = kinematics_from_frames(&model, &mapping, &frames, &to_trial, opts, &mut warnings)
        .map_err(input)?;
    let fit_s = clock.elapsed().as_secs_f64();
    let reference_ik = reference_kinematics(
        &spec,
        spec_path,
        &model,
        &model_name,
        trial_model,
        choices.reference_ik,
        &mut warnings,
    )?;
    let (ik, ik_path, ik_model) = (&reference_ik.table, &reference_ik.path, reference_ik.own);
    let omc_motion = coordinates_motion(&model, ik, ik_path, Some(6.0), None, None, &mut warnings)
        .map_err(input)?;
    let predicted = predict(&model, &imc.motion, mass, opts, &mut warnings).map_err(input)?;
    let wall = clock.elapsed().as_secs_f64();

    // OMC-MGRF.
    let reference =
        measured(&model, &omc_motion, &loads, 1000.0, opts, &mut warnings).map_err(input)?;

    // The ceiling the motion sets: the IMU-driven model with the optical pelvis translation (as
    // the plates' frame is the lab's) and the measured forces, over the optical IK's time.
    let ceiling_kinetics = match stride_msk::model::root_translation_axes(&model) {
        Some(axes) if !omc_motion.times.is_empty() => {
            let mut m = stride_msk::analyze::Motion {
                times: Vec::new(),
                q: Vec::new(),
                u: Vec::new(),
                a: Vec::new(),
            };
            let (t0, t1) = (
                omc_motion.times[0],
                omc_motion.times[omc_motion.times.len() - 1],
            );
            for (k, &t) in imc.motion.times.iter().enumerate() {
                if t < t0 || t > t1 {
                    continue;
                }
                let (mut q, mut u, mut a) = (
                    imc.motion.q[k].clone(),
                    imc.motion.u[k].clone(),
                    imc.motion.a[k].clone(),
                );
                for c in axes.iter().flatten().copied().chain(swap.iter().copied()) {
                    q[c] = interp_scalar(&omc_motion.times, &omc_motion.q, c, t);
                    u[c] = interp_scalar(&omc_motion.times, &omc_motion.u, c, t);
                    a[c] = interp_scalar(&omc_motion.times, &omc_motion.a, c, t);
                }
                m.times.push(t);
                m.q.push(q);
                m.u.push(u);
                m.a.push(a);
            }
            let mut quiet = Vec::new();
            (m.times.len() >= 2)
                .then(|| measured(&model, &m, &loads, 1000.0, opts, &mut quiet).ok())
                .flatten()
        }
        _ => None,
    };

    let stance = stances(&forces, 20.0);
    if stance.is_empty() {
        return Err(GrfEvalError::Input(format!(
            "{}: no complete stance in the force file",
            spec.forces_path().display()
        )));
    }
    let imc_pelvis = pelvis_origins(&model, &imc.motion.q);
    let omc_pelvis = pelvis_origins(&model, &omc_motion.q);
    let mut components: Vec<Component> = Vec::new();

    // Ground: plates against contact actuators.
    let ground = |k: &Kinetics, pelvis: &[Vector3<f64>]| {
        ground_components(
            &forces,
            &stance,
            (&omc_motion.times, &omc_pelvis),
            k,
            pelvis,
            bw,
            bwbh,
        )
    };
    components.extend(ground(&predicted, &imc_pelvis));
    components.sort_by_key(|c| super::grf::TABLE_ORDER.iter().position(|n| *n == c.name));

    // Joints: reactions of the stance side over its stances.
    let mut joint_components = Vec::new();
    for (joint, fnames, mnames) in JOINTS {
        let mut curves: Vec<Vec<(Vec<f64>, Vec<f64>)>> = vec![Vec::new(); 6];
        for &(side, t0, t1) in &stance {
            let Some((jp, jr)) = joint_pair(&predicted, &reference, joint, side) else {
                continue;
            };
            let series = |k: &Kinetics, j: usize, c: usize| -> Vec<f64> {
                k.reactions
                    .iter()
                    .map(|r| {
                        if c < 3 {
                            r[j].force[c] / bw * 100.0
                        } else {
                            r[j].moment[c - 3] / bwbh * 100.0
                        }
                    })
                    .collect()
            };
            for (c, curve) in curves.iter_mut().enumerate() {
                let m = series(&reference, jr, c);
                let p = series(&predicted, jp, c);
                curve.push((
                    resample(&reference.times, &m, t0, t1, 101),
                    resample(&predicted.times, &p, t0, t1, 101),
                ));
            }
        }
        for (c, curve) in curves.into_iter().enumerate() {
            let name = if c < 3 { fnames[c] } else { mnames[c - 3] };
            joint_components.push(Component {
                name,
                unit: if c < 3 { "%BW" } else { "%BW·BH" },
                agreement: agreement(&curve),
                curves: curve,
                seed: seed(name),
            });
        }
    }
    // Each joint's proximodistal force of a run (a ceiling, OMC-PGRF) against OMC-MGRF over the stances.
    let pd_agreements = |ck: &Kinetics| {
        let mut out = Vec::new();
        for (joint, fnames, _) in JOINTS {
            let mut curve = Vec::new();
            for &(side, t0, t1) in &stance {
                let Some((jc, jr)) = joint_pair(ck, &reference, joint, side) else {
                    continue;
                };
                let pd = |k: &Kinetics, j: usize| -> Vec<f64> {
                    let v: Vec<f64> = k
                        .reactions
                        .iter()
                        .map(|r| r[j].force[1] / bw * 100.0)
                        .collect();
                    resample(&k.times, &v, t0, t1, 101)
                };
                curve.push((pd(&reference, jr), pd(ck, jc)));
            }
            if !curve.is_empty() {
                out.push((fnames[1], agreement(&curve)));
            }
        }
        out
    };
    let ceiling = ceiling_kinetics
        .as_ref()
        .map(pd_agreements)
        .unwrap_or_default();
    // The same with the IMU-driven motion's own pelvis translation and the plates' loads
    // carried by the feet from the optical motion: the motion's effect on the joint reactions
    // given the right ground reaction on the model's own feet (as a prediction has it).
    let carried_kinetics = {
        let (t0, t1) = (
            omc_motion.times.first().copied().unwrap_or(f64::INFINITY),
            omc_motion
                .times
                .last()
                .copied()
                .unwrap_or(f64::NEG_INFINITY),
        );
        let keep: Vec<usize> = (0..imc.motion.times.len())
            .filter(|&k| imc.motion.times[k] >= t0 && imc.motion.times[k] <= t1)
            .collect();
        let m = stride_msk::analyze::Motion {
            times: keep.iter().map(|&k| imc.motion.times[k]).collect(),
            q: keep.iter().map(|&k| imc.motion.q[k].clone()).collect(),
            u: keep.iter().map(|&k| imc.motion.u[k].clone()).collect(),
            a: keep.iter().map(|&k| imc.motion.a[k].clone()).collect(),
        };
        let mut quiet = Vec::new();
        (m.times.len() >= 2)
            .then(|| {
                stride_host::kinetics::measured_carried(
                    &model,
                    &m,
                    &loads,
                    Some(&omc_motion),
                    1000.0,
                    opts,
                    &mut quiet,
                )
                .ok()
            })
            .flatten()
    };
    let ceiling_carried = carried_kinetics
        .as_ref()
        .map(pd_agreements)
        .unwrap_or_default();
    // OMC-PGRF: the same prediction on the optical motion.
    let optical_predicted = {
        let mut quiet = Vec::new();
        // The optical motion is in the lab: on a treadmill its stance feet ride the belt, and
        // the seed's speed threshold means slip on the surface the foot stands on.
        let mut optical_opts = opts.clone();
        if let Some((v, _)) = floor_velocity_from_stances(
            &model,
            opts.ankle_height,
            &omc_motion.times,
            &omc_motion.q,
            &stance,
        ) {
            optical_opts.contact.floor_velocity = v;
        }
        let floor_velocity = optical_opts.contact.floor_velocity;
        let agreements = |k: &Kinetics| {
            let mut out: Vec<(&'static str, stride_lab::metrics::Agreement)> = ground(k, &omc_pelvis)
                .into_iter()
                .map(|c| (c.name, c.agreement))
                .collect();
            out.sort_by_key(|(n, _)| super::grf::TABLE_ORDER.iter().position(|t| t == n));
            out.extend(pd_agreements(k));
            out
        };
        let plain = match predict(&model, &omc_motion, mass, &optical_opts, &mut quiet) {
            Ok(k) => {
                // Against the plates on the optical motion's own feet (the reference run).
                let along = foot_lines(&model, opts.ankle_height, &omc_motion, &k.times).and_then(
                    |lines| {
                        cop_along_foot(&k.times, &k.feet, &lines, &reference.times, &reference.feet)
                    },
                );
                (agreements(&k), along)
            }
            Err(e) => {
                warnings.push(format!("the prediction on the optical motion failed: {e}"));
                (Vec::new(), None)
            }
        };
        let known = residuals_as_known(&model, &reference, &omc_motion.times, &loads);
        let consistent = match predict_with_known(
            &model,
            &omc_motion,
            mass,
            &optical_opts,
            &known,
            &mut quiet,
        ) {
            Ok(k) => agreements(&k),
            Err(e) => {
                warnings.push(format!(
                        "the prediction on the optical motion with the reference's residuals failed: {e}"
                    ));
                Vec::new()
            }
        };
        (plain.0, consistent, floor_velocity, plain.1)
    };
    let (
        optical_predicted,
        optical_predicted_consistent,
        optical_floor_velocity,
        optical_cop_along,
    ) = optical_predicted;
    let cop_carried = carried_kinetics
        .as_ref()
        .map(|c| cop_against_carried(&predicted.times, &predicted.feet, &c.times, &c.feet));
    let cop_along = carried_kinetics.as_ref().and_then(|c| {
        let lines = foot_lines(&model, opts.ankle_height, &imc.motion, &predicted.times)?;
        cop_along_foot(&predicted.times, &predicted.feet, &lines, &c.times, &c.feet)
    });
    let mut pd_breakdown = Vec::new();
    for (joint, _, _) in JOINTS {
        let mut terms: [Vec<(Vec<f64>, Vec<f64>)>; 3] = Default::default();
        let (mut sq_double, mut n_double, mut sq_single, mut n_single) = (0.0, 0usize, 0.0, 0usize);
        let (mut totals, mut phases) = (Vec::new(), Vec::new());
        for &(side, t0, t1) in &stance {
            let Some((jp, jr)) = joint_pair(&predicted, &reference, joint, side) else {
                continue;
            };
            let term = |k: &Kinetics, j: usize, which: Option<usize>| -> Vec<f64> {
                let v: Vec<f64> = k
                    .reactions
                    .iter()
                    .map(|r| {
                        let s = r[j].sources;
                        let x = match which {
                            Some(0) => s.inertia[1],
                            Some(1) => s.ground[1],
                            Some(_) => s.muscles[1],
                            None => r[j].force[1],
                        };
                        x / bw * 100.0
                    })
                    .collect();
                resample(&k.times, &v, t0, t1, 101)
            };
            for (w, t) in terms.iter_mut().enumerate() {
                t.push((term(&reference, jr, Some(w)), term(&predicted, jp, Some(w))));
            }
            let (m, p) = (term(&reference, jr, None), term(&predicted, jp, None));
            let other: Vec<f64> = forces.f[1 - side].iter().map(|v| v.y).collect();
            let other = resample(&forces.t, &other, t0, t1, 101);
            phases.push(stance_phases(&other));
            totals.push((m.clone(), p.clone()));
            for i in 0..101 {
                let e2 = (p[i] - m[i]).powi(2);
                if other[i] > 20.0 {
                    sq_double += e2;
                    n_double += 1;
                } else {
                    sq_single += e2;
                    n_single += 1;
                }
            }
        }
        if terms[0].is_empty() {
            continue;
        }
        let rms = |sq: f64, n: usize| {
            if n == 0 {
                f64::NAN
            } else {
                (sq / n as f64).sqrt()
            }
        };
        let [a, b, c] = terms;
        pd_breakdown.push(PdBreakdown {
            joint,
            sources: [
                ("inertia", agreement(&a)),
                ("ground", agreement(&b)),
                ("muscles", agreement(&c)),
            ],
            rmsd_double: rms(sq_double, n_double),
            rmsd_single: rms(sq_single, n_single),
            with_reference: [0, 1, 2]
                .map(|k| (PHASES[k], with_reference_over(&totals, &phases, k))),
        });
    }
    let order = joint_order();
    joint_components.sort_by_key(|c| order.iter().position(|n| *n == c.name));
    components.extend(joint_components);

    // Joint angles: fitted coordinates against the optical IK.
    let scale = if ik.in_degrees {
        1.0
    } else {
        180.0 / std::f64::consts::PI
    };
    for (name, coord, sign) in ANGLES {
        let mut pairs = Vec::new();
        for suffix in ["_r", "_l"] {
            let label = format!("{coord}{suffix}");
            let (Some(col), Some(ci)) = (ik.column(&label), model.coordinate_index(&label)) else {
                continue;
            };
            if model.coordinates[ci].motion != MotionType::Rotational {
                continue;
            }
            let t0 = ik.time[0].max(imc.motion.times[0]);
            let t1 = ik.time[ik.time.len() - 1].min(imc.motion.times[imc.motion.times.len() - 1]);
            if t1 <= t0 {
                continue;
            }
            let meas: Vec<f64> = ik
                .column_values(col)
                .iter()
                .map(|v| v * scale * sign)
                .collect();
            let pred: Vec<f64> = imc
                .motion
                .q
                .iter()
                .map(|q| q[ci].to_degrees() * sign)
                .collect();
            let n = ((t1 - t0) * 100.0) as usize + 1;
            pairs.push((
                resample(&ik.time, &meas, t0, t1, n),
                resample(&imc.motion.times, &pred, t0, t1, n),
            ));
        }
        if pairs.is_empty() {
            continue;
        }
        components.push(Component {
            name,
            unit: "deg",
            agreement: agreement(&pairs),
            curves: pairs,
            seed: seed(name),
        });
    }

    let coordinate_offsets =
        coordinate_offsets(&model, &imc.fitted, &imc.motion.times, &imc.motion.q, ik);

    // Gait events: the plates' against the predicted force's and the foot kinematics'.
    let mut events = Vec::new();
    {
        use stride_lab::gait::{event_bias, event_timing, stances_from_force, stances_from_kinematics};
        let feet = stride_host::kinetics::contact::foot_geometry(&model, opts.ankle_height)
            .map_err(input)?;
        let pts =
            stride_host::kinetics::translation::model_sole_points(&model, &feet, opts.contact.depth);
        let mut poses = Vec::new();
        // Every sole point's position per frame; per foot the lowest point and its own speed.
        let world: Vec<Vec<Vector3<f64>>> = imc
            .motion
            .q
            .iter()
            .map(|q| {
                body_poses(&model, q, &mut poses);
                pts.iter()
                    .map(|p| poses[p.body].apply(&p.location))
                    .collect()
            })
            .collect();
        let t = &imc.motion.times;
        let nfr = world.len();
        let lowest: Vec<[(f64, f64); 2]> = (0..nfr)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(nfr - 1));
                let dt = (t[b] - t[a]).max(1e-9);
                [0, 1].map(|foot| {
                    let k = (0..pts.len())
                        .filter(|&k| pts[k].foot == foot)
                        .min_by(|&x, &y| world[i][x].y.total_cmp(&world[i][y].y))
                        .unwrap_or(0);
                    (world[i][k].y, (world[b][k] - world[a][k]).norm() / dt)
                })
            })
            .collect();
        let (mut by_force, mut by_kin, mut plates) = (Vec::new(), Vec::new(), Vec::new());
        for side in 0..2 {
            let fy: Vec<f64> = forces.f[side].iter().map(|v| v.y).collect();
            plates.extend(stances_from_force(&forces.t, &fy, 20.0));
            let py: Vec<f64> = predicted.feet.iter().map(|f| f[side].force.y).collect();
            by_force.extend(stances_from_force(&predicted.times, &py, 20.0));
            let h: Vec<f64> = lowest.iter().map(|l| l[side].0).collect();
            let v: Vec<f64> = lowest.iter().map(|l| l[side].1).collect();
            // Stricter than the contact actuators' activation (which must catch the foot before
            // it lands): a foot is down when its lowest point is within 2 cm of the floor and
            // slower than 0.5 m/s.
            by_kin.extend(stances_from_kinematics(t, &h, &v, 0.02, 0.5));
        }
        for (name, pred) in [("predicted force", by_force), ("foot kinematics", by_kin)] {
            let (hs, to, n) = event_timing(&plates, &pred);
            let (hs_bias, to_bias, _) = event_bias(&plates, &pred);
            events.push(EventTiming {
                source: name,
                heel_strike_ms: hs * 1e3,
                toe_off_ms: to * 1e3,
                heel_strike_bias_ms: hs_bias * 1e3,
                toe_off_bias_ms: to_bias * 1e3,
                stances: n,
            });
        }
    }

    let in_trial: Vec<usize> = (0..predicted.times.len())
        .filter(|&f| predicted.times[f] >= ik.time[0])
        .collect();
    let mut criterion_share = [0.0; 3];
    for &f in &in_trial {
        for (s, v) in criterion_share.iter_mut().zip(predicted.criterion[f]) {
            *s += v;
        }
    }
    let total: f64 = criterion_share.iter().sum();
    if total > 0.0 {
        criterion_share.iter_mut().for_each(|s| *s /= total);
    }
    let rms = |k: usize| {
        let sum: f64 = in_trial
            .iter()
            .map(|&f| predicted.residual_magnitudes[f][k].powi(2))
            .sum();
        (sum / in_trial.len().max(1) as f64).sqrt()
    };
    let residual_rms = (rms(0), rms(1));
    let residual_each = predicted
        .residual_names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let sum: f64 = in_trial
                .iter()
                .map(|&f| predicted.residuals[f].get(k).map_or(0.0, |v| v * v))
                .sum();
            let rms = (sum / in_trial.len().max(1) as f64).sqrt();
            (name.trim_start_matches("residual_").to_string(), rms)
        })
        .collect();
    let single_support_residuals = self::single_support_residuals(&predicted, &forces.t, &forces.f);
    let reference_single_support_residuals =
        self::single_support_residuals(&reference, &forces.t, &forces.f);
    let carried_single_support_residuals = carried_kinetics
        .as_ref()
        .map(|c| self::single_support_residuals(c, &forces.t, &forces.f))
        .unwrap_or_default();
    let pred_feet: Vec<[(Vector3<f64>, Vector3<f64>); 2]> = predicted
        .feet
        .iter()
        .map(|f| [(f[0].force, f[0].cop), (f[1].force, f[1].cop)])
        .collect();
    let double_support = double_support_split(
        &forces.t,
        &forces.f,
        &forces.p,
        &predicted.times,
        &pred_feet,
        bw,
    );
    let nf = predicted.times.len().max(1) as f64;
    let st = predicted.stage;
    let fit_error_deg = imc.fit_rms.iter().sum::<f64>() / imc.fit_rms.len().max(1) as f64 * 180.0
        / std::f64::consts::PI;
    Ok(KineticsReport {
        report: GrfReport {
            trial: spec.name.clone(),
            height_m: height,
            mass_kg: mass,
            stances: stance.len(),
            components,
        },
        model: model_name,
        frames: predicted.times.len(),
        residual_frames: predicted
            .failures
            .iter()
            .filter(|(t, _)| *t >= ik.time[0] && !predicted.reserve_times.contains(t))
            .count(),
        trial_frames: predicted.times.iter().filter(|t| **t >= ik.time[0]).count(),
        reserves: [
            ReserveUse::of(&predicted, ik.time[0]),
            ReserveUse::of(&reference, ik.time[0]),
        ],
        criterion_share,
        residual_rms,
        residual_each,
        single_support_residuals,
        reference_single_support_residuals,
        carried_single_support_residuals,
        double_support,
        fit_error_deg,
        ms_per_frame: wall / nf * 1e3,
        stage_ms: [
            (
                "orientation fit, filtering, acceleration fit",
                fit_s / nf * 1e3,
            ),
            ("geometry", st.geometry / nf * 1e3),
            ("inverse dynamics", st.inverse_dynamics / nf * 1e3),
            ("contacts", st.contacts / nf * 1e3),
            ("recruitment", st.recruitment / nf * 1e3),
            ("reactions", st.reactions / nf * 1e3),
        ],
        warnings,
        events,
        pd_breakdown,
        ceiling,
        ceiling_optical: ceiling_optical.to_vec(),
        ceiling_carried,
        optical_predicted,
        optical_predicted_consistent,
        optical_floor_velocity,
        ik_model,
        reference_kinematics: reference_ik.source.clone(),
        cop_carried,
        cop_along,
        optical_cop_along,
        coordinate_offsets,
        predicted,
        reference,
    })
}

/// The seed's three tables, stride's figures beside the seed's IMC-PGRF ones.
pub fn table(r: &KineticsReport) -> String {
    let rep = &r.report;
    let mut s = format!(
        "trial {} ({:.2} m, {:.1} kg), {} full stances; model {}\n\
         IMC-PGRF (stride: IMU-driven model, GRF&M predicted by contact actuators) vs OMC-MGRF \
         (optical IK + force plates)\n\
         reference kinematics: {}\n\
         {} frames, orientation fit {:.2}° RMS; {} of the recording's {} frames needed residuals over 10 N / 10 N·m\n",
        rep.trial,
        rep.height_m,
        rep.mass_kg,
        rep.stances,
        r.model,
        r.reference_kinematics,
        r.frames,
        r.fit_error_deg,
        r.residual_frames,
        r.trial_frames
    );
    s += &format!(
        "recruitment criterion: muscles {:.0} %, contacts {:.0} %, pelvis residuals {:.0} %; \
         residuals RMS {:.1} N / {:.1} N·m\n",
        r.criterion_share[0] * 100.0,
        r.criterion_share[1] * 100.0,
        r.criterion_share[2] * 100.0,
        r.residual_rms.0,
        r.residual_rms.1
    );
    if r.reserves.iter().any(|u| u.frames > 0) {
        // The cubic criterion spreads a little over every reserve once they are open: the
        // largest few say which coordinate the muscles cannot carry.
        let one = |u: &ReserveUse| {
            let mut peaks: Vec<String> = u
                .peaks
                .iter()
                .take(3)
                .map(|(n, m)| format!("{n} up to {m:.1} N·m"))
                .collect();
            if u.peaks.len() > 3 {
                peaks.push(format!("{} more", u.peaks.len() - 3));
            }
            if u.frames == 0 {
                "none".to_string()
            } else {
                format!("{} frames ({})", u.frames, peaks.join(", "))
            }
        };
        s += &format!(
            "reserve actuators, where the model's muscles cannot balance a coordinate: prediction {}; reference run {}\n",
            one(&r.reserves[0]),
            one(&r.reserves[1])
        );
    }
    if !r.residual_each.is_empty() {
        let each: Vec<String> = r
            .residual_each
            .iter()
            .map(|(n, v)| format!("{n} {v:.1}"))
            .collect();
        s += &format!("residuals RMS per coordinate: {}\n", each.join(", "));
    }
    if !r.single_support_residuals.is_empty() && !r.reference_single_support_residuals.is_empty() {
        let each: Vec<String> = r
            .single_support_residuals
            .iter()
            .zip(&r.reference_single_support_residuals)
            .enumerate()
            .map(
                |(i, ((n, p), (_, m)))| match r.carried_single_support_residuals.get(i) {
                    Some((_, c)) => format!("{n} {p:+.1} / {m:+.1} / {c:+.1}"),
                    None => format!("{n} {p:+.1} / {m:+.1}"),
                },
            )
            .collect();
        s += &format!(
            "residuals' mean in single support, N·m and N, predicted / reference run{} (each motion's balance against the plates): {}\n",
            if r.carried_single_support_residuals.is_empty() {
                ""
            } else {
                " / IMU-driven motion with the plates carried"
            },
            each.join(", ")
        );
    }
    let ds = &r.double_support;
    s += &format!(
        "double support ({} plate samples), predicted − plates: trailing foot vertical {:+.1} %BW \
         mean / {:.1} RMS, COP {:+.1} cm; leading foot {:+.1} / {:.1} %BW, COP {:+.1} cm; \
         single support: {:.1} %BW on the foot in the air\n",
        ds.samples,
        ds.vertical[0].0,
        ds.vertical[0].1,
        ds.cop_ap[0] * 100.0,
        ds.vertical[1].0,
        ds.vertical[1].1,
        ds.cop_ap[1] * 100.0,
        ds.swing_load
    );
    let header = format!(
        "{:<30} {:>7} {:>9} {:>8} {:>8} {:>8}   {:>13}\n",
        "component", "ρ", "RMSD", "rRMSD %", "M %", "P %", "seed ρ / RMSD"
    );
    let row = |c: &Component| component_row(c, 30);
    for e in &r.events {
        s += &format!(
            "gait events from {}: heel strike ±{:.0} ms (mean {:+.0}), toe off ±{:.0} ms (mean {:+.0}) vs the plates ({} stances)\n",
            e.source, e.heel_strike_ms, e.heel_strike_bias_ms, e.toe_off_ms, e.toe_off_bias_ms, e.stances
        );
    }
    s += "\nJoint angles (model coordinates, over the recording)\n";
    s += &header;
    for c in rep.components.iter().filter(|c| c.unit == "deg") {
        s += &row(c);
    }
    if !r.coordinate_offsets.is_empty() {
        s += "fitted coordinates − optical IK (mean / RMS / ρ, deg): ";
        s += &r
            .coordinate_offsets
            .iter()
            .map(|c| format!("{} {:+.1} / {:.1} / {:.2}", c.name, c.mean, c.rms, c.rho))
            .collect::<Vec<_>>()
            .join(", ");
        s += "\n";
    }
    s += "\nGround reaction forces and moments (over stance)\n";
    s += &header;
    for c in rep.components.iter().filter(|c| c.name.starts_with("gr")) {
        s += &row(c);
    }
    s += "\nJoint reaction forces and net moments (over stance of the same side)\n";
    s += &header;
    for c in rep
        .components
        .iter()
        .filter(|c| c.unit != "deg" && !c.name.starts_with("gr"))
    {
        s += &row(c);
    }
    if !r.pd_breakdown.is_empty() {
        s += "\nProximodistal joint reaction force by source (ρ / RMSD %BW; total RMSD in double / single support)\n";
        s += &format!(
            "{:<8} {:>16} {:>16} {:>16} {:>16}\n",
            "joint", "inertia", "ground", "muscles", "double / single"
        );
        for b in &r.pd_breakdown {
            s += &format!("{:<8}", b.joint);
            for (_, a) in &b.sources {
                s += &format!(" {:>8.3} / {:>5.1}", a.rho, a.rmsd);
            }
            s += &format!(" {:>8.1} / {:>5.1}\n", b.rmsd_double, b.rmsd_single);
        }
        s += "ρ with the reference in place of the prediction over one phase (";
        s += &PHASES.join(" / ");
        s += "): ";
        s += &r
            .pd_breakdown
            .iter()
            .map(|b| {
                let w = b.with_reference.map(|(_, a)| format!("{:.3}", a.rho));
                format!("{} {}", b.joint, w.join(" / "))
            })
            .collect::<Vec<_>>()
            .join(", ");
        s += "\n";
    }
    if !r.ceiling.is_empty() {
        s += "\nCeiling set by the motion (IMU-driven model, optical pelvis translation";
        if !r.ceiling_optical.is_empty() {
            s += &format!(" and optical {}", r.ceiling_optical.join(", "));
        }
        s += ", measured forces): ";
        s += &agreements_line(&r.ceiling);
        s += "\n";
    }
    if !r.ceiling_carried.is_empty() {
        s += "Ceiling with the plates' loads carried by the IMU-driven feet (own pelvis translation): ";
        s += &agreements_line(&r.ceiling_carried);
        s += "\n";
    }
    if !r.optical_predicted.is_empty() {
        let v = r.optical_floor_velocity;
        s += &format!(
            "The contact model on the optical IK's motion (OMC-PGRF; contact speeds against the floor's velocity from the stance feet, {:+.2} m/s forward, {:+.2} lateral; the seed's: grf_vertical 0.99 / 5.9 %BW, grf_ap 0.96 / 3.7{}): ",
            v.x,
            v.z,
            if r.ik_model {
                ""
            } else {
                "; the reference's IK was solved for another model, so on this one its feet stand only approximately"
            }
        );
        s += &agreements_line(&r.optical_predicted);
        s += "\n";
    }
    if !r.optical_predicted_consistent.is_empty() {
        s += "The same with the reference run's pelvis residuals applied as known loads (where the plates and the model's dynamics disagree; no prediction from motion alone knows it): ";
        s += &agreements_line(&r.optical_predicted_consistent);
        s += "\n";
    }
    if let Some(c) = &r.cop_along {
        let p = |v: &[f64; 3]| v.map(|x| format!("{x:.2}")).join(" / ");
        s += &format!(
            "COP along the foot (heel 0 → toe tip 1; 5th / 50th / 95th percentile over {} loaded foot frames): carried plates {}, predicted {}",
            c.frames,
            p(&c.carried),
            p(&c.predicted)
        );
        if let Some(o) = &r.optical_cop_along {
            s += &format!(
                "; on the optical motion ({} frames): plates {}, predicted {}",
                o.frames,
                p(&o.carried),
                p(&o.predicted)
            );
        }
        s += "\n";
    }
    if let Some(c) = &r.cop_carried {
        s += "predicted COP − the carried plates' (both on the model's feet; mean / RMS, cm, forward and lateral): ";
        s += &COP_PHASES
            .iter()
            .zip(c.phases.iter().zip(&c.frames))
            .map(|(name, (p, n))| {
                format!(
                    "{name} {:+.1} / {:.1} forward, {:+.1} / {:.1} lateral ({n} frames)",
                    p[0] * 100.0,
                    p[1] * 100.0,
                    p[2] * 100.0,
                    p[3] * 100.0
                )
            })
            .collect::<Vec<_>>()
            .join("; ");
        s += "\n";
    }
    s += &format!(
        "\nhost pipeline {:.2} ms per frame ({})\n",
        r.ms_per_frame,
        r.stage_ms
            .iter()
            .map(|(n, v)| format!("{n} {v:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}

/// Joint `joint` on `side` (0 right) in both runs: its index in each.
fn joint_pair(a: &Kinetics, b: &Kinetics, joint: &str, side: usize) -> Option<(usize, usize)> {
    let name = format!("{joint}_{}", if side == 0 { "r" } else { "l" });
    let find = |k: &Kinetics| k.joints.iter().position(|n| *n == name);
    Some((find(a)?, find(b)?))
}

/// "name ρ / RMSD unit, …" for a ceiling's components (moments in %BW·BH, forces in %BW).
fn agreements_line(components: &[(&str, stride_lab::metrics::Agreement)]) -> String {
    components
        .iter()
        .map(|(n, a)| {
            let unit = if n.starts_with("grm") {
                "%BW·BH"
            } else {
                "%BW"
            };
            format!("{n} {} / {:.1} {unit}", cell(a.rho, 3), a.rmsd)
        })
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ik_poses_are_taken_at_the_nearest_row_within_half_a_step() {
        let model =
            stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(1.8, 75.0));
        let knee = model.coordinate_index("knee_angle_r").expect("knee");
        let tx = model.coordinate_index("pelvis_tx").expect("tx");
        let table = Table {
            name: "ik".into(),
            in_degrees: true,
            labels: vec![
                "knee_angle_r".into(),
                "pelvis_tx".into(),
                "not_a_coordinate".into(),
            ],
            time: vec![0.0, 0.1],
            rows: vec![vec![-30.0, 1.0, 5.0], vec![-60.0, 1.5, 5.0]],
        };
        let q = poses_at(&model, &table, &[0.0, 0.04, 0.08, 0.3]);
        let at = |k: usize| q[k].as_ref().expect("a pose");
        assert!((at(0)[knee] - (-30.0f64).to_radians()).abs() < 1e-12);
        assert_eq!(at(0)[tx], 1.0, "translations stay in metres");
        assert!((at(1)[knee] - (-30.0f64).to_radians()).abs() < 1e-12);
        assert!((at(2)[knee] - (-60.0f64).to_radians()).abs() < 1e-12);
        assert!(q[3].is_none(), "0.3 s is past the table");
    }

    #[test]
    fn an_ik_flexing_the_knee_the_other_way_is_taken_with_the_models_sign() {
        // The built-in model flexes its knee negative, as gait2392; an IK from a model that
        // flexes it positive (Rajagopal's, range 0–120°) has values outside that range whose
        // negatives lie inside: they are negated. The hip, inside its range either way, keeps
        // its sign.
        let model =
            stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(1.8, 75.0));
        let knee = model.coordinate_index("knee_angle_r").expect("knee");
        let hip = model.coordinate_index("hip_flexion_r").expect("hip");
        let table = Table {
            name: "ik".into(),
            in_degrees: true,
            labels: vec!["knee_angle_r".into(), "hip_flexion_r".into()],
            time: vec![0.0, 0.1, 0.2],
            rows: vec![vec![5.0, 20.0], vec![40.0, 0.0], vec![65.0, -10.0]],
        };
        let q = poses_at(&model, &table, &[0.0, 0.2]);
        let at = |k: usize| q[k].as_ref().expect("a pose");
        assert!((at(0)[knee] - (-5.0f64).to_radians()).abs() < 1e-12);
        assert!((at(1)[knee] - (-65.0f64).to_radians()).abs() < 1e-12);
        assert!((at(0)[hip] - 20.0f64.to_radians()).abs() < 1e-12);
        assert!((at(1)[hip] - (-10.0f64).to_radians()).abs() < 1e-12);
    }

    #[test]
    fn coordinate_offsets_give_the_fits_mean_error_rms_and_correlation() {
        let model =
            stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(1.8, 75.0));
        let hip = model.coordinate_index("hip_flexion_r").expect("hip");
        let knee = model.coordinate_index("knee_angle_r").expect("knee");
        let ankle = model.coordinate_index("ankle_angle_r").expect("ankle");
        // Fitted at 200 Hz over 0–2 s: the hip 3° above the IK's throughout, the knee equal,
        // the ankle's sign reversed.
        let times: Vec<f64> = (0..=400).map(|k| k as f64 * 0.005).collect();
        let wave = |t: f64| 20.0 * (2.0 * std::f64::consts::PI * t).sin();
        let q: Vec<Vec<f64>> = times
            .iter()
            .map(|&t| {
                let mut row = model.default_q();
                row[hip] = (wave(t) + 3.0).to_radians();
                row[knee] = wave(t).to_radians();
                row[ankle] = -wave(t).to_radians();
                row
            })
            .collect();
        // The IK at 60 Hz over 0.5–1.5 s, without the ankle's column, in degrees or radians.
        for in_degrees in [true, false] {
            let scale = if in_degrees { 1.0 } else { 1f64.to_radians() };
            let ik_t: Vec<f64> = (0..=60).map(|k| 0.5 + k as f64 / 60.0).collect();
            let ik = Table {
                name: "ik".into(),
                in_degrees,
                labels: vec!["hip_flexion_r".into(), "knee_angle_r".into()],
                rows: ik_t
                    .iter()
                    .map(|&t| vec![wave(t) * scale, wave(t) * scale])
                    .collect(),
                time: ik_t,
            };
            let out = coordinate_offsets(&model, &[hip, knee, ankle], &times, &q, &ik);
            assert_eq!(out.len(), 2, "{out:?}");
            assert_eq!(out[0].name, "hip_flexion_r");
            // Linear resampling of a 1 Hz wave at 100 Hz: within 0.05° of the exact offsets.
            assert!((out[0].mean - 3.0).abs() < 0.05, "{out:?}");
            assert!((out[0].rms - 3.0).abs() < 0.05, "{out:?}");
            assert!(out[0].rho > 0.999, "{out:?}");
            assert!(out[1].mean.abs() < 0.05 && out[1].rms < 0.05, "{out:?}");
        }
        // No overlap in time: nothing compared.
        let late = Table {
            name: "ik".into(),
            in_degrees: true,
            labels: vec!["hip_flexion_r".into()],
            rows: vec![vec![0.0], vec![0.0]],
            time: vec![5.0, 6.0],
        };
        assert!(coordinate_offsets(&model, &[hip], &times, &q, &late).is_empty());
    }

    #[test]
    fn centres_of_pressure_are_compared_per_foot_in_its_role() {
        use stride_host::kinetics::FootReaction;
        let foot = |fy: f64, x: f64, z: f64| FootReaction {
            force: Vector3::new(0.0, fy, 0.0),
            cop: if fy > 1.0 {
                Vector3::new(x, 0.0, z)
            } else {
                Vector3::new(f64::NAN, 0.0, f64::NAN)
            },
            free_moment: 0.0,
        };
        let t = [0.0, 0.01, 0.02];
        // Frame 0: right foot alone; frames 1–2: both, the left in front.
        let carried = [
            [foot(700.0, 0.10, 0.10), foot(0.0, 0.0, 0.0)],
            [foot(400.0, 0.20, 0.10), foot(300.0, 0.60, -0.10)],
            [foot(200.0, 0.22, 0.10), foot(500.0, 0.62, -0.10)],
        ];
        // Predicted: right 2 cm ahead and 1 cm lateral in single support; in double support the
        // trailing (right) 3 cm behind, the leading (left) 1 cm lateral (−Z); the last frame's
        // leading foot unloaded, so left out.
        let pred = [
            [foot(690.0, 0.12, 0.11), foot(0.0, 0.0, 0.0)],
            [foot(450.0, 0.17, 0.10), foot(250.0, 0.60, -0.11)],
            [foot(700.0, 0.19, 0.10), foot(0.0, 0.0, 0.0)],
        ];
        // Shifted by a quarter frame: still matched to the nearest.
        let pt: Vec<f64> = t.iter().map(|x| x + 0.0025).collect();
        let c = cop_against_carried(&pt, &pred, &t, &carried);
        assert_eq!(c.frames, [1, 2, 1]);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(
            close(c.phases[0][0], 0.02) && close(c.phases[0][2], 0.01),
            "{c:?}"
        );
        assert!(
            close(c.phases[1][0], -0.03) && close(c.phases[1][1], 0.03),
            "{c:?}"
        );
        assert!(
            close(c.phases[2][0], 0.0) && close(c.phases[2][2], 0.01),
            "{c:?}"
        );
        assert!(cop_against_carried(&[], &[], &t, &carried).phases[0][0] == 0.0);
    }

    #[test]
    fn residuals_are_averaged_over_the_plates_single_support() {
        // Frames at 0.00–0.09 s; the plates (every 5 ms over 0–0.06 s) see both feet until
        // 0.02 s, the right alone after it, and nothing is known after 0.06 s.
        let times: Vec<f64> = (0..10).map(|k| k as f64 * 0.01).collect();
        let k = Kinetics {
            times: times.clone(),
            feet: Vec::new(),
            joints: Vec::new(),
            reactions: Vec::new(),
            muscle_names: Vec::new(),
            muscle_forces: Vec::new(),
            residuals: times.iter().map(|t| vec![100.0 * t, -1.0]).collect(),
            criterion: Vec::new(),
            residual_magnitudes: Vec::new(),
            residual_names: vec!["residual_pelvis_tilt".into(), "residual_pelvis_ty".into()],
            residual_coordinates: vec![0, 4],
            failures: Vec::new(),
            reserve_peaks: Vec::new(),
            reserve_times: Vec::new(),
            stage: Default::default(),
            dual_frames: 0,
            conic_frames: 0,
        };
        let plate_t: Vec<f64> = (0..13).map(|j| j as f64 * 0.005).collect();
        let up = Vector3::new(0.0, 400.0, 0.0);
        let right: Vec<Vector3<f64>> = plate_t.iter().map(|_| up).collect();
        let left: Vec<Vector3<f64>> = plate_t
            .iter()
            .map(|&t| if t < 0.025 { up } else { Vector3::zeros() })
            .collect();
        let r = single_support_residuals(&k, &plate_t, &[right, left]);
        // Single support: frames 0.03, 0.04, 0.05, 0.06 → tilt mean 4.5.
        assert_eq!(r.len(), 2);
        assert_eq!(r[0].0, "pelvis_tilt");
        assert!(
            (r[0].1 - 4.5).abs() < 1e-9 && (r[1].1 + 1.0).abs() < 1e-12,
            "{r:?}"
        );
        let none: Vec<Vector3<f64>> = plate_t.iter().map(|_| up).collect();
        assert!(single_support_residuals(&k, &plate_t, &[none.clone(), none]).is_empty());
        assert!(single_support_residuals(&k, &[], &[Vec::new(), Vec::new()]).is_empty());
    }

    #[test]
    fn the_centre_of_pressure_is_placed_along_its_foot() {
        use stride_host::kinetics::FootReaction;
        let foot = |fy: f64, x: f64| FootReaction {
            force: Vector3::new(0.0, fy, 0.0),
            cop: Vector3::new(x, 0.0, 0.1),
            free_moment: 0.0,
        };
        // A right foot 0.25 m long with its heel at X = 0.1 walking along X; the left foot
        // turned to face −X with its heel at X = 1.0 (along its own forward: back down X).
        let lines = [
            (Vector3::new(0.1, 0.0, 0.1), Vector3::x(), 0.25),
            (Vector3::new(1.0, 0.0, -0.1), -Vector3::x(), 0.25),
        ];
        let n = 21;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
        // Carried: the right foot's COP rolls from heel to 0.8 L; predicted covers only the
        // middle (0.2 → 0.6 L); the left foot is loaded in the prediction only (left out), and
        // the last frame's prediction unloads the right foot (left out).
        let carried: Vec<[FootReaction; 2]> = (0..n)
            .map(|k| {
                [
                    foot(700.0, 0.1 + 0.25 * 0.8 * k as f64 / 20.0),
                    foot(0.0, 0.0),
                ]
            })
            .collect();
        let pred: Vec<[FootReaction; 2]> = (0..n)
            .map(|k| {
                let right = if k + 1 == n { 5.0 } else { 700.0 };
                [
                    foot(right, 0.1 + 0.25 * (0.2 + 0.4 * k as f64 / 20.0)),
                    foot(300.0, 0.9),
                ]
            })
            .collect();
        let c = cop_along_foot(&t, &pred, &vec![lines; n], &t, &carried).expect("loaded frames");
        assert_eq!(c.frames, 20);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        // 20 frames k = 0..19: percentiles at k = round(19 q): 1, 10, 18.
        assert!(
            close(c.carried[0], 0.04) && close(c.carried[1], 0.4) && close(c.carried[2], 0.72),
            "{c:?}"
        );
        assert!(
            close(c.predicted[0], 0.22)
                && close(c.predicted[1], 0.4)
                && close(c.predicted[2], 0.56),
            "{c:?}"
        );
        // The left foot's line counts from its own heel along its own forward.
        let left: Vec<[FootReaction; 2]> = (0..n)
            .map(|_| [foot(0.0, 0.0), foot(700.0, 0.95)])
            .collect();
        let c = cop_along_foot(&t, &left, &vec![lines; n], &t, &left).expect("left loaded");
        assert!(close(c.predicted[1], 0.2), "{c:?}");
        assert!(cop_along_foot(
            &t,
            &pred,
            &vec![lines; n],
            &t,
            &vec![[foot(0.0, 0.0), foot(0.0, 0.0)]; n]
        )
        .is_none());
        assert!(cop_along_foot(&[], &[], &[], &t, &carried).is_none());
    }

    #[test]
    fn each_phase_is_charged_with_its_own_error() {
        // The other foot loaded over the first and last 20 samples of 101.
        let other: Vec<f64> = (0..101)
            .map(|i| if !(20..=80).contains(&i) { 300.0 } else { 0.0 })
            .collect();
        let ph = stance_phases(&other);
        assert_eq!(
            (ph[0], ph[19], ph[20], ph[80], ph[81], ph[100]),
            (0, 0, 2, 2, 1, 1)
        );
        // Light at the other foot's threshold counts as single support.
        assert_eq!(stance_phases(&[20.0, 21.0]), vec![2, 1]);
        // A prediction off only in terminal double support: the reference there makes it exact,
        // anywhere else changes nothing.
        let m: Vec<f64> = (0..101).map(|i| (i as f64 * 0.06).sin() * 100.0).collect();
        let p: Vec<f64> = m
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if i > 80 {
                    v + 5.0 * (i - 80) as f64
                } else {
                    *v
                }
            })
            .collect();
        let curves = vec![(m.clone(), p.clone()), (m.clone(), p.clone())];
        let phases = vec![ph.clone(), ph.clone()];
        let base = agreement(&curves);
        assert!(base.rho < 0.999 && base.rmsd > 10.0, "{base:?}");
        let terminal = with_reference_over(&curves, &phases, 1);
        // Fisher averaging clamps a perfect ρ just under 1.
        assert!(
            terminal.rho > 0.9999 && terminal.rmsd < 1e-12,
            "{terminal:?}"
        );
        for k in [0, 2] {
            let other = with_reference_over(&curves, &phases, k);
            assert!((other.rho - base.rho).abs() < 1e-12, "{k}: {other:?}");
        }
    }

    #[test]
    fn double_support_split_compares_each_foot_in_its_role() {
        let bw = 700.0;
        // Plates at 100 Hz over 0–1 s: the right foot (0) in front at x = 0.5, the left (1)
        // behind at 0; both loaded over 0.2–0.4 s only, the left lifted (10 N) after.
        let plate_t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        let load = |t: f64, side: usize| {
            if side == 0 || (0.2..0.4).contains(&t) {
                300.0
            } else {
                10.0
            }
        };
        let plate_f = [0, 1].map(|s| {
            plate_t
                .iter()
                .map(|&t| Vector3::new(0.0, load(t, s), 0.0))
                .collect::<Vec<_>>()
        });
        let plate_p = [0.5, 0.0].map(|x| vec![Vector3::new(x, 0.0, 0.0); plate_t.len()]);
        // Predicted at 250 Hz over 0.1–0.9 s, on a floor 1 m further on: the trailing (left)
        // foot 10 %BW light with its COP 5 cm behind, the leading foot 10 %BW heavy, COP 2 cm
        // ahead. Whole-body COP: plates (300·0.5)/600 = 0.25; predicted
        // (370·1.52 + 230·0.95)/600 = 1.30167, i.e. 1.05167 on the plates' floor.
        let pred_t: Vec<f64> = (25..=225).map(|k| k as f64 * 0.004).collect();
        let pred: Vec<[(Vector3<f64>, Vector3<f64>); 2]> = pred_t
            .iter()
            .map(|_| {
                [
                    (Vector3::new(0.0, 370.0, 0.0), Vector3::new(1.52, 0.0, 0.0)),
                    (Vector3::new(0.0, 230.0, 0.0), Vector3::new(0.95, 0.0, 0.0)),
                ]
            })
            .collect();
        let s = double_support_split(&plate_t, &plate_f, &plate_p, &pred_t, &pred, bw);
        assert_eq!(s.samples, 20);
        // Single support over 0.1–0.2 and 0.4–0.9 s (within the prediction): the left foot,
        // in the air on the plates, carries 230 N in the prediction.
        assert_eq!(s.single_samples, 61);
        assert!((s.swing_load - 230.0 / bw * 100.0).abs() < 1e-9, "{s:?}");
        assert!((s.vertical[0].0 + 10.0).abs() < 1e-9 && (s.vertical[0].1 - 10.0).abs() < 1e-9);
        assert!((s.vertical[1].0 - 10.0).abs() < 1e-9);
        let shift = (370.0 * 1.52 + 230.0 * 0.95) / 600.0 - 0.25;
        assert!(
            (s.cop_ap[0] - (-0.05 - (shift - 1.0))).abs() < 1e-12,
            "{s:?}"
        );
        assert!(
            (s.cop_ap[1] - (0.02 - (shift - 1.0))).abs() < 1e-12,
            "{s:?}"
        );
        // No prediction: nothing compared.
        let none = double_support_split(&plate_t, &plate_f, &plate_p, &[], &[], bw);
        assert_eq!(none.samples, 0);
    }
}
