//! OpenSim's one-argument functions (`Constant`, `LinearFunction`, `PolynomialFunction`,
//! `SimmSpline`, `MultiplierFunction`), evaluated with their first and second derivatives.
//!
//! `SimmSpline` is the cubic spline of SIMM that OpenSim 4.6 evaluates
//! (`OpenSim/Common/SimmSpline.cpp`): the Forsythe-Malcolm-Moler end conditions (the third
//! derivative at each end matches that of the cubic through the four end points), knot spacings
//! floored at `1e-7`, a value at a knot within `2e-13` returned exactly, and linear extrapolation
//! with the end slope outside the knots. OpenSim 4.6 has no `NaturalCubicSpline` class, so the
//! reader lists that element as not understood rather than guess at it.

/// A function of one variable as OpenSim's `TransformAxis`, `MultiplierFunction` and moving path
/// points use it. Units are those of the property it sets (radians or metres).
#[derive(Debug, Clone, PartialEq)]
pub enum Function {
    /// `Constant`: `f(x) = value`.
    Constant(f64),
    /// `LinearFunction`: `f(x) = slope * x + intercept` (OpenSim's `coefficients` = slope,
    /// intercept).
    Linear {
        /// Slope.
        slope: f64,
        /// Intercept.
        intercept: f64,
    },
    /// `PolynomialFunction`: coefficients from the highest power to the constant term, as
    /// OpenSim writes them.
    Polynomial(Vec<f64>),
    /// `SimmSpline` through the knots.
    SimmSpline(SimmSpline),
    /// `MultiplierFunction`: `scale * f(x)`.
    Multiplier {
        /// The function scaled.
        function: Box<Function>,
        /// The scale factor.
        scale: f64,
    },
}

impl Function {
    /// The identity `f(x) = x`, used by joints whose coordinates drive an axis directly.
    pub fn identity() -> Self {
        Function::Linear {
            slope: 1.0,
            intercept: 0.0,
        }
    }

    /// `f(x)`.
    pub fn value(&self, x: f64) -> f64 {
        self.eval(x).0
    }

    /// `(f(x), f'(x), f''(x))`.
    pub fn eval(&self, x: f64) -> (f64, f64, f64) {
        match self {
            Function::Constant(v) => (*v, 0.0, 0.0),
            Function::Linear { slope, intercept } => (slope * x + intercept, *slope, 0.0),
            Function::Polynomial(c) => {
                // Horner's scheme for the value and both derivatives at once.
                let (mut p, mut d1, mut d2) = (0.0, 0.0, 0.0);
                for &a in c {
                    d2 = d2 * x + 2.0 * d1;
                    d1 = d1 * x + p;
                    p = p * x + a;
                }
                (p, d1, d2)
            }
            Function::SimmSpline(s) => s.eval(x),
            Function::Multiplier { function, scale } => {
                let (v, d1, d2) = function.eval(x);
                (scale * v, scale * d1, scale * d2)
            }
        }
    }
}

/// SIMM's cubic spline as OpenSim 4.6 builds it: knots `x` (increasing) and values `y`, with the
/// polynomial coefficients of each interval.
#[derive(Debug, Clone, PartialEq)]
pub struct SimmSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
}

/// Floor of a knot spacing (OpenSim's `TINY_NUMBER`).
const TINY_NUMBER: f64 = 1e-7;
/// Tolerance of "at an end knot" (OpenSim's `ROUNDOFF_ERROR`).
const ROUNDOFF_ERROR: f64 = 2e-13;

