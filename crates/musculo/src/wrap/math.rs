//! Small line and plane helpers with OpenSim's `WrapMath` semantics (tolerances included), so
//! that the wrap algorithms take the same branches as OpenSim's.

use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// OpenSim's `ROUNDOFF_ERROR` (SimmMacros.h).
pub(crate) const ROUNDOFF_ERROR: f64 = 2e-13;
/// OpenSim's `LINE_EPSILON` (WrapMath.cpp).
const LINE_EPSILON: f64 = 1e-5;

/// The quotients `n[i] / d[i]`, each correctly rounded as `/` is (IEEE 754 division, the same
/// numbers bit for bit), two at a time on x86-64 with SSE2's `divpd` (every x86-64 CPU has
/// it): independent divisions issue half as many divider instructions as one by one, which is
/// what the tangent-point iteration waits on.
#[inline(always)]
pub(crate) fn div_pairs<const N: usize>(n: [f64; N], d: [f64; N]) -> [f64; N] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_cvtsd_f64, _mm_div_pd, _mm_set_pd, _mm_unpackhi_pd};
        let mut q = [0.0; N];
        for i in (0..N / 2).map(|k| 2 * k) {
            // SAFETY: SSE2 is part of x86-64 itself (these intrinsics take no pointers); Rust
            // asks for `unsafe` all the same outside a `target_feature(enable = "sse2")`
            // function.
            #[allow(unsafe_code)]
            unsafe {
                let v = _mm_div_pd(_mm_set_pd(n[i + 1], n[i]), _mm_set_pd(d[i + 1], d[i]));
                q[i] = _mm_cvtsd_f64(v);
                q[i + 1] = _mm_cvtsd_f64(_mm_unpackhi_pd(v, v));
            }
        }
        if N % 2 == 1 {
            q[N - 1] = n[N - 1] / d[N - 1];
        }
        q
    }
    #[cfg(not(target_arch = "x86_64"))]
    std::array::from_fn(|i| n[i] / d[i])
}

/// OpenSim's `DSIGN`: +1 for zero and positive values, -1 for negative ones.
pub(crate) fn dsign(a: f64) -> i32 {
    if a >= 0.0 { 1 } else { -1 }
}

/// `v / |v|`, or zero for a zero vector; returns the norm too.
pub(crate) fn normalize_or_zero(v: &V3) -> (V3, f64) {
    let n = v.norm();
    if n > 0.0 {
        (v / n, n)
    } else {
        (V3::zeros(), 0.0)
    }
}

pub(crate) fn unit(v: &V3) -> V3 {
    normalize_or_zero(v).0
}

/// Closest point on the line through `line_pt` along `line` (any length) to `pt`, and its
/// parameter in units of `line` (`WrapMath::GetClosestPointOnLineToPoint`).
pub(crate) fn closest_point_on_line(pt: &V3, line_pt: &V3, line: &V3) -> (V3, f64) {
    let (v1, mag) = normalize_or_zero(&(pt - line_pt));
    let (v2, mag2) = normalize_or_zero(line);
    let t = v1.dot(&v2) * mag;
    (line_pt + t * v2, t / mag2)
}

/// Squared distance from `pt` to the line through `line_pt` along `line`.
pub(crate) fn distance_squared_to_line(pt: &V3, line_pt: &V3, line: &V3) -> f64 {
    let (c, _) = closest_point_on_line(pt, line_pt, line);
    (pt - c).norm_squared()
}

/// Mutually closest points of the lines `p1 -> p2` and `p3 -> p4` with their parameters (in
/// units of each segment), `None` if the lines are parallel (`WrapMath::IntersectLines`).
pub(crate) fn intersect_lines(p1: &V3, p2: &V3, p3: &V3, p4: &V3) -> Option<(V3, f64, V3, f64)> {
    let (vec1, mag1) = normalize_or_zero(&(p2 - p1));
    let (vec2, mag2) = normalize_or_zero(&(p4 - p3));
    let cross = vec1.cross(&vec2);
    let denom = cross.norm_squared();
    if denom.abs() <= ROUNDOFF_ERROR {
        return None;
    }
    let d = p3 - p1;
    let det = |row1: &V3| {
        d[0] * (row1[1] * cross[2] - row1[2] * cross[1])
            - d[1] * (row1[0] * cross[2] - row1[2] * cross[0])
            + d[2] * (row1[0] * cross[1] - row1[1] * cross[0])
    };
    let t = det(&vec1) / denom;
    let p_int2 = p3 + t * vec2;
    let s = det(&vec2) / denom;
    let p_int1 = p1 + s * vec1;
    Some((p_int1, s / mag1, p_int2, t / mag2))
}

/// Intersection of the segment `pt1 -> pt2` with the plane `n . x + d = 0`
/// (`WrapMath::IntersectLineSegPlane`).
pub(crate) fn intersect_segment_plane(pt1: &V3, pt2: &V3, n: &V3, d: f64) -> Option<V3> {
    let vec = pt2 - pt1;
    let dot = vec.dot(n);
    if dot.abs() < LINE_EPSILON {
        return None;
    }
    let t = (-d - n.dot(pt1)) / dot;
    if !(-LINE_EPSILON..=1.0 + LINE_EPSILON).contains(&t) {
        return None;
    }
    Some(pt1 + t * vec)
}

/// Rotation of `v` by `angle` (rad) about the unit `axis` (right hand).
pub(crate) fn rotate(v: &V3, axis: &V3, angle: f64) -> V3 {
    let (s, c) = angle.sin_cos();
    v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c))
}

/// `acos(a . b / (|a| |b|))` without clamping, as OpenSim computes angles: a cosine that
/// rounding puts beyond 1 gives NaN there and here alike.
pub(crate) fn acos_angle(a: &V3, b: &V3) -> f64 {
    (a.dot(b) / (a.norm() * b.norm())).acos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn divisions_in_pairs_are_the_divisions_bit_for_bit() {
        // Random finite operands over many binades, and the IEEE special values (zeros of both
        // signs, infinities, NaN, subnormals), each against Rust's `/`.
        let mut rng = crate::wrap::TestLcg::new(0x9e37_79b9_7f4a_7c15u64);
        let mut next = || rng.next_u64();
        let special = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE / 3.0,
            -5e-324,
            1.0,
            3.0,
        ];
        let mut value = |k: usize| {
            let bits = next();
            if k.is_multiple_of(7) {
                special[(bits % special.len() as u64) as usize]
            } else {
                // a random sign, mantissa and exponent within 2^-60 .. 2^60
                let exponent = 1023 - 60 + (bits >> 52) % 121;
                f64::from_bits((bits & 0x800f_ffff_ffff_ffff) | (exponent << 52))
            }
        };
        let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
        for case in 0..20_000 {
            let n: [f64; 9] = std::array::from_fn(|i| value(case + i));
            let d: [f64; 9] = std::array::from_fn(|i| value(case + 3 * i + 1));
            let q = div_pairs(n, d);
            for i in 0..9 {
                assert!(same(q[i], n[i] / d[i]), "{} / {}: {}", n[i], d[i], q[i]);
            }
            let q6 = div_pairs(
                [n[0], n[1], n[2], n[3], n[4], n[5]],
                [d[0], d[1], d[2], d[3], d[4], d[5]],
            );
            assert!((0..6).all(|i| same(q6[i], q[i])));
        }
    }
}
