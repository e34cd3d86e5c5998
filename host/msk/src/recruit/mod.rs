//! Muscle recruitment (static optimisation): with activations `a_i = f_i / N_i` of muscles and
//! coordinate actuators, minimise `Σ A_i |a_i|^p` subject to the equilibrium of every actuated
//! coordinate and the activations' bounds (OpenSim's StaticOptimization).
//!
//! - [`problem`]: the problem as callers state it ([`Actuator`], [`Layout`], [`ConeForm`]);
//! - [`recruiter`]: [`Recruiter`], frame after frame, split into independent components, each a
//!   kept conic program; its [`Solution`];
//! - [`components`]: the problem's independent components;
//! - [`conic`]: one component as a clarabel conic program (power or second-order cones),
//!   updated in place each frame;
//! - [`dual`]: [`DualRecruiter`], Newton's method on the dual for problems of few rows;
//! - [`error`]: [`RecruitError`]: what cannot be set up, and frames without an optimum.

pub mod components;
pub mod conic;
pub mod dual;
pub mod error;
pub mod problem;
pub mod recruiter;

pub use clarabel::solver::SolverStatus;
pub use dual::{DualRecruiter, DualSolution};
pub use error::RecruitError;
pub use problem::{Actuator, ConeForm, Layout};
pub use recruiter::{Recruiter, Solution};
