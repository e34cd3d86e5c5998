//! The `<ConstraintSet>`: coordinate couplers, folded into the joints they drive; any other
//! enforced constraint closes a chain and is refused.

use super::xml::{child, child_text, elements, tag, text_of, Parser};
use crate::error::OsimError;
use crate::function::Function;
use crate::model::{Model, PointKind};
use roxmltree::Node;
use std::collections::HashMap;
use std::path::Path;

/// A coordinate coupler: `q[dependent] = func(q[independent])`.
pub(crate) struct Coupler {
    dependent: usize,
    independent: usize,
    func: Function,
    line: usize,
    offset: usize,
}

impl<'a, 'i> Parser<'a, 'i> {
    /// The enforced constraints of the model's ConstraintSets: coordinate couplers.
    pub fn couplers(
        &self,
        m: Node<'a, 'i>,
        coord_idx: &HashMap<String, usize>,
    ) -> Result<Vec<Coupler>, OsimError> {
        let mut couplers = Vec::new();
        for c in elements(m).filter(|c| tag(c) == "ConstraintSet") {
            for o in self.objects(c) {
                if !self.enforced(o) {
                    continue;
                }
                if tag(&o) != "CoordinateCouplerConstraint" {
                    return Err(self.err(o, format!("constraint <{}{}> is not supported (a closed chain changes the dynamics)", tag(&o), self.label(o))));
                }
                couplers.push(self.coupler(o, coord_idx)?);
            }
        }
        Ok(couplers)
    }

    /// Whether a constraint is on: OpenSim 4's `isEnforced`, or 3.x's `isDisabled` negated
    /// (both absent: on).
    fn enforced(&self, o: Node) -> bool {
        let flag = |name: &str| child(o, name).map(|n| text_of(n).eq_ignore_ascii_case("true"));
        match (flag("isEnforced"), flag("isDisabled")) {
            (Some(on), _) => on,
            (None, Some(off)) => !off,
            (None, None) => true,
        }
    }

    /// A `CoordinateCouplerConstraint`: one independent coordinate, the dependent one, and the
    /// function between them.
    fn coupler(
        &self,
        o: Node<'a, 'i>,
        coord_idx: &HashMap<String, usize>,
    ) -> Result<Coupler, OsimError> {
        let label = self.label(o);
        let names: Vec<&str> = child_text(o, "independent_coordinate_names")
            .split_whitespace()
            .collect();
        let [independent] = names[..] else {
            return Err(self.err(
                o,
                format!(
                    "coupler{label}: {} independent coordinates; only one is supported",
                    names.len()
                ),
            ));
        };
        let dependent = child_text(o, "dependent_coordinate_name");
        let index = |n: &str| {
            coord_idx.get(n).copied().ok_or_else(|| {
                self.err(
                    o,
                    format!("coupler{label}: the model has no coordinate '{n}'"),
                )
            })
        };
        let func = child(o, "coupled_coordinates_function")
            .and_then(|f| elements(f).next())
            .ok_or_else(|| {
                self.err(
                    o,
                    format!("coupler{label}: no <coupled_coordinates_function>"),
                )
            })?;
        Ok(Coupler {
            dependent: index(dependent)?,
            independent: index(independent)?,
            func: self.function(func)?,
            line: self.line(o),
            offset: o.range().start,
        })
    }
}

/// Folds a coupler into the model: every joint axis and moving path point driven by the
/// dependent coordinate is driven by the independent one through the coupling function, the
/// joints list the independent coordinate instead, and the dependent coordinate is locked (no
/// degree of freedom left to it: the coupler's reaction is what the chain rule adds to the
/// independent coordinate's generalised force, which inverse dynamics then sums over both
/// joints). An error (at the coupler in `file`) if something depends on the dependent
/// coordinate in a way a function cannot carry.
pub(crate) fn apply_coupler(model: &mut Model, c: &Coupler, file: &Path) -> Result<(), OsimError> {
    let err = |message: String| OsimError::Invalid {
        file: file.to_path_buf(),
        line: Some(c.line),
        offset: Some(c.offset),
        message,
    };
    let (d, i) = (c.dependent, c.independent);
    if d == i {
        return Err(err(format!(
            "coupler: coordinate {} depends on itself",
            model.coordinates[d].name
        )));
    }
    let compose = |f: &Function| Function::Composed {
        outer: Box::new(f.clone()),
        inner: Box::new(c.func.clone()),
    };
    for j in model.joints.iter_mut() {
        for ax in j.axes.iter_mut() {
            if ax.coord == Some(d) {
                ax.func = compose(&ax.func);
                ax.coord = Some(i);
            }
        }
        if let Some(k) = j.coords.iter().position(|&x| x == d) {
            if j.coords.contains(&i) {
                j.coords.remove(k);
            } else {
                j.coords[k] = i;
            }
        }
    }
    let identity =
        matches!(c.func, Function::Linear { slope, intercept } if slope == 1.0 && intercept == 0.0);
    for m in model.muscles.iter_mut() {
        for p in m.points.iter_mut() {
            match &mut p.kind {
                PointKind::Conditional { coord, .. } if *coord == d => {
                    if !identity {
                        return Err(err(format!(
                            "muscle {}: path point {} is conditional on {}, which a coupler makes a non-identity function of {}: not supported",
                            m.name, p.name, model.coordinates[d].name, model.coordinates[i].name
                        )));
                    }
                    *coord = i;
                }
                PointKind::Moving { loc } => {
                    for (f, coord) in loc.iter_mut() {
                        if *coord == Some(d) {
                            *f = compose(f);
                            *coord = Some(i);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    if let Some(a) = model.actuators.iter().find(|a| a.coord == d) {
        return Err(err(format!(
            "actuator {} acts on {}, which a coupler makes a function of {}: not supported",
            a.name, model.coordinates[d].name, model.coordinates[i].name
        )));
    }
    model.coordinates[d].locked = true;
    Ok(())
}
