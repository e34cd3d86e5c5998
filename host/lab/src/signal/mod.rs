//! Signal processing shared by the simulator, the musculoskeletal engine and the evaluations:
//! one place for each filter and spline.
//!
//! - [`butterworth`]: zero-phase low-pass filters (the seed's 2nd order; OpenSim's 3rd order
//!   with its padding);
//! - [`lag`]: the time offset between two clocks, from the lag of best correlation;
//! - [`spline`]: interpolating splines (cubic on any knots: natural and Forsythe–Malcolm–Moler;
//!   natural cubic on evenly spaced samples; quintic derivatives).

pub mod butterworth;
pub mod lag;
pub mod spline;

pub use butterworth::{lowpass2, lowpass_iir, pad};
pub use lag::{best_lag, correlation_at, parabola_peak, Lag};
pub use spline::{quintic_derivatives, CubicSpline, UniformSpline};
