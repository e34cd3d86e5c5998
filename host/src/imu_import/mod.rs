//! Real IMU recordings into stride recordings (`stride import imu`): each sensor's raw samples
//! ([`stride_lab::formats::imu`]) given to a segment ([`sensors`]), then turned into the
//! segment frames a hub would send ([`orientations`]: sources that bring their own
//! orientation estimate join after the hub's fusion), so that everything that works on a hub
//! recording works on them.
//!
//! - [`sensors`]: which sensor is on which segment (OpenSense's model frames, stride's names);
//! - [`replay`]: raw acc/gyro(/mag) samples through the hub's own fusion (stride-core's
//!   pipeline) at the recording's rate, giving an orientation source;
//! - [`functional`]: sensor-to-segment calibration from the motion (a leg's flexion axes,
//!   their signs, sagittal inclinations and the knee) where the placement is not known;
//! - [`heading`]: the heading between sensors fused without a magnetometer, from the gait;
//! - [`plausibility`]: whether the sensors sit where the mapping says, from the motion alone;
//! - [`orientations`]: orientation sources → calibrated segment frames;
//! - [`error`]: what stops an import.

pub mod error;
pub mod functional;
pub mod heading;
pub mod orientations;
pub mod plausibility;
pub mod replay;
pub mod sensors;

pub use error::ImportError;
pub use functional::{calibrate_leg, FunctionalError, Leg, SagittalAxis};
pub use orientations::{frames_from_orientations, Heading, ImportOptions, ImportedImus};
pub use replay::{fuse, Fused, ReplayError};
pub use sensors::{segment_of_frame, Placed};
