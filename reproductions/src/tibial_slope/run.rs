//! The 26 simulations (13 slopes x 2 activities) through arthro-scenarios' `simulate_batch`,
//! reduced to the per-frame series the tables and figures use.

use std::time::Instant;

use arthro::contact::AnyLaw;
use arthro::data::CanonicalChannel;
use arthro::geometry::JointCoordinates;
use arthro::scenarios::{
    DriverOptions, JointModel, ScenarioBuilder, Series as Out, SimulatedTrial, TrialJob,
    simulate_batch,
};

use crate::study::{SimulationFailure, ligament_tension, series};

use super::ActivityInput;
use super::ligaments::Bundle;
use super::model::{joint_model, scenario, solver_options, start, trial_at_slope};
use super::transform::SlopeTransform;
use crate::Error;
use crate::implant::LoadedImplant;

/// The per-frame series of one simulation (public units: mm, deg, N, N*m), every frame (failed
/// ones included, flagged by `converged`).
#[derive(Debug, Clone, Default)]
pub(crate) struct Series {
    pub ap_mm: Vec<f64>,
    /// The femoral origin's AP position in the tibial bone frame (`y` of `R_BC(s) p`), mm.
    pub ap_bone_mm: Vec<f64>,
    pub ie_deg: Vec<f64>,
    pub cop_medial_ap_mm: Vec<f64>,
    pub cop_lateral_ap_mm: Vec<f64>,
    pub force_ap_n: Vec<f64>,
    pub force_si_n: Vec<f64>,
    pub moment_fe_nm: Vec<f64>,
    pub moment_aa_nm: Vec<f64>,
    pub moment_ie_nm: Vec<f64>,
    /// Summed tension of each ligament (sMCL, ...), in [`super::LIGAMENTS`] order, N.
    pub ligament_n: Vec<Vec<f64>>,
    pub converged: Vec<bool>,
    pub iterations: usize,
}

/// One activity's results: per slope, the series or the error that stopped the simulation.
pub(crate) struct ActivityResults {
    pub label: &'static str,
    pub time_s: Vec<f64>,
    pub per_slope: Vec<Result<Series, String>>,
}

/// The whole batch.
pub(crate) struct Batch {
    pub slopes_deg: Vec<f64>,
    pub activities: Vec<ActivityResults>,
    pub failures: Vec<SimulationFailure>,
    pub wall_seconds: f64,
    pub frames: usize,
    pub iterations: usize,
}

/// The femoral origin's `y` in the bone frame at every frame: the origin `p` of the pose of the
/// output coordinates (component frame), rotated by `R_BC(s)`.
fn ap_in_bone(sim: &SimulatedTrial, slope: &SlopeTransform) -> Vec<f64> {
    let r = slope.bone_from_component();
    sim.coordinates()
        .iter()
        .map(|q| (r * q.to_pose().translation.vector).y)
        .collect()
}

/// The series the tables and figures use, read from the driver's output (every ligament
/// bundle's tension summed per ligament).
fn reduce(
    sim: &SimulatedTrial,
    bundles: &[Bundle],
    slope: &SlopeTransform,
) -> Result<Series, Error> {
    let mut ligament_n = vec![vec![0.0; sim.frames.len()]; super::LIGAMENTS.len()];
    for b in bundles {
        let f = ligament_tension(sim, &b.name)?;
        if let Some(i) = super::LIGAMENTS.iter().position(|l| *l == b.ligament) {
            for (acc, v) in ligament_n[i].iter_mut().zip(f) {
                *acc += v;
            }
        }
    }
    let canonical = |c: CanonicalChannel| series(sim, Out::Canonical(c));
    Ok(Series {
        ap_mm: canonical(CanonicalChannel::Ap)?,
        ap_bone_mm: ap_in_bone(sim, slope),
        ie_deg: canonical(CanonicalChannel::Ie)?,
        cop_medial_ap_mm: series(sim, Out::CopMedialAp)?,
        cop_lateral_ap_mm: series(sim, Out::CopLateralAp)?,
        force_ap_n: canonical(CanonicalChannel::ForceAp)?,
        force_si_n: canonical(CanonicalChannel::ForceSi)?,
        moment_fe_nm: canonical(CanonicalChannel::MomentFe)?,
        moment_aa_nm: canonical(CanonicalChannel::MomentAa)?,
        moment_ie_nm: canonical(CanonicalChannel::MomentIe)?,
        ligament_n,
        converged: sim.frames.iter().map(|f| f.status.is_converged()).collect(),
        iterations: sim.frames.iter().map(|f| f.iterations).sum(),
    })
}

