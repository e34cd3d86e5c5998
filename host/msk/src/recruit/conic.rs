//! A recruitment problem (or one of its components) as a conic program solved with clarabel
//! (Goulart & Chen 2024, "Clarabel: an interior-point solver for conic programs with quadratic
//! objectives", arXiv:2405.12762), kept between frames.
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

use super::error::RecruitError;
use super::problem::{row_scales, ConeForm, Layout};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};

/// A matrix entry: row, column, value, and (actuator, coordinate entry) for moment-arm terms.
type Entry = (usize, usize, f64, Option<(usize, usize)>);

/// One clarabel problem kept between frames.
pub(super) struct Instance {
    pub solver: DefaultSolver<f64>,
    nzval: Vec<f64>,
    /// Per actuator, per coordinate entry: index into nzval.
    coeff_index: Vec<Vec<usize>>,
    /// Per actuator, per coordinate entry: its equilibrium row.
    rows_of: Vec<Vec<usize>>,
    row_scale: Vec<f64>,
    b: Vec<f64>,
}

fn settings() -> DefaultSettings<f64> {
    DefaultSettings::<f64> {
        verbose: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        max_iter: 100,
        // OpenSim's SO stops at a convergence criterion of 1e-4; 1e-5 on the duality gap and 1e-6
        // on the (row-scaled) equilibrium residual change the forces by far less than the
        // 1 %-of-F0 agreement with it, and save iterations.
        tol_gap_abs: 1e-5,
        tol_gap_rel: 1e-5,
        tol_feas: 1e-6,
        iterative_refinement_enable: false,
        // The variables are activations (order one) and every equilibrium row is scaled by its
        // largest coefficient each frame (`Instance::solve`): clarabel's own Ruiz equilibration
        // is not needed, and without it a few iterations fewer are taken.
        equilibrate_enable: false,
        // A finer backtracking line search (0.95 per step instead of 0.8) keeps longer steps in
        // the power cones: about 15 % fewer iterations, and less time, on gait2392.
        linesearch_backtrack_step: 0.95,
        ..DefaultSettings::default()
    }
}

impl Instance {
    /// The program of `layout` (with the activations' upper bounds if `with_upper`), set up
    /// with a first frame's coefficients and generalised forces.
    pub fn new(
        layout: &Layout,
        with_upper: bool,
        coeff: &[Vec<f64>],
        tau: &[f64],
    ) -> Result<Self, RecruitError> {
        let na = layout.actuators.len();
        let mut quadratic = Vec::with_capacity(na);
        for a in &layout.actuators {
            quadratic.push(match a.exponent_in(layout.exponent) {
                3 => false,
                2 => true,
                exponent => {
                    return Err(RecruitError::Exponent {
                        actuator: a.name.clone(),
                        exponent,
                    })
                }
            });
        }
        // Variables: a_i, then per actuator the epigraph helpers.
        let mut nvar = na;
        let mut t_var = vec![usize::MAX; na];
        let mut w_var = vec![usize::MAX; na];
        let mut v_var = vec![usize::MAX; na];
        for i in 0..na {
            if !quadratic[i] {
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
        for i in 0..na {
            if !quadratic[i] {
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
        // Quadratic terms on P's diagonal (the activations come first among the variables),
        // cubic ones through their epigraph variables in q.
        let mut colptr = vec![0usize; nvar + 1];
        let mut rowval = Vec::new();
        let mut vals = Vec::new();
        let mut q = vec![0.0; nvar];
        for (i, a) in layout.actuators.iter().enumerate() {
            if quadratic[i] {
                rowval.push(i);
                vals.push(2.0 * a.weight);
            } else {
                q[t_var[i]] = a.weight;
            }
            colptr[i + 1] = rowval.len();
        }
        for c in na..nvar {
            colptr[c + 1] = rowval.len();
        }
        let p_mat = CscMatrix::new(nvar, nvar, colptr, rowval, vals);
        let solver = DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, settings())
            .map_err(RecruitError::Setup)?;
        Ok(Self {
            solver,
            nzval,
            coeff_index,
            rows_of: layout.actuators.iter().map(|a| a.coords.clone()).collect(),
            row_scale: vec![1.0; n_eq],
            b,
        })
    }

    /// Solves a frame: overwrites the coefficients and generalised forces, keeping the
    /// structure.
    pub fn solve(&mut self, coeff: &[Vec<f64>], tau: &[f64]) -> Result<(), RecruitError> {
        // Each equilibrium row scaled by its largest coefficient (the solution is unchanged).
        let scale = &mut self.row_scale;
        row_scales(self.rows_of.iter().map(Vec::as_slice), coeff, scale);
        for (i, idx) in self.coeff_index.iter().enumerate() {
            for (k, &j) in idx.iter().enumerate() {
                self.nzval[j] = coeff[i][k] * scale[self.rows_of[i][k]];
            }
        }
        for (b, (&t, &s)) in self.b.iter_mut().zip(tau.iter().zip(scale.iter())) {
            *b = t * s;
        }
        self.solver
            .update_A(&self.nzval)
            .map_err(|source| RecruitError::Update { data: "A", source })?;
        self.solver
            .update_b(&self.b)
            .map_err(|source| RecruitError::Update { data: "b", source })?;
        self.solver.solve();
        Ok(())
    }
}
