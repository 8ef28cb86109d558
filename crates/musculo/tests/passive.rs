//! The passive-flexion tool and the ligament recalibration on lenhart2015.
//!
//! - The 0-90 deg sweep in 1 deg steps converges at every angle.
//! - Directions of motion against OpenSim-JAM's own `ForsimTool` passive-flexion result for the
//!   same model (`clnsmith/opensim-jam`, commit 413ea0d5b83c62da1314d267b463ff3a2b414909,
//!   `opensim-jam-release/examples/passive_flexion/results/forsim/passive_flexion_states.sto`,
//!   rows 0.5 s (0 deg, settled) and 2.5 s (90 deg)): `pf_flex_r` 0.1636 -> 1.2579 rad,
//!   `knee_add_r` -0.00277 -> 0.06168 rad, `knee_ty_r` 0.00041 -> -0.00775 m, `pf_tx_r`
//!   0.05310 -> 0.01165 m. That simulation is dynamic with Millard muscles at 2 % control and
//!   the pelvis tilted 90 deg; only the directions are compared.
//! - A settled pose's secondary generalized forces recomputed here, not by the solver's residual
//!   code: gravity by central differences of the bodies' mass centres, the contact wrench by
//!   virtual work with central differences of both bodies' motion, ligaments from the
//!   Blankevoort 1991 law written out here and muscles, each times the path module's moment
//!   arm. (Central differences of the path lengths instead of the moment arms differ by up to
//!   0.025 N m on `knee_add_r` at 0 deg: OpenSim's wraps of `pCAP2-4`, `gasmed_r`, `grac_r`
//!   are not shortest paths, and OpenSim's moment arm, which arthro follows, is not `-dL/dq`
//!   there.)
//! - After recalibration every bundle's strain at the settled full-extension pose, recomputed
//!   from its path length and the slack length written into the model, equals the 2 % target
//!   within the stated tolerance.

mod common;

use arthro_musculo::contact::ArticularContactModel;
use arthro_musculo::passive::{
    PassiveFlexion, PassiveFlexionOptions, PassiveFrame, RecalibrationOptions, apply_slack_lengths,
};
use arthro_musculo::path::{evaluate, length_and_moment_arms};
use arthro_musculo::{Kinematics, Model, OpenSimWrapping, read_model};
use nalgebra::{Point3, UnitQuaternion, Vector3};

fn lenhart() -> Option<Model> {
    common::lenhart_osim().map(|p| read_model(p).unwrap())
}

fn coordinate(model: &Model, f: &PassiveFrame, name: &str) -> f64 {
    f.q[model.coordinate_index(name).unwrap()]
}

/// Blankevoort 1991 spring force (N) at strain `e` (OpenSim-JAM's `Blankevoort1991Ligament`).
fn blankevoort(k: f64, et: f64, e: f64) -> f64 {
    if e <= 0.0 {
        0.0
    } else if e < et {
        0.5 * k * e * e / et
    } else {
        k * (e - 0.5 * et)
    }
}

/// The model's generalized forces on coordinate `c` at `q` by virtual work: gravity, ligaments,
/// springs, muscles at `activation` of their maximum isometric force, and the contacts, each
/// from central differences (step `h`) of positions, orientations and path lengths.
fn virtual_work(model: &Model, q: &[f64], c: usize, activation: f64, h: f64) -> f64 {
    let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
    qp[c] += h;
    qm[c] -= h;
    let k0 = Kinematics::new(model, q).unwrap();
    let kp = Kinematics::new(model, &qp).unwrap();
    let km = Kinematics::new(model, &qm).unwrap();
    let mut work = 0.0;
    // Gravity: m g . d(com)/dq.
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        let com = |k: &Kinematics| k.body_pose(b) * Point3::from(body.mass_center);
        work += body.mass * model.gravity.dot(&((com(&kp) - com(&km)) / (2.0 * h)));
    }
    // Ligaments and muscles: the tension times OpenSim's moment arm (the path module's: the
    // tangent points of a wrap held on the wrap body; OpenSim's wraps are not shortest paths,
    // so this is not -dL/dq there, see `path.rs`).
    let arm = |path: usize| length_and_moment_arms(&k0, &model.paths[path], &[c], &OpenSimWrapping);
    for lig in model.ligaments.iter().filter(|l| l.applies_force) {
        let (eval, r) = arm(lig.path);
        let e = (eval.length - lig.slack_length) / lig.slack_length;
        work += blankevoort(lig.linear_stiffness, lig.transition_strain, e) * r[0];
    }
    for m in model.muscles.iter().filter(|m| m.applies_force) {
        work += activation * m.max_isometric_force * arm(m.path).1[0];
    }
    for s in model.springs.iter().filter(|s| s.coordinate == c) {
        work -= s.stiffness * (q[c] - s.rest_length);
    }
    // Contacts: the wrench on the casting body at `point`, its opposite on the target body,
    // times the velocity of the material point at `point` and the angular velocity of each.
    for contact in model.contacts.iter().filter(|p| p.applies_force) {
        let pair = ArticularContactModel::from_model(model, &contact.name).unwrap();
        let f = pair.evaluate(&k0, &mut pair.new_cache()).unwrap();
        let body_of = |mesh: usize| model.frames[model.contact_meshes[mesh].frame].body;
        let p = Point3::from(f.point);
        let twist = |b: usize| {
            let local = k0.body_pose(b).inverse() * p;
            let v = (kp.body_pose(b) * local - km.body_pose(b) * local) / (2.0 * h);
            let dr: UnitQuaternion<f64> =
                kp.body_pose(b).rotation * km.body_pose(b).rotation.inverse();
            let w: Vector3<f64> = dr.scaled_axis() / (2.0 * h);
            (v, w)
        };
        let (vc, wc) = twist(body_of(contact.casting_mesh));
        let (vt, wt) = twist(body_of(contact.target_mesh));
        work += f.force.dot(&(vc - vt)) + f.moment.dot(&(wc - wt));
    }
    work
}

