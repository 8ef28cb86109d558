//! The squat through COMAK on the total-knee version of lenhart2015 (arthro-musculo's `tka`:
//! the CAMS-Knee Innex components and a dome button, built here into a temporary folder), with
//! lenhart2015's walking COMAK settings pointed at the squat's three files (0.02 s steps).
//!
//! The first 0.4 s (21 frames): every frame converges with a KKT residual within 1e-3 and no
//! unsettled subproblem, and the tibiofemoral contact carries the load. Before the COMAK
//! solver's frame restoration, feasible iterates and reduced-cost line search
//! (`arthro-musculo`'s `comak/frame.rs`), the frames at 0.34 and 0.36 s stopped at the
//! settings' 25 iterations on this model. (The whole squat at tibial slopes -5 to 19 deg:
//! arthro-musculo's README.)

use std::path::PathBuf;

use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem};
use arthro_musculo::comak_settings::ComakSettings;
use arthro_musculo::read_model;
use arthro_musculo::tka::{TkaImplant, TkaPlacement, build_tka_model, default_button};
use datasets_synthetic::squat::{SQUAT_FILES, SquatOptions, generate_squat, write_squat};

fn musculo_data(folder: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../crates/musculo/data")
        .join(folder)
}

#[test]
fn squat_start_converges_on_the_tka_model() {
    let lenhart = musculo_data("lenhart2015");
    let osim = lenhart.join("lenhart2015.osim");
    let native = read_model(&osim).unwrap();
    let implant = TkaImplant::read_dir(&musculo_data("cams-innex"), default_button()).unwrap();
    let placement = TkaPlacement::from_native(&native, &implant).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let built = build_tka_model(&osim, &implant, &placement, dir.path(), "tka.osim").unwrap();
    let trial = generate_squat(&native, &SquatOptions::default()).unwrap();
    write_squat(dir.path(), &native, &trial).unwrap();
    let mut settings = ComakSettings::read(lenhart.join("walking_tka_comak_settings.xml")).unwrap();
    settings.model_file = built.osim.clone();
    settings.coordinates_file = dir.path().join(SQUAT_FILES[0]);
    settings.external_loads_file = Some(dir.path().join(SQUAT_FILES[2]));
    settings.start_time = 0.0;
    settings.stop_time = 0.405;
    settings.time_step = Some(0.02);
    let inputs = ComakInputs::read(&settings).unwrap();
    let mut problem =
        ComakProblem::new(&inputs, &settings, ComakOptions::from_settings(&settings)).unwrap();
    let (settle, frames) = problem.run(|_, _, _| {}).unwrap();
    assert!(settle.is_some_and(|s| s.converged));
    assert_eq!(frames.len(), 21);
    for f in &frames {
        println!(
            "t {:.2}: it {} kkt {:.1e}, tf {:.0} N, pf {:.1} N",
            f.time,
            f.iterations,
            f.kkt_residual,
            f.contacts[0].force.norm(),
            f.contacts[1].force.norm()
        );
        assert!(
            f.converged && f.kkt_residual <= 1e-3 && f.unsettled_subproblems == 0,
            "t {}: converged {} it {} kkt {:.2e}",
            f.time,
            f.converged,
            f.iterations,
            f.kkt_residual
        );
        // The right knee carries about half the body weight (304 N) through its contact.
        assert!(f.contacts[0].force.norm() > 200.0, "{:?}", f.contacts[0]);
    }
}
