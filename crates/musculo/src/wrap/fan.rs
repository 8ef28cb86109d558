//! OpenSim's "fan" for the ellipsoid's wrapping plane, several closest points at a time.
//!
//! The fan (`WrapEllipsoid::calcWrappingPlane`, hybrid method) samples the chord through the
//! ellipsoid at `i / 300`, `i = 1..=298`, finds each sample's closest surface point with
//! OpenSim's `findClosestPoint` (Newton's method on the Lagrange parameter `t` from `t = 0`, until
//! `|f(t)| < 1e-9`, at most 64 steps) and sums the unit vectors from the samples to their points.
//! Done one sample after the other, those 298 Newton iterations were most of the path pass.
//!
//! Here the samples go through the same iteration in blocks of [`LANES`], structure of arrays:
//! every lane takes OpenSim's steps with the same floating-point operations in the same order
//! (no fused multiply-add, no reassociation: Rust never contracts or reorders them), and a lane
//! whose `|f|` fell below `1e-9` keeps its `t` while the others go on, so each closest point,
//! each unit vector and the sum (still added in sample order) are those of the sample-by-sample
//! loop **bit for bit**, whatever the instruction set. [`pulp`] (faer's SIMD layer) picks the
//! widest instruction set of the machine at run time (AVX2 on x86-64 where present), which is
//! safe code here; on a CPU with AVX-512F the same blocks written with `std::arch` for it run
//! instead ([`avx512`], which says why they are hand-written). The rare samples that OpenSim
//! treats otherwise keep its scalar path: a sample on a coordinate plane (the ellipse of that
//! section) and a sample whose 64 steps do not converge (OpenSim then keeps the previous
//! sample's point in its reused output slot).
//!
//! [`fan_sum_subsampled`] is the faster option of [`super::FanSampling::Subsampled`]: OpenSim's
//! closest points at every `stride`-th sample and wherever OpenSim's own point may be further
//! than a tolerance from the exact one (near the chord's crossing of the medial plane, next to
//! the surface), the skipped samples accounted for by the Euler-Maclaurin formula. It is not
//! OpenSim's number to rounding (`docs/performance.md` gives the measured trade-off).

use nalgebra::Vector3;

use super::ellipsoid::{NUM_FAN_SAMPLES, closest_point};
use super::math::{ROUNDOFF_ERROR, unit};

#[cfg(target_arch = "x86_64")]
mod avx512;

type V3 = Vector3<f64>;

/// Samples per block: enough independent Newton iterations to fill the vector units (four
/// AVX2 registers of four lanes, eight of two on SSE2) while the lanes' step counts, which vary
/// smoothly along the chord, stay close.
const LANES: usize = 32;
/// The fan's samples, `i = 1..=NUM_FAN_SAMPLES - 2`.
const SAMPLES: usize = NUM_FAN_SAMPLES - 2;

/// Sum over the fan's samples `s_i = r1 + (i / 300) r1r2` of the unit vectors from `s_i` to
/// its closest point on the ellipsoid with semi-axes `a` (scaled units, as OpenSim's
/// `calcWrappingPlane`), where a sample without a converged point reuses the last one that had
/// one (`init` before any).
///
/// On a CPU with AVX-512F the blocks written for it in [`avx512`] run, else pulp's choice of
/// instruction set (AVX2 where present) for the portable blocks below: the same numbers bit
/// for bit either way.
pub(super) fn fan_sum(a: &V3, r1: &V3, r1r2: &V3, init: V3) -> V3 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU has AVX-512F, checked just above.
        #[allow(unsafe_code)]
        return unsafe { avx512::fan_sum(a, r1, r1r2, init) };
    }
    pulp::Arch::new().dispatch(Fan { a, r1, r1r2, init })
}

struct Fan<'a> {
    a: &'a V3,
    r1: &'a V3,
    r1r2: &'a V3,
    init: V3,
}

impl pulp::WithSimd for Fan<'_> {
    type Output = V3;

    // Inlined into pulp's function compiled for the detected instruction set, so that the lane
    // loops below are vectorised for it.
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> V3 {
        let mut last = self.init;
        let mut sum = V3::zeros();
        let mut first = 0;
        while first + LANES <= SAMPLES {
            let b = block::<LANES>(self.a, self.r1, self.r1r2, &consecutive(first));
            b.accumulate(self.a, self.r1, self.r1r2, first, &mut last, &mut sum);
            first += LANES;
        }
        // The last 10 samples in one run of 16 lanes.
        while first < SAMPLES {
            let b = block::<16>(self.a, self.r1, self.r1r2, &consecutive(first));
            b.accumulate(self.a, self.r1, self.r1r2, first, &mut last, &mut sum);
            first += 16;
        }
        sum
    }
}

