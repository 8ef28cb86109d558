//! A joint model: the elastic-foundation contact of a femoral component on an insert
//! (arthro-contact's [`ContactModel`]: femoral surface, insert layer, pressure law) plus
//! optional restraints (named Blankevoort [`Ligament`]s).
//!
//! A [`JointModel`] is immutable and shareable between threads; each simulated trial takes its
//! own [`JointModel::force_model`] (contact search cache and ligaments), so trials run in
//! parallel give the same results as run one by one.

use arthro_contact::{
    ContactModel, ContactOptions, FemoralSurface, Friction, InsertLayer, PressureLaw, Thickness,
};
use arthro_geometry::{Implant, TriMesh};
use nalgebra::Vector3;

use crate::contact_model::ContactJointModel;
use crate::error::ScenarioError;
use crate::ligament::Ligament;
use crate::solver::{JointForceModel, ModelResponse};

/// The force model of one trial: contact (with its search cache) plus the ligaments; their
/// generalized forces, derivatives and energies add.
#[derive(Debug)]
pub struct JointForces<'m, L> {
    /// The contact, with its search cache.
    pub contact: ContactJointModel<'m, L>,
    /// The ligaments, in the model's order.
    pub ligaments: Vec<Ligament>,
}

impl<L: PressureLaw> JointForceModel for JointForces<'_, L> {
    fn evaluate(
        &mut self,
        q: &arthro_geometry::JointCoordinates,
    ) -> Result<ModelResponse, ScenarioError> {
        let contact = self.contact.evaluate(q)?;
        let ligaments = self.ligaments.evaluate(q)?;
        Ok(contact.combine(ligaments))
    }
}

/// A ligament with a name (used in output channel names: `ligament_<name>_N`).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedLigament {
    /// Name, for example `sMCL`; letters, digits, `-` and `_` only.
    pub name: String,
    /// The ligament.
    pub ligament: Ligament,
}

/// Femoral surface, insert layer and pressure law (as a [`ContactModel`]) plus restraints.
#[derive(Debug, Clone)]
pub struct JointModel<L> {
    contact: ContactModel<L>,
    ligaments: Vec<NamedLigament>,
}

fn contact_error(what: &str, source: arthro_contact::ContactError) -> ScenarioError {
    ScenarioError::Contact {
        at: what.to_string(),
        detail: String::new(),
        source,
    }
}

impl<L: PressureLaw> JointModel<L> {
    /// A model with this contact and no restraints.
    pub fn new(contact: ContactModel<L>) -> Self {
        Self {
            contact,
            ligaments: Vec::new(),
        }
    }

    /// The contact of a parametric implant (arthro-geometry): the insert layer with the
    /// implant's per-element polyethylene thickness and compartments, the femoral surface, and
    /// `law`.
    ///
    /// # Errors
    /// [`ScenarioError::Contact`] if arthro-contact refuses the meshes.
    pub fn from_implant(implant: &Implant, law: L) -> Result<Self, ScenarioError> {
        let contact = ContactModel::from_implant(implant, law)
            .map_err(|e| contact_error("implant contact", e))?;
        Ok(Self::new(contact))
    }

    /// The contact of a femoral surface (femoral frame, mm) on an insert bearing surface
    /// (tibial frame, mm) with a uniform layer `thickness_mm` thick; the insert normals are
    /// turned toward `+z` (the femur) if they point down, and triangles wound against their
    /// neighbours are turned to agree with them. Compartments: medial for `x < 0`.
    ///
    /// # Errors
    /// [`ScenarioError::Contact`] if arthro-contact refuses the meshes or the thickness;
    /// [`ScenarioError::Model`] for an insert whose winding cannot be made consistent (a
    /// one-sided surface, whose springs would pull on the femur somewhere).
    pub fn from_meshes(
        femur: &TriMesh,
        insert: &TriMesh,
        thickness_mm: f64,
        law: L,
    ) -> Result<Self, ScenarioError> {
        let mut layer = InsertLayer::new(insert, Thickness::Uniform(thickness_mm))
            .map_err(|e| contact_error("insert layer", e))?;
        let orientation = layer.orient_toward(&Vector3::z());
        if orientation.conflicts > 0 {
            return Err(ScenarioError::Model {
                at: "insert layer".to_string(),
                message: format!(
                    "the winding cannot be made consistent across {} shared edge(s) (a non-orientable surface); repair the mesh",
                    orientation.conflicts
                ),
            });
        }
        let surface =
            FemoralSurface::new(femur).map_err(|e| contact_error("femoral surface", e))?;
        Ok(Self::new(ContactModel::new(layer, surface, law)))
    }

