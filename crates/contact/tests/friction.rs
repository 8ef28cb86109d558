//! Regularised Coulomb friction against closed forms: a flat punch pushed sideways, the sign of
//! the work of friction, the wrench derivative against finite differences, and mu = 0 leaving
//! the frictionless pass bit for bit.

mod common;

use arthro_contact::{ContactModel, Friction, PressureLaw};
use arthro_geometry::primitives::plane_patch;
use arthro_geometry::{Dof, JointCoordinates, PlanePatch, TriMesh};
use common::*;
use nalgebra::{Point3, Vector3, Vector6};
use proptest::prelude::*;

/// A flat punch: a square femoral face of half-side `half` (mm) at the femoral origin, facing
/// down (outward normal -z).
fn punch(half: f64, size: f64) -> TriMesh {
    plane_patch(
        &PlanePatch {
            centre: Point3::origin(),
            normal: -Vector3::z(),
            half_extents: [half, half],
        },
        size,
    )
    .unwrap()
}

/// The result at `q` with the friction reference at `reference` (a fresh cache).
fn at<L: PressureLaw>(
    model: &ContactModel<L>,
    reference: Option<&JointCoordinates>,
    q: &JointCoordinates,
) -> arthro_contact::ContactResult {
    let mut cache = model.new_cache();
    if let Some(r) = reference {
        model.reset_friction(&r.to_pose(), &mut cache).unwrap();
    }
    model.evaluate(&q.to_pose(), &mut cache).unwrap()
}

#[test]
fn a_flat_punch_pushed_sideways_sticks_then_slides_at_mu_n() {
    // Punch 8 x 8 mm on a 14 x 14 mm layer, both meshed at 0.5 mm on aligned grids, so the
    // elements under the punch cover exactly its 64 mm^2; 0.1 mm deep on an 8 mm layer.
    // Closed forms (linear law, uniform depth d): p = K d / h, N = p * 64 mm^2; every element
    // slips by the push delta, so F_t = mu N min(delta / s_e, 1) along the push.
    let (d, h, mu) = (0.1, 8.0, 0.04);
    let n_closed = k() * d / h * 64.0;
    let q0 = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, -d);
    for slip_e in [0.002, 0.005, 0.02] {
        let model = linear_model(&flat_insert(7.0, 0.5), &punch(4.0, 0.5), h)
            .with_friction(Friction::new(mu, slip_e).unwrap());
        let mut previous_force = 0.0;
        for delta in [0.0005, 0.001, 0.0019, 0.004, 0.01, 0.05, 0.1] {
            let mut q = q0;
            q.ml = delta;
            let r = at(&model, Some(&q0), &q);
            let n = r.total.axial_force();
            assert!(
                (n - n_closed).abs() < 1e-9 * n_closed,
                "N {n} vs {n_closed}"
            );
            let expected = mu * n_closed * (delta / slip_e).min(1.0);
            let f = r.friction.force;
            assert!(
                (f.x - expected).abs() < 1e-9 * expected,
                "s_e {slip_e}, delta {delta}: F_t {} vs closed form {expected}",
                f.x
            );
            assert!(f.y.abs() < 1e-12 * expected && f.z.abs() < 1e-12 * expected);
            // Rising (or saturated), never above mu N.
            assert!(f.x >= previous_force - 1e-12 && f.x <= mu * n_closed * (1.0 + 1e-12));
            previous_force = f.x;
            // The friction force adds to the wrench; the normal quantities are untouched.
            let frictionless = at(
                &linear_model(&flat_insert(7.0, 0.5), &punch(4.0, 0.5), h),
                None,
                &q,
            );
            assert_eq!(r.wrench.force.x, frictionless.wrench.force.x + f.x);
            assert_eq!(r.total, frictionless.total);
            assert_eq!(r.energy, frictionless.energy);
        }
    }
    // In stick, the tangential stiffness is mu N / s_e: the smaller the elastic slip (the
    // stiffer the regularisation), the larger the force at the same push.
    let force = |slip_e: f64| {
        let model = linear_model(&flat_insert(7.0, 0.5), &punch(4.0, 0.5), h)
            .with_friction(Friction::new(mu, slip_e).unwrap());
        let mut q = q0;
        q.ml = 0.001;
        at(&model, Some(&q0), &q).friction.force.x
    };
    assert!(force(0.002) > force(0.005) && force(0.005) > force(0.02));
}

