//! Solver benches on the parametric ultra-congruent implant with the Fregly law: one LC frame
//! from the previous frame's solution, and a 101-frame LDCS sequence (flexion 0 -> 60 deg,
//! axial load 600 -> 1800 -> 600 N), each frame started from the one before.
//!
//! `cargo bench -p arthro-scenarios --bench solver`

use arthro_contact::{ContactModel, FreglyLaw};
use arthro_geometry::JointCoordinates;
use arthro_geometry::implant::{Implant, ImplantPreset};
use arthro_scenarios::{
    ContactJointModel, FrameStatus, FrameTargets, Scenario, SolverOptions, Wrench, solve_frame,
};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn model() -> (ContactModel<FreglyLaw>, JointCoordinates) {
    let implant = Implant::preset(ImplantPreset::UltraCongruent).expect("preset builds");
    (
        ContactModel::from_implant(&implant, FreglyLaw::default()).expect("contact model"),
        implant.nominal_coordinates(),
    )
}

/// Frame `k` of 101: flexion 0 -> 60 deg, axial 600 -> 1800 -> 600 N, small AP / IE loads.
fn frame(k: usize, nominal: &JointCoordinates) -> FrameTargets {
    let s = k as f64 / 100.0;
    let axial = 600.0 + 1200.0 * (std::f64::consts::PI * s).sin();
    let mut q = *nominal;
    q.fe = (60.0 * s).to_radians();
    FrameTargets {
        loads: Wrench::from_newton_and_newton_metres(
            [0.0, -30.0 * s, -axial],
            [0.0, 1.0, -1.0 + 2.0 * s],
        ),
        coordinates: q,
    }
}

fn bench(c: &mut Criterion) {
    let (m, nominal) = model();
    let opts = SolverOptions::default();

    // One LC frame: frame 51 started from the converged frame 50.
    let mut cm = ContactJointModel::new(&m);
    let mut start = nominal;
    start.si += 0.2;
    let f50 = frame(50, &nominal);
    let prev = solve_frame(&mut cm, &Scenario::lc(&f50), &start, &opts).expect("frame 50");
    assert_eq!(prev.status, FrameStatus::Converged);
    let f51 = frame(51, &nominal);
    c.bench_function("lc frame, ultra-congruent, warm start", |b| {
        b.iter(|| {
            let sol = solve_frame(&mut cm, &Scenario::lc(&f51), &prev.coordinates, &opts)
                .expect("frame 51");
            black_box(sol.iterations)
        })
    });

    let mut group = c.benchmark_group("trial");
    group.sample_size(10);
    group.bench_function("ldcs 101 frames, ultra-congruent", |b| {
        b.iter(|| {
            let mut cm = ContactJointModel::new(&m);
            let mut q = start;
            let mut converged = 0;
            for k in 0..=100 {
                let f = frame(k, &nominal);
                let sol = solve_frame(&mut cm, &Scenario::ldcs(&f), &q, &opts).expect("frame");
                if sol.is_converged() {
                    converged += 1;
                    q = sol.coordinates;
                }
            }
            assert_eq!(converged, 101);
            black_box(q)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
