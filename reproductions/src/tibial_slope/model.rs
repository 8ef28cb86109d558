//! One model of the sweep: the implant's contact plus the ligament bundles on the component
//! at one slope, and the scenario: flexion prescribed, the other five DOFs under the loads.

use arthro::contact::{AnyLaw, ContactModel};
use arthro::data::{CanonicalChannel, Trial};
use arthro::geometry::JointCoordinates;
use arthro::scenarios::{
    Control, FrameTargets, JointModel, Scenario, ScenarioError, frame_targets,
};

use super::ligaments::{Bundle, ligament};
use super::transform::SlopeTransform;
use crate::Error;

/// The joint model at `slope`: `contact` plus every bundle, named by its `lenhart2015` name
/// (output channel `ligament_<name>_N`).
///
/// # Errors
/// A bundle the ligament law refuses, or a repeated name.
pub fn joint_model(
    contact: &ContactModel<AnyLaw>,
    bundles: &[Bundle],
    slope: &SlopeTransform,
) -> Result<JointModel<AnyLaw>, Error> {
    let mut model = JointModel::new(contact.clone());
    for b in bundles {
        model = model
            .with_ligament(b.name.clone(), ligament(b, slope)?)
            .map_err(|e| Error::Input(e.to_string()))?;
    }
    Ok(model)
}

/// The scenario of every frame: FE prescribed; AA, IE, ML, AP and SI under the frame's loads
/// (the "other five DOFs load-controlled"; unlike the LDCS paper's LC, ML is loaded too,
/// with the measured ML force, since the ligaments give it a stiffness).
pub fn scenario(_frame: usize, t: &FrameTargets) -> Result<Scenario, ScenarioError> {
    let w = Control::Load(t.loads);
    Ok(Scenario::new([
        Control::Displacement(t.coordinates.fe),
        w,
        w,
        w,
        w,
        w,
    ]))
}

pub use crate::study::solver_options;

const LOADS: [CanonicalChannel; 6] = [
    CanonicalChannel::ForceMl,
    CanonicalChannel::ForceAp,
    CanonicalChannel::ForceSi,
    CanonicalChannel::MomentFe,
    CanonicalChannel::MomentAa,
    CanonicalChannel::MomentIe,
];

/// `trial` (measured on the baseline component) as the model at `slope` receives it: loads
/// rotated into the component frame ([`SlopeTransform::load_in_component`]) and flexion
/// shifted ([`SlopeTransform::component_flexion`]); the other kinematic channels unchanged (they
/// are not used: the five DOFs are load-controlled and the solve starts from the nominal pose).
/// The loads are read and written through the driver's one mapping of trials to targets
/// ([`frame_targets`], [`arthro::scenarios::FrameTargets::to_canonical`]).
///
/// # Errors
/// A missing or non-finite canonical channel.
pub fn trial_at_slope(trial: &Trial, slope: &SlopeTransform) -> Result<Trial, Error> {
    let targets = frame_targets(trial).map_err(|e| Error::Input(e.to_string()))?;
    let mut out = trial.clone();
    let rotated: Vec<[f64; 12]> = targets
        .iter()
        .map(|t| {
            FrameTargets {
                loads: slope.load_in_component(&t.loads),
                ..*t
            }
            .to_canonical()
        })
        .collect();
    for (i, c) in LOADS.iter().enumerate() {
        if let Some(x) = out.values_mut(c.name()) {
            for (o, v) in x.iter_mut().zip(&rotated) {
                *o = v[6 + i];
            }
        }
    }
    if let Some(x) = out.values_mut(CanonicalChannel::Fe.name()) {
        for o in x.iter_mut() {
            *o = slope.component_flexion(o.to_radians()).to_degrees();
        }
    }
    Ok(out)
}

/// Where the first frame's solve starts: the implant's nominal pose (condyles touching the
/// dish bottoms) at the frame's component flexion.
pub fn start(nominal: JointCoordinates, fe_rad: f64) -> JointCoordinates {
    JointCoordinates {
        fe: fe_rad,
        ..nominal
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::implant::{ElementSizes, ImplantSource, load};
    use crate::tibial_slope::ligaments::bundles;
    use arthro::contact::nalgebra::Vector3;
    use arthro::geometry::implant::ImplantPreset;
    use arthro::scenarios::Wrench;
    use arthro::scenarios::{FrameStatus, solve_frame};

    /// The early check of the issue: one walking-like frame (20 deg flexion, 2000 N axial,
    /// shear and moments of walking's magnitude) converges with the 34 bundles plus contact on
    /// the coarse mesh at both ends of the sweep.
    #[test]
    fn a_single_frame_converges_with_ligaments_and_contact_at_both_ends_of_the_sweep() {
        let implant = load(&ImplantSource::UltraCongruent, ElementSizes::COARSE).unwrap();
        let params = ImplantPreset::UltraCongruent.params();
        let b = bundles(&params, &SlopeTransform::k5r(7.0)).unwrap();
        let measured = Wrench::new(
            Vector3::new(-10.0, -150.0, -2000.0),
            Vector3::new(2e3, 8e3, 6e3),
        );
        for s in [-5.0, 7.0, 19.0] {
            let t = SlopeTransform::k5r(s);
            let model = joint_model(&implant.model, &b, &t).unwrap();
            let mut forces = model.force_model();
            let fe = t.component_flexion(20f64.to_radians());
            let nominal = JointCoordinates {
                si: params.femur.distal_radius_mm,
                ..JointCoordinates::default()
            };
            let q0 = start(nominal, fe);
            let targets = FrameTargets {
                loads: t.load_in_component(&measured),
                coordinates: q0,
            };
            let sc = scenario(0, &targets).unwrap();
            let sol = solve_frame(&mut forces, &sc, &q0, &solver_options()).unwrap();
            assert_eq!(sol.status, FrameStatus::Converged, "slope {s}: {sol:?}");
            assert!((sol.coordinates.fe - fe).abs() < 1e-12);
        }
    }
}
