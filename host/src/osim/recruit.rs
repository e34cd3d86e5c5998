//! Muscle recruitment (static optimisation) as a conic program solved with clarabel
//! (Goulart & Chen 2024, "Clarabel: an interior-point solver for conic programs with quadratic
//! objectives", arXiv:2405.12762).
//!
//! With activations `a_i = f_i / N_i` of muscles (strength N_i) and of coordinate actuators
//! (residuals and reserves, strength = optimal force), minimise `Σ A_i |a_i|^p` subject to
//! `Σ_i R_ji N_i a_i = τ_j` for every actuated coordinate j and `lb_i ≤ a_i ≤ ub_i`
//! (OpenSim's StaticOptimization objective with `activation_exponent = p`; residual actuators enter
//! it like muscles, through their controls). For p = 3, an epigraph variable `t_i` per actuator with
//! `(t_i, 1, a_i)` in clarabel's power cone `K(α) = {(x,y,z): x^α y^(1−α) ≥ |z|}` at α = 1/3, i.e.
//! `t_i ≥ |a_i|³`, and a linear objective `Σ A_i t_i`; for p = 2 a diagonal quadratic objective.
//! Equilibrium rows are a `ZeroConeT`, bounds a `NonnegativeConeT`.
//!
//! The problem's structure is built once (the sparsity of R follows the muscles' spanned
//! coordinates) and each frame only overwrites A's values and b with clarabel's `update_A` /
//! `update_b` (which need `presolve_enable = false` and no dropped structural zeros).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// An actuator of the recruitment problem.
#[derive(Clone, Debug)]
pub struct Actuator {
    pub name: String,
    /// (coordinate row index in the problem, structural presence) — per entry of `coords`.
    pub coords: Vec<usize>,
    pub lower: f64,
    pub upper: f64,
    pub weight: f64,
}

/// How `t ≥ |a|^3` is written for clarabel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConeForm {
    /// `(t, 1, a)` in `PowerConeT(1/3)`.
    Power,
    /// Two rotated second-order cones, `a² ≤ w·1` and `w² ≤ t·a` (so `a⁴ ≤ w² ≤ t a`, i.e.
    /// `a³ ≤ t` for `a ≥ 0`; signed actuators go through `v ≥ |a|`): symmetric cones, which
    /// clarabel handles with Nesterov–Todd scaling and a cheaper line search.
    Soc,
}

/// Problem layout shared by every frame.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Number of equilibrium rows (actuated coordinates).
    pub n_rows: usize,
    pub actuators: Vec<Actuator>,
    pub exponent: u32,
    pub cone: ConeForm,
}

/// A matrix entry: row, column, value, and (actuator, coordinate entry) for moment-arm terms.
type Entry = (usize, usize, f64, Option<(usize, usize)>);

/// One clarabel problem kept between frames.
struct Instance {
    solver: DefaultSolver<f64>,
    nzval: Vec<f64>,
    /// Per actuator, per coordinate entry: index into nzval.
    coeff_index: Vec<Vec<usize>>,
    b: Vec<f64>,
}

/// Static optimisation with the problem structure kept between frames. Upper activation bounds
/// are left out of the problem solved first; only if its solution exceeds one is the frame solved
/// again with them (a second kept problem): the optimum is the same, and the usual problem is
/// smaller.
pub struct Recruiter {
    layout: Layout,
    loose: Instance,
    tight: Option<Instance>,
    pub last_iterations: u32,
}

#[derive(Debug, Clone)]
pub struct Solution {
    pub activations: Vec<f64>,
    pub status: String,
    pub ok: bool,
}

fn settings() -> DefaultSettings<f64> {
    DefaultSettings::<f64> {
        verbose: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        max_iter: 100,
        // OpenSim's SO stops at a convergence criterion of 1e-4; 1e-6 on the duality gap changes
        // the forces by far less than the 1 %-of-F0 agreement with it, and saves iterations.
        tol_gap_abs: 1e-6,
        tol_gap_rel: 1e-6,
        tol_feas: 1e-7,
        iterative_refinement_enable: false,
        ..DefaultSettings::default()
    }
}

