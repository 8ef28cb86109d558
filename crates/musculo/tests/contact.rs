//! lenhart2015's cartilage contacts (`tf_contact`, `pf_contact`) through arthro-contact: at
//! poses of the walking trial, the force is plausible, the generalized forces are the negative
//! gradient of the contact energy (to the non-conservative share of an elastic foundation), and
//! `use_variable_thickness` takes the thickness from the bone meshes.

mod common;

use arthro_musculo::contact::ArticularContactModel;
use arthro_musculo::motion::CoordinateTrajectory;
use arthro_musculo::{Kinematics, Model, read_model};

fn lenhart() -> Option<(Model, CoordinateTrajectory)> {
    let dir = common::lenhart_dir()?;
    let model = read_model(dir.join("lenhart2015.osim")).unwrap();
    let traj =
        CoordinateTrajectory::read(&model, dir.join("motion_data/overground_17_ik.mot")).unwrap();
    Some((model, traj))
}

fn frame_at(traj: &CoordinateTrajectory, t: f64) -> &[f64] {
    let i = traj
        .time
        .iter()
        .position(|&x| x >= t - 1e-9)
        .expect("time in the trial");
    &traj.frames[i]
}

/// The trial's primary and prescribed coordinates at time `t`, the secondary knee coordinates at
/// the model's defaults. (The IK file's knee translations come from OpenSim-JAM's coupled IK,
/// not from contact equilibrium, which COMAK solves for; at some frames they overlap the
/// cartilage by more than its 6 mm combined thickness.)
fn walking_pose(model: &Model, traj: &CoordinateTrajectory, t: f64) -> Vec<f64> {
    let mut q = frame_at(traj, t).to_vec();
    let d = model.default_coordinates();
    for n in [
        "knee_add_r",
        "knee_rot_r",
        "knee_tx_r",
        "knee_ty_r",
        "knee_tz_r",
    ] {
        let i = model.coordinate_index(n).unwrap();
        q[i] = d[i];
    }
    q
}

#[test]
fn walking_trial_contact_forces() {
    let Some((model, traj)) = lenhart() else {
        return;
    };
    let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
    let pf = ArticularContactModel::from_model(&model, "pf_contact").unwrap();
    assert_eq!(tf.casting_mesh, "tibia_cartilage");
    assert_eq!(tf.target_mesh, "femur_cartilage");
    assert_eq!(pf.casting_mesh, "patella_cartilage");
    // The properties as the model sets them (mm, MPa), constant thickness.
    for pair in [&tf, &pf] {
        let cartilage = pair.cartilage().unwrap();
        for m in [cartilage.casting(), cartilage.target()] {
            assert!((0..m.len()).all(|i| (m.thickness(i) - 3.0).abs() < 1e-12));
            assert!((m.elastic_modulus() - 10.0).abs() < 1e-12);
            assert!((m.poisson_ratio() - 0.45).abs() < 1e-15);
        }
    }
    let body_weight = 62.0 * 9.80665;
    let tibia = model
        .frames
        .iter()
        .position(|f| f.name == "tibia_proximal_r")
        .unwrap();
    for t in [1.3, 1.5, 1.7, 1.9, 2.1] {
        let q = walking_pose(&model, &traj, t);
        let kin = Kinematics::new(&model, &q).unwrap();
        for pair in [&tf, &pf] {
            let f = pair.evaluate(&kin, &mut pair.new_cache()).unwrap();
            let r = f.in_casting_frame.detail.cartilage().unwrap();
            println!(
                "t {t:.2} s {}: |F| {:8.1} N ({:.2} BW), area {:6.1} mm^2, peak {:5.2} MPa, {} triangles",
                pair.name,
                f.force.norm(),
                f.force.norm() / body_weight,
                f.contact_area * 1e6,
                f.peak_pressure * 1e-6,
                r.contacting
            );
            // The total is the sum of p A over the contacting triangles.
            let sum: f64 = (0..r.pressure.len())
                .map(|i| r.pressure[i] * pair.cartilage().unwrap().casting().area(i))
                .sum();
            assert!(r.force.norm() <= sum * (1.0 + 1e-12));
            assert!(r.force.norm() > 0.5 * sum);
        }
        // Tibiofemoral: in contact, compressive along the tibia's long axis (the femur pushes
        // the tibia down, -y of the tibial frame), below ten body weights.
        let f = tf.evaluate(&kin, &mut tf.new_cache()).unwrap();
        let axis = kin.frame_pose(tibia).rotation * nalgebra::Vector3::y();
        assert!(f.in_casting_frame.contacting > 0, "t {t}");
        assert!(
            f.force.dot(&axis) < -0.9 * f.force.norm(),
            "t {t}: {:?}",
            f.force
        );
        assert!(f.force.norm() < 10.0 * body_weight, "t {t}");
        assert!(f.peak_pressure < 40e6, "t {t}");
    }
}

