//! The Millard 2012 muscle's active force-length and passive (fibre) force-length curves as
//! OpenSim 4.6 defines them (`ActiveForceLengthCurve`, `FiberForceLengthCurve`): C2-continuous
//! chains of quintic Bézier "corners" (Millard, Uchida, Seth and Delp 2013, J Biomech Eng
//! 135:021005), extended linearly with their end slopes outside their domain.
//!
//! A corner joins `(x0, y0)` with slope `s0` to `(x1, y1)` with slope `s1`: with `(xc, yc)` the
//! intersection of the two tangent lines and `c = 0.1 + 0.8 curviness`, its six control points
//! are `P0, P0 + c (C - P0)` (twice), `P1 + c (C - P1)` (twice), `P1`. A value at `x` solves
//! `x(u) = x` for the Bézier parameter `u` (Newton's method, to rounding) and returns `y(u)`;
//! the slope is `y'(u) / x'(u)`. Checked against OpenSim 4.6's `calcValue` to 1e-14
//! (`scripts/opensim_reference.py`, `tests/opensim_reference.rs`).

/// One curve: its Bézier segments and the lines beyond them.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothCurve {
    /// Per segment, the x and y control points.
    segments: Vec<([f64; 6], [f64; 6])>,
    /// Domain ends, their values and slopes.
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    slope0: f64,
    slope1: f64,
}

const BINOMIAL5: [f64; 6] = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0];
const BINOMIAL4: [f64; 5] = [1.0, 4.0, 6.0, 4.0, 1.0];

fn bezier(u: f64, p: &[f64; 6]) -> f64 {
    (0..6)
        .map(|i| BINOMIAL5[i] * (1.0 - u).powi(5 - i as i32) * u.powi(i as i32) * p[i])
        .sum()
}

fn bezier_du(u: f64, p: &[f64; 6]) -> f64 {
    (0..5)
        .map(|i| {
            5.0 * (p[i + 1] - p[i]) * BINOMIAL4[i] * (1.0 - u).powi(4 - i as i32) * u.powi(i as i32)
        })
        .sum()
}

/// The control points of a corner (OpenSim's `calcQuinticBezierCornerControlPoints`).
fn corner(
    (x0, y0, s0): (f64, f64, f64),
    (x1, y1, s1): (f64, f64, f64),
    c: f64,
) -> ([f64; 6], [f64; 6]) {
    let xc = if (s0 - s1).abs() > f64::EPSILON.sqrt() {
        (y1 - y0 - x1 * s1 + x0 * s0) / (s0 - s1)
    } else {
        0.5 * (x0 + x1)
    };
    let yc = (xc - x1) * s1 + y1;
    let (x0m, y0m) = (x0 + c * (xc - x0), y0 + c * (yc - y0));
    let (x1m, y1m) = (x1 + c * (xc - x1), y1 + c * (yc - y1));
    ([x0, x0m, x0m, x1m, x1m, x1], [y0, y0m, y0m, y1m, y1m, y1])
}

/// OpenSim's mapping of a curviness in `[0, 1]` to the corner parameter.
fn scale_curviness(curviness: f64) -> f64 {
    0.1 + 0.8 * curviness
}

impl SmoothCurve {
    /// The value and slope `(y, dy/dx)` at `x`.
    pub fn value_and_slope(&self, x: f64) -> (f64, f64) {
        if x <= self.x0 {
            return (self.y0 + self.slope0 * (x - self.x0), self.slope0);
        }
        if x >= self.x1 {
            return (self.y1 + self.slope1 * (x - self.x1), self.slope1);
        }
        let (px, py) = self
            .segments
            .iter()
            .find(|(px, _)| x <= px[5])
            .unwrap_or(&self.segments[self.segments.len() - 1]);
        // x(u) is monotonic on a corner: Newton's method from the chord, kept in [0, 1].
        let mut u = ((x - px[0]) / (px[5] - px[0])).clamp(0.0, 1.0);
        for _ in 0..50 {
            let dx = bezier_du(u, px);
            if dx == 0.0 {
                break;
            }
            let step = (bezier(u, px) - x) / dx;
            u = (u - step).clamp(0.0, 1.0);
            if step.abs() < 1e-15 {
                break;
            }
        }
        (bezier(u, py), bezier_du(u, py) / bezier_du(u, px))
    }
}

