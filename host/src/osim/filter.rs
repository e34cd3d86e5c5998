//! OpenSim's coordinate processing for inverse dynamics and static optimisation
//! (`InverseDynamicsTool::run`, `Storage::pad`, `Storage::lowpassIIR`, `GCVSplineSet(5, …)` in
//! opensim-core 4.x):
//! 1. pad each column by half its length at both ends with the signal reflected and negated
//!    about the end value (`Signal::Pad`: `2·x₀ − x_k`), times alike;
//! 2. a 3rd-order low-pass Butterworth IIR (bilinear transform with pre-warping,
//!    `ω_a = tan(π f_c T)`), run forwards and then backwards (zero phase; `Signal::LowpassIIR`,
//!    whose first three outputs copy the input);
//! 3. an interpolating quintic spline through the filtered samples (GCVSPL with zero error
//!    variance, Woltring 1986, Adv. Eng. Software 8:104) gives q̇ and q̈.
//!
//! Here step 3 uses a uniform-knot quintic B-spline interpolant; its end conditions differ from
//! GCVSPL's natural ones, which matters only near the padded ends, far from the analysed frames.

/// Reflect-and-negate padding by `pad` samples at each end.
pub fn pad(x: &[f64], pad: usize) -> Vec<f64> {
    let n = x.len();
    let pad = pad.min(n.saturating_sub(1));
    let mut out = Vec::with_capacity(n + 2 * pad);
    for i in 0..pad {
        out.push(2.0 * x[0] - x[pad - i]);
    }
    out.extend_from_slice(x);
    for i in 0..pad {
        out.push(2.0 * x[n - 1] - x[n - 2 - i]);
    }
    out
}

/// Coefficients (b numerator, a denominator with a[0] = 1) of the 3rd-order Butterworth low-pass
/// for sample interval `dt` and cut-off `fc` (Hz).
pub fn butter3(dt: f64, fc: f64) -> ([f64; 4], [f64; 4]) {
    let fc = fc.min(0.49 / dt);
    let wa = (std::f64::consts::PI * fc * dt).tan();
    let (w2, w3) = (wa * wa, wa * wa * wa);
    let den = (1.0 + wa) * (1.0 + wa + w2);
    let b = [w3 / den, 3.0 * w3 / den, 3.0 * w3 / den, w3 / den];
    let a = [
        1.0,
        (3.0 * w3 + 2.0 * w2 - 2.0 * wa - 3.0) / den,
        (3.0 * w3 - 2.0 * w2 - 2.0 * wa + 3.0) / den,
        (wa - 1.0) * (w2 - wa + 1.0) / den,
    ];
    (b, a)
}

fn iir_pass(b: &[f64; 4], a: &[f64; 4], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut y = vec![0.0; n];
    let k = n.min(3);
    y[..k].copy_from_slice(&x[..k]);
    for i in 3..n {
        y[i] = b[0] * x[i] + b[1] * x[i - 1] + b[2] * x[i - 2] + b[3] * x[i - 3]
            - a[1] * y[i - 1]
            - a[2] * y[i - 2]
            - a[3] * y[i - 3];
    }
    y
}

/// Zero-phase (forward–backward) 3rd-order Butterworth low-pass.
pub fn lowpass_iir(x: &[f64], dt: f64, fc: f64) -> Vec<f64> {
    let (b, a) = butter3(dt, fc);
    let mut y = iir_pass(&b, &a, x);
    y.reverse();
    let mut z = iir_pass(&b, &a, &y);
    z.reverse();
    z
}

