//! The static settle of the secondary coordinates: Newton's method on their residual rows with
//! the activations and reserves held (COMAK's settle step, passive flexion, and the restoration
//! at the start of each frame).

use super::SettleReport;
use super::eval::{Evaluator, FrameState};
use crate::contact::ArticularContactCache;
use crate::error::{MusculoError, Result};

/// The tolerances of a static settle (Newton on the secondary residuals).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SettleLimits {
    /// Largest secondary residual of a converged settle, N or N m.
    pub force_tolerance: f64,
    /// Largest Newton step of a converged settle, rad or m.
    pub step_threshold: f64,
    /// Newton iterations allowed.
    pub max_iterations: u32,
}

/// Largest step of the settle in one secondary coordinate, m or rad: the whole step is
/// shortened to it, its direction kept.
const MAX_STEP_TRANSLATION: f64 = 2e-3;
const MAX_STEP_ROTATION: f64 = 0.05;
/// Newton iterations whose backtracking cut the step below `1 / 64` in a row, after which the
/// settle switches to pseudo-transient continuation.
const STALLED_ITERATIONS: u32 = 5;
const STALLED_ALPHA: f64 = 1.0 / 64.0;
/// Pseudo-transient continuation: the residual norm a step may grow by and be accepted (a
/// settling motion that leaves an unstable pose passes through larger imbalances), the
/// pseudo time step's first value and its largest growth per step.
const PTC_GROWTH: f64 = 10.0;
const PTC_TAU_START: f64 = 1.0;
const PTC_TAU_GROWTH: f64 = 10.0;

