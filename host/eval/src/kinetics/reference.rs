//! OMC-MGRF, the reference run: the same model driven by the optical kinematics
//! ([`super::reference_ik`]) with the measured forces (the trial's ExternalLoads), the same
//! recruitment (pelvis residuals absorb the plates' inconsistency with the motion) and the same
//! reaction code.

use super::choices::ReferenceIk;
use super::model::ModelSetup;
use super::reference_ik::{reference_kinematics, ReferenceKinematics};
use crate::trial::LoadedTrial;
use crate::EvalError;
use stride_host::kinetics::{measured, Kinetics, KineticsOptions};
use stride_msk::analyze::{coordinates_motion, Motion};

/// The reference run: its kinematics and where they came from, its motion and its kinetics.
pub(crate) struct ReferenceRun {
    pub kinematics: ReferenceKinematics,
    /// The coordinates filtered (6 Hz) and differentiated.
    pub motion: Motion,
    pub kinetics: Kinetics,
    /// The kinematics' and the motion's notes, then the kinetics'.
    pub motion_warnings: Vec<String>,
    pub kinetics_warnings: Vec<String>,
}

impl ReferenceRun {
    /// Runs the reference on `trial`'s optical kinematics as `choice` says.
    pub(crate) fn run(
        trial: &LoadedTrial,
        setup: &ModelSetup,
        choice: ReferenceIk,
        opts: &KineticsOptions,
    ) -> Result<ReferenceRun, EvalError> {
        let model = &setup.model;
        let mut motion_warnings = Vec::new();
        let kinematics = reference_kinematics(trial, setup, choice, opts, &mut motion_warnings)?;
        let motion = coordinates_motion(
            model,
            &kinematics.table,
            &kinematics.path,
            Some(6.0),
            None,
            None,
            &mut motion_warnings,
        )?;
        let mut kinetics_warnings = Vec::new();
        let kinetics = measured(
            model,
            &motion,
            &setup.loads,
            1000.0,
            opts,
            &mut kinetics_warnings,
        )?;
        Ok(ReferenceRun {
            kinematics,
            motion,
            kinetics,
            motion_warnings,
            kinetics_warnings,
        })
    }
}
