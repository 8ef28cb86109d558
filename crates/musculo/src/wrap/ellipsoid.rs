//! OpenSim's `WrapEllipsoid`: an ellipsoid with semi-axes along the axes of its frame.
//!
//! OpenSim works in coordinates scaled by `3 / (a + b + c)` so that they are near 1; so does
//! this code, with OpenSim's constants, so that the iterations stop where OpenSim's do.

use std::f64::consts::PI;

use nalgebra::{Matrix4, Vector3, Vector4};

use super::math::{ROUNDOFF_ERROR, dsign, unit};
use super::{Quadrant, WrapError, WrapMethod, WrapPath, WrapResult};

type V3 = Vector3<f64>;

/// Below this axis alignment the wrapping plane comes from the fan alone.
const MU_BLEND_MIN: f64 = 0.7073;
/// Above this axis alignment the wrapping plane comes from the axial technique alone.
const MU_BLEND_MAX: f64 = 0.9;
/// Samples of the fan technique.
const NUM_FAN_SAMPLES: usize = 300;
/// Fraction of the chord at each end over which the axial technique fades out.
const SV_BOUNDARY_BLEND: f64 = 0.3;
/// Convergence of the tangent-point iteration (sum of squared residuals, scaled units).
const ELLIPSOID_TINY: f64 = 1e-8;
/// Length of one chord of the surface polyline (m).
const SEGMENT_LENGTH: f64 = 0.001;
/// Most chords of the surface polyline.
const MAX_SEGMENTS: usize = 499;

/// An ellipsoid `(x/a)^2 + (y/b)^2 + (z/c)^2 = 1` centred on the origin of its frame, with
/// semi-axes `radii = (a, b, c)` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrapEllipsoid {
    radii: V3,
}

impl WrapEllipsoid {
    /// An ellipsoid with semi-axes `radii` (m), all positive (OpenSim's `dimensions`).
    pub fn new(radii: V3) -> Result<Self, WrapError> {
        const NAMES: [&str; 3] = ["dimensions[0]", "dimensions[1]", "dimensions[2]"];
        for (what, &value) in NAMES.into_iter().zip(radii.iter()) {
            if !(value.is_finite() && value > 0.0) {
                return Err(WrapError::InvalidDimension { what, value });
            }
        }
        Ok(WrapEllipsoid { radii })
    }

    /// Semi-axes along `x`, `y`, `z` (m).
    pub fn radii(&self) -> V3 {
        self.radii
    }

    /// Wrap the segment `p1 -> p2` (wrap frame, m) over the ellipsoid, as OpenSim 4.6's
    /// `WrapEllipsoid::wrapLine` does: only when the segment crosses the ellipsoid (every wrap is
    /// then `mandatory`), over the section of the ellipsoid by the plane through `p1`, `p2` and
    /// a surface point chosen by `method`; with a quadrant, that point is reflected to the
    /// active side and the path goes round the far side if its ends would turn back.
    ///
    /// Where the plane's section is traced from a centre point outside the ellipsoid (a plane
    /// grazing the surface), some rays miss it and OpenSim's `surface_length` is NaN; so is it
    /// here (1 of the 160 reference cases). Callers should treat a NaN length as a failed wrap.
    pub fn wrap_line(
        &self,
        p1: &V3,
        p2: &V3,
        quadrant: Quadrant,
        method: WrapMethod,
    ) -> WrapResult {
        let factor = 3.0 / self.radii.sum();
        let p1 = p1 * factor;
        let p2 = p2 * factor;
        let a = self.radii * factor;
        let level = |p: &V3| p.component_div(&a).norm_squared() - 1.0;
        let (p1e, p2e) = (level(&p1), level(&p2));
        if p1e < -0.0001 || p2e < -0.0001 {
            return WrapResult::InsideSurface;
        }
        let p1p2 = p1 - p2;
        if (unit(&p1).dot(&unit(&p2)) - 1.0).abs() < 0.0001 {
            return WrapResult::NoWrap;
        }

        // Where the line p2 + l (p1 - p2) crosses the surface.
        let f1 = p1p2.component_div(&a);
        let f2 = p2.component_div(&a);
        let aa = f1.dot(&f1);
        let bb = 2.0 * f1.dot(&f2);
        let cc = f2.dot(&f2) - 1.0;
        let disc = bb * bb - 4.0 * aa * cc;
        if disc < 0.0 {
            return WrapResult::NoWrap;
        }
        let l1 = (-bb + disc.sqrt()) / (2.0 * aa);
        let l2 = (-bb - disc.sqrt()) / (2.0 * aa);
        if !(0.0 < l1 && l1 < 1.0 && 0.0 < l2 && l2 < 1.0) {
            return WrapResult::NoWrap;
        }
        let mut r1 = p2 + l1 * p1p2;
        let mut r2 = p2 + l2 * p1p2;

        let plane = self.wrapping_point(&a, &r1, &r2, &p1p2, method);
        let mut c1 = plane.c1;
        if method != WrapMethod::Axial || plane.axial_inside {
            r1 = c1;
            r2 = c1;
        }

        if let Some((axis, sign)) = quadrant.axis_sign()
            && dsign(c1[axis]) != sign
        {
            let original = c1[axis];
            c1[axis] = -c1[axis];
            r1 = c1;
            r2 = c1;
            // OpenSim derives a missing fan weight through a comparison with -infinity that
            // is never true (its difference is NaN), so without a fan the point is only
            // reflected.
            if let Some(weight) = plane.fan_weight.map(|w| w.min(1.0))
                && weight > 0.0
            {
                let bisection = 0.5 * (original + c1[axis]);
                c1[axis] += weight * (bisection - c1[axis]);
                c1 = closest_point(&a, &c1, None).unwrap_or(c1);
            }
        }

        let vs = unit(&p1p2.cross(&(p1 - c1)));
        let vs4 = -vs.dot(&c1);
        tangent_point(p1e, &mut r1, &p1, &a, &vs, vs4);
        tangent_point(p2e, &mut r2, &p2, &a, &vs, vs4);

        let mut far_side = false;
        let (mut length, mut points) = surface_polyline(&r1, &r2, &a, &vs, vs4, false, factor);
        if quadrant != Quadrant::All && points.len() > 2 {
            // A wrong-way wrap: the path would turn back at either end.
            let w1 = points[1];
            let w2 = points[points.len() - 2];
            if unit(&(p1 - r1)).dot(&unit(&(w1 - r1))) > 0.0
                || unit(&(p2 - r2)).dot(&unit(&(w2 - r2))) > 0.0
            {
                far_side = true;
            }
        }
        if far_side {
            (length, points) = surface_polyline(&r1, &r2, &a, &vs, vs4, true, factor);
        }

        WrapResult::Wrapped(WrapPath {
            mandatory: true,
            tangent1: r1 / factor,
            tangent2: r2 / factor,
            surface_length: length / factor,
            surface_points: points.iter().map(|p| p / factor).collect(),
        })
    }

