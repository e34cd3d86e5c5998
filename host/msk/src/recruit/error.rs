//! Why a frame's recruitment has no optimum, or its problem cannot be written for clarabel.

use clarabel::solver::{DataUpdateError, SolverError, SolverStatus};

/// A recruitment failure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecruitError {
    /// An actuator whose criterion exponent the cones cannot write (only 2 and 3 can be).
    #[error("{actuator}: exponent {exponent}: only 2 and 3 are supported")]
    Exponent { actuator: String, exponent: u32 },
    /// clarabel refused the problem.
    #[error("clarabel setup: {0}")]
    Setup(#[source] SolverError),
    /// clarabel refused a frame's new coefficients (`A`) or generalised forces (`b`).
    #[error("clarabel update_{data}: {source}")]
    Update {
        data: &'static str,
        #[source]
        source: DataUpdateError,
    },
    /// No activations within their bounds balance the frame at `time` (s): clarabel's
    /// certificate of infeasibility, or an actuator alone on its row that cannot carry it.
    #[error("recruitment at t = {time:.4} s: {status}")]
    Infeasible { time: f64, status: SolverStatus },
    /// The solver stopped at `time` (s) without an optimum (iteration limit, numerical trouble).
    #[error("recruitment at t = {time:.4} s: {status}")]
    NotSolved { time: f64, status: SolverStatus },
}

impl RecruitError {
    /// The failure of a frame at `time` that ended with `status`; None if it is solved.
    pub fn of_frame(time: f64, status: SolverStatus) -> Option<Self> {
        use SolverStatus as S;
        match status {
            S::Solved | S::AlmostSolved => None,
            S::PrimalInfeasible
            | S::DualInfeasible
            | S::AlmostPrimalInfeasible
            | S::AlmostDualInfeasible => Some(Self::Infeasible { time, status }),
            _ => Some(Self::NotSolved { time, status }),
        }
    }
}