#[test]
fn the_committed_state_holds_a_stuck_femur_and_unloads_a_sliding_one_elastically() {
    // The flat punch of the test above (N = K d / h * 64 mm^2, every element slips alike).
    let (d, h, mu, slip_e) = (0.1, 8.0, 0.04, 0.005);
    let n = k() * d / h * 64.0;
    let model = linear_model(&flat_insert(7.0, 0.5), &punch(4.0, 0.5), h)
        .with_friction(Friction::new(mu, slip_e).unwrap());
    let q0 = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, -d);
    let mut cache = model.new_cache();
    // The first commit, without a state, starts it at q0.
    model.commit_friction(&q0.to_pose(), &mut cache).unwrap();
    assert!(cache.has_friction_state());
    let force = |cache: &mut arthro_contact::ContactCache, ml: f64| {
        let mut q = q0;
        q.ml = ml;
        model
            .evaluate(&q.to_pose(), cache)
            .unwrap()
            .friction
            .force
            .x
    };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * b.abs().max(1e-9 * n);
    // Stick: pushed 2 micrometres and committed, the punch held there keeps 0.4 mu N (no
    // creep: the stored elastic slip stays).
    let mut q = q0;
    q.ml = 0.002;
    model.commit_friction(&q.to_pose(), &mut cache).unwrap();
    assert!(close(force(&mut cache, 0.002), mu * n * 0.4));
    // Slide: pushed to 0.1 mm and committed, the anchor trails by s_e: mu N held there, and
    // moving back by 2 micrometres unloads elastically to (s_e - 0.002) / s_e of it.
    let mut q = q0;
    q.ml = 0.1;
    model.commit_friction(&q.to_pose(), &mut cache).unwrap();
    assert!(close(force(&mut cache, 0.1), mu * n));
    assert!(close(force(&mut cache, 0.098), mu * n * 0.6));
    // Back beyond the elastic slip, the force reverses to the Coulomb bound.
    assert!(close(force(&mut cache, 0.09), -mu * n));
    // clear_friction forgets the state: no slip history, no friction.
    cache.clear_friction();
    assert_eq!(force(&mut cache, 0.1), 0.0);
}

#[test]
fn without_friction_or_without_a_reference_the_pass_is_the_frictionless_one() {
    let base = linear_model(&flat_insert(7.0, 0.5), &sphere_femur(30.0, 9.0, 0.25), 8.0);
    let q0 = JointCoordinates::from_degrees_mm(3.0, 1.5, -4.0, 0.7, -0.4, -0.35);
    let mut q = q0;
    q.ap += 0.2;
    q.ie += 0.01;
    let reference = at(&base, None, &q);
    // mu = 0 with a reference, and mu > 0 without one: bit-identical results.
    let zero = base.clone().with_friction(Friction::coulomb(0.0).unwrap());
    assert_eq!(at(&zero, Some(&q0), &q), reference);
    let (r0, d0) = base
        .evaluate_with_derivative(&q, &mut base.new_cache())
        .unwrap();
    let mut cache = zero.new_cache();
    zero.reset_friction(&q0.to_pose(), &mut cache).unwrap();
    let (r1, d1) = zero.evaluate_with_derivative(&q, &mut cache).unwrap();
    assert_eq!((r0, d0), (r1, d1));
    let with = base.clone().with_friction(Friction::coulomb(0.04).unwrap());
    assert_eq!(at(&with, None, &q), reference);
    // And with both, the wrench differs by the friction part only.
    let r = at(&with, Some(&q0), &q);
    assert!(r.friction.force.norm() > 0.0);
    assert_eq!(r.total, reference.total);
}

fn wrench_vector(r: &arthro_contact::ContactResult) -> Vector6<f64> {
    let (f, m) = (r.wrench.force, r.wrench.moment);
    Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}

