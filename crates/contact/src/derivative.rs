//! The derivative of the contact wrench (and of the elastic energy) with respect to the six
//! joint coordinates, analytic.
//!
//! # Derivation
//!
//! Element `e` (centroid `c`, normal `n`, area `A`, fixed to the tibia) sees the femoral surface
//! at the hit point `y = c - d n` on a femoral triangle of unit normal `m` (tibial frame). When
//! coordinate `q_i` changes, the femur-fixed material point at `y` moves with
//! `u_i = omega_i x (y - p) + v_i` ([`arthro_geometry::JointJacobian`]) and the triangle's plane
//! moves with it. The hit point stays on the line `c - d n` and on the plane
//! `m . (x - y_material) = 0`; differentiating, with the rotation of `m` contributing
//! `dm . (y - y_material) = 0` at the hit point,
//!
//! ```text
//! m . (-dd/dq_i n - u_i) = 0   =>   dd/dq_i = -(m . u_i) / (m . n),
//! ```
//!
//! independent of the sign of `m`. (Check: the femur moving down along `-n`, `u = -n`, gives
//! `dd/dq = 1`: the depth grows.) The element force `f = -p A n` at the fixed centroid then
//! changes by `df/dq_i = -A (dp/dd) (dd/dq_i) n`, its moment about the tibial origin by
//! `c x df/dq_i`, and the energy `E = sum A U(d)` by `dE/dq_i = sum A p dd/dq_i` (since
//! `dU/dd = p`).
//!
//! The elastic foundation is not exactly conservative: the generalized force of the element
//! forces on the femur, `sum p A (n . u_i)`, equals `-dE/dq_i = sum p A (m . u_i) / (m . n)`
//! only where the femoral normal `m` is parallel to the insert normal `n`; elsewhere they differ
//! to first order in the angle between the two surfaces, small in a well-meshed contact. A solver should take its
//! residual from the wrench (`Q = J^T W`) and may use the energy for line searches.
//!
//! The derivative is that of the piecewise-smooth wrench between element-switch events
//! (elements entering or leaving contact, a ray crossing a femoral edge); at those events the
//! wrench has kinks of the size of one element's contribution.

use arthro_geometry::{Dof, JointCoordinates};
use nalgebra::{Matrix6, Vector6};

use crate::ContactError;
use crate::evaluate::{ContactCache, ContactModel, ContactResult};
use crate::law::PressureLaw;

/// The derivative of the contact wrench and energy with respect to the joint coordinates.
///
/// With friction ([`crate::friction`]) the wrench derivative includes the friction forces';
/// the energy gradient stays that of the elastic energy.
///
/// Columns follow [`Dof::ALL`] (`FE, AA, IE, ML, AP, SI`), per radian for rotations and per
/// millimetre for translations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchDerivative {
    /// Rows `F_x, F_y, F_z` (N per unit) and `M_x, M_y, M_z` about the tibial origin
    /// (N*mm per unit), tibial frame.
    pub wrench: Matrix6<f64>,
    /// `dE/dq_i` of the total elastic energy (N*mm per unit).
    pub energy_gradient: Vector6<f64>,
}

impl<L: PressureLaw> ContactModel<L> {
    /// Evaluates the contact at the joint coordinates `q` and the analytic derivative of its
    /// wrench and energy with respect to `q`.
    ///
    /// # Errors
    /// As [`ContactModel::evaluate`].
    pub fn evaluate_with_derivative(
        &self,
        q: &JointCoordinates,
        cache: &mut ContactCache,
    ) -> Result<(ContactResult, WrenchDerivative), ContactError> {
        let pose = q.to_pose();
        let states = self.element_pass(&pose, cache)?;
        let mut result = self.reduce(&states);
        let jac = q.jacobian();
        let layer = self.layer();
        let mut wrench = Matrix6::zeros();
        let mut energy_gradient = Vector6::zeros();
        for (e, s) in states.iter().enumerate() {
            if s.status != crate::evaluate::ElementStatus::InContact {
                continue;
            }
            let c = layer.centroid(e);
            let n = layer.normal(e);
            let a = layer.area(e);
            let m = s.hit_normal;
            let mn = m.dot(&n);
            let y = c - n * s.depth;
            for dof in Dof::ALL {
                let i = dof.index();
                let dd = -m.dot(&jac.point_velocity(dof, &y)) / mn;
                let df = n * (-a * s.law.stiffness * dd);
                let dm = c.cross(&df);
                for k in 0..3 {
                    wrench[(k, i)] += df[k];
                    wrench[(k + 3, i)] += dm[k];
                }
                energy_gradient[i] += a * s.law.pressure * dd;
            }
        }
        if let (true, Some(anchors)) = (self.friction().is_active(), &cache.friction_anchors) {
            // Regularised Coulomb friction (crate::friction): its wrench and wrench derivative.
            let f = self.friction_pass(&pose, anchors, &states, Some(&jac));
            f.add_to(&mut result);
            wrench += f.derivative;
        }
        Ok((
            result,
            WrenchDerivative {
                wrench,
                energy_gradient,
            },
        ))
    }
}
