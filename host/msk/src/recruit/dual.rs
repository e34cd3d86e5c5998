//! Muscle recruitment by Newton's method on the dual ([`DualRecruiter`]), for problems of few
//! equilibrium rows: no conic solver, warm-started from the previous frame.

use super::problem::{row_scales, Layout};

/// Muscle recruitment by Newton's method on the dual, for problems of few equilibrium rows.
///
/// The criterion `Σ wᵢ |aᵢ|^p` is separable and the constraints are `A a = τ` and boxes, so for
/// multipliers λ each activation minimises `wᵢ|aᵢ|^p − sᵢ aᵢ` (with `s = Aᵀλ`) alone:
/// `aᵢ(s) = clip(sign(s)(|s|/(p wᵢ))^{1/(p−1)}, lbᵢ, ubᵢ)`. The dual function
/// `g(λ) = Σ (wᵢ|aᵢ|^p − sᵢaᵢ) + λᵀτ` is concave with gradient `τ − A a(λ)` and (where smooth)
/// Hessian `−A D Aᵀ`, `D = diag(∂a/∂s)`; damped Newton steps with a backtracking line search
/// climb it. At its maximum `A a = τ`: the primal optimum, the same as the conic program's (strictly
/// convex criterion, so unique). Each iteration costs one `rows × rows` Cholesky factorisation;
/// warm-started from the previous frame's λ, a few iterations suffice. An infeasible frame
/// (no activations within bounds balance it) shows as no convergence.
#[derive(Clone, Debug)]
pub struct DualRecruiter {
    layout: Layout,
    /// Warm start: the last frame's multipliers (row-scaled problem).
    lambda: Vec<f64>,
    pub max_iterations: u32,
    /// Largest row residual accepted, relative to each row's largest coefficient.
    pub tolerance: f64,
    /// Per actuator `(μ, a₀)`: a term `μ (a − a₀)²` added to its criterion (a previous frame's
    /// activation, for continuity); empty or `μ = 0`: none. Closed forms exist for the
    /// exponents 2 and 3, which are the ones a layout takes. The conic [`Recruiter`] has no such
    /// term: frames that fall back to it are solved without it.
    pub prior: Vec<(f64, f64)>,
}

/// Outcome of [`DualRecruiter::solve`].
#[derive(Clone, Debug)]
pub struct DualSolution {
    pub activations: Vec<f64>,
    pub iterations: u32,
    pub converged: bool,
    /// Largest scaled row residual at the end.
    pub residual: f64,
}

