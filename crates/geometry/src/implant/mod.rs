//! A parametric total-knee implant: femoral component and tibial insert contact surfaces.
//!
//! # Frames
//!
//! Both meshes are in millimetres. The **insert** is in the tibial implant frame (+x lateral,
//! +y anterior, +z superior, right knee): the origin lies at the level of the dish lowest points
//! (`z = 0`), midway between the medial dish (`x = -s/2`) and the lateral dish (`x = +s/2`),
//! at the dishes' antero-posterior lowest point (`y = 0`); `s` is the condylar spacing.
//! The **femur** is in the femoral frame, whose origin is the midpoint of the two distal
//! condylar arc centres `(+-s/2, 0, 0)`, with the same axis directions at zero rotation.
//!
//! With this placement the femoral condyles just touch the dish lowest points at
//! `q = (0, 0, 0, 0, 0, si0)` with `si0 =` [`Implant::contact_height_mm`], equal to the distal
//! sagittal radius (the femoral lowest points are `R_d` below the arc centres). Smaller `si`
//! interpenetrates; larger `si` separates.
//!
//! # Normals
//!
//! Femoral normals point outward (away from the component, toward the insert); insert normals
//! point up toward the femur.
//!
//! # Geometry
//!
//! See [`femur`] (sagittal J-curve of two tangent arcs swept by a frontal circle) and [`insert`]
//! (toroidal dishes as height fields over a flat backside). Presets: [`ImplantPreset`]. The dome
//! patellar button ([`patella`]) has its own frame (origin at the centre of its flat back, `+z` its
//! axis toward the apex).

pub mod femur;
pub mod insert;
pub mod patella;
mod presets;

use serde::{Deserialize, Serialize};

use crate::error::GeometryError;
use crate::joint::JointCoordinates;
use crate::mesh::TriMesh;

pub use femur::FemurParams;
pub use insert::{InsertParams, PosteriorLip};
pub use patella::{PatellarButton, PatellarButtonParams};
pub use presets::ImplantPreset;

/// The tibiofemoral compartment a triangle belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Compartment {
    /// `x < 0` in the right-knee tibial frame.
    Medial,
    /// `x > 0` in the right-knee tibial frame.
    Lateral,
}

impl Compartment {
    /// Both, medial first.
    pub const BOTH: [Compartment; 2] = [Compartment::Medial, Compartment::Lateral];

    /// The sign of the compartment's x: -1 medial, +1 lateral.
    pub fn sign(self) -> f64 {
        match self {
            Compartment::Medial => -1.0,
            Compartment::Lateral => 1.0,
        }
    }
}

/// All parameters of an implant (millimetres, degrees), serialisable as `implant.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImplantParams {
    /// A short name (the preset's, or the user's).
    pub name: String,
    /// Medio-lateral distance between the medial and lateral condyle (and dish) centres (mm).
    pub condyle_spacing_mm: f64,
    /// The femoral component.
    pub femur: FemurParams,
    /// The tibial insert.
    pub insert: InsertParams,
}

impl ImplantParams {
    /// The [`ImplantPreset::UltraCongruent`] parameters (CAMS-Knee Innex-like).
    pub fn ultra_congruent() -> Self {
        ImplantPreset::UltraCongruent.params()
    }

    /// The [`ImplantPreset::CruciateRetaining`] parameters (Grand-Challenge-like).
    pub fn cruciate_retaining() -> Self {
        ImplantPreset::CruciateRetaining.params()
    }

    /// Sagittal conformity: femoral distal radius over insert sagittal radius (1 = conforming).
    pub fn sagittal_conformity(&self) -> f64 {
        self.femur.distal_radius_mm / self.insert.sagittal_radius_mm
    }

    /// Frontal conformity: femoral frontal radius over insert frontal radius (0 if flat).
    pub fn frontal_conformity(&self) -> f64 {
        self.insert
            .frontal_radius_mm
            .map_or(0.0, |r| self.femur.frontal_radius_mm / r)
    }

    /// Sets the insert radii from conformities (femoral radius over insert radius, in (0, 1]):
    /// `R_s = R_d / sagittal`; `R_fr = R_f / frontal`, or flat frontally for `frontal = 0`.
    pub fn with_conformity(mut self, sagittal: f64, frontal: f64) -> Result<Self, GeometryError> {
        if !(sagittal > 0.0 && sagittal <= 1.0) {
            return Err(GeometryError::param(
                "sagittal",
                format!("conformity {sagittal} is outside (0, 1]"),
            ));
        }
        if !(0.0..=1.0).contains(&frontal) {
            return Err(GeometryError::param(
                "frontal",
                format!("conformity {frontal} is outside [0, 1]"),
            ));
        }
        self.insert.sagittal_radius_mm = self.femur.distal_radius_mm / sagittal;
        self.insert.frontal_radius_mm =
            (frontal > 0.0).then(|| self.femur.frontal_radius_mm / frontal);
        Ok(self)
    }

    /// Sets both element sizes (mm).
    pub fn with_element_size(mut self, element_size_mm: f64) -> Self {
        self.femur.element_size_mm = element_size_mm;
        self.insert.element_size_mm = element_size_mm;
        self
    }

