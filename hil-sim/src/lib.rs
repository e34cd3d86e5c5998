#![doc = include_str!("../README.md")]
// Numerical loops here index several parallel arrays at once; an index reads clearer.
#![allow(clippy::needless_range_loop)]

pub mod bus;
pub mod imu;
pub mod mocap;
pub mod qemu;
pub mod session;
pub mod walker;

pub use imu::{NoiseModel, SimConfig, Truth, VirtualImus};
pub use session::Scenario;
pub use walker::{Walker, WalkerParams};
