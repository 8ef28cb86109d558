//! The optimality residual at a kink of the contact wrench: one layer element at its contact
//! boundary (depth within [`KINK_DEPTH`] of zero), where the residual is not differentiable and
//! the one-sided Jacobian's residual ([`super::kkt_residual`]) cannot vanish.
//!
//! At such a point the first-order condition is Clarke's (Clarke 1983, *Optimization and
//! Nonsmooth Analysis*, the multiplier rule of section 6.1): the gradient of the cost plus
//! `J^T lambda` vanishes (projected on the bounds) for some `J` in the generalized Jacobian of
//! the residual, which at a kink of one element is the segment between the Jacobian with the
//! element in contact, `J_in`, and without it, `J_out`. The residual here is the least
//! [`super::kkt_residual`] over `J_theta = theta J_in + (1 - theta) J_out`, `theta` on a grid of
//! [`THETA_STEPS`] (an upper bound on the least over the segment). `J_in` and `J_out` are the
//! solver's own exact secondary Jacobians at the two points within [`KINK_SHIFT`] mm of the
//! element's boundary on either side, reached from the iterate along the element depth's
//! gradient (central differences of the signed depth, which is smooth across zero).

use nalgebra::DMatrix;

use super::eval::FrameState;
use super::{ComakProblem, Iterate};
use crate::contact::ArticularContactCache;
use crate::error::Result;

/// Per contact pair, its layer element depths (mm), `None` for a cartilage pair.
type Depths = Vec<Option<Vec<f64>>>;

/// Largest `|depth|` (mm) of a layer element counted at its contact boundary. Measured at the
/// two stalled walking frames of the tibial-slope study (19 deg at 1.21 s, 17 deg at 1.79 s):
/// one tibiofemoral element each at 3.8e-10 and -9.4e-9 mm, no other within 1e-4 mm.
pub(crate) const KINK_DEPTH: f64 = 1e-6;
/// Depth (mm) of the points on either side of the boundary where `J_in` and `J_out` are taken.
const KINK_SHIFT: f64 = 1e-7;
/// Central-difference step of the element depth's gradient (mm, rad).
const DEPTH_STEP: f64 = 1e-6;
/// Grid of `theta` in `[0, 1]`.
const THETA_STEPS: usize = 100;

/// The layer element depths (mm) of every rigid-on-layer pair at `s`, `None` for a cartilage
/// pair.
fn depths(
    p: &ComakProblem<'_>,
    st: &FrameState,
    s: &[f64],
    caches: &mut [ArticularContactCache],
) -> Result<Depths> {
    let g = p.ev.geometry(st, s, caches, false)?;
    Ok(g.contact
        .iter()
        .map(|c| {
            c.forces
                .in_casting_frame
                .detail
                .rigid_on_layer()
                .map(|r| r.depth.clone())
        })
        .collect())
}

impl ComakProblem<'_> {
    /// The secondary columns of the Jacobian (scaled units) at `s`.
    fn secondary_columns(
        &self,
        st: &FrameState,
        s: &[f64],
        a: &[f64],
        caches: &mut [ArticularContactCache],
    ) -> Result<(DMatrix<f64>, Depths)> {
        let g = self.ev.geometry(st, s, caches, true)?;
        let mut js = self.ev.secondary_jacobian(st, s, a, &g)?;
        for (c, sc) in self.scale.iter().enumerate() {
            js.column_mut(c).scale_mut(*sc);
        }
        let d = g
            .contact
            .iter()
            .map(|c| {
                c.forces
                    .in_casting_frame
                    .detail
                    .rigid_on_layer()
                    .map(|r| r.depth.clone())
            })
            .collect();
        Ok((js, d))
    }

    /// The optimality residual over the generalized Jacobian at a kink (module docs), or `None`
    /// when no element, or more than one, is within [`KINK_DEPTH`] of its boundary at `x`, or
    /// the two sides cannot be reached without another element changing contact. `jac`,
    /// `grad`, `xv`, `lo`, `hi` as for [`super::kkt_residual`]; `caches` is not changed.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn kink_residual(
        &self,
        st: &FrameState,
        x: &Iterate,
        grad: &[f64],
        jac: &DMatrix<f64>,
        xv: &[f64],
        lo: &[f64],
        hi: &[f64],
        caches: &[ArticularContactCache],
    ) -> Result<Option<f64>> {
        let mut caches = caches.to_vec();
        let d0 = depths(self, st, &x.s, &mut caches)?;
        let mut kink = None;
        for (p, d) in d0.iter().enumerate() {
            for (e, v) in d.iter().flatten().enumerate() {
                if v.abs() <= KINK_DEPTH {
                    if kink.is_some() {
                        return Ok(None);
                    }
                    kink = Some((p, e, *v));
                }
            }
        }
        let Some((p, e, depth)) = kink else {
            return Ok(None);
        };
        // The depth's gradient in the scaled secondary units (mm per mm or per rad).
        let ns = self.scale.len();
        let mut grad_d = vec![0.0; ns];
        for (j, gj) in grad_d.iter_mut().enumerate() {
            let (mut sp, mut sm) = (x.s.clone(), x.s.clone());
            sp[j] += DEPTH_STEP * self.scale[j];
            sm[j] -= DEPTH_STEP * self.scale[j];
            let dp = depths(self, st, &sp, &mut caches)?[p]
                .as_ref()
                .map(|d| d[e]);
            let dm = depths(self, st, &sm, &mut caches)?[p]
                .as_ref()
                .map(|d| d[e]);
            let (Some(dp), Some(dm)) = (dp, dm) else {
                return Ok(None);
            };
            *gj = (dp - dm) / (2.0 * DEPTH_STEP);
        }
        let norm2: f64 = grad_d.iter().map(|v| v * v).sum();
        if !(norm2 > 0.0 && norm2.is_finite()) {
            return Ok(None);
        }
        let side = |target: f64| -> Vec<f64> {
            let t = (target - depth) / norm2;
            x.s.iter()
                .zip(&grad_d)
                .zip(&self.scale)
                .map(|((s, g), sc)| s + t * g * sc)
                .collect()
        };
        let (s_in, s_out) = (side(KINK_SHIFT), side(-KINK_SHIFT));
        let (j_in, d_in) = self.secondary_columns(st, &s_in, &x.a, &mut caches)?;
        let (j_out, d_out) = self.secondary_columns(st, &s_out, &x.a, &mut caches)?;
        // The two sides differ in this element's contact only.
        for (q, (a, b)) in d_in.iter().zip(&d_out).enumerate() {
            let (Some(a), Some(b)) = (a, b) else {
                continue;
            };
            for (i, (da, db)) in a.iter().zip(b).enumerate() {
                let (ia, ib) = (*da > 0.0, *db > 0.0);
                let expected = q == p && i == e;
                let consistent = if expected { ia && !ib } else { ia == ib };
                if !consistent {
                    return Ok(None);
                }
            }
        }
        let (nm, nr) = (self.ev.muscles.len(), self.ev.reserves.len());
        let mut jt = jac.clone();
        let mut best = f64::INFINITY;
        for k in 0..=THETA_STEPS {
            let theta = k as f64 / THETA_STEPS as f64;
            for c in 0..ns {
                for r in 0..jac.nrows() {
                    jt[(r, nm + nr + c)] = theta * j_in[(r, c)] + (1.0 - theta) * j_out[(r, c)];
                }
            }
            let (v, _) = super::kkt_residual(grad, &jt, xv, lo, hi);
            best = best.min(v);
        }
        Ok(Some(best))
    }
}