impl Instance {
    fn new(
        layout: &Layout,
        with_upper: bool,
        coeff: &[Vec<f64>],
        tau: &[f64],
    ) -> Result<Self, String> {
        let na = layout.actuators.len();
        let quadratic = match layout.exponent {
            3 => false,
            2 => true,
            e => return Err(format!("exponent {e}: only 2 and 3 are supported")),
        };
        // Variables: a_i, then per actuator the epigraph helpers.
        let mut nvar = na;
        let mut t_var = vec![usize::MAX; na];
        let mut w_var = vec![usize::MAX; na];
        let mut v_var = vec![usize::MAX; na];
        if !quadratic {
            for i in 0..na {
                t_var[i] = nvar;
                nvar += 1;
                if layout.cone == ConeForm::Soc {
                    w_var[i] = nvar;
                    nvar += 1;
                    if layout.actuators[i].lower < 0.0 {
                        v_var[i] = nvar;
                        nvar += 1;
                    }
                }
            }
        }
        // Entries (row, col, value, coefficient slot).
        let mut e: Vec<Entry> = Vec::new();
        let n_eq = layout.n_rows;
        let mut b = vec![0.0; n_eq];
        b.copy_from_slice(tau);
        for (i, a) in layout.actuators.iter().enumerate() {
            for (k, &row) in a.coords.iter().enumerate() {
                e.push((row, i, coeff[i][k], Some((i, k))));
            }
        }
        // Nonnegative rows.
        let mut row = n_eq;
        for (i, a) in layout.actuators.iter().enumerate() {
            if a.lower.is_finite() {
                e.push((row, i, -1.0, None));
                b.push(-a.lower);
                row += 1;
            }
            if with_upper && a.upper.is_finite() {
                e.push((row, i, 1.0, None));
                b.push(a.upper);
                row += 1;
            }
            if v_var[i] != usize::MAX {
                // v − a ≥ 0, v + a ≥ 0.
                e.push((row, v_var[i], -1.0, None));
                e.push((row, i, 1.0, None));
                b.push(0.0);
                e.push((row + 1, v_var[i], -1.0, None));
                e.push((row + 1, i, -1.0, None));
                b.push(0.0);
                row += 2;
            }
        }
        let n_nn = row - n_eq;
        let mut cones = vec![SupportedConeT::ZeroConeT(n_eq)];
        if n_nn > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_nn));
        }
        if !quadratic {
            for i in 0..na {
                match layout.cone {
                    ConeForm::Power => {
                        e.push((row, t_var[i], -1.0, None));
                        e.push((row + 2, i, -1.0, None));
                        b.extend_from_slice(&[0.0, 1.0, 0.0]);
                        cones.push(SupportedConeT::PowerConeT(1.0 / 3.0));
                        row += 3;
                    }
                    ConeForm::Soc => {
                        let m = if v_var[i] != usize::MAX { v_var[i] } else { i };
                        let (w, t) = (w_var[i], t_var[i]);
                        // (w + 1, 2m, w − 1) ∈ SOC: m² ≤ w.
                        e.push((row, w, -1.0, None));
                        e.push((row + 1, m, -2.0, None));
                        e.push((row + 2, w, -1.0, None));
                        b.extend_from_slice(&[1.0, 0.0, -1.0]);
                        // (t + m, 2w, t − m) ∈ SOC: w² ≤ t m.
                        e.push((row + 3, t, -1.0, None));
                        e.push((row + 3, m, -1.0, None));
                        e.push((row + 4, w, -2.0, None));
                        e.push((row + 5, t, -1.0, None));
                        e.push((row + 5, m, 1.0, None));
                        b.extend_from_slice(&[0.0, 0.0, 0.0]);
                        cones.push(SupportedConeT::SecondOrderConeT(3));
                        cones.push(SupportedConeT::SecondOrderConeT(3));
                        row += 6;
                    }
                }
            }
        }
        let m = row;
        e.sort_by_key(|x| (x.1, x.0));
        let mut colptr = vec![0usize; nvar + 1];
        let mut rowval = Vec::with_capacity(e.len());
        let mut nzval = Vec::with_capacity(e.len());
        let mut coeff_index: Vec<Vec<usize>> = layout
            .actuators
            .iter()
            .map(|a| vec![0; a.coords.len()])
            .collect();
        for &(r, c, v, slot) in &e {
            if let Some((i, k)) = slot {
                coeff_index[i][k] = nzval.len();
            }
            rowval.push(r);
            nzval.push(v);
            colptr[c + 1] += 1;
        }
        for c in 0..nvar {
            colptr[c + 1] += colptr[c];
        }
        let a_mat = CscMatrix::new(m, nvar, colptr, rowval, nzval.clone());
        let (p_mat, q) = if quadratic {
            let colptr: Vec<usize> = (0..=nvar).collect();
            let rowval: Vec<usize> = (0..nvar).collect();
            let vals: Vec<f64> = layout.actuators.iter().map(|a| 2.0 * a.weight).collect();
            (
                CscMatrix::new(nvar, nvar, colptr, rowval, vals),
                vec![0.0; nvar],
            )
        } else {
            let mut q = vec![0.0; nvar];
            for (i, a) in layout.actuators.iter().enumerate() {
                q[t_var[i]] = a.weight;
            }
            (CscMatrix::zeros((nvar, nvar)), q)
        };
        let solver = DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, settings())
            .map_err(|e| format!("clarabel setup: {e}"))?;
        Ok(Self {
            solver,
            nzval,
            coeff_index,
            b,
        })
    }

    fn solve(&mut self, coeff: &[Vec<f64>], tau: &[f64]) -> Result<(), String> {
        for (i, idx) in self.coeff_index.iter().enumerate() {
            for (k, &j) in idx.iter().enumerate() {
                self.nzval[j] = coeff[i][k];
            }
        }
        self.b[..tau.len()].copy_from_slice(tau);
        self.solver
            .update_A(&self.nzval)
            .map_err(|e| format!("clarabel update_A: {e}"))?;
        self.solver
            .update_b(&self.b)
            .map_err(|e| format!("clarabel update_b: {e}"))?;
        self.solver.solve();
        Ok(())
    }
}