    /// OpenSim's "compute wrapping plane" step: the surface point `c1` that, with `p1` and `p2`,
    /// defines the wrapping plane. `r1`, `r2` are where the line crosses the surface (scaled).
    fn wrapping_point(
        &self,
        a: &V3,
        r1: &V3,
        r2: &V3,
        p1p2: &V3,
        method: WrapMethod,
    ) -> WrappingPoint {
        let r1r2 = r2 - r1;
        let mut c1 = V3::repeat(f64::NAN);
        let mut fan_weight = None;
        if method == WrapMethod::Midpoint {
            let sv = r1 + 0.5 * r1r2;
            c1 = closest_point(a, &sv, None).unwrap_or(c1);
            return WrappingPoint {
                c1,
                fan_weight,
                axial_inside: false,
            };
        }

        // Axial ("Frans") technique: where the chord crosses the plane normal to each axis,
        // and the closest surface point there found in that plane's elliptical section.
        let mut mu = unit(p1p2).abs();
        let mut t = [0.0; 3];
        let mut sv = [V3::zeros(); 3];
        let mut axial_c1 = [V3::repeat(f64::NAN); 3];
        for i in 0..3 {
            t[i] = -r1[i] / r1r2[i];
            sv[i] = r1 + t[i] * r1r2;
            axial_c1[i] = closest_point(a, &sv[i], Some(i)).unwrap_or(axial_c1[i]);
        }
        let mut best = 0;
        for i in 1..3 {
            if mu[i] > mu[best] {
                best = i;
            }
        }
        let axial_inside = t[best] > 0.0 && t[best] < 1.0;

        if method == WrapMethod::Hybrid && mu[best] > MU_BLEND_MIN {
            // Fade the axial result out when its crossing nears the ends of the chord.
            let tb = t[best];
            // Not `!(0.0..=1.0).contains(&tb)`: a NaN crossing must give s = 1 as in OpenSim.
            #[allow(clippy::manual_range_contains)]
            let s = if tb < 0.0 || tb > 1.0 {
                0.0
            } else if tb < SV_BOUNDARY_BLEND {
                tb / SV_BOUNDARY_BLEND
            } else if tb > 1.0 - SV_BOUNDARY_BLEND {
                (1.0 - tb) / SV_BOUNDARY_BLEND
            } else {
                1.0
            };
            if s < 1.0 {
                mu[best] = MU_BLEND_MIN + s * (mu[best] - MU_BLEND_MIN);
            }
        }
        if method == WrapMethod::Axial || mu[best] > MU_BLEND_MIN {
            c1 = axial_c1[best];
        }

        if method == WrapMethod::Hybrid && mu[best] < MU_BLEND_MAX {
            // Fan technique: average the directions from chord samples to their closest surface
            // points.
            let mid = r1 + 0.5 * r1r2; // OpenSim's `sv`
            let v_sum =
                fan_sum(a, r1, &r1r2).unwrap_or_else(|| fan_sum_direct(a, r1, &r1r2, axial_c1[0]));
            let fan_point = mid + unit(&v_sum);
            if mu[best] <= MU_BLEND_MIN {
                c1 = closest_point(a, &fan_point, None).unwrap_or(c1);
                fan_weight = Some(1.0);
            } else {
                let tt = (mu[best] - MU_BLEND_MIN) / (MU_BLEND_MAX - MU_BLEND_MIN);
                let fan_c1 = closest_point(a, &fan_point, None).unwrap_or(axial_c1[1]);
                let blend = tt * c1 + (1.0 - tt) * fan_c1;
                c1 = closest_point(a, &blend, None).unwrap_or(c1);
                fan_weight = Some(1.0 - tt);
            }
        }
        WrappingPoint {
            c1,
            fan_weight,
            axial_inside,
        }
    }
}

