#![doc = include_str!("../README.md")]

pub mod imu;
pub mod qemu;
pub mod session;
pub mod trc;
pub mod trial;
pub mod mocap;
pub mod walker;

pub use imu::{NoiseModel, SimConfig, Truth, VirtualImus};
pub use session::Scenario;
pub use walker::{Walker, WalkerParams};
