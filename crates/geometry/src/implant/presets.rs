//! Implant presets with their sources.

use serde::{Deserialize, Serialize};

use super::{FemurParams, ImplantParams, InsertParams, PosteriorLip};
use crate::error::GeometryError;

/// The built-in implant designs.
///
/// (The control presets `lc`, `dc`, `ldcs`, ... are arthro-scenarios' `ScenarioPreset`.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ImplantPreset {
    /// CAMS-Knee Innex FIXUC-like ultra-congruent design: the implant of the LDCS study ("A novel
    /// method to accurately recreate in vivo loads and kinematics in computational models of the
    /// knee", Comput. Methods Biomech. Biomed. Eng., 2023) and of Guo et al. 2024 (posterior
    /// tibial slope after total knee arthroplasty).
    ///
    /// **The preset's parameters** ([`ImplantPreset::params`]): condyle spacing 47.5 mm; femur distal
    /// radius 37 mm, posterior radius 19 mm from a transition at 25 deg, frontal radius 37 mm,
    /// condyles 22 mm wide with 2 mm edge fillets, covering flexion -40 to 120 deg; insert dishes
    /// of sagittal and frontal radius 37.3 mm, 24 mm wide, 22 mm anterior and 18 mm posterior of
    /// the lowest point, 6 mm of polyethylene under it; elements 0.5 mm (femur) and 0.9 mm
    /// (insert). Where the femur touches: at flexion `fe` (other coordinates zero) the lowest
    /// femoral point is the one at angle `theta = fe` from the distal direction along the
    /// sagittal J-curve, so on the 37 mm distal arc up to 25 deg of flexion and on the 19 mm
    /// posterior arc beyond (the J-curve of [`super::femur`]).
    ///
    /// **The CAMS-Knee component it imitates**: target dimensions femoral distal sagittal radius
    /// about 37 mm, insert radii about 37.3 mm, condylar spacing 47.5 mm, about 6 mm of
    /// polyethylene under the dish; and our measurement of the CAMS-Knee contact surfaces
    /// (`../shared/data/implants/cams-innex/*.stl`, script `scripts/cams_geometry.py`):
    /// femoral condyles spherical distally (sagittal 36.95, frontal 36.8 mm) from about -50 to
    /// +20 deg, a posterior radius of 18-19 mm from about 25 deg, condyle centres at x = +-23.8 mm;
    /// insert dishes spherical (sagittal 37.3, frontal 37.2 mm), the bearing surface spanning
    /// x = -32.9..32.9 mm and y = -25..20 mm. Only the two dishes are modelled (24 mm wide,
    /// 22 mm anterior and 18 mm posterior of the lowest point; condyles 22 mm wide, as far as the
    /// real femur reaches beyond the condyle centres), not the intercondylar region or the
    /// anterior lip: a look-alike for testing, not the manufacturer's geometry. Our choice: a
    /// 2 mm fillet on each condyle edge (the 22 mm include it; the spherical part is 19 mm wide),
    /// so that the edge never lies in the contact patch of the conforming dish (see
    /// [`super::FemurParams::edge_radius_mm`]).
    UltraCongruent,
    /// A cruciate-retaining design like the DePuy PFC Sigma CR of the Grand Challenge data
    /// (Fregly, Banks, D'Lima and Colwell 2008: posterior-lipped insert).
    ///
    /// Targets: sagittal conformity about 0.6, nearly flat frontally, condylar spacing about
    /// 43 mm. Our choices beyond those: femoral
    /// distal radius 40 mm (so the insert sagittal radius is 40 / 0.6 = 66.7 mm), posterior
    /// radius 20 mm from 15 deg, femoral frontal radius 25 mm on an insert frontal radius of
    /// 250 mm (frontal conformity 0.1, "nearly flat"), 8 mm minimum polyethylene (the
    /// thinnest PFC Sigma insert), a 2 mm posterior lip over the last 6 mm and a 2 mm fillet on
    /// each condyle edge. The preset's remaining parameters: condyles 20 mm wide covering flexion
    /// -20 to 130 deg; insert 22 mm wide, 20 mm anterior and posterior of the lowest point;
    /// elements 0.5 mm (femur) and 0.9 mm (insert). The femur touches on the 40 mm distal arc up
    /// to 15 deg of flexion and on the 20 mm posterior arc beyond (the rule of
    /// [`ImplantPreset::UltraCongruent`]).
    CruciateRetaining,
}

impl ImplantPreset {
    /// Both presets.
    pub const ALL: [ImplantPreset; 2] = [
        ImplantPreset::UltraCongruent,
        ImplantPreset::CruciateRetaining,
    ];

    /// The command-line name: `ultra-congruent` or `cruciate-retaining`.
    pub fn name(self) -> &'static str {
        match self {
            ImplantPreset::UltraCongruent => "ultra-congruent",
            ImplantPreset::CruciateRetaining => "cruciate-retaining",
        }
    }

    /// The parameters, with the element sizes of the LDCS study's finite-element model as
    /// defaults (0.5 mm femur, 0.9 mm insert).
    pub fn params(self) -> ImplantParams {
        match self {
            ImplantPreset::UltraCongruent => ImplantParams {
                name: self.name().into(),
                condyle_spacing_mm: 47.5,
                femur: FemurParams {
                    distal_radius_mm: 37.0,
                    posterior_radius_mm: 19.0,
                    transition_deg: 25.0,
                    frontal_radius_mm: 37.0,
                    condyle_width_mm: 22.0,
                    edge_radius_mm: 2.0,
                    flexion_min_deg: -40.0,
                    flexion_max_deg: 120.0,
                    element_size_mm: 0.5,
                },
                insert: InsertParams {
                    sagittal_radius_mm: 37.3,
                    frontal_radius_mm: Some(37.3),
                    width_mm: 24.0,
                    anterior_mm: 22.0,
                    posterior_mm: 18.0,
                    thickness_mm: 6.0,
                    posterior_lip: None,
                    element_size_mm: 0.9,
                },
            },
            ImplantPreset::CruciateRetaining => ImplantParams {
                name: self.name().into(),
                condyle_spacing_mm: 43.0,
                femur: FemurParams {
                    distal_radius_mm: 40.0,
                    posterior_radius_mm: 20.0,
                    transition_deg: 15.0,
                    frontal_radius_mm: 25.0,
                    condyle_width_mm: 20.0,
                    edge_radius_mm: 2.0,
                    flexion_min_deg: -20.0,
                    flexion_max_deg: 130.0,
                    element_size_mm: 0.5,
                },
                insert: InsertParams {
                    sagittal_radius_mm: 40.0 / 0.6,
                    frontal_radius_mm: Some(250.0),
                    width_mm: 22.0,
                    anterior_mm: 20.0,
                    posterior_mm: 20.0,
                    thickness_mm: 8.0,
                    posterior_lip: Some(PosteriorLip {
                        height_mm: 2.0,
                        length_mm: 6.0,
                    }),
                    element_size_mm: 0.9,
                },
            },
        }
    }
}

impl std::str::FromStr for ImplantPreset {
    type Err = GeometryError;

    /// Parses `ultra-congruent` or `cruciate-retaining` (also with `_`, any case).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().replace('_', "-").as_str() {
            "ultra-congruent" | "uc" => Ok(ImplantPreset::UltraCongruent),
            "cruciate-retaining" | "cr" => Ok(ImplantPreset::CruciateRetaining),
            other => Err(GeometryError::param(
                "preset",
                format!("unknown preset {other:?}; use ultra-congruent or cruciate-retaining"),
            )),
        }
    }
}