/// OpenSim's fan, sample by sample: the sum over the chord samples `r1 + i / 300 (r2 - r1)`,
/// `i = 1..=298`, of the unit vectors to their closest surface points. OpenSim reuses one
/// output slot, so a sample whose closest point fails takes the previous sample's point
/// (`fallback` before the first).
fn fan_sum_direct(a: &V3, r1: &V3, r1r2: &V3, fallback: V3) -> V3 {
    let mut sample_c1 = fallback;
    let mut v_sum = V3::zeros();
    for i in 1..NUM_FAN_SAMPLES - 1 {
        let sample = r1 + (i as f64 / NUM_FAN_SAMPLES as f64) * r1r2;
        sample_c1 = closest_point(a, &sample, None).unwrap_or(sample_c1);
        v_sum += unit(&(sample_c1 - sample));
    }
    v_sum
}

/// Gauss-Kronrod 7-15 nodes on `[-1, 1]` (the non-negative half, QUADPACK's `qk15`).
const GK15_NODES: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Kronrod weights of [`GK15_NODES`].
const GK15_WEIGHTS: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights of the 7-point rule on the odd-indexed [`GK15_NODES`] (1, 3, 5, 7).
const G7_WEIGHTS: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];
/// Allowed integration error of the fan sum per unit of sample index (the summands are unit
/// vectors): 298 samples then carry at most 3e-8 of error in a sum of length up to 298.
const FAN_TOLERANCE: f64 = 1e-7;
/// Deepest bisection of the adaptive integration.
const FAN_MAX_DEPTH: u32 = 12;

/// The unit vector from the chord sample at (real) index `x` to its closest surface point, or
/// `None` where OpenSim's closest point fails.
fn fan_direction(a: &V3, r1: &V3, r1r2: &V3, x: f64) -> Option<V3> {
    let sample = r1 + (x / NUM_FAN_SAMPLES as f64) * r1r2;
    if sample.iter().any(|v| v.abs() <= ROUNDOFF_ERROR) {
        // OpenSim's special case: the closest point in the coordinate plane's section.
        return closest_point_polished(a, &sample, None, true).map(|c| unit(&(c - sample)));
    }
    let a2 = a.component_mul(a);
    let au = a.component_mul(&sample);
    let t = lagrange_parameter(&a2, &au)?;
    let c = a2.component_mul(&sample).component_div(&a2.add_scalar(t));
    Some(unit(&(c - sample)))
}

/// The Lagrange parameter `t` of the point of the ellipsoid (squared semi-axes `a2`) closest to
/// `p`, given `au = a .* p` with no zero component: the root beyond the poles of
/// `phi(t) = 1 / |w(t)| - 1`, `w_k = a_k p_k / (t + a_k^2)`, to rounding (what
/// [`polish_parameter`] polishes, found directly). `phi` increases there and is nearly linear
/// (exactly so for a sphere); the root is bracketed by `max_k (|a_k p_k| - a_k^2)` and
/// `|a .* p| - min_k a_k^2`, and a Newton step that would leave the bracket is replaced by
/// bisection. `None` if it has not converged in 100 steps.
///
/// The stop after a step below 1e-9 (relative) leaves `t` off by about the square of it.
fn lagrange_parameter(a2: &V3, au: &V3) -> Option<f64> {
    let mut lo = (0..3)
        .map(|k| au[k].abs() - a2[k])
        .fold(f64::NEG_INFINITY, f64::max);
    let mut hi = au.norm() - a2.min();
    let mut t = lo;
    for _ in 0..100 {
        let d = a2.add_scalar(t);
        let w = au.component_div(&d);
        let w2 = w.component_mul(&w);
        let s = w2.sum();
        let phi = 1.0 / s.sqrt() - 1.0;
        if phi.abs() <= 4.0 * f64::EPSILON {
            return Some(t);
        }
        if phi < 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        let slope = w2.component_div(&d).sum() / (s * s.sqrt());
        let step = -phi / slope;
        // Newton's method converges quadratically here: after a step this small the next
        // would be below rounding.
        if step.abs() <= 1e-9 * (t.abs() + a2.min()) {
            return Some(t + step);
        }
        t = if t + step > lo && t + step < hi {
            t + step
        } else {
            0.5 * (lo + hi)
        };
    }
    None
}

