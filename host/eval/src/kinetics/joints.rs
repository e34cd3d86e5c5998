//! JRF&M: each joint's reaction force and net moment of a run against the reference run's
//! (OMC-MGRF), over the stances of the joint's side.

use super::evaluation::Evaluation;
use super::seed::{joint_order, seed, JOINTS};
use crate::grf::component::Component;
use stride_host::kinetics::Kinetics;
use stride_lab::metrics::{agreement, resample, Agreement};

impl Evaluation<'_> {
    /// The prediction's joint reaction forces (%BW) and net moments (%BW·BH) against the
    /// reference run's, over the stances of each joint's side, in the seed's table order.
    pub(crate) fn joint_components(&self) -> Vec<Component> {
        let (predicted, reference) = (&self.imc.predicted, &self.reference.kinetics);
        let (bw, bwbh) = (self.bw, self.bwbh);
        let mut joint_components = Vec::new();
        for (joint, fnames, mnames) in JOINTS {
            let mut curves: Vec<Vec<(Vec<f64>, Vec<f64>)>> = vec![Vec::new(); 6];
            for &(side, t0, t1) in &self.stance {
                let Some((jp, jr)) = joint_pair(predicted, reference, joint, side) else {
                    continue;
                };
                let series = |k: &Kinetics, j: usize, c: usize| -> Vec<f64> {
                    k.reactions
                        .iter()
                        .map(|r| {
                            if c < 3 {
                                r[j].force[c] / bw * 100.0
                            } else {
                                r[j].moment[c - 3] / bwbh * 100.0
                            }
                        })
                        .collect()
                };
                for (c, curve) in curves.iter_mut().enumerate() {
                    let m = series(reference, jr, c);
                    let p = series(predicted, jp, c);
                    curve.push((
                        resample(&reference.times, &m, t0, t1, 101),
                        resample(&predicted.times, &p, t0, t1, 101),
                    ));
                }
            }
            for (c, curve) in curves.into_iter().enumerate() {
                let name = if c < 3 { fnames[c] } else { mnames[c - 3] };
                joint_components.push(Component {
                    name,
                    unit: if c < 3 { "%BW" } else { "%BW·BH" },
                    agreement: agreement(&curve),
                    curves: curve,
                    seed: seed(name),
                });
            }
        }
        let order = joint_order();
        joint_components.sort_by_key(|c| order.iter().position(|n| *n == c.name));
        joint_components
    }

    /// Each joint's proximodistal force of a run (a ceiling, OMC-PGRF) against OMC-MGRF over
    /// the stances; joints either run lacks are left out.
    pub(crate) fn pd_agreements(&self, ck: &Kinetics) -> Vec<(&'static str, Agreement)> {
        let (reference, bw) = (&self.reference.kinetics, self.bw);
        let mut out = Vec::new();
        for (joint, fnames, _) in JOINTS {
            let mut curve = Vec::new();
            for &(side, t0, t1) in &self.stance {
                let Some((jc, jr)) = joint_pair(ck, reference, joint, side) else {
                    continue;
                };
                let pd = |k: &Kinetics, j: usize| -> Vec<f64> {
                    let v: Vec<f64> = k
                        .reactions
                        .iter()
                        .map(|r| r[j].force[1] / bw * 100.0)
                        .collect();
                    resample(&k.times, &v, t0, t1, 101)
                };
                curve.push((pd(reference, jr), pd(ck, jc)));
            }
            if !curve.is_empty() {
                out.push((fnames[1], agreement(&curve)));
            }
        }
        out
    }
}

/// Joint `joint` on `side` (0 right) in both runs: its index in each.
pub(crate) fn joint_pair(
    a: &Kinetics,
    b: &Kinetics,
    joint: &str,
    side: usize,
) -> Option<(usize, usize)> {
    let name = format!("{joint}_{}", if side == 0 { "r" } else { "l" });
    let find = |k: &Kinetics| k.joints.iter().position(|n| *n == name);
    Some((find(a)?, find(b)?))
}
