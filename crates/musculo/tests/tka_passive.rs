//! Passive flexion on the TKA version of lenhart2015 (`arthro_musculo::tka`, built here into a
//! temporary folder), on a coarse sweep (0, 30, 60, 90 deg) to keep CI short.
//!
//! - Every angle converges, at 0 deg tibial slope and at 7 deg, where the inlay's anterior
//!   rim starts 2.4 mm inside the femoral component at the default pose.
//! - The tibiofemoral contact carries load on the medial condyle at every angle and on both
//!   condyles at 0 and 30 deg (measured: the lateral condyle unloads from about 60 deg, see
//!   the crate README); the patellofemoral contact carries load at 30, 60 and 90 deg and
//!   grows from 30 to 90 deg.
//! - On the model with its ligaments recalibrated as Guo et al. 2024 (2 % strain at full
//!   extension), both condyles carry load at all four angles, at both slopes.
//! - The CAMS-Knee Innex inlay's folded triangles, left out of the layer, are the two found
//!   independently with numpy (normals against the area-weighted mean normal: triangles 1449
//!   and 7543 of `tibia_inlay_JWI_contact.stl`, 0.0021 and 0.0011 mm^2); with them gone the
//!   peak pressure stays below the 50 MPa of UHMWPE's compressive strength (before, 1065 to
//!   3789 MPa at 30-90 deg on those two triangles).

mod common;

use std::path::PathBuf;

use arthro_musculo::contact::ArticularContactModel;
use arthro_musculo::passive::{PassiveFlexion, PassiveFlexionOptions};
use arthro_musculo::read_model;
use arthro_musculo::tka::{TkaImplant, TkaPlacement, build_tka_model, default_button};

fn cams_dir() -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/cams-innex");
    if d.join("cams_Mplus_right_contact.osim").exists() {
        return Some(d);
    }
    assert!(
        !std::env::var("CI").is_ok_and(|v| v == "true"),
        "the CAMS-Knee Innex surfaces are missing (CI=true: fails)"
    );
    None
}

fn sweep(slope_deg: f64) {
    let (Some(lenhart), Some(cams)) = (common::lenhart_osim(), cams_dir()) else {
        return;
    };
    let native = read_model(&lenhart).unwrap();
    let implant = TkaImplant::read_dir(&cams, default_button()).unwrap();
    let placement = TkaPlacement::from_native(&native, &implant)
        .unwrap()
        .with_tibial_slope(slope_deg.to_radians());
    let dir = tempfile::tempdir().unwrap();
    let built = build_tka_model(&lenhart, &implant, &placement, dir.path(), "tka.osim").unwrap();
    let model = read_model(&built.osim).unwrap();
    let tf = ArticularContactModel::from_model(&model, "tf_contact").unwrap();
    assert_eq!(tf.folded_layer_triangles(), &[1449, 7543]);
    let pf = ArticularContactModel::from_model(&model, "pf_contact").unwrap();
    assert!(pf.folded_layer_triangles().is_empty());
    let mut run = PassiveFlexion::new(
        &model,
        PassiveFlexionOptions {
            start: 0.0,
            stop: 90f64.to_radians(),
            step: 30f64.to_radians(),
            ..PassiveFlexionOptions::default()
        },
    )
    .unwrap();
    let frames = run.run(|_, _, _| {}).unwrap();
    assert_eq!(frames.len(), 4);
    let mut pf_force = Vec::new();
    for f in &frames {
        let deg = f.flexion.to_degrees();
        let tf = &f.contacts[0];
        let pf = &f.contacts[1];
        println!(
            "slope {slope_deg} deg, {deg:.0} deg: {} iterations, tf {:.1} N (medial {:.1}, \
             lateral {:.1}), peak {:.1} MPa, {:.1} mm^2; pf {:.1} N, peak {:.1} MPa",
            f.iterations,
            tf.force.norm(),
            tf.medial_force.norm(),
            tf.lateral_force.norm(),
            tf.peak_pressure * 1e-6,
            tf.area * 1e6,
            pf.force.norm(),
            pf.peak_pressure * 1e-6
        );
        assert!(f.converged, "{deg} deg did not converge");
        assert_eq!(tf.name, "tf_contact");
        assert_eq!(pf.name, "pf_contact");
        assert!(tf.medial_force.norm() > 50.0, "{deg} deg: medial unloaded");
        if deg < 45.0 {
            assert!(
                tf.lateral_force.norm() > 50.0,
                "{deg} deg: lateral unloaded"
            );
        }
        assert!(tf.peak_pressure < 50e6 && pf.peak_pressure < 50e6);
        if deg > 15.0 {
            assert!(pf.force.norm() > 50.0, "{deg} deg: no patellofemoral load");
        }
        pf_force.push(pf.force.norm());
    }
    assert!(pf_force[3] > pf_force[1]);
}

