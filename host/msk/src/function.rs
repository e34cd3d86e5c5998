//! OpenSim `Function`s of one variable, with first and second derivatives.
//!
//! - `SimmSpline` and `NaturalCubicSpline`: [`CubicSpline`] (Forsythe–Malcolm–Moler and natural
//!   end conditions), in [`stride_lab::signal::spline`] with the other splines;
//! - `LinearFunction` (`coefficients = slope intercept`), `Constant`, `PolynomialFunction`
//!   (`coefficients` highest power first, as OpenSim/SimTK), `MultiplierFunction`
//!   (`scale × function`), `PiecewiseLinearFunction`.

use stride_lab::signal::spline::segment;
pub use stride_lab::signal::spline::{CubicSpline, SplineError};

/// A function of one variable.
#[derive(Clone, Debug)]
pub enum Function {
    Constant(f64),
    Linear {
        slope: f64,
        intercept: f64,
    },
    /// Coefficients, highest power first.
    Polynomial(Vec<f64>),
    Spline(CubicSpline),
    PiecewiseLinear {
        x: Vec<f64>,
        y: Vec<f64>,
    },
    Multiplier {
        scale: f64,
        inner: Box<Function>,
    },
    /// `outer(inner(x))`: a joint axis driven by a coordinate that a coupler constraint makes
    /// a function of another (Rajagopal's patella follows the knee angle).
    Composed {
        outer: Box<Function>,
        inner: Box<Function>,
    },
}

impl Function {
    /// Value, first and second derivative at `x`.
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        match self {
            Function::Constant(c) => (*c, 0.0, 0.0),
            Function::Linear { slope, intercept } => (slope * x + intercept, *slope, 0.0),
            Function::Polynomial(c) => {
                // Horner for value and both derivatives.
                let (mut p, mut d1, mut d2) = (0.0, 0.0, 0.0);
                for &a in c {
                    d2 = d2 * x + 2.0 * d1;
                    d1 = d1 * x + p;
                    p = p * x + a;
                }
                (p, d1, d2)
            }
            Function::Spline(s) => s.eval(x),
            Function::PiecewiseLinear { x: xs, y } => {
                let n = xs.len();
                if n == 1 {
                    return (y[0], 0.0, 0.0);
                }
                let k = segment(xs, x).min(n - 2);
                let s = (y[k + 1] - y[k]) / (xs[k + 1] - xs[k]);
                (y[k] + s * (x - xs[k]), s, 0.0)
            }
            Function::Multiplier { scale, inner } => {
                let (v, d1, d2) = inner.eval(x);
                (scale * v, scale * d1, scale * d2)
            }
            Function::Composed { outer, inner } => {
                let (y, i1, i2) = inner.eval(x);
                let (v, o1, o2) = outer.eval(y);
                (v, o1 * i1, o2 * i1 * i1 + o1 * i2)
            }
        }
    }

    pub fn value(&self, x: f64) -> f64 {
        self.eval(x).0
    }

    /// True if the function does not depend on its argument.
    pub fn is_constant(&self) -> bool {
        match self {
            Function::Constant(_) => true,
            Function::Multiplier { inner, .. } => inner.is_constant(),
            Function::Composed { outer, inner } => outer.is_constant() || inner.is_constant(),
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_derivatives() {
        let p = Function::Polynomial(vec![2.0, -3.0, 1.0]); // 2x² − 3x + 1
        assert_eq!(p.eval(2.0), (3.0, 5.0, 4.0));
    }
}