/// The sample indices `first + 1 ..= first + N`, the lanes past the last sample repeating it
/// (they are not summed).
#[inline(always)]
fn consecutive<const N: usize>(first: usize) -> [usize; N] {
    std::array::from_fn(|l| (first + l + 1).min(SAMPLES))
}

/// What became of a block's samples.
struct Block<const N: usize> {
    /// Closest points.
    c: [[f64; N]; 3],
    /// Unit vectors from the samples to `c`.
    unit: [[f64; N]; 3],
    /// Converged (`c` and `unit` hold OpenSim's values).
    converged: [bool; N],
    /// On a coordinate plane: OpenSim's elliptical section, left to the scalar code.
    special: [bool; N],
    /// OpenSim's Lagrange parameter where it stopped.
    t: [f64; N],
}

/// The samples `index` (`1..=298`) through OpenSim's Newton iteration, lane by lane.
#[inline(always)]
fn block<const N: usize>(a: &V3, r1: &V3, r1r2: &V3, index: &[usize; N]) -> Block<N> {
    let a2 = [a[0] * a[0], a[1] * a[1], a[2] * a[2]];
    let a_max = a.max();
    let mut p = [[0.0; N]; 3];
    let mut t = [0.0; N];
    let mut special = [false; N];
    for l in 0..N {
        let s = index[l] as f64 / NUM_FAN_SAMPLES as f64;
        for k in 0..3 {
            p[k][l] = r1[k] + s * r1r2[k];
        }
        let (u, v, w) = (p[0][l], p[1][l], p[2][l]);
        special[l] =
            u.abs() <= ROUNDOFF_ERROR || v.abs() <= ROUNDOFF_ERROR || w.abs() <= ROUNDOFF_ERROR;
        let (x, y, z) = (u / a[0], v / a[1], w / a[2]);
        let inside = x * x + y * y + z * z < 1.0;
        let norm = (u * u + v * v + w * w).sqrt();
        t[l] = if inside { 0.0 } else { a_max * norm };
    }
    let mut a2u2 = [0.0; N];
    let mut b2v2 = [0.0; N];
    let mut c2w2 = [0.0; N];
    for l in 0..N {
        a2u2[l] = a2[0] * p[0][l] * p[0][l];
        b2v2[l] = a2[1] * p[1][l] * p[1][l];
        c2w2[l] = a2[2] * p[2][l] * p[2][l];
    }
    let mut converged = [false; N];
    for _ in 0..64 {
        let mut f = [0.0; N];
        let mut all = true;
        for l in 0..N {
            let (pp, q, r) = (t[l] + a2[0], t[l] + a2[1], t[l] + a2[2]);
            let (p2, q2, r2) = (pp * pp, q * q, r * r);
            f[l] = p2 * q2 * r2 - a2u2[l] * q2 * r2 - b2v2[l] * p2 * r2 - c2w2[l] * p2 * q2;
            converged[l] |= f[l].abs() < 1e-9;
            all &= converged[l];
        }
        if all {
            break;
        }
        for l in 0..N {
            let (pp, q, r) = (t[l] + a2[0], t[l] + a2[1], t[l] + a2[2]);
            let (pq, pr, qr) = (pp * q, pp * r, q * r);
            let pqr = pq * r;
            let fp = 2.0
                * (pqr * (qr + pr + pq)
                    - a2u2[l] * qr * (q + r)
                    - b2v2[l] * pr * (pp + r)
                    - c2w2[l] * pq * (pp + q));
            let next = t[l] - f[l] / fp;
            t[l] = if converged[l] { t[l] } else { next };
        }
    }
    let mut c = [[0.0; N]; 3];
    let mut u = [[0.0; N]; 3];
    for l in 0..N {
        let mut d = [0.0; 3];
        for k in 0..3 {
            c[k][l] = a2[k] * p[k][l] / (t[l] + a2[k]);
            d[k] = c[k][l] - p[k][l];
        }
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        for k in 0..3 {
            u[k][l] = if n > 0.0 { d[k] / n } else { 0.0 };
        }
    }
    Block {
        c,
        unit: u,
        converged,
        special,
        t,
    }
}

