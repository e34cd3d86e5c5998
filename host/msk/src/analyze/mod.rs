//! The whole analysis of a trial, as OpenSim's inverse dynamics and static optimisation tools do
//! it: the coordinates file processed into a motion, the model's muscle geometry, inverse
//! dynamics and muscle recruitment at every frame, frame-parallel over threads.
//!
//! - [`motion`]: a coordinates file into coordinates, speeds and accelerations ([`Motion`]);
//! - [`actuators`]: the coordinate actuators of a ForceSet file (residuals, reserves);
//! - [`layout`]: the model's recruitment problem;
//! - [`run`]: [`analyze`] over the frames, its [`AnalyzeOptions`], [`Results`] and
//!   [`AnalyzeError`].

pub mod actuators;
pub mod layout;
pub mod motion;
pub mod run;

pub use actuators::read_coordinate_actuators;
pub use layout::recruitment_layout;
pub use motion::{coordinates_motion, Motion};
pub use run::{analyze, AnalyzeError, AnalyzeOptions, Results, StageTimes};
