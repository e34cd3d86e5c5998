//! Markers fixed to bodies: the model's anatomical landmarks.

use nalgebra::Vector3;

/// A marker fixed to a body.
#[derive(Clone, Debug)]
pub struct Marker {
    pub name: String,
    pub body: usize,
    /// In the body's frame, m.
    pub location: Vector3<f64>,
}
