//! `stride eval imu`: real IMU recordings through stride against the references they come
//! with.
//!
//! - [`opensense`]: stride's orientation fit against OpenSense's on an OpenSense folder, on
//!   the model its placer names, timed;
//! - [`trial`]: a lab trial's real IMUs (`[imus]`) through the hub's fusion and a calibration
//!   from walking, against its markers and the lab's own model angles;
//! - [`foot`]: the hub's foot-worn gait analysis against a motion-capture stride reference.

pub mod foot;
pub mod opensense;
pub mod trial;

pub use foot::{evaluate_foot, Errors, FootReport, ReferenceStride};
pub use opensense::{evaluate_opensense, CoordinateAgreement, ImuError, OpenSenseReport};
pub use trial::{evaluate_trial_imus, TrialImuReport};
