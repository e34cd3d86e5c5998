//! A joint's `<coordinates>`: each `<Coordinate>`'s default, range, clamp and lock, and (once
//! the joint's axes are known) whether it rotates or translates.

use super::xml::{child, elements, tag, Parser};
use crate::error::OsimError;
use crate::model::{Coordinate, MotionType, TransformAxis};
use roxmltree::Node;

impl<'a, 'i> Parser<'a, 'i> {
    /// Appends the coordinates of joint `jn` (index `joint`) to `coordinates`; returns their
    /// names and indices, in the joint's order.
    pub fn joint_coordinates(
        &self,
        jn: Node<'a, 'i>,
        joint: usize,
        coordinates: &mut Vec<Coordinate>,
    ) -> Result<Vec<(String, usize)>, OsimError> {
        let mut local: Vec<(String, usize)> = Vec::new();
        let Some(cs) = child(jn, "coordinates") else {
            return Ok(local);
        };
        for c in elements(cs) {
            if tag(&c) != "Coordinate" {
                return Err(self.err(c, format!("unexpected <{}> in joint coordinates", tag(&c))));
            }
            let cname = self.name_of(c);
            if coordinates.iter().any(|x| x.name == cname) {
                return Err(self.err(c, format!("duplicate coordinate name {cname}")));
            }
            let r = match child(c, "range") {
                Some(rn) => self.nums(rn)?,
                None => vec![f64::NEG_INFINITY, f64::INFINITY],
            };
            if r.len() != 2 {
                return Err(self.err(c, format!("coordinate {cname}: range needs 2 numbers")));
            }
            let pf = child(c, "prescribed_function")
                .map(|p| elements(p).next().is_some())
                .unwrap_or(false);
            if pf && self.bool_of(c, "prescribed")? {
                return Err(self.err(
                    c,
                    format!("coordinate {cname}: prescribed coordinates are not supported"),
                ));
            }
            coordinates.push(Coordinate {
                name: cname.clone(),
                joint,
                default_value: self.num_or(c, "default_value", 0.0)?,
                range: [r[0], r[1]],
                clamped: self.bool_of(c, "clamped")?,
                locked: self.bool_of(c, "locked")?,
                motion: MotionType::Rotational,
            });
            local.push((cname, coordinates.len() - 1));
        }
        Ok(local)
    }
}

/// Sets each of `coords`' motion type from the joint's axes: rotational if the coordinate drives
/// any rotation, translational if it drives translations only.
pub(crate) fn set_motion_types(
    coordinates: &mut [Coordinate],
    coords: &[usize],
    axes: &[TransformAxis],
) {
    for &ci in coords {
        let rot = axes[..3]
            .iter()
            .any(|a| a.coord == Some(ci) && !a.func.is_constant());
        let tr = axes[3..]
            .iter()
            .any(|a| a.coord == Some(ci) && !a.func.is_constant());
        coordinates[ci].motion = if !rot && tr {
            MotionType::Translational
        } else {
            MotionType::Rotational
        };
    }
}
