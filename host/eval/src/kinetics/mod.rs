//! `stride eval kinetics`: the seed's validation on a trial with markers and force plates.
//!
//! - IMC-PGRF (stride): virtual IMUs from the trial's markers → the hub (fusion, calibration on
//!   the synthetic N-pose) → frames → the host pipeline ([`stride_host::kinetics`]): the model fitted to
//!   the segment orientations, pelvis tracked from foot contacts, accelerations fitted to the
//!   sensors', inverse dynamics, recruitment with foot contact actuators → predicted GRF&M, joint
//!   reaction forces and net moments.
//! - OMC-MGRF (reference): the same model driven by the trial's optical IK (`.mot`, else
//!   stride's marker IK) with the measured forces (its ExternalLoads `.xml`, else the plates as
//!   given to the feet), the same recruitment (pelvis residuals absorb the
//!   plates' inconsistency with the motion) and the same reaction code.
//!
//! GRF&M and JRF&M are compared over each full stance of the plates (the joints of the stance
//! side), resampled to 101 points; forces in %BW, moments in %BW·BH. Ground moments are about
//! the floor point below each run's own pelvis origin. Joint angles are the model coordinates of
//! both runs over the overlapping time (unfiltered optical IK against the fitted coordinates).
//!
//! The modules, in the order [`evaluate_with`] runs them:
//!
//! - [`evaluate`](mod@evaluate): the entry points, one named step per stage of the data flow,
//!   ending with the checks on the prediction ([`crate::checks`]).
//! - [`choices`]: the evaluation's own choices (`--reference-ik`, `--ceiling-optical`).
//! - [`model`]: the model both runs drive and the trial's external loads on it, or its plates'
//!   ([`plate_loads`]) where it names none.
//! - [`imu_run`]: IMC-PGRF, the IMU-driven run on the hub's frames.
//! - [`reference`](mod@reference): OMC-MGRF, the reference run; [`reference_ik`] its kinematics (the trial's
//!   IK, stride's marker IK, or the trial's markers placed on the model — from the trial's IK
//!   pose or, without one, from [`segment_pose`]'s fit to the segments rebuilt from the markers).
//! - [`evaluation`]: both runs on one trial and model, as the comparisons read them.
//! - The comparisons, the seed's three tables: [`ground`] (GRF&M), [`joints`] (JRF&M),
//!   [`angles`] (joint angles and the fit's coordinate offsets); [`seed`] names them and holds
//!   the seed's figures.
//! - The diagnostics ([`diagnostics`] runs them): [`ceilings`] (the motion with the measured
//!   forces), [`optical`] (the contact model on the optical motion), [`cop`] (centres of
//!   pressure), [`double_support`] (the split between the feet), [`pd_breakdown`] (proximodistal
//!   forces by source and phase), [`residuals`] (the recruitment's residuals and reserves),
//!   [`events`] (gait events); [`sampling`] reads series at other times.
//! - The output: [`report`] (the report), [`table`](mod@table) (as text), [`json`] (as JSON).

pub mod angles;
pub mod ceilings;
pub mod choices;
pub mod cop;
pub mod diagnostics;
pub mod double_support;
pub mod evaluate;
pub mod evaluation;
pub mod events;
pub mod ground;
pub mod imu_run;
pub mod joints;
pub mod json;
pub mod model;
pub mod optical;
pub mod pd_breakdown;
pub mod plate_loads;
pub mod reference;
pub mod reference_ik;
pub mod report;
pub mod residuals;
pub mod sampling;
pub mod seed;
pub mod segment_pose;
pub mod table;

pub use angles::{coordinate_offsets, CoordinateOffset};
pub use choices::{EvalChoices, ReferenceIk, STRIDE_IK_MIN_MARKERS};
pub use cop::{
    cop_against_carried, cop_along_foot, CopAgainstCarried, CopAlongFoot, FootLine,
    COP_ALONG_PERCENTILES, COP_PHASES,
};
pub use double_support::{double_support_split, DoubleSupportSplit};
pub use evaluate::{evaluate, evaluate_trial, evaluate_with};
pub use events::EventTiming;
pub use json::to_json;
pub use optical::floor_velocity_from_stances;
pub use pd_breakdown::{stance_phases, with_reference_over, PdBreakdown, PHASES};
pub use report::KineticsReport;
pub use residuals::{single_support_residuals, ReserveUse};
pub use table::table;
