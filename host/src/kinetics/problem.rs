//! The recruitment problem of one run: the model's muscles, the residual and reserve actuators
//! and the foot contact actuators ([`super::contact`]) as columns of the recruitment
//! `Σ coeff · a = τ` (one row per unlocked coordinate), with the solvers kept across frames.

use super::contact::ContactPoint;
use stride_msk::analyze::{recruitment_layout, AnalyzeOptions};
use stride_msk::kinematics::Geometry;
use stride_msk::model::{CoordinateActuator, Model};
use stride_msk::recruit::{Actuator, ConeForm, DualRecruiter, Layout, Recruiter};

/// Coordinates on the chain from ground to `body`.
pub(super) fn chain(model: &Model, body: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut b = body;
    while let Some(j) = model.bodies[b].joint {
        out.extend(model.joints[j].coords.iter().copied());
        b = model.joints[j].parent_body;
    }
    out.sort_unstable();
    out
}

/// Per-frame work of a recruitment run.
pub(super) struct Problem<'a> {
    pub(super) model: &'a Model,
    pub(super) layout_rows: Vec<Option<usize>>,
    pub(super) acts: Vec<CoordinateActuator>,
    pub(super) n_muscles: usize,
    /// Contact actuators: (point, direction index, chain coordinates with rows).
    pub(super) contacts: Vec<(ContactPoint, usize, Vec<usize>)>,
    pub(super) coeff: Vec<Vec<f64>>,
    pub(super) rhs: Vec<f64>,
    pub(super) dual: Option<DualRecruiter>,
    /// The problem with the residuals' bounds widened, for frames the bounded one cannot balance.
    pub(super) wide_layout: Option<Layout>,
    pub(super) dual_wide: Option<DualRecruiter>,
    pub(super) fallback: Option<Recruiter>,
    /// The widened problem with the reserve actuators opened, for frames not even the widened
    /// one balances.
    pub(super) reserve_solver: Option<Recruiter>,
    pub(super) reserve_dual: Option<DualRecruiter>,
    /// The last frame needed the reserves (see [`super::solve::solve_frame`]).
    pub(super) reserve_run: bool,
    /// Frames solved by the dual Newton method and by the conic program.
    pub(super) dual_frames: usize,
    pub(super) conic_frames: usize,
    pub(super) layout: Layout,
    /// Per actuator `(μ, a₀)` for [`DualRecruiter::prior`]; empty: none.
    pub(super) prior: Vec<(f64, f64)>,
}

impl<'a> Problem<'a> {
    pub(super) fn new(
        model: &'a Model,
        points: &[ContactPoint],
        residuals: Vec<CoordinateActuator>,
        exponent: u32,
        contact_exponent: Option<u32>,
        cone: ConeForm,
        warnings: &mut Vec<String>,
    ) -> Self {
        let opts = AnalyzeOptions {
            exponent,
            cone,
            ..AnalyzeOptions::default()
        };
        let (mut layout, row_of, acts) = recruitment_layout(model, &residuals, &opts, warnings);
        let mut contacts = Vec::new();
        for p in points {
            let coords: Vec<usize> = chain(model, p.body)
                .into_iter()
                .filter(|&c| row_of[c].is_some())
                .collect();
            for d in 0..5 {
                layout.actuators.push(Actuator {
                    name: format!(
                        "contact_{}_{}",
                        if p.foot == 0 { "r" } else { "l" },
                        contacts.len()
                    ),
                    coords: coords.iter().filter_map(|&c| row_of[c]).collect(),
                    lower: 0.0,
                    upper: 1.0,
                    weight: 1.0,
                    exponent: contact_exponent,
                });
                contacts.push((*p, d, coords.clone()));
            }
        }
        let coeff = layout
            .actuators
            .iter()
            .map(|a| vec![0.0; a.coords.len()])
            .collect();
        let rhs = vec![0.0; layout.n_rows];
        Self {
            model,
            layout_rows: row_of,
            n_muscles: model.muscles.len(),
            acts,
            contacts,
            coeff,
            rhs,
            dual: None,
            wide_layout: None,
            dual_wide: None,
            fallback: None,
            reserve_solver: None,
            reserve_dual: None,
            reserve_run: false,
            dual_frames: 0,
            conic_frames: 0,
            prior: Vec::new(),
            layout,
        }
    }
}

/// The muscles' and actuators' columns at this frame's geometry, and its inverse dynamics `tau`
/// as the right-hand side (the contact columns are the caller's).
pub(super) fn fill_muscles_and_actuators(prob: &mut Problem, g: &Geometry, tau: &[f64]) {
    let model = prob.model;
    for (i, m) in model.muscles.iter().enumerate() {
        let mut k = 0;
        for (pos, &c) in m.spanned.iter().enumerate() {
            if prob.layout_rows[c].is_some() {
                prob.coeff[i][k] = g.moment_arms[i][pos] * m.max_isometric_force;
                k += 1;
            }
        }
    }
    let nm = prob.n_muscles;
    for (j, act) in prob.acts.iter().enumerate() {
        if !prob.coeff[nm + j].is_empty() {
            prob.coeff[nm + j][0] = act.optimal_force;
        }
    }
    for (c, r) in prob.layout_rows.iter().enumerate() {
        if let Some(r) = r {
            prob.rhs[*r] = tau[c];
        }
    }
}
