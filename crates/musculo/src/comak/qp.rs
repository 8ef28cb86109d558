//! The SQP subproblem: a convex quadratic program with a diagonal Hessian, linear equality
//! constraints and bounds,
//!
//! `min 1/2 d^T H d + g^T d  s.t.  J d = b,  lo <= d <= hi`,
//!
//! solved by a primal active-set method (Nocedal and Wright, *Numerical Optimization*, 2nd ed.,
//! algorithm 16.3) from a feasible start: with the bounds of the working set fixed, the
//! equality-constrained step's KKT system `[H_FF J_F^T; J_F 0] [p_F; lambda] = [-(H d + g)_F; 0]`
//! is factorised with faer's partial-pivoting LU; a blocking bound joins the working set, a
//! bound whose multiplier `z = H d + g + J^T lambda` has the wrong sign leaves it.

use faer::Mat;
use faer::linalg::solvers::Solve;
use nalgebra::DMatrix;

/// Which bound a variable sits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Bound {
    Free,
    Lower,
    Upper,
}

/// The subproblem's solution.
#[derive(Debug, Clone)]
pub(crate) struct QpSolution {
    pub d: Vec<f64>,
    /// Multipliers of `J d = b` (with the convention `H d + g + J^T lambda = z`; the SQP does
    /// not use them, the closed-form test checks them).
    #[cfg_attr(not(test), allow(dead_code))]
    pub lambda: Vec<f64>,
    pub active: Vec<Bound>,
    /// Whether the working set settled (otherwise the last iterate, feasible but not optimal,
    /// after the iteration limit).
    pub settled: bool,
}

/// Solves the KKT system of the equality-constrained problem for active set `active`.
fn kkt_solve(
    h: &[f64],
    g: &[f64],
    jac: &DMatrix<f64>,
    b: &[f64],
    lo: &[f64],
    hi: &[f64],
    active: &[Bound],
) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = h.len();
    let m = b.len();
    let free: Vec<usize> = (0..n).filter(|&i| active[i] == Bound::Free).collect();
    let mut d = vec![0.0; n];
    for i in 0..n {
        d[i] = match active[i] {
            Bound::Lower => lo[i],
            Bound::Upper => hi[i],
            Bound::Free => 0.0,
        };
    }
    let nf = free.len();
    let size = nf + m;
    let mut k = Mat::<f64>::zeros(size, size);
    let mut rhs = Mat::<f64>::zeros(size, 1);
    for (a, &i) in free.iter().enumerate() {
        k[(a, a)] = h[i];
        rhs[(a, 0)] = -g[i];
        for r in 0..m {
            k[(a, nf + r)] = jac[(r, i)];
            k[(nf + r, a)] = jac[(r, i)];
        }
    }
    for r in 0..m {
        let mut v = b[r];
        for i in 0..n {
            if active[i] != Bound::Free {
                v -= jac[(r, i)] * d[i];
            }
        }
        rhs[(nf + r, 0)] = v;
    }
    let x = k.partial_piv_lu().solve(&rhs);
    if (0..size).any(|i| !x[(i, 0)].is_finite()) {
        return None;
    }
    for (a, &i) in free.iter().enumerate() {
        d[i] = x[(a, 0)];
    }
    let lambda = (0..m).map(|r| x[(nf + r, 0)]).collect();
    Some((d, lambda))
}

