//! Driver tests on the parametric ultra-congruent implant at a coarse element size (2 mm,
//! 960 insert elements) with the Fregly 2008 law: short trials, quick in release.

use super::*;
use arthro_contact::FreglyLaw;
use arthro_data::CanonicalChannel as C;
use arthro_geometry::{Implant, ImplantParams};

fn implant() -> Implant {
    Implant::build(ImplantParams::ultra_congruent().with_element_size(2.0)).unwrap()
}

fn model() -> JointModel<FreglyLaw> {
    JointModel::from_implant(&implant(), FreglyLaw::default()).unwrap()
}

const FRAMES: usize = 12;

/// A trial from channel closures of the frame parameter `s` in [0, 1].
fn trial_from(f: impl Fn(C, f64) -> f64) -> Trial {
    let time: Vec<f64> = (0..FRAMES).map(|k| k as f64 * 0.01).collect();
    let mut t = Trial::new(time).unwrap();
    for c in C::ALL {
        let v = (0..FRAMES)
            .map(|k| f(c, k as f64 / (FRAMES - 1) as f64))
            .collect();
        t = t.with_canonical(c, v).unwrap();
    }
    t
}

/// Known loads (stance-like: 800 -> 1500 -> 900 N axial, AP force, AA and IE moments) at
/// flexion 0 -> 40 deg; kinematics other than flexion at the nominal pose, 0.2 mm above the
/// dish (a start for load control, not a measurement).
fn loads_trial() -> Trial {
    let si0 = implant().contact_height_mm() + 0.2;
    trial_from(|c, s| match c {
        C::Fe => 40.0 * s,
        C::Si => si0,
        C::ForceAp => -30.0 + 50.0 * s,
        C::ForceSi => -(800.0 + 700.0 * (std::f64::consts::PI * s).sin() + 100.0 * s),
        C::MomentAa => 2.0 * s,
        C::MomentIe => -1.0 + 1.5 * s,
        _ => 0.0,
    })
}

/// Kinematics of `kin` with the loads of `loads`.
fn combine(kin: &Trial, loads: &Trial) -> Trial {
    let mut t = Trial::new(kin.time_s().to_vec()).unwrap();
    for c in C::KINEMATICS {
        t = t
            .with_canonical(c, kin.canonical(c).unwrap().to_vec())
            .unwrap();
    }
    for c in C::LOADS {
        t = t
            .with_canonical(c, loads.canonical(c).unwrap().to_vec())
            .unwrap();
    }
    t
}

fn run(trial: &Trial, preset: ScenarioPreset, options: &DriverOptions) -> SimulatedTrial {
    simulate_trial(&model(), trial, &preset, options)
        .unwrap()
        .require_all_converged()
        .unwrap()
}

/// The generalized force `J^T W` (Dof::ALL order) of the load channels of frame `k` at the
/// kinematics of frame `k` of `kin`.
fn generalized(loads: &Trial, kin: &Trial, k: usize) -> [f64; 6] {
    let w = frame_targets(loads).unwrap()[k].loads;
    let q = frame_targets(kin).unwrap()[k].coordinates;
    w.generalized_force(&q.jacobian()).into()
}

