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

mod common;

use arthro_contact::FreglyLaw;
use arthro_data::CanonicalChannel as C;
use arthro_geometry::JointCoordinates;
use arthro_scenarios::{
    DriverOptions, JointModel, ScenarioPreset, frame_targets, simulate_trial, solve_frame,
};
use common::trial::{CAMS_DIR, cams_knee, trial, ultra_congruent};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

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
    let (model, q0) = ultra_congruent();
    bench_model(c, "ultra-congruent", &model, q0);
    match cams_knee() {
        Some((model, q0)) => bench_model(c, "CAMS-Knee", &model, q0),
        None => println!("CAMS-Knee surfaces not found in {CAMS_DIR}: skipped"),
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
