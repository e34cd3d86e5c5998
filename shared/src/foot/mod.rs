//! Foot-worn gait analysis on the hub: a foot sensor's samples → strides, each with its gait
//! events, length, timing and turn — the measures a clinician reads from outdoor monitoring,
//! computed as the samples arrive, in fixed memory.
//!
//! - [`rest`]: when the foot stands still (zero-velocity detection);
//! - [`tracker`]: strapdown integration between rests with a zero-velocity update at each,
//!   the velocity's drift taken out linearly over the motion, and the stride with its events.

pub mod rest;
pub mod tracker;

pub use rest::{RestDetector, RestParams};
pub use tracker::{FootTracker, Stride};
