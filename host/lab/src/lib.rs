#![doc = include_str!("../README.md")]
// Numerical loops here index several parallel arrays at once; an index reads clearer.
#![allow(clippy::needless_range_loop)]

pub mod atomic;
pub mod error;
pub mod formats;
pub mod gait;
pub mod lab_frame;
pub mod landmarks;
pub mod marker_set;
pub mod metrics;
pub mod signal;
pub mod testdata;
pub mod trial;

pub use error::FormatError;
pub use trial::{TrialError, TrialSpec};
