//! Derivatives at the knots of the interpolating quintic spline through evenly spaced samples:
//! the spline OpenSim fits with `GCVSplineSet(5, …)` at zero error variance (GCVSPL, Woltring
//! 1986, *Adv. Eng. Software* 8:104); here a uniform-knot quintic B-spline interpolant whose end
//! conditions differ from GCVSPL's natural ones only near the padded ends.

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
}