#[test]
fn sweep_converges_at_every_angle_and_moves_as_opensim_jam() {
    let Some(model) = lenhart() else { return };
    let options = PassiveFlexionOptions {
        held: vec![("pelvis_tilt".into(), std::f64::consts::FRAC_PI_2)],
        ..PassiveFlexionOptions::default()
    };
    let mut tool = PassiveFlexion::new(&model, options).unwrap();
    assert_eq!(tool.angles().len(), 91);
    let frames = tool.run(|_, _, _| {}).unwrap();
    for f in &frames {
        assert!(
            f.converged && f.residual_max <= 1e-3,
            "{:.0} deg: converged {} after {} iterations, residual {:.2e}",
            f.flexion.to_degrees(),
            f.converged,
            f.iterations,
            f.residual_max
        );
    }
    let (first, last) = (&frames[0], &frames[90]);
    let change = |name: &str| coordinate(&model, last, name) - coordinate(&model, first, name);
    // OpenSim-JAM's directions (module documentation): the patella flexes, the tibia adducts
    // and moves distally, the patella moves posteriorly in the femoral frame.
    assert!(change("pf_flex_r") > 0.0, "{}", change("pf_flex_r"));
    assert!(change("knee_add_r") > 0.0, "{}", change("knee_add_r"));
    assert!(change("knee_ty_r") < 0.0, "{}", change("knee_ty_r"));
    assert!(change("pf_tx_r") < 0.0, "{}", change("pf_tx_r"));
    // Both contacts carry load through the range.
    for f in &frames {
        for c in &f.contacts {
            assert!(c.force.norm() > 0.0 && c.area > 0.0, "{}", c.name);
        }
    }
    println!(
        "pf_flex_r {:.2} -> {:.2} deg ({:.3} deg per deg), knee_rot_r {:.2} -> {:.2} deg",
        coordinate(&model, first, "pf_flex_r").to_degrees(),
        coordinate(&model, last, "pf_flex_r").to_degrees(),
        change("pf_flex_r") / last.flexion,
        coordinate(&model, first, "knee_rot_r").to_degrees(),
        coordinate(&model, last, "knee_rot_r").to_degrees(),
    );
}

#[test]
fn settled_poses_balance_by_virtual_work() {
    let Some(model) = lenhart() else { return };
    let options = PassiveFlexionOptions {
        start: 0.0,
        stop: 90f64.to_radians(),
        step: 45f64.to_radians(),
        ..PassiveFlexionOptions::default()
    };
    let activation = options.muscle_activation;
    let mut tool = PassiveFlexion::new(&model, options).unwrap();
    let secondary = tool.secondary_coordinates().to_vec();
    let frames = tool.run(|_, _, _| {}).unwrap();
    let flexion = model.coordinate_index("knee_flex_r").unwrap();
    for f in &frames {
        assert!(f.converged);
        // Central differences with steps h and h/2 agree to about 1e-7 N here (rounding
        // ~ eps L F / h); the independent residual may exceed the solver's by that much.
        for &c in &secondary {
            let r = virtual_work(&model, &f.q, c, activation, 1e-6);
            let r2 = virtual_work(&model, &f.q, c, activation, 5e-7);
            assert!(
                (r - r2).abs() < 1e-5,
                "{}: {r} vs {r2}",
                model.coordinates[c].name
            );
            assert!(
                r.abs() <= f.residual_max + 1e-5,
                "{:.0} deg, {}: {r:.3e} N or N m, solver {:.3e}",
                f.flexion.to_degrees(),
                model.coordinates[c].name,
                f.residual_max
            );
        }
        let hold = virtual_work(&model, &f.q, flexion, activation, 1e-6);
        assert!(
            (hold + f.holding_moment).abs() < 1e-5 * (1.0 + hold.abs()),
            "{:.0} deg: holding moment {} N m, virtual work {}",
            f.flexion.to_degrees(),
            f.holding_moment,
            hold
        );
    }
}

