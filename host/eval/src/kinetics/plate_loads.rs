//! The reference run's measured loads where a trial names no ExternalLoads file (a C3D's
//! plates, or a force file without `[feet]`): each foot's plate loads as the trial gave them to
//! the feet ([`crate::grf::plate_feet`]) — force, centre of pressure and free moment, in the
//! world frame — applied to the model's foot body, expressed in ground, as an ExternalLoads
//! file would apply them. A stretch left out of the comparison (two feet on a plate, a heel off
//! its edge) still loads the foot nearest its centre of pressure, as in the plates' per-foot
//! series; one that no foot is near loads none, and the note says how many were left out.

use crate::trial::LoadedTrial;
use crate::EvalError;
use nalgebra::Vector3;
use stride_core::body::Segment;
use stride_host::kinetics::mapping::Mapping;
use stride_msk::external::{ExternalForce, ExternalLoads};
use stride_msk::function::CubicSpline;
use stride_msk::model::Model;

/// Below this vertical force a plate has no centre of pressure, N: the point is held at the
/// nearest loaded sample's (the force is near zero there, so where it acts hardly matters, but
/// it must be finite and must not jump).
const LOADED_N: f64 = crate::trial::STANCE_THRESHOLD_N;

/// The trial's plate loads on `model`'s feet, and a note saying where they came from.
pub fn from_plates(
    trial: &LoadedTrial,
    model: &Model,
) -> Result<(ExternalLoads, String), EvalError> {
    let mapping = Mapping::default_for(model)?;
    let p = &trial.plates;
    let mut forces = Vec::new();
    for (side, segment) in [(0, Segment::RightFoot), (1, Segment::LeftFoot)] {
        let body = mapping
            .targets
            .iter()
            .find(|t| t.segment == segment)
            .map(|t| t.body)
            .ok_or_else(|| EvalError::NoFootBody {
                model: model.name.clone(),
                side: ["right", "left"][side],
            })?;
        let points = held_points(&p.f[side], &p.p[side]);
        let spline = |values: Vec<f64>, what: &str| {
            CubicSpline::natural(p.t.clone(), values).map_err(|source| EvalError::PlateLoads {
                trial: trial.path.clone(),
                what: format!("{} foot {what}", ["right", "left"][side]),
                source,
            })
        };
        let axes = |v: &[Vector3<f64>], what: &str| -> Result<[CubicSpline; 3], EvalError> {
            Ok([
                spline(v.iter().map(|x| x.x).collect(), what)?,
                spline(v.iter().map(|x| x.y).collect(), what)?,
                spline(v.iter().map(|x| x.z).collect(), what)?,
            ])
        };
        let torque: Vec<Vector3<f64>> = p.ty[side]
            .iter()
            .map(|&t| Vector3::new(0.0, t, 0.0))
            .collect();
        forces.push(ExternalForce {
            name: format!("{}_foot_plates", ["right", "left"][side]),
            body,
            force_in: 0,
            point_in: 0,
            force: axes(&p.f[side], "force")?,
            point: Some(axes(&points, "centre of pressure")?),
            torque: Some(axes(&torque, "free moment")?),
        });
    }
    // The splines above refuse an empty series, so the plates have a first and last time.
    let time_range = (
        p.t.first().copied().unwrap_or(0.0),
        p.t.last().copied().unwrap_or(0.0),
    );
    let bodies: Vec<&str> = forces
        .iter()
        .map(|f| model.bodies[f.body].name.as_str())
        .collect();
    let note = format!(
        "the reference's measured loads: the plates as given to the feet, applied to {} in ground{}",
        bodies.join(" and "),
        match trial.left_out.len() {
            0 => String::new(),
            n => format!(
                "; {n} loaded stretch(es) left out of the comparison still load the foot nearest their centre of pressure, where one is near"
            ),
        }
    );
    Ok((ExternalLoads { forces, time_range }, note))
}

/// The centres of pressure with each unloaded sample's taken from the nearest loaded one (the
/// origin where the foot is never loaded).
fn held_points(force: &[Vector3<f64>], cop: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let loaded: Vec<usize> = (0..force.len())
        .filter(|&i| force[i].y > LOADED_N && cop[i].iter().all(|c| c.is_finite()))
        .collect();
    if loaded.is_empty() {
        return vec![Vector3::zeros(); force.len()];
    }
    let mut out = Vec::with_capacity(force.len());
    let mut next = 0usize;
    for i in 0..force.len() {
        while next + 1 < loaded.len() && loaded[next] < i {
            next += 1;
        }
        // `loaded[next]` is the first loaded sample at or after i (or the last one).
        let after = loaded[next];
        let nearest = if after >= i && next > 0 && i - loaded[next - 1] < after - i {
            loaded[next - 1]
        } else {
            after
        };
        out.push(cop[nearest]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unloaded_samples_take_the_nearest_loaded_centre_of_pressure() {
        let f = |y: f64| Vector3::new(0.0, y, 0.0);
        let c = |x: f64| Vector3::new(x, 0.0, 0.0);
        let force = [f(0.0), f(500.0), f(0.0), f(0.0), f(0.0), f(600.0), f(0.0)];
        let cop = [c(9.0), c(1.0), c(9.0), c(9.0), c(9.0), c(2.0), c(f64::NAN)];
        let held = held_points(&force, &cop);
        let x: Vec<f64> = held.iter().map(|p| p.x).collect();
        // Sample 3 lies as near the one as the other: the later is taken.
        assert_eq!(x, vec![1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0]);
        let none = held_points(&[f(0.0); 3], &[c(f64::NAN); 3]);
        assert!(none.iter().all(|p| *p == Vector3::zeros()));
    }
}