/// `integral_lo^hi g(x) dx` of [`fan_direction`] by adaptive Gauss-Kronrod 7-15.
fn fan_integral(a: &V3, r1: &V3, r1r2: &V3, lo: f64, hi: f64, depth: u32) -> Option<V3> {
    let centre = 0.5 * (lo + hi);
    let half = 0.5 * (hi - lo);
    let mut kronrod = V3::zeros();
    let mut gauss = V3::zeros();
    for (k, (&x, &w)) in GK15_NODES.iter().zip(&GK15_WEIGHTS).enumerate() {
        let g = if x == 0.0 {
            fan_direction(a, r1, r1r2, centre)?
        } else {
            fan_direction(a, r1, r1r2, centre - half * x)?
                + fan_direction(a, r1, r1r2, centre + half * x)?
        };
        kronrod += w * g;
        if k % 2 == 1 {
            gauss += G7_WEIGHTS[k / 2] * g;
        }
    }
    let (kronrod, gauss) = (kronrod * half, gauss * half);
    if (kronrod - gauss).amax() <= FAN_TOLERANCE * (hi - lo) || depth >= FAN_MAX_DEPTH {
        return Some(kronrod);
    }
    Some(
        fan_integral(a, r1, r1r2, lo, centre, depth + 1)?
            + fan_integral(a, r1, r1r2, centre, hi, depth + 1)?,
    )
}

/// Allowed error bound of an end correction of [`fan_run`] (over 12, the difference of the
/// four- and five-point first derivatives, which bounds the four-point one's error; the
/// five-point estimate used is closer still).
const FAN_END_TOLERANCE: f64 = 1e-6;

/// The first derivative of [`fan_direction`] at sample `s` from the samples `s, s + dir, ...,
/// s + 4 dir` (`dir` = +1 or -1, five-point one-sided differences, in the direction of
/// increasing index), with the difference to the four-point estimate as its error bound.
fn fan_end_derivative(g: &[V3; 5], dir: f64) -> (V3, f64) {
    let d5 = (-25.0 * g[0] + 48.0 * g[1] - 36.0 * g[2] + 16.0 * g[3] - 3.0 * g[4]) / 12.0;
    let d4 = (-11.0 * g[0] + 18.0 * g[1] - 9.0 * g[2] + 2.0 * g[3]) / 6.0;
    (d5 * dir, (d5 - d4).amax())
}

/// `sum_{i = m}^{n} g(i)` of [`fan_direction`] over a run of samples on one smooth piece of
/// the fan: the Euler-Maclaurin formula, the integral by [`fan_integral`] plus the end
/// corrections `(g(m) + g(n)) / 2 + (g'(n) - g'(m)) / 12` (the next term, a third derivative
/// over 720, is far below the tolerance). Where the summands turn too fast near an end for the
/// derivative's five-point estimate, samples are taken directly from that end (1, 2, 4, ...)
/// until it is smooth; short runs are summed directly.
fn fan_run(a: &V3, r1: &V3, r1r2: &V3, mut m: usize, mut n: usize) -> Option<V3> {
    let g = |i: usize| fan_direction(a, r1, r1r2, i as f64);
    let mut sum = V3::zeros();
    let mut ends = [V3::zeros(); 2];
    for (end, dir) in [(0, 1.0), (1, -1.0)] {
        let mut step = 1;
        loop {
            if n < m + 16 + step {
                for i in m..=n {
                    sum += g(i)?;
                }
                return Some(sum);
            }
            let at = if end == 0 { m } else { n };
            let at_k = |k: usize| if end == 0 { at + k } else { at - k };
            let samples = [g(at)?, g(at_k(1))?, g(at_k(2))?, g(at_k(3))?, g(at_k(4))?];
            let (d, err) = fan_end_derivative(&samples, dir);
            if err / 12.0 <= FAN_END_TOLERANCE {
                ends[end] = if end == 0 {
                    0.5 * samples[0] - d / 12.0
                } else {
                    0.5 * samples[0] + d / 12.0
                };
                break;
            }
            for v in samples.iter().take(step) {
                sum += v;
            }
            for k in 5..step {
                sum += g(at_k(k))?;
            }
            if end == 0 {
                m += step;
            } else {
                n -= step;
            }
            step *= 2;
        }
    }
    Some(sum + fan_integral(a, r1, r1r2, m as f64, n as f64, 0)? + ends[0] + ends[1])
}

