//! Which contact model a `Smith2018ArticularContactForce` is evaluated with, and why.
//!
//! The rule, and why, are in [`ContactClassification`]'s docs.

use crate::model::{ArticularContact, Model};

/// The smallest ratio of the two meshes' elastic moduli at which a non-lumped linear pair is
/// evaluated as a rigid surface on a layer.
pub const RIGID_MODULUS_RATIO: f64 = 100.0;

/// One of the two meshes of a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairMesh {
    /// The `casting_mesh`.
    Casting,
    /// The `target_mesh`.
    Target,
}

/// How arthro evaluates a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// Both meshes deformable: arthro-contact's cartilage pair, with the model's formulation.
    CartilageOnCartilage,
    /// The stiffer mesh (`rigid`) rigid, the other a linear elastic layer: arthro-contact's
    /// rigid-on-layer [`arthro_contact::ContactModel`].
    RigidOnLayer {
        /// Which mesh is rigid.
        rigid: PairMesh,
    },
}

/// A pair's [`ContactKind`] with the numbers that chose it.
///
/// The rule: a pair with `use_lumped_contact_model` false and the `linear` formulation whose
/// one mesh's elastic modulus is at least [`RIGID_MODULUS_RATIO`] times the other's is
/// evaluated as a **rigid surface on a layer** (the stiffer mesh rigid, the softer one the
/// layer); every other pair, lumped pairs whatever their moduli, as **cartilage on cartilage**.
///
/// Why the rule is the limit of OpenSim-JAM's own formula: the layered linear law is two
/// springs in series, `p = k_c k_t / (k_c + k_t) d` with `k_i = K_i / h_i` and
/// `K_i = (1 - nu_i) E_i / ((1 + nu_i)(1 - 2 nu_i))` ([`arthro_contact::cartilage`]). With the
/// rigid mesh's `k_r -> infinity` it tends to the layer's own spring `p = K_l d / h_l`, the
/// linear elastic foundation of the rigid-on-layer model ([`arthro_contact::LinearLaw`]); the
/// relative difference is `k_l / (k_l + k_r)`, about `1 / (1 + ratio)` for equal thickness and
/// Poisson ratio (under 1 % at the threshold, 0.2 % for CoCrMo on UHMWPE).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactClassification {
    /// The kind.
    pub kind: ContactKind,
    /// The larger of the two meshes' elastic moduli over the smaller (1 for equal moduli).
    pub modulus_ratio: f64,
    /// One line saying the kind and the rule that chose it (for `arthro model info`).
    pub reason: String,
}

impl ContactClassification {
    /// The kind of `contact`, a contact of `model`, by the rule above (no mesh file is
    /// read).
    pub fn of(model: &Model, contact: &ArticularContact) -> Self {
        let casting = &model.contact_meshes[contact.casting_mesh];
        let target = &model.contact_meshes[contact.target_mesh];
        let (ec, et) = (casting.elastic_modulus, target.elastic_modulus);
        let (stiff, soft, rigid) = if ec >= et {
            (casting, target, PairMesh::Casting)
        } else {
            (target, casting, PairMesh::Target)
        };
        let ratio = stiff.elastic_modulus / soft.elastic_modulus;
        let moduli = format!(
            "E {} / {} MPa, ratio {ratio:.1}",
            stiff.elastic_modulus * 1e-6,
            soft.elastic_modulus * 1e-6
        );
        let linear = contact.elastic_foundation_formulation.trim() == "linear";
        let (kind, reason) = if contact.use_lumped_contact_model {
            (
                ContactKind::CartilageOnCartilage,
                format!("cartilage on cartilage: lumped model (mean modulus), {moduli}"),
            )
        } else if !linear {
            (
                ContactKind::CartilageOnCartilage,
                format!(
                    "cartilage on cartilage: layered `{}` formulation (rigid on layer needs \
                     `linear`), {moduli}",
                    contact.elastic_foundation_formulation.trim()
                ),
            )
        } else if ratio >= RIGID_MODULUS_RATIO {
            (
                ContactKind::RigidOnLayer { rigid },
                format!(
                    "rigid {} on layer {}: layered linear, {moduli} >= {RIGID_MODULUS_RATIO}",
                    stiff.name, soft.name
                ),
            )
        } else {
            (
                ContactKind::CartilageOnCartilage,
                format!("cartilage on cartilage: layered linear, {moduli} < {RIGID_MODULUS_RATIO}"),
            )
        };
        Self {
            kind,
            modulus_ratio: ratio,
            reason,
        }
    }
}
