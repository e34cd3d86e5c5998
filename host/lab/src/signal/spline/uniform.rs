//! A natural cubic spline through evenly spaced samples ([`UniformSpline`]), to sample a signal
//! between its knots (the simulator's marker trajectories).
//!
//! The same spline as [`super::CubicSpline::natural`] on evenly spaced knots, but not the same
//! arithmetic: this one solves for the second derivatives with the uniform system
//! (`m[i-1] + 4 m[i] + m[i+1] = 6 Δ²y / h²`) and evaluates in the symmetric form, the other for
//! half the second derivatives with the general tridiagonal system and evaluates a polynomial in
//! `x − x_k`; outside the knots this one holds the end values, the other continues the end
//! cubics. Their figures differ in the last bits (and beyond the ends), so both are kept: the
//! simulator's virtual IMUs, and through them `stride eval kinetics`, are made with this one.

/// A natural cubic spline through evenly spaced knots (C², so what is sampled from it has
/// continuous first and second derivatives); outside the knots it holds the end values.
#[derive(Clone, Debug)]
pub struct UniformSpline {
    t0: f64,
    h: f64,
    y: Vec<f64>,
    m: Vec<f64>, // second derivatives
}

impl UniformSpline {
    pub fn new(t0: f64, h: f64, y: Vec<f64>) -> UniformSpline {
        let n = y.len();
        let mut m = vec![0.0; n];
        if n >= 3 {
            // Tridiagonal system for natural end conditions (Thomas algorithm).
            let mut c = vec![0.0; n];
            let mut d = vec![0.0; n];
            for i in 1..n - 1 {
                let rhs = 6.0 * (y[i + 1] - 2.0 * y[i] + y[i - 1]) / (h * h);
                let denom = 4.0 - c[i - 1];
                c[i] = 1.0 / denom;
                d[i] = (rhs - d[i - 1]) / denom;
            }
            for i in (1..n - 1).rev() {
                m[i] = d[i] - c[i] * m[i + 1];
            }
        }
        UniformSpline { t0, h, y, m }
    }

    pub fn eval(&self, t: f64) -> f64 {
        let n = self.y.len();
        let u = ((t - self.t0) / self.h).clamp(0.0, (n - 1) as f64);
        let i = (u.floor() as usize).min(n - 2);
        let s = u - i as f64;
        let (a, b) = (1.0 - s, s);
        let h2 = self.h * self.h;
        a * self.y[i]
            + b * self.y[i + 1]
            + ((a * a * a - a) * self.m[i] + (b * b * b - b) * self.m[i + 1]) * h2 / 6.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_spline_passes_through_its_knots_and_is_natural() {
        let y: Vec<f64> = (0..20).map(|i| ((i as f64) * 0.3).sin()).collect();
        let s = UniformSpline::new(1.0, 0.1, y.clone());
        for (i, v) in y.iter().enumerate() {
            assert!((s.eval(1.0 + 0.1 * i as f64) - v).abs() < 1e-12);
        }
        // A straight line is reproduced exactly between the knots (natural ends, m = 0).
        let line = UniformSpline::new(0.0, 0.5, (0..8).map(|i| 2.0 * i as f64 - 1.0).collect());
        assert!((line.eval(1.25) - 4.0).abs() < 1e-12);
        // Outside the knots the spline holds its end values.
        assert_eq!(line.eval(-3.0), -1.0);
    }
}
