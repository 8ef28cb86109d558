//! The axial technique's three closest points (one per coordinate plane's elliptical section)
//! side by side in the lanes of one AVX register.
//!
//! Each is OpenSim's `closestPointToEllipse` ([`closest_point_on_ellipse`]): Newton's method on
//! the Lagrange parameter, a chain of dependent divisions; one after the other, the three
//! chains wait on each other's mispredicted loop exits. Here each lane takes the same IEEE
//! operations in the same order as the scalar function (no fused multiply-add; `vdivpd`,
//! correctly rounded; ordered comparisons, false on NaN), a lane that has converged keeping its
//! values while the others go on, so the points are the scalar ones bit for bit. A lane near an
//! axis of its ellipse (OpenSim's special cases) takes the scalar function. The square root
//! of the start (`hypot`, from the C library) stays scalar too.
//!
//! Written with `std::arch` for AVX (checked at run time) rather than through pulp, whose
//! AVX2 instance would serve too: three lanes want no generic width, and the loop's
//! lane-wise freezing is one blend per value.

use std::arch::x86_64::*;

use super::{ROUNDOFF_ERROR, V3, closest_point_on_ellipse};

/// The four lanes of `v`.
#[target_feature(enable = "avx")]
#[inline]
fn lanes(v: __m256d) -> [f64; 4] {
    let lo = _mm256_castpd256_pd128(v);
    let hi = _mm256_extractf128_pd::<1>(v);
    [
        _mm_cvtsd_f64(lo),
        _mm_cvtsd_f64(_mm_unpackhi_pd(lo, lo)),
        _mm_cvtsd_f64(hi),
        _mm_cvtsd_f64(_mm_unpackhi_pd(hi, hi)),
    ]
}

/// `[closest_point(a, &sv[i], Some(i)); 3]` (each `Some`): the point of the section of the
/// ellipsoid `a` normal to axis `i` closest to `sv[i]`, the three in AVX lanes.
///
/// Calling it is `unsafe` outside AVX code: the CPU must have AVX
/// (`is_x86_feature_detected!("avx")`).
#[target_feature(enable = "avx")]
pub(super) fn axial_closest_points(a: &V3, sv: &[V3; 3]) -> [V3; 3] {
    // Lane i: the ellipse (ea, eb) and the point (u, v) of the section normal to axis i, as
    // `closest_point` passes them (axis 0: (a1, a2), (y, z); axis 1: (a2, a0), (z, x);
    // axis 2: (a0, a1), (x, y)); lane 3 repeats lane 2.
    let pick = |i: usize| match i {
        0 => (a[1], a[2], sv[0][1], sv[0][2]),
        1 => (a[2], a[0], sv[1][2], sv[1][0]),
        _ => (a[0], a[1], sv[2][0], sv[2][1]),
    };
    let e = [pick(0), pick(1), pick(2), pick(2)];
    let set = |f: &dyn Fn(usize) -> f64| _mm256_set_pd(f(3), f(2), f(1), f(0));
    let (ea, eb) = (set(&|l| e[l].0), set(&|l| e[l].1));
    let (u, v) = (set(&|l| e[l].2), set(&|l| e[l].3));
    let (mul, add, sub, div) = (_mm256_mul_pd, _mm256_add_pd, _mm256_sub_pd, _mm256_div_pd);

    let (a2, b2) = (mul(ea, ea), mul(eb, eb));
    let (a2u2, b2v2) = (mul(mul(a2, u), u), mul(mul(b2, v), v));
    // (u / a)^2 + (v / b)^2 < 1 (powi(2) is x * x); outside, t starts at max(a, b) hypot(u, v).
    let (x, y) = (div(u, ea), div(v, eb));
    let inside = _mm256_cmp_pd::<_CMP_LT_OQ>(add(mul(x, x), mul(y, y)), _mm256_set1_pd(1.0));
    let start = set(&|l| e[l].0.max(e[l].1) * e[l].2.hypot(e[l].3));
    let mut t = _mm256_blendv_pd(start, _mm256_setzero_pd(), inside);

    let mut p = add(t, a2);
    let mut q = add(t, b2);
    // Lanes still iterating (all bits set) and lanes done.
    let mut active = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    let tiny = _mm256_set1_pd(1e-9);
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let two = _mm256_set1_pd(2.0);
    for _ in 0..64 {
        p = _mm256_blendv_pd(p, add(t, a2), active);
        q = _mm256_blendv_pd(q, add(t, b2), active);
        // p * p * q * q - a2u2 * q * q - b2v2 * p * p
        let f = sub(
            sub(mul(mul(mul(p, p), q), q), mul(mul(a2u2, q), q)),
            mul(mul(b2v2, p), p),
        );
        let done = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(f, abs_mask), tiny);
        active = _mm256_andnot_pd(done, active);
        if _mm256_movemask_pd(active) == 0 {
            break;
        }
        // 2 * (p * q * (p + q) - a2u2 * q - b2v2 * p)
        let fp = mul(
            two,
            sub(sub(mul(mul(p, q), add(p, q)), mul(a2u2, q)), mul(b2v2, p)),
        );
        t = _mm256_blendv_pd(t, sub(t, div(f, fp)), active);
    }
    let (cx, cy) = (lanes(div(mul(a2, u), p)), lanes(div(mul(b2, v), q)));

    let mut out = [V3::zeros(); 3];
    for (i, o) in out.iter_mut().enumerate() {
        let (ea, eb, u, v) = e[i];
        let (x, y) = if u.abs() <= ROUNDOFF_ERROR || v.abs() <= ROUNDOFF_ERROR {
            closest_point_on_ellipse(ea, eb, u, v)
        } else {
            (cx[i], cy[i])
        };
        *o = match i {
            0 => V3::new(sv[0][0], x, y),
            1 => V3::new(y, sv[1][1], x),
            _ => V3::new(x, y, sv[2][2]),
        };
    }
    out
}
