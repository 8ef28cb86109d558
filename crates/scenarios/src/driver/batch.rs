//! Independent trials in parallel, with progress told through a callback.

use arthro_contact::PressureLaw;
use arthro_data::Trial;
use rayon::prelude::*;

use super::DriverOptions;
use super::output::SimulatedTrial;
use super::{ScenarioBuilder, run};
use crate::error::ScenarioError;
use crate::joint_model::JointModel;

/// One job of a batch: a model, a trial and a scenario, with a name for messages.
pub struct TrialJob<'a, L> {
    /// The job's name (in error messages and [`SimulatedTrial::name`]).
    pub name: String,
    /// The joint model.
    pub model: &'a JointModel<L>,
    /// The input trial.
    pub trial: &'a Trial,
    /// How each frame is controlled.
    pub scenario: &'a dyn ScenarioBuilder,
}

/// Told of a batch's progress: [`Progress::job_started`] and [`Progress::job_done`] are called
/// with the job's index in the batch, from the worker thread that runs it (jobs run in any
/// order). The library itself prints nothing; a terminal progress bar lives in the application
/// (the reproductions wrap indicatif's bar in this trait), which may also time each job.
///
/// Implemented by closures `Fn()` (called once per finished job) and by `()` (ignores
/// progress).
pub trait Progress: Sync {
    /// Job `job` (0-based index into the batch) is about to start. Does nothing by default.
    fn job_started(&self, job: usize) {
        let _ = job;
    }

    /// Job `job` (0-based index into the batch) has finished.
    fn job_done(&self, job: usize);
}

impl Progress for () {
    fn job_done(&self, _job: usize) {}
}

impl<F: Fn() + Sync> Progress for F {
    fn job_done(&self, _job: usize) {
        self()
    }
}

/// Runs `jobs` in parallel on the current rayon thread pool; the results come back in input
/// order and do not depend on the number of threads. `progress` is told of each finished job
/// ([`Progress`]; pass `&()` to ignore it).
///
/// ```
/// use std::sync::atomic::{AtomicUsize, Ordering};
/// use arthro_contact::FreglyLaw;
/// use arthro_data::{CanonicalChannel, Trial};
/// use arthro_geometry::{Implant, ImplantParams};
/// use arthro_scenarios::{DriverOptions, JointModel, ScenarioPreset, TrialJob, simulate_batch};
///
/// let implant = Implant::build(ImplantParams::ultra_congruent().with_element_size(2.0))?;
/// let model = JointModel::from_implant(&implant, FreglyLaw::default())?;
/// let mut trial = Trial::new(vec![0.0, 0.1])?;
/// for c in CanonicalChannel::ALL {
///     let v = match c {
///         CanonicalChannel::Si => vec![37.2; 2],
///         CanonicalChannel::ForceSi => vec![-1000.0; 2],
///         _ => vec![0.0; 2],
///     };
///     trial = trial.with_canonical(c, v)?;
/// }
/// let jobs: Vec<TrialJob<'_, FreglyLaw>> = (0..2)
///     .map(|i| TrialJob { name: format!("job {i}"), model: &model, trial: &trial, scenario: &ScenarioPreset::Lc })
///     .collect();
/// let done = AtomicUsize::new(0);
/// let results = simulate_batch(&jobs, &DriverOptions::default(), &|| {
///     done.fetch_add(1, Ordering::Relaxed);
/// });
/// assert_eq!(done.load(Ordering::Relaxed), 2);
/// assert!(results.iter().all(|r| r.as_ref().is_ok_and(|s| s.all_converged())));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate_batch<L: PressureLaw, P: Progress + ?Sized>(
    jobs: &[TrialJob<'_, L>],
    options: &DriverOptions,
    progress: &P,
) -> Vec<Result<SimulatedTrial, ScenarioError>> {
    jobs.par_iter()
        .enumerate()
        .map(|(i, job)| {
            progress.job_started(i);
            let result = run(
                job.name.clone(),
                job.model,
                job.trial,
                job.scenario,
                options,
            );
            progress.job_done(i);
            result
        })
        .collect()
}
