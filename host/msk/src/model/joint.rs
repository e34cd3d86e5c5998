//! Joints and their spatial transforms.
//!
//! Conventions (OpenSim/Simbody, `MobilizedBody::FunctionBased` and `PhysicalOffsetFrame`): a
//! SpatialTransform gives `X_FM`: rotation `R(θ1,a1)·R(θ2,a2)·R(θ3,a3)` (a body-fixed sequence:
//! each later axis is carried by the earlier rotations) and translation `s4 a4 + s5 a5 + s6 a6`
//! with the translation axes in the parent frame F.

use super::xform::Xform;
use crate::function::Function;
use nalgebra::Vector3;

/// The six axes of a SpatialTransform, in order: three rotations, then three translations.
pub const TRANSFORM_AXIS_NAMES: [&str; 6] = [
    "rotation1",
    "rotation2",
    "rotation3",
    "translation1",
    "translation2",
    "translation3",
];

/// The axis of each of [`TRANSFORM_AXIS_NAMES`] where a file gives none: X, Y, Z twice.
pub const DEFAULT_TRANSFORM_AXES: [[f64; 3]; 6] = [
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];

/// One of the six spatial-transform axes: value `func(q[coord])` (or `func(0)` when constant).
#[derive(Clone, Debug)]
pub struct TransformAxis {
    pub axis: Vector3<f64>,
    pub func: Function,
    pub coord: Option<usize>,
}

#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub kind: String,
    pub parent_body: usize,
    pub child_body: usize,
    /// Pose of the joint's parent frame F in the parent body.
    pub parent_offset: Xform,
    /// Pose of the joint's child frame M in the child body.
    pub child_offset: Xform,
    /// rotation1..3, translation1..3.
    pub axes: Vec<TransformAxis>,
    pub coords: Vec<usize>,
}