fn max_abs_diff(a: &Trial, b: &Trial, c: C) -> f64 {
    let (x, y) = (a.canonical(c).unwrap(), b.canonical(c).unwrap());
    x.iter()
        .zip(y)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

#[test]
fn lc_then_dc_with_the_produced_kinematics_reproduces_the_loads() {
    let opts = DriverOptions::default();
    let known = loads_trial();
    let lc = run(&known, ScenarioPreset::Lc, &opts);
    let replay = combine(&lc.output, &known);
    let dc = run(&replay, ScenarioPreset::Dc, &opts);
    for k in 0..FRAMES {
        // The known loads and dc's contact wrench as generalized forces at dc's pose, in the
        // DOFs lc loads (AA, IE, AP, SI; FE is prescribed and ML free in Table 1, so those
        // components of the measured loads are not imposed). lc balanced them to within one
        // tolerance at its pose; dc balances AA and SI to one tolerance again, and its pose
        // differs from lc's by at most 2 tol / K in SI, AA, ML (same equations, both within
        // tolerance), which changes the AP and IE contact loads by at most 2 tol: 3 tol in all.
        let target = generalized(&known, &dc.output, k);
        let produced = generalized(&dc.output, &dc.output, k);
        for dof in [Dof::Aa, Dof::Ie, Dof::Ap, Dof::Si] {
            let i = dof.index();
            let bound = 3.0 * opts.solver.tolerance(dof);
            assert!(
                (produced[i] - target[i]).abs() <= bound,
                "frame {k} {dof:?}: {} vs {}",
                produced[i],
                target[i]
            );
        }
    }
    // The axial force is F_z itself (e3 = z): the channel matches directly.
    assert!(max_abs_diff(&dc.output, &known, C::ForceSi) <= 3.0 * opts.solver.force_tolerance);
    // dc's kinematics are lc's: prescribed in FE, IE, AP (up to deg -> rad -> deg rounding),
    // and within 2 tol / K in SI, AA, ML with K >= 1e3 N/mm and 1e5 N*mm/rad for this dish
    // under >= 800 N (2e-6 mm, 2e-7 rad = 1e-5 deg).
    for c in C::KINEMATICS {
        let d = max_abs_diff(&lc.output, &dc.output, c);
        assert!(d < 1e-5, "{c:?}: {d}");
    }
}

/// Known kinematics: flexion 0 -> 40 deg, AP -1 -> 1 mm, IE 0 -> 3 deg; SI starts 0.2 mm above
/// the dish (load-controlled); loads: 1000 -> 1400 N axial, 1 N*m adduction moment.
fn kinematics_trial() -> Trial {
    let si0 = implant().contact_height_mm() + 0.2;
    trial_from(|c, s| match c {
        C::Fe => 40.0 * s,
        C::Ap => -1.0 + 2.0 * s,
        C::Ie => 3.0 * s,
        C::Si => si0,
        C::ForceSi => -(1000.0 + 400.0 * s),
        C::MomentAa => 1.0,
        _ => 0.0,
    })
}

#[test]
fn dc_then_lc_with_the_produced_loads_reproduces_the_kinematics() {
    let opts = DriverOptions::default();
    let known = kinematics_trial();
    let dc = run(&known, ScenarioPreset::Dc, &opts);
    // lc under dc's contact wrench, started from the known (not the produced) first frame.
    let replay = combine(&known, &dc.output);
    let lc = run(&replay, ScenarioPreset::Lc, &opts);
    // Same equilibrium: dc's loads are its own contact wrench, so dc's pose balances lc's
    // equations exactly in AA, IE, AP, SI and to one tolerance in ML (dc's residual there);
    // lc stops within one tolerance. To first order the poses differ by
    // |dq_j| <= sum_i |K^-1_ji| 2 tol_i, with K = -dr/dq over lc's unknowns at dc's pose (the
    // contact stiffness from the model plus the applied loads' Jacobian term). The soft
    // direction is AP-SI-IE at 40 deg flexion, where the 19 mm posterior condyle rolls in the
    // 37.3 mm dish (about N / 18 mm = 80 N/mm): bounds of about 1e-4 mm there. Twice the
    // bound covers the second-order terms over such steps.
    let unknowns = [Dof::Aa, Dof::Ie, Dof::Ml, Dof::Ap, Dof::Si];
    let m = model();
    let mut forces = m.force_model();
    let lc_q = frame_targets(&lc.output).unwrap();
    let dc_targets = frame_targets(&dc.output).unwrap();
    for k in 0..FRAMES {
        let q = dc_targets[k].coordinates;
        let w = dc_targets[k].loads;
        let response = crate::solver::JointForceModel::evaluate(&mut forces, &q).unwrap();
        let dw = w.generalized_force_derivative(&q.jacobian_derivative());
        let kmat = nalgebra::DMatrix::from_fn(5, 5, |a, b| {
            let (i, j) = (unknowns[a].index(), unknowns[b].index());
            let applied = if unknowns[a] == Dof::Ml {
                0.0
            } else {
                dw[(i, j)]
            };
            -(response.derivative[(i, j)] + applied)
        });
        let inv = kmat.try_inverse().unwrap();
        let (a, b) = (lc_q[k].coordinates.to_array(), q.to_array());
        for (r, dof) in unknowns.iter().enumerate() {
            let bound: f64 = (0..5)
                .map(|c| inv[(r, c)].abs() * 2.0 * opts.solver.tolerance(unknowns[c]))
                .sum();
            let d = (a[dof.index()] - b[dof.index()]).abs();
            assert!(d <= 2.0 * bound, "frame {k} {dof:?}: {d} > 2 x {bound}");
        }
    }
    assert_eq!(
        lc.output.canonical(C::Fe).unwrap(),
        dc.output.canonical(C::Fe).unwrap()
    );
}

#[test]
fn ldcs_with_consistent_targets_stays_inside_the_bound_with_near_zero_springs() {
    let opts = DriverOptions::default();
    let known = loads_trial();
    let lc = run(&known, ScenarioPreset::Lc, &opts);
    // Consistent targets: lc's kinematics with the loads that produced them.
    let targets = combine(&lc.output, &known);
    let ldcs = run(&targets, ScenarioPreset::Ldcs, &opts);
    let out = &ldcs.output;
    let dev_ap = max_abs_diff(out, &targets, C::Ap);
    let dev_ie = max_abs_diff(out, &targets, C::Ie);
    // Inside the 1 mm / 1 deg bound of the LDCS paper by far: at lc's pose the springs are
    // slack and every residual is within tolerance, so ldcs ends within about tol / K of it
    // (1e-6 mm, 1e-5 deg, see above).
    assert!(dev_ap < 1e-3 && dev_ie < 1e-3, "{dev_ap} mm, {dev_ie} deg");
    // Spring loads k (D/a)^7 D at D < 1e-3 bound: below 280 N * 1e-24 and 10 N*m * 1e-24; any
    // value above the residual tolerances would mean the springs carry load.
    let spring_ap = out.values(channels::SPRING_AP).unwrap();
    let spring_ie = out.values(channels::SPRING_IE).unwrap();
    assert!(
        spring_ap
            .iter()
            .all(|f| f.abs() < opts.solver.force_tolerance)
    );
    assert!(
        spring_ie
            .iter()
            .all(|m| m.abs() * 1000.0 < opts.solver.moment_tolerance)
    );
}

#[test]
fn an_impossible_frame_is_reported_and_kept_marked() {
    // Frame 5 puts the femoral origin 80 mm anterior under displacement control: no femoral
    // surface lies over the insert, and the 1000 N compressive load cannot be carried.
    let mut t = kinematics_trial();
    t.values_mut(C::Ap.name()).unwrap()[5] = 80.0;
    let sim = simulate_trial(&model(), &t, &ScenarioPreset::Dc, &DriverOptions::default()).unwrap();
    let failed: Vec<usize> = sim.failures().iter().map(|f| f.frame).collect();
    assert_eq!(failed, vec![5]);
    assert_eq!(sim.frames[5].status, FrameStatus::NoContact);
    let status = sim.output.values(channels::STATUS).unwrap();
    assert_eq!(status[5], 2.0);
    assert!(status.iter().enumerate().all(|(k, s)| k == 5 || *s == 0.0));
    // The row is still there, with the last iterate's kinematics (the prescribed AP).
    assert_eq!(sim.output.len(), FRAMES);
    assert!((sim.output.canonical(C::Ap).unwrap()[5] - 80.0).abs() < 1e-9);
    let err = sim.require_all_converged().unwrap_err().to_string();
    assert!(
        err.starts_with(
            "unnamed trial: 1 of 12 frames failed; first frame 5 (t = 0.05 s): no contact"
        ),
        "{err}"
    );
    // The residual's unit and, for a lost contact, what to check.
    assert!(err.contains(" N in ") || err.contains(" N*mm in "), "{err}");
    assert!(err.contains("negative `force_si_N`"), "{err}");
}

#[test]
fn missing_or_non_finite_channels_are_errors() {
    let t = kinematics_trial();
    let mut partial = Trial::new(t.time_s().to_vec()).unwrap();
    for c in C::KINEMATICS {
        partial = partial
            .with_canonical(c, t.canonical(c).unwrap().to_vec())
            .unwrap();
    }
    let err = frame_targets(&partial).unwrap_err().to_string();
    assert!(err.contains("no channel `force_ml_N`"), "{err}");
    let mut gap = t.clone();
    gap.values_mut(C::MomentIe.name()).unwrap()[3] = f64::NAN;
    let err = frame_targets(&gap).unwrap_err().to_string();
    assert!(
        err.contains("frame 3 (t = 0.03 s): `moment_ie_Nm` is not finite"),
        "{err}"
    );
    let mut left = t.clone();
    left.metadata.side = Some(arthro_data::Side::Left);
    assert!(matches!(
        frame_targets(&left),
        Err(ScenarioError::UnmirroredLeftKnee { .. })
    ));
    assert!(frame_targets(&left.mirrored_x()).is_ok());
}

#[test]
fn channel_mapping_follows_the_conventions() {
    // force x/y/z = ml/ap/si in N; moments x/y/z = fe/aa/ie in N*m -> N*mm; angles deg -> rad.
    let t = trial_from(|c, _| match c {
        C::Fe => 30.0,
        C::Aa => -2.0,
        C::Ie => 4.0,
        C::Ml => 1.0,
        C::Ap => -3.0,
        C::Si => 20.0,
        C::ForceMl => 5.0,
        C::ForceAp => -7.0,
        C::ForceSi => -900.0,
        C::MomentFe => 1.5,
        C::MomentAa => -2.5,
        C::MomentIe => 0.5,
    });
    let f = frame_targets(&t).unwrap()[0];
    assert_eq!(f.loads.force, nalgebra::Vector3::new(5.0, -7.0, -900.0));
    assert_eq!(
        f.loads.moment,
        nalgebra::Vector3::new(1500.0, -2500.0, 500.0)
    );
    let q = f.coordinates;
    assert_eq!(
        [q.fe, q.aa, q.ie],
        [30f64.to_radians(), (-2f64).to_radians(), 4f64.to_radians()]
    );
    assert_eq!([q.ml, q.ap, q.si], [1.0, -3.0, 20.0]);
    // The inverse mapping gives the trial's values back bit for bit (deg -> rad -> deg aside,
    // exact for these values), and the whole trial round-trips through it.
    let back = trial_from_targets(t.time_s().to_vec(), &frame_targets(&t).unwrap()).unwrap();
    for c in C::ALL {
        let (a, b) = (t.canonical(c).unwrap(), back.canonical(c).unwrap());
        assert!(
            (a[0] - b[0]).abs() <= 1e-12 * a[0].abs(),
            "{c:?}: {a:?} vs {b:?}"
        );
    }
}

#[test]
fn every_series_names_one_output_column_in_the_documented_order() {
    let sim = run(
        &loads_trial(),
        ScenarioPreset::Lc,
        &DriverOptions::default(),
    );
    let names: Vec<&str> = sim.output.channels().iter().map(|c| c.name()).collect();
    let expected: Vec<&str> = C::ALL
        .iter()
        .map(|c| Series::Canonical(*c).name())
        .chain(Series::CONTACT.iter().map(|s| s.name()))
        .chain(Series::SOLVER.iter().map(|s| s.name()))
        .collect();
    assert_eq!(names, expected);
    assert_eq!(
        sim.series(Series::CopAp),
        sim.output.values("cop_ap_mm").unwrap()
    );
    assert_eq!(sim.series(Series::Status).len(), sim.frames.len());
    let q = sim.coordinates();
    assert_eq!(
        q[0].to_degrees_mm()[0],
        sim.series(Series::Canonical(C::Fe))[0]
    );
    assert!(sim.ligament_tension("MCL").is_none());
}

fn bits(t: &Trial) -> Vec<Vec<u64>> {
    t.channels()
        .iter()
        .map(|c| c.values().iter().map(|v| v.to_bits()).collect())
        .collect()
}

#[test]
fn batches_give_the_same_bits_on_one_and_two_threads() {
    let m = model();
    let known = loads_trial();
    let kin = kinematics_trial();
    let presets = [ScenarioPreset::Lc, ScenarioPreset::Dc, ScenarioPreset::Ldcs];
    let jobs: Vec<TrialJob<'_, FreglyLaw>> = presets
        .iter()
        .enumerate()
        .map(|(i, p)| TrialJob {
            name: format!("job {i}"),
            model: &m,
            trial: if i == 0 { &known } else { &kin },
            scenario: p,
        })
        .collect();
    let opts = DriverOptions::default();
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| simulate_batch(&jobs, &opts, &()))
    };
    let one: Vec<SimulatedTrial> = on(1).into_iter().map(Result::unwrap).collect();
    let two: Vec<SimulatedTrial> = on(2).into_iter().map(Result::unwrap).collect();
    for (a, b) in one.iter().zip(&two) {
        assert_eq!(bits(&a.output), bits(&b.output), "{}", a.name);
        assert_eq!(a.frames, b.frames);
    }
    // In input order, and each job as run alone.
    let names: Vec<&str> = two.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["job 0", "job 1", "job 2"]);
    let alone = simulate_trial(&m, &kin, &ScenarioPreset::Dc, &opts).unwrap();
    assert_eq!(bits(&alone.output), bits(&two[1].output));
}