    /// Replaces the contact options (search window, parallel element pass).
    ///
    /// # Errors
    /// [`ScenarioError::Contact`] if arthro-contact refuses the options (a window that is not
    /// finite and > 0 mm).
    pub fn with_contact_options(mut self, options: ContactOptions) -> Result<Self, ScenarioError> {
        self.contact = self
            .contact
            .with_options(options)
            .map_err(|e| contact_error("contact options", e))?;
        Ok(self)
    }

    /// Replaces the contact's friction (arthro-contact's `Friction`; frictionless by default).
    /// The trial driver carries the friction state from converged frame to converged frame.
    pub fn with_friction(mut self, friction: Friction) -> Self {
        self.contact = self.contact.with_friction(friction);
        self
    }

    /// Adds a named ligament.
    ///
    /// # Errors
    /// [`ScenarioError::InvalidName`] if the name is empty, repeated, or holds characters other
    /// than letters, digits, `-` and `_`.
    pub fn with_ligament(
        mut self,
        name: impl Into<String>,
        ligament: Ligament,
    ) -> Result<Self, ScenarioError> {
        let name = name.into();
        let valid = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !valid || self.ligaments.iter().any(|l| l.name == name) {
            return Err(ScenarioError::InvalidName {
                name,
                reason: "ligament names must be unique, non-empty, letters, digits, - and _",
            });
        }
        self.ligaments.push(NamedLigament { name, ligament });
        Ok(self)
    }

    /// The contact model.
    pub fn contact(&self) -> &ContactModel<L> {
        &self.contact
    }

    /// The ligaments, in the order they were added.
    pub fn ligaments(&self) -> &[NamedLigament] {
        &self.ligaments
    }

    /// A fresh force model for one trial (contact with an empty search cache, plus the
    /// ligaments), for [`crate::solve_frame`].
    pub fn force_model(&self) -> JointForces<'_, L> {
        JointForces {
            contact: ContactJointModel::new(&self.contact),
            ligaments: self.ligaments.iter().map(|l| l.ligament).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arthro_contact::{ContactError, LinearLaw};
    use arthro_geometry::ImplantParams;

    #[test]
    fn a_refused_contact_setting_keeps_the_contact_error_as_its_source() {
        let implant = Implant::build(ImplantParams::ultra_congruent().with_element_size(3.0))
            .expect("coarse preset builds");
        let model =
            JointModel::from_implant(&implant, LinearLaw::new(463.0, 0.46).unwrap()).unwrap();
        let bad = ContactOptions {
            window: -1.0,
            ..ContactOptions::default()
        };
        let err = model.with_contact_options(bad).unwrap_err();
        let source = std::error::Error::source(&err).expect("the contact error is the source");
        let contact = source
            .downcast_ref::<ContactError>()
            .expect("of arthro-contact's type");
        assert!(contact.to_string().contains("window"), "{contact}");
        assert!(err.to_string().contains("contact options"), "{err}");
    }

    /// The five-triangle Moebius strip (triangles i, i+1, i+2 mod 5: an odd cycle of strips, so
    /// one-sided), on a pentagon with alternating heights so that no triangle is degenerate.
    fn moebius() -> TriMesh {
        let vertices = (0..5)
            .map(|i| {
                let t = std::f64::consts::TAU * f64::from(i) / 5.0;
                nalgebra::Point3::new(20.0 * t.cos(), 20.0 * t.sin(), [0.0, 6.0][i as usize % 2])
            })
            .collect();
        let triangles = (0..5u32).map(|i| [i, (i + 1) % 5, (i + 2) % 5]).collect();
        TriMesh::new(vertices, triangles).unwrap()
    }

    #[test]
    fn a_one_sided_insert_is_refused() {
        let implant = Implant::build(ImplantParams::ultra_congruent().with_element_size(3.0))
            .expect("coarse preset builds");
        let law = LinearLaw::new(463.0, 0.46).unwrap();
        let Err(err) = JointModel::from_meshes(implant.femur(), &moebius(), 6.0, law) else {
            panic!("a Moebius strip is not a usable insert");
        };
        assert!(err.to_string().contains("non-orientable"), "{err}");
        // The same call on the preset's own insert builds.
        assert!(JointModel::from_meshes(implant.femur(), implant.insert(), 6.0, law).is_ok());
    }
}