impl<const N: usize> Block<N> {
    /// How far OpenSim's unit vectors of the samples `index` may be from the exact ones:
    /// stopped where `|f(t)| < 1e-9`, about `1e-9 / |f'(t)|` from the root, the closest point
    /// is off by `|dc/dt|` times that and the unit vector by that over the distance from the
    /// sample (first order; infinite or NaN where `f'` or the distance vanishes).
    #[inline(always)]
    fn bounds(&self, a: &V3, r1: &V3, r1r2: &V3, index: &[usize; N]) -> [f64; N] {
        let a2 = [a[0] * a[0], a[1] * a[1], a[2] * a[2]];
        let mut bound = [0.0; N];
        for l in 0..N {
            let s = index[l] as f64 / NUM_FAN_SAMPLES as f64;
            let t = self.t[l];
            let (mut dc, mut d, mut w) = ([0.0; 3], [0.0; 3], [0.0; 3]);
            for k in 0..3 {
                let p = r1[k] + s * r1r2[k];
                w[k] = a2[k] * p * p;
                dc[k] = self.c[k][l] / (t + a2[k]);
                d[k] = self.c[k][l] - p;
            }
            let (pp, q, r) = (t + a2[0], t + a2[1], t + a2[2]);
            let (pq, pr, qr) = (pp * q, pp * r, q * r);
            let fp = 2.0
                * (pq * r * (qr + pr + pq)
                    - w[0] * qr * (q + r)
                    - w[1] * pr * (pp + r)
                    - w[2] * pq * (pp + q));
            let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            bound[l] = 1e-9 / fp.abs() * norm(dc) / norm(d);
        }
        bound
    }

    /// Add the block's unit vectors to `sum` in sample order, `last` the last closest point
    /// found (OpenSim's output slot).
    #[inline(always)]
    fn accumulate(&self, a: &V3, r1: &V3, r1r2: &V3, first: usize, last: &mut V3, sum: &mut V3) {
        for l in 0..N.min(SAMPLES - first) {
            if self.converged[l] && !self.special[l] {
                *last = V3::new(self.c[0][l], self.c[1][l], self.c[2][l]);
                *sum += V3::new(self.unit[0][l], self.unit[1][l], self.unit[2][l]);
                continue;
            }
            let s = (first + l + 1) as f64 / NUM_FAN_SAMPLES as f64;
            let sample = r1 + s * r1r2;
            if self.special[l] {
                *last = closest_point(a, &sample, None).unwrap_or(*last);
            }
            *sum += unit(&(*last - sample));
        }
    }
}

/// Below this many steps of the coarse grid a smooth stretch of [`fan_sum_subsampled`] is taken
/// sample by sample (the end corrections take seven grid samples from each end).
const MIN_COARSE_STEPS: usize = 8;
/// One-sided seven-point differences at `x_0` (grid step 1) of the first, third and fifth
/// derivatives, from the samples `x_0, ..., x_6`.
const D1: [f64; 7] = [-49.0 / 20.0, 6.0, -7.5, 20.0 / 3.0, -3.75, 1.2, -1.0 / 6.0];
const D3: [f64; 7] = [
    -49.0 / 8.0,
    29.0,
    -461.0 / 8.0,
    62.0,
    -307.0 / 8.0,
    13.0,
    -15.0 / 8.0,
];
const D5: [f64; 7] = [-3.5, 20.0, -47.5, 60.0, -42.5, 16.0, -2.5];

/// The fan's sum as [`fan_sum`] computes it, from OpenSim's closest points at every `stride`-th
/// sample and at every sample where OpenSim's own point may be further than `tolerance` from
/// the exact one; `None` (the caller then takes [`fan_sum`]) where a sample needs one of
/// OpenSim's special cases (a coordinate plane, no convergence).
///
/// OpenSim's iteration stops at `|f| < 1e-9`, within about `1e-9 / |f'|` of the root, which
/// moves the unit vector from the sample by up to `1e-9 |dc/dt| / (|f'| |c - s|)` (first order;
/// [`Block::bounds`]). That is small where the closest point is well defined and large near
/// where the chord crosses the plane of the two longest semi-axes (the closest point jumps
/// there and `f'` vanishes; OpenSim's points are up to 0.1 off in scaled units) and next to
/// the surface. Between two grid samples whose bound is below `tolerance` the unit vectors
/// are the smooth function of the index that the exact closest points give, to `tolerance`;
/// each such stretch `i = m..=n` on the grid `x_j = m + j s` is summed by the difference of the
/// Euler-Maclaurin formulas of the unit and the coarse step,
/// `sum_i g(i) = s sum_j g(x_j) + (1 - s) / 2 (g_m + g_n) + (1 - s^2) / 12 (g'_n - g'_m)
/// - (1 - s^4) / 720 (g'''_n - g'''_m) + (1 - s^6) / 30240 (g^(5)_n - g^(5)_m)`, the
/// derivatives from seven grid samples at each end (one-sided differences). Every other
/// sample (stretches with a bound above `tolerance`, the grid interval holding the crossing,
/// stretches shorter than [`MIN_COARSE_STEPS`] steps) is taken one by one.
pub(super) fn fan_sum_subsampled(
    a: &V3,
    r1: &V3,
    r1r2: &V3,
    stride: usize,
    tolerance: f64,
) -> Option<V3> {
    pulp::Arch::new().dispatch(Subsampled {
        a,
        r1,
        r1r2,
        stride: stride.max(1),
        tolerance,
    })
}