#[test]
fn tka_passive_flexion_slope_0() {
    sweep(0.0);
}

#[test]
fn tka_passive_flexion_slope_7() {
    sweep(7.0);
}

/// Ligament recalibration on the TKA model as Guo et al. 2024 (slack lengths for 2 % strain at
/// full extension, the bundles of `GUO2024_RECALIBRATED`, one pass), the model written with
/// `write_recalibrated_osim` and read back: each recalibrated bundle has the new slack length
/// (to the bit: shortest round-trip spelling), the patellar tendon keeps its own, and the
/// bundle strains recomputed from the written model's slack lengths at the settled extension
/// pose are the ones the recalibration reports.
#[test]
fn tka_recalibration_writes_a_model_that_reads_back_with_the_new_slack_lengths() {
    use arthro_musculo::passive::{
        GUO2024_RECALIBRATED, RecalibrationOptions, write_recalibrated_osim,
    };
    let (Some(lenhart), Some(cams)) = (common::lenhart_osim(), cams_dir()) else {
        return;
    };
    let native = read_model(&lenhart).unwrap();
    let implant = TkaImplant::read_dir(&cams, default_button()).unwrap();
    let placement = TkaPlacement::from_native(&native, &implant).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let built = build_tka_model(&lenhart, &implant, &placement, dir.path(), "tka.osim").unwrap();
    let model = read_model(&built.osim).unwrap();
    let r = PassiveFlexion::new(&model, PassiveFlexionOptions::default())
        .unwrap()
        .recalibrate(RecalibrationOptions {
            target_strain: 0.02,
            bundles: GUO2024_RECALIBRATED.iter().map(|s| s.to_string()).collect(),
            ..RecalibrationOptions::default()
        })
        .unwrap();
    let n = r.recalibrated.iter().filter(|&&x| x).count();
    assert_eq!(n, 48, "48 bundles of the paper's ligaments");
    for k in 0..r.names.len() {
        println!(
            "{:<8} {} strain {:+.3} % -> {:+.3} %",
            r.names[k],
            if r.recalibrated[k] { "recal" } else { "kept " },
            100.0 * r.strain_before[k],
            100.0 * r.strain_after[k]
        );
        assert_eq!(r.recalibrated[k], !r.names[k].starts_with("PT"));
    }
    let out = dir.path().join("tka_recalibrated.osim");
    let report = write_recalibrated_osim(&built.osim, &out, &r).unwrap();
    assert!(report.removed.is_empty());
    let back = read_model(&out).unwrap();
    assert_eq!(back.ligaments.len(), model.ligaments.len());
    for (k, name) in r.names.iter().enumerate() {
        let l = back.ligaments.iter().find(|l| &l.name == name).unwrap();
        let expected = if r.recalibrated[k] {
            r.slack_after[k]
        } else {
            r.slack_before[k]
        };
        assert_eq!(l.slack_length.to_bits(), expected.to_bits(), "{name}");
        // The strain from the written slack length at the settled extension pose.
        let len = r.extension.ligaments[k].length;
        let strain = (len - l.slack_length) / l.slack_length;
        assert!((strain - r.strain_after[k]).abs() < 1e-12, "{name}");
    }
    assert!(
        r.slack_after
            .iter()
            .zip(&r.slack_before)
            .any(|(a, b)| a != b)
    );
}