#[test]
fn starts_extrapolate_two_consecutive_converged_frames_in_time() {
    // Closed form: frames 3 and 4 at t = 0.03, 0.04 s with si 30 and 31 mm; frame 5 at
    // t = 0.06 s (a step twice as long) starts at 31 + 2 (31 - 30) = 33 mm, then falls back on
    // frame 4's solution. A gap in the history (frame 4 failed) gives only the last solution.
    let time = [0.0, 0.01, 0.02, 0.03, 0.04, 0.06];
    let at = |si: f64| JointCoordinates {
        si,
        fe: 0.1 * si,
        ..JointCoordinates::default()
    };
    let history = [(3, at(30.0)), (4, at(31.0))];
    let tries = starts(&history, 5, &time, at(0.0));
    assert_eq!(tries.len(), 2);
    assert!((tries[0].si - 33.0).abs() < 1e-12 && (tries[0].fe - 3.3).abs() < 1e-12);
    assert_eq!(tries[1], at(31.0));
    let gap = [(2, at(29.0)), (3, at(30.0))];
    assert_eq!(starts(&gap, 5, &time, at(0.0)), vec![at(30.0)]);
    assert_eq!(starts(&[], 0, &time, at(7.0)), vec![at(7.0)]);
}

#[test]
fn a_deeply_interpenetrating_first_start_is_seated_and_converges() {
    // Measured kinematics that the model does not share: the first frame starts 2.5 mm into the
    // dish, 6 deg off in AA and IE and 2 mm off in AP and ML (beyond the measurement errors of
    // papers.md A). From there the coupled Newton iteration alone gives up (checked with the
    // seating disabled); seated in SI from above, load control finds every frame's equilibrium.
    let mut trial = loads_trial();
    let si0 = implant().contact_height_mm() - 2.5;
    for (c, v) in [
        (C::Si, si0),
        (C::Aa, 6.0),
        (C::Ie, -6.0),
        (C::Ap, 2.0),
        (C::Ml, -2.0),
    ] {
        trial.values_mut(c.name()).unwrap()[0] = v;
    }
    let sim = simulate_trial(
        &model(),
        &trial,
        &ScenarioPreset::Lc,
        &DriverOptions::default(),
    )
    .unwrap();
    assert!(sim.all_converged(), "{:?}", sim.failures());
    let axial = sim.output.values(channels::FORCE_AXIAL).unwrap();
    let applied = loads_trial();
    let applied = applied.canonical(C::ForceSi).unwrap();
    for (f, a) in axial.iter().zip(applied) {
        assert!((f + a).abs() < 1e-2, "{f} vs {a}");
    }
}

