//! Rigid bodies: mass, mass centre and inertia, and the joint that carries each.

use nalgebra::{Matrix3, Vector3};

/// A rigid body. OpenSim's `Body.inertia` is `[Ixx Iyy Izz Ixy Ixz Iyz]` about the mass centre,
/// in the body frame.
#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    pub mass: f64,
    pub com: Vector3<f64>,
    /// About the mass centre, body frame.
    pub inertia: Matrix3<f64>,
    /// Joint whose child this body is (None for ground).
    pub joint: Option<usize>,
}