/// OpenSim 4.6's `ActiveForceLengthCurve` (defaults as OpenSim's), normalised fibre length to
/// the active force multiplier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveForceLengthCurve {
    /// Where the steep ascending limb starts (default 0.4441).
    pub min_norm_active_fiber_length: f64,
    /// Where the steep ascending limb meets the shallow one (default 0.73).
    pub transition_norm_fiber_length: f64,
    /// Where the descending limb ends (default 1.8123).
    pub max_norm_active_fiber_length: f64,
    /// Slope of the shallow ascending limb (default 0.8616).
    pub shallow_ascending_slope: f64,
    /// The curve's value outside its limbs (default 0.1).
    pub minimum_value: f64,
}

impl Default for ActiveForceLengthCurve {
    fn default() -> Self {
        Self {
            min_norm_active_fiber_length: 0.4441,
            transition_norm_fiber_length: 0.73,
            max_norm_active_fiber_length: 1.8123,
            shallow_ascending_slope: 0.8616,
            minimum_value: 0.1,
        }
    }
}

impl ActiveForceLengthCurve {
    /// The curve: five corners (OpenSim's `createFiberActiveForceLengthCurve` with the optimal
    /// length 1 and curviness 1).
    pub fn curve(&self) -> SmoothCurve {
        let (x0, x1, x2, x3) = (
            self.min_norm_active_fiber_length,
            self.transition_norm_fiber_length,
            1.0,
            self.max_norm_active_fiber_length,
        );
        let (ylow, slope) = (self.minimum_value, self.shallow_ascending_slope);
        let c = scale_curviness(1.0);
        let dx = 0.05 * x2;
        let xs = x2 - dx;
        let y1 = 1.0 - slope * (xs - x1);
        let p01 = (x0 + 0.5 * (x1 - x0), 0.5 * y1, 1.25 * y1 / (x1 - x0));
        let p1s = (x1 + 0.5 * (xs - x1), y1 + 0.5 * (1.0 - y1), slope);
        let p2 = (x2, 1.0, 0.0);
        let p23 = (
            (x2 + dx) + 0.5 * (x3 - (x2 + dx)),
            0.5,
            -1.0 / ((x3 - dx) - (x2 + dx)),
        );
        let segments = vec![
            corner((x0, ylow, 0.0), p01, c),
            corner(p01, p1s, c),
            corner(p1s, p2, c),
            corner(p2, p23, c),
            corner(p23, (x3, ylow, 0.0), c),
        ];
        SmoothCurve {
            segments,
            x0,
            x1: x3,
            y0: ylow,
            y1: ylow,
            slope0: 0.0,
            slope1: 0.0,
        }
    }
}

/// OpenSim 4.6's `FiberForceLengthCurve`, normalised fibre length to the passive force
/// multiplier. The optional properties, when absent, take OpenSim's fitted values:
/// `stiffness_at_low_force` 0.2, `stiffness_at_one_norm_force` `2 / (e_iso - e_0)`,
/// `curviness` 0.75 (as OpenSim 4.6 reports them in use).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiberForceLengthCurve {
    /// Fibre strain where the passive force starts (default 0).
    pub strain_at_zero_force: f64,
    /// Fibre strain at one maximum isometric force (default 0.7).
    pub strain_at_one_norm_force: f64,
    /// Normalised stiffness near zero force (`None`: 0.2).
    pub stiffness_at_low_force: Option<f64>,
    /// Normalised stiffness at one normalised force (`None`: `2 / (e_iso - e_0)`).
    pub stiffness_at_one_norm_force: Option<f64>,
    /// Curviness in `[0, 1]` (`None`: 0.75).
    pub curviness: Option<f64>,
}

impl Default for FiberForceLengthCurve {
    fn default() -> Self {
        Self {
            strain_at_zero_force: 0.0,
            strain_at_one_norm_force: 0.7,
            stiffness_at_low_force: None,
            stiffness_at_one_norm_force: None,
            curviness: None,
        }
    }
}