impl SimmSpline {
    /// The spline through `(x[i], y[i])`; `None` unless there are at least two knots of equal
    /// count. Knots must increase (OpenSim does not check; neither does this).
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Option<Self> {
        let n = x.len();
        if n < 2 || y.len() != n {
            return None;
        }
        let (mut b, mut c, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        if n == 2 {
            let t = TINY_NUMBER.max(x[1] - x[0]);
            b[0] = (y[1] - y[0]) / t;
            b[1] = b[0];
            return Some(Self { x, y, b, c, d });
        }
        let nm1 = n - 1;
        let nm2 = n - 2;
        // Tridiagonal system: b diagonal, d off-diagonal, c right-hand side.
        d[0] = TINY_NUMBER.max(x[1] - x[0]);
        c[1] = (y[1] - y[0]) / d[0];
        for i in 1..nm1 {
            d[i] = TINY_NUMBER.max(x[i + 1] - x[i]);
            b[i] = 2.0 * (d[i - 1] + d[i]);
            c[i + 1] = (y[i + 1] - y[i]) / d[i];
            c[i] = c[i + 1] - c[i];
        }
        // End conditions: third derivatives at the ends from divided differences.
        b[0] = -d[0];
        b[nm1] = -d[nm2];
        c[0] = 0.0;
        c[nm1] = 0.0;
        if n > 3 {
            let d31 = TINY_NUMBER.max(x[3] - x[1]);
            let d20 = TINY_NUMBER.max(x[2] - x[0]);
            let d1 = TINY_NUMBER.max(x[nm1] - x[n - 3]);
            let d2 = TINY_NUMBER.max(x[nm2] - x[n - 4]);
            let d30 = TINY_NUMBER.max(x[3] - x[0]);
            let d3 = TINY_NUMBER.max(x[nm1] - x[n - 4]);
            c[0] = c[2] / d31 - c[1] / d20;
            c[nm1] = c[nm2] / d1 - c[n - 3] / d2;
            c[0] = c[0] * d[0] * d[0] / d30;
            c[nm1] = -c[nm1] * d[nm2] * d[nm2] / d3;
        }
        for i in 1..n {
            let t = d[i - 1] / b[i - 1];
            b[i] -= t * d[i - 1];
            c[i] -= t * c[i - 1];
        }
        c[nm1] /= b[nm1];
        for i in (0..nm1).rev() {
            c[i] = (c[i] - d[i] * c[i + 1]) / b[i];
        }
        b[nm1] = (y[nm1] - y[nm2]) / d[nm2] + d[nm2] * (c[nm2] + 2.0 * c[nm1]);
        for i in 0..nm1 {
            b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i]);
            d[i] = (c[i + 1] - c[i]) / d[i];
            c[i] *= 3.0;
        }
        c[nm1] *= 3.0;
        d[nm1] = d[nm2];
        Some(Self { x, y, b, c, d })
    }

    /// The knots.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The values at the knots.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// `(f(x), f'(x), f''(x))` as OpenSim's `calcValue` and `calcDerivative` give them.
    pub fn eval(&self, at: f64) -> (f64, f64, f64) {
        let n = self.x.len();
        let (x, y, b, c, d) = (&self.x, &self.y, &self.b, &self.c, &self.d);
        if at < x[0] {
            return (y[0] + (at - x[0]) * b[0], b[0], 0.0);
        }
        if at > x[n - 1] {
            return (y[n - 1] + (at - x[n - 1]) * b[n - 1], b[n - 1], 0.0);
        }
        if (at - x[0]).abs() <= ROUNDOFF_ERROR {
            return (y[0], b[0], 2.0 * c[0]);
        }
        if (at - x[n - 1]).abs() <= ROUNDOFF_ERROR {
            return (y[n - 1], b[n - 1], 2.0 * c[n - 1]);
        }
        let k = if n < 3 {
            0
        } else {
            // OpenSim's bisection, which stops at the first interval [x_k, x_k+1] holding `at`.
            let (mut i, mut j) = (0usize, n);
            loop {
                let k = (i + j) / 2;
                if at < x[k] {
                    j = k;
                } else if at > x[k + 1] {
                    i = k;
                } else {
                    break k;
                }
            }
        };
        let dx = at - x[k];
        (
            y[k] + dx * (b[k] + dx * (c[k] + dx * d[k])),
            b[k] + dx * (2.0 * c[k] + 3.0 * dx * d[k]),
            2.0 * c[k] + 6.0 * dx * d[k],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polynomial_derivatives_match_closed_form() {
        // 2x^3 - x + 4: f' = 6x^2 - 1, f'' = 12x.
        let f = Function::Polynomial(vec![2.0, 0.0, -1.0, 4.0]);
        let (v, d1, d2) = f.eval(1.5);
        assert!((v - (2.0 * 3.375 - 1.5 + 4.0)).abs() < 1e-14);
        assert!((d1 - (6.0 * 2.25 - 1.0)).abs() < 1e-14);
        assert!((d2 - 18.0).abs() < 1e-14);
    }

    #[test]
    fn simm_spline_reproduces_a_cubic() {
        // The FMM end conditions make the spline exact for any cubic.
        let g = |x: f64| 0.5 * x * x * x - x * x + 0.25 * x + 1.0;
        let xs: Vec<f64> = vec![-1.0, -0.4, 0.1, 0.7, 1.3, 2.0];
        let s = SimmSpline::new(xs.clone(), xs.iter().map(|&x| g(x)).collect()).unwrap();
        for i in 0..=30 {
            let x = -1.0 + 3.0 * i as f64 / 30.0;
            let (v, d1, d2) = s.eval(x);
            assert!((v - g(x)).abs() < 1e-12, "{x}");
            assert!((d1 - (1.5 * x * x - 2.0 * x + 0.25)).abs() < 1e-10);
            assert!((d2 - (3.0 * x - 2.0)).abs() < 1e-9);
        }
    }

    #[test]
    #[allow(clippy::approx_constant)] // the knots as lenhart2015 writes them
    fn simm_spline_extrapolates_with_the_end_slope() {
        let s = SimmSpline::new(vec![-6.28319, 6.28319], vec![6.28319, -6.28319]).unwrap();
        assert_eq!(s.eval(0.3).1, -1.0);
        let (v, d1, d2) = s.eval(7.0);
        assert!((v + 7.0).abs() < 1e-12 && d1 == -1.0 && d2 == 0.0);
    }
}
