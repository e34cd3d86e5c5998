//! `stride eval imu`: real IMU recordings through stride against the references they come
//! with.
//!
//! - [`opensense`]: stride's orientation fit against OpenSense's on an OpenSense folder, on
//!   the model its placer names, timed.

pub mod opensense;

pub use opensense::{evaluate_opensense, CoordinateAgreement, ImuError, OpenSenseReport};