/// OpenSim's fan sum ([`fan_sum_direct`]) from a few dozen closest points instead of 298: the
/// summands are smooth along the chord except where it crosses the plane normal to the
/// ellipsoid's shortest axis (inside the focal ellipse the closest point jumps from one side
/// to the other), so the samples are summed in a run on each side of that crossing
/// ([`fan_run`]), the two samples next to it directly. `None` where a closest point fails (the
/// caller then takes the samples one by one, as OpenSim does).
fn fan_sum(a: &V3, r1: &V3, r1r2: &V3) -> Option<V3> {
    let (first, last) = (1, NUM_FAN_SAMPLES - 2);
    let k = a.imin();
    let crossing = -r1[k] / r1r2[k] * NUM_FAN_SAMPLES as f64;
    if crossing.is_finite() && crossing > first as f64 && crossing < last as f64 {
        let below = crossing.floor() as usize;
        let mut sum = fan_direction(a, r1, r1r2, below as f64)?
            + fan_direction(a, r1, r1r2, (below + 1) as f64)?;
        if below > first {
            sum += fan_run(a, r1, r1r2, first, below - 1)?;
        }
        if below + 1 < last {
            sum += fan_run(a, r1, r1r2, below + 2, last)?;
        }
        Some(sum)
    } else {
        fan_run(a, r1, r1r2, first, last)
    }
}

/// The surface point defining the wrapping plane, with how much of it came from the fan.
struct WrappingPoint {
    c1: V3,
    fan_weight: Option<f64>,
    /// The axial technique's crossing lies inside the chord (the axial method then starts the
    /// tangent points from `c1`).
    axial_inside: bool,
}

/// Residuals of the tangent-point equations at `r` with tangent-plane offset `d`: in the
/// wrapping plane, on the surface, the tangent plane through `r` and through `p`.
fn residuals(r: &V3, d: f64, p: &V3, a: &V3, vs: &V3, vs4: f64) -> Vector4<f64> {
    let nr = 2.0 * r.component_div(&a.component_mul(a));
    Vector4::new(
        vs.dot(r) + vs4,
        r.component_div(a).norm_squared() - 1.0,
        nr.dot(r) + d,
        nr.dot(p) + d,
    )
}

/// Move `r` (a starting point on the surface, scaled units) to where the line from `p` touches
/// the ellipsoid within the plane `vs . x + vs4 = 0`: OpenSim's `calcTangentPoint`, a damped
/// Gauss-Newton (Levenberg-Marquardt) iteration on [`residuals`] with OpenSim's step rules.
fn tangent_point(pe: f64, r: &mut V3, p: &V3, a: &V3, vs: &V3, vs4: f64) {
    if pe.abs() < 0.0001 {
        *r = *p;
        return;
    }
    let a2 = a.component_mul(a);
    let mut d = -(2.0 * r.component_div(&a2)).dot(r);
    let mut ee = residuals(r, d, p, a, vs, vs4);
    let mut ssqo = ee.norm_squared();
    let mut ssq = ssqo;
    let mut alpha = 0.01;
    let mut nit = 0;
    while ssq > ELLIPSOID_TINY && nit < 50 {
        nit += 1;
        // dedth[i][j]: derivative of residual j with respect to unknown i (r then d).
        let mut dedth = Matrix4::zeros();
        for i in 0..3 {
            dedth[(i, 0)] = vs[i];
            dedth[(i, 1)] = 2.0 * r[i] / a2[i];
            dedth[(i, 2)] = 2.0 * (2.0 * r[i]) / a2[i];
            dedth[(i, 3)] = 2.0 * p[i] / a2[i];
        }
        dedth[(3, 2)] = 1.0;
        dedth[(3, 3)] = 1.0;
        let pcos = unit(&(p - *r)).dot(&unit(p));
        let dd = if pcos > 0.1 {
            1.0 - pcos.powi(100)
        } else {
            1.0
        };
        let v = -(dedth * ee);
        let mut normal = dedth * dedth.transpose();
        let diag = normal.diagonal();

        let mut vt = Vector4::zeros();
        let mut nit2 = 0;
        while ssq >= ssqo && nit2 < 1000 {
            for i in 0..4 {
                normal[(i, i)] = diag[i] * (1.0 + alpha);
            }
            let inverse = normal.try_inverse().unwrap_or_else(Matrix4::zeros);
            vt = inverse * v * (dd / 16.0);
            *r += vt.xyz();
            d += vt[3];
            ee = residuals(r, d, p, a, vs, vs4);
            ssqo = ssq;
            ssq = ee.norm_squared();
            alpha *= 4.0;
            nit2 += 1;
        }
        alpha /= 8.0;

        // Extend the step while it keeps improving, then take back the last extension.
        let mut fakt = 0.5;
        nit2 = 0;
        while ssq <= ssqo && nit2 < 1000 {
            fakt *= 2.0;
            *r += vt.xyz() * fakt;
            d += vt[3] * fakt;
            ee = residuals(r, d, p, a, vs, vs4);
            ssqo = ssq;
            ssq = ee.norm_squared();
            nit2 += 1;
        }
        *r -= vt.xyz() * fakt;
        d -= vt[3] * fakt;
        ee = residuals(r, d, p, a, vs, vs4);
        ssq = ee.norm_squared();
        ssqo = ssq;
    }
}