#[test]
fn a_start_deeper_than_twice_the_window_is_seated_from_higher_up() {
    // 7 mm into the dish: the contact pass refuses the start and the first lift by the 3 mm
    // window (still 4 mm deep, deeper than the window); seating resumes from 6 and 12 mm above
    // and load control then finds every frame's equilibrium (it failed before those lifts).
    let mut trial = loads_trial();
    trial.values_mut(C::Si.name()).unwrap()[0] = implant().contact_height_mm() - 7.0;
    let sim = simulate_trial(
        &model(),
        &trial,
        &ScenarioPreset::Lc,
        &DriverOptions::default(),
    )
    .unwrap();
    assert!(sim.all_converged(), "{:?}", sim.failures());
    let axial = sim.output.values(channels::FORCE_AXIAL).unwrap();
    let applied = loads_trial();
    let applied = applied.canonical(C::ForceSi).unwrap();
    for (f, a) in axial.iter().zip(applied) {
        assert!((f + a).abs() < 1e-2, "{f} vs {a}");
    }
}

#[test]
fn a_frame_report_reads_as_documented() {
    // The format of the Display doc comment (and of `arthro simulate`'s failure lines).
    let report = FrameReport {
        frame: 12,
        time_s: 0.12,
        status: FrameStatus::NotConverged,
        iterations: 200,
        worst_dof: Dof::Si,
        worst_residual: 1.234,
        residual_ratio: 123.4,
    };
    assert_eq!(
        report.to_string(),
        "frame 12 (t = 0.12 s): not converged after 200 iterations, largest residual 1.234e0 in SI"
    );
}

