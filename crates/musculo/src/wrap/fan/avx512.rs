//! The fan's blocks hand-written for AVX-512F with `std::arch` (eight `f64` lanes per register).
//!
//! Why by hand: [`pulp`] (faer's SIMD layer, which runs the portable blocks of the parent module
//! on AVX2) offers AVX-512 only through its `x86-v4` feature, and that feature would switch
//! faer's own kernels (COMAK's KKT solves) to AVX-512 as well, changing their rounding with the
//! machine. This module is the fan's alone; nothing else changes instruction set.
//!
//! Bit for bit the portable blocks: each lane takes the same IEEE operations in the same order
//! as the portable [`block`](super::block) (written out below operation by operation, left to
//! right as Rust evaluates them); no fused multiply-add (`_mm512_fmadd_pd` is never called, and
//! LLVM does not contract the separate `_mm512_mul_pd` and `_mm512_add_pd`); the divisions and
//! square roots are `_mm512_div_pd` / `_mm512_maskz_div_pd` (`vdivpd`) and `_mm512_sqrt_pd`
//! (`vsqrtpd`), correctly rounded as IEEE 754 requires, not the approximations
//! `_mm512_rcp14_pd` / `_mm512_rsqrt14_pd`; comparisons are ordered (`_CMP_LT_OQ`,
//! `_CMP_LE_OQ`, `_CMP_GT_OQ`: false on NaN, as Rust's `<`, `<=` and `>`). The unit tests of the
//! parent module compare the result with the portable blocks bit for bit.

use std::arch::x86_64::*;

use super::{Block, NUM_FAN_SAMPLES, ROUNDOFF_ERROR, SAMPLES, V3};

/// The fan's sample fractions `i / 300` for the lanes `i = 1..`, the lanes past the last
/// sample repeating it (as `consecutive`): OpenSim's divisions, done once (Rust evaluates
/// floating-point arithmetic in constants with the same IEEE operations as at run time).
const FRACTIONS: [f64; 304] = {
    let mut s = [0.0; 304];
    let mut l = 0;
    while l < s.len() {
        let i = if l + 1 < SAMPLES { l + 1 } else { SAMPLES };
        s[l] = i as f64 / NUM_FAN_SAMPLES as f64;
        l += 1;
    }
    s
};

/// Eight lanes of `x` (at least eight long).
#[target_feature(enable = "avx512f")]
#[inline]
fn load(x: &[f64]) -> __m512d {
    assert!(x.len() >= 8);
    // SAFETY: eight readable f64 (checked above); `loadu` needs no alignment.
    #[allow(unsafe_code)]
    unsafe {
        _mm512_loadu_pd(x.as_ptr())
    }
}

/// Eight lanes into `x` (at least eight long).
#[target_feature(enable = "avx512f")]
#[inline]
fn store(x: &mut [f64], v: __m512d) {
    assert!(x.len() >= 8);
    // SAFETY: eight writable f64 (checked above); `storeu` needs no alignment.
    #[allow(unsafe_code)]
    unsafe {
        _mm512_storeu_pd(x.as_mut_ptr(), v)
    }
}