    /// Checks the parameters: positive sizes, a regular (non-self-intersecting) femoral
    /// surface, dishes inside their domain of definition, and the femur touching only at the
    /// dish lowest points at the nominal pose in the sense of curvature (femoral radii below
    /// the insert radii, so the femur is inside the dish curvature there).
    pub fn validate(&self) -> Result<(), GeometryError> {
        if !(self.condyle_spacing_mm > 0.0 && self.condyle_spacing_mm.is_finite()) {
            return Err(GeometryError::param(
                "condyle_spacing_mm",
                format!("{} must be finite and > 0", self.condyle_spacing_mm),
            ));
        }
        self.femur.validate()?;
        self.insert.validate()?;
        if self.femur.condyle_width_mm >= self.condyle_spacing_mm
            || self.insert.width_mm >= self.condyle_spacing_mm
        {
            return Err(GeometryError::param(
                "condyle_width_mm",
                "condyles and dishes must be narrower than the condylar spacing",
            ));
        }
        if self.femur.distal_radius_mm > self.insert.sagittal_radius_mm {
            return Err(GeometryError::param(
                "insert.sagittal_radius_mm",
                "must be >= the femoral distal radius (else the femur bridges the dish)",
            ));
        }
        if let Some(rf) = self.insert.frontal_radius_mm
            && self.femur.frontal_radius_mm > rf
        {
            return Err(GeometryError::param(
                "insert.frontal_radius_mm",
                "must be >= the femoral frontal radius (else the femur bridges the dish)",
            ));
        }
        Ok(())
    }
}

/// A meshed implant: femoral and insert contact surfaces with per-triangle insert data.
#[derive(Debug, Clone)]
pub struct Implant {
    params: ImplantParams,
    femur: TriMesh,
    femur_compartments: Vec<Compartment>,
    insert: TriMesh,
    insert_compartments: Vec<Compartment>,
    insert_thickness_mm: Vec<f64>,
}

impl Implant {
    /// Meshes an implant from its parameters (validated first).
    pub fn build(params: ImplantParams) -> Result<Self, GeometryError> {
        params.validate()?;
        let (femur, femur_compartments) = femur::mesh(&params.femur, params.condyle_spacing_mm)?;
        let (insert, insert_compartments) =
            insert::mesh(&params.insert, params.condyle_spacing_mm)?;
        let insert_thickness_mm = insert::thickness(&params.insert, &insert);
        Ok(Self {
            params,
            femur,
            femur_compartments,
            insert,
            insert_compartments,
            insert_thickness_mm,
        })
    }

    /// Meshes a preset at its default element sizes.
    pub fn preset(preset: ImplantPreset) -> Result<Self, GeometryError> {
        Self::build(preset.params())
    }

    /// The parameters.
    pub fn params(&self) -> &ImplantParams {
        &self.params
    }

    /// The femoral contact surface in the femoral frame (mm), normals outward.
    pub fn femur(&self) -> &TriMesh {
        &self.femur
    }

    /// The compartment of every femoral triangle.
    pub fn femur_compartments(&self) -> &[Compartment] {
        &self.femur_compartments
    }

    /// The insert bearing surface in the tibial frame (mm), normals up.
    pub fn insert(&self) -> &TriMesh {
        &self.insert
    }

    /// The compartment of every insert triangle.
    pub fn insert_compartments(&self) -> &[Compartment] {
        &self.insert_compartments
    }

    /// The polyethylene thickness under every insert triangle (mm): the distance from its
    /// centroid down to the flat backside, which lies [`InsertParams::thickness_mm`] below the
    /// dish lowest points.
    pub fn insert_thickness_mm(&self) -> &[f64] {
        &self.insert_thickness_mm
    }

    /// The nominal `si` (mm) at which, with all other coordinates zero, the condyles just touch
    /// the dish lowest points: the femoral distal radius.
    pub fn contact_height_mm(&self) -> f64 {
        self.params.femur.distal_radius_mm
    }

    /// The nominal joint coordinates `(0, 0, 0, 0, 0, contact_height_mm)`.
    pub fn nominal_coordinates(&self) -> JointCoordinates {
        JointCoordinates {
            si: self.contact_height_mm(),
            ..JointCoordinates::default()
        }
    }
}

/// Largest element size of a parametric implant (mm). A knee contact patch is some 10-20 mm
/// across; coarser elements leave only a handful of springs under it, so the pressure
/// distribution and the contact forces would be meaningless (at 500 mm an insert has 16
/// triangles).
pub const MAX_ELEMENT_SIZE_MM: f64 = 5.0;

/// Refuses an element size above [`MAX_ELEMENT_SIZE_MM`] (a NaN included; the other range checks
/// follow in the callers).
fn check_element_size(name: &'static str, h: f64) -> Result<(), GeometryError> {
    if h > MAX_ELEMENT_SIZE_MM || h.is_nan() {
        return Err(GeometryError::param(
            name,
            format!(
                "{h} mm is coarser than {MAX_ELEMENT_SIZE_MM} mm: a contact patch of 10-20 mm would hold only a few elements"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
#[path = "tests.rs"]
mod tests;