/// Builds the 13 models (one per slope, shared by both activities), the transformed trials,
/// and runs every (activity, slope) pair in parallel.
pub(crate) fn simulate(
    inputs: &[ActivityInput],
    slopes_deg: &[f64],
    implant: &LoadedImplant,
    bundles: &[Bundle],
    nominal: JointCoordinates,
    progress: bool,
) -> Result<Batch, Error> {
    let transforms: Vec<SlopeTransform> =
        slopes_deg.iter().map(|s| SlopeTransform::k5r(*s)).collect();
    let models: Vec<JointModel<AnyLaw>> = transforms
        .iter()
        .map(|t| joint_model(&implant.model, bundles, t))
        .collect::<Result<_, _>>()?;
    let trials: Vec<Vec<arthro::data::Trial>> = inputs
        .iter()
        .map(|a| {
            transforms
                .iter()
                .map(|t| trial_at_slope(&a.trial, t))
                .collect::<Result<Vec<_>, _>>()
        })
        .collect::<Result<_, _>>()?;
    let builder: &dyn ScenarioBuilder = &scenario;
    let mut jobs = Vec::new();
    for (a, input) in inputs.iter().enumerate() {
        for (s, slope) in slopes_deg.iter().enumerate() {
            jobs.push(TrialJob {
                name: format!("{} slope {slope:+} deg", input.label),
                model: &models[s],
                trial: &trials[a][s],
                scenario: builder,
            });
        }
    }
    // The solver sets the prescribed flexion itself; every job starts at the nominal pose.
    let options = DriverOptions {
        solver: solver_options(),
        start: Some(start(nominal, 0.0)),
    };
    let bar = crate::study::progress_bar(jobs.len(), "tibial slope", progress);
    let t0 = Instant::now();
    let results = simulate_batch(&jobs, &options, &|| bar.inc(1));
    bar.finish_and_clear();
    let wall_seconds = t0.elapsed().as_secs_f64();

    let mut failures = Vec::new();
    let mut activities = Vec::new();
    let mut frames = 0;
    let mut iterations = 0;
    let mut it = results.into_iter();
    for input in inputs {
        let mut per_slope = Vec::new();
        for slope in slopes_deg {
            let r = it
                .next()
                .ok_or_else(|| Error::Input("the batch lost a result".into()))?;
            let name = format!("{} slope {slope:+} deg", input.label);
            let entry = match r {
                Ok(sim) => {
                    failures.extend(SimulationFailure::of_unconverged(name.clone(), &sim));
                    frames += sim.frames.len();
                    let s = reduce(&sim, bundles, &SlopeTransform::k5r(*slope));
                    match &s {
                        Ok(x) => iterations += x.iterations,
                        // Never silently dropped: an unreadable output counts as a failure.
                        Err(e) => failures.push(SimulationFailure::unreadable(name, &sim, e)),
                    }
                    s.map_err(|e| e.to_string())
                }
                Err(e) => {
                    failures.push(SimulationFailure::not_run(name, input.trial.len(), &e));
                    Err(e.to_string())
                }
            };
            per_slope.push(entry);
        }
        activities.push(ActivityResults {
            label: input.label,
            time_s: input.trial.time_s().to_vec(),
            per_slope,
        });
    }
    Ok(Batch {
        slopes_deg: slopes_deg.to_vec(),
        activities,
        failures,
        wall_seconds,
        frames,
        iterations,
    })
}