struct Subsampled<'a> {
    a: &'a V3,
    r1: &'a V3,
    r1r2: &'a V3,
    stride: usize,
    tolerance: f64,
}

/// `sum_{i = m}^{m + steps h} g(i)` from the grid samples `x(j) = g(m + j h)`,
/// `j = 0..=steps` (see [`fan_sum_subsampled`]; `steps` at least 6).
fn grid_sum(steps: usize, stride: usize, x: impl Fn(usize) -> V3) -> V3 {
    let coarse: V3 = (0..=steps).map(&x).sum();
    let h = stride as f64;
    // One-sided differences of seven grid samples, per unit of index: the first, third and
    // fifth derivatives with errors h^6 / 7, 29 h^4 / 15 and 25 h^2 / 6 times the seventh.
    let diff = |f: &[V3; 7], c: [f64; 7], scale: f64| {
        f.iter().zip(c).map(|(v, c)| c * v).sum::<V3>() / scale
    };
    let derivatives = |f: [V3; 7]| {
        (
            diff(&f, D1, h),
            diff(&f, D3, h * h * h),
            diff(&f, D5, h.powi(5)),
        )
    };
    let head: [V3; 7] = std::array::from_fn(&x);
    let tail: [V3; 7] = std::array::from_fn(|j| x(steps - j));
    let (g1_first, g3_first, g5_first) = derivatives(head);
    // The differences at the far end run towards smaller indices: odd derivatives change sign.
    let (g1_last, g3_last, g5_last) = derivatives(tail);
    let (g1_last, g3_last, g5_last) = (-g1_last, -g3_last, -g5_last);
    h * coarse + (1.0 - h) / 2.0 * (x(0) + x(steps)) + (1.0 - h * h) / 12.0 * (g1_last - g1_first)
        - (1.0 - h.powi(4)) / 720.0 * (g3_last - g3_first)
        + (1.0 - h.powi(6)) / 30240.0 * (g5_last - g5_first)
}

/// OpenSim's closest points of the samples `wanted`, [`LANES`] at a time: their unit vectors
/// and error bounds into `unit` and `bound` (indexed by sample); `None` where one needs
/// OpenSim's special cases.
/// OpenSim's closest points of the samples `wanted`, up to [`LANES`] at a time (16 or 8 for
/// the last few): `each(position in wanted, unit vector, error bound)` for every one, the
/// bounds computed only with `BOUNDS` (NaN otherwise); `None` where one needs OpenSim's special
/// cases.
#[inline(always)]
fn take_samples<const BOUNDS: bool>(
    a: &V3,
    r1: &V3,
    r1r2: &V3,
    wanted: &[usize],
    mut each: impl FnMut(usize, V3, f64),
) -> Option<()> {
    #[inline(always)]
    fn run<const N: usize, const BOUNDS: bool>(
        a: &V3,
        r1: &V3,
        r1r2: &V3,
        chunk: &[usize],
        offset: usize,
        each: &mut impl FnMut(usize, V3, f64),
    ) -> Option<()> {
        let lanes: [usize; N] = std::array::from_fn(|l| chunk[l.min(chunk.len() - 1)]);
        let b = block::<N>(a, r1, r1r2, &lanes);
        let e = if BOUNDS {
            b.bounds(a, r1, r1r2, &lanes)
        } else {
            [f64::NAN; N]
        };
        for (l, &e) in e.iter().enumerate().take(chunk.len()) {
            if !b.converged[l] || b.special[l] {
                return None;
            }
            let u = V3::new(b.unit[0][l], b.unit[1][l], b.unit[2][l]);
            each(offset + l, u, e);
        }
        Some(())
    }
    let mut start = 0;
    while start < wanted.len() {
        let left = wanted.len() - start;
        let n = if left > 16 {
            LANES.min(left)
        } else if left > 8 {
            16
        } else {
            8
        };
        let chunk = &wanted[start..start + n.min(left)];
        match n {
            16 => run::<16, BOUNDS>(a, r1, r1r2, chunk, start, &mut each)?,
            8 => run::<8, BOUNDS>(a, r1, r1r2, chunk, start, &mut each)?,
            _ => run::<LANES, BOUNDS>(a, r1, r1r2, chunk, start, &mut each)?,
        }
        start += n.min(left);
    }
    Some(())
}

