//! Generalised coordinates: a joint's degrees of freedom, their range, default and lock, and
//! whether each rotates or translates.

/// Whether a coordinate drives a rotation (radians, moments) or only translations (metres,
/// forces).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotionType {
    Rotational,
    Translational,
}

#[derive(Clone, Debug)]
pub struct Coordinate {
    pub name: String,
    pub joint: usize,
    pub default_value: f64,
    pub range: [f64; 2],
    pub clamped: bool,
    pub locked: bool,
    pub motion: MotionType,
}
