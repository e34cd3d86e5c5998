//! Interpolating cubic splines on knots at any spacing ([`CubicSpline`]), with first and second
//! derivatives: OpenSim's `SimmSpline` and `NaturalCubicSpline`, and the splines through
//! external-load and coordinate columns over time.
//!
//! - `SimmSpline` ([`CubicSpline::fmm`]): the cubic spline of Forsythe, Malcolm & Moler
//!   (*Computer Methods for Mathematical Computations*, 1977, `spline`): interpolating, with end
//!   conditions that match the third derivative at each end to that of the cubic through the four
//!   end points; beyond the ends it continues the end segment's cubic (OpenSim's SimmSpline does
//!   the same; it is **not** a natural spline). Two points give a line, three points a
//!   parabola-like fit with zero end third-derivative conditions.
//! - `NaturalCubicSpline` ([`CubicSpline::natural`]): zero second derivative at both ends.
//!
//! On evenly spaced knots the natural one is the spline [`super::UniformSpline`] computes, but
//! not with the same arithmetic (this one solves the general tridiagonal system for half the
//! second derivatives and continues the end cubics beyond the knots; that one solves the uniform
//! system and holds the end values): their figures differ in the last bits, so each keeps its
//! callers (see [`super::uniform`]).

/// Points that make no spline.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SplineError {
    #[error("x has {x} values but y has {y}")]
    Lengths { x: usize, y: usize },
    #[error("a spline needs at least one point")]
    Empty,
    /// `x[index]` is not above `x[index − 1]`.
    #[error("spline x values must be strictly increasing")]
    NotIncreasing { index: usize },
    #[error("spline values must be finite")]
    NotFinite,
    #[error("singular spline system")]
    Singular,
}

/// Index k of the segment [x_k, x_{k+1}] holding `x` (0 below the range, n-1 above it).
pub fn segment(xs: &[f64], x: f64) -> usize {
    let n = xs.len();
    if x <= xs[0] {
        return 0;
    }
    if x >= xs[n - 1] {
        return n - 1;
    }
    // partition_point: first index with xs[i] > x.
    xs.partition_point(|&v| v <= x).saturating_sub(1)
}

/// Piecewise cubic `y_k + b_k d + c_k d² + d_k d³`, d = x − x_k.
#[derive(Clone, Debug)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
}

impl CubicSpline {
    /// Forsythe–Malcolm–Moler end conditions (OpenSim's SimmSpline).
    pub fn fmm(x: Vec<f64>, y: Vec<f64>) -> Result<Self, SplineError> {
        Self::build(x, y, false)
    }

    /// Natural end conditions (zero second derivative).
    pub fn natural(x: Vec<f64>, y: Vec<f64>) -> Result<Self, SplineError> {
        Self::build(x, y, true)
    }

