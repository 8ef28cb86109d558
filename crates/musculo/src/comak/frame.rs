//! One COMAK frame: the secondary equilibrium restored at the start, then SQP iterations whose
//! every iterate is feasible, the step accepted by a line search on the reduced cost with a
//! second-order correction (the module documentation of [`super`] says why).

use std::time::Instant;

use nalgebra::DMatrix;

use super::settle::{SettleLimits, settle_static};
use super::{ComakProblem, FrameSolution, Iterate, qp, summarize_contact};
use crate::error::{MusculoError, Result};

/// Largest secondary residual (N or N m) at which the restoration at the start of a frame stops:
/// far above the force tolerance, far below the imbalance a new frame's loads leave at the
/// previous frame's pose (1e2 to 1e5 N on the total-knee model's walking trial). The restoration
/// only brings the secondary coordinates near the contact's equilibrium; the SQP converges from
/// there. Measured on the TKA model's walking trial at 7 deg slope (with this line search before
/// its chord corrections): stopping at 1e-3, 1e-1 and 1 N took 6.8, 6.3 and 5.8 restoration
/// iterations per frame, every frame converging with each.
const RESTORE_TOLERANCE: f64 = 1.0;
/// Newton iterations of the restoration (it stops earlier at [`RESTORE_TOLERANCE`]).
const RESTORE_ITERATIONS: u32 = 30;
/// Armijo's sufficient-decrease fraction of the line search.
const ARMIJO: f64 = 1e-4;
/// Halvings of the step before the line search gives up (and takes the shortest step).
const BACKTRACKS: u32 = 16;
/// Chord corrections of each trial point's secondary coordinates. Measured on the TKA model's
/// walking trial at the 13 slopes from -5 to 19 deg and on the recalibrated model at 0 and 7
/// deg: without them 3.9-4.6 SQP iterations per frame, the most of a frame 11-19, and one frame
/// of the recalibrated model at 7 deg stopped at 25; with two, 2.8-3.4 per frame, the most 7-20,
/// every frame converged; on lenhart2015's native walking 2.4 and 1.5 per frame.
const CHORD_CORRECTIONS: u32 = 2;

