//! OpenSim's `WrapEllipsoid`: an ellipsoid with semi-axes along the axes of its frame.
//!
//! OpenSim works in coordinates scaled by `3 / (a + b + c)` so that they are near 1; so does
//! this code, with OpenSim's constants, so that the iterations stop where OpenSim's do.

use std::f64::consts::PI;

use nalgebra::{Matrix4, Vector3, Vector4};

use super::math::{ROUNDOFF_ERROR, div_pairs, dsign, unit};
use super::{
    FanSampling, Quadrant, SurfacePoints, WrapError, WrapMethod, WrapOptions, WrapPath, WrapResult,
};

type V3 = Vector3<f64>;

#[cfg(target_arch = "x86_64")]
mod axial;

/// Below this axis alignment the wrapping plane comes from the fan alone.
const MU_BLEND_MIN: f64 = 0.7073;
/// Above this axis alignment the wrapping plane comes from the axial technique alone.
const MU_BLEND_MAX: f64 = 0.9;
/// Samples of the fan technique (the chord's divisions: samples `1..NUM_FAN_SAMPLES - 1`).
pub(super) const NUM_FAN_SAMPLES: usize = 300;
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
        self.wrap_line_with(p1, p2, quadrant, method, WrapOptions::OPENSIM)
    }

    /// [`wrap_line`](Self::wrap_line) with `options` (display points, fan sampling).
    pub(crate) fn wrap_line_with(
        &self,
        p1: &V3,
        p2: &V3,
        quadrant: Quadrant,
        method: WrapMethod,
        options: WrapOptions,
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

        let plane = self.wrapping_point(&a, &r1, &r2, &p1p2, method, options.fan);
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
            surface_points: match options.points {
                SurfacePoints::Keep => points.iter().map(|p| p / factor).collect(),
                SurfacePoints::Skip => Vec::new(),
            },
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
        fan: FanSampling,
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
        for i in 0..3 {
            t[i] = -r1[i] / r1r2[i];
            sv[i] = r1 + t[i] * r1r2;
        }
        let axial_c1 = axial_closest_points(a, &sv);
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
            // OpenSim reuses one output slot; a failed closest point keeps what it held.
            let v_sum = match fan {
                FanSampling::Subsampled { stride, tolerance } => {
                    super::fan::fan_sum_subsampled(a, r1, &r1r2, stride, tolerance)
                }
                FanSampling::OpenSim => None,
            }
            .unwrap_or_else(|| super::fan::fan_sum(a, r1, &r1r2, axial_c1[0]));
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
///
/// Its six divisions (`r / a^2` for the normal, `r / a` for the level) go two at a time
/// ([`div_pairs`]), the same quotients as `2.0 * r.component_div(&a.component_mul(a))` and
/// `r.component_div(a)`.
fn residuals(r: &V3, d: f64, p: &V3, a: &V3, vs: &V3, vs4: f64) -> Vector4<f64> {
    let a2 = a.component_mul(a);
    let q = div_pairs(
        [r[0], r[1], r[2], r[0], r[1], r[2]],
        [a2[0], a2[1], a2[2], a[0], a[1], a[2]],
    );
    let nr = 2.0 * V3::new(q[0], q[1], q[2]);
    Vector4::new(
        vs.dot(r) + vs4,
        V3::new(q[3], q[4], q[5]).norm_squared() - 1.0,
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
        // 2 r / a^2, 2 (2 r) / a^2 and 2 p / a^2, the divisions two at a time.
        let (r2, r4, p2) = (2.0 * *r, 2.0 * (2.0 * *r), 2.0 * p);
        let q = div_pairs(
            [
                r2[0], r2[1], r2[2], r4[0], r4[1], r4[2], p2[0], p2[1], p2[2],
            ],
            [
                a2[0], a2[1], a2[2], a2[0], a2[1], a2[2], a2[0], a2[1], a2[2],
            ],
        );
        for i in 0..3 {
            dedth[(i, 0)] = vs[i];
            dedth[(i, 1)] = q[i];
            dedth[(i, 2)] = q[3 + i];
            dedth[(i, 3)] = q[6 + i];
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
    // The sines and cosines first (calls into the C library), then the points from them in a
    // loop without calls, which the compiler may vectorise (the same operations per point).
    points.extend((1..segments).map(|i| {
        let (s, c) = (i as f64 * dphi).sin_cos();
        V3::new(s, c, 0.0)
    }));
    for point in &mut points[1..] {
        let (s, c) = (point[0], point[1]);
        let ray = c * ar1 + s * vsy;
        let f1 = ray.component_div(a);
        let aa = f1.dot(&f1);
        let bb = 2.0 * f1.dot(&f2);
        let mu = (-bb + (bb * bb - 4.0 * aa * cc).sqrt()) / (2.0 * aa);
        *point = a0 + mu * ray;
    }
    points.push(*r2);
    let length = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    (length, points)
}

/// `closest_point(a, &sv[i], Some(i))` for the three axes (always a point): side by side in
/// AVX lanes where the CPU has AVX ([`axial`], the same points bit for bit), else one by one.
fn axial_closest_points(a: &V3, sv: &[V3; 3]) -> [V3; 3] {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, checked just above.
        #[allow(unsafe_code)]
        return unsafe { axial::axial_closest_points(a, sv) };
    }
    std::array::from_fn(|i| closest_point(a, &sv[i], Some(i)).unwrap_or(V3::repeat(f64::NAN)))
}

/// The point of the ellipsoid with semi-axes `a` closest to `p` (Eberly, Graphics Gems IV, as
/// OpenSim's `findClosestPoint`): in the elliptical section normal to `special_axis`, or to a
/// coordinate plane `p` lies on; otherwise by Newton's method on the Lagrange parameter. `None`
/// where OpenSim's 64 Newton steps do not converge (OpenSim then leaves its output unchanged).
pub(super) fn closest_point(a: &V3, p: &V3, special_axis: Option<usize>) -> Option<V3> {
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
            return Some(V3::new(a2[0] * u / pp, a2[1] * v / q, a2[2] * w / r));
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
    fn the_axial_closest_points_in_lanes_are_the_scalar_ones_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if !std::arch::is_x86_feature_detected!("avx") {
            eprintln!("no AVX on this machine: nothing to compare");
            return;
        }
        let mut rng = crate::wrap::TestLcg::new(0x853c_49e6_748f_ea9bu64);
        let mut next = || rng.next_f64();
        let same = |x: &V3, y: &V3| {
            (0..3).all(|k| x[k].to_bits() == y[k].to_bits() || (x[k].is_nan() && y[k].is_nan()))
        };
        for case in 0..20_000 {
            let a = V3::new(0.3 + 2.0 * next(), 0.3 + 2.0 * next(), 0.3 + 2.0 * next());
            // Points inside and outside, some on an axis of their section (OpenSim's special
            // cases), some not finite.
            let mut sv: [V3; 3] = std::array::from_fn(|_| {
                V3::new(next() - 0.5, next() - 0.5, next() - 0.5) * (1.0 + 4.0 * next())
            });
            match case % 10 {
                0 => sv[case % 3][(case / 3) % 3] = 0.0,
                1 => sv[case % 3][(case / 3) % 3] = 1e-14,
                2 => sv[1][0] = f64::NAN,
                3 => sv[2][1] = f64::INFINITY,
                _ => {}
            }
            let lanes = axial_closest_points(&a, &sv);
            for i in 0..3 {
                let scalar = closest_point(&a, &sv[i], Some(i)).unwrap();
                assert!(
                    same(&lanes[i], &scalar),
                    "a {a:?} sv {:?} axis {i}: {:?} vs {scalar:?}",
                    sv[i],
                    lanes[i]
                );
            }
        }
    }

    #[test]
    fn the_surface_polyline_is_the_point_by_point_loop_bit_for_bit() {
        // OpenSim's loop, each point from its own sine and cosine, against the split loops.
        let one_by_one = |r1: &V3, r2: &V3, a: &V3, vs: &V3, vs4: f64, far: bool, factor: f64| {
            let segments =
                (((r1 - r2).norm() / factor / SEGMENT_LENGTH) as usize).min(MAX_SEGMENTS);
            let imax = (0..3).fold(0, |m, i| if vs[i].abs() > vs[m].abs() { i } else { m });
            let mut u = V3::zeros();
            u[imax] = 1.0;
            let a0 = u * (-vs4 / vs.dot(&u));
            let (ar1, ar2) = (unit(&(r1 - a0)), unit(&(r2 - a0)));
            let phi0 = ar1.dot(&ar2).acos();
            let dphi = if far {
                -(2.0 * PI - phi0) / segments as f64
            } else {
                phi0 / segments as f64
            };
            let vsy = unit(&ar1.cross(&ar2)).cross(&ar1);
            let f2 = a0.component_div(a);
            let cc = f2.dot(&f2) - 1.0;
            let mut points = vec![*r1];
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
            let length: f64 = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            (length, points)
        };
        let mut rng = crate::wrap::TestLcg::new(0x9e37_79b9_7f4a_7c15u64);
        let mut next = || rng.next_f64();
        let mut compared = 0;
        for case in 0..2000 {
            let a = V3::new(0.3 + 2.0 * next(), 0.3 + 2.0 * next(), 0.3 + 2.0 * next());
            let a = a * (3.0 / a.sum());
            // Two surface points and the plane through them and a third one.
            let on_surface = |v: V3| v.component_mul(&a) / v.norm();
            let dir = |n: &mut dyn FnMut() -> f64| V3::new(n() - 0.5, n() - 0.5, n() - 0.5);
            let (r1, r2) = (on_surface(dir(&mut next)), on_surface(dir(&mut next)));
            let third = on_surface(dir(&mut next));
            let vs = unit(&(r2 - r1).cross(&(third - r1)));
            let vs4 = -vs.dot(&r1);
            let factor = 10.0 + 90.0 * next();
            let far = case % 2 == 1;
            let (length, points) = surface_polyline(&r1, &r2, &a, &vs, vs4, far, factor);
            let (expected, expected_points) = one_by_one(&r1, &r2, &a, &vs, vs4, far, factor);
            let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
            assert!(same(length, expected), "{length} vs {expected}");
            assert_eq!(points.len(), expected_points.len());
            for (p, q) in points.iter().zip(&expected_points) {
                assert!((0..3).all(|k| same(p[k], q[k])), "{p:?} vs {q:?}");
            }
            compared += usize::from(points.len() > 10);
        }
        assert!(compared > 1000, "{compared}");
    }

    #[test]
    fn residuals_with_paired_divisions_are_nalgebras_bit_for_bit() {
        // The residuals as written with nalgebra's component-wise divisions, against the
        // paired ones, at random points near random ellipsoids (scaled units).
        let nalgebra = |r: &V3, d: f64, p: &V3, a: &V3, vs: &V3, vs4: f64| {
            let nr = 2.0 * r.component_div(&a.component_mul(a));
            Vector4::new(
                vs.dot(r) + vs4,
                r.component_div(a).norm_squared() - 1.0,
                nr.dot(r) + d,
                nr.dot(p) + d,
            )
        };
        let mut rng = crate::wrap::TestLcg::new(0x2545_f491_4f6c_dd1du64);
        let mut next = || rng.next_f64();
        for _ in 0..20_000 {
            let a = V3::new(0.3 + 2.0 * next(), 0.3 + 2.0 * next(), 0.3 + 2.0 * next());
            let r = V3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 4.0;
            let p = V3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 8.0;
            let vs = unit(&V3::new(next() - 0.5, next() - 0.5, next() - 0.5));
            let (d, vs4) = (next() - 0.5, next() - 0.5);
            let x = residuals(&r, d, &p, &a, &vs, vs4);
            let y = nalgebra(&r, d, &p, &a, &vs, vs4);
            assert!(
                (0..4).all(|i| x[i].to_bits() == y[i].to_bits()),
                "{x:?} vs {y:?}"
            );
        }
    }
}
