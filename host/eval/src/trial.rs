//! A trial's files loaded once: its description, its markers turned into stride's world frame,
//! the segments' markers (the trial's own or recognised), the segment motion rebuilt from them
//! and the force plates as the feet's loads, in one value that every step of `eval grf` and
//! `eval kinetics` borrows. What was detected or assumed is kept as notes, said with the
//! results.

use crate::grf::plate_feet::{assign, LeftOut, PlateSeries};
use crate::grf::plates::Plates;
use crate::grf::stances::stances;
use crate::EvalError;
use std::path::{Path, PathBuf};
use stride_lab::formats::c3d::{read_c3d, C3dRecording};
use stride_lab::formats::markers::{is_c3d, read_markers};
use stride_lab::formats::trc::Markers;
use stride_lab::lab_frame::LabFrame;
use stride_lab::marker_set::{explicit, recognise, SegmentMarkers};
use stride_lab::trial::TrialSpec;
use stride_sim::mocap::{MarkerMotion, Subject};

/// The vertical force over which the plates see a foot loaded, N.
pub const STANCE_THRESHOLD_N: f64 = 20.0;

/// A trial with its marker and force files read, and the motion of stride's 17 segments
/// reconstructed from the markers (which the virtual IMUs ride and the subject's height comes
/// from).
#[derive(Clone, Debug)]
pub struct LoadedTrial {
    /// The description (`trial.toml`).
    pub spec: TrialSpec,
    /// The `trial.toml` it was loaded from.
    pub path: PathBuf,
    /// The markers, in stride's world frame.
    pub markers: Markers,
    /// Which markers make each segment.
    pub segments: SegmentMarkers,
    /// The lab's axes and floor.
    pub lab: LabFrame,
    /// The segments' motion from the markers, with the N-pose lead-in.
    pub motion: MarkerMotion,
    /// The force plates as each foot's loads.
    pub plates: Plates,
    /// The plates' loaded stretches left out of the reference, and why.
    pub left_out: Vec<LeftOut>,
    /// What was detected or assumed, said with the results.
    pub notes: Vec<String>,
    /// The C3D as read (analog channels, the lab's model outputs), for a trial given as one.
    pub c3d: Option<C3dRecording>,
}

impl LoadedTrial {
    /// Reads the trial `path` describes: the description, the marker and force files, the
    /// segments' markers and the lab's axes, then the segment motion from the markers and the
    /// plates per foot.
    pub fn load(path: &Path) -> Result<LoadedTrial, EvalError> {
        let spec = TrialSpec::load(path)?;
        let markers_path = spec.markers_path();
        let c3d: Option<C3dRecording> = if spec.files.c3d.is_some() {
            Some(read_c3d(&markers_path)?)
        } else {
            None
        };
        let mut markers = match &c3d {
            Some(r) => r.markers.clone(),
            None => read_markers(&markers_path)?,
        };
        let mut notes = Vec::new();
        let segments = match &spec.segments {
            Some(table) => explicit::from_table(table),
            None => {
                let set = c3d.as_ref().and_then(|r| r.subject.marker_set.as_deref());
                let s = recognise(&markers.names, set).map_err(|source| EvalError::MarkerSet {
                    trial: path.to_path_buf(),
                    markers: markers_path.clone(),
                    source,
                })?;
                notes.push(format!("marker set: {}", s.profile));
                s
            }
        };
        notes.extend(segments.assumed.iter().cloned());
        let plate_geometry: Vec<_> = c3d
            .iter()
            .flat_map(|r| r.plates.iter().map(|p| (p.normal, p.centre_m)))
            .collect();
        let lab = LabFrame::detect(
            &spec
                .lab_given()
                .map_err(|source| stride_lab::TrialError::Lab {
                    path: path.to_path_buf(),
                    source,
                })?,
            &markers,
            &segments,
            &plate_geometry,
        )
        .map_err(|source| EvalError::LabFrame {
            trial: path.to_path_buf(),
            markers: markers_path.clone(),
            source,
        })?;
        if !lab.is_world() || c3d.is_some() {
            notes.extend(lab.notes.iter().cloned());
        }
        lab.markers_in_world(&mut markers);
        let height_m = spec
            .subject
            .height_m
            .or_else(|| c3d.as_ref().and_then(|r| r.subject.height_m));
        let motion = MarkerMotion::from_markers(
            &markers,
            &segments,
            Subject {
                mass_kg: spec.subject.mass_kg,
                height_m,
            },
        )
        .map_err(|source| EvalError::Motion {
            trial: path.to_path_buf(),
            markers: markers_path.clone(),
            source,
        })?;
        notes.push(format!(
            "height {:.3} m ({})",
            motion.height_m, motion.height_source
        ));
        if motion.frames_left_out > 0 || motion.samples_filled > 0 {
            notes.push(format!(
                "markers: {} frames left out (outside the longest stretch with every marker seen), {} samples filled (gaps ≤ {} s, linearly)",
                motion.frames_left_out,
                motion.samples_filled,
                stride_sim::mocap::tracks::MAX_FILLED_GAP_S
            ));
        }
        notes.push(motion.lead_in_note.clone());
        for rigid in segments.rigid_segments() {
            notes.push(format!("{rigid}: no markers, moved rigidly"));
        }
        let (plates, left_out) = match (&c3d, &spec.feet) {
            (Some(r), _) => {
                let series = c3d_series(r, &lab);
                let fp = assign(&series, &markers, &segments, motion.recording_span());
                for (plate, foot, t0, t1) in &fp.assigned {
                    notes.push(format!(
                        "{plate}: {} foot {t0:.3}–{t1:.3} s",
                        ["right", "left"][*foot]
                    ));
                }
                (fp.plates, fp.left_out)
            }
            (None, Some(_)) => (Plates::read(&spec)?, Vec::new()),
            (None, None) => {
                let series = Plates::series(&spec)?;
                let fp = assign(&series, &markers, &segments, motion.recording_span());
                (fp.plates, fp.left_out)
            }
        };
        for l in &left_out {
            notes.push(format!(
                "{} {:.3}–{:.3} s left out of the reference: {}",
                l.plate, l.t0, l.t1, l.reason
            ));
        }
        let _ = is_c3d;
        let mut trial = LoadedTrial {
            spec,
            path: path.to_path_buf(),
            markers,
            segments,
            lab,
            motion,
            plates,
            left_out,
            notes,
            c3d,
        };
        if let Some((kg, n)) = trial.impulse_mass_kg() {
            trial.notes.push(format!(
                "the plates' {n} clean stance(s) carry the impulse of a {kg:.1} kg walker (each stance of steady walking carries body weight × half the gait cycle); the trial says {:.1} kg",
                trial.spec.subject.mass_kg
            ));
        }
        Ok(trial)
    }

