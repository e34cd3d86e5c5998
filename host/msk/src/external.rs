//! OpenSim ExternalLoads (`.xml`) with their data file: ExternalForce objects whose force, point
//! and torque columns are found by identifier prefix (exactly three columns each), splined in time
//! with interpolating natural cubic splines (as OpenSim's `ExternalForce`, which uses a degree-3
//! GCVSpline with zero error variance), expressed in ground or in a body. The data file path is
//! relative to the `.xml`, as in OpenSim.

use super::dynamics::BodyLoad;
use super::error::OsimError;
use super::function::CubicSpline;
use super::model::{Model, Xform};
use super::osim::xml::{child_text, line_of, parse_document, read_text};
use nalgebra::Vector3;
use roxmltree::Node;
use std::path::Path;
use stride_lab::formats::storage::Table;

#[derive(Clone, Debug)]
pub struct ExternalForce {
    pub name: String,
    pub body: usize,
    pub force_in: usize,
    pub point_in: usize,
    pub force: [CubicSpline; 3],
    pub point: Option<[CubicSpline; 3]>,
    pub torque: Option<[CubicSpline; 3]>,
}

#[derive(Clone, Debug, Default)]
pub struct ExternalLoads {
    pub forces: Vec<ExternalForce>,
    /// The data file's first and last times, s: the loads are known only between them.
    pub time_range: (f64, f64),
}

impl ExternalLoads {
    pub fn from_file(path: impl AsRef<Path>, model: &Model) -> Result<Self, OsimError> {
        let path = path.as_ref();
        let src = read_text(path)?;
        let doc = parse_document(&src, path)?;
        let line = |n: Node| Some(line_of(&doc, n));
        let el = doc
            .descendants()
            .find(|n| n.has_tag_name("ExternalLoads"))
            .ok_or_else(|| OsimError::new(path, None, "no <ExternalLoads> element"))?;
        let datafile = child_text(el, "datafile");
        if datafile.is_empty() || datafile == "Unassigned" {
            return Err(OsimError::new(path, line(el), "<datafile> is missing"));
        }
        let data_path = path.parent().unwrap_or(Path::new(".")).join(datafile);
        let table = Table::read(&data_path)?;
        let body = |n: Node, name: &str, what: &str| -> Result<usize, OsimError> {
            if name.is_empty() || name == "ground" {
                return Ok(0);
            }
            model.body_index(name).ok_or_else(|| {
                OsimError::new(
                    path,
                    line(n),
                    format!("{what}: no body '{name}' in the model"),
                )
            })
        };
        let columns = |n: Node, id: &str| -> Result<Option<[CubicSpline; 3]>, OsimError> {
            if id.is_empty() {
                return Ok(None);
            }
            let cols: Vec<usize> = (0..table.labels.len())
                .filter(|&c| table.labels[c].starts_with(id))
                .collect();
            if cols.len() != 3 {
                return Err(OsimError::new(
                    path,
                    line(n),
                    format!(
                        "identifier '{id}' matches {} columns of {}, expected 3",
                        cols.len(),
                        data_path.display()
                    ),
                ));
            }
            let mk = |c: usize| {
                CubicSpline::natural(table.time.clone(), table.column_values(c)).map_err(|source| {
                    OsimError::Spline {
                        file: data_path.clone(),
                        line: None,
                        context: format!("column {}", table.labels[c]),
                        source,
                    }
                })
            };
            Ok(Some([mk(cols[0])?, mk(cols[1])?, mk(cols[2])?]))
        };
        let mut forces = Vec::new();
        let objects = el.children().find(|c| c.has_tag_name("objects"));
        for f in objects
            .into_iter()
            .flat_map(|o| o.children().filter(|c| c.is_element()))
        {
            if !f.has_tag_name("ExternalForce") {
                return Err(OsimError::new(
                    path,
                    line(f),
                    format!("unsupported load <{}>", f.tag_name().name()),
                ));
            }
            if matches!(child_text(f, "isDisabled"), "true")
                || matches!(child_text(f, "appliesForce"), "false")
            {
                continue;
            }
            let name = f.attribute("name").unwrap_or("").to_string();
            let applied = child_text(f, "applied_to_body");
            let b = body(f, applied, "applied_to_body")?;
            if b == 0 {
                return Err(OsimError::new(
                    path,
                    line(f),
                    format!("{name}: applied_to_body is missing or ground"),
                ));
            }
            let force = columns(f, child_text(f, "force_identifier"))?.ok_or_else(|| {
                OsimError::new(path, line(f), format!("{name}: no force_identifier"))
            })?;
            forces.push(ExternalForce {
                name,
                body: b,
                force_in: body(
                    f,
                    child_text(f, "force_expressed_in_body"),
                    "force_expressed_in_body",
                )?,
                point_in: body(
                    f,
                    child_text(f, "point_expressed_in_body"),
                    "point_expressed_in_body",
                )?,
                force,
                point: columns(f, child_text(f, "point_identifier"))?,
                torque: columns(f, child_text(f, "torque_identifier"))?,
            });
        }
        let time_range = match (table.time.first(), table.time.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => {
                return Err(OsimError::new(
                    &data_path,
                    None,
                    "the data file has no rows".to_string(),
                ))
            }
        };
        Ok(Self { forces, time_range })
    }

    /// Whether the data file has loads at time `t` (within half a microsecond of its range).
    pub fn covers(&self, t: f64) -> bool {
        t >= self.time_range.0 - 5e-7 && t <= self.time_range.1 + 5e-7
    }

    /// A warning for the frames of `times` the loads do not cover, if any: what they are and
    /// what the data file covers. Those frames get no external load ([`Self::at`]).
    pub fn uncovered(&self, times: &[f64]) -> Option<String> {
        let out: Vec<f64> = times.iter().copied().filter(|&t| !self.covers(t)).collect();
        let (first, last) = (out.first()?, out.last()?);
        Some(format!(
            "the external loads cover {:.3}–{:.3} s: {} of the motion's {} frames ({first:.3}–{last:.3} s) lie outside and get no external load",
            self.time_range.0,
            self.time_range.1,
            out.len(),
            times.len()
        ))
    }

    /// Loads at time `t`, in ground; `poses` are the bodies' poses at that time. None outside
    /// the data's time range: a spline's extrapolation there is not a measurement (a cubic's
    /// runs to tens of kilonewtons within a second).
    pub fn at(&self, t: f64, poses: &[Xform], out: &mut Vec<BodyLoad>) {
        out.clear();
        if !self.covers(t) {
            return;
        }
        let ev =
            |s: &[CubicSpline; 3]| Vector3::new(s[0].eval(t).0, s[1].eval(t).0, s[2].eval(t).0);
        for f in &self.forces {
            let r = poses[f.force_in].rot;
            let force = r * ev(&f.force);
            let point = match &f.point {
                Some(p) => poses[f.point_in].apply(&ev(p)),
                None => poses[f.body].trans,
            };
            let torque = f.torque.as_ref().map_or(Vector3::zeros(), |s| r * ev(s));
            out.push(BodyLoad {
                body: f.body,
                force,
                point,
                torque,
            });
        }
    }
}
