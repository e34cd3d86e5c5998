//! The coordinate actuators (residuals, reserves) of a standalone OpenSim ForceSet file.

use crate::error::OsimError;
use crate::model::{CoordinateActuator, Model};
use crate::osim::xml::{child_text, line_of, parse_document, read_text};
use std::path::Path;

/// Reads the CoordinateActuators of an OpenSim ForceSet file (residual or reserve actuators).
pub fn read_coordinate_actuators(
    path: &Path,
    model: &Model,
) -> Result<Vec<CoordinateActuator>, OsimError> {
    let src = read_text(path)?;
    let doc = parse_document(&src, path)?;
    let line = |n: roxmltree::Node| Some(line_of(&doc, n));
    let set = doc
        .descendants()
        .find(|n| n.has_tag_name("ForceSet"))
        .ok_or_else(|| OsimError::new(path, None, "no <ForceSet>"))?;
    let objects = set
        .children()
        .find(|c| c.has_tag_name("objects"))
        .ok_or_else(|| OsimError::new(path, line(set), "<ForceSet> has no <objects>"))?;
    let mut out = Vec::new();
    for f in objects.children().filter(|c| c.is_element()) {
        if !f.has_tag_name("CoordinateActuator") {
            return Err(OsimError::new(
                path,
                line(f),
                format!(
                    "unsupported actuator <{}> (only CoordinateActuator)",
                    f.tag_name().name()
                ),
            ));
        }
        let name = f.attribute("name").unwrap_or("").to_string();
        let cn = child_text(f, "coordinate");
        let coord = model
            .coordinate_index(cn.rsplit('/').next().unwrap_or(""))
            .ok_or_else(|| {
                OsimError::new(
                    path,
                    line(f),
                    format!("{name}: the model has no coordinate '{cn}'"),
                )
            })?;
        let num = |t: &str, d: f64| -> Result<f64, OsimError> {
            let s = child_text(f, t);
            if s.is_empty() {
                return Ok(d);
            }
            stride_lab::formats::number::parse_f64(s).ok_or_else(|| {
                OsimError::new(
                    path,
                    line(f),
                    format!("{name}: <{t}> '{s}' is not a number"),
                )
            })
        };
        let (optimal_force, min_control, max_control) = (
            num("optimal_force", 1.0)?,
            num("min_control", f64::NEG_INFINITY)?,
            num("max_control", f64::INFINITY)?,
        );
        out.push(CoordinateActuator {
            name,
            coord,
            optimal_force,
            min_control,
            max_control,
        });
    }
    Ok(out)
}