#[test]
fn recalibration_sets_two_percent_at_the_settled_extension() {
    let Some(mut model) = lenhart() else { return };
    let options = RecalibrationOptions::default();
    let recal = {
        let mut tool = PassiveFlexion::new(&model, PassiveFlexionOptions::default()).unwrap();
        tool.recalibrate(options.clone()).unwrap()
    };
    assert_eq!(recal.names.len(), 76);
    assert_eq!(recal.iterations, 1);
    assert!(recal.extension.converged);
    // The model's own slack lengths are far from 2 % at extension.
    let before = recal
        .strain_before
        .iter()
        .map(|e| (e - options.target_strain).abs())
        .fold(0.0, f64::max);
    assert!(before > 0.1, "{before}");
    apply_slack_lengths(&mut model, &recal).unwrap();
    // At the pose where the slack lengths were set, each bundle's strain from its path length
    // and the slack length now in the model is the target (this holds by construction of
    // `L0 = L / (1 + target)`; it checks the bookkeeping from bundles to the model's
    // ligaments, to rounding).
    let kin = Kinematics::new(&model, &recal.calibration_pose).unwrap();
    for (&i, name) in recal.model_index.iter().zip(&recal.names) {
        let lig = &model.ligaments[i];
        assert_eq!(&lig.name, name);
        let length = evaluate(&kin, &model.paths[lig.path], &OpenSimWrapping).length;
        let strain = (length - lig.slack_length) / lig.slack_length;
        assert!(
            (strain - options.target_strain).abs() < 1e-12,
            "{name}: {strain}"
        );
    }
    // The recalibrated model, built afresh, settles to the reported pose and strains.
    let mut tool = PassiveFlexion::new(&model, PassiveFlexionOptions::default()).unwrap();
    let start = tool.initial_secondary();
    let f = tool.settle_at(0.0, &start).unwrap();
    assert!(f.converged);
    for (a, b) in f.ligaments.iter().zip(&recal.extension.ligaments) {
        assert!(
            (a.strain - b.strain).abs() < 1e-5,
            "{} vs {}",
            a.strain,
            b.strain
        );
    }
    let after = recal
        .strain_after
        .iter()
        .map(|e| (e - options.target_strain).abs())
        .fold(0.0, f64::max);
    println!("largest |strain - 2 %|: {before:.4} before, {after:.4} after one pass");
}

#[test]
fn recalibration_that_misses_its_tolerance_says_so() {
    let Some(model) = lenhart() else { return };
    // Three updates on lenhart2015 leave the strains about 1 % from the target (module
    // documentation): the result must not claim convergence.
    let options = RecalibrationOptions {
        max_iterations: 3,
        ..RecalibrationOptions::default()
    };
    let mut tool = PassiveFlexion::new(&model, PassiveFlexionOptions::default()).unwrap();
    let recal = tool.recalibrate(options.clone()).unwrap();
    assert_eq!(recal.history.len(), 4);
    let worst = *recal.history.last().unwrap();
    assert_eq!(recal.converged, worst <= options.tolerance);
    assert!(!recal.converged, "{:?}", recal.history);
}

