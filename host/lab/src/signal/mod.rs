//! Signal processing shared by the simulator, the musculoskeletal engine and the evaluations:
//! one place for each filter and spline.
//!
//! - [`butterworth`]: zero-phase low-pass filters (the seed's 2nd order; OpenSim's 3rd order
//!   with its padding);
//! - [`spline`]: interpolating splines on evenly spaced samples (natural cubic; quintic
//!   derivatives).

pub mod butterworth;
pub mod spline;

pub use butterworth::{lowpass2, lowpass_iir, pad};
pub use spline::{quintic_derivatives, UniformSpline};
