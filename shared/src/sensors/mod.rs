//! The node's sensor parts as their datasheets define them: register maps, bit fields, data
//! layouts, timings and full-scale settings, written once for every side that speaks to a part.
//!
//! The firmware's drivers write these values, the simulator's register-level parts answer to
//! them, and [`ImuScale::ICM42688_MMC5983`](crate::imu::ImuScale::ICM42688_MMC5983) computes its
//! counts → SI factors from the same full-scale settings the driver writes, so a change of range
//! is one change here.
//!
//! - [`icm42688`]: TDK InvenSense ICM-42688-P 6-axis IMU (datasheet DS-000347): user bank 0
//!   registers, FIFO packet 3, soft reset and start-up times, the accelerometer and gyroscope
//!   full-scale ranges with their sensitivities, and the setting the hub runs the part in.
//! - [`mmc5983`]: MEMSIC MMC5983MA 3-axis magnetometer (datasheet rev. A): registers, status and
//!   control bits, the 18-bit output and its 16-bit readout, bandwidths, continuous-mode rates,
//!   the software reset time, and the setting the hub runs the part in.

pub mod icm42688;
pub mod mmc5983;
