//! The trial's force plates: per foot the force, centre of pressure and free moment of each
//! sample, read from the force file by the columns the trial's `[feet]` names.

use crate::EvalError;
use nalgebra::Vector3;
use stride_lab::formats::storage::Table;
use stride_lab::trial::TrialSpec;

/// The force plates' samples, per foot (right, left).
#[derive(Clone, Debug)]
pub struct Plates {
    /// Sample times, s (the recording's).
    pub t: Vec<f64>,
    /// Per foot: the force, N.
    pub f: [Vec<Vector3<f64>>; 2],
    /// Per foot: the centre of pressure, m.
    pub p: [Vec<Vector3<f64>>; 2],
    /// Per foot: the free moment about Y, N·m.
    pub ty: [Vec<f64>; 2],
}

impl Plates {
    /// The force file of `spec`, by the columns its `[feet]` names.
    pub fn read(spec: &TrialSpec) -> Result<Plates, EvalError> {
        let path = spec.forces_path();
        let table = Table::read(&path)?;
        let col = |column: String| {
            table.column(&column).ok_or_else(|| EvalError::ForceColumn {
                path: path.clone(),
                column,
            })
        };
        let mut f: [Vec<Vector3<f64>>; 2] = [Vec::new(), Vec::new()];
        let mut p: [Vec<Vector3<f64>>; 2] = [Vec::new(), Vec::new()];
        let mut ty: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for (k, cols) in [&spec.feet.right, &spec.feet.left].iter().enumerate() {
            let fc = [
                col(format!("{}x", cols.force))?,
                col(format!("{}y", cols.force))?,
                col(format!("{}z", cols.force))?,
            ];
            let pc = [
                col(format!("{}x", cols.point))?,
                col(format!("{}y", cols.point))?,
                col(format!("{}z", cols.point))?,
            ];
            let tc = col(format!("{}y", cols.torque))?;
            for row in &table.rows {
                f[k].push(Vector3::new(row[fc[0]], row[fc[1]], row[fc[2]]));
                p[k].push(Vector3::new(row[pc[0]], row[pc[1]], row[pc[2]]));
                ty[k].push(row[tc]);
            }
        }
        Ok(Plates {
            t: table.time.clone(),
            f,
            p,
            ty,
        })
    }
}
