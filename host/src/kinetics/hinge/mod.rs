//! Functional hinge axes from gyroscopes, and the registration that puts a model's hinge on them.
//!
//! An N-pose fixes each leg segment's inclination well (standing, its long axis is vertical)
//! but not its heading about that axis: a thigh sensor's frame may be turned a few degrees, or
//! a marker-defined thigh frame may carry its lateral axis from a moment when the thigh was
//! rotated. A model knee with one flexion axis then flexes about the wrong line and the
//! orientation fit trades the error into hip rotation and ab/adduction.
//!
//! The knee's functional axis follows from the two segments' angular velocities alone (Seel,
//! Raisch & Schauer, "IMU-based joint angle measurement for gait analysis", *Sensors* 14(4):
//! 6891–6909, 2014): for a hinge with axis `j1` in the proximal segment's frame and `j2` in the
//! distal one's, the angular velocity components perpendicular to the axis are the same
//! vector in both segments, so `‖ω1 × j1‖ = ‖ω2 × j2‖` at every instant, whatever the
//! segments' orientations. The axes minimise `Σ (‖ω1 × j1‖ − ‖ω2 × j2‖)²` over a stretch of
//! walking; solved here by damped Gauss–Newton on the two unit spheres, started from the
//! model's own axes (which also fixes the sign the criterion leaves open).
//!
//! [`heading_correction`] then turns a segment's registration about its long axis so that the
//! model's axis lies, seen from above the long axis, along the functional one.
//!
//! - [`axes`]: the axes' estimation from gyros or orientations, a model's own hinge axes and
//!   the heading turn between two axes.
//! - [`alignment`]: [`align_knees`], the registrations turned onto the functional axes, and
//!   its options ([`KneeAxes`]).

pub mod alignment;
pub mod axes;

pub use alignment::{
    align_knees, AnkleAlignment, AxisSource, KneeAxes, KneeAxisAlignment, SegmentMotion,
};
pub use axes::{
    estimate_axes, estimate_axes_from_orientations, heading_correction, model_axes, HingeAxes,
    HingeError,
};
