#![doc = include_str!("../README.md")]
// Numerical loops here index several parallel arrays at once; an index reads clearer.
#![allow(clippy::needless_range_loop)]

pub mod checks;
pub mod corpus;
pub mod error;
pub mod grf;
pub mod imu;
pub mod kinetics;
pub mod metric;
pub mod orientation;
pub mod parallel;
pub mod trial;
pub mod tuning;

pub use error::EvalError;
pub use trial::LoadedTrial;