impl pulp::WithSimd for Subsampled<'_> {
    type Output = Option<V3>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Option<V3> {
        let (a, r1, r1r2, s) = (self.a, self.r1, self.r1r2, self.stride);
        // The grid x_j = 1 + j s, j = 0..=steps, with its error bounds, and the samples past
        // its last point.
        let steps = (SAMPLES - 1) / s;
        let grid = |j: usize| 1 + j * s;
        let mut wanted: Vec<usize> = (0..=steps).map(grid).collect();
        wanted.extend(grid(steps) + 1..=SAMPLES);
        let mut on_grid = Vec::with_capacity(steps + 1);
        let mut bound = Vec::with_capacity(steps + 1);
        let mut sum = V3::zeros();
        take_samples::<true>(a, r1, r1r2, &wanted, |k, u, e| {
            if k <= steps {
                on_grid.push(u);
                bound.push(e);
            } else {
                sum += u;
            }
        })?;
        // Grid intervals (x_j, x_j+1) whose samples are all needed: a bound above the
        // tolerance at either end, or the crossing of the medial plane within a sample.
        let k = a.imin();
        let crossing = -r1[k] / r1r2[k] * NUM_FAN_SAMPLES as f64;
        let smooth = |j: usize| bound[j] <= self.tolerance;
        let mut rough: Vec<bool> = (0..steps)
            .map(|j| {
                let (x0, x1) = (grid(j) as f64, grid(j + 1) as f64);
                !(smooth(j) && smooth(j + 1)) || (crossing >= x0 - 1.0 && crossing <= x1 + 1.0)
            })
            .collect();
        // Smooth stretches too short for the end corrections are taken one by one as well.
        let mut j = 0;
        while j < steps {
            let start = j;
            while j < steps && !rough[j] {
                j += 1;
            }
            if j - start < MIN_COARSE_STEPS {
                rough[start..j].fill(true);
            }
            j += 1;
        }
        // The rough intervals' interiors, one by one.
        let wanted: Vec<usize> = (0..steps)
            .filter(|&j| rough[j])
            .flat_map(|j| grid(j) + 1..grid(j + 1))
            .collect();
        take_samples::<false>(a, r1, r1r2, &wanted, |_, u, _| sum += u)?;
        // The grid samples no smooth stretch holds, one by one; each smooth stretch by its
        // grid.
        for j in 0..=steps {
            let held = (j >= 1 && !rough[j - 1]) || (j < steps && !rough[j]);
            if !held {
                sum += on_grid[j];
            }
        }
        let mut j = 0;
        while j < steps {
            if rough[j] {
                j += 1;
                continue;
            }
            let start = j;
            while j < steps && !rough[j] {
                j += 1;
            }
            sum += grid_sum(j - start, s, |i| on_grid[start + i]);
        }
        Some(sum)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// OpenSim's loop, one sample after the other.
    fn fan_sum_one_by_one(a: &V3, r1: &V3, r1r2: &V3, init: V3) -> V3 {
        let mut sample_c1 = init;
        let mut v_sum = V3::zeros();
        for i in 1..NUM_FAN_SAMPLES - 1 {
            let sample = r1 + (i as f64 / NUM_FAN_SAMPLES as f64) * r1r2;
            sample_c1 = closest_point(a, &sample, None).unwrap_or(sample_c1);
            v_sum += unit(&(sample_c1 - sample));
        }
        v_sum
    }

    /// Equal bit for bit, or both NaN (a NaN's payload may depend on operand order).
    fn same_bits(x: &V3, y: &V3) -> bool {
        (0..3).all(|k| x[k].to_bits() == y[k].to_bits() || (x[k].is_nan() && y[k].is_nan()))
    }

    /// A chord through the ellipsoid `a` from the line `p + l d`, as `wrap_line` finds it.
    fn chord(a: &V3, p: &V3, d: &V3) -> Option<(V3, V3)> {
        let f1 = d.component_div(a);
        let f2 = p.component_div(a);
        let (aa, bb, cc) = (f1.dot(&f1), 2.0 * f1.dot(&f2), f2.dot(&f2) - 1.0);
        let disc = bb * bb - 4.0 * aa * cc;
        if disc < 0.0 {
            return None;
        }
        let l1 = (-bb + disc.sqrt()) / (2.0 * aa);
        let l2 = (-bb - disc.sqrt()) / (2.0 * aa);
        let r1 = p + l1 * d;
        Some((r1, (p + l2 * d) - r1))
    }

    #[test]
    fn blocks_equal_the_sample_by_sample_fan_bit_for_bit_on_any_instruction_set() {
        let mut rng = crate::wrap::TestLcg::new(0x2545_f491_4f6c_dd1du64);
        let mut next = || rng.next_f64();
        let mut cases = 0;
        while cases < 400 {
            let a = V3::new(0.3 + 2.0 * next(), 0.3 + 2.0 * next(), 0.3 + 2.0 * next());
            let a = a * (3.0 / a.sum());
            let p = V3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 6.0;
            let d = V3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            let Some((r1, r1r2)) = chord(&a, &p, &d) else {
                continue;
            };
            let init = V3::repeat(f64::NAN);
            let x = fan_sum(&a, &r1, &r1r2, init);
            let y = fan_sum_one_by_one(&a, &r1, &r1r2, init);
            assert!(
                same_bits(&x, &y),
                "a {a:?} r1 {r1:?} r1r2 {r1r2:?}: {x:?} vs {y:?}"
            );
            // The same blocks compiled without the run-time instruction set (pulp's scalar
            // fallback, as on a machine without AVX2).
            let fan = Fan {
                a: &a,
                r1: &r1,
                r1r2: &r1r2,
                init,
            };
            let scalar = pulp::WithSimd::with_simd(fan, pulp::Scalar);
            assert!(same_bits(&x, &scalar), "{x:?} vs {scalar:?}");
            cases += 1;
        }
    }

    /// Random chords as `wrap_line` finds them, with their ellipsoid (scaled units).
    fn random_chords(n: usize) -> Vec<(V3, V3, V3)> {
        let mut rng = crate::wrap::TestLcg::new(0x853c_49e6_748f_ea9bu64);
        let mut next = || rng.next_f64();
        let mut out = Vec::new();
        while out.len() < n {
            let a = V3::new(0.3 + 2.0 * next(), 0.3 + 2.0 * next(), 0.3 + 2.0 * next());
            let a = a * (3.0 / a.sum());
            let p = V3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 6.0;
            let d = V3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            if let Some((r1, r1r2)) = chord(&a, &p, &d) {
                out.push((a, r1, r1r2));
            }
        }
        out
    }

    #[test]
    fn a_run_of_a_smooth_function_sums_as_sample_by_sample() {
        // Smooth summands varying over about a hundred samples, as the fan's do away from the
        // medial crossing: the corrected coarse sums against the direct ones.
        let g = |i: usize| {
            let x = i as f64;
            V3::new(
                (0.01 * x + 0.3).sin(),
                (0.008 * x).cos(),
                (-0.002 * x).exp(),
            )
        };
        for first in [1, 17, 120] {
            for stride in 1..=8 {
                for steps in [MIN_COARSE_STEPS, 20, (298 - first) / stride] {
                    let direct: V3 = (first..=first + steps * stride).map(g).sum();
                    let err = (grid_sum(steps, stride, |j| g(first + j * stride)) - direct).amax();
                    // The first neglected term: the first derivative's one-sided difference,
                    // h^6 / 7 |g^(7)| (|g^(7)| <= 1e-14) times (h^2 - 1) / 12, at both ends.
                    let h = stride as f64;
                    let bound = 1e-14 * direct.amax()
                        + (h * h - 1.0) / 12.0 * 2.0 * h.powi(6) / 7.0 * 1e-14;
                    assert!(
                        err <= 2.0 * bound,
                        "{first} + {steps} x {stride}: {err:e} > {bound:e}"
                    );
                    // without the end corrections the coarse sum is off by about
                    // (1 - s) / 2 (g_m + g_n)
                    if stride > 1 {
                        let bare: V3 = (0..=steps).map(|j| g(first + j * stride)).sum::<V3>() * h;
                        assert!((bare - direct).amax() > 0.1, "{first} + {steps} x {stride}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_subsampled_fan_with_stride_one_is_the_fan() {
        for (a, r1, r1r2) in random_chords(200) {
            let full = fan_sum(&a, &r1, &r1r2, V3::repeat(f64::NAN));
            for tolerance in [0.0, 1e-9, 1.0] {
                let Some(sub) = fan_sum_subsampled(&a, &r1, &r1r2, 1, tolerance) else {
                    continue;
                };
                // The same closest points, summed in another order.
                assert!(
                    (sub - full).amax() <= 1e-13 * full.amax(),
                    "{sub} vs {full}"
                );
            }
        }
    }

    #[test]
    fn the_subsampled_fan_is_near_the_fan() {
        // Directions of the subsampled fans against OpenSim's over random chords, and how their
        // worst deviation follows the tolerance on OpenSim's own error.
        let chords = random_chords(400);
        let mut worst_of = Vec::new();
        for tolerance in [1e-7, 1e-6, 1e-5] {
            let mut dev = Vec::new();
            for (a, r1, r1r2) in &chords {
                let full = fan_sum(a, r1, r1r2, V3::repeat(f64::NAN));
                let Some(sub) = fan_sum_subsampled(a, r1, r1r2, 4, tolerance) else {
                    continue;
                };
                dev.push((unit(&sub) - unit(&full)).norm());
            }
            dev.sort_by(f64::total_cmp);
            let (median, worst) = (dev[dev.len() / 2], dev[dev.len() - 1]);
            eprintln!(
                "stride 4, tolerance {tolerance:e}, {} chords: direction median {median:.1e}, worst {worst:.1e}",
                dev.len()
            );
            assert!(dev.len() > 300);
            // Summed over the fan's 298 samples the error stays below the per-sample tolerance
            // in the median; at worst it reaches tens of times it, where the sum of the unit
            // vectors is short and its direction sensitive (measured, median / worst: 5e-11 /
            // 1.4e-7, 6e-10 / 6e-6, 2e-9 / 3.5e-4).
            assert!(median < 0.1 * tolerance, "{median:e}");
            assert!(worst < 100.0 * tolerance, "{worst:e}");
            worst_of.push(worst);
        }
        assert!(worst_of[0] < worst_of[2]);
    }

    type FanFn = fn(&V3, &V3, &V3, V3) -> V3;

    /// The fan's implementations this machine can run: AVX-512F (where present), pulp's choice
    /// (AVX2 where present) and pulp's scalar fallback.
    fn fan_ways() -> Vec<(&'static str, FanFn)> {
        let mut out: Vec<(&'static str, FanFn)> = vec![
            ("pulp", |a, r1, r1r2, init| {
                pulp::Arch::new().dispatch(Fan { a, r1, r1r2, init })
            }),
            ("scalar", |a, r1, r1r2, init| {
                pulp::WithSimd::with_simd(Fan { a, r1, r1r2, init }, pulp::Scalar)
            }),
        ];
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f") {
            out.push(("avx512", |a, r1, r1r2, init| {
                // SAFETY: the CPU has AVX-512F, checked before this function is listed.
                #[allow(unsafe_code)]
                unsafe {
                    avx512::fan_sum(a, r1, r1r2, init)
                }
            }));
        }
        out
    }

    /// The fan through each of [`fan_ways`].
    fn fan_sum_every_way(a: &V3, r1: &V3, r1r2: &V3, init: V3) -> Vec<(&'static str, V3)> {
        fan_ways()
            .into_iter()
            .map(|(name, f)| (name, f(a, r1, r1r2, init)))
            .collect()
    }

    #[test]
    fn the_avx512_blocks_equal_the_scalar_ones_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        let avx512 = std::arch::is_x86_feature_detected!("avx512f");
        #[cfg(not(target_arch = "x86_64"))]
        let avx512 = false;
        if !avx512 {
            eprintln!("no AVX-512F on this machine: only pulp's paths compared");
        }
        // Random chords through random ellipsoids, and the same chords moved to start a little
        // outside and inside the surface (samples outside start Newton's method at
        // `a_max |p|`), with a NaN or a finite `init` for OpenSim's reused slot.
        let mut compared = 0;
        for (k, (a, r1, r1r2)) in random_chords(3000).into_iter().enumerate() {
            let scale = [1.0, 1.0 + 1e-3, 1.0 - 1e-3][k % 3];
            let init = if k % 2 == 0 {
                V3::repeat(f64::NAN)
            } else {
                V3::new(0.1, -0.2, 0.3)
            };
            let (r1, r1r2) = (r1 * scale, r1r2 * scale);
            let one_by_one = fan_sum_one_by_one(&a, &r1, &r1r2, init);
            let ways = fan_sum_every_way(&a, &r1, &r1r2, init);
            assert_eq!(ways.len(), if avx512 { 3 } else { 2 });
            for (name, x) in ways {
                assert!(
                    same_bits(&x, &one_by_one),
                    "{name}: a {a:?} r1 {r1:?} r1r2 {r1r2:?}: {x:?} vs {one_by_one:?}"
                );
            }
            compared += 1;
        }
        assert_eq!(compared, 3000);
    }

    /// Time per fan of each instruction set this machine has (a measurement, not a pass/fail
    /// test): `cargo test --release -p arthro-musculo --lib time_per_fan -- --ignored
    /// --nocapture`. The minimum over 50 rounds of 200 random chords.
    #[test]
    #[ignore = "a measurement, printed"]
    fn time_per_fan() {
        let chords = random_chords(200);
        let init = V3::repeat(f64::NAN);
        for (name, f) in fan_ways() {
            let mut best = f64::INFINITY;
            for _ in 0..50 {
                let start = std::time::Instant::now();
                for (a, r1, r1r2) in &chords {
                    std::hint::black_box(f(a, r1, r1r2, init));
                }
                best = best.min(start.elapsed().as_secs_f64() / chords.len() as f64);
            }
            eprintln!("{name}: {:.2} us per fan", best * 1e6);
        }
    }

    #[test]
    fn samples_on_a_coordinate_plane_and_unconverged_ones_follow_opensim() {
        let a = V3::new(1.3, 0.9, 0.8);
        // A chord in the plane x = 0: every sample takes the elliptical section.
        let (r1, r1r2) = chord(&a, &V3::new(0.0, -2.0, 0.1), &V3::new(0.0, 1.0, 0.05)).unwrap();
        assert_eq!(r1[0], 0.0);
        let init = V3::new(7.0, 8.0, 9.0);
        let x = fan_sum(&a, &r1, &r1r2, init);
        assert!(same_bits(&x, &fan_sum_one_by_one(&a, &r1, &r1r2, init)));
        for (name, y) in fan_sum_every_way(&a, &r1, &r1r2, init) {
            assert!(same_bits(&x, &y), "{name}: {x:?} vs {y:?}");
        }
        // A chord crossing the plane y = 0 at a sample (i = 150): one special sample.
        let r1 = V3::new(-0.5, -0.25, 0.1);
        let r1r2 = V3::new(1.0, 0.5, 0.1);
        assert_eq!((r1 + (150.0 / 300.0) * r1r2)[1], 0.0);
        let x = fan_sum(&a, &r1, &r1r2, init);
        assert!(same_bits(&x, &fan_sum_one_by_one(&a, &r1, &r1r2, init)));
        for (name, y) in fan_sum_every_way(&a, &r1, &r1r2, init) {
            assert!(same_bits(&x, &y), "{name}: {x:?} vs {y:?}");
        }
        // NaN samples never converge: each reuses `init`, as OpenSim's output slot, and the
        // direction to it (of NaN length) counts as zero.
        let r1 = V3::new(f64::NAN, 0.2, 0.1);
        let x = fan_sum(&a, &r1, &r1r2, init);
        assert!(same_bits(&x, &fan_sum_one_by_one(&a, &r1, &r1r2, init)));
        for (name, y) in fan_sum_every_way(&a, &r1, &r1r2, init) {
            assert!(same_bits(&x, &y), "{name}: {x:?} vs {y:?}");
        }
        assert_eq!(x, V3::zeros());
        let r1 = V3::new(0.3, 0.2, 0.1);
        let x = fan_sum(&a, &r1, &(r1 * 1e300), init);
        assert!(same_bits(
            &x,
            &fan_sum_one_by_one(&a, &r1, &(r1 * 1e300), init)
        ));
        for (name, y) in fan_sum_every_way(&a, &r1, &(r1 * 1e300), init) {
            assert!(same_bits(&x, &y), "{name}: {x:?} vs {y:?}");
        }
    }
}
