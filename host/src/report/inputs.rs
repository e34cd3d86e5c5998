//! The analysis folder's files as the report reads them: the OpenSim tables, the gait events,
//! and the summary (`metrics.json`, `session.json`, see [`crate::summary`]). A file that is
//! absent is `None`; one that cannot be read is `None` with the reason in `unreadable`.

use crate::summary::{self, Metrics, Session, SummaryError};
use std::path::Path;
use stride_lab::formats::storage::Table;
use stride_lab::gait;

/// What the report found in the folder.
pub(super) struct Inputs {
    pub metrics: Option<Metrics>,
    pub session: Option<Session>,
    pub angles: Option<Table>,
    pub grf: Option<Table>,
    pub reference: Option<Table>,
    pub predicted: Option<Table>,
    /// Gait events by foot (0 right, 1 left).
    pub events: Option<[Vec<gait::Stance>; 2]>,
}

impl Inputs {
    pub(super) fn read(dir: &Path, unreadable: &mut Vec<String>) -> Inputs {
        Inputs {
            metrics: read_summary(dir, "metrics.json", summary::read_metrics, unreadable),
            session: read_summary(dir, "session.json", summary::read_session, unreadable),
            angles: read_table(dir, "joint_angles.mot", unreadable),
            grf: read_table(dir, "hub_grf.mot", unreadable),
            reference: read_table(dir, "reference_grf.mot", unreadable),
            predicted: read_table(dir, "predicted_grf.mot", unreadable),
            events: read_events(dir, unreadable),
        }
    }

    /// The body weight, N, if the metrics give a mass.
    pub(super) fn body_weight(&self) -> Option<f64> {
        let mass = self.metrics.as_ref().and_then(|m| m.body.mass_kg);
        mass.map(|m| m * crate::session_analysis::GRAVITY)
    }
}

pub(super) fn read_table(dir: &Path, name: &str, unreadable: &mut Vec<String>) -> Option<Table> {
    let p = dir.join(name);
    if !p.is_file() {
        return None;
    }
    match Table::read(&p) {
        Ok(t) => Some(t),
        Err(e) => {
            unreadable.push(e.to_string());
            None
        }
    }
}

fn read_summary<T>(
    dir: &Path,
    name: &str,
    read: fn(&Path) -> Result<T, SummaryError>,
    unreadable: &mut Vec<String>,
) -> Option<T> {
    let p = dir.join(name);
    if !p.is_file() {
        return None;
    }
    match read(&p) {
        Ok(v) => Some(v),
        Err(e) => {
            unreadable.push(e.to_string());
            None
        }
    }
}

/// Gait events by foot (0 right, 1 left) from gait_events.csv.
fn read_events(dir: &Path, unreadable: &mut Vec<String>) -> Option<[Vec<gait::Stance>; 2]> {
    let p = dir.join("gait_events.csv");
    let text = std::fs::read_to_string(&p).ok()?;
    let mut out = [Vec::new(), Vec::new()];
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let parsed = match f.as_slice() {
            [foot, hs, to] => match (hs.trim().parse::<f64>(), to.trim().parse::<f64>()) {
                (Ok(h), Ok(t)) => match *foot {
                    "right" => Some((0, h, t)),
                    "left" => Some((1, h, t)),
                    _ => None,
                },
                _ => None,
            },
            _ => None,
        };
        match parsed {
            Some((k, h, t)) => out[k].push(gait::Stance {
                heel_strike: h,
                toe_off: t,
            }),
            None => {
                unreadable.push(format!(
                    "{}:{}: expected 'right|left,heel_strike_s,toe_off_s', found '{line}'",
                    p.display(),
                    i + 1
                ));
                return None;
            }
        }
    }
    Some(out)
}
