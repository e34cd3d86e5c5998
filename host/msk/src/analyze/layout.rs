//! The recruitment problem of a model: a row per unlocked coordinate that a muscle spans or an
//! actuator drives, the muscles and coordinate actuators on them.

use super::run::AnalyzeOptions;
use crate::model::{CoordinateActuator, Model};
use crate::recruit::{Actuator, Layout};

/// The layout of the recruitment problem: rows for the unlocked coordinates with an actuator.
pub fn recruitment_layout(
    model: &Model,
    extra: &[CoordinateActuator],
    opts: &AnalyzeOptions,
    warnings: &mut Vec<String>,
) -> (Layout, Vec<Option<usize>>, Vec<CoordinateActuator>) {
    let nc = model.coordinates.len();
    let mut acts: Vec<CoordinateActuator> = model.actuators.clone();
    acts.extend_from_slice(extra);
    let mut has = vec![false; nc];
    for m in &model.muscles {
        for &c in &m.spanned {
            has[c] = true;
        }
    }
    for a in &acts {
        has[a.coord] = true;
    }
    let mut row_of = vec![None; nc];
    let mut n_rows = 0;
    for c in 0..nc {
        if model.coordinates[c].locked {
            continue;
        }
        if has[c] {
            row_of[c] = Some(n_rows);
            n_rows += 1;
        } else {
            warnings.push(format!(
                "coordinate {} has no muscle or actuator: its generalised force is left unbalanced",
                model.coordinates[c].name
            ));
        }
    }
    let mut actuators = Vec::new();
    for m in &model.muscles {
        actuators.push(Actuator {
            name: m.name.clone(),
            coords: m.spanned.iter().filter_map(|&c| row_of[c]).collect(),
            lower: opts.min_activation.unwrap_or(m.min_control),
            upper: m.max_control.min(1.0),
            weight: 1.0,
            exponent: None,
        });
    }
    for a in &acts {
        actuators.push(Actuator {
            name: a.name.clone(),
            coords: row_of[a.coord].into_iter().collect(),
            lower: a.min_control,
            upper: a.max_control,
            weight: 1.0,
            exponent: None,
        });
    }
    (
        Layout {
            n_rows,
            actuators,
            exponent: opts.exponent,
            cone: opts.cone,
        },
        row_of,
        acts,
    )
}