impl ComakProblem<'_> {
    /// The reserves of `x` with each row's owner reserve (`new`) taking up the residual `r`,
    /// so that the residual vanishes; `R` is linear in the reserve controls.
    fn absorbed_reserves(&self, u: &[f64], r: &[f64]) -> Vec<f64> {
        let mut u = u.to_vec();
        for (c, res) in self.ev.reserves.iter().enumerate() {
            if let Some(row) = self.ev.row_of[res.coordinate]
                && self.reserve_row_owner[row] == Some(c)
            {
                u[c] -= r[row] / res.optimal_force;
            }
        }
        u
    }

    /// The feasible point of `x` (its residual `r` taken up by the owner reserves) and its cost:
    /// the reduced cost `Phi(a, u', s)` over the activations, the reserves that no row owns and
    /// the secondary coordinates.
    fn feasible(&self, k: usize, mut x: Iterate, r: &[f64]) -> (f64, Iterate) {
        x.u = self.absorbed_reserves(&x.u, r);
        (self.cost(k, &x.a, &x.u), x)
    }

    /// One frame from `start` (the previous frame's solution: its secondary values are the
    /// damping's reference and the centre of the `max_change` bounds).
    pub(super) fn solve_frame(
        &mut self,
        k: usize,
        start: Iterate,
    ) -> Result<(FrameSolution, Iterate)> {
        let clock = Instant::now();
        let ev = &self.ev;
        let (nm, nr, ns) = (ev.muscles.len(), ev.reserves.len(), ev.secondary.len());
        let n = nm + nr + ns;
        let m = ev.rows();
        let np = ev.n_primary;
        let s_prev = start.s.clone();
        let st = self.state(k, &s_prev, true);
        // Bounds in internal units.
        let mut lo = vec![0.0; n];
        let mut hi = vec![1.0; n];
        for (r, res) in ev.reserves.iter().enumerate() {
            lo[nm + r] = res.control_range[0];
            hi[nm + r] = res.control_range[1];
        }
        for j in 0..ns {
            lo[nm + nr + j] = (s_prev[j] - self.max_change[j]) / self.scale[j];
            hi[nm + nr + j] = (s_prev[j] + self.max_change[j]) / self.scale[j];
        }
        let mut caches = std::mem::take(&mut self.contact_caches);
        // Restoration: the secondary equilibrium of this frame's loads under the previous
        // frame's activations and reserves, within the `max_change` bounds.
        let mut x = start;
        let restored = settle_static(
            ev,
            &st,
            x.s.clone(),
            &x.a,
            &x.u,
            &self.scale,
            SettleLimits {
                force_tolerance: RESTORE_TOLERANCE,
                step_threshold: f64::INFINITY,
                max_iterations: RESTORE_ITERATIONS,
            },
            &mut caches,
        )?;
        for j in 0..ns {
            x.s[j] = restored.secondary[j].clamp(
                lo[nm + nr + j] * self.scale[j],
                hi[nm + nr + j] * self.scale[j],
            );
        }
        let mut g = ev.geometry(&st, &x.s, &mut caches, true)?;
        // Every iterate is feasible: the reserves take up the residual.
        let r0 = ev.residual(&g, &x.a, &x.u);
        let (_, feasible) = self.feasible(k, x, &r0);
        x = feasible;
        let mut iterations = 0;
        let mut unsettled_subproblems = 0;
        let hess_a: Vec<f64> = self.muscle_weight[k].iter().map(|w| 2.0 * w).collect();
        let rho_min = {
            let mut v = hess_a.clone();
            v.sort_by(f64::total_cmp);
            1e-3 * v.get(v.len() / 2).copied().unwrap_or(1.0)
        };
        let mut rho = rho_min;
        let (converged, kkt_residual, prim, sec) = loop {
            let ev = &self.ev;
            let r = ev.residual(&g, &x.a, &x.u);
            let js = ev.secondary_jacobian(&st, &x.s, &x.a, &g)?;
            let mut jac = DMatrix::zeros(m, n);
            for row in 0..m {
                for c in 0..nm {
                    jac[(row, c)] = g.muscle_arms[(row, c)];
                }
                for c in 0..ns {
                    jac[(row, nm + nr + c)] = js[(row, c)] * self.scale[c];
                }
            }
            for (c, res) in ev.reserves.iter().enumerate() {
                if let Some(row) = ev.row_of[res.coordinate] {
                    jac[(row, nm + c)] = res.optimal_force;
                }
            }
            let mut grad = vec![0.0; n];
            let mut h = vec![rho; n];
            for c in 0..nm {
                grad[c] = hess_a[c] * (x.a[c] - self.desired[k][c]);
                h[c] = hess_a[c];
            }
            for (c, res) in ev.reserves.iter().enumerate() {
                let w = 2000.0 * res.optimal_force * res.optimal_force;
                grad[nm + c] = w * x.u[c];
                h[nm + c] = w;
            }
            let xv: Vec<f64> =
                x.a.iter()
                    .chain(&x.u)
                    .copied()
                    .chain(x.s.iter().zip(&self.scale).map(|(s, sc)| s / sc))
                    .collect();
            let dlo: Vec<f64> = lo.iter().zip(&xv).map(|(l, v)| l - v).collect();
            let dhi: Vec<f64> = hi.iter().zip(&xv).map(|(u, v)| u - v).collect();
            let b: Vec<f64> = r.iter().map(|v| -v).collect();
            let qp = self
                .subproblem(&h, &grad, &jac, &b, &dlo, &dhi)
                .ok_or_else(|| {
                    MusculoError::InvalidInput(format!(
                        "t {:.3} s: the KKT system is singular",
                        self.time[k]
                    ))
                })?;
            if !qp.settled {
                unsettled_subproblems += 1;
            }
            // First-order optimality at x, with least-squares multipliers on the variables
            // off their bounds (independent of the subproblem's step and proximal term).
            let (mut kkt, _) = super::kkt_residual(&grad, &jac, &xv, &lo, &hi);
            let prim = r[..np].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let sec = r[np..].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            // At a kink of the contact wrench (a layer element at its contact boundary) the
            // one-sided residual cannot vanish: the residual over the generalized Jacobian
            // (`kink.rs`). Only evaluated where the one-sided residual fails and the forces
            // balance, so that a frame it does not decide is solved as without it.
            if kkt > self.options.optimality_tolerance
                && prim <= self.options.force_tolerance
                && sec <= self.options.force_tolerance
                && let Some(v) = self.kink_residual(&st, &x, &grad, &jac, &xv, &lo, &hi, &caches)?
            {
                kkt = kkt.min(v);
            }
            let converged = prim <= self.options.force_tolerance
                && sec <= self.options.force_tolerance
                && kkt <= self.options.optimality_tolerance;
            if converged || iterations >= self.options.max_iterations {
                x.active = qp.active.clone();
                break (converged, kkt, prim, sec);
            }
            // Line search on the reduced cost Phi (the owner reserves follow the residual):
            // its derivative along d, the owner reserves moving with the linearised residual
            // (d_u - J d / F = d_u + R / F, the subproblem holding J d = -R).
            let (phi0, x0) = self.feasible(k, x.clone(), &r);
            let mut dd = qp.d.clone();
            for (c, res) in ev.reserves.iter().enumerate() {
                if let Some(row) = ev.row_of[res.coordinate]
                    && self.reserve_row_owner[row] == Some(c)
                {
                    dd[nm + c] += r[row] / res.optimal_force;
                }
            }
            let slope: f64 = grad[..nm].iter().zip(&dd).map(|(g, d)| g * d).sum::<f64>()
                + ev.reserves
                    .iter()
                    .enumerate()
                    .map(|(c, res)| {
                        2000.0 * res.optimal_force * res.optimal_force * x0.u[c] * dd[nm + c]
                    })
                    .sum::<f64>();
            let sufficient = |phi: f64, alpha: f64| phi <= phi0 + ARMIJO * alpha * slope.min(0.0);
            let mut alpha = 1.0;
            let mut accepted = None;
            let mut last = None;
            // The chord correction of a trial point: Newton steps on the secondary rows with
            // this iteration's secondary block of the Jacobian, the other unknowns held.
            let kss = {
                let mut kss = faer::Mat::<f64>::zeros(ns, ns);
                for r_ in 0..ns {
                    for c in 0..ns {
                        kss[(r_, c)] = jac[(np + r_, nm + nr + c)];
                    }
                }
                kss.partial_piv_lu()
            };
            let step_s = qp.d[nm + nr..].iter().fold(0.0f64, |m_, v| m_.max(v.abs()));
            let correct = |xt: &mut Iterate, rt: &[f64], alpha: f64| {
                use faer::linalg::solvers::Solve;
                let mut rhs = faer::Mat::<f64>::zeros(ns, 1);
                for r_ in 0..ns {
                    rhs[(r_, 0)] = -rt[np + r_];
                }
                let c = kss.solve(&rhs);
                let size = (0..ns).map(|j| c[(j, 0)].abs()).fold(0.0f64, f64::max);
                // Only a correction smaller than the step itself (in mm and rad): a patella out
                // of contact makes the block near-singular and its chord step metres long.
                if size.is_nan() || size > alpha * step_s {
                    return false;
                }
                for j in 0..ns {
                    xt.s[j] = (xt.s[j] + c[(j, 0)] * self.scale[j]).clamp(
                        lo[nm + nr + j] * self.scale[j],
                        hi[nm + nr + j] * self.scale[j],
                    );
                }
                true
            };
            for _ in 0..BACKTRACKS {
                let mut xt = self.step(&x, &qp.d, alpha, nm, nr);
                let gt = self.ev.geometry(&st, &xt.s, &mut caches, false)?;
                let mut rt = self.ev.residual(&gt, &xt.a, &xt.u);
                for _ in 0..CHORD_CORRECTIONS {
                    if !correct(&mut xt, &rt, alpha) {
                        break;
                    }
                    let gt = self.ev.geometry(&st, &xt.s, &mut caches, false)?;
                    rt = self.ev.residual(&gt, &xt.a, &xt.u);
                }
                let (phi, xt) = self.feasible(k, xt, &rt);
                if sufficient(phi, alpha) {
                    accepted = Some(xt);
                    break;
                }
                if alpha == 1.0 {
                    // Second-order correction (Nocedal and Wright 2006, section 18.3): the
                    // subproblem again with its constraint corrected by the residual the full
                    // step left, J d = -R(x) - R(x + d).
                    let bc: Vec<f64> = b.iter().zip(&rt).map(|(b0, r1)| b0 - r1).collect();
                    if let Some(qc) = self.subproblem(&h, &grad, &jac, &bc, &dlo, &dhi) {
                        let xc = self.step(&x, &qc.d, 1.0, nm, nr);
                        let gc = self.ev.geometry(&st, &xc.s, &mut caches, false)?;
                        let rc = self.ev.residual(&gc, &xc.a, &xc.u);
                        let (phic, xc) = self.feasible(k, xc, &rc);
                        if sufficient(phic, 1.0) {
                            accepted = Some(xc);
                            break;
                        }
                    }
                }
                last = Some(xt);
                alpha *= 0.5;
            }
            // The proximal weight adapts as a trust region: up by as much as the line search
            // had to shorten the step (at most 10 times) when the linearisation overshoots, back
            // down when full steps are accepted. (A fixed factor of 10 up and 4 down drifts up
            // when every other step is halved, as along a patella sliding over a few elements:
            // 2.5 times every two iterations.)
            if alpha < 1.0 {
                rho *= (1.0 / alpha).min(10.0);
            } else {
                rho = (rho / 4.0).max(rho_min);
            }
            if rho > 1e4 * rho_min {
                rho = 1e4 * rho_min;
            }
            let mut next = accepted.or(last).expect("the line search evaluates a step");
            next.active = qp.active.clone();
            x = next;
            iterations += 1;
            g = self.ev.geometry(&st, &x.s, &mut caches, true)?;
        };
        self.contact_caches = caches;
        let ev = &self.ev;
        let (mut q, mut qd, mut qdd) = (st.q.clone(), st.qd.clone(), st.qdd.clone());
        for (j, &c) in ev.secondary.iter().enumerate() {
            q[c] = x.s[j];
            qd[c] = (x.s[j] - s_prev[j]) / self.processed.dt;
            qdd[c] = 0.0;
        }
        let contacts = ev
            .contacts
            .iter()
            .zip(&g.contact)
            .map(|(p, c)| summarize_contact(p, &c.forces))
            .collect();
        let reserve_max = ev
            .reserves
            .iter()
            .zip(&x.u)
            .map(|(r, u)| (u * r.optimal_force).abs())
            .fold(0.0, f64::max);
        let sol = FrameSolution {
            time: self.time[k],
            converged,
            iterations,
            kkt_residual,
            primary_residual_max: prim,
            secondary_residual_max: sec,
            reserve_max,
            unsettled_subproblems,
            muscle_forces: x
                .a
                .iter()
                .zip(g.muscle_active_force.iter().zip(&g.muscle_passive_force))
                .map(|(a, (f, p))| if *p == 0.0 { a * f } else { a * f + p })
                .collect(),
            activations: x.a.clone(),
            reserve_controls: x.u.clone(),
            q,
            qd,
            qdd,
            contacts,
            seconds: clock.elapsed().as_secs_f64(),
        };
        Ok((sol, x))
    }

    /// The quadratic subproblem `min 1/2 d^T diag(h) d + g^T d` with `J d = b` and
    /// `dlo <= d <= dhi`, from the feasible start in which the owner reserves take up `b` (each
    /// constrained coordinate has one, see `new`) and nothing else moves.
    fn subproblem(
        &self,
        h: &[f64],
        grad: &[f64],
        jac: &DMatrix<f64>,
        b: &[f64],
        dlo: &[f64],
        dhi: &[f64],
    ) -> Option<qp::QpSolution> {
        let nm = self.ev.muscles.len();
        let mut d0 = vec![0.0; h.len()];
        for (c, res) in self.ev.reserves.iter().enumerate() {
            if let Some(row) = self.ev.row_of[res.coordinate]
                && self.reserve_row_owner[row] == Some(c)
            {
                d0[nm + c] = b[row] / res.optimal_force;
            }
        }
        qp::solve_primal(h, grad, jac, dlo, dhi, &d0, 500)
    }

    fn step(&self, x: &Iterate, d: &[f64], alpha: f64, nm: usize, nr: usize) -> Iterate {
        Iterate {
            a: x.a.iter().zip(d).map(|(v, d)| v + alpha * d).collect(),
            u: x.u
                .iter()
                .zip(&d[nm..])
                .map(|(v, d)| v + alpha * d)
                .collect(),
            s: x.s
                .iter()
                .zip(&d[nm + nr..])
                .zip(&self.scale)
                .map(|((v, d), sc)| v + alpha * d * sc)
                .collect(),
            active: x.active.clone(),
        }
    }
}
