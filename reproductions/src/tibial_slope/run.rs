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

use serde::{Deserialize, Serialize};

use crate::study::shard::bits;
use crate::study::{SimulationFailure, ligament_tension, series};

use super::ActivityInput;
use super::ligaments::Bundle;
use super::model::{joint_model, scenario, solver_options, start, trial_at_slope};
use super::transform::SlopeTransform;
use crate::Error;
use crate::implant::LoadedImplant;

/// The per-frame series of one simulation (public units: mm, deg, N, N*m), every frame (failed
/// ones included, flagged by `converged`); a shard stores them as bits
/// ([`crate::study::shard`]).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub(crate) struct Series {
    #[serde(with = "bits::vec")]
    pub ap_mm: Vec<f64>,
    /// The femoral origin's AP position in the tibial bone frame (`y` of `R_BC(s) p`), mm.
    #[serde(with = "bits::vec")]
    pub ap_bone_mm: Vec<f64>,
    #[serde(with = "bits::vec")]
    pub ie_deg: Vec<f64>,
    #[serde(with = "bits::vec")]
    pub cop_medial_ap_mm: Vec<f64>,
    #[serde(with = "bits::vec")]
    pub cop_lateral_ap_mm: Vec<f64>,
    #[serde(with = "bits::vec")]
    pub force_ap_n: Vec<f64>,
    #[serde(with = "bits::vec")]
    pub force_si_n: Vec<f64>,
    #[serde(with = "bits::vec")]
    pub moment_fe_nm: Vec<f64>,
    #[serde(with = "bits::vec")]
    pub moment_aa_nm: Vec<f64>,
    #[serde(with = "bits::vec")]
    pub moment_ie_nm: Vec<f64>,
    /// Summed tension of each ligament (sMCL, ...), in [`super::LIGAMENTS`] order, N.
    #[serde(with = "bits::vecs")]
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

/// One simulation reduced: its series (or why there are none), its failures (unconverged
/// frames, an output that could not be read, a job the driver refused), frames and Newton
/// iterations. What a shard stores of each simulation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct JobOutcome {
    entry: Result<Series, String>,
    failures: Vec<SimulationFailure>,
    frames: usize,
    iterations: usize,
}

impl JobOutcome {
    /// The simulation's failures.
    pub fn failures(&self) -> &[SimulationFailure] {
        &self.failures
    }
}

/// The simulations in study order: activity by activity, slope by slope within an activity.
pub(crate) fn job_count(inputs: &[ActivityInput], slopes_deg: &[f64]) -> usize {
    inputs.len() * slopes_deg.len()
}

fn job_name(input: &ActivityInput, slope: f64) -> String {
    format!("{} slope {slope:+} deg", input.label)
}

/// Builds the 13 models (one per slope, shared by both activities), the transformed trials,
/// and runs the (activity, slope) pairs that `selected` picks (by their number in
/// [`job_count`]'s order) in parallel; returns each picked one's outcome (`None` for the
/// others) and the wall time, s.
pub(crate) fn simulate(
    inputs: &[ActivityInput],
    slopes_deg: &[f64],
    implant: &LoadedImplant,
    bundles: &[Bundle],
    nominal: JointCoordinates,
    progress: bool,
    selected: impl Fn(usize) -> bool,
) -> Result<(Vec<Option<JobOutcome>>, f64), Error> {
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
    let mut picked = Vec::new();
    for (a, input) in inputs.iter().enumerate() {
        for (s, slope) in slopes_deg.iter().enumerate() {
            let number = a * slopes_deg.len() + s;
            if !selected(number) {
                continue;
            }
            picked.push((number, a, s));
            jobs.push(TrialJob {
                name: job_name(input, *slope),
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
    let mut outcomes: Vec<Option<JobOutcome>> =
        (0..job_count(inputs, slopes_deg)).map(|_| None).collect();
    for (r, &(number, a, s)) in results.into_iter().zip(&picked) {
        let (input, slope) = (&inputs[a], slopes_deg[s]);
        let name = job_name(input, slope);
        let mut failures = Vec::new();
        let (entry, frames, iterations) = match r {
            Ok(sim) => {
                failures.extend(SimulationFailure::of_unconverged(name.clone(), &sim));
                let s = reduce(&sim, bundles, &SlopeTransform::k5r(slope));
                let iterations = s.as_ref().map_or(0, |x| x.iterations);
                // Never silently dropped: an unreadable output counts as a failure.
                if let Err(e) = &s {
                    failures.push(SimulationFailure::unreadable(name, &sim, e));
                }
                (s.map_err(|e| e.to_string()), sim.frames.len(), iterations)
            }
            Err(e) => {
                failures.push(SimulationFailure::not_run(name, input.trial.len(), &e));
                (Err(e.to_string()), 0, 0)
            }
        };
        outcomes[number] = Some(JobOutcome {
            entry,
            failures,
            frames,
            iterations,
        });
    }
    Ok((outcomes, wall_seconds))
}

/// The batch from every simulation's outcome, in [`job_count`]'s order.
pub(crate) fn assemble(
    inputs: &[ActivityInput],
    slopes_deg: &[f64],
    outcomes: Vec<JobOutcome>,
    wall_seconds: f64,
) -> Result<Batch, Error> {
    if outcomes.len() != job_count(inputs, slopes_deg) {
        return Err(Error::Input(format!(
            "{} simulation results for {} simulations",
            outcomes.len(),
            job_count(inputs, slopes_deg)
        )));
    }
    let mut failures = Vec::new();
    let mut activities = Vec::new();
    let mut frames = 0;
    let mut iterations = 0;
    let mut it = outcomes.into_iter();
    for input in inputs {
        let mut per_slope = Vec::new();
        for _ in slopes_deg {
            let o = it
                .next()
                .ok_or_else(|| Error::Input("the batch lost a result".into()))?;
            failures.extend(o.failures);
            frames += o.frames;
            iterations += o.iterations;
            per_slope.push(o.entry);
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
