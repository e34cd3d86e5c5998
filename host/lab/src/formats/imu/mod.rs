//! Real IMU recordings, as the systems that made them export them: each reader gives every
//! sensor's raw samples ([`ImuSeries`]) on the sensor's own time base — sensors may differ in
//! rate and length — for `stride import imu` to turn into a stride recording.
//!
//! - [`series`]: one sensor's samples (acc, gyro, mag, the source's own orientation);
//! - [`c3d_imu`]: IMU channels among a C3D file's analog channels (Delsys Trigno in Vicon Nexus);
//! - [`mvnx`]: Xsens MVN exports (sensor orientation, free acceleration, field; segment
//!   orientations as a reference), read as a stream;
//! - [`xsens_mt`]: Xsens MT Manager text exports, one file per sensor;
//! - [`xsens_folder`]: a folder of MT Manager exports of one trial, by its common prefix;
//! - [`csv_map`]: a CSV of any system, with a sensor map (TOML) naming its columns;
//! - [`opensense_sto`]: OpenSense orientation files (`*_orientations.sto`), orientation only;
//! - [`axis`]: a sensor axis as settings files write it (`x`, `-y`, `+z`);
//! - [`error`]: what is wrong with a file, and where.

pub mod axis;
pub mod c3d_imu;
pub mod csv_map;
pub mod error;
pub mod mvnx;
pub mod opensense_sto;
pub mod series;
pub mod xsens_folder;
pub mod xsens_mt;

pub use error::ImuFileError;
pub use series::ImuSeries;
