//! The musculoskeletal model's data, one concept per file: what an `.osim` file (read by
//! [`crate::osim`]) or the built-in model ([`crate::builtin`]) describes.
//!
//! - [`tree`]: the whole [`Model`] (bodies and joints as a tree from ground, coordinates,
//!   forces, markers), lookups by name, the root joint's translation coordinates;
//! - [`xform`]: rigid transforms, rotations about an axis and body-fixed X-Y-Z sequences;
//! - [`body`]: rigid bodies (mass, mass centre, inertia);
//! - [`joint`]: joints and their spatial transforms (six function-driven axes);
//! - [`coordinate`]: generalised coordinates and whether each rotates or translates;
//! - [`muscle`]: muscles, their path points and the coordinates a path spans;
//! - [`actuator`]: coordinate actuators (residuals, reserves);
//! - [`marker`]: markers fixed to bodies.

pub mod actuator;
pub mod body;
pub mod coordinate;
pub mod joint;
pub mod marker;
pub mod muscle;
pub mod tree;
pub mod xform;

pub use actuator::CoordinateActuator;
pub use body::Body;
pub use coordinate::{Coordinate, MotionType};
pub use joint::{Joint, TransformAxis, DEFAULT_TRANSFORM_AXES, TRANSFORM_AXIS_NAMES};
pub use marker::Marker;
pub use muscle::{spanned_coordinates, Muscle, PathPoint, PointKind};
pub use tree::{root_translation_axes, root_translation_coords, Model};
pub use xform::{axis_rotation, body_fixed_xyz, Xform};