/// The portable [`block`](super::block) for the samples `first + 1 ..= first + N` (past the
/// last sample, the last one repeated, as `consecutive`), `V = N / 8` registers at a time, into
/// `out`'s closest points, unit vectors and `t`. Returns the lanes' masks (bit `l` for lane
/// `l`): converged and special, which [`with_flags`] writes into `out` where
/// [`Block::accumulate`] needs them.
#[target_feature(enable = "avx512f")]
#[inline]
fn run<const N: usize, const V: usize>(
    a: &V3,
    r1: &V3,
    r1r2: &V3,
    first: usize,
    out: &mut Block<N>,
) -> (u64, u64) {
    debug_assert_eq!(N, 8 * V);
    let set = _mm512_set1_pd;
    let (mul, add, sub, div) = (_mm512_mul_pd, _mm512_add_pd, _mm512_sub_pd, _mm512_div_pd);
    let a2s = [a[0] * a[0], a[1] * a[1], a[2] * a[2]];
    let a2 = [set(a2s[0]), set(a2s[1]), set(a2s[2])];
    let a_max = set(a.max());
    let zero = _mm512_setzero_pd();

    let mut p = [[zero; V]; 3];
    let mut t = [zero; V];
    let mut w2 = [[zero; V]; 3]; // a2u2, b2v2, c2w2
    let mut special_bits = 0;
    let mut all_inside = true;
    for v in 0..V {
        let s = load(&FRACTIONS[first + 8 * v..]);
        for k in 0..3 {
            p[k][v] = add(set(r1[k]), mul(s, set(r1r2[k])));
        }
        let [u, y, w] = [p[0][v], p[1][v], p[2][v]];
        let near = |x| _mm512_cmp_pd_mask::<_CMP_LE_OQ>(_mm512_abs_pd(x), set(ROUNDOFF_ERROR));
        special_bits |= u64::from(near(u) | near(y) | near(w)) << (8 * v);
        let (x, yy, z) = (div(u, set(a[0])), div(y, set(a[1])), div(w, set(a[2])));
        let level = add(add(mul(x, x), mul(yy, yy)), mul(z, z));
        let inside = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(level, set(1.0));
        // Samples on the chord lie inside but for rounding at its ends: the square root only
        // where a lane is outside.
        all_inside &= inside == 0xff;
        t[v] = if inside == 0xff {
            zero
        } else {
            let norm = _mm512_sqrt_pd(add(add(mul(u, u), mul(y, y)), mul(w, w)));
            _mm512_mask_blend_pd(inside, mul(a_max, norm), zero)
        };
        for k in 0..3 {
            w2[k][v] = mul(mul(a2[k], p[k][v]), p[k][v]);
        }
    }

    let mut converged: [__mmask8; V] = [0; V];
    let mut steps = 0..64;
    if all_inside {
        // Every lane starts at t = 0, where t + a^2 is a^2 exactly: the first step's products
        // that do not depend on the lane are computed once (the same operations on the same
        // values as below), then the loop goes on from the second step.
        let [pp, q, r] = a2s;
        let (p2, q2, r2) = (pp * pp, q * q, r * r);
        let p2q2r2 = p2 * q2 * r2;
        let (pq, pr, qr) = (pp * q, pp * r, q * r);
        let pqr = pq * r;
        let lead = pqr * (qr + pr + pq);
        let (qpr, ppr, ppq) = (q + r, pp + r, pp + q);
        let mut f = [zero; V];
        let mut all = true;
        for v in 0..V {
            let f0 = sub(set(p2q2r2), mul(mul(w2[0][v], set(q2)), set(r2)));
            let f1 = sub(f0, mul(mul(w2[1][v], set(p2)), set(r2)));
            f[v] = sub(f1, mul(mul(w2[2][v], set(p2)), set(q2)));
            converged[v] |= _mm512_cmp_pd_mask::<_CMP_LT_OQ>(_mm512_abs_pd(f[v]), set(1e-9));
            all &= converged[v] == 0xff;
        }
        steps = if all { 64..64 } else { 1..64 };
        if !all {
            for v in 0..V {
                let g0 = sub(set(lead), mul(mul(w2[0][v], set(qr)), set(qpr)));
                let g1 = sub(g0, mul(mul(w2[1][v], set(pr)), set(ppr)));
                let g2 = sub(g1, mul(mul(w2[2][v], set(pq)), set(ppq)));
                let fp = mul(set(2.0), g2);
                let next = sub(t[v], div(f[v], fp));
                t[v] = _mm512_mask_blend_pd(converged[v], next, t[v]);
            }
        }
    }
    for _ in steps {
        let mut f = [zero; V];
        let mut all = true;
        for v in 0..V {
            let (pp, q, r) = (add(t[v], a2[0]), add(t[v], a2[1]), add(t[v], a2[2]));
            let (p2, q2, r2) = (mul(pp, pp), mul(q, q), mul(r, r));
            // p2 * q2 * r2 - a2u2 * q2 * r2 - b2v2 * p2 * r2 - c2w2 * p2 * q2
            let f0 = sub(mul(mul(p2, q2), r2), mul(mul(w2[0][v], q2), r2));
            let f1 = sub(f0, mul(mul(w2[1][v], p2), r2));
            f[v] = sub(f1, mul(mul(w2[2][v], p2), q2));
            converged[v] |= _mm512_cmp_pd_mask::<_CMP_LT_OQ>(_mm512_abs_pd(f[v]), set(1e-9));
            all &= converged[v] == 0xff;
        }
        if all {
            break;
        }
        for v in 0..V {
            let (pp, q, r) = (add(t[v], a2[0]), add(t[v], a2[1]), add(t[v], a2[2]));
            let (pq, pr, qr) = (mul(pp, q), mul(pp, r), mul(q, r));
            let pqr = mul(pq, r);
            // 2 * (pqr * (qr + pr + pq) - a2u2 * qr * (q + r) - b2v2 * pr * (pp + r)
            //      - c2w2 * pq * (pp + q))
            let g0 = sub(
                mul(pqr, add(add(qr, pr), pq)),
                mul(mul(w2[0][v], qr), add(q, r)),
            );
            let g1 = sub(g0, mul(mul(w2[1][v], pr), add(pp, r)));
            let g2 = sub(g1, mul(mul(w2[2][v], pq), add(pp, q)));
            let fp = mul(set(2.0), g2);
            let next = sub(t[v], div(f[v], fp));
            t[v] = _mm512_mask_blend_pd(converged[v], next, t[v]);
        }
    }

    for v in 0..V {
        let lanes = 8 * v..;
        let mut d = [zero; 3];
        for k in 0..3 {
            let c = div(mul(a2[k], p[k][v]), add(t[v], a2[k]));
            d[k] = sub(c, p[k][v]);
            store(&mut out.c[k][lanes.clone()], c);
        }
        let n = _mm512_sqrt_pd(add(add(mul(d[0], d[0]), mul(d[1], d[1])), mul(d[2], d[2])));
        let positive = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(n, zero);
        for (unit, d) in out.unit.iter_mut().zip(d) {
            store(
                &mut unit[lanes.clone()],
                _mm512_maskz_div_pd(positive, d, n),
            );
        }
        store(&mut out.t[lanes], t[v]);
    }
    let converged_bits = (0..V).fold(0, |m, v| m | u64::from(converged[v]) << (8 * v));
    (converged_bits, special_bits)
}