#[test]
fn without_friction_a_trial_is_the_frictionless_one_bit_for_bit() {
    let trial = loads_trial();
    let plain = simulate_trial(
        &model(),
        &trial,
        &ScenarioPreset::Lc,
        &DriverOptions::default(),
    )
    .unwrap();
    let zero = model().with_friction(arthro_contact::Friction::coulomb(0.0).unwrap());
    let sim = simulate_trial(
        &zero,
        &trial,
        &ScenarioPreset::Lc,
        &DriverOptions::default(),
    )
    .unwrap();
    assert_eq!(sim, plain);
}

#[test]
fn the_driver_carries_the_friction_state_a_stuck_punch_does_not_creep() {
    // A flat 8 x 8 mm punch on a flat 8 mm layer (linear law) under 1000 N, ML free, AP under
    // a shear T. Regularised Coulomb friction (mu 0.04, elastic slip s_e = 5 um) in stick:
    // F_t = mu N |s| / s_e, so the punch moves to AP = T s_e / (mu N) from where it was at the
    // first frame (which has no friction state) and stays there while T is held (the stored
    // elastic slip is carried from frame to frame), then unloads elastically through zero.
    use arthro_contact::{Friction, LinearLaw};
    use arthro_geometry::PlanePatch;
    use arthro_geometry::primitives::plane_patch;
    use nalgebra::{Point3, Vector3};
    let patch = |normal: Vector3<f64>, half: f64| {
        plane_patch(
            &PlanePatch {
                centre: Point3::origin(),
                normal,
                half_extents: [half, half],
            },
            0.5,
        )
        .unwrap()
    };
    let (mu, slip_e, n) = (0.04, 0.005, 1000.0);
    let frictionless = JointModel::from_meshes(
        &patch(-Vector3::z(), 4.0),
        &patch(Vector3::z(), 7.0),
        8.0,
        LinearLaw::new(463.0, 0.46).unwrap(),
    )
    .unwrap();
    let model = frictionless
        .clone()
        .with_friction(Friction::new(mu, slip_e).unwrap());
    let shear = [0.0, 0.5, 0.5, 0.5, -0.5, 0.0].map(|s| s * mu * n);
    let time: Vec<f64> = (0..shear.len()).map(|k| k as f64 * 0.01).collect();
    let mut trial = Trial::new(time).unwrap();
    for c in C::ALL {
        let v = match c {
            C::ForceSi => vec![-n; shear.len()],
            C::ForceAp => shear.to_vec(),
            _ => vec![0.0; shear.len()],
        };
        trial = trial.with_canonical(c, v).unwrap();
    }
    use crate::control::Control::{Displacement, Free, Load};
    let scenario = |_: usize, t: &FrameTargets| -> Result<Scenario, ScenarioError> {
        let w = t.loads;
        Ok(Scenario::new([
            Displacement(0.0),
            Displacement(0.0),
            Displacement(0.0),
            Free,
            Load(w),
            Load(w),
        ]))
    };
    let sim = simulate_trial(&model, &trial, &scenario, &DriverOptions::default()).unwrap();
    assert!(sim.all_converged(), "{:?}", sim.failures());
    let ap = sim.output.values(C::Ap.name()).unwrap();
    let ap0 = ap[0];
    for (k, t) in shear.iter().enumerate() {
        let expected = t * slip_e / (mu * n);
        // Tolerance: the solver's 1e-3 N over the stick stiffness mu N / s_e = 8000 N/mm.
        assert!(
            (ap[k] - ap0 - expected).abs() < 1e-6,
            "frame {k}: AP {} vs {expected}",
            ap[k] - ap0
        );
    }
    // Without friction nothing resists the shear.
    let sim = simulate_trial(&frictionless, &trial, &scenario, &DriverOptions::default()).unwrap();
    assert!(!sim.frames[1].status.is_converged());
}