/// The section of the ellipsoid by the plane `vs . x + vs4 = 0` from `r1` to `r2` (the long
/// way if `far_side`) as a polyline of chords of about [`SEGMENT_LENGTH`]: points on rays from
/// where the plane meets the coordinate axis most normal to it, at equal angles (OpenSim's
/// `CalcDistanceOnEllipsoid`). Returns the polyline's length and points (scaled units).
fn surface_polyline(
    r1: &V3,
    r2: &V3,
    a: &V3,
    vs: &V3,
    vs4: f64,
    far_side: bool,
    factor: f64,
) -> (f64, Vec<V3>) {
    let len = (r1 - r2).norm() / factor;
    if len < SEGMENT_LENGTH {
        return (len * factor, vec![*r1, *r2]);
    }
    let segments = ((len / SEGMENT_LENGTH) as usize).min(MAX_SEGMENTS);
    let mut imax = 0;
    for i in 1..3 {
        if vs[i].abs() > vs[imax].abs() {
            imax = i;
        }
    }
    let mut u = V3::zeros();
    u[imax] = 1.0;
    let a0 = u * (-vs4 / vs.dot(&u));
    let ar1 = unit(&(r1 - a0));
    let ar2 = unit(&(r2 - a0));
    let phi0 = ar1.dot(&ar2).acos();
    let dphi = if far_side {
        -(2.0 * PI - phi0) / segments as f64
    } else {
        phi0 / segments as f64
    };
    let vsz = unit(&ar1.cross(&ar2));
    let vsy = vsz.cross(&ar1);
    let f2 = a0.component_div(a);
    let cc = f2.dot(&f2) - 1.0;

    let mut points = Vec::with_capacity(segments + 1);
    points.push(*r1);
    for i in 1..segments {
        let (s, c) = (i as f64 * dphi).sin_cos();
        let ray = c * ar1 + s * vsy;
        let f1 = ray.component_div(a);
        let aa = f1.dot(&f1);
        let bb = 2.0 * f1.dot(&f2);
        let mu = (-bb + (bb * bb - 4.0 * aa * cc).sqrt()) / (2.0 * aa);
        points.push(a0 + mu * ray);
    }
    points.push(*r2);
    let length = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    (length, points)
}

/// The point of the ellipsoid with semi-axes `a` closest to `p` (Eberly, Graphics Gems IV, as
/// OpenSim's `findClosestPoint`): in the elliptical section normal to `special_axis`, or to a
/// coordinate plane `p` lies on; otherwise by Newton's method on the Lagrange parameter. `None`
/// where OpenSim's 64 Newton steps do not converge (OpenSim then leaves its output unchanged).
fn closest_point(a: &V3, p: &V3, special_axis: Option<usize>) -> Option<V3> {
    closest_point_polished(a, p, special_axis, false)
}

