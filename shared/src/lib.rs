#![no_std]
#![doc = include_str!("../README.md")]
// Denied, not forbidden: `math::sqrt` uses the FPU instruction on the hub, the one exception.
#![deny(unsafe_code)]

pub mod body;
pub mod foot;
pub mod fusion;
pub mod grf;
pub mod hub;
pub mod imu;
pub mod math;
pub mod pipeline;
pub mod protocol;
pub mod sensors;
pub mod time;
