//! The 101-frame trial of the `trial` bench and the `trial_cpu` example: flexion 0 -> 60 deg,
//! axial load 600 -> 1800 -> 600 N, an AP force and an IE moment, on the parametric
//! ultra-congruent implant (0.5 mm femur, 0.9 mm insert; Fregly law) or the CAMS-Knee Innex
//! FIXUC surfaces (metres, uniform 6 mm layer; Fregly law).

use std::path::Path;

use arthro_contact::FreglyLaw;
use arthro_data::{CanonicalChannel as C, Trial};
use arthro_geometry::implant::{Implant, ImplantPreset};
use arthro_geometry::{JointCoordinates, LengthUnit, StlOptions, read_stl};
use arthro_scenarios::JointModel;

/// Where the CAMS-Knee surfaces are looked for.
pub const CAMS_DIR: &str = "/work/shared/data/implants/cams-innex";

/// 101 frames around the nominal pose `q0` (kinematics columns are only the start for lc).
pub fn trial(q0: &JointCoordinates) -> Trial {
    let time: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let s: Vec<f64> = (0..=100).map(|k| k as f64 / 100.0).collect();
    let start = q0.to_degrees_mm();
    let mut t = Trial::new(time).expect("time base");
    for c in C::ALL {
        let v = s
            .iter()
            .map(|&s| match c {
                C::Fe => 60.0 * s,
                C::Aa => start[1],
                C::Ie => start[2],
                C::Ml => start[3],
                C::Ap => start[4],
                C::Si => start[5],
                C::ForceAp => -30.0 * s,
                C::ForceSi => -(600.0 + 1200.0 * (std::f64::consts::PI * s).sin()),
                C::MomentAa => 1.0,
                C::MomentIe => -1.0 + 2.0 * s,
                _ => 0.0,
            })
            .collect();
        t = t.with_canonical(c, v).expect("channel");
    }
    t
}

/// The parametric ultra-congruent implant and the trial's start (0.2 mm above its nominal
/// pose).
pub fn ultra_congruent() -> (JointModel<FreglyLaw>, JointCoordinates) {
    let implant = Implant::preset(ImplantPreset::UltraCongruent).expect("preset");
    let model = JointModel::from_implant(&implant, FreglyLaw::default()).expect("model");
    let mut q0 = implant.nominal_coordinates();
    q0.si += 0.2;
    (model, q0)
}

/// The CAMS-Knee surfaces and the trial's start (the .osim's neutral AP, femoral origin 8 mm
/// posterior, clear of the insert at 22 mm), or `None` where the surfaces are absent.
pub fn cams_knee() -> Option<(JointModel<FreglyLaw>, JointCoordinates)> {
    let dir = Path::new(CAMS_DIR);
    let (femur, insert) = (
        dir.join("femur_implant_Mplus_JWI_contact.stl"),
        dir.join("tibia_inlay_JWI_contact.stl"),
    );
    if !(femur.exists() && insert.exists()) {
        return None;
    }
    let opts = StlOptions::new(LengthUnit::Metre);
    let (femur, _) = read_stl(&femur, &opts).expect("femur");
    let (insert, _) = read_stl(&insert, &opts).expect("insert");
    let model = JointModel::from_meshes(&femur, &insert, 6.0, FreglyLaw::default()).expect("model");
    Some((
        model,
        JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, -8.0, 22.0),
    ))
}
