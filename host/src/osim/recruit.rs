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

/// Problem layout shared by every frame.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Number of equilibrium rows (actuated coordinates).
    pub n_rows: usize,
    pub actuators: Vec<Actuator>,
    pub exponent: u32,
}

pub struct Recruiter {
    layout: Layout,
    solver: DefaultSolver<f64>,
    nzval: Vec<f64>,
    /// Per actuator, per coordinate entry: index into nzval.
    coeff_index: Vec<Vec<usize>>,
    b: Vec<f64>,
    pub last_iterations: u32,
}

#[derive(Debug, Clone)]
pub struct Solution {
    pub activations: Vec<f64>,
    pub status: String,
    pub ok: bool,
}

impl Recruiter {
    /// Builds the problem with a first frame's coefficients (`coeff[i][k]`: generalised force per
    /// unit activation of actuator i on its k-th coordinate) and generalised forces `tau`.
    pub fn new(layout: Layout, coeff: &[Vec<f64>], tau: &[f64]) -> Result<Self, String> {
        let na = layout.actuators.len();
        let p3 = match layout.exponent {
            3 => true,
            2 => false,
            e => return Err(format!("exponent {e}: only 2 and 3 are supported")),
        };
        let nvar = if p3 { 2 * na } else { na };
        // Rows: equilibrium, then bounds, then power cones.
        let mut bound_rows: Vec<(usize, f64, f64)> = Vec::new(); // (actuator, coefficient, b)
        for (i, a) in layout.actuators.iter().enumerate() {
            if a.lower.is_finite() {
                bound_rows.push((i, -1.0, -a.lower));
            }
            if a.upper.is_finite() {
                bound_rows.push((i, 1.0, a.upper));
            }
        }
        let n_eq = layout.n_rows;
        let n_nn = bound_rows.len();
        let n_cone = if p3 { 3 * na } else { 0 };
        let m = n_eq + n_nn + n_cone;
        let mut b = vec![0.0; m];
        b[..n_eq].copy_from_slice(tau);
        for (r, &(_, _, bv)) in bound_rows.iter().enumerate() {
            b[n_eq + r] = bv;
        }
        // Columns.
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        let mut coeff_index = vec![Vec::new(); na];
        for (i, a) in layout.actuators.iter().enumerate() {
            let mut entries: Vec<(usize, f64, Option<usize>)> = Vec::new();
            for (k, &row) in a.coords.iter().enumerate() {
                entries.push((row, coeff[i][k], Some(k)));
            }
            for (r, &(ai, c, _)) in bound_rows.iter().enumerate() {
                if ai == i {
                    entries.push((n_eq + r, c, None));
                }
            }
            if p3 {
                entries.push((n_eq + n_nn + 3 * i + 2, -1.0, None));
            }
            entries.sort_by_key(|e| e.0);
            coeff_index[i] = vec![0; a.coords.len()];
            for (row, v, k) in entries {
                if let Some(k) = k {
                    coeff_index[i][k] = nzval.len();
                }
                rowval.push(row);
                nzval.push(v);
            }
            colptr.push(rowval.len());
        }
        if p3 {
            for i in 0..na {
                rowval.push(n_eq + n_nn + 3 * i);
                nzval.push(-1.0);
                colptr.push(rowval.len());
                b[n_eq + n_nn + 3 * i + 1] = 1.0;
            }
        }
        let a_mat = CscMatrix::new(m, nvar, colptr, rowval, nzval.clone());
        let (p_mat, q) = if p3 {
            let mut q = vec![0.0; nvar];
            for (i, a) in layout.actuators.iter().enumerate() {
                q[na + i] = a.weight;
            }
            (CscMatrix::zeros((nvar, nvar)), q)
        } else {
            let colptr: Vec<usize> = (0..=nvar).collect();
            let rowval: Vec<usize> = (0..nvar).collect();
            let vals: Vec<f64> = layout.actuators.iter().map(|a| 2.0 * a.weight).collect();
            (CscMatrix::new(nvar, nvar, colptr, rowval, vals), vec![0.0; nvar])
        };
        let mut cones = vec![SupportedConeT::ZeroConeT(n_eq)];
        if n_nn > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_nn));
        }
        if p3 {
            for _ in 0..na {
                cones.push(SupportedConeT::PowerConeT(1.0 / 3.0));
            }
        }
        let settings = DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            max_iter: 100,
            tol_gap_abs: 1e-7,
            tol_gap_rel: 1e-7,
            tol_feas: 1e-7,
            ..DefaultSettings::default()
        };
        let solver = DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, settings).map_err(|e| format!("clarabel setup: {e}"))?;
        Ok(Self { layout, solver, nzval, coeff_index, b, last_iterations: 0 })
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Solves one frame: overwrites the coefficients and τ, keeping the structure.
    pub fn solve(&mut self, coeff: &[Vec<f64>], tau: &[f64]) -> Result<Solution, String> {
        for (i, idx) in self.coeff_index.iter().enumerate() {
            for (k, &j) in idx.iter().enumerate() {
                self.nzval[j] = coeff[i][k];
            }
        }
        self.b[..tau.len()].copy_from_slice(tau);
        self.solver.update_A(&self.nzval).map_err(|e| format!("clarabel update_A: {e}"))?;
        self.solver.update_b(&self.b).map_err(|e| format!("clarabel update_b: {e}"))?;
        self.solver.solve();
        let s = &self.solver.solution;
        self.last_iterations = s.iterations;
        let ok = matches!(s.status, SolverStatus::Solved | SolverStatus::AlmostSolved);
        let na = self.layout.actuators.len();
        Ok(Solution { activations: s.x[..na].to_vec(), status: format!("{:?}", s.status), ok })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(p: u32) -> Layout {
        // Two muscles on one coordinate with strengths folded in the coefficients.
        let act = |n: &str| Actuator { name: n.into(), coords: vec![0], lower: 0.0, upper: 1.0, weight: 1.0 };
        Layout { n_rows: 1, actuators: vec![act("a"), act("b")], exponent: p }
    }

    #[test]
    fn cubic_criterion_matches_the_analytic_optimum() {
        // min a³ + b³ s.t. 100a + 200b = 60  ⇒  a/b = √(100/200), i.e. a = b/√2.
        let coeff = vec![vec![100.0], vec![200.0]];
        let mut r = Recruiter::new(layout(3), &coeff, &[60.0]).unwrap();
        let s = r.solve(&coeff, &[60.0]).unwrap();
        assert!(s.ok, "{}", s.status);
        let b = 60.0 / (100.0 / 2f64.sqrt() + 200.0);
        assert!((s.activations[1] - b).abs() < 2e-4, "{:?}", s.activations);
        assert!((s.activations[0] - b / 2f64.sqrt()).abs() < 2e-4);
        // Structure kept: a new τ and coefficients.
        let coeff2 = vec![vec![150.0], vec![150.0]];
        let s = r.solve(&coeff2, &[30.0]).unwrap();
        assert!((s.activations[0] - 0.1).abs() < 2e-4 && (s.activations[1] - 0.1).abs() < 2e-4);
    }

    #[test]
    fn quadratic_criterion_and_bounds() {
        // min a² + b² s.t. 100a + 200b = 250, b ≤ 1 ⇒ unconstrained optimum b = 2a → a=0.5, b=1.
        let coeff = vec![vec![100.0], vec![200.0]];
        let mut r = Recruiter::new(layout(2), &coeff, &[250.0]).unwrap();
        let s = r.solve(&coeff, &[250.0]).unwrap();
        assert!((s.activations[0] - 0.5).abs() < 5e-4 && (s.activations[1] - 1.0).abs() < 5e-4, "{:?}", s.activations);
        // Beyond the strength: infeasible, reported as not ok.
        let s = r.solve(&coeff, &[400.0]).unwrap();
        assert!(!s.ok);
    }
}