/// COMAK walking on the TKA model (`data/lenhart2015/walking_tka_comak_settings.xml`, its
/// model built here into a temporary folder) from `start` to `stop` (s) at tibial slope
/// `slope_deg`: every frame converges with a KKT residual within 1e-3 and no unsettled
/// subproblem, the tibiofemoral contact carries load throughout and the patellofemoral at the
/// first frame. Returns the frames.
fn tka_walking(slope_deg: f64, stop: f64) -> Vec<arthro_musculo::comak::FrameSolution> {
    use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem};
    use arthro_musculo::comak_settings::ComakSettings;
    let (Some(lenhart), Some(cams), Some(data)) =
        (common::lenhart_osim(), cams_dir(), common::lenhart_dir())
    else {
        return Vec::new();
    };
    let native = read_model(&lenhart).unwrap();
    let implant = TkaImplant::read_dir(&cams, default_button()).unwrap();
    let placement = TkaPlacement::from_native(&native, &implant)
        .unwrap()
        .with_tibial_slope(slope_deg.to_radians());
    let dir = tempfile::tempdir().unwrap();
    let built = build_tka_model(&lenhart, &implant, &placement, dir.path(), "tka.osim").unwrap();
    let mut settings = ComakSettings::read(data.join("walking_tka_comak_settings.xml")).unwrap();
    assert!(settings.model_file.ends_with("tka/lenhart2015_tka.osim"));
    settings.model_file = built.osim.clone();
    settings.stop_time = stop;
    let inputs = ComakInputs::read(&settings).unwrap();
    let options = ComakOptions::from_settings(&settings);
    let mut problem = ComakProblem::new(&inputs, &settings, options).unwrap();
    let (settle, sols) = problem.run(|_, _, _| {}).unwrap();
    assert!(settle.is_some_and(|s| s.converged));
    for s in &sols {
        println!(
            "slope {slope_deg} deg, t {:.2}: it {} kkt {:.1e}, tf {:.0} N, pf {:.1} N",
            s.time,
            s.iterations,
            s.kkt_residual,
            s.contacts[0].force.norm(),
            s.contacts[1].force.norm()
        );
        assert!(
            s.converged && s.kkt_residual <= 1e-3 && s.unsettled_subproblems == 0,
            "t {}: converged {} it {} kkt {:.2e}",
            s.time,
            s.converged,
            s.iterations,
            s.kkt_residual
        );
        assert!(s.contacts[0].force.norm() > 50.0);
    }
    assert!(sols[0].contacts[1].force.norm() > 1.0);
    sols
}

/// The first 15 walking frames (1.21-1.35 s) at 0 deg slope. Before the frame restoration,
/// the feasible iterates and the reduced-cost line search (`comak/frame.rs`), the frames at
/// 1.24 and 1.32-1.35 s stopped at the settings' 25 iterations (KKT residual 2e-3 to 0.15),
/// on this model and on the model with the 1 mm button; each now takes at most 8. (The full
/// 112 frames at slopes -5 to 19 deg: crate README.)
#[test]
fn tka_comak_walking_first_frames_converge() {
    let sols = tka_walking(0.0, 1.355);
    if !sols.is_empty() {
        assert_eq!(sols.len(), 15);
    }
}

/// The first five walking frames at 7 deg slope (the inlay's anterior rim 2.4 mm inside the
/// component at the default pose): 1.23 s stopped at 25 iterations before (KKT residual
/// above 1e-3); now at most 13 iterations a frame.
#[test]
fn tka_comak_walking_converges_at_7_deg_slope() {
    let sols = tka_walking(7.0, 1.255);
    if !sols.is_empty() {
        assert_eq!(sols.len(), 5);
    }
}