/// Every column of the wrench derivative at `q` (friction reference `q0`) against central
/// differences with the same reference.
fn check_derivative<L: PressureLaw>(
    model: &ContactModel<L>,
    q0: JointCoordinates,
    q: JointCoordinates,
) {
    let mut cache = model.new_cache();
    model.reset_friction(&q0.to_pose(), &mut cache).unwrap();
    let (r, d) = model.evaluate_with_derivative(&q, &mut cache).unwrap();
    assert!(r.friction.force.norm() > 0.0);
    for dof in Dof::ALL {
        let i = dof.index();
        // As in tests/derivative.rs: step 1e-6, tolerance 1e-6 of the column norm.
        let step = 1e-6;
        let mut qp = q;
        qp.set(dof, q.get(dof) + step);
        let mut qm = q;
        qm.set(dof, q.get(dof) - step);
        let fd = (wrench_vector(&at(model, Some(&q0), &qp))
            - wrench_vector(&at(model, Some(&q0), &qm)))
            / (2.0 * step);
        let an = d.wrench.column(i).into_owned();
        let scale = an.norm().max(fd.norm());
        assert!(
            (fd - an).norm() < 1e-6 * scale,
            "{}: analytic {an:?} vs fd {fd:?}",
            dof.name()
        );
    }
}

#[test]
fn friction_derivative_matches_finite_differences_sliding_and_sticking() {
    let model = linear_model(&flat_insert(7.0, 0.5), &sphere_femur(30.0, 9.0, 0.25), 8.0)
        .with_friction(Friction::new(0.3, 0.005).unwrap());
    let q = JointCoordinates::from_degrees_mm(3.0, 1.5, -4.0, 0.7, -0.4, -0.35);
    // Sliding: the femur moved 0.1 mm and 0.3 deg since the reference (slips 0.05-0.15 mm).
    let mut q0 = q;
    q0.ml -= 0.08;
    q0.ap += 0.06;
    q0.ie -= 0.3f64.to_radians();
    check_derivative(&model, q0, q);
    // Sticking: 1 micrometre (every slip below the 5 micrometre elastic slip).
    let mut q0 = q;
    q0.ap += 0.001;
    check_derivative(&model, q0, q);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Over any translation step, the friction force on the tibial component points along the
    /// femur's displacement: the work the femur does against friction, `F_f . dp`, is never
    /// negative, and equals the reported dissipation `sum f . s` (every slip is `dp` projected
    /// on the flat insert). Over a step with rotation the dissipation stays non-negative.
    #[test]
    fn the_work_of_friction_is_never_negative(
        depth in 0.05f64..0.3,
        fe in -5.0f64..5.0, aa in -3.0f64..3.0, ie in -5.0f64..5.0,
        dml in -0.3f64..0.3, dap in -0.3f64..0.3, dsi in -0.03f64..0.03,
        dfe in -1.0f64..1.0, die in -1.0f64..1.0,
        mu in 0.01f64..0.5, slip_e in 0.001f64..0.1,
    ) {
        let model = linear_model(&flat_insert(7.0, 0.5), &sphere_femur(30.0, 9.0, 0.5), 8.0)
            .with_friction(Friction::new(mu, slip_e).unwrap());
        let q0 = JointCoordinates::from_degrees_mm(fe, aa, ie, 0.0, 0.0, -depth);
        let mut q = q0;
        q.ml += dml;
        q.ap += dap;
        q.si += dsi;
        let r = at(&model, Some(&q0), &q);
        let dp = q.to_pose().translation.vector - q0.to_pose().translation.vector;
        let work = r.friction.force.dot(&dp);
        prop_assert!(work >= 0.0, "work {work}");
        prop_assert!(r.friction_dissipation >= 0.0);
        prop_assert!((work - r.friction_dissipation).abs() <= 1e-9 * work.abs().max(1e-9));
        q.fe += dfe.to_radians();
        q.ie += die.to_radians();
        let r = at(&model, Some(&q0), &q);
        prop_assert!(r.friction_dissipation >= 0.0);
    }
}

#[test]
fn friction_parameters_are_checked() {
    for (mu, slip) in [
        (-0.01, 0.005),
        (2.5, 0.005),
        (f64::NAN, 0.005),
        (0.1, 0.0),
        (0.1, 2.0),
        (0.1, f64::NAN),
    ] {
        let e = Friction::new(mu, slip).unwrap_err();
        assert!(
            e.to_string().contains("friction coefficient")
                || e.to_string().contains("elastic slip"),
            "{e}"
        );
    }
}
