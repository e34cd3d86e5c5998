//! Each joint's proximodistal reaction force taken apart: by source (inertia, ground,
//! muscles), by phase of the stance, and what each phase costs its agreement.

use super::evaluation::Evaluation;
use super::joints::joint_pair;
use super::seed::JOINTS;
use stride_host::kinetics::Kinetics;
use stride_lab::metrics::{agreement, resample};

/// A joint's proximodistal reaction force (IMC-PGRF against OMC-MGRF, over the stances of its
/// side) taken apart: each source's term ([`stride_host::kinetics::reaction::ForceSources`]: the
/// subtree's inertia and weight, the ground reaction, the muscles) compared on its own, and the
/// total's RMSD in double and in single support (double: the plates see the other foot loaded
/// over 20 N). Tells whether a joint force's error comes from the predicted ground reaction,
/// the recruited muscles or the motion, and in which phase.
#[derive(Clone, Debug)]
pub struct PdBreakdown {
    pub joint: &'static str,
    /// (source, agreement in %BW): inertia, ground, muscles.
    pub sources: [(&'static str, stride_lab::metrics::Agreement); 3],
    /// RMSD of the total, %BW, over the double-support and the single-support samples.
    pub rmsd_double: f64,
    pub rmsd_single: f64,
    /// The total's agreement with the reference (OMC-MGRF) put in place of the prediction over
    /// one phase at a time ([`PHASES`]): how much of the joint's ρ each phase costs, measured
    /// rather than read off the curves.
    pub with_reference: [(&'static str, stride_lab::metrics::Agreement); 3],
}

/// The phases of [`PdBreakdown::with_reference`]: initial double support (the other foot over
/// 20 N on the plates in the first half of stance, the leading foot's hand-over), terminal
/// double support (the same in the second half, the trailing foot's), single support.
pub const PHASES: [&str; 3] = [
    "initial double support",
    "terminal double support",
    "single support",
];

/// Each stance's phase ([`PHASES`] index) per sample, from the other foot's vertical force on
/// the plates resampled onto the stance (`other`, N).
pub fn stance_phases(other: &[f64]) -> Vec<usize> {
    let n = other.len();
    other
        .iter()
        .enumerate()
        .map(|(i, &f)| match (f > 20.0, 2 * i < n) {
            (true, true) => 0,
            (true, false) => 1,
            (false, _) => 2,
        })
        .collect()
}

/// The agreement of `curves` (per stance: measured, predicted) with the prediction replaced by
/// the measured curve wherever `phases` (per stance, per sample) equals `phase`.
pub fn with_reference_over(
    curves: &[(Vec<f64>, Vec<f64>)],
    phases: &[Vec<usize>],
    phase: usize,
) -> stride_lab::metrics::Agreement {
    let swapped: Vec<(Vec<f64>, Vec<f64>)> = curves
        .iter()
        .zip(phases)
        .map(|((m, p), ph)| {
            let q = m
                .iter()
                .zip(p)
                .zip(ph)
                .map(|((m, p), &k)| if k == phase { *m } else { *p })
                .collect();
            (m.clone(), q)
        })
        .collect();
    agreement(&swapped)
}

impl Evaluation<'_> {
    /// Each joint's [`PdBreakdown`] over the stances of its side; joints either run lacks are
    /// left out.
    pub(crate) fn pd_breakdown(&self) -> Vec<PdBreakdown> {
        let (predicted, reference) = (&self.imc.predicted, &self.reference.kinetics);
        let (forces, bw) = (&self.trial.plates, self.bw);
        let mut pd_breakdown = Vec::new();
        for (joint, _, _) in JOINTS {
            let mut terms: [Vec<(Vec<f64>, Vec<f64>)>; 3] = Default::default();
            let (mut sq_double, mut n_double, mut sq_single, mut n_single) =
                (0.0, 0usize, 0.0, 0usize);
            let (mut totals, mut phases) = (Vec::new(), Vec::new());
            for &(side, t0, t1) in &self.stance {
                let Some((jp, jr)) = joint_pair(predicted, reference, joint, side) else {
                    continue;
                };
                let term = |k: &Kinetics, j: usize, which: Option<usize>| -> Vec<f64> {
                    let v: Vec<f64> = k
                        .reactions
                        .iter()
                        .map(|r| {
                            let s = r[j].sources;
                            let x = match which {
                                Some(0) => s.inertia[1],
                                Some(1) => s.ground[1],
                                Some(_) => s.muscles[1],
                                None => r[j].force[1],
                            };
                            x / bw * 100.0
                        })
                        .collect();
                    resample(&k.times, &v, t0, t1, 101)
                };
                for (w, t) in terms.iter_mut().enumerate() {
                    t.push((term(reference, jr, Some(w)), term(predicted, jp, Some(w))));
                }
                let (m, p) = (term(reference, jr, None), term(predicted, jp, None));
                let other: Vec<f64> = forces.f[1 - side].iter().map(|v| v.y).collect();
                let other = resample(&forces.t, &other, t0, t1, 101);
                phases.push(stance_phases(&other));
                totals.push((m.clone(), p.clone()));
                for i in 0..101 {
                    let e2 = (p[i] - m[i]).powi(2);
                    if other[i] > 20.0 {
                        sq_double += e2;
                        n_double += 1;
                    } else {
                        sq_single += e2;
                        n_single += 1;
                    }
                }
            }
            if terms[0].is_empty() {
                continue;
            }
            let rms = |sq: f64, n: usize| {
                if n == 0 {
                    f64::NAN
                } else {
                    (sq / n as f64).sqrt()
                }
            };
            let [a, b, c] = terms;
            pd_breakdown.push(PdBreakdown {
                joint,
                sources: [
                    ("inertia", agreement(&a)),
                    ("ground", agreement(&b)),
                    ("muscles", agreement(&c)),
                ],
                rmsd_double: rms(sq_double, n_double),
                rmsd_single: rms(sq_single, n_single),
                with_reference: [0, 1, 2]
                    .map(|k| (PHASES[k], with_reference_over(&totals, &phases, k))),
            });
        }
        pd_breakdown
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_phase_is_charged_with_its_own_error() {
        // The other foot loaded over the first and last 20 samples of 101.
        let other: Vec<f64> = (0..101)
            .map(|i| if !(20..=80).contains(&i) { 300.0 } else { 0.0 })
            .collect();
        let ph = stance_phases(&other);
        assert_eq!(
            (ph[0], ph[19], ph[20], ph[80], ph[81], ph[100]),
            (0, 0, 2, 2, 1, 1)
        );
        // Light at the other foot's threshold counts as single support.
        assert_eq!(stance_phases(&[20.0, 21.0]), vec![2, 1]);
        // A prediction off only in terminal double support: the reference there makes it exact,
        // anywhere else changes nothing.
        let m: Vec<f64> = (0..101).map(|i| (i as f64 * 0.06).sin() * 100.0).collect();
        let p: Vec<f64> = m
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if i > 80 {
                    v + 5.0 * (i - 80) as f64
                } else {
                    *v
                }
            })
            .collect();
        let curves = vec![(m.clone(), p.clone()), (m.clone(), p.clone())];
        let phases = vec![ph.clone(), ph.clone()];
        let base = agreement(&curves);
        assert!(base.rho < 0.999 && base.rmsd > 10.0, "{base:?}");
        let terminal = with_reference_over(&curves, &phases, 1);
        // Fisher averaging clamps a perfect ρ just under 1.
        assert!(
            terminal.rho > 0.9999 && terminal.rmsd < 1e-12,
            "{terminal:?}"
        );
        for k in [0, 2] {
            let other = with_reference_over(&curves, &phases, k);
            assert!((other.rho - base.rho).abs() < 1e-12, "{k}: {other:?}");
        }
    }
}