impl DualRecruiter {
    pub fn new(layout: Layout) -> Self {
        let n = layout.n_rows;
        Self {
            layout,
            lambda: vec![0.0; n],
            max_iterations: 60,
            tolerance: 1e-8,
            prior: Vec::new(),
        }
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Solves one frame (`coeff[i][k]`: actuator i's generalised force per unit activation on
    /// its k-th row; `tau`: the rows' required generalised forces).
    pub fn solve(&mut self, coeff: &[Vec<f64>], tau: &[f64]) -> DualSolution {
        let layout = &self.layout;
        let n = layout.n_rows;
        let acts = &layout.actuators;
        let p_of: Vec<f64> = acts
            .iter()
            .map(|a| a.exponent_in(layout.exponent) as f64)
            .collect();
        // Row scaling by the largest coefficient.
        let mut scale = vec![0.0f64; n];
        row_scales(acts.iter().map(|a| a.coords.as_slice()), coeff, &mut scale);
        let b: Vec<f64> = (0..n).map(|r| tau[r] * scale[r]).collect();
        let prior = &self.prior;
        let activation = |i: usize, s: f64| -> (f64, f64) {
            let a = &acts[i];
            let p = p_of[i];
            let w = a.weight.max(1e-12);
            if let Some(&(mu, a0)) = prior.get(i).filter(|(mu, _)| *mu > 0.0) {
                // Stationarity of w|a|^p + μ(a − a₀)² − s a: p w |a|^{p−1} sgn a + 2μ a = S,
                // S = s + 2μ a₀; closed form for p = 2 and 3.
                let big_s = s + 2.0 * mu * a0;
                let raw = if p == 2.0 {
                    big_s / (2.0 * w + 2.0 * mu)
                } else {
                    let sg = if big_s >= 0.0 { 1.0 } else { -1.0 };
                    sg * (-2.0 * mu + (4.0 * mu * mu + 12.0 * w * big_s.abs()).sqrt()) / (6.0 * w)
                };
                return if raw <= a.lower {
                    (a.lower, 0.0)
                } else if raw >= a.upper {
                    (a.upper, 0.0)
                } else {
                    let curv = if p == 2.0 {
                        2.0 * w
                    } else {
                        6.0 * w * raw.abs()
                    };
                    (raw, 1.0 / (curv + 2.0 * mu))
                };
            }
            let mag = (s.abs() / (p * w)).powf(1.0 / (p - 1.0));
            let raw = if s >= 0.0 { mag } else { -mag };
            if raw <= a.lower {
                (a.lower, 0.0)
            } else if raw >= a.upper {
                (a.upper, 0.0)
            } else {
                // ∂a/∂s = a / ((p − 1) s), capped where s → 0 (p > 2).
                let d = if s.abs() > 1e-300 {
                    (raw / ((p - 1.0) * s)).min(1e8)
                } else {
                    1e8
                };
                (raw, d)
            }
        };
        let na = acts.len();
        let mut a = vec![0.0; na];
        let mut d = vec![0.0; na];
        let eval = |lambda: &[f64], a: &mut [f64], d: &mut [f64]| -> (f64, Vec<f64>) {
            let mut g: f64 = lambda.iter().zip(&b).map(|(l, b)| l * b).sum();
            let mut r = b.clone();
            for i in 0..na {
                let c = &coeff[i];
                let s: f64 = acts[i]
                    .coords
                    .iter()
                    .enumerate()
                    .map(|(k, &row)| c[k] * scale[row] * lambda[row])
                    .sum();
                let (ai, di) = activation(i, s);
                a[i] = ai;
                d[i] = di;
                g += acts[i].weight * ai.abs().powf(p_of[i]) - s * ai;
                if let Some(&(mu, a0)) = prior.get(i) {
                    g += mu * (ai - a0) * (ai - a0);
                }
                for (k, &row) in acts[i].coords.iter().enumerate() {
                    r[row] -= c[k] * scale[row] * ai;
                }
            }
            (g, r)
        };
        let mut lambda = self.lambda.clone();
        if lambda.iter().any(|v| !v.is_finite()) {
            lambda.iter_mut().for_each(|v| *v = 0.0);
        }
        let (mut g, mut r) = eval(&lambda, &mut a, &mut d);
        let mut iterations = 0;
        let mut h = nalgebra::DMatrix::<f64>::zeros(n, n);
        let norm = |r: &[f64]| r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        while norm(&r) > self.tolerance && iterations < self.max_iterations {
            iterations += 1;
            h.fill(0.0);
            for i in 0..na {
                if d[i] == 0.0 {
                    continue;
                }
                let ci = &acts[i].coords;
                for (k1, &r1) in ci.iter().enumerate() {
                    let v1 = coeff[i][k1] * scale[r1] * d[i];
                    for (k2, &r2) in ci.iter().enumerate() {
                        h[(r1, r2)] += v1 * coeff[i][k2] * scale[r2];
                    }
                }
            }
            // Rows whose actuators are all at a bound have no curvature: a small ridge keeps the
            // step finite there (Levenberg), relative to the mean curvature.
            let trace = (0..n).map(|k| h[(k, k)]).sum::<f64>().max(1e-12);
            for k in 0..n {
                h[(k, k)] += 1e-6 * trace / n as f64;
            }
            let rv = nalgebra::DVector::from_column_slice(&r);
            let Some(step) = h.clone().cholesky().map(|c| c.solve(&rv)) else {
                break;
            };
            let slope: f64 = step.iter().zip(&r).map(|(s, r)| s * r).sum();
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..60 {
                let trial: Vec<f64> = lambda
                    .iter()
                    .zip(step.iter())
                    .map(|(l, s)| l + t * s)
                    .collect();
                let (g2, r2) = eval(&trial, &mut a, &mut d);
                if g2 >= g + 1e-4 * t * slope || (g2 - g).abs() <= 1e-15 * g.abs().max(1.0) {
                    lambda = trial;
                    g = g2;
                    r = r2;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                // Restore a/d at the current λ and stop: no ascent possible in floating point.
                let (g2, r2) = eval(&lambda, &mut a, &mut d);
                g = g2;
                r = r2;
                break;
            }
        }
        let residual = norm(&r);
        let converged = residual <= self.tolerance * 10.0;
        if converged {
            self.lambda = lambda;
        }
        let _ = g;
        DualSolution {
            activations: a,
            iterations,
            converged,
            residual,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::problem::{Actuator, ConeForm};
    use super::super::recruiter::Recruiter;
    use super::*;

    /// A seeded problem shaped like a leg with contacts: `rows` coordinates, muscles spanning
    /// one to three of them with signed moment arms, unilateral "contact" actuators on all rows,
    /// and bounded signed residuals; τ from a random feasible activation so the problem is
    /// feasible.
    fn problem(seed: u64, rows: usize) -> (Layout, Vec<Vec<f64>>, Vec<f64>) {
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64) / ((1u64 << 53) as f64)
        };
        let mut actuators = Vec::new();
        let mut coeff = Vec::new();
        for m in 0..40 {
            let first = (next() * rows as f64) as usize % rows;
            let span = 1 + (next() * 3.0) as usize;
            let coords: Vec<usize> = (first..(first + span).min(rows)).collect();
            coeff.push(coords.iter().map(|_| (next() - 0.5) * 200.0).collect());
            actuators.push(Actuator {
                name: format!("m{m}"),
                coords,
                lower: 0.01,
                upper: 1.0,
                weight: 1.0,
                exponent: None,
            });
        }
        for c in 0..20 {
            let coords: Vec<usize> = (0..rows).collect();
            // Some contacts inactive (all-zero column), as between steps.
            let on = if c % 4 == 0 { 0.0 } else { 1.0 };
            coeff.push(coords.iter().map(|_| on * (next() - 0.3) * 300.0).collect());
            actuators.push(Actuator {
                name: format!("c{c}"),
                coords,
                lower: 0.0,
                upper: 1.0,
                weight: 1.0,
                exponent: None,
            });
        }
        for r in 0..rows {
            coeff.push(vec![10.0]);
            actuators.push(Actuator {
                name: format!("residual_{r}"),
                coords: vec![r],
                lower: -1.0,
                upper: 1.0,
                weight: 1.0,
                exponent: None,
            });
        }
        let mut tau = vec![0.0; rows];
        for (a, c) in actuators.iter().zip(&coeff) {
            let x = a.lower + (a.upper.min(0.3) - a.lower) * next();
            for (k, &r) in a.coords.iter().enumerate() {
                tau[r] += c[k] * x;
            }
        }
        let layout = Layout {
            n_rows: rows,
            actuators,
            exponent: 3,
            cone: ConeForm::Soc,
        };
        (layout, coeff, tau)
    }

    #[test]
    fn dual_newton_finds_the_conic_programs_optimum() {
        for seed in 0..12 {
            let (layout, coeff, tau) = problem(seed, 8);
            let mut conic = Recruiter::new(layout.clone(), &coeff, &tau).expect("builds");
            let reference = conic.solve(&coeff, &tau).expect("solves");
            assert!(reference.ok, "seed {seed}: {}", reference.status);
            let mut dual = DualRecruiter::new(layout.clone());
            let s = dual.solve(&coeff, &tau);
            assert!(s.converged, "seed {seed}: residual {}", s.residual);
            let worst = s
                .activations
                .iter()
                .zip(&reference.activations)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            // The criterion is flat along directions the rows barely see: compare optima by
            // the criterion itself (the dual's is no worse than the interior point's, which
            // stops at a 1e-5 gap) and the activations loosely.
            let cost = |x: &[f64]| x.iter().map(|v| v.abs().powi(3)).sum::<f64>();
            let (cd, cc) = (cost(&s.activations), cost(&reference.activations));
            assert!(
                cd <= cc + 1e-5 * cc.max(1.0),
                "seed {seed}: criterion {cd} vs {cc}"
            );
            assert!(
                cd >= cc - 1e-4 * cc.max(1.0),
                "seed {seed}: criterion {cd} below {cc}: the conic solve is off"
            );
            assert!(worst < 2e-2, "seed {seed}: activations differ by {worst}");
            // Equilibrium holds exactly (to the tolerance), bounds are kept.
            for (r, t) in tau.iter().enumerate() {
                let sum: f64 = layout
                    .actuators
                    .iter()
                    .zip(&coeff)
                    .zip(&s.activations)
                    .flat_map(|((a, c), x)| {
                        a.coords
                            .iter()
                            .enumerate()
                            .filter(move |(_, &row)| row == r)
                            .map(move |(k, _)| c[k] * x)
                    })
                    .sum();
                assert!(
                    (sum - t).abs() < 1e-4 * t.abs().max(1.0),
                    "row {r}: {sum} vs {t}"
                );
            }
            for (a, x) in layout.actuators.iter().zip(&s.activations) {
                assert!(
                    *x >= a.lower - 1e-12 && *x <= a.upper + 1e-12,
                    "{} = {x}",
                    a.name
                );
            }
            // Warm-started on the same frame it converges at once.
            let again = dual.solve(&coeff, &tau);
            assert!(again.converged && again.iterations <= 1);
        }
    }

    #[test]
    fn a_prior_at_the_optimum_keeps_it_and_a_prior_at_zero_pulls_towards_zero() {
        for seed in 0..6 {
            let (layout, coeff, tau) = problem(seed, 8);
            let contacts: Vec<usize> = (0..layout.actuators.len())
                .filter(|&i| layout.actuators[i].name.starts_with('c'))
                .collect();
            let base = DualRecruiter::new(layout.clone()).solve(&coeff, &tau);
            assert!(base.converged, "seed {seed}");
            // Held towards its own optimum the criterion's optimum does not move (the term's
            // gradient vanishes there), for either exponent's closed form.
            for exponent in [2u32, 3] {
                let mut l = layout.clone();
                l.exponent = exponent;
                let plain = DualRecruiter::new(l.clone()).solve(&coeff, &tau);
                let mut held = DualRecruiter::new(l);
                held.prior = plain.activations.iter().map(|&a| (5.0, a)).collect();
                let s = held.solve(&coeff, &tau);
                assert!(s.converged, "seed {seed}, p {exponent}");
                for (a, b) in s.activations.iter().zip(&plain.activations) {
                    assert!(
                        (a - b).abs() < 1e-6,
                        "seed {seed}, p {exponent}: {a} vs {b}"
                    );
                }
            }
            // Held towards zero, the contacts carry less, the balance still holds.
            let mut pulled = DualRecruiter::new(layout.clone());
            pulled.prior = vec![(0.0, 0.0); layout.actuators.len()];
            for &i in &contacts {
                pulled.prior[i] = (50.0, 0.0);
            }
            let s = pulled.solve(&coeff, &tau);
            assert!(s.converged, "seed {seed}");
            let load = |a: &[f64]| contacts.iter().map(|&i| a[i]).sum::<f64>();
            assert!(
                load(&s.activations) < load(&base.activations),
                "seed {seed}: {} vs {}",
                load(&s.activations),
                load(&base.activations)
            );
        }
    }

    #[test]
    fn dual_newton_reports_an_infeasible_frame() {
        let (layout, coeff, mut tau) = problem(3, 6);
        // Far beyond what every actuator at its bound can give.
        tau[0] = 1e7;
        let mut dual = DualRecruiter::new(layout);
        let s = dual.solve(&coeff, &tau);
        assert!(!s.converged);
        assert!(s.residual > 1.0);
    }
}
