//! `stride eval imu`: real IMU recordings through stride against the references they come
//! with.
//!
//! - [`opensense`]: stride's orientation fit against OpenSense's on an OpenSense folder, on
//!   the model its placer names, timed;
//! - [`foot`]: the hub's foot-worn gait analysis against a motion-capture stride reference.

pub mod foot;
pub mod opensense;

pub use foot::{evaluate_foot, Errors, FootReport, ReferenceStride};
pub use opensense::{evaluate_opensense, CoordinateAgreement, ImuError, OpenSenseReport};
