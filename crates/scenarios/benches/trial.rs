//! The trial driver on one 101-frame trial (flexion 0 -> 60 deg, axial 600 -> 1800 -> 600 N,
//! AP force and IE moment), `lc`, through `simulate_trial` (contact pass, solver, output
//! channels): on the parametric ultra-congruent implant at the LDCS paper's element sizes
//! (0.5 mm femur, 0.9 mm insert; Fregly law) and, where
//! `/work/shared/data/implants/cams-innex/` is present, on the CAMS-Knee Innex FIXUC surfaces
//! (metres, uniform 6 mm layer).
//!
//! Also one frame alone: frame 51 solved by `solve_frame` from the driver's converged frame 50,
//! with a warm contact cache (the cost of one frame in a trial).
//!
//! `cargo bench -p arthro-scenarios --bench trial`; frames per second = 101 / time.

use std::path::Path;

use arthro_contact::FreglyLaw;
use arthro_data::{CanonicalChannel as C, Trial};
use arthro_geometry::implant::{Implant, ImplantPreset};
use arthro_geometry::{JointCoordinates, LengthUnit, StlOptions, read_stl};
use arthro_scenarios::{
    DriverOptions, JointModel, ScenarioPreset, frame_targets, simulate_trial, solve_frame,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

const CAMS_DIR: &str = "/work/shared/data/implants/cams-innex";

/// 101 frames around the nominal pose `q0` (kinematics columns are only the start for lc).
fn trial(q0: &JointCoordinates) -> Trial {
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

fn bench_model(c: &mut Criterion, name: &str, model: &JointModel<FreglyLaw>, q0: JointCoordinates) {
    let t = trial(&q0);
    let opts = DriverOptions::default();
    // Run once outside the timing to report convergence.
    let sim = simulate_trial(model, &t, &ScenarioPreset::Lc, &opts).expect("trial");
    let its: usize = sim.frames.iter().map(|f| f.iterations).sum();
    println!(
        "{name}: {} of 101 frames converged, {:.1} iterations per frame",
        101 - sim.failures().len(),
        its as f64 / 101.0
    );
    // Reported, not asserted: the bench measures the driver as it is.
    for f in sim.failures() {
        println!("  {f}");
    }
    let kin = |k: usize| {
        let v = |c: C| sim.output.canonical(c).expect("kinematics")[k];
        JointCoordinates::from_degrees_mm(
            v(C::Fe),
            v(C::Aa),
            v(C::Ie),
            v(C::Ml),
            v(C::Ap),
            v(C::Si),
        )
    };
    let (q50, targets) = (kin(50), frame_targets(&t).expect("targets"));
    let scenario = ScenarioPreset::Lc.scenario(&targets[51]);
    let mut forces = model.force_model();
    let warm = solve_frame(&mut forces, &scenario, &q50, &opts.solver).expect("frame 51");
    println!(
        "{name}: frame 51 alone {} in {} iterations",
        warm.status, warm.iterations
    );
    c.bench_function(&format!("lc frame 51 from frame 50, {name}"), |b| {
        b.iter(|| {
            let sol = solve_frame(&mut forces, &scenario, &q50, &opts.solver).expect("frame 51");
            black_box(sol.iterations)
        })
    });
    let mut group = c.benchmark_group("trial");
    group.sample_size(10);
    group.bench_function(format!("lc 101 frames, {name}"), |b| {
        b.iter(|| {
            let sim = simulate_trial(model, &t, &ScenarioPreset::Lc, &opts).expect("trial");
            black_box(sim.frames.len())
        })
    });
    group.finish();
}

fn bench(c: &mut Criterion) {
    let implant = Implant::preset(ImplantPreset::UltraCongruent).expect("preset");
    let model = JointModel::from_implant(&implant, FreglyLaw::default()).expect("model");
    let mut q0 = implant.nominal_coordinates();
    q0.si += 0.2;
    bench_model(c, "ultra-congruent", &model, q0);

    let dir = Path::new(CAMS_DIR);
    let (femur, insert) = (
        dir.join("femur_implant_Mplus_JWI_contact.stl"),
        dir.join("tibia_inlay_JWI_contact.stl"),
    );
    if !(femur.exists() && insert.exists()) {
        println!("CAMS-Knee surfaces not found in {CAMS_DIR}: skipped");
        return;
    }
    let opts = StlOptions::new(LengthUnit::Metre);
    let (femur, _) = read_stl(&femur, &opts).expect("femur");
    let (insert, _) = read_stl(&insert, &opts).expect("insert");
    let model = JointModel::from_meshes(&femur, &insert, 6.0, FreglyLaw::default()).expect("model");
    // The .osim's neutral AP (femoral origin 8 mm posterior), clear of the insert at 22 mm.
    let q0 = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, -8.0, 22.0);
    bench_model(c, "CAMS-Knee", &model, q0);
}

criterion_group!(benches, bench);
criterion_main!(benches);
