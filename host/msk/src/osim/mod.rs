//! The OpenSim 4.x `.osim` reader, one file per kind of element: a new element type goes next
//! to its kind (a joint type in `joints`, a path point type in `muscles`, a force in
//! `forces`, a function in `functions`) and is called from `document`.
//!
//! - `document`: `Model::from_file` / `parse`: the file, the
//!   version check, and the order the elements are read in;
//! - `bodies`: `<Ground>` and the `<BodySet>`;
//! - `frames`: `PhysicalOffsetFrame`s and resolving a socket's frame path;
//! - `joints`: the `<JointSet>`, spatial transforms and the fixed-axis joint types; the tree
//!   order;
//! - `coordinates`: a joint's `<Coordinate>`s and their motion type;
//! - `constraints`: the `<ConstraintSet>`, coordinate couplers folded into the joints;
//! - `forces`: the `<ForceSet>`: muscles, coordinate actuators, other forces warned of;
//! - `muscles`: a muscle and its path points;
//! - `wrapping`: wrap objects, warned of as approximated (paths are straight lines);
//! - `markers`: the `<MarkerSet>`;
//! - `functions`: the `Function` elements;
//! - `xml`: the XML helpers they share, with errors and warnings naming the file and line.
//!
//! An element that would change the mechanics and is not understood is an error naming it and
//! its line (`OsimError`).

mod bodies;
mod constraints;
mod coordinates;
mod document;
mod forces;
mod frames;
mod functions;
mod joints;
mod markers;
mod muscles;
mod wrapping;
pub(crate) mod xml;

pub use frames::FrameError;
pub use xml::MAX_XML_DEPTH;