#[test]
fn recalibration_of_named_bundles_keeps_the_others() {
    let Some(mut model) = lenhart() else { return };
    let options = RecalibrationOptions {
        bundles: vec!["MCLs".into(), "LCL".into()],
        ..RecalibrationOptions::default()
    };
    let mut tool = PassiveFlexion::new(&model, PassiveFlexionOptions::default()).unwrap();
    let recal = tool.recalibrate(options).unwrap();
    for k in 0..recal.names.len() {
        let named = recal.names[k].starts_with("MCLs") || recal.names[k].starts_with("LCL");
        assert_eq!(recal.recalibrated[k], named, "{}", recal.names[k]);
        if !named {
            assert_eq!(recal.slack_after[k], recal.slack_before[k]);
        } else {
            assert_ne!(recal.slack_after[k], recal.slack_before[k]);
        }
    }
    assert_eq!(recal.recalibrated.iter().filter(|r| **r).count(), 10);
    // A model whose ligament list differs is refused, not silently mismatched.
    let mut other = model.clone();
    other.ligaments.swap(0, 1);
    assert!(apply_slack_lengths(&mut other, &recal).is_err());
    apply_slack_lengths(&mut model, &recal).unwrap();
    // No bundle named: an error naming the prefixes.
    let mut tool = PassiveFlexion::new(&model, PassiveFlexionOptions::default()).unwrap();
    let e = tool
        .recalibrate(RecalibrationOptions {
            bundles: vec!["XYZ".into()],
            ..RecalibrationOptions::default()
        })
        .unwrap_err();
    assert!(e.to_string().contains("XYZ"), "{e}");
}

#[test]
fn bad_sweeps_and_names_are_refused() {
    let Some(model) = lenhart() else { return };
    let bad = |o: PassiveFlexionOptions| PassiveFlexion::new(&model, o).unwrap_err().to_string();
    let d = PassiveFlexionOptions::default;
    assert!(bad(PassiveFlexionOptions { step: 0.0, ..d() }).contains("must increase"));
    assert!(bad(PassiveFlexionOptions { stop: -0.1, ..d() }).contains("must increase"));
    assert!(
        bad(PassiveFlexionOptions {
            start: f64::NAN,
            ..d()
        })
        .contains("must increase")
    );
    let e = bad(PassiveFlexionOptions {
        flexion_coordinate: "knee_flx".into(),
        ..d()
    });
    assert!(e.contains("knee_flx"), "{e}");
    let e = bad(PassiveFlexionOptions {
        flexion_coordinate: "knee_add_r".into(),
        ..d()
    });
    assert!(e.contains("both the swept and a secondary"), "{e}");
    let e = bad(PassiveFlexionOptions {
        muscle_activation: 1.5,
        ..d()
    });
    assert!(e.contains("muscle activation"), "{e}");
}

#[test]
fn iterated_recalibration_of_the_collaterals_capsule_and_retinacula_converges() {
    let Some(mut model) = lenhart() else { return };
    // Every bundle but the cruciates (which a cruciate-sacrificing knee lacks) and the
    // patellar tendon (whose strain the quadriceps' pull sets, whatever its slack length).
    let options = RecalibrationOptions {
        bundles: ["MCL", "LCL", "PFL", "pCAP", "ITB", "lPFL", "mPFL"]
            .map(String::from)
            .to_vec(),
        max_iterations: 50,
        ..RecalibrationOptions::default()
    };
    let recal = {
        let mut tool = PassiveFlexion::new(&model, PassiveFlexionOptions::default()).unwrap();
        tool.recalibrate(options.clone()).unwrap()
    };
    assert!(recal.converged, "{:?}", recal.history);
    assert!(recal.iterations < 50);
    assert_eq!(
        recal.recalibrated.iter().filter(|r| **r).count(),
        76 - 22 - 6
    );
    // Independently: each recalibrated bundle's path length at the reported settled pose
    // against the slack length written into the model.
    apply_slack_lengths(&mut model, &recal).unwrap();
    let kin = Kinematics::new(&model, &recal.extension.q).unwrap();
    for ((&i, name), _) in recal
        .model_index
        .iter()
        .zip(&recal.names)
        .zip(&recal.recalibrated)
        .filter(|(_, r)| **r)
    {
        let lig = &model.ligaments[i];
        let length = evaluate(&kin, &model.paths[lig.path], &OpenSimWrapping).length;
        let strain = (length - lig.slack_length) / lig.slack_length;
        assert!(
            (strain - options.target_strain).abs() <= options.tolerance,
            "{name}: strain {strain}"
        );
    }
    // And the recalibrated model, built afresh, settles there with the same strains.
    let mut tool = PassiveFlexion::new(&model, PassiveFlexionOptions::default()).unwrap();
    let start = tool.initial_secondary();
    let f = tool.settle_at(0.0, &start).unwrap();
    assert!(f.converged);
    for ((b, _), name) in f
        .ligaments
        .iter()
        .zip(&recal.recalibrated)
        .zip(&recal.names)
        .filter(|((_, r), _)| **r)
    {
        assert!(
            (b.strain - options.target_strain).abs() <= options.tolerance,
            "{name}: {}",
            b.strain
        );
    }
    println!(
        "{} updates, largest |strain - 2 %| per settle {:?}",
        recal.iterations, recal.history
    );
}
