//! The BROAD orientation error metric (Laidig et al. 2021), as DESIGN.md defines it.
//!
//! Per sample, with estimate and reference normalised (both sensor-to-ENU), the error quaternion
//! in the earth frame is `q_err = q_est ⊗ q_ref⁻¹`; `total = 2·acos|w|`,
//! `heading = 2·atan(|z|/|w|)`, `inclination = 2·acos(√(w²+z²))`. A trial's figure is the RMSE
//! over the samples where `movement` is true and the reference is not NaN, in degrees.

/// A quaternion (w, x, y, z) in f64.
pub type Q = [f64; 4];

/// Hamilton product `a ⊗ b`.
pub fn mul(a: Q, b: Q) -> Q {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

pub fn conj(q: Q) -> Q {
    [q[0], -q[1], -q[2], -q[3]]
}

/// The unit quaternion, or `None` if it is zero or not finite.
pub fn normalize(q: Q) -> Option<Q> {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n.is_finite() && n > 1e-12 {
        Some([q[0] / n, q[1] / n, q[2] / n, q[3] / n])
    } else {
        None
    }
}

/// Error angles of one sample, radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorAngles {
    pub total: f64,
    pub heading: f64,
    pub inclination: f64,
}

/// The earth-frame error quaternion `q_est ⊗ q_ref⁻¹` of normalised inputs.
pub fn error_quat(est: Q, reference: Q) -> Option<Q> {
    Some(mul(normalize(est)?, conj(normalize(reference)?)))
}

/// The three error angles of an error quaternion, radians.
pub fn error_angles(e: Q) -> ErrorAngles {
    let (w, z) = (e[0].abs(), e[3]);
    ErrorAngles {
        total: 2.0 * w.min(1.0).acos(),
        heading: 2.0 * (z.abs() / w).atan(),
        inclination: 2.0 * (w * w + z * z).sqrt().min(1.0).acos(),
    }
}

/// RMSE of a trial, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrialError {
    pub total: f64,
    pub heading: f64,
    pub inclination: f64,
    /// Samples scored.
    pub samples: usize,
}

/// The signed heading of an error quaternion (its twist about earth z), radians.
fn signed_heading(e: Q) -> f64 {
    let (w, z) = if e[0] < 0.0 {
        (-e[0], -e[3])
    } else {
        (e[0], e[3])
    };
    2.0 * z.atan2(w)
}

/// Scores one trial. With `remove_heading_offset` (for 6D filters, which have no absolute
/// heading), one constant heading offset — the circular mean of the signed heading error over
/// the scored samples — is removed from the estimate first: `q_est ← q_z(−ψ̄) ⊗ q_est`.
/// Inclination does not change by it.
pub fn trial_error(
    est: &[Q],
    reference: &[Q],
    movement: &[bool],
    remove_heading_offset: bool,
) -> TrialError {
    let scored: Vec<Q> = est
        .iter()
        .zip(reference)
        .zip(movement)
        .filter(|((_, r), &m)| m && r.iter().all(|v| !v.is_nan()))
        .map(|((&e, &r), _)| error_quat(e, r).unwrap_or([f64::NAN; 4]))
        .collect();
    let offset = if remove_heading_offset {
        let (s, c) = scored
            .iter()
            .map(|&e| signed_heading(e))
            .fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
        s.atan2(c)
    } else {
        0.0
    };
    let undo = [(0.5 * offset).cos(), 0.0, 0.0, -(0.5 * offset).sin()];
    let (mut t, mut h, mut i) = (0.0, 0.0, 0.0);
    for &e in &scored {
        let e = if remove_heading_offset {
            mul(undo, e)
        } else {
            e
        };
        let a = error_angles(e);
        t += a.total * a.total;
        h += a.heading * a.heading;
        i += a.inclination * a.inclination;
    }
    let n = scored.len();
    let rmse = |s: f64| {
        if n == 0 {
            f64::NAN
        } else {
            (s / n as f64).sqrt().to_degrees()
        }
    };
    TrialError {
        total: rmse(t),
        heading: rmse(h),
        inclination: rmse(i),
        samples: n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis_angle(axis: [f64; 3], deg: f64) -> Q {
        let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        let h = 0.5 * deg.to_radians();
        let s = h.sin() / n;
        [h.cos(), axis[0] * s, axis[1] * s, axis[2] * s]
    }

    #[test]
    fn a_pure_heading_error_is_all_heading() {
        let r = axis_angle([0.3, -0.5, 0.8], 70.0);
        let est = mul(axis_angle([0.0, 0.0, 1.0], 5.0), r);
        let a = error_angles(error_quat(est, r).unwrap_or_default());
        assert!((a.total.to_degrees() - 5.0).abs() < 1e-6);
        assert!((a.heading.to_degrees() - 5.0).abs() < 1e-6);
        assert!(a.inclination.to_degrees().abs() < 1e-5);
    }

    #[test]
    fn a_pure_tilt_error_is_all_inclination_and_signs_do_not_matter() {
        let r = axis_angle([1.0, 2.0, 3.0], 140.0);
        let est = mul(axis_angle([1.0, 1.0, 0.0], 3.0), r);
        let neg = est.map(|v| -v);
        for e in [est, neg] {
            let a = error_angles(error_quat(e, r.map(|v| 2.0 * v)).unwrap_or_default());
            assert!((a.total.to_degrees() - 3.0).abs() < 1e-6, "{a:?}");
            assert!((a.inclination.to_degrees() - 3.0).abs() < 1e-6);
            assert!(a.heading.to_degrees().abs() < 1e-5);
        }
    }

    #[test]
    fn rmse_skips_unscored_and_nan_samples_and_removes_a_heading_offset() {
        let r = axis_angle([0.0, 1.0, 0.0], 30.0);
        // Heading error 10° everywhere, plus a 4° tilt on half the samples.
        let yaw = axis_angle([0.0, 0.0, 1.0], 10.0);
        let tilt = axis_angle([1.0, 0.0, 0.0], 4.0);
        let est = vec![
            mul(yaw, r),
            mul(mul(yaw, tilt), r),
            mul(yaw, r),
            mul(yaw, r),
            [1.0, 0.0, 0.0, 0.0],
        ];
        let reference = vec![r, r, [f64::NAN; 4], r, r];
        let movement = vec![true, true, true, true, false];
        let e = trial_error(&est, &reference, &movement, false);
        assert_eq!(e.samples, 3);
        assert!((e.heading - 10.0).abs() < 0.05, "{e:?}");
        assert!(
            (e.inclination - (16.0f64 / 3.0).sqrt()).abs() < 1e-6,
            "{e:?}"
        );
        let e6 = trial_error(&est, &reference, &movement, true);
        assert!(e6.heading < 0.05, "{e6:?}");
        assert!((e6.inclination - e.inclination).abs() < 1e-9);
        assert!((e6.total - e.inclination).abs() < 0.05, "{e6:?}");
    }
}
