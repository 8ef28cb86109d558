//! Reproducer of the solver stall of `fregly-sensitivity --quick` (analysis 3, IE -0.5 deg,
//! frames 69 and 71 of K5R level walking: SI residual 24 N against 1e-2 N), for the solver work
//! on main. Ignored by default (it prints a diagnosis and needs the synthetic trial, which
//! `fregly-sensitivity` generates on first use); run it with
//!
//! ```text
//! cargo test -p reproductions --release --test fregly_stall -- --ignored --nocapture
//! ```
//!
//! Diagnosis: at 40 deg flexion and 228 N (early swing) only about ten insert elements per
//! compartment are in contact on the quick mesh (1.0 mm femur, 1.8 mm insert elements). Along
//! AA the SI residual is not the single-valley curve of a smooth contact: it has several local
//! minima a few hundredths of a degree apart (the faceted femoral surface sliding over a
//! handful of elements), so Newton's model of the residual is wrong at the scale of the
//! tolerance. The same case on the paper's mesh (0.5 / 0.9 mm) converges in every frame.

use std::path::PathBuf;

use arthro::contact::{
    ContactModel, ContactOptions, FemoralSurface, FreglyLaw, InsertLayer, Thickness,
};
use arthro::data::Trial;
use arthro::geometry::JointCoordinates;
use arthro::geometry::implant::{Implant, Preset};
use arthro::scenarios::{
    ContactJointModel, DriverOptions, FrameTargets, JointForceModel, JointModel, Scenario,
    ScenarioError, SimulatedTrial, SolverOptions, Wrench, frame_targets, simulate_trial,
};
use reproductions::fregly_sensitivity::{axial_and_cop, axial_at_cop};

/// The study's solver settings (fregly_sensitivity::sims::solver_options).
fn options() -> SolverOptions {
    SolverOptions {
        max_iterations: 200,
        force_tolerance: 1e-2,
        moment_tolerance: 1.0,
        ..SolverOptions::default()
    }
}

fn contact(femur_mm: f64, insert_mm: f64) -> ContactModel<FreglyLaw> {
    let mut params = Preset::CruciateRetaining.params();
    params.femur.element_size_mm = femur_mm;
    params.insert.element_size_mm = insert_mm;
    let implant = Implant::build(params).unwrap();
    let layer = InsertLayer::new(
        implant.insert(),
        Thickness::PerElement(implant.insert_thickness_mm().to_vec()),
    )
    .unwrap()
    .with_compartments(implant.insert_compartments())
    .unwrap();
    ContactModel::new(
        layer,
        FemoralSurface::new(implant.femur()).unwrap(),
        FreglyLaw::default(),
    )
    .with_options(ContactOptions {
        parallel: false,
        ..ContactOptions::default()
    })
    .unwrap()
}

fn trial() -> Option<Trial> {
    let cache = datasets_synthetic::generate::default_cache_dir();
    let name = cache.file_name()?.to_string_lossy().into_owned();
    [
        cache.clone(),
        cache.with_file_name(format!("{name}-fregly")),
    ]
    .into_iter()
    .map(|d: PathBuf| d.join("true").join("K5R_level_walking.csv"))
    .find(|p| p.exists())
    .and_then(|p| Trial::read_csv(p).ok())
}

/// The nominal run and analysis 3's IE -0.5 deg run, as fregly-sensitivity builds them.
fn runs(
    model: &JointModel<FreglyLaw>,
    trial: &Trial,
    loads: &[Wrench],
) -> (SimulatedTrial, Vec<JointCoordinates>) {
    let nominal_builder = |k: usize, t: &FrameTargets| -> Result<Scenario, ScenarioError> {
        Ok(Scenario::fregly_load(&FrameTargets {
            loads: loads[k],
            coordinates: t.coordinates,
        }))
    };
    let first = frame_targets(trial).unwrap()[0].coordinates;
    let start = JointCoordinates {
        si: 40.0 - 0.05,
        aa: 0.0,
        ml: 0.0,
        ..first
    };
    let nominal = simulate_trial(
        model,
        trial,
        &nominal_builder,
        &DriverOptions {
            solver: options(),
            start: Some(start),
        },
    )
    .unwrap();
    assert!(nominal.all_converged());
    let nq: Vec<JointCoordinates> = frame_targets(&nominal.output)
        .unwrap()
        .iter()
        .map(|t| t.coordinates)
        .collect();
    let q_of = |k: usize| {
        let mut q = nq[k];
        q.ie -= 0.5f64.to_radians();
        q
    };
    let builder = |k: usize, _t: &FrameTargets| -> Result<Scenario, ScenarioError> {
        Ok(Scenario::fregly_load(&FrameTargets {
            loads: loads[k],
            coordinates: q_of(k),
        }))
    };
    let sim = simulate_trial(
        model,
        &nominal.output,
        &builder,
        &DriverOptions {
            solver: options(),
            start: None,
        },
    )
    .unwrap();
    (sim, nq)
}

#[test]
#[ignore]
fn quick_mesh_stall_has_a_rough_si_residual_along_aa() {
    let Some(trial) = trial() else {
        eprintln!("skipped: no synthetic K5R_level_walking (run fregly-sensitivity once)");
        return;
    };
    let loads: Vec<Wrench> = frame_targets(&trial)
        .unwrap()
        .iter()
        .map(|t| {
            let (a, c) = axial_and_cop(&t.loads).unwrap();
            axial_at_cop(a, c)
        })
        .collect();
    let fine = contact(0.5, 0.9);
    let (sim, _) = runs(&JointModel::new(fine), &trial, &loads);
    println!(
        "paper mesh: {} failed frames of {}",
        sim.failures().len(),
        sim.frames.len()
    );
    let coarse = contact(1.0, 1.8);
    let (sim, _) = runs(&JointModel::new(coarse.clone()), &trial, &loads);
    let failures = sim.failures();
    for f in &failures {
        println!(
            "quick mesh: frame {} {} after {} iterations, {:.3} in {}",
            f.frame,
            f.outcome,
            f.iterations,
            f.worst_residual,
            f.worst_dof.name()
        );
    }
    let Some(first) = failures.first() else {
        println!("the quick mesh converged: the stall is gone");
        return;
    };
    let k = first.frame;
    let q = frame_targets(&sim.output).unwrap()[k].coordinates;
    let mut jm = ContactJointModel::new(&coarse);
    let mut r_si = Vec::new();
    for i in -10..=10 {
        let mut p = q;
        p.aa += f64::from(i) * 0.02f64.to_radians() / 1.4;
        let r = jm.evaluate(&p).unwrap();
        let applied = loads[k].generalized_force(&p.jacobian());
        let c = jm.contact_at(&p).unwrap();
        let v = r.generalized_force[5] + applied[5];
        println!(
            "aa {:+.4} deg: SI residual {v:+8.3} N, active elements {} + {}",
            (p.aa - q.aa).to_degrees(),
            c.medial.active_elements,
            c.lateral.active_elements
        );
        r_si.push(v);
    }
    let minima = (1..r_si.len() - 1)
        .filter(|&i| r_si[i] < r_si[i - 1] && r_si[i] < r_si[i + 1])
        .count();
    println!("local minima of the SI residual along AA: {minima}");
    assert!(minima > 1, "a single valley: the diagnosis does not apply");
}