    /// The body mass the clean stances' vertical impulse implies for steady walking, where
    /// each stance carries body weight × half the gait cycle (the cycle: the walk-in's), with
    /// the stances it is the mean over; None without a cycle or a stance. A cross-check only:
    /// gait that speeds up or slows down breaks its premise (kineticstoolkit_walk's 0.9 m/s
    /// walk gives 83.5 kg against its recorded 73.4 kg; subject01 walk1 71.6 against 72.6).
    pub fn impulse_mass_kg(&self) -> Option<(f64, usize)> {
        let cycle = self.motion.cycle_s?;
        let stances = self.stances().ok()?;
        let p = &self.plates;
        let masses: Vec<f64> = stances
            .iter()
            .map(|&(foot, a, b)| {
                let impulse: f64 = (1..p.t.len())
                    .filter(|&i| p.t[i] >= a && p.t[i] <= b)
                    .map(|i| p.f[foot][i].y * (p.t[i] - p.t[i - 1]))
                    .sum();
                2.0 * impulse / (stride_core::imu::STANDARD_GRAVITY_F64 * cycle)
            })
            .collect();
        (!masses.is_empty()).then(|| {
            (
                masses.iter().sum::<f64>() / masses.len() as f64,
                masses.len(),
            )
        })
    }

    /// The subject's weight, N: `[subject] mass_kg` × standard gravity.
    pub fn body_weight_n(&self) -> f64 {
        self.spec.subject.mass_kg * stride_core::imu::STANDARD_GRAVITY_F64
    }

    /// The full, clean stances the plates see (heel strike to toe-off over
    /// [`STANCE_THRESHOLD_N`], inside the recording, none left out) as (foot: 0 right, start,
    /// end); an error when there is none.
    pub fn stances(&self) -> Result<Vec<(usize, f64, f64)>, EvalError> {
        let (a, b) = self.motion.recording_span();
        let all = stances(&self.plates, STANCE_THRESHOLD_N);
        let path = || self.spec.forces_path().unwrap_or_else(|| self.path.clone());
        if all.is_empty() {
            return Err(EvalError::NoStance {
                path: path(),
                threshold_n: STANCE_THRESHOLD_N,
            });
        }
        let stance: Vec<_> = all
            .iter()
            .copied()
            .filter(|&(foot, t0, t1)| {
                t0 >= a
                    && t1 <= b
                    && !self
                        .left_out
                        .iter()
                        .any(|l| l.foot == Some(foot) && l.t0 < t1 && t0 < l.t1)
            })
            .collect();
        if stance.is_empty() {
            return Err(EvalError::NoCleanStance {
                path: path(),
                found: all.len(),
                start: a,
                end: b,
                left_out: if self.left_out.is_empty() {
                    String::new()
                } else {
                    format!(
                        " ({} left out: {})",
                        self.left_out.len(),
                        self.left_out
                            .iter()
                            .map(|l| l.reason.as_str())
                            .collect::<Vec<_>>()
                            .join("; ")
                    )
                },
            });
        }
        Ok(stance)
    }
}

/// A C3D's plates in the world frame.
fn c3d_series(r: &C3dRecording, lab: &LabFrame) -> Vec<PlateSeries> {
    r.plates
        .iter()
        .map(|p| PlateSeries {
            name: format!("FP{}", p.number),
            t: (0..p.force_n.len())
                .map(|k| p.t0 + k as f64 / p.rate_hz)
                .collect(),
            force: p.force_n.iter().map(|f| lab.vector(*f)).collect(),
            cop: p.cop_m.iter().map(|c| c.map(|c| lab.point(c))).collect(),
            // About the plate's upward normal, which is the world's Y.
            free_moment: p.free_moment_nm.clone(),
            corners: Some(p.corners_m.map(|c| lab.point(c))),
        })
        .collect()
}