/// First and second derivatives at the samples of the interpolating quintic spline through
/// uniformly spaced `y` (interval `h`).
///
/// With B-spline coefficients c: `y_i = (c_{i−2} + 26c_{i−1} + 66c_i + 26c_{i+1} + c_{i+2})/120`,
/// `y'_i = (−c_{i−2} − 10c_{i−1} + 10c_{i+1} + c_{i+2})/(24h)`,
/// `y''_i = (c_{i−2} + 2c_{i−1} − 6c_i + 2c_{i+1} + c_{i+2})/(6h²)`; the coefficients beyond the
/// ends continue linearly.
pub fn quintic_derivatives(y: &[f64], h: f64) -> (Vec<f64>, Vec<f64>) {
    let n = y.len();
    if n < 5 {
        // Too short for a quintic: central differences.
        let d1: Vec<f64> = (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                if a == b {
                    0.0
                } else {
                    (y[b] - y[a]) / ((b - a) as f64 * h)
                }
            })
            .collect();
        return (d1, vec![0.0; n]);
    }
    // Pentadiagonal system in c_0..c_{n-1}, with c_{-1} = 2c_0 − c_1, c_{-2} = 3c_0 − 2c_1 and the
    // mirror at the far end. Row i: sum_k m[i][k] c_{i+k-2}, k = 0..5.
    let mut m = vec![[0.0f64; 5]; n];
    let mut r: Vec<f64> = y.iter().map(|v| 120.0 * v).collect();
    for (i, row) in m.iter_mut().enumerate() {
        *row = [1.0, 26.0, 66.0, 26.0, 1.0];
        let _ = i;
    }
    // Fold the outside coefficients.
    m[0] = [0.0, 0.0, 66.0 + 3.0 + 52.0, 26.0 - 2.0 - 26.0, 1.0];
    m[1] = [0.0, 26.0 + 2.0, 66.0 - 1.0, 26.0, 1.0];
    m[n - 1] = [1.0, 26.0 - 2.0 - 26.0, 66.0 + 3.0 + 52.0, 0.0, 0.0];
    m[n - 2] = [1.0, 26.0, 66.0 - 1.0, 26.0 + 2.0, 0.0];
    // Banded Gaussian elimination without pivoting (the matrix is diagonally dominant).
    for i in 0..n {
        let piv = m[i][2];
        for d in 1..=2 {
            if i + d >= n {
                break;
            }
            let f = m[i + d][2 - d] / piv;
            if f == 0.0 {
                continue;
            }
            for k in 0..=2 {
                // m[i][2+k] is c_{i+k}; in row i+d that is index 2 - d + k + ... :
                let col = 2 + k - d; // position of c_{i+k} in row i+d
                m[i + d][col] -= f * m[i][2 + k];
            }
            r[i + d] -= f * r[i];
        }
    }
    let mut c = vec![0.0; n];
    for i in (0..n).rev() {
        let mut s = r[i];
        for k in 1..=2 {
            if i + k < n {
                s -= m[i][2 + k] * c[i + k];
            }
        }
        c[i] = s / m[i][2];
    }
    let cc = |j: isize| -> f64 {
        let nn = n as isize;
        if j < 0 {
            // linear continuation
            c[0] + (j as f64) * (c[1] - c[0])
        } else if j >= nn {
            c[n - 1] + ((j - nn + 1) as f64) * (c[n - 1] - c[n - 2])
        } else {
            c[j as usize]
        }
    };
    let mut d1 = vec![0.0; n];
    let mut d2 = vec![0.0; n];
    for i in 0..n as isize {
        let (cm2, cm1, c0, cp1, cp2) = (cc(i - 2), cc(i - 1), cc(i), cc(i + 1), cc(i + 2));
        d1[i as usize] = (-cm2 - 10.0 * cm1 + 10.0 * cp1 + cp2) / (24.0 * h);
        d2[i as usize] = (cm2 + 2.0 * cm1 - 6.0 * c0 + 2.0 * cp1 + cp2) / (6.0 * h * h);
    }
    (d1, d2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_derivatives_of_a_smooth_signal() {
        let h = 0.01;
        let y: Vec<f64> = (0..300).map(|i| (2.0 * i as f64 * h).sin()).collect();
        let (d1, d2) = quintic_derivatives(&y, h);
        for i in 20..280 {
            let t = i as f64 * h;
            assert!(
                (d1[i] - 2.0 * (2.0 * t).cos()).abs() < 1e-8,
                "{i} {}",
                d1[i]
            );
            assert!(
                (d2[i] + 4.0 * (2.0 * t).sin()).abs() < 1e-6,
                "{i} {}",
                d2[i]
            );
        }
    }

    #[test]
    fn butterworth_gain_at_cutoff_is_half_power_per_pass() {
        // |H(f_c)| = 1/√2 for one pass: check with a long sine after the transient.
        let (dt, fc) = (1.0 / 60.0, 6.0);
        let x: Vec<f64> = (0..6000)
            .map(|i| (2.0 * std::f64::consts::PI * fc * i as f64 * dt).sin())
            .collect();
        let (b, a) = butter3(dt, fc);
        let y = iir_pass(&b, &a, &x);
        let amp = y[3000..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((amp - 0.5f64.sqrt()).abs() < 0.01, "{amp}");
        // DC gain 1.
        assert!(((b.iter().sum::<f64>()) / (a.iter().sum::<f64>()) - 1.0).abs() < 1e-12);
        let p = pad(&[1.0, 2.0, 4.0], 2);
        assert_eq!(p, vec![-2.0, 0.0, 1.0, 2.0, 4.0, 6.0, 7.0]);
    }
}
