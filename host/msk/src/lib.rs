#![doc = include_str!("../README.md")]
// Numerical loops here index several parallel arrays at once; an index reads clearer.
#![allow(clippy::needless_range_loop)]

pub mod analyze;
pub mod builtin;
pub mod dynamics;
pub mod error;
pub mod external;
pub mod function;
pub mod ik;
pub mod kinematics;
pub mod model;
pub mod opensense;
pub mod osim;
pub mod recruit;

pub use error::OsimError;
pub use model::Model;
