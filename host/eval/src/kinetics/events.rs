//! Gait events: heel strike and toe off from the predicted force and from the IMU-driven
//! motion's foot kinematics, against the plates'.

use super::evaluation::Evaluation;
use crate::EvalError;
use nalgebra::Vector3;
use stride_lab::gait::{event_bias, event_timing, stances_from_force, stances_from_kinematics};
use stride_msk::kinematics::body_poses;

/// One source's gait events against the plates' (20 N), ms: mean |Δ| and mean Δ (source −
/// plates; a negative heel strike is early) of heel strike and toe off, over the stances matched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventTiming {
    pub source: &'static str,
    pub heel_strike_ms: f64,
    pub toe_off_ms: f64,
    pub heel_strike_bias_ms: f64,
    pub toe_off_bias_ms: f64,
    pub stances: usize,
}

impl Evaluation<'_> {
    /// The events of the predicted force and of the foot kinematics against the plates' (all
    /// at 20 N); an error when the model has no feet.
    pub(crate) fn gait_events(&self) -> Result<Vec<EventTiming>, EvalError> {
        let (model, opts) = (&self.setup.model, self.opts);
        let (imc, predicted, forces) = (
            &self.imc.kinematics,
            &self.imc.predicted,
            &self.trial.plates,
        );
        let mut events = Vec::new();
        let feet = stride_host::kinetics::contact::foot_geometry(model, opts.ankle_height)
            .map_err(EvalError::FootGeometry)?;
        let pts =
            stride_host::kinetics::translation::model_sole_points(model, &feet, opts.contact.depth);
        let mut poses = Vec::new();
        // Every sole point's position per frame; per foot the lowest point and its own speed.
        let world: Vec<Vec<Vector3<f64>>> = imc
            .motion
            .q
            .iter()
            .map(|q| {
                body_poses(model, q, &mut poses);
                pts.iter()
                    .map(|p| poses[p.body].apply(&p.location))
                    .collect()
            })
            .collect();
        let t = &imc.motion.times;
        let nfr = world.len();
        let lowest: Vec<[(f64, f64); 2]> = (0..nfr)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(nfr - 1));
                let dt = (t[b] - t[a]).max(1e-9);
                [0, 1].map(|foot| {
                    let k = (0..pts.len())
                        .filter(|&k| pts[k].foot == foot)
                        .min_by(|&x, &y| world[i][x].y.total_cmp(&world[i][y].y))
                        .unwrap_or(0);
                    (world[i][k].y, (world[b][k] - world[a][k]).norm() / dt)
                })
            })
            .collect();
        let (mut by_force, mut by_kin, mut plates) = (Vec::new(), Vec::new(), Vec::new());
        for side in 0..2 {
            let fy: Vec<f64> = forces.f[side].iter().map(|v| v.y).collect();
            plates.extend(stances_from_force(&forces.t, &fy, 20.0));
            let py: Vec<f64> = predicted.feet.iter().map(|f| f[side].force.y).collect();
            by_force.extend(stances_from_force(&predicted.times, &py, 20.0));
            let h: Vec<f64> = lowest.iter().map(|l| l[side].0).collect();
            let v: Vec<f64> = lowest.iter().map(|l| l[side].1).collect();
            // Stricter than the contact actuators' activation (which must catch the foot before
            // it lands): a foot is down when its lowest point is within 2 cm of the floor and
            // slower than 0.5 m/s.
            by_kin.extend(stances_from_kinematics(t, &h, &v, 0.02, 0.5));
        }
        for (name, pred) in [("predicted force", by_force), ("foot kinematics", by_kin)] {
            let (hs, to, n) = event_timing(&plates, &pred);
            let (hs_bias, to_bias, _) = event_bias(&plates, &pred);
            events.push(EventTiming {
                source: name,
                heel_strike_ms: hs * 1e3,
                toe_off_ms: to * 1e3,
                heel_strike_bias_ms: hs_bias * 1e3,
                toe_off_bias_ms: to_bias * 1e3,
                stances: n,
            });
        }
        Ok(events)
    }
}