    fn build(x: Vec<f64>, y: Vec<f64>, natural: bool) -> Result<Self, SplineError> {
        let n = x.len();
        if n != y.len() {
            return Err(SplineError::Lengths { x: n, y: y.len() });
        }
        if n == 0 {
            return Err(SplineError::Empty);
        }
        if let Some(index) = x
            .windows(2)
            .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(SplineError::NotIncreasing { index: index + 1 });
        }
        if x.iter().chain(y.iter()).any(|v| !v.is_finite()) {
            return Err(SplineError::NotFinite);
        }
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut d = vec![0.0; n];
        if n == 1 {
            return Ok(Self { x, y, b, c, d });
        }
        if n == 2 {
            let s = (y[1] - y[0]) / (x[1] - x[0]);
            b[0] = s;
            b[1] = s;
            return Ok(Self { x, y, b, c, d });
        }
        let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
        let slope: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
        // Unknowns sigma_i = s''(x_i)/6 ... we solve for m_i = s''(x_i)/2 (= c_i) directly with a
        // tridiagonal system  h_{i-1} m_{i-1} + 2(h_{i-1}+h_i) m_i + h_i m_{i+1} = 3 (slope_i − slope_{i−1}).
        let mut diag = vec![0.0; n];
        let mut lower = vec![0.0; n]; // coefficient of m_{i-1} in row i
        let mut upper = vec![0.0; n]; // coefficient of m_{i+1} in row i
        let mut rhs = vec![0.0; n];
        for i in 1..n - 1 {
            lower[i] = h[i - 1];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            upper[i] = h[i];
            rhs[i] = 3.0 * (slope[i] - slope[i - 1]);
        }
        if natural {
            diag[0] = 1.0;
            diag[n - 1] = 1.0;
        } else {
            // FMM: the third derivative at each end equals that of the cubic interpolating the
            // four end points (third divided difference × 6); with fewer than 4 points, zero.
            //   (m_1 − m_0)/h_0 = (3/... ) → row:  −h_0 m_0 + h_0 m_1 = h_0² · D3_start · 3
            // where D3 is the third divided difference (s''' = 6 D3, and s''' = 2(m_1−m_0)/h_0).
            let (d3s, d3e) = if n > 3 {
                let dd2 = |i: usize| (slope[i + 1] - slope[i]) / (x[i + 2] - x[i]);
                let s = (dd2(1) - dd2(0)) / (x[3] - x[0]);
                let e = (dd2(n - 3) - dd2(n - 4)) / (x[n - 1] - x[n - 4]);
                (s, e)
            } else {
                (0.0, 0.0)
            };
            diag[0] = -h[0];
            upper[0] = h[0];
            rhs[0] = 3.0 * h[0] * h[0] * d3s;
            lower[n - 1] = h[n - 2];
            diag[n - 1] = -h[n - 2];
            rhs[n - 1] = -3.0 * h[n - 2] * h[n - 2] * d3e;
        }
        // Thomas algorithm.
        let mut cp = vec![0.0; n];
        let mut dp = vec![0.0; n];
        cp[0] = upper[0] / diag[0];
        dp[0] = rhs[0] / diag[0];
        for i in 1..n {
            let den = diag[i] - lower[i] * cp[i - 1];
            if den == 0.0 || !den.is_finite() {
                return Err(SplineError::Singular);
            }
            cp[i] = upper[i] / den;
            dp[i] = (rhs[i] - lower[i] * dp[i - 1]) / den;
        }
        c[n - 1] = dp[n - 1];
        for i in (0..n - 1).rev() {
            c[i] = dp[i] - cp[i] * c[i + 1];
        }
        for i in 0..n - 1 {
            b[i] = slope[i] - h[i] * (c[i + 1] + 2.0 * c[i]) / 3.0;
            d[i] = (c[i + 1] - c[i]) / (3.0 * h[i]);
        }
        // Last point: derivative of the last segment at its end, and the same cubic beyond it.
        let k = n - 2;
        b[n - 1] = b[k] + h[k] * (2.0 * c[k] + 3.0 * h[k] * d[k]);
        d[n - 1] = d[k];
        Ok(Self { x, y, b, c, d })
    }

    /// Value, first and second derivative.
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        let k = segment(&self.x, x);
        let dx = x - self.x[k];
        let (b, c, d) = (self.b[k], self.c[k], self.d[k]);
        (
            self.y[k] + dx * (b + dx * (c + dx * d)),
            b + dx * (2.0 * c + 3.0 * dx * d),
            2.0 * c + 6.0 * dx * d,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmm_spline_reproduces_a_cubic_exactly() {
        // The FMM end conditions are exact for cubics (natural ones are not).
        let f = |x: f64| 0.5 * x * x * x - x * x + 2.0 * x - 1.0;
        let xs: Vec<f64> = vec![-2.0, -1.3, -0.2, 0.5, 1.1, 2.7, 3.0];
        let ys: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
        let s = CubicSpline::fmm(xs, ys).unwrap();
        for i in 0..=50 {
            let x = -2.5 + i as f64 * 0.12;
            let (v, d1, d2) = s.eval(x);
            assert!((v - f(x)).abs() < 1e-10, "x={x} v={v} f={}", f(x));
            assert!((d1 - (1.5 * x * x - 2.0 * x + 2.0)).abs() < 1e-9);
            assert!((d2 - (3.0 * x - 2.0)).abs() < 1e-8);
        }
    }

    #[test]
    fn natural_spline_has_zero_end_curvature_and_interpolates() {
        let xs = vec![0.0, 1.0, 2.5, 3.0];
        let ys = vec![1.0, -1.0, 2.0, 0.5];
        let s = CubicSpline::natural(xs.clone(), ys.clone()).unwrap();
        for (x, y) in xs.iter().zip(&ys) {
            assert!((s.eval(*x).0 - y).abs() < 1e-12);
        }
        assert!(s.eval(0.0).2.abs() < 1e-12);
        assert!(s.eval(3.0).2.abs() < 1e-9);
    }

    #[test]
    fn two_point_spline_is_a_line_and_repeated_knots_are_refused() {
        let s = CubicSpline::fmm(vec![0.0, 2.0], vec![1.0, 5.0]).unwrap();
        assert_eq!(s.eval(3.0), (7.0, 2.0, 0.0));
        assert!(matches!(
            CubicSpline::fmm(vec![0.0, 0.0], vec![1.0, 2.0]),
            Err(SplineError::NotIncreasing { index: 1 })
        ));
    }
}
