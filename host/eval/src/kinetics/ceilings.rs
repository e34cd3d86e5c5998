//! The ceilings the IMU-driven motion sets for any ground reaction prediction: the motion run
//! with the measured forces, once with the optical pelvis translation (as the plates' frame is
//! the lab's) and once with its own, the plates' loads carried by its feet.

use super::evaluation::Evaluation;
use super::sampling::interp_scalar;
use stride_host::kinetics::{measured, measured_carried, Kinetics};
use stride_msk::analyze::Motion;

/// The two ceiling runs; a run that cannot be made (the model's root does not translate along
/// ground's axes, too few frames in the optical IK's time, or its kinetics failing) is None.
pub(crate) struct CeilingRuns {
    /// The IMU-driven model with the optical pelvis translation (and the coordinates
    /// `--ceiling-optical` names) and the measured forces, over the optical IK's time.
    pub optical_translation: Option<Kinetics>,
    /// The IMU-driven motion with its own pelvis translation and the plates' loads carried by
    /// its feet from the optical motion ([`measured_carried`]).
    pub carried: Option<Kinetics>,
}

impl Evaluation<'_> {
    /// The [`CeilingRuns`], `swap` the model coordinates also taken from the optical IK.
    pub(crate) fn ceiling_runs(&self, swap: &[usize]) -> CeilingRuns {
        CeilingRuns {
            optical_translation: self.optical_translation_run(swap),
            carried: self.carried_run(),
        }
    }

    fn optical_translation_run(&self, swap: &[usize]) -> Option<Kinetics> {
        let (model, loads, opts) = (&self.setup.model, &self.setup.loads, self.opts);
        let (imc, omc_motion) = (&self.imc.kinematics, &self.reference.motion);
        match stride_msk::model::root_translation_axes(model) {
            Some(axes) if !omc_motion.times.is_empty() => {
                let mut m = Motion {
                    times: Vec::new(),
                    q: Vec::new(),
                    u: Vec::new(),
                    a: Vec::new(),
                };
                let (t0, t1) = (
                    omc_motion.times[0],
                    omc_motion.times[omc_motion.times.len() - 1],
                );
                for (k, &t) in imc.motion.times.iter().enumerate() {
                    if t < t0 || t > t1 {
                        continue;
                    }
                    let (mut q, mut u, mut a) = (
                        imc.motion.q[k].clone(),
                        imc.motion.u[k].clone(),
                        imc.motion.a[k].clone(),
                    );
                    for c in axes.iter().flatten().copied().chain(swap.iter().copied()) {
                        q[c] = interp_scalar(&omc_motion.times, &omc_motion.q, c, t);
                        u[c] = interp_scalar(&omc_motion.times, &omc_motion.u, c, t);
                        a[c] = interp_scalar(&omc_motion.times, &omc_motion.a, c, t);
                    }
                    m.times.push(t);
                    m.q.push(q);
                    m.u.push(u);
                    m.a.push(a);
                }
                let mut quiet = Vec::new();
                (m.times.len() >= 2)
                    .then(|| measured(model, &m, loads, 1000.0, opts, &mut quiet).ok())
                    .flatten()
            }
            _ => None,
        }
    }

    /// The same with the IMU-driven motion's own pelvis translation and the plates' loads
    /// carried by the feet from the optical motion: the motion's effect on the joint reactions
    /// given the right ground reaction on the model's own feet (as a prediction has it).
    fn carried_run(&self) -> Option<Kinetics> {
        let (model, loads, opts) = (&self.setup.model, &self.setup.loads, self.opts);
        let (imc, omc_motion) = (&self.imc.kinematics, &self.reference.motion);
        let (t0, t1) = (
            omc_motion.times.first().copied().unwrap_or(f64::INFINITY),
            omc_motion
                .times
                .last()
                .copied()
                .unwrap_or(f64::NEG_INFINITY),
        );
        let keep: Vec<usize> = (0..imc.motion.times.len())
            .filter(|&k| imc.motion.times[k] >= t0 && imc.motion.times[k] <= t1)
            .collect();
        let m = Motion {
            times: keep.iter().map(|&k| imc.motion.times[k]).collect(),
            q: keep.iter().map(|&k| imc.motion.q[k].clone()).collect(),
            u: keep.iter().map(|&k| imc.motion.u[k].clone()).collect(),
            a: keep.iter().map(|&k| imc.motion.a[k].clone()).collect(),
        };
        let mut quiet = Vec::new();
        (m.times.len() >= 2)
            .then(|| {
                measured_carried(model, &m, loads, Some(omc_motion), 1000.0, opts, &mut quiet).ok()
            })
            .flatten()
    }
}
