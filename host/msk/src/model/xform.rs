//! Rigid transforms and the rotations OpenSim writes: about an axis, and body-fixed X-Y-Z
//! sequences (`PhysicalOffsetFrame.orientation`).

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// A rigid transform: `p_parent = rot * p_child + trans`.
#[derive(Clone, Copy, Debug)]
pub struct Xform {
    pub rot: Matrix3<f64>,
    pub trans: Vector3<f64>,
}

impl Xform {
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }
    pub fn compose(&self, o: &Xform) -> Xform {
        Xform {
            rot: self.rot * o.rot,
            trans: self.rot * o.trans + self.trans,
        }
    }
    pub fn inverse(&self) -> Xform {
        let rt = self.rot.transpose();
        Xform {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
}

/// Rotation about a unit axis.
pub fn axis_rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Unit::new_unchecked(*axis), angle).matrix()
}

/// Body-fixed X-Y-Z sequence.
pub fn body_fixed_xyz(a: &Vector3<f64>) -> Matrix3<f64> {
    axis_rotation(&Vector3::x(), a.x)
        * axis_rotation(&Vector3::y(), a.y)
        * axis_rotation(&Vector3::z(), a.z)
}
