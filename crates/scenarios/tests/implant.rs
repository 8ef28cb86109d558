//! The solver on the parametric ultra-congruent implant (arthro-geometry) with the Fregly 2008
//! pressure law (arthro-contact): the lc -> dc -> lc round trips of issue 5.

use arthro_contact::{ContactModel, FreglyLaw};
use arthro_geometry::implant::{Implant, ImplantPreset};
use arthro_geometry::{Dof, JointCoordinates};
use arthro_scenarios::{
    ContactJointModel, FrameSolution, FrameStatus, FrameTargets, Scenario, SolverOptions, Wrench,
    solve_frame,
};

fn implant_model() -> (ContactModel<FreglyLaw>, JointCoordinates) {
    let implant = Implant::preset(ImplantPreset::UltraCongruent).unwrap();
    let model = ContactModel::from_implant(&implant, FreglyLaw::default()).unwrap();
    (model, implant.nominal_coordinates())
}

fn assert_converged(sol: &FrameSolution, opts: &SolverOptions, what: &str) {
    assert_eq!(sol.status, FrameStatus::Converged, "{what}: {sol:?}");
    for dof in Dof::ALL {
        assert!(
            sol.residual[dof.index()].abs() <= opts.tolerance(dof),
            "{what} {dof:?}: {}",
            sol.residual[dof.index()]
        );
    }
}

#[test]
fn lc_dc_round_trips_on_the_ultra_congruent_implant() {
    let (model, nominal) = implant_model();
    let mut cm = ContactJointModel::new(&model);
    let opts = SolverOptions::default();
    // A stance-like frame: 1500 N axial, 40 N posterior, 5 N lateral, 2 N*m adduction and
    // -1 N*m IE moment, 15 deg flexion.
    let loads = Wrench::from_newton_and_newton_metres([5.0, -40.0, -1500.0], [0.0, 2.0, -1.0]);
    let mut start = nominal;
    start.fe = 15f64.to_radians();
    start.si += 0.2;
    let frame = FrameTargets {
        loads,
        coordinates: start,
    };

    // lc: loads in, kinematics out.
    let lc = solve_frame(&mut cm, &Scenario::lc(&frame), &start, &opts).unwrap();
    assert_converged(&lc, &opts, "lc");

    // dc with lc's AP and IE: the same pose, and the AP / IE loads come back as reactions.
    let replay = FrameTargets {
        loads,
        coordinates: lc.coordinates,
    };
    let dc = solve_frame(&mut cm, &Scenario::dc(&replay), &start, &opts).unwrap();
    assert_converged(&dc, &opts, "dc");
    let (a, b) = (lc.coordinates.to_array(), dc.coordinates.to_array());
    // Both solve SI, AA, ML from the same equations at the same AP, IE; the solutions differ by
    // residual tolerance over stiffness (>= 1e3 N/mm, 1e5 N*mm/rad for this conforming
    // implant under 1500 N): below 1e-6 mm or rad; 1e-5 leaves room for a contact element
    // switching between the two paths.
    for i in 0..6 {
        assert!(
            (a[i] - b[i]).abs() < 1e-5,
            "{:?}: {} vs {}",
            Dof::ALL[i],
            a[i],
            b[i]
        );
    }
    let applied = loads.generalized_force(&dc.coordinates.jacobian());
    for dof in [Dof::Ap, Dof::Ie] {
        let i = dof.index();
        // Reaction = -Q_contact; lc had Q_contact + applied = r with |r| <= tol. The coordinate
        // difference above times the stiffness adds at most ~1e-2 N: 10x the tolerance.
        assert!(
            (dc.reaction[i] - applied[i]).abs() < 10.0 * opts.tolerance(dof),
            "{dof:?}: reaction {} vs applied {}",
            dc.reaction[i],
            applied[i]
        );
    }

    // Reverse: the contact wrench of the dc pose as the loads of an lc frame gives the dc
    // kinematics back (started from the nominal pose, not from the answer).
    let res = cm.contact_at(&dc.coordinates).unwrap();
    let reverse = FrameTargets {
        loads: Wrench::new(res.wrench.force, res.wrench.moment),
        coordinates: dc.coordinates,
    };
    let lc2 = solve_frame(&mut cm, &Scenario::lc(&reverse), &start, &opts).unwrap();
    assert_converged(&lc2, &opts, "reverse lc");
    let c = lc2.coordinates.to_array();
    for i in 0..6 {
        // As above; the AP and IE stiffnesses of the dishes (~5e3 N/mm) bound these too.
        assert!(
            (c[i] - b[i]).abs() < 1e-5,
            "{:?}: {} vs {}",
            Dof::ALL[i],
            c[i],
            b[i]
        );
    }
    println!(
        "lc {} it, dc {} it, reverse lc {} it; q_lc {:?}",
        lc.iterations, dc.iterations, lc2.iterations, lc.coordinates
    );
}

