//! The `<ForceSet>`: muscles (any `*Muscle` class, read by [`super::muscles`]) and
//! `CoordinateActuator`s; other forces are not modelled and are warned of.

use super::frames::FrameCtx;
use super::xml::{child, child_text, elements, last_component, tag, text_of, Parser};
use crate::error::OsimError;
use crate::model::{CoordinateActuator, Muscle};
use roxmltree::Node;
use std::collections::HashMap;

impl<'a, 'i> Parser<'a, 'i> {
    /// The enabled muscles and coordinate actuators of the model's ForceSets.
    pub fn forces(
        &mut self,
        m: Node<'a, 'i>,
        coord_idx: &HashMap<String, usize>,
        frames: &FrameCtx,
    ) -> Result<(Vec<Muscle>, Vec<CoordinateActuator>), OsimError> {
        let mut muscles = Vec::new();
        let mut actuators = Vec::new();
        for c in elements(m).filter(|c| tag(c) == "ForceSet") {
            for f in self.objects(c) {
                let kind = tag(&f);
                if self.bool_of(f, "isDisabled")?
                    || matches!(child(f, "appliesForce").map(text_of), Some("false"))
                {
                    continue;
                }
                if kind.ends_with("Muscle") || kind.ends_with("Muscle_Deprecated") {
                    muscles.push(self.muscle(f, coord_idx, frames)?);
                } else if kind == "CoordinateActuator" {
                    actuators.push(self.coordinate_actuator(f, coord_idx)?);
                } else {
                    let label = self.label(f);
                    self.warn_at(
                        f,
                        format!("force <{kind}{label}> is not modelled (not applied in inverse dynamics or recruitment)"),
                    );
                }
            }
        }
        Ok((muscles, actuators))
    }

    fn coordinate_actuator(
        &self,
        f: Node<'a, 'i>,
        coord_idx: &HashMap<String, usize>,
    ) -> Result<CoordinateActuator, OsimError> {
        let name = self.name_of(f);
        let cn = child_text(f, "coordinate");
        let coord = *coord_idx.get(last_component(cn)).ok_or_else(|| {
            self.err(
                f,
                format!("CoordinateActuator {name}: unknown coordinate '{cn}'"),
            )
        })?;
        Ok(CoordinateActuator {
            name,
            coord,
            optimal_force: self.num_or(f, "optimal_force", 1.0)?,
            min_control: self.num_or(f, "min_control", f64::NEG_INFINITY)?,
            max_control: self.num_or(f, "max_control", f64::INFINITY)?,
        })
    }
}
