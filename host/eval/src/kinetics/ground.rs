//! GRF&M: a run's contact actuators against the plates over every stance, the moments about
//! the floor point below each run's own pelvis origin.

use super::evaluation::Evaluation;
use super::sampling::interp;
use super::seed::seed;
use crate::grf::component::Component;
use crate::grf::stances::{percent_bw, plate_stance, push_stance_curves, GROUND_COMPONENTS};
use nalgebra::Vector3;
use stride_host::kinetics::Kinetics;
use stride_msk::kinematics::body_poses;
use stride_msk::model::Model;

impl Evaluation<'_> {
    /// The six ground reaction components (`grf_*` in %BW, `grm_*` in %BW·BH about the
    /// pelvis' ground projection) of a prediction against the plates over every stance, with
    /// the seed's figures. The plates' moments are taken about the optical motion's pelvis
    /// origin; `pelvis` is the prediction's, one per frame.
    pub(crate) fn ground_components(
        &self,
        predicted: &Kinetics,
        pelvis: &[Vector3<f64>],
    ) -> Vec<Component> {
        let (forces, stance, bw, bwbh) = (&self.trial.plates, &self.stance, self.bw, self.bwbh);
        let (reference_times, reference_pelvis) = (&self.reference.motion.times, &self.omc_pelvis);
        let mut curves: Vec<Vec<(Vec<f64>, Vec<f64>)>> = vec![Vec::new(); 6];
        let normalised = |f: Vector3<f64>, m: Vector3<f64>| percent_bw(f, m, bw, bwbh);
        for &(side, t0, t1) in stance {
            let (tm, meas) = plate_stance(
                forces,
                (side, t0, t1),
                |t| interp(reference_times, reference_pelvis, t),
                bw,
                bwbh,
            );
            let mut pred: Vec<Vec<f64>> = vec![Vec::new(); 6];
            let mut tp = Vec::new();
            for (k, &t) in predicted.times.iter().enumerate() {
                if t < t0 - 0.02 || t > t1 + 0.02 {
                    continue;
                }
                let foot = predicted.feet[k][side];
                let pel = pelvis[k];
                let m = if foot.cop.x.is_finite() {
                    (foot.cop - Vector3::new(pel.x, 0.0, pel.z)).cross(&foot.force)
                        + Vector3::new(0.0, foot.free_moment, 0.0)
                } else {
                    Vector3::zeros()
                };
                for (s, v) in pred.iter_mut().zip(normalised(foot.force, m)) {
                    s.push(v);
                }
                tp.push(t);
            }
            push_stance_curves(&mut curves, (&tm, &meas), (&tp, &pred), (t0, t1));
        }
        GROUND_COMPONENTS
            .iter()
            .zip(curves)
            .map(|(name, c)| Component::ground_reaction(name, c, seed(name)))
            .collect()
    }
}

/// Pelvis origin per frame of a run.
pub(crate) fn pelvis_origins(model: &Model, q: &[Vec<f64>]) -> Vec<Vector3<f64>> {
    let root = model
        .joints
        .iter()
        .find(|j| j.parent_body == 0)
        .map_or(1, |j| j.child_body);
    let mut poses = Vec::new();
    q.iter()
        .map(|qq| {
            body_poses(model, qq, &mut poses);
            poses[root].trans
        })
        .collect()
}
