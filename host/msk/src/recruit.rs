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
    /// This actuator's exponent p in `A |a|^p` (2 or 3); None: the layout's. Lets a criterion
    /// weigh contact actuators differently from muscles (a quadratic term is the elastic energy
    /// of a linear spring: `f² / k`).
    pub exponent: Option<u32>,
}

impl Actuator {
    /// The exponent of this actuator's term under `layout_exponent`.
    pub fn exponent_in(&self, layout_exponent: u32) -> u32 {
        self.exponent.unwrap_or(layout_exponent)
    }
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
    /// Per actuator, per coordinate entry: its equilibrium row.
    rows_of: Vec<Vec<usize>>,
    row_scale: Vec<f64>,
    b: Vec<f64>,
}

/// Static optimisation with the problem structure kept between frames, split into independent
/// components (see [`Recruiter::new`]). Within each, upper activation bounds
/// are left out of the problem solved first; only if its solution exceeds one is the frame solved
/// again with them (a second kept problem): the optimum is the same, and the usual problem is
/// smaller.
pub struct Recruiter {
    layout: Layout,
    blocks: Vec<Block>,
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
    fn new(
        layout: &Layout,
        with_upper: bool,
        coeff: &[Vec<f64>],
        tau: &[f64],
    ) -> Result<Self, String> {
        let na = layout.actuators.len();
        let mut quadratic = Vec::with_capacity(na);
        for a in &layout.actuators {
            quadratic.push(match a.exponent_in(layout.exponent) {
                3 => false,
                2 => true,
                e => {
                    return Err(format!(
                        "{}: exponent {e}: only 2 and 3 are supported",
                        a.name
                    ))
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
            .map_err(|e| format!("clarabel setup: {e}"))?;
        Ok(Self {
            solver,
            nzval,
            coeff_index,
            rows_of: layout.actuators.iter().map(|a| a.coords.clone()).collect(),
            row_scale: vec![1.0; n_eq],
            b,
        })
    }

    fn solve(&mut self, coeff: &[Vec<f64>], tau: &[f64]) -> Result<(), String> {
        // Each equilibrium row scaled by its largest coefficient (the solution is unchanged).
        let scale = &mut self.row_scale;
        scale.iter_mut().for_each(|s| *s = 0.0);
        for (a, c) in self.rows_of.iter().zip(coeff) {
            for (&r, &v) in a.iter().zip(c) {
                scale[r] = scale[r].max(v.abs());
            }
        }
        scale
            .iter_mut()
            .for_each(|s| *s = if *s > 0.0 { 1.0 / *s } else { 1.0 });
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
            .map_err(|e| format!("clarabel update_A: {e}"))?;
        self.solver
            .update_b(&self.b)
            .map_err(|e| format!("clarabel update_b: {e}"))?;
        self.solver.solve();
        Ok(())
    }
}

/// One independent part of the problem: a connected component of the bipartite graph of
/// actuators and equilibrium rows (an actuator joins the rows of the coordinates it acts on).
enum Block {
    /// One actuator alone on one row (a residual on a coordinate no muscle spans): `a = τ / c`.
    Single { act: usize, row: usize },
    /// Actuators on no row: the criterion alone, `a` = the bound nearest zero.
    Free { act: usize },
    /// A conic program over the component's actuators and rows.
    Conic(Box<ConicBlock>),
}

struct ConicBlock {
    layout: Layout,
    /// Local actuator → global actuator, local row → global row.
    acts: Vec<usize>,
    rows: Vec<usize>,
    loose: Instance,
    tight: Option<Instance>,
    /// Gathered per-frame data in local numbering.
    coeff: Vec<Vec<f64>>,
    tau: Vec<f64>,
}

impl ConicBlock {
    fn gather(&mut self, coeff: &[Vec<f64>], tau: &[f64]) {
        for (local, &g) in self.acts.iter().enumerate() {
            self.coeff[local].copy_from_slice(&coeff[g]);
        }
        for (local, &g) in self.rows.iter().enumerate() {
            self.tau[local] = tau[g];
        }
    }

    /// Solves the block; writes its activations, returns (iterations, status, ok).
    fn solve(
        &mut self,
        coeff: &[Vec<f64>],
        tau: &[f64],
        x: &mut [f64],
    ) -> Result<(u32, SolverStatus), String> {
        self.gather(coeff, tau);
        let na = self.acts.len();
        self.loose.solve(&self.coeff, &self.tau)?;
        let over = |x: &[f64]| {
            self.layout
                .actuators
                .iter()
                .zip(x)
                .any(|(a, &v)| v > a.upper + 1e-7)
        };
        let mut iterations = self.loose.solver.solution.iterations;
        let mut inst = &self.loose;
        if over(&inst.solver.solution.x[..na]) {
            if self.tight.is_none() {
                self.tight = Some(Instance::new(&self.layout, true, &self.coeff, &self.tau)?);
            }
            if let Some(t) = self.tight.as_mut() {
                t.solve(&self.coeff, &self.tau)?;
                iterations += t.solver.solution.iterations;
            }
            if let Some(t) = self.tight.as_ref() {
                inst = t;
            }
        }
        let s = &inst.solver.solution;
        for (local, &g) in self.acts.iter().enumerate() {
            x[g] = s.x[local];
        }
        Ok((iterations, s.status))
    }
}

/// Connected components of the actuator–row graph: per component, its rows and actuators
/// (ascending), and the actuators on no row each alone.
fn components(layout: &Layout) -> Vec<(Vec<usize>, Vec<usize>)> {
    let n = layout.n_rows;
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for a in &layout.actuators {
        if let Some((&first, rest)) = a.coords.split_first() {
            for &r in rest {
                let (x, y) = (find(&mut parent, first), find(&mut parent, r));
                if x != y {
                    parent[x.max(y)] = x.min(y);
                }
            }
        }
    }
    let mut comp_of_root = vec![usize::MAX; n];
    let mut comps: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
    for r in 0..n {
        let root = find(&mut parent, r);
        if comp_of_root[root] == usize::MAX {
            comp_of_root[root] = comps.len();
            comps.push((Vec::new(), Vec::new()));
        }
        comps[comp_of_root[root]].0.push(r);
    }
    for (i, a) in layout.actuators.iter().enumerate() {
        match a.coords.first() {
            Some(&r) => {
                let c = comp_of_root[find(&mut parent, r)];
                comps[c].1.push(i);
            }
            None => comps.push((Vec::new(), vec![i])),
        }
    }
    comps
}

fn worse(a: SolverStatus, b: SolverStatus) -> SolverStatus {
    let rank = |s: SolverStatus| match s {
        SolverStatus::Solved => 0,
        SolverStatus::AlmostSolved => 1,
        _ => 2,
    };
    if rank(b) > rank(a) {
        b
    } else {
        a
    }
}

impl Recruiter {
    /// Builds the problem with a first frame's coefficients (`coeff[i][k]`: generalised force per
    /// unit activation of actuator i on its k-th coordinate) and generalised forces `tau`. The
    /// problem is split into its independent components (rows sharing no actuator), each solved
    /// on its own.
    pub fn new(layout: Layout, coeff: &[Vec<f64>], tau: &[f64]) -> Result<Self, String> {
        for a in &layout.actuators {
            let e = a.exponent_in(layout.exponent);
            if !matches!(e, 2 | 3) {
                return Err(format!(
                    "{}: exponent {e}: only 2 and 3 are supported",
                    a.name
                ));
            }
        }
        let mut blocks = Vec::new();
        for (rows, acts) in components(&layout) {
            if rows.is_empty() {
                blocks.extend(acts.into_iter().map(|act| Block::Free { act }));
                continue;
            }
            if rows.len() == 1 && acts.len() == 1 {
                blocks.push(Block::Single {
                    act: acts[0],
                    row: rows[0],
                });
                continue;
            }
            let mut local_row = vec![usize::MAX; layout.n_rows];
            for (l, &r) in rows.iter().enumerate() {
                local_row[r] = l;
            }
            let sub = Layout {
                n_rows: rows.len(),
                actuators: acts
                    .iter()
                    .map(|&i| {
                        let a = &layout.actuators[i];
                        Actuator {
                            coords: a.coords.iter().map(|&r| local_row[r]).collect(),
                            ..a.clone()
                        }
                    })
                    .collect(),
                exponent: layout.exponent,
                cone: layout.cone,
            };
            let bc: Vec<Vec<f64>> = acts.iter().map(|&i| coeff[i].clone()).collect();
            let bt: Vec<f64> = rows.iter().map(|&r| tau[r]).collect();
            let loose = Instance::new(&sub, false, &bc, &bt)?;
            blocks.push(Block::Conic(Box::new(ConicBlock {
                layout: sub,
                acts,
                rows,
                loose,
                tight: None,
                coeff: bc,
                tau: bt,
            })));
        }
        Ok(Self {
            layout,
            blocks,
            last_iterations: 0,
        })
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Number of independent parts the problem was split into.
    pub fn n_blocks(&self) -> usize {
        self.blocks.len()
    }

    /// Solves one frame: overwrites the coefficients and τ, keeping the structure.
    pub fn solve(&mut self, coeff: &[Vec<f64>], tau: &[f64]) -> Result<Solution, String> {
        let na = self.layout.actuators.len();
        let mut x = vec![0.0; na];
        let mut iterations = 0;
        let mut status = SolverStatus::Solved;
        for b in &mut self.blocks {
            match b {
                Block::Free { act } => {
                    let a = &self.layout.actuators[*act];
                    x[*act] = 0.0f64.clamp(a.lower.min(a.upper), a.upper);
                }
                Block::Single { act, row } => {
                    let a = &self.layout.actuators[*act];
                    let c = coeff[*act][0];
                    let v = if c != 0.0 { tau[*row] / c } else { 0.0 };
                    let feasible = (c != 0.0 || tau[*row] == 0.0)
                        && v >= a.lower - 1e-9
                        && v <= a.upper + 1e-9;
                    if !feasible {
                        status = worse(status, SolverStatus::PrimalInfeasible);
                    }
                    x[*act] = v.clamp(a.lower.min(a.upper), a.upper);
                }
                Block::Conic(cb) => {
                    let (it, st) = cb.solve(coeff, tau, &mut x)?;
                    iterations += it;
                    status = worse(status, st);
                }
            }
        }
        self.last_iterations = iterations;
        let ok = matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved);
        Ok(Solution {
            activations: x,
            status: format!("{status:?}"),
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
            exponent: None,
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
                    exponent: None,
                },
                Actuator {
                    name: "r".into(),
                    coords: vec![0],
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                    weight: 1.0,
                    exponent: None,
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

    #[test]
    fn mixed_exponents_match_the_analytic_optimum() {
        // min a³ + b² s.t. 100a + 100b = 100  ⇒  3a² = 2b, a + b = 1  ⇒  a = (√7 − 1)/3.
        let a_opt = (7f64.sqrt() - 1.0) / 3.0;
        let coeff = vec![vec![100.0], vec![100.0]];
        for layout_p in [2, 3] {
            let mut lay = layout(layout_p);
            lay.actuators[0].exponent = Some(3);
            lay.actuators[1].exponent = Some(2);
            for cone in [ConeForm::Power, ConeForm::Soc] {
                let lay = Layout {
                    cone,
                    ..lay.clone()
                };
                let mut r = Recruiter::new(lay, &coeff, &[100.0]).unwrap();
                let s = r.solve(&coeff, &[100.0]).unwrap();
                assert!(s.ok, "{}", s.status);
                assert!(
                    (s.activations[0] - a_opt).abs() < 1e-3
                        && (s.activations[1] - (1.0 - a_opt)).abs() < 1e-3,
                    "p {layout_p} {cone:?} {:?}",
                    s.activations
                );
            }
            let d = DualRecruiter::new(lay.clone()).solve(&coeff, &[100.0]);
            assert!(d.converged);
            assert!(
                (d.activations[0] - a_opt).abs() < 1e-6,
                "{:?}",
                d.activations
            );
        }
        // An exponent the cones cannot write is refused, naming the actuator.
        let mut lay = layout(3);
        lay.actuators[1].exponent = Some(4);
        let err = Recruiter::new(lay, &coeff, &[100.0]).err().unwrap();
        assert!(err.contains("b: exponent 4"), "{err}");
    }

    fn r_two(cone: ConeForm, tau: f64) -> Solution {
        let coeff = vec![vec![100.0], vec![200.0]];
        let mut r = Recruiter::new(Layout { cone, ..layout(3) }, &coeff, &[tau]).unwrap();
        r.solve(&coeff, &[tau]).unwrap()
    }

    #[test]
    fn independent_components_are_solved_apart() {
        let act = |n: &str, coords: Vec<usize>, lower: f64, upper: f64| Actuator {
            name: n.into(),
            coords,
            lower,
            upper,
            weight: 1.0,
            exponent: None,
        };
        // Rows 0–1 share muscle "ab"; row 2 has two muscles of its own; row 3 only a residual;
        // "z" acts on no row.
        let lay = Layout {
            n_rows: 4,
            actuators: vec![
                act("a", vec![0], 0.0, 1.0),
                act("ab", vec![0, 1], 0.0, 1.0),
                act("c1", vec![2], 0.0, 1.0),
                act("r", vec![3], f64::NEG_INFINITY, f64::INFINITY),
                act("c2", vec![2], 0.0, 1.0),
                act("z", vec![], 0.01, 1.0),
            ],
            exponent: 3,
            cone: ConeForm::Power,
        };
        let comps = components(&lay);
        assert_eq!(
            comps,
            vec![
                (vec![0, 1], vec![0, 1]),
                (vec![2], vec![2, 4]),
                (vec![3], vec![3]),
                (vec![], vec![5]),
            ]
        );
        let coeff = vec![
            vec![100.0],
            vec![100.0, 50.0],
            vec![100.0],
            vec![1000.0],
            vec![200.0],
            vec![],
        ];
        let tau = [30.0, 10.0, 60.0, -7.0];
        let mut r = Recruiter::new(lay, &coeff, &tau).unwrap();
        assert_eq!(r.n_blocks(), 4);
        let s = r.solve(&coeff, &tau).unwrap();
        assert!(s.ok, "{}", s.status);
        let x = &s.activations;
        // Row 1 fixes ab = 0.2, then row 0 a = 0.1; row 2 as the two-muscle optimum.
        assert!(
            (x[1] - 0.2).abs() < 1e-4 && (x[0] - 0.1).abs() < 1e-4,
            "{x:?}"
        );
        let b = 60.0 / (100.0 / 2f64.sqrt() + 200.0);
        assert!((x[4] - b).abs() < 2e-4 && (x[2] - b / 2f64.sqrt()).abs() < 2e-4);
        assert!((x[3] + 0.007).abs() < 1e-12 && x[5] == 0.01);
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
        for (a, c) in acts.iter().zip(coeff) {
            for (k, &r) in a.coords.iter().enumerate() {
                scale[r] = scale[r].max(c[k].abs());
            }
        }
        for s in scale.iter_mut() {
            *s = if *s > 0.0 { 1.0 / *s } else { 1.0 };
        }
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
mod dual_tests {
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
