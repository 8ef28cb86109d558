//! The elastic-foundation contact of arthro-contact as a [`JointForceModel`].
//!
//! The contact wrench `W_c` (what the femur exerts on the tibial component, at the tibial
//! origin, tibial frame) acts back on the femur, so its generalized force on the joint
//! coordinates is `Q = -J(q)^T W_c(q)` ([`Wrench::generalized_force`]) and
//!
//! ```text
//! dQ_i/dq_j = -J_i^T dW_c/dq_j - (dJ_i/dq_j)^T W_c
//! ```
//!
//! The first term uses arthro-contact's analytic wrench derivative
//! (`ContactModel::evaluate_with_derivative`); the second, the change of the Jacobian with the
//! pose, uses [`Wrench::generalized_force_derivative`] (central differences of the geometry-only
//! Jacobian, no contact evaluation). The energy is the contact's elastic energy
//! `sum A U(d)`. It is an exact potential of `Q` only where each element's femoral facet is
//! parallel to the element (depth is measured along the element normal, the force acts along
//! it), so the solver's energy line search is backed by its residual test.
//!
//! With friction in the contact model (`ContactModel::with_friction`) the wrench and its
//! derivative include the friction forces, measured from the pose given to
//! [`ContactJointModel::commit_friction`] (the trial driver's last converged frame), and the
//! energy adds the friction potential at frozen pressure.

use arthro_contact::{ContactCache, ContactError, ContactModel, ContactResult, PressureLaw};
use arthro_geometry::JointCoordinates;

use crate::control::Wrench;
use crate::error::ScenarioError;
use crate::solver::{ContactState, JointForceModel, ModelResponse};

/// A contact model with its search cache, evaluated at joint coordinates.
///
/// Keep one per trial (the cache follows the contact from frame to frame).
#[derive(Debug)]
pub struct ContactJointModel<'m, L> {
    model: &'m ContactModel<L>,
    cache: ContactCache,
    /// The last evaluation's pose and full result, for [`ContactJointModel::contact_at`].
    last: Option<(JointCoordinates, ContactResult)>,
}

impl<'m, L: PressureLaw> ContactJointModel<'m, L> {
    /// Wraps `model` with a fresh cache.
    pub fn new(model: &'m ContactModel<L>) -> Self {
        Self {
            model,
            cache: model.new_cache(),
            last: None,
        }
    }

    /// The wrapped contact model.
    pub fn model(&self) -> &'m ContactModel<L> {
        self.model
    }

    /// Commits the friction state at `q`, a converged frame's coordinates: the next frames'
    /// slips are measured from it (`ContactModel::commit_friction`, arthro-contact's `friction`
    /// module). Without friction in the contact model it does nothing. The trial driver calls it
    /// after each converged frame.
    ///
    /// # Errors
    /// [`ScenarioError::Contact`] if the contact cannot be evaluated at `q`.
    pub fn commit_friction(&mut self, q: &JointCoordinates) -> Result<(), ScenarioError> {
        self.model
            .commit_friction(&q.to_pose(), &mut self.cache)
            .map_err(|e| contact_error(q, "committing the friction state: ".into(), e))
    }

    /// The full contact result at `q` (forces, CoPs, areas, pressures) for reporting a frame.
    /// When `q` is exactly the pose of the last [`JointForceModel::evaluate`] (a solver's last
    /// iterate), that evaluation's result is returned instead of a new contact pass.
    pub fn contact_at(&mut self, q: &JointCoordinates) -> Result<ContactResult, ScenarioError> {
        if let Some((at, result)) = self.last.take()
            && at == *q
        {
            return Ok(result);
        }
        self.model
            .evaluate(&q.to_pose(), &mut self.cache)
            .map_err(|e| contact_error(q, String::new(), e))
    }
}

fn contact_error(q: &JointCoordinates, detail: String, source: ContactError) -> ScenarioError {
    ScenarioError::Contact {
        at: format!("{:?}", q.to_array()),
        detail,
        source,
    }
}

impl<L: PressureLaw> JointForceModel for ContactJointModel<'_, L> {
    fn evaluate(&mut self, q: &JointCoordinates) -> Result<ModelResponse, ScenarioError> {
        let (result, derivative) = self
            .model
            .evaluate_with_derivative(q, &mut self.cache)
            .map_err(|e| contact_error(q, String::new(), e))?;
        if let Some(f) = result.failures.first() {
            return Err(contact_error(
                q,
                format!(
                    "{} element(s) failed, first element {}: ",
                    result.failures.len(),
                    f.element
                ),
                f.error.clone(),
            ));
        }
        let jac = q.jacobian();
        let wc = result.wrench;
        let generalized_force = -wc.generalized_force(&jac);
        let mut d = -wc.generalized_force_derivative(&q.jacobian_derivative());
        for j in 0..6 {
            let col = derivative.wrench.column(j);
            let dw = Wrench::new(col.fixed_rows::<3>(0).into(), col.fixed_rows::<3>(3).into());
            let g = dw.generalized_force(&jac);
            for i in 0..6 {
                d[(i, j)] -= g[i];
            }
        }
        let contact = if result.total.active_elements > 0 {
            ContactState::InContact
        } else {
            ContactState::NoContact
        };
        // With friction, the merit adds its potential at frozen pressure (arthro-contact's
        // `friction` module); without, the elastic energy alone.
        let energy = Some(if self.model.friction().is_active() {
            result.energy + result.friction_potential
        } else {
            result.energy
        });
        self.last = Some((*q, result));
        Ok(ModelResponse {
            generalized_force,
            derivative: d,
            energy,
            contact,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arthro_contact::FreglyLaw;
    use arthro_geometry::{Implant, ImplantParams};

    #[test]
    fn contact_at_the_last_evaluated_pose_is_that_evaluation() {
        // The reused result must equal a fresh contact pass at the same pose (the reference:
        // ContactModel::evaluate with its own fresh cache), and another pose must not reuse it.
        let implant =
            Implant::build(ImplantParams::ultra_congruent().with_element_size(2.0)).unwrap();
        let joint = crate::JointModel::from_implant(&implant, FreglyLaw::default()).unwrap();
        let model = joint.contact();
        let mut q = implant.nominal_coordinates();
        q.si -= 0.05;
        let fresh = |q: &JointCoordinates| {
            model
                .evaluate(&q.to_pose(), &mut model.new_cache())
                .unwrap()
        };
        let mut cm = ContactJointModel::new(model);
        cm.evaluate(&q).unwrap();
        assert_eq!(cm.contact_at(&q).unwrap(), fresh(&q));
        let mut other = q;
        other.si -= 0.01;
        cm.evaluate(&q).unwrap();
        let r = cm.contact_at(&other).unwrap();
        assert_eq!(r, fresh(&other));
        assert!(r.total.axial_force() > fresh(&q).total.axial_force());
    }
}
