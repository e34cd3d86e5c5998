//! Static optimisation frame after frame ([`Recruiter`]): the problem split into its independent
//! components, each solved on its own (alone on a row in closed form, on no row at its bound
//! nearest zero, otherwise as a kept conic program), upper bounds added only when a solution
//! exceeds them.

use super::components::components;
use super::conic::Instance;
use super::error::RecruitError;
use super::problem::{Actuator, Layout};
use clarabel::solver::SolverStatus;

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

/// One frame's activations and how its solve ended.
#[derive(Debug, Clone)]
pub struct Solution {
    pub activations: Vec<f64>,
    /// How the frame's solve ended (the worst of its components').
    pub status: SolverStatus,
    /// Solved (to full or reduced accuracy).
    pub ok: bool,
}

impl Solution {
    /// The failure of this frame, at `time` (s), if it is not solved.
    pub fn failure(&self, time: f64) -> Option<RecruitError> {
        RecruitError::of_frame(time, self.status)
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

    /// Solves the block; writes its activations, returns (iterations, status).
    fn solve(
        &mut self,
        coeff: &[Vec<f64>],
        tau: &[f64],
        x: &mut [f64],
    ) -> Result<(u32, SolverStatus), RecruitError> {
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

/// The worse of two statuses: solved, then solved to reduced accuracy, then anything else.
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
    pub fn new(layout: Layout, coeff: &[Vec<f64>], tau: &[f64]) -> Result<Self, RecruitError> {
        for a in &layout.actuators {
            let exponent = a.exponent_in(layout.exponent);
            if !matches!(exponent, 2 | 3) {
                return Err(RecruitError::Exponent {
                    actuator: a.name.clone(),
                    exponent,
                });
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
    pub fn solve(&mut self, coeff: &[Vec<f64>], tau: &[f64]) -> Result<Solution, RecruitError> {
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
            status,
            ok,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::dual::DualRecruiter;
    use super::super::problem::ConeForm;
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
        assert!(
            matches!(&err, RecruitError::Exponent { actuator, exponent: 4 } if actuator == "b"),
            "{err}"
        );
        assert!(err.to_string().contains("b: exponent 4"), "{err}");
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
        assert!(
            matches!(s.failure(0.5), Some(RecruitError::Infeasible { time, .. }) if time == 0.5),
            "{:?}",
            s.status
        );
    }
}
