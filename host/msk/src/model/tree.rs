//! The whole model: bodies and joints (a tree rooted at ground, kept in Simbody's order),
//! coordinates, muscles, coordinate actuators and markers; lookups by name and the root joint's
//! translation coordinates.

use super::actuator::CoordinateActuator;
use super::body::Body;
use super::coordinate::Coordinate;
use super::joint::Joint;
use super::marker::Marker;
use super::muscle::Muscle;
use nalgebra::{Matrix3, Vector3};

#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub file: String,
    pub gravity: Vector3<f64>,
    /// Index 0 is ground.
    pub bodies: Vec<Body>,
    pub joints: Vec<Joint>,
    /// Joint indices from ground outwards (breadth first, file order among siblings): Simbody's
    /// multibody tree order, the order of OpenSim's inverse dynamics output.
    pub tree_order: Vec<usize>,
    pub coordinates: Vec<Coordinate>,
    pub muscles: Vec<Muscle>,
    pub actuators: Vec<CoordinateActuator>,
    /// The model's MarkerSet (empty when it has none): anatomical landmarks for registering the
    /// model to measured segments.
    pub markers: Vec<Marker>,
    pub warnings: Vec<String>,
}

impl Model {
    pub fn marker(&self, name: &str) -> Option<&Marker> {
        self.markers.iter().find(|m| m.name == name)
    }
    pub fn coordinate_index(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| c.name == name)
    }
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
    /// Coordinates in tree order (OpenSim's ID column order).
    pub fn coordinates_in_tree_order(&self) -> Vec<usize> {
        self.tree_order
            .iter()
            .flat_map(|&j| self.joints[j].coords.iter().copied())
            .collect()
    }
    /// Coordinates `q` as OpenSim's `.mot` files write them: rotations in degrees,
    /// translations in metres.
    pub fn in_file_units(&self, q: &[f64]) -> Vec<f64> {
        q.iter()
            .zip(&self.coordinates)
            .map(|(v, c)| {
                if c.motion == super::MotionType::Rotational {
                    v.to_degrees()
                } else {
                    *v
                }
            })
            .collect()
    }
    pub fn default_q(&self) -> Vec<f64> {
        self.coordinates.iter().map(|c| c.default_value).collect()
    }
}

/// The root joint's translation coordinates along ground's X, Y, Z (gait2392's `pelvis_tx`,
/// `_ty`, `_tz`), or None if the root does not translate along all three of ground's axes.
pub fn root_translation_coords(model: &Model) -> Option<[usize; 3]> {
    let [x, y, z] = root_translation_axes(model)?;
    Some([x?, y?, z?])
}

/// The root joint's translation coordinate along each of ground's X, Y, Z, None along an axis
/// it does not translate on (a planar model such as OpenSim's gait10dof18musc has `pelvis_tx`
/// and `_ty` only); None if it has no translation coordinate or one not along ground's axes.
pub fn root_translation_axes(model: &Model) -> Option<[Option<usize>; 3]> {
    let root = model.joints.iter().find(|j| j.parent_body == 0)?;
    let mut out = [None; 3];
    for a in &root.axes[3..] {
        let Some(c) = a.coord else { continue };
        let k = (0..3).find(|&k| (a.axis[k].abs() - 1.0).abs() < 1e-9)?;
        if root.parent_offset.rot != Matrix3::identity() {
            return None;
        }
        out[k] = Some(c);
    }
    out.iter().any(Option::is_some).then_some(out)
}
