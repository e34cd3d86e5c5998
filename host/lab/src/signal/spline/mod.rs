//! Interpolating splines, one file each:
//!
//! - [`cubic`]: cubic splines on knots at any spacing ([`CubicSpline`]: OpenSim's `SimmSpline`
//!   and `NaturalCubicSpline`, the splines of data columns over time), with derivatives;
//! - [`uniform`]: the natural cubic spline on evenly spaced samples ([`UniformSpline`]), to
//!   sample a signal between its knots;
//! - [`quintic`]: derivatives at the knots of the interpolating quintic spline through evenly
//!   spaced samples ([`quintic_derivatives`], OpenSim's `GCVSplineSet(5, …)`).

pub mod cubic;
pub mod quintic;
pub mod uniform;

pub use cubic::{segment, CubicSpline, SplineError};
pub use quintic::quintic_derivatives;
pub use uniform::UniformSpline;