/// [`closest_point`], with `polish`: once OpenSim's tolerance is met, [`polish_parameter`]
/// takes the point to rounding. OpenSim's `|f| < 1e-9` alone leaves the point off the surface
/// where the root nears a pole of `f` (next to the medial surface; up to 0.1 in scaled units
/// in the random cases of the tests), and its direction from a sample near the surface off by
/// the inverse of that distance.
fn closest_point_polished(a: &V3, p: &V3, special_axis: Option<usize>, polish: bool) -> Option<V3> {
    let axis = special_axis.or_else(|| {
        // On several coordinate planes: the section with the smallest radii.
        let mut best: Option<(usize, f64)> = None;
        for i in 0..3 {
            if p[i].abs() <= ROUNDOFF_ERROR {
                let radii_sum = a.sum() - a[i];
                if best.is_none_or(|(_, s)| s > radii_sum) {
                    best = Some((i, radii_sum));
                }
            }
        }
        best.map(|(i, _)| i)
    });
    match axis {
        Some(0) => {
            let (y, z) = closest_point_on_ellipse(a[1], a[2], p[1], p[2]);
            return Some(V3::new(p[0], y, z));
        }
        Some(1) => {
            let (z, x) = closest_point_on_ellipse(a[2], a[0], p[2], p[0]);
            return Some(V3::new(x, p[1], z));
        }
        Some(_) => {
            let (x, y) = closest_point_on_ellipse(a[0], a[1], p[0], p[1]);
            return Some(V3::new(x, y, p[2]));
        }
        None => {}
    }
    let a2 = a.component_mul(a);
    let (u, v, w) = (p[0], p[1], p[2]);
    let (a2u2, b2v2, c2w2) = (a2[0] * u * u, a2[1] * v * v, a2[2] * w * w);
    let mut t = if p.component_div(a).norm_squared() < 1.0 {
        0.0
    } else {
        a.max() * p.norm()
    };
    for _ in 0..64 {
        let (pp, q, r) = (t + a2[0], t + a2[1], t + a2[2]);
        let (p2, q2, r2) = (pp * pp, q * q, r * r);
        let f = p2 * q2 * r2 - a2u2 * q2 * r2 - b2v2 * p2 * r2 - c2w2 * p2 * q2;
        if f.abs() < 1e-9 {
            if polish {
                t = polish_parameter(&a2, &a.component_mul(p), t);
            }
            let d = a2.add_scalar(t);
            return Some(a2.component_mul(p).component_div(&d));
        }
        let (pq, pr, qr) = (pp * q, pp * r, q * r);
        let pqr = pp * q * r;
        let fp = 2.0
            * (pqr * (qr + pr + pq)
                - a2u2 * qr * (q + r)
                - b2v2 * pr * (pp + r)
                - c2w2 * pq * (pp + q));
        t -= f / fp;
    }
    None
}

/// Newton's method on `phi(t) = 1 / |w(t)| - 1`, `w_k = a_k p_k / (t + a_k^2)` (`au = a .* p`,
/// `a2` the squared semi-axes), from a parameter `t` that meets OpenSim's tolerance: `phi` has
/// the closest point's root without the sextic's poles (nearly linear in `t`: exactly so for a
/// sphere), so a few steps reach it to rounding; a step is kept only while it stays beyond the
/// poles and reduces `|phi|`.
fn polish_parameter(a2: &V3, au: &V3, mut t: f64) -> f64 {
    let phi = |t: f64| {
        let d = a2.add_scalar(t);
        let w = au.component_div(&d);
        let w2 = w.component_mul(&w);
        let s = w2.sum();
        (
            1.0 / s.sqrt() - 1.0,
            w2.component_div(&d).sum() / (s * s.sqrt()),
        )
    };
    let (mut value, mut slope) = phi(t);
    for _ in 0..4 {
        let next = t - value / slope;
        if next.is_nan() || next + a2.min() <= 0.0 {
            break;
        }
        let (v, s) = phi(next);
        if v.is_nan() || v.abs() >= value.abs() {
            break;
        }
        (t, value, slope) = (next, v, s);
    }
    t
}

