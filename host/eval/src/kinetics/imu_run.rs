//! IMC-PGRF, stride's run: the hub's frames → the model fitted to the segment orientations
//! (its bodies registered to the trial's pelvis and trunk landmarks), pelvis tracked from foot
//! contacts, accelerations fitted to the sensors' → inverse dynamics and recruitment with foot
//! contact actuators: predicted GRF&M, joint reactions and net moments.

use super::model::ModelSetup;
use crate::trial::LoadedTrial;
use crate::EvalError;
use std::time::Instant;
use stride_core::protocol::SegmentFrame;
use stride_host::kinetics::mapping::{Landmarks, Mapping};
use stride_host::kinetics::{
    kinematics_from_frames, predict, ImuKinematics, Kinetics, KineticsOptions,
};
use stride_lab::marker_set::TrunkMarkers;
use stride_msk::model::Model;

/// The IMU-driven run: its motion, its kinetics, what they cost and what they said.
pub(crate) struct ImuRun {
    /// The fitted, filtered coordinates and the fit's errors.
    pub kinematics: ImuKinematics,
    pub predicted: Kinetics,
    /// Wall time of the kinematics (orientation fit, filtering, acceleration fit), and of the
    /// whole pipeline (those and the kinetics), s.
    pub fit_s: f64,
    pub wall_s: f64,
    /// The registration's and the kinematics' notes, then the kinetics'.
    pub motion_warnings: Vec<String>,
    pub kinetics_warnings: Vec<String>,
}

impl ImuRun {
    /// Runs the host pipeline on the hub's `frames` of `trial`.
    pub(crate) fn run(
        trial: &LoadedTrial,
        setup: &ModelSetup,
        frames: &[SegmentFrame],
        opts: &KineticsOptions,
    ) -> Result<ImuRun, EvalError> {
        let model = &setup.model;
        let motion = &trial.motion;
        let to_trial = |f: &SegmentFrame| motion.recording_time(f.t.micros as f64 * 1e-6);
        let mut motion_warnings = Vec::new();
        let mapping = registered_mapping(trial, model, opts, &mut motion_warnings)?;
        let clock = Instant::now();
        let kinematics = kinematics_from_frames(
            model,
            &mapping,
            frames,
            &to_trial,
            opts,
            &mut motion_warnings,
        )?;
        let fit_s = clock.elapsed().as_secs_f64();
        let mut kinetics_warnings = Vec::new();
        let predicted = predict(
            model,
            &kinematics.motion,
            trial.spec.subject.mass_kg,
            opts,
            &mut kinetics_warnings,
        )?;
        let wall_s = clock.elapsed().as_secs_f64();
        Ok(ImuRun {
            kinematics,
            predicted,
            fit_s,
            wall_s,
            motion_warnings,
            kinetics_warnings,
        })
    }
}

/// The model's default mapping onto stride's segments, its pelvis and torso registered to the
/// trial's landmarks where `opts` asks for it (notes in `warnings`).
pub(crate) fn registered_mapping(
    trial: &LoadedTrial,
    model: &Model,
    opts: &KineticsOptions,
    warnings: &mut Vec<String>,
) -> Result<Mapping, EvalError> {
    let mut mapping = Mapping::default_for(model).map_err(EvalError::Mapping)?;
    // The trial names the markers that define stride's pelvis and trunk; where the model has
    // them too, its bodies are registered to those definitions.
    let s = &trial.segments;
    let landmarks = Landmarks {
        pelvis: match s.pelvis.sacrum.as_slice() {
            [sacrum] => Some([
                s.pelvis.r_asis.clone(),
                s.pelvis.l_asis.clone(),
                sacrum.clone(),
            ]),
            _ => None,
        },
        shoulders: match &s.trunk {
            Some(TrunkMarkers::Acromia {
                r_acromion,
                l_acromion,
                ..
            }) => Some([r_acromion.clone(), l_acromion.clone()]),
            _ => None,
        },
    };
    if opts.landmark_registration {
        for note in mapping.register_to_landmarks(model, &landmarks, trial.motion.height_m) {
            warnings.push(note);
        }
    }
    Ok(mapping)
}