/// The static equilibrium of the secondary rows of `ev`'s residual at the state `st`
/// (activations `a`, reserve controls `u` held), from `s` (model units; `scale` the internal
/// unit of each secondary: 1 for radians, 1e-3 for metres). Converged when the largest residual
/// is below `limits.force_tolerance` and the largest Newton step below
/// `limits.step_threshold`.
///
/// Newton's method with each step shortened to at most 0.05 rad or 2 mm per coordinate and
/// backtracking on the residual's norm; when the backtracking has cut the step below 1/64 in
/// five iterations in a row (a stall: the stiffness is indefinite or singular along some
/// direction, the Newton step flips sign from one iteration to the next and no nearby point
/// lowers the residual), pseudo-transient continuation (Kelley and Keyes 1998) for the rest:
/// the backward-Euler step of the overdamped motion `D ds/dt = R(s)`, `(D / tau - K) ds = R`
/// with `K = dR/ds` and `D` its diagonal's magnitudes, a step accepted while the residual norm
/// grows by at most 10 times, `tau` multiplied by the ratio of successive residual norms
/// (switched evolution relaxation, at most 10 times a step) and divided by 4 on a refused step.
/// As `tau` grows the step becomes Newton's. It follows the motion a forward simulation (what
/// OpenSim-JAM's settle step integrates) would take out of the stall, where Newton's method
/// with a monotone line search cannot leave the neighbourhood of a non-equilibrium.
///
/// Measured (COMAK's settle step at the walking trial's first frame, muscles at 2 %): the TKA
/// model at -5 deg slope stalled at 851 N (knee rotation's Newton step alternating in sign,
/// 200 iterations), the recalibrated model at 0 deg at 3276 N; with the continuation they
/// settle in 38 and 44 iterations (crate README, "The TKA model end to end").
#[allow(clippy::too_many_arguments)]
pub(crate) fn settle_static(
    ev: &Evaluator,
    st: &FrameState,
    mut s: Vec<f64>,
    a: &[f64],
    u: &[f64],
    scale: &[f64],
    limits: SettleLimits,
    caches: &mut [ArticularContactCache],
) -> Result<SettleReport> {
    use faer::linalg::solvers::Solve;
    let ns = ev.secondary.len();
    let np = ev.n_primary;
    // The step (model units) shortened to the per-coordinate bound, its direction kept.
    let shorten = |d: &mut [f64]| {
        let big = d
            .iter()
            .zip(scale)
            .map(|(d, sc)| {
                d.abs()
                    / if *sc < 1.0 {
                        MAX_STEP_TRANSLATION
                    } else {
                        MAX_STEP_ROTATION
                    }
            })
            .fold(0.0, f64::max);
        if big > 1.0 {
            d.iter_mut().for_each(|v| *v /= big);
        }
    };
    let trial = |s: &[f64], d: &[f64], alpha: f64| -> Vec<f64> {
        s.iter().zip(d).map(|(v, dv)| v + alpha * dv).collect()
    };
    let mut it = 0;
    let mut stalled = 0;
    let mut tau: Option<f64> = None;
    loop {
        let g = ev.geometry(st, &s, caches, true)?;
        let r = ev.residual(&g, a, u);
        let rs: Vec<f64> = r[np..].to_vec();
        let res = rs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if it >= limits.max_iterations {
            return Ok(SettleReport {
                converged: false,
                iterations: it,
                residual_max: res,
                secondary: s,
            });
        }
        // The Jacobian in internal units (per mm, per rad) and Newton's step (model units).
        let jac = ev.secondary_jacobian(st, &s, a, &g)?;
        let mut k = faer::Mat::<f64>::zeros(ns, ns);
        let mut b = faer::Mat::<f64>::zeros(ns, 1);
        for r_ in 0..ns {
            for c in 0..ns {
                k[(r_, c)] = jac[(np + r_, c)] * scale[c];
            }
            b[(r_, 0)] = -rs[r_];
        }
        let x = k.partial_piv_lu().solve(&b);
        let mut ds: Vec<f64> = (0..ns).map(|c| x[(c, 0)] * scale[c]).collect();
        if ds.iter().any(|v| !v.is_finite()) {
            return Err(MusculoError::InvalidInput(
                "settle step: singular secondary Jacobian".into(),
            ));
        }
        shorten(&mut ds);
        let step_max = ds.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if res <= limits.force_tolerance && step_max < limits.step_threshold {
            return Ok(SettleReport {
                converged: true,
                iterations: it,
                residual_max: res,
                secondary: s,
            });
        }
        let norm0: f64 = rs.iter().map(|v| v * v).sum();
        let norm_of = |s1: &[f64], caches: &mut [ArticularContactCache]| -> Result<f64> {
            let g1 = ev.geometry(st, s1, caches, false)?;
            let r1 = ev.residual(&g1, a, u);
            Ok(r1[np..].iter().map(|v| v * v).sum())
        };
        s = match tau {
            None => {
                // Newton, backtracking on the residual's norm.
                let mut alpha = 1.0;
                let mut next = s.clone();
                for _ in 0..12 {
                    next = trial(&s, &ds, alpha);
                    if norm_of(&next, caches)? < (1.0 - 1e-4 * alpha) * norm0 {
                        break;
                    }
                    alpha *= 0.5;
                }
                stalled = if alpha < STALLED_ALPHA {
                    stalled + 1
                } else {
                    0
                };
                if stalled >= STALLED_ITERATIONS {
                    tau = Some(PTC_TAU_START);
                }
                next
            }
            Some(t) => {
                // Pseudo-transient continuation.
                let dmax = (0..ns).map(|i| k[(i, i)].abs()).fold(0.0f64, f64::max);
                let mut t = t;
                let mut next = None;
                for _ in 0..20 {
                    let mut m = faer::Mat::<f64>::zeros(ns, ns);
                    let mut rhs = faer::Mat::<f64>::zeros(ns, 1);
                    for i in 0..ns {
                        for c in 0..ns {
                            m[(i, c)] = -k[(i, c)];
                        }
                        m[(i, i)] += k[(i, i)].abs().max(1e-6 * dmax) / t;
                        rhs[(i, 0)] = rs[i];
                    }
                    let x = m.partial_piv_lu().solve(&rhs);
                    let mut d: Vec<f64> = (0..ns).map(|c| x[(c, 0)] * scale[c]).collect();
                    if d.iter().any(|v| !v.is_finite()) {
                        t *= 0.25;
                        continue;
                    }
                    shorten(&mut d);
                    let candidate = trial(&s, &d, 1.0);
                    let norm1 = norm_of(&candidate, caches)?;
                    if norm1 <= PTC_GROWTH * PTC_GROWTH * norm0 {
                        let ratio = (norm0 / norm1.max(f64::MIN_POSITIVE)).sqrt();
                        t = (t * ratio.min(PTC_TAU_GROWTH)).min(1e12);
                        next = Some(candidate);
                        break;
                    }
                    t *= 0.25;
                }
                tau = Some(t);
                next.unwrap_or(s)
            }
        };
        it += 1;
    }
}