/// The generalized forces of the pair equal minus the gradient of its elastic energy with
/// respect to the knee coordinates (central differences of the energy), up to the
/// non-conservative share of an elastic foundation (the target surface not parallel to the
/// casting one: `arthro_contact::derivative`).
#[test]
fn generalized_forces_are_minus_the_energy_gradient() {
    let Some((model, traj)) = lenhart() else {
        return;
    };
    let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
    let q = walking_pose(&model, &traj, 1.7);
    let kin = Kinematics::new(&model, &q).unwrap();
    let f = tf.evaluate(&kin, &mut tf.new_cache()).unwrap();
    let energy = |q: &[f64]| {
        let kin = Kinematics::new(&model, q).unwrap();
        tf.evaluate(&kin, &mut tf.new_cache()).unwrap().energy
    };
    let names = [
        "knee_flex_r",
        "knee_add_r",
        "knee_rot_r",
        "knee_tx_r",
        "knee_ty_r",
        "knee_tz_r",
    ];
    let mut worst: f64 = 0.0;
    for n in names {
        let i = model.coordinate_index(n).unwrap();
        let h = 1e-6;
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[i] += h;
        qm[i] -= h;
        let g = (energy(&qp) - energy(&qm)) / (2.0 * h);
        println!("{n}: Q {:12.4} -dE/dq {:12.4}", f.generalized_forces[i], -g);
        worst =
            worst.max((f.generalized_forces[i] + g).abs() / f.generalized_forces[i].abs().max(1.0));
        // The hip and ankle coordinates do not move the femur relative to the tibia.
    }
    let hip = model.coordinate_index("hip_flex_r").unwrap();
    assert!(f.generalized_forces[hip].abs() < 1e-6 * f.force.norm());
    // knee_ty_r carries the axial force: well above the rest.
    let ty = model.coordinate_index("knee_ty_r").unwrap();
    assert!(f.generalized_forces[ty].abs() > 0.9 * f.force.norm());
    assert!(worst < 0.05, "worst relative difference {worst}");
}

/// With `use_variable_thickness` the thickness comes from the bone (back) meshes, clamped as
/// OpenSim-JAM clamps it; without, it is the constant 3 mm.
#[test]
fn variable_thickness_comes_from_the_bone_meshes() {
    let Some((mut model, _)) = lenhart() else {
        return;
    };
    for m in &mut model.contact_meshes {
        m.use_variable_thickness = true;
    }
    let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
    let c = tf.cartilage().unwrap().casting();
    let h: Vec<f64> = (0..c.len()).map(|i| c.thickness(i)).collect();
    let mean = h.iter().sum::<f64>() / h.len() as f64;
    println!(
        "tibia cartilage thickness from the bone: mean {mean:.2} mm, min {:.2}, max {:.2}",
        h.iter().cloned().fold(f64::INFINITY, f64::min),
        h.iter().cloned().fold(0.0, f64::max)
    );
    // Within the model's [min_thickness, max_thickness] = [1, 10] mm, and not all 3 mm.
    assert!(h.iter().all(|&t| (1.0..=10.0).contains(&t)));
    assert!(h.iter().any(|&t| (t - 3.0).abs() > 0.1));
}

/// `D T` (the contact crate's exact derivative by the relative twist, chained with the
/// relative twist Jacobian of the model's kinematics) equals central differences of the
/// casting-frame wrench with respect to each knee and patellofemoral coordinate.
#[test]
fn wrench_derivative_by_the_coordinates_equals_central_differences() {
    let Some((model, traj)) = lenhart() else {
        return;
    };
    let q = walking_pose(&model, &traj, 1.7);
    for (name, coords) in [
        (
            "tf_contact",
            [
                "knee_flex_r",
                "knee_add_r",
                "knee_rot_r",
                "knee_tx_r",
                "knee_ty_r",
                "knee_tz_r",
            ],
        ),
        (
            "pf_contact",
            [
                "pf_flex_r",
                "pf_rot_r",
                "pf_tilt_r",
                "pf_tx_r",
                "pf_ty_r",
                "pf_tz_r",
            ],
        ),
    ] {
        let pair = ArticularContactModel::from_model(&model, name).unwrap();
        let kin = Kinematics::new(&model, &q).unwrap();
        let (f, d, t) = pair
            .evaluate_with_derivative(&kin, &mut pair.new_cache())
            .unwrap();
        let dw = d * &t;
        let wrench = |q: &[f64]| {
            let kin = Kinematics::new(&model, q).unwrap();
            let r = pair
                .evaluate(&kin, &mut pair.new_cache())
                .unwrap()
                .in_casting_frame;
            nalgebra::Vector6::new(
                r.force.x, r.force.y, r.force.z, r.moment.x, r.moment.y, r.moment.z,
            )
        };
        let scale = dw.abs().max();
        assert!(scale > 0.0 && f.in_casting_frame.contacting > 0);
        for n in coords {
            let i = model.coordinate_index(n).unwrap();
            let h = 1e-7;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += h;
            qm[i] -= h;
            let fd = (wrench(&qp) - wrench(&qm)) / (2.0 * h);
            let col = dw.column(i);
            println!(
                "{name} {n}: |fd - DT| / max {:.2e}",
                (fd - col).norm() / scale
            );
            assert!(
                (fd - col).norm() < 1e-3 * scale,
                "{name} {n}: {fd:?} vs {col:?}"
            );
        }
        // Coordinates that move both bodies together (the hip) leave the wrench unchanged.
        let hip = model.coordinate_index("hip_flex_r").unwrap();
        assert!(dw.column(hip).norm() < 1e-9 * scale);
    }
}

/// A contact mesh the reader could not find is an error where contact is built, naming the
/// mesh and the file; an unknown contact name is an error naming it.
#[test]
fn a_missing_mesh_is_an_error_naming_it() {
    let Some((mut model, _)) = lenhart() else {
        return;
    };
    let i = model
        .contact_meshes
        .iter()
        .position(|m| m.name == "femur_cartilage")
        .unwrap();
    model.contact_meshes[i].mesh_file.resolved = None;
    let e = ArticularContactModel::from_model(&model, "tf_contact")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("femur_cartilage") && e.contains("lenhart2015-R-femur-cartilage.stl"),
        "{e}"
    );
    let e = ArticularContactModel::from_model(&model, "ac_contact")
        .unwrap_err()
        .to_string();
    assert!(e.contains("ac_contact"), "{e}");
}
