//! The recruitment problem as its callers state it: the actuators (the equilibrium rows each
//! acts on, its bounds, weight and exponent), the layout every frame shares, and how the cubic
//! criterion is written as cones.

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

/// Per equilibrium row, the reciprocal of its largest coefficient's magnitude (1 for a row
/// without any): `rows` gives each actuator's rows, `coeff` its coefficients on them. Scaling
/// each row by it leaves the solution unchanged and brings every row to order one.
pub(super) fn row_scales<'r>(
    rows: impl Iterator<Item = &'r [usize]>,
    coeff: &[Vec<f64>],
    scale: &mut [f64],
) {
    scale.iter_mut().for_each(|s| *s = 0.0);
    for (a, c) in rows.zip(coeff) {
        for (&r, &v) in a.iter().zip(c) {
            scale[r] = scale[r].max(v.abs());
        }
    }
    scale
        .iter_mut()
        .for_each(|s| *s = if *s > 0.0 { 1.0 / *s } else { 1.0 });
}