/// COMAK's settle step at the walking trial's first frame on the TKA model at -5 deg slope
/// (muscles at 2 %, no external loads): Newton's method stalled there at an 851 N residual
/// (the knee rotation's step alternating in sign, its backtracking cutting every step below
/// 1/64) through the 200 iterations; with the switch to pseudo-transient continuation it
/// settles (184 iterations measured).
#[test]
fn tka_comak_settle_converges_at_minus_5_deg_slope() {
    use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem};
    use arthro_musculo::comak_settings::ComakSettings;
    let (Some(lenhart), Some(cams), Some(data)) =
        (common::lenhart_osim(), cams_dir(), common::lenhart_dir())
    else {
        return;
    };
    let native = read_model(&lenhart).unwrap();
    let implant = TkaImplant::read_dir(&cams, default_button()).unwrap();
    let placement = TkaPlacement::from_native(&native, &implant)
        .unwrap()
        .with_tibial_slope((-5f64).to_radians());
    let dir = tempfile::tempdir().unwrap();
    let built = build_tka_model(&lenhart, &implant, &placement, dir.path(), "tka.osim").unwrap();
    let mut settings = ComakSettings::read(data.join("walking_tka_comak_settings.xml")).unwrap();
    settings.model_file = built.osim.clone();
    settings.stop_time = settings.start_time;
    let inputs = ComakInputs::read(&settings).unwrap();
    let options = ComakOptions::from_settings(&settings);
    let mut problem = ComakProblem::new(&inputs, &settings, options).unwrap();
    let settle = problem.settle().unwrap();
    println!("{settle:?}");
    assert!(
        settle.converged && settle.residual_max <= 1e-3,
        "{} iterations, residual {}",
        settle.iterations,
        settle.residual_max
    );
}

/// Both condyles loaded on the recalibrated TKA model: the ligaments recalibrated as Guo et al.
/// 2024 (the bundles of `GUO2024_RECALIBRATED` to 2 % strain at full extension, settled with
/// the muscles at 2 %, iterated to 0.01 %: the crate README's command), then passive flexion
/// with the muscles at 2 %: both condyles carry more than 50 N at 0, 30, 60 and 90 deg, at 0
/// and 7 deg slope. Before recalibration (lenhart2015's native slack lengths, `sweep` above) the
/// lateral condyle unloads from 59 deg at 0 deg slope: the lateral structures are slack in
/// flexion (without muscles at 60 deg: LCL 23 N, popliteofibular ligament 54 N) while the
/// posterior MCL bundles carry 190 N; recalibrated, the popliteofibular ligament carries about
/// 200 N there (crate README, "The TKA model end to end"). Without muscles the recalibrated
/// model still unloads the medial condyle near extension (README), not checked here.
fn recalibrated_sweep(slope_deg: f64) {
    use arthro_musculo::passive::{
        GUO2024_RECALIBRATED, RecalibrationOptions, apply_slack_lengths,
    };
    let (Some(lenhart), Some(cams)) = (common::lenhart_osim(), cams_dir()) else {
        return;
    };
    let native = read_model(&lenhart).unwrap();
    let implant = TkaImplant::read_dir(&cams, default_button()).unwrap();
    let placement = TkaPlacement::from_native(&native, &implant)
        .unwrap()
        .with_tibial_slope(slope_deg.to_radians());
    let dir = tempfile::tempdir().unwrap();
    let built = build_tka_model(&lenhart, &implant, &placement, dir.path(), "tka.osim").unwrap();
    let mut model = read_model(&built.osim).unwrap();
    let r = PassiveFlexion::new(&model, PassiveFlexionOptions::default())
        .unwrap()
        .recalibrate(RecalibrationOptions {
            target_strain: 0.02,
            max_iterations: 50,
            bundles: GUO2024_RECALIBRATED.iter().map(|s| s.to_string()).collect(),
            ..RecalibrationOptions::default()
        })
        .unwrap();
    assert!(r.converged, "recalibration did not meet its tolerance");
    apply_slack_lengths(&mut model, &r).unwrap();
    let mut run = PassiveFlexion::new(
        &model,
        PassiveFlexionOptions {
            start: 0.0,
            stop: 90f64.to_radians(),
            step: 30f64.to_radians(),
            ..PassiveFlexionOptions::default()
        },
    )
    .unwrap();
    let frames = run.run(|_, _, _| {}).unwrap();
    assert_eq!(frames.len(), 4);
    for f in &frames {
        let deg = f.flexion.to_degrees();
        let tf = &f.contacts[0];
        println!(
            "recalibrated, slope {slope_deg} deg, {deg:.0} deg: medial {:.1} N, lateral {:.1} N, \
             pf {:.1} N",
            tf.medial_force.norm(),
            tf.lateral_force.norm(),
            f.contacts[1].force.norm()
        );
        assert!(f.converged, "{deg} deg did not converge");
        assert!(tf.medial_force.norm() > 50.0, "{deg} deg: medial unloaded");
        assert!(
            tf.lateral_force.norm() > 50.0,
            "{deg} deg: lateral unloaded"
        );
    }
}