impl Recruiter {
    /// Builds the problem with a first frame's coefficients (`coeff[i][k]`: generalised force per
    /// unit activation of actuator i on its k-th coordinate) and generalised forces `tau`.
    pub fn new(layout: Layout, coeff: &[Vec<f64>], tau: &[f64]) -> Result<Self, String> {
        let loose = Instance::new(&layout, false, coeff, tau)?;
        Ok(Self {
            layout,
            loose,
            tight: None,
            last_iterations: 0,
        })
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Solves one frame: overwrites the coefficients and τ, keeping the structure.
    pub fn solve(&mut self, coeff: &[Vec<f64>], tau: &[f64]) -> Result<Solution, String> {
        let na = self.layout.actuators.len();
        self.loose.solve(coeff, tau)?;
        let mut inst = &self.loose;
        let over = |x: &[f64]| {
            self.layout
                .actuators
                .iter()
                .zip(x)
                .any(|(a, &v)| v > a.upper + 1e-7)
        };
        let mut iterations = inst.solver.solution.iterations;
        if over(&inst.solver.solution.x[..na]) {
            if self.tight.is_none() {
                self.tight = Some(Instance::new(&self.layout, true, coeff, tau)?);
            }
            if let Some(t) = self.tight.as_mut() {
                t.solve(coeff, tau)?;
                iterations += t.solver.solution.iterations;
            }
            if let Some(t) = self.tight.as_ref() {
                inst = t;
            }
        }
        let s = &inst.solver.solution;
        self.last_iterations = iterations;
        let ok = matches!(s.status, SolverStatus::Solved | SolverStatus::AlmostSolved);
        Ok(Solution {
            activations: s.x[..na].to_vec(),
            status: format!("{:?}", s.status),
            ok,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(p: u32) -> Layout {
        // Two muscles on one coordinate with strengths folded in the coefficients.
        let act = |n: &str| Actuator {
            name: n.into(),
            coords: vec![0],
            lower: 0.0,
            upper: 1.0,
            weight: 1.0,
        };
        Layout {
            n_rows: 1,
            actuators: vec![act("a"), act("b")],
            exponent: p,
            cone: ConeForm::Power,
        }
    }

    #[test]
    fn cubic_criterion_matches_the_analytic_optimum() {
        for cone in [ConeForm::Power, ConeForm::Soc] {
            cubic(cone);
        }
    }

    fn cubic(cone: ConeForm) {
        // min a³ + b³ s.t. 100a + 200b = 60  ⇒  a/b = √(100/200), i.e. a = b/√2.
        let coeff = vec![vec![100.0], vec![200.0]];
        let mut r = Recruiter::new(Layout { cone, ..layout(3) }, &coeff, &[60.0]).unwrap();
        let s = r.solve(&coeff, &[60.0]).unwrap();
        assert!(s.ok, "{}", s.status);
        let b = 60.0 / (100.0 / 2f64.sqrt() + 200.0);
        assert!((s.activations[1] - b).abs() < 2e-4, "{:?}", s.activations);
        assert!((s.activations[0] - b / 2f64.sqrt()).abs() < 2e-4);
        // Structure kept: a new τ and coefficients.
        let coeff2 = vec![vec![150.0], vec![150.0]];
        let s = r.solve(&coeff2, &[30.0]).unwrap();
        assert!((s.activations[0] - 0.1).abs() < 2e-4 && (s.activations[1] - 0.1).abs() < 2e-4);
        // A signed actuator (a residual): min |r|³ + a³ with r·50 + a·100 = −20 ⇒ r < 0.
        let lay = Layout {
            n_rows: 1,
            actuators: vec![
                Actuator {
                    name: "m".into(),
                    coords: vec![0],
                    lower: 0.0,
                    upper: 1.0,
                    weight: 1.0,
                },
                Actuator {
                    name: "r".into(),
                    coords: vec![0],
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                    weight: 1.0,
                },
            ],
            exponent: 3,
            cone,
        };
        let c = vec![vec![100.0], vec![50.0]];
        let mut r = Recruiter::new(lay, &c, &[-20.0]).unwrap();
        let s = r.solve(&c, &[-20.0]).unwrap();
        assert!(
            s.ok && s.activations[0].abs() < 1e-3 && (s.activations[1] + 0.4).abs() < 1e-3,
            "{cone:?} {:?}",
            s.activations
        );
        // An upper bound that becomes active: 100a + 200b = 280 ⇒ b = 1 (bound), a = 0.8.
        let s = r_two(cone, 280.0);
        assert!(
            (s.activations[1] - 1.0).abs() < 1e-3 && (s.activations[0] - 0.8).abs() < 1e-3,
            "{cone:?} {:?}",
            s.activations
        );
    }

    fn r_two(cone: ConeForm, tau: f64) -> Solution {
        let coeff = vec![vec![100.0], vec![200.0]];
        let mut r = Recruiter::new(Layout { cone, ..layout(3) }, &coeff, &[tau]).unwrap();
        r.solve(&coeff, &[tau]).unwrap()
    }

    #[test]
    fn quadratic_criterion_and_bounds() {
        // min a² + b² s.t. 100a + 200b = 250, b ≤ 1 ⇒ unconstrained optimum b = 2a → a=0.5, b=1.
        let coeff = vec![vec![100.0], vec![200.0]];
        let mut r = Recruiter::new(layout(2), &coeff, &[250.0]).unwrap();
        let s = r.solve(&coeff, &[250.0]).unwrap();
        assert!(
            (s.activations[0] - 0.5).abs() < 5e-4 && (s.activations[1] - 1.0).abs() < 5e-4,
            "{:?}",
            s.activations
        );
        // Beyond the strength: infeasible, reported as not ok.
        let s = r.solve(&coeff, &[400.0]).unwrap();
        assert!(!s.ok);
    }
}
