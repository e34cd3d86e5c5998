//! OMC-PGRF: the contact model on the optical IK's motion (the seed's) against OMC-MGRF, with
//! contact speeds against the floor the stance feet show, and once more with the reference
//! run's pelvis residuals applied as known loads. What the prediction loses on exact
//! kinematics, apart from what the IMU-driven motion loses.

use super::cop::{cop_along_foot, foot_lines, CopAlongFoot};
use super::evaluation::Evaluation;
use super::sampling::nearest;
use crate::grf::component::TABLE_ORDER;
use nalgebra::Vector3;
use stride_host::kinetics::{predict, predict_with_known, Kinetics};
use stride_lab::metrics::Agreement;
use stride_msk::external::ExternalLoads;
use stride_msk::kinematics::body_poses;
use stride_msk::model::Model;

/// The contact model's prediction on the optical motion against OMC-MGRF, as
/// [`super::KineticsReport`] gives it.
pub(crate) struct OpticalPrediction {
    /// The six ground reaction components over stance, then each joint's proximodistal force;
    /// empty where the prediction failed.
    pub predicted: Vec<(&'static str, Agreement)>,
    /// The same with the reference run's pelvis residuals as known loads.
    pub consistent: Vec<(&'static str, Agreement)>,
    /// The floor velocity the contact speeds were taken against, m/s in ground.
    pub floor_velocity: Vector3<f64>,
    /// The centre of pressure along the optical motion's feet against the plates on them.
    pub cop_along: Option<CopAlongFoot>,
}

impl Evaluation<'_> {
    /// The [`OpticalPrediction`]; a prediction that fails is said in `warnings`.
    pub(crate) fn optical_prediction(&self, warnings: &mut Vec<String>) -> OpticalPrediction {
        let (model, loads, opts) = (&self.setup.model, &self.setup.loads, self.opts);
        let (omc_motion, reference) = (&self.reference.motion, &self.reference.kinetics);
        let mass = self.trial.spec.subject.mass_kg;
        let mut quiet = Vec::new();
        // The optical motion is in the lab: on a treadmill its stance feet ride the belt, and
        // the seed's speed threshold means slip on the surface the foot stands on.
        let mut optical_opts = opts.clone();
        if let Some((v, _)) = floor_velocity_from_stances(
            model,
            opts.ankle_height,
            &omc_motion.times,
            &omc_motion.q,
            &self.stance,
        ) {
            optical_opts.contact.floor_velocity = v;
        }
        let floor_velocity = optical_opts.contact.floor_velocity;
        let agreements = |k: &Kinetics| {
            let mut out: Vec<(&'static str, Agreement)> = self
                .ground_components(k, &self.omc_pelvis)
                .into_iter()
                .map(|c| (c.name, c.agreement))
                .collect();
            out.sort_by_key(|(n, _)| TABLE_ORDER.iter().position(|t| t == n));
            out.extend(self.pd_agreements(k));
            out
        };
        let plain = match predict(model, omc_motion, mass, &optical_opts, &mut quiet) {
            Ok(k) => {
                // Against the plates on the optical motion's own feet (the reference run).
                let along =
                    foot_lines(model, opts.ankle_height, omc_motion, &k.times).and_then(|lines| {
                        cop_along_foot(&k.times, &k.feet, &lines, &reference.times, &reference.feet)
                    });
                (agreements(&k), along)
            }
            Err(e) => {
                warnings.push(format!("the prediction on the optical motion failed: {e}"));
                (Vec::new(), None)
            }
        };
        let known = residuals_as_known(model, reference, &omc_motion.times, loads);
        let consistent = match predict_with_known(
            model,
            omc_motion,
            mass,
            &optical_opts,
            &known,
            &mut quiet,
        ) {
            Ok(k) => agreements(&k),
            Err(e) => {
                warnings.push(format!(
                    "the prediction on the optical motion with the reference's residuals failed: {e}"
                ));
                Vec::new()
            }
        };
        OpticalPrediction {
            predicted: plain.0,
            consistent,
            floor_velocity,
            cop_along: plain.1,
        }
    }
}

/// The floor's velocity as the optical stance feet show it: the mean horizontal velocity of
/// each foot's calcaneus over the middle 40 % of its plate stances (foot flat), m/s in ground,
/// with the number of frames averaged. A treadmill's belt shows as about −1 m/s along X; a lab
/// floor as a few cm/s. `ankle_height` as [`stride_host::kinetics::KineticsOptions::ankle_height`]. None without a
/// model foot or a frame in any stance.
pub fn floor_velocity_from_stances(
    model: &Model,
    ankle_height: f64,
    times: &[f64],
    q: &[Vec<f64>],
    stance: &[(usize, f64, f64)],
) -> Option<(Vector3<f64>, usize)> {
    let feet = stride_host::kinetics::contact::foot_geometry(model, ankle_height).ok()?;
    let mut poses = Vec::new();
    let mut at = |k: usize, body: usize| {
        body_poses(model, &q[k], &mut poses);
        poses[body].trans
    };
    let (mut sum, mut n) = (Vector3::zeros(), 0usize);
    for &(side, t0, t1) in stance {
        let (a, b) = (t0 + 0.3 * (t1 - t0), t0 + 0.7 * (t1 - t0));
        let body = feet[side].calcn;
        for k in 1..times.len() {
            if times[k - 1] < a || times[k] > b {
                continue;
            }
            let dt = times[k] - times[k - 1];
            if dt <= 0.0 {
                continue;
            }
            let v = (at(k, body) - at(k - 1, body)) / dt;
            sum += Vector3::new(v.x, 0.0, v.z);
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64, n))
}

/// A run's pelvis residuals as known generalised forces for [`predict_with_known`], per frame
/// of `times` (the run's nearest frame) and per model coordinate; none where the external
/// loads have no data, since there the residuals carry the whole body rather than a mismatch.
fn residuals_as_known(
    model: &Model,
    run: &Kinetics,
    times: &[f64],
    loads: &ExternalLoads,
) -> Vec<Vec<f64>> {
    if run.times.is_empty() {
        return Vec::new();
    }
    times
        .iter()
        .map(|&t| {
            let mut g = vec![0.0; model.coordinates.len()];
            if loads.covers(t) {
                let row = &run.residuals[nearest(&run.times, t)];
                for (&c, &r) in run.residual_coordinates.iter().zip(row) {
                    g[c] += r;
                }
            }
            g
        })
        .collect()
}