/// The point of the ellipse `(x/a)^2 + (y/b)^2 = 1` closest to `(u, v)` (Eberly, as OpenSim's
/// `closestPointToEllipse`, with its special cases near the axes).
fn closest_point_on_ellipse(a: f64, b: f64, u: f64, v: f64) -> (f64, f64) {
    let (a2, b2) = (a * a, b * b);
    let (a2u2, b2v2) = (a2 * u * u, b2 * v * v);
    let near_x_origin = u.abs() <= ROUNDOFF_ERROR;
    let near_y_origin = v.abs() <= ROUNDOFF_ERROR;
    if near_x_origin && near_y_origin {
        return if a < b {
            (if u < 0.0 { -a } else { a }, v)
        } else {
            (u, if v < 0.0 { -b } else { b })
        };
    }
    if near_x_origin {
        if a >= b || v.abs() >= b - a2 / b {
            return (u, if v >= 0.0 { b } else { -b });
        }
        let y = b2 * v / (b2 - a2);
        let ydb = y / b;
        return (a * (1.0 - ydb * ydb).abs().sqrt(), y);
    }
    if near_y_origin {
        if b >= a || u.abs() >= a - b2 / a {
            return (if u >= 0.0 { a } else { -a }, v);
        }
        let x = a2 * u / (a2 - b2);
        let xda = x / a;
        return (x, b * (1.0 - xda * xda).abs().sqrt());
    }
    let mut t = if (u / a).powi(2) + (v / b).powi(2) < 1.0 {
        0.0
    } else {
        a.max(b) * u.hypot(v)
    };
    let (mut p, mut q) = (t + a2, t + b2);
    for _ in 0..64 {
        p = t + a2;
        q = t + b2;
        let f = p * p * q * q - a2u2 * q * q - b2v2 * p * p;
        if f.abs() < 1e-9 {
            break;
        }
        let fp = 2.0 * (p * q * (p + q) - a2u2 * q - b2v2 * p);
        t -= f / fp;
    }
    (a2 * u / p, b2 * v / q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_kronrod_rules_are_exact_for_their_degrees() {
        let rule = |weights: &dyn Fn(usize) -> Option<f64>, p: i32| {
            let mut sum = 0.0;
            for (k, &x) in GK15_NODES.iter().enumerate() {
                if let Some(w) = weights(k) {
                    sum += if x == 0.0 {
                        w * 0f64.powi(p)
                    } else {
                        w * (x.powi(p) + (-x).powi(p))
                    };
                }
            }
            sum
        };
        let kronrod = |k: usize| Some(GK15_WEIGHTS[k]);
        let gauss = |k: usize| (k % 2 == 1).then(|| G7_WEIGHTS[k / 2]);
        for p in (0..=22).step_by(2) {
            let exact = 2.0 / (p as f64 + 1.0);
            assert!((rule(&kronrod, p) - exact).abs() < 1e-15, "K15, x^{p}");
            if p <= 12 {
                assert!((rule(&gauss, p) - exact).abs() < 1e-15, "G7, x^{p}");
            }
        }
    }

    /// Chords between random points of random ellipsoids (scaled as OpenSim scales them), half
    /// of them across the jump of the fan: the closest points of [`lagrange_parameter`] lie on
    /// the surface along its normal from the sample (to rounding); the fan's direction from
    /// [`fan_sum`] is that of the same closest points summed sample by sample to 1e-7 (the
    /// tolerances of the integration and of its end corrections; worst 5e-9), and OpenSim's to
    /// 1e-9 in most cases. Where they differ more (worst 3e-3), OpenSim's closest points are
    /// the ones in error: its `|f| < 1e-9` stops up to 0.1 (scaled) off the surface near the
    /// medial surface.
    #[test]
    fn fan_sum_matches_the_sample_by_sample_fan() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0f64;
        let mut crossing = 0;
        let mut against_opensim = Vec::new();
        for case in 0..400 {
            let radii = V3::new(
                0.005 + 0.03 * uniform(),
                0.005 + 0.03 * uniform(),
                0.005 + 0.03 * uniform(),
            );
            let a = radii * (3.0 / radii.sum());
            let mut on_surface = || {
                let d = V3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
                d / d.component_div(&a).norm()
            };
            let (r1, r2) = (on_surface(), on_surface());
            let r1r2 = r2 - r1;
            let k = a.imin();
            if r1[k] * r2[k] < 0.0 {
                crossing += 1;
            }
            let Some(fast) = fan_sum(&a, &r1, &r1r2) else {
                continue;
            };
            let mut polished = V3::zeros();
            for i in 1..NUM_FAN_SAMPLES - 1 {
                polished += fan_direction(&a, &r1, &r1r2, i as f64).unwrap();
            }
            let a2 = a.component_mul(&a);
            for x in [0.5, 37.0, 150.25, 297.5] {
                let p = r1 + (x / NUM_FAN_SAMPLES as f64) * r1r2;
                let t = lagrange_parameter(&a2, &a.component_mul(&p)).unwrap();
                let c = a2.component_mul(&p).component_div(&a2.add_scalar(t));
                let level = c.component_div(&a).norm_squared() - 1.0;
                assert!(
                    level.abs() < 1e-13,
                    "case {case}: {level:e} off the surface"
                );
                let normal = unit(&c.component_div(&a2));
                assert!(
                    (unit(&(c - p)) - normal).norm() < 1e-9,
                    "case {case}: not normal"
                );
            }
            let diff = (unit(&fast) - unit(&polished)).norm();
            worst = worst.max(diff);
            assert!(diff < 1e-7, "case {case}: {diff:e} ({fast} vs {polished})");
            let opensim = fan_sum_direct(&a, &r1, &r1r2, V3::repeat(f64::NAN));
            against_opensim.push((unit(&fast) - unit(&opensim)).norm());
        }
        against_opensim.sort_by(f64::total_cmp);
        let median = against_opensim[against_opensim.len() / 2];
        assert!(median < 1e-9, "{median:e}");
        assert!(
            crossing > 100,
            "{crossing} chords cross the shortest axis's plane"
        );
        eprintln!(
            "fan direction: worst {worst:.1e} against the polished samples; against OpenSim's, \
             median {median:.1e}, worst {:.1e}",
            against_opensim[against_opensim.len() - 1]
        );
    }
}
