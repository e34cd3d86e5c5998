//! OpenSim `Function` elements (the values of joint axes, moving path points and couplers):
//! `Constant`, `LinearFunction`, `PolynomialFunction`, `SimmSpline`, `NaturalCubicSpline`,
//! `PiecewiseLinearFunction` and `MultiplierFunction`; the other function types are errors.

use super::xml::{elements, tag, Parser};
use crate::error::OsimError;
use crate::function::{CubicSpline, Function};
use roxmltree::Node;

impl<'a, 'i> Parser<'a, 'i> {
    /// The function element `n`.
    pub fn function(&self, n: Node<'a, 'i>) -> Result<Function, OsimError> {
        let what = tag(&n);
        Ok(match what {
            "Constant" => Function::Constant(self.num(n, "value")?),
            "LinearFunction" => {
                let c = self.nums(self.req(n, "coefficients")?)?;
                if c.len() != 2 {
                    return Err(
                        self.err(n, "LinearFunction needs 2 coefficients (slope intercept)")
                    );
                }
                Function::Linear {
                    slope: c[0],
                    intercept: c[1],
                }
            }
            "PolynomialFunction" => {
                let c = self.nums(self.req(n, "coefficients")?)?;
                if c.is_empty() {
                    return Err(self.err(n, "PolynomialFunction has no coefficients"));
                }
                Function::Polynomial(c)
            }
            "SimmSpline" | "NaturalCubicSpline" | "PiecewiseLinearFunction" => {
                let x = self.nums(self.req(n, "x")?)?;
                let y = self.nums(self.req(n, "y")?)?;
                if what == "PiecewiseLinearFunction" {
                    if x.is_empty() || x.len() != y.len() || x.windows(2).any(|w| w[1] <= w[0]) {
                        return Err(self.err(
                            n,
                            "PiecewiseLinearFunction needs increasing x and as many y",
                        ));
                    }
                    Function::PiecewiseLinear { x, y }
                } else {
                    let s = if what == "SimmSpline" {
                        CubicSpline::fmm(x, y)
                    } else {
                        CubicSpline::natural(x, y)
                    };
                    Function::Spline(s.map_err(|source| OsimError::Spline {
                        file: self.file.to_path_buf(),
                        line: Some(self.line(n)),
                        context: what.to_string(),
                        source,
                    })?)
                }
            }
            "MultiplierFunction" => {
                let scale = self.num_or(n, "scale", 1.0)?;
                let f = self.req(n, "function")?;
                let inner = elements(f)
                    .next()
                    .ok_or_else(|| self.err(f, "MultiplierFunction has an empty <function>"))?;
                Function::Multiplier {
                    scale,
                    inner: Box::new(self.function(inner)?),
                }
            }
            other => return Err(self.err(n, format!("unsupported function <{other}>"))),
        })
    }

    /// The single function element inside `n` (a TransformAxis or a location holder).
    pub fn inner_function(&self, n: Node<'a, 'i>) -> Result<Option<Function>, OsimError> {
        for c in elements(n) {
            match tag(&c) {
                "Constant"
                | "LinearFunction"
                | "PolynomialFunction"
                | "SimmSpline"
                | "NaturalCubicSpline"
                | "PiecewiseLinearFunction"
                | "MultiplierFunction" => return self.function(c).map(Some),
                "function" => {
                    if let Some(f) = elements(c).next() {
                        return self.function(f).map(Some);
                    }
                }
                "GCVSpline"
                | "StepFunction"
                | "Sine"
                | "PiecewiseConstantFunction"
                | "ExpressionBasedFunction"
                | "MultivariatePolynomialFunction" => {
                    return Err(self.err(c, format!("unsupported function <{}>", tag(&c))))
                }
                _ => {}
            }
        }
        Ok(None)
    }
}
