//! Kinetics from IMU frames on the host (the seed's IMC-PGRF method): a musculoskeletal model
//! driven by the hub's segment orientations ([`orientation_ik`]) with its pelvis translation
//! tracked from foot contacts ([`translation`]) and its accelerations fitted to the sensors'
//! measured ones ([`acceleration`]), inverse dynamics, and muscle recruitment in which
//! foot–floor contact actuators ([`contact`]) predict the ground reaction; then joint reaction
//! forces and net moments ([`reaction`]).
//!
//! The same recruitment and reaction code also runs the reference: the model driven by optical
//! kinematics with measured ground reactions (OMC-MGRF), see [`measured()`].
//!
//! ```text
//! frames ─► imu_kinematics (registration, orientation_ik + translation per frame, fusion,
//!           filter, acceleration fit) ─► Motion
//! Motion ─► predict (inverse dynamics, problem: muscles + residuals + reserves + contact
//!           actuators, solve per frame) ─► output::Kinetics (feet, reactions, muscles)
//! Motion + plates ─► measured (the same problem without contacts) ─► output::Kinetics
//! ```
//!
//! The steps, in the order the data flows:
//! - [`options`]: [`KineticsOptions`], the pipeline's settings.
//! - [`imu_kinematics`]: [`kinematics_from_frames`], the model fitted to the frames.
//!   - [`mapping`]: which stride segment drives which model body.
//!   - [`orientation_ik`]: the per-frame orientation fit; [`hinge`]: functional knee axes.
//!   - [`translation`]: the pelvis translation from foot contacts.
//!   - [`acceleration`]: generalised accelerations fitted to the sensors'.
//! - [`mod@predict`]: [`predict()`] / [`predict_with_known`], the predicted-GRF run.
//!   - [`contact`]: the foot–floor contact actuators.
//!   - [`actuators`]: the pelvis residuals and the reserves.
//!   - [`problem`]: the recruitment problem; [`solve`]: one frame's solve.
//! - [`mod@measured`]: [`measured()`] / [`measured_carried`], the reference run with measured
//!   loads.
//! - [`reaction`]: joint reaction forces and moments.
//! - [`output`]: [`Kinetics`], what a run gives.
//! - [`error`]: [`KineticsError`], why a run could not go on.

pub mod acceleration;
mod actuators;
pub mod contact;
pub mod error;
pub mod hinge;
pub mod imu_kinematics;
pub mod mapping;
pub mod measured;
pub mod options;
pub mod orientation_ik;
pub mod output;
pub mod predict;
mod problem;
pub mod reaction;
mod solve;
pub mod translation;

pub use error::KineticsError;
pub use imu_kinematics::{kinematics_from_frames, ImuKinematics};
pub use measured::{measured, measured_carried};
pub use options::KineticsOptions;
pub use output::{FootReaction, Kinetics, Stages};
pub use predict::{predict, predict_with_known};

use mapping::Mapping;
use stride_core::protocol::SegmentFrame;
use stride_msk::model::Model;

/// The whole IMU-driven run: the model fitted to the calibrated `frames`
/// ([`kinematics_from_frames`]), then the recruitment with contact actuators that predicts the
/// ground reaction ([`predict()`]) for a body of `mass_kg`.
pub fn imu_kinetics(
    model: &Model,
    mapping: &Mapping,
    frames: &[SegmentFrame],
    time: &dyn Fn(&SegmentFrame) -> f64,
    mass_kg: f64,
    opts: &KineticsOptions,
    warnings: &mut Vec<String>,
) -> Result<(ImuKinematics, Kinetics), KineticsError> {
    let kinematics = kinematics_from_frames(model, mapping, frames, time, opts, warnings)?;
    let kinetics = predict(model, &kinematics.motion, mass_kg, opts, warnings)?;
    Ok((kinematics, kinetics))
}