impl FiberForceLengthCurve {
    /// The curve: two corners (OpenSim's `createFiberForceLengthCurve`).
    pub fn curve(&self) -> SmoothCurve {
        let (e0, e1) = (self.strain_at_zero_force, self.strain_at_one_norm_force);
        let k_iso = self.stiffness_at_one_norm_force.unwrap_or(2.0 / (e1 - e0));
        let k_low = self.stiffness_at_low_force.unwrap_or(0.2);
        let c = scale_curviness(self.curviness.unwrap_or(0.75));
        let (x_zero, x_iso) = (1.0 + e0, 1.0 + e1);
        let dx = (0.1 / k_iso).min(0.1 * (x_iso - x_zero));
        let x_low = x_zero + dx;
        let x_foot = x_zero + 0.5 * (x_low - x_zero);
        let y_low = k_low * (x_low - x_foot);
        SmoothCurve {
            segments: vec![
                corner((x_zero, 0.0, 0.0), (x_low, y_low, k_low), c),
                corner((x_low, y_low, k_low), (x_iso, 1.0, k_iso), c),
            ],
            x0: x_zero,
            x1: x_iso,
            y0: 0.0,
            y1: 1.0,
            slope0: 0.0,
            slope1: k_iso,
        }
    }
}

/// A Millard muscle's fibre with the tendon rigid (OpenSim's `ignore_tendon_compliance`):
/// the fibre length `l_f = max(sqrt((L - l_ts)^2 + h^2), l_min)` at path length `L`, with the
/// fixed fibre height `h = l_opt sin(alpha_opt)` and OpenSim's minimum fibre length
/// `l_min = max(l_opt x min_norm_active_fiber_length, h / sin(acos(0.1)))`, the pennation
/// `cos(alpha) = sqrt(1 - (h / l_f)^2)`, and the curves' multipliers at `l_f / l_opt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidTendonFiber {
    /// `l_f / l_opt`.
    pub norm_fiber_length: f64,
    /// Cosine of the pennation angle.
    pub cos_pennation: f64,
    /// The active force-length multiplier.
    pub active_multiplier: f64,
    /// The passive force multiplier.
    pub passive_multiplier: f64,
}

impl RigidTendonFiber {
    /// The fibre of `muscle` at path length `length` (m).
    pub fn new(muscle: &crate::model::Muscle, length: f64) -> Self {
        let l_opt = muscle.optimal_fiber_length;
        let h = l_opt * muscle.pennation_angle_at_optimal.sin();
        // sin(acos(0.1)), OpenSim's largest pennation angle.
        let sin_max = (1.0 - 0.01f64).sqrt();
        let l_min =
            (l_opt * muscle.active_force_length.min_norm_active_fiber_length).max(h / sin_max);
        let along = length - muscle.tendon_slack_length;
        let l_f = (along * along + h * h).sqrt().max(l_min);
        let x = l_f / l_opt;
        Self {
            norm_fiber_length: x,
            cos_pennation: (1.0 - (h / l_f).powi(2)).max(0.0).sqrt(),
            active_multiplier: muscle.active_force_length.curve().value_and_slope(x).0,
            passive_multiplier: muscle.fiber_force_length.curve().value_and_slope(x).0,
        }
    }

    /// The tendon force at activation `a` with the force-velocity multiplier 1 (a static
    /// fibre): `F_max (a f_L + f_PE) cos(alpha)`, N.
    pub fn tendon_force(&self, max_isometric_force: f64, activation: f64) -> f64 {
        max_isometric_force
            * (activation * self.active_multiplier + self.passive_multiplier)
            * self.cos_pennation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_matches_central_differences_and_curves_are_continuous() {
        for curve in [
            ActiveForceLengthCurve::default().curve(),
            FiberForceLengthCurve::default().curve(),
        ] {
            for k in 0..200 {
                let x = 0.3 + k as f64 * 0.01;
                let h = 1e-6;
                let (y, s) = curve.value_and_slope(x);
                let fd =
                    (curve.value_and_slope(x + h).0 - curve.value_and_slope(x - h).0) / (2.0 * h);
                assert!(
                    (s - fd).abs() < 1e-6 * (1.0 + s.abs()),
                    "x {x}: {s} vs {fd}"
                );
                assert!(y.is_finite());
            }
        }
        let a = ActiveForceLengthCurve::default().curve();
        assert!((a.value_and_slope(1.0).0 - 1.0).abs() < 1e-12);
    }
}