#[test]
fn ldcs_with_consistent_loads_and_kinematics_keeps_ap_ie_inside_the_bound() {
    let (model, nominal) = implant_model();
    let mut cm = ContactJointModel::new(&model);
    let opts = SolverOptions::default();
    // Consistent targets: a pose (found by dc) and the contact wrench at that pose.
    let mut target = nominal;
    target.fe = 30f64.to_radians();
    target.ap = -0.5;
    target.ie = 2f64.to_radians();
    let axial = Wrench::from_newton_and_newton_metres([0.0, 0.0, -1200.0], [0.0, 1.0, 0.0]);
    let dc = solve_frame(
        &mut cm,
        &Scenario::dc(&FrameTargets {
            loads: axial,
            coordinates: target,
        }),
        &target,
        &opts,
    )
    .unwrap();
    assert_converged(&dc, &opts, "dc");
    let res = cm.contact_at(&dc.coordinates).unwrap();
    let frame = FrameTargets {
        loads: Wrench::new(res.wrench.force, res.wrench.moment),
        coordinates: dc.coordinates,
    };
    let mut start = nominal;
    start.fe = target.fe;
    start.si += 0.2;
    let ldcs = solve_frame(&mut cm, &Scenario::ldcs(&frame), &start, &opts).unwrap();
    assert_converged(&ldcs, &opts, "ldcs");
    let dev_ap = ldcs.coordinates.ap - frame.coordinates.ap;
    let dev_ie = (ldcs.coordinates.ie - frame.coordinates.ie).to_degrees();
    // Inside the +-1 mm / +-1 deg bounds by far: the consistent pose is the equilibrium with zero
    // spring deviation, up to tolerance over the dishes' AP / IE stiffness (< 1e-5 mm, deg).
    assert!(
        dev_ap.abs() < 1e-3 && dev_ie.abs() < 1e-3,
        "{dev_ap} mm, {dev_ie} deg"
    );
    // Spring loads 280 N (1e-3)^8 and 10 N*m (1e-3)^8: zero for any purpose; assert < 1e-6.
    assert!(ldcs.spring_load[Dof::Ap.index()].abs() < 1e-6);
    assert!(ldcs.spring_load[Dof::Ie.index()].abs() < 1e-6);
}

#[test]
fn frames_without_contact_are_reported() {
    let (model, nominal) = implant_model();
    let mut cm = ContactJointModel::new(&model);
    let opts = SolverOptions::default();
    // Compressive load with the femur prescribed 60 mm anterior of the insert: nothing can
    // carry the load.
    let mut off = nominal;
    off.ap = 60.0;
    let frame = FrameTargets {
        loads: Wrench::from_newton_and_newton_metres([0.0, 0.0, -1000.0], [0.0; 3]),
        coordinates: off,
    };
    let sol = solve_frame(&mut cm, &Scenario::dc(&frame), &off, &opts).unwrap();
    assert_eq!(sol.status, FrameStatus::NoContact, "{sol:?}");
    assert!(sol.require_converged(&opts).is_err());
    // All six prescribed 2 mm above contact (Fregly analysis 1 with a lift-off): no unknowns,
    // nothing to converge, but no contact either.
    let mut lifted = nominal;
    lifted.si += 2.0;
    let frame = FrameTargets {
        loads: Wrench::default(),
        coordinates: lifted,
    };
    let sol = solve_frame(
        &mut cm,
        &Scenario::fregly_displacement(&frame),
        &lifted,
        &opts,
    )
    .unwrap();
    assert_eq!(sol.status, FrameStatus::NoContact);
}
