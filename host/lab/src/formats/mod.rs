//! The files a gait lab brings, one reader per format.
//!
//! - [`trc`]: marker trajectories (`.trc`, OpenSim / Motion Analysis);
//! - [`storage`]: OpenSim tables (`.mot`, `.sto`): coordinates, forces, results;
//! - [`bvh`]: Xsens MVN exports as BioVision Hierarchy;
//! - [`broad`]: the BROAD orientation benchmark's `.mat` trials (feature `broad`);
//! - [`c3d`]: C3D motion-capture files (markers, analog channels, force plates, events,
//!   subject parameters; parsed with the `c3dio` crate);
//! - [`imu`]: real IMU recordings (Xsens MT Manager exports), each sensor's raw samples;
//! - [`markers`]: a marker file of either format, by its extension;
//! - [`number`]: numbers as these files write them;
//! - [`position`]: the line and column of a byte offset, for messages.

#[cfg(feature = "broad")]
pub mod broad;
pub mod bvh;
pub mod c3d;
pub mod imu;
pub mod markers;
pub mod number;
pub mod position;
pub mod storage;
pub mod trc;