/// `b` with its lanes' flags from [`run`]'s masks.
#[inline(always)]
fn with_flags<const N: usize>(b: &mut Block<N>, (converged, special): (u64, u64)) -> &Block<N> {
    for l in 0..N {
        b.converged[l] = converged & (1 << l) != 0;
        b.special[l] = special & (1 << l) != 0;
    }
    b
}

/// [`Block::accumulate`] for a block whose `count` first lanes all converged and none is
/// special (nearly every block): the same additions in the same order, without the flags.
#[inline(always)]
fn accumulate_regular<const N: usize>(b: &Block<N>, count: usize, last: &mut V3, sum: &mut V3) {
    for l in 0..count {
        *sum += V3::new(b.unit[0][l], b.unit[1][l], b.unit[2][l]);
    }
    let l = count - 1;
    *last = V3::new(b.c[0][l], b.c[1][l], b.c[2][l]);
}

/// A block for [`run`] to fill.
#[inline(always)]
fn empty<const N: usize>() -> Block<N> {
    Block {
        c: [[0.0; N]; 3],
        unit: [[0.0; N]; 3],
        converged: [false; N],
        special: [false; N],
        t: [0.0; N],
    }
}

/// [`super::fan_sum`] with the blocks above: eight blocks of 32 samples and one of 48 lanes
/// for the last 42 (one Newton loop fewer than the portable code's tail of 16 after nine of
/// 32; each sample's steps are its own either way), summed in sample order by the same
/// [`Block::accumulate`].
///
/// Calling it is `unsafe` outside AVX-512F code: the CPU must have AVX-512F
/// (`is_x86_feature_detected!("avx512f")`).
#[target_feature(enable = "avx512f")]
pub(super) fn fan_sum(a: &V3, r1: &V3, r1r2: &V3, init: V3) -> V3 {
    let mut last = init;
    let mut sum = V3::zeros();
    let mut first = 0;
    let mut b = empty::<32>();
    while first + 32 + 42 <= SAMPLES {
        // the last 42 samples left for the block of 48
        let flags = run::<32, 4>(a, r1, r1r2, first, &mut b);
        if flags == (u64::from(u32::MAX), 0) {
            accumulate_regular(&b, 32, &mut last, &mut sum);
        } else {
            with_flags(&mut b, flags).accumulate(a, r1, r1r2, first, &mut last, &mut sum);
        }
        first += 32;
    }
    let mut b = empty::<48>();
    while first < SAMPLES {
        let (converged, special) = run::<48, 6>(a, r1, r1r2, first, &mut b);
        let count = 48.min(SAMPLES - first);
        let lanes = (1 << count) - 1;
        if converged & lanes == lanes && special & lanes == 0 {
            accumulate_regular(&b, count, &mut last, &mut sum);
        } else {
            with_flags(&mut b, (converged, special))
                .accumulate(a, r1, r1r2, first, &mut last, &mut sum);
        }
        first += 48;
    }
    sum
}
