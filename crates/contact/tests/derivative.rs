//! The analytic wrench and energy derivatives against central finite differences.

mod common;

use arthro_contact::{
    ContactModel, FemoralSurface, FreglyLaw, InsertLayer, PressureLaw, Thickness,
};
use arthro_geometry::{Dof, JointCoordinates};
use common::*;
use nalgebra::Vector6;

fn wrench<L: PressureLaw>(model: &ContactModel<L>, q: &JointCoordinates) -> (Vector6<f64>, f64) {
    let r = model
        .evaluate(&q.to_pose(), &mut model.new_cache())
        .unwrap();
    (
        Vector6::new(
            r.wrench.force.x,
            r.wrench.force.y,
            r.wrench.force.z,
            r.wrench.moment.x,
            r.wrench.moment.y,
            r.wrench.moment.z,
        ),
        r.energy,
    )
}

/// Checks every column of the wrench Jacobian and the energy gradient at `q`.
fn check<L: PressureLaw>(model: &ContactModel<L>, q: JointCoordinates) {
    let (_, d) = model
        .evaluate_with_derivative(&q, &mut model.new_cache())
        .unwrap();
    for dof in Dof::ALL {
        let i = dof.index();
        // Step 1e-6 (mm or rad): truncation ~ step^2 |d3W| is ~1e-12 relative; rounding of a
        // depth (w - toi with w = 3 mm) is ~1e-15 mm, i.e. ~1e-9 of the step per element and
        // less in the sums. An element entering contact or a ray crossing a femoral edge inside
        // the step would add up to one element's share of the column (~1/2000 here); the step
        // makes that unlikely, and the tolerance 1e-6 of the column norm would catch it.
        let step = 1e-6;
        let mut qp = q;
        qp.set(dof, q.get(dof) + step);
        let mut qm = q;
        qm.set(dof, q.get(dof) - step);
        let (wp, ep) = wrench(model, &qp);
        let (wm, em) = wrench(model, &qm);
        let fd = (wp - wm) / (2.0 * step);
        let an = d.wrench.column(i).into_owned();
        let scale = an.norm().max(fd.norm());
        assert!(scale > 0.0, "{}: zero column", dof.name());
        assert!(
            (fd - an).norm() < 1e-6 * scale,
            "{}: analytic {an:?} vs fd {fd:?}",
            dof.name()
        );
        let fde = (ep - em) / (2.0 * step);
        let ge = d.energy_gradient[i];
        assert!(
            (fde - ge).abs() < 1e-6 * fde.abs().max(ge.abs()),
            "{}: energy gradient {ge} vs fd {fde}",
            dof.name()
        );
    }
}

/// A generic pose: every DOF non-zero so every Jacobian term is exercised; the sphere centre
/// sits away from the femoral origin so rotations translate it.
fn generic_pose() -> JointCoordinates {
    JointCoordinates::from_degrees_mm(3.0, 1.5, -4.0, 0.7, -0.4, -0.35)
}

#[test]
fn wrench_derivative_matches_finite_differences_linear_law() {
    let model = linear_model(&flat_insert(7.0, 0.5), &sphere_femur(30.0, 9.0, 0.25), 8.0);
    check(&model, generic_pose());
}

#[test]
fn wrench_derivative_matches_finite_differences_fregly_law_in_dish() {
    let dish = arthro_geometry::primitives::sphere_cap(
        &arthro_geometry::SphereCap {
            centre: nalgebra::Point3::new(0.0, 0.0, 36.0),
            radius: 36.0,
            pole: -nalgebra::Vector3::z(),
            size: arthro_geometry::CapSize::PlanarRadius(14.0),
        },
        0.5,
        arthro_geometry::Facing::Inward,
    )
    .unwrap();
    let model = ContactModel::new(
        InsertLayer::new(&dish, Thickness::Uniform(6.0)).unwrap(),
        FemoralSurface::new(&sphere_femur(30.0, 12.0, 0.25)).unwrap(),
        FreglyLaw::default(),
    );
    check(&model, generic_pose());
}

/// The twist derivative (femur twist about the tibial origin) against central differences of
/// the wrench under poses `exp(+-h xi) * pose` for each unit twist, and chained with the joint
/// Jacobian (`omega_i`, `v_i - omega_i x p` about the tibial origin) against the coordinate
/// derivative: both routes are exact, so they agree to rounding.
#[test]
fn twist_derivative_matches_finite_differences_and_the_coordinate_derivative() {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    let model = linear_model(&flat_insert(7.0, 0.5), &sphere_femur(30.0, 9.0, 0.25), 8.0);
    let q = generic_pose();
    let pose = q.to_pose();
    let (_, d) = model
        .evaluate_with_twist_derivative(&pose, &mut model.new_cache())
        .unwrap();
    let (_, dq) = model
        .evaluate_with_derivative(&q, &mut model.new_cache())
        .unwrap();
    let wrench_at = |p: &Isometry3<f64>| {
        let r = model.evaluate(p, &mut model.new_cache()).unwrap();
        Vector6::new(
            r.wrench.force.x,
            r.wrench.force.y,
            r.wrench.force.z,
            r.wrench.moment.x,
            r.wrench.moment.y,
            r.wrench.moment.z,
        )
    };
    // A point x moves to R(h w) x + h v + O(h^2): the twist's first-order motion about the
    // tibial origin (the rotation applied after the pose, in the tibial frame).
    let moved = |k: usize, h: f64| {
        let (w, v) = if k < 3 {
            (Vector3::ith(k, h), Vector3::zeros())
        } else {
            (Vector3::zeros(), Vector3::ith(k - 3, h))
        };
        Isometry3::from_parts(Translation3::from(v), UnitQuaternion::from_scaled_axis(w)) * pose
    };
    let scale = d.wrench.norm();
    for k in 0..6 {
        // Step and tolerance as in `check` above.
        let step = 1e-6;
        let fd = (wrench_at(&moved(k, step)) - wrench_at(&moved(k, -step))) / (2.0 * step);
        let an = d.wrench.column(k).into_owned();
        assert!(
            (fd - an).norm() < 1e-6 * scale,
            "twist column {k}: analytic {an:?} vs fd {fd:?}"
        );
    }
    let jac = q.jacobian();
    for dof in Dof::ALL {
        let i = dof.index();
        let w = jac.angular[i];
        let v = jac.linear[i] - w.cross(&jac.origin);
        let tw = Vector6::new(w.x, w.y, w.z, v.x, v.y, v.z);
        let chained = d.wrench * tw;
        let scale = scale * tw.norm();
        let direct = dq.wrench.column(i).into_owned();
        assert!(
            (chained - direct).norm() < 1e-12 * scale,
            "{}: chained {chained:?} vs coordinate derivative {direct:?}",
            dof.name()
        );
        // Rounding of six-term sums of O(|grad| |tw|) products (|tw| up to ~40 mm here).
        let ge = d.energy_gradient.dot(&tw);
        let bound = 1e-12 * d.energy_gradient.norm() * tw.norm();
        assert!((ge - dq.energy_gradient[i]).abs() < bound, "{}", dof.name());
    }
}