#[test]
fn tka_recalibrated_passive_flexion_loads_both_condyles_slope_0() {
    recalibrated_sweep(0.0);
}

#[test]
fn tka_recalibrated_passive_flexion_loads_both_condyles_slope_7() {
    recalibrated_sweep(7.0);
}

/// The first walking frame (1.21 s) of the tibial-slope study's model at 19 deg slope (built
/// and recalibrated as `reproductions tibial-slope` builds it: the 1 mm button, 2 % strain at
/// full extension in at most 50 updates). Its optimum sits at a kink of the tibiofemoral
/// contact wrench: before the optimality residual was measured over the generalized Jacobian
/// there (`comak` module documentation), it stopped at the 25 iterations, the one-sided
/// residual alternating between 1.93e-3 and 3.97e-3 on `knee_tz_r`. Checked: it converges in
/// fewer than 25 iterations, and the tibiofemoral pair evaluated apart from the solver at the
/// solution's pose has an element within 1e-6 mm of zero depth (measured: 3.8e-10 mm at the
/// 25th iteration before, one element, no other within 1e-4 mm).
#[test]
fn tka_comak_walking_converges_at_a_contact_kink_at_19_deg_slope() {
    use arthro_geometry::PatellarButtonParams;
    use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem};
    use arthro_musculo::comak_settings::ComakSettings;
    use arthro_musculo::passive::{
        GUO2024_RECALIBRATED, RecalibrationOptions, write_recalibrated_osim,
    };
    let (Some(lenhart), Some(cams), Some(data)) =
        (common::lenhart_osim(), cams_dir(), common::lenhart_dir())
    else {
        return;
    };
    let native = read_model(&lenhart).unwrap();
    let implant = TkaImplant::read_dir(&cams, PatellarButtonParams::typical()).unwrap();
    let placement = TkaPlacement::from_native(&native, &implant)
        .unwrap()
        .with_tibial_slope(19f64.to_radians());
    let dir = tempfile::tempdir().unwrap();
    let built = build_tka_model(&lenhart, &implant, &placement, dir.path(), "tka.osim").unwrap();
    let r = PassiveFlexion::new(
        &read_model(&built.osim).unwrap(),
        PassiveFlexionOptions::default(),
    )
    .unwrap()
    .recalibrate(RecalibrationOptions {
        target_strain: 0.02,
        max_iterations: 50,
        bundles: GUO2024_RECALIBRATED.iter().map(|s| s.to_string()).collect(),
        ..RecalibrationOptions::default()
    })
    .unwrap();
    assert!(r.converged);
    let osim = dir.path().join("tka_recalibrated.osim");
    write_recalibrated_osim(&built.osim, &osim, &r).unwrap();
    let mut settings = ComakSettings::read(data.join("walking_tka_comak_settings.xml")).unwrap();
    settings.model_file = osim;
    settings.stop_time = 1.21;
    let inputs = ComakInputs::read(&settings).unwrap();
    let options = ComakOptions::from_settings(&settings);
    assert_eq!(options.max_iterations, 25);
    let mut problem = ComakProblem::new(&inputs, &settings, options).unwrap();
    let (_, sols) = problem.run(|_, _, _| {}).unwrap();
    assert_eq!(sols.len(), 1);
    let s = &sols[0];
    println!(
        "t {:.2}: converged {} it {} kkt {:.2e}",
        s.time, s.converged, s.iterations, s.kkt_residual
    );
    assert!(s.converged && s.kkt_residual <= 1e-3 && s.iterations < 25);
    let model = &inputs.model;
    let tf = ArticularContactModel::from_model(model, &s.contacts[0].name).unwrap();
    let kin = arthro_musculo::Kinematics::new(model, &s.q).unwrap();
    let f = tf.evaluate(&kin, &mut tf.new_cache()).unwrap();
    let depth = &f.in_casting_frame.detail.rigid_on_layer().unwrap().depth;
    let nearest = depth
        .iter()
        .filter(|d| d.is_finite())
        .fold(f64::INFINITY, |m, d| m.min(d.abs()));
    println!("tibiofemoral element nearest its contact boundary: |depth| {nearest:.2e} mm");
    assert!(nearest <= 1e-6);
}
