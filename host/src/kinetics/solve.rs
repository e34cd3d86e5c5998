//! One frame's recruitment: the widened problem by the dual Newton method first, the bounded one
//! when the widened optimum leaves the residuals' limits, the conic program when the dual method
//! does not converge, and the reserves when nothing else balances the frame.

use super::actuators::reserve_layout;
use super::error::KineticsError;
use super::problem::Problem;
use stride_msk::recruit::{DualRecruiter, Layout, Recruiter, Solution};

/// Solves one frame; if the bounded residuals cannot balance it, solves again with their bounds
/// widened a hundredfold (same weight) and reports the frame. Each problem goes to the dual
/// Newton method first (exact, and fast with few rows), and to the conic program only if that
/// does not converge.
pub(super) fn solve_frame(prob: &mut Problem) -> Result<(Vec<f64>, Option<String>), KineticsError> {
    // The problem with the residuals' bounds widened first: when its optimum keeps them within
    // their limits it is the bounded problem's optimum too. Otherwise the bounded problem is
    // solved; if it cannot be balanced (no convergence), the widened optimum is reported.
    // Widened: residuals to a hundred times their limits, muscles and contacts to ten times
    // their strength (a frame the model's muscles cannot carry then still loads the feet, with
    // the overload visible in the activations, rather than hanging the body on the residuals).
    let wide = prob.wide_layout.get_or_insert_with(|| {
        let mut layout = prob.layout.clone();
        for a in layout.actuators.iter_mut() {
            if a.name.starts_with("residual_") {
                a.lower *= 100.0;
                a.upper *= 100.0;
            } else if a.upper.is_finite() {
                a.upper *= 10.0;
            }
        }
        layout
    });
    let dual_wide = prob
        .dual_wide
        .get_or_insert_with(|| DualRecruiter::new(wide.clone()));
    dual_wide.prior = prob.prior.clone();
    let dw = dual_wide.solve(&prob.coeff, &prob.rhs);
    if dw.converged {
        prob.reserve_run = false;
        let within = prob
            .layout
            .actuators
            .iter()
            .zip(&dw.activations)
            .all(|(a, x)| *x >= a.lower - 1e-9 && *x <= a.upper + 1e-9);
        prob.dual_frames += 1;
        if within {
            return Ok((dw.activations, None));
        }
        let dual = prob.dual.get_or_insert_with(|| {
            let mut d = DualRecruiter::new(prob.layout.clone());
            // Warm-started, a feasible frame converges in about ten iterations; many more mean
            // the bounded residuals cannot balance it.
            d.max_iterations = 30;
            d
        });
        dual.prior = prob.prior.clone();
        let d = dual.solve(&prob.coeff, &prob.rhs);
        if d.converged {
            return Ok((d.activations, None));
        }
        return Ok((
            dw.activations,
            Some("residuals beyond their limits or muscles beyond their strength".to_string()),
        ));
    }
    // Not balanced by the widened problem's dual: the conic program decides whether the
    // widened problem has a solution at all. One that has none leaves a coordinate the
    // muscles cannot move one way (a swing foot's eversion on a model without evertors), and
    // the same problem with the reserves opened is solved instead. Such frames come in runs:
    // while one lasts, the reserves are opened at once, by the dual method.
    let wide = wide.clone();
    if prob.reserve_run {
        if let Some(x) = solve_with_reserves_dual(prob, &wide) {
            return Ok(x);
        }
    }
    prob.conic_frames += 1;
    let s2 = solve_conic(&mut prob.fallback, || wide.clone(), &prob.coeff, &prob.rhs)?;
    if s2.ok {
        prob.reserve_run = false;
        return Ok((
            s2.activations,
            Some("residuals beyond their limits or muscles beyond their strength".to_string()),
        ));
    }
    if let Some(x) = solve_with_reserves_dual(prob, &wide) {
        return Ok(x);
    }
    let s3 = solve_conic(
        &mut prob.reserve_solver,
        || reserve_layout(&wide),
        &prob.coeff,
        &prob.rhs,
    )?;
    prob.reserve_run = s3.ok;
    let msg = if s3.ok {
        RESERVE_MESSAGE.to_string()
    } else {
        format!("recruitment failed: {} ({})", s3.status, s2.status)
    };
    Ok((s3.activations, Some(msg)))
}

/// One frame by the conic program kept in `slot`, built from `layout` on first use.
fn solve_conic(
    slot: &mut Option<Recruiter>,
    layout: impl FnOnce() -> Layout,
    coeff: &[Vec<f64>],
    rhs: &[f64],
) -> Result<Solution, KineticsError> {
    let r = match slot {
        Some(r) => r,
        None => {
            slot.insert(Recruiter::new(layout(), coeff, rhs).map_err(KineticsError::Recruitment)?)
        }
    };
    r.solve(coeff, rhs).map_err(KineticsError::Recruitment)
}

/// What a frame whose recruitment needed the reserves reports.
const RESERVE_MESSAGE: &str = "the muscles cannot balance it: reserve actuators used";

/// The widened problem with the reserves opened, by the dual method; None if it does not
/// converge. Marks the run of reserve frames as going on if it does.
fn solve_with_reserves_dual(
    prob: &mut Problem,
    wide: &Layout,
) -> Option<(Vec<f64>, Option<String>)> {
    let dual = prob
        .reserve_dual
        .get_or_insert_with(|| DualRecruiter::new(reserve_layout(wide)));
    dual.prior = prob.prior.clone();
    let d = dual.solve(&prob.coeff, &prob.rhs);
    prob.reserve_run = d.converged;
    d.converged.then(|| {
        prob.dual_frames += 1;
        (d.activations, Some(RESERVE_MESSAGE.to_string()))
    })
}