/// Solves the subproblem by a primal active-set method from `d0`, a point that satisfies the
/// equalities and the bounds (the step stays feasible throughout, so an early stop returns a
/// feasible, if not optimal, step). The working set starts with the bounds `d0` lies on.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_primal(
    h: &[f64],
    g: &[f64],
    jac: &DMatrix<f64>,
    lo: &[f64],
    hi: &[f64],
    d0: &[f64],
    max_iterations: usize,
) -> Option<QpSolution> {
    let n = h.len();
    let m = jac.nrows();
    let mut d = d0.to_vec();
    let on = |v: f64, b: f64| b.is_finite() && (v - b).abs() <= 1e-14 * (1.0 + b.abs());
    let mut work: Vec<Bound> = (0..n)
        .map(|i| {
            if on(d[i], lo[i]) {
                Bound::Lower
            } else if on(d[i], hi[i]) {
                Bound::Upper
            } else {
                Bound::Free
            }
        })
        .collect();
    let zeros = vec![0.0; n];
    let zb = vec![0.0; m];
    // Whether `d` is the minimiser on the current working set (the last step was a full,
    // unblocked one): the next step is zero in exact arithmetic, only rounding in practice.
    let mut at_minimum = false;
    for _ in 0..max_iterations {
        let gd: Vec<f64> = (0..n).map(|i| h[i] * d[i] + g[i]).collect();
        let (p, lambda) = kkt_solve(h, &gd, jac, &zb, &zeros, &zeros, &work)?;
        let pmax = p.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let dmax = d.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        if at_minimum || pmax <= 1e-13 * dmax {
            at_minimum = false;
            // Multipliers of the working bounds.
            let mut worst = (0.0, None);
            for i in 0..n {
                if work[i] == Bound::Free {
                    continue;
                }
                let mut z = h[i] * (d[i] + p[i]) + g[i];
                for (r, l) in lambda.iter().enumerate() {
                    z += jac[(r, i)] * l;
                }
                // A lower bound holds with z >= 0, an upper one with z <= 0.
                let wrong = if work[i] == Bound::Lower { -z } else { z };
                if wrong > worst.0 {
                    worst = (wrong, Some(i));
                }
            }
            match worst.1 {
                None => {
                    return Some(QpSolution {
                        d,
                        lambda,
                        active: work,
                        settled: true,
                    });
                }
                Some(i) => work[i] = Bound::Free,
            }
            continue;
        }
        // The longest feasible fraction of the step, and the bound that blocks it.
        let mut alpha = 1.0;
        let mut block = None;
        for i in 0..n {
            if work[i] != Bound::Free {
                continue;
            }
            if p[i] < 0.0 && lo[i].is_finite() {
                let a = (lo[i] - d[i]) / p[i];
                if a < alpha {
                    alpha = a.max(0.0);
                    block = Some((i, Bound::Lower));
                }
            } else if p[i] > 0.0 && hi[i].is_finite() {
                let a = (hi[i] - d[i]) / p[i];
                if a < alpha {
                    alpha = a.max(0.0);
                    block = Some((i, Bound::Upper));
                }
            }
        }
        for i in 0..n {
            d[i] += alpha * p[i];
        }
        if let Some((i, b)) = block {
            d[i] = if b == Bound::Lower { lo[i] } else { hi[i] };
            work[i] = b;
        } else {
            at_minimum = true;
        }
    }
    let gd: Vec<f64> = (0..n).map(|i| h[i] * d[i] + g[i]).collect();
    let (_, lambda) = kkt_solve(h, &gd, jac, &zb, &zeros, &zeros, &work)?;
    Some(QpSolution {
        d,
        lambda,
        active: work,
        settled: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `min 1/2 (x^2 + y^2)` with `x + y = 2` and `x <= 0.5`: closed form `x = 0.5, y = 1.5`,
    /// `lambda = -1.5` (the multiplier of the equality with `H d + g + J^T lambda = z`).
    #[test]
    fn bound_and_equality_closed_form() {
        let jac = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        // From the feasible start (0, 2).
        let s = solve_primal(
            &[1.0, 1.0],
            &[0.0, 0.0],
            &jac,
            &[f64::NEG_INFINITY, f64::NEG_INFINITY],
            &[0.5, f64::INFINITY],
            &[0.0, 2.0],
            50,
        )
        .unwrap();
        assert!(s.settled);
        assert!((s.d[0] - 0.5).abs() < 1e-14 && (s.d[1] - 1.5).abs() < 1e-14);
        assert!((s.lambda[0] + 1.5).abs() < 1e-14);
        assert_eq!(s.active, [Bound::Upper, Bound::Free]);
    }
}
