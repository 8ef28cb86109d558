//! The LDCS paper (papers.md A): load control (LC), displacement control (DC) and combined
//! load and displacement control with springs (LDCS) on every trial, compared with the
//! measured (and, for synthetic data, the true) loads and kinematics.
//!
//! Pipeline: read the trials ([`load_trials`]) -> low-pass both loads and kinematics
//! ([`FilterReading`]) -> the three presets of arthro-scenarios on every trial, in parallel
//! over (trial, scenario) pairs -> the tables, figures and report of issue 9 in the output
//! directory ([`run_study`]). Nothing here computes mechanics: the solver, the contact, the
//! filters and the metrics are the library crates'.

mod figures;
mod inputs;
mod job;
mod report;
mod run;
mod tables;

use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

use arthro::contact::AnyLaw;
use arthro::scenarios::driver::trial_name;
use arthro::scenarios::{Progress, ScenarioPreset, TrialJob, simulate_batch};

use crate::Error;
use crate::implant::LoadedImplant;
pub use crate::study::shard::ShardOutcome;
use crate::study::shard::{Merged, Record, Shard, ShardFile};

pub use crate::study::SimulationFailure;
pub use inputs::{TrialInput, load_trials};
pub use job::{Job, QUICK_TRIALS};

/// The three scenarios of the paper's Table 1, in report order.
pub const SCENARIOS: [ScenarioPreset; 3] =
    [ScenarioPreset::Lc, ScenarioPreset::Dc, ScenarioPreset::Ldcs];

/// Column label of a scenario in the tables: `LC`, `DC`, `LDCS`.
pub fn label(preset: ScenarioPreset) -> &'static str {
    match preset {
        ScenarioPreset::Lc => "LC",
        ScenarioPreset::Dc => "DC",
        ScenarioPreset::Ldcs => "LDCS",
        ScenarioPreset::FreglyDisplacement => "FreglyDisplacement",
        ScenarioPreset::FreglyLoad => "FreglyLoad",
    }
}

/// Which reading of the paper's "4th-order Butterworth, 6 Hz cut-off" filters the inputs
/// (arthro-signal's [`arthro::signal::ZeroLagDesign`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilterReading {
    /// `butter(4, 6 Hz)` run forward and backward (`sosfiltfilt`): the literal reading, a
    /// 4th-order design at 6 Hz (whole filter -3 dB at 5.39 Hz at 100 Hz). The default.
    Scipy,
    /// A 2nd-order design run twice with Winter's cut-off correction (whole filter 4th order,
    /// -3 dB at exactly 6 Hz).
    Winter,
}

impl FilterReading {
    /// The arthro-signal design of this reading (4th order).
    pub fn design(self) -> arthro::signal::ZeroLagDesign {
        match self {
            Self::Scipy => arthro::signal::ZeroLagDesign::ScipyOrder(4),
            Self::Winter => arthro::signal::ZeroLagDesign::WinterCorrected { order_total: 4 },
        }
    }

    /// `scipy` or `winter`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Scipy => "scipy",
            Self::Winter => "winter",
        }
    }
}

impl FromStr for FilterReading {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "scipy" => Ok(Self::Scipy),
            "winter" => Ok(Self::Winter),
            other => Err(Error::Input(format!(
                "filter {other:?}: expected scipy or winter"
            ))),
        }
    }
}

/// The low-pass cut-off of the paper, Hz (papers.md A, "Data and processing").
pub const CUTOFF_HZ: f64 = 6.0;

/// Timing of one scenario over all trials.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioTiming {
    /// Scenario label.
    pub scenario: &'static str,
    /// Frames solved.
    pub frames: usize,
    /// Newton iterations.
    pub iterations: usize,
    /// CPU time summed over the simulations of this scenario, s (they run in parallel).
    pub cpu_seconds: f64,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Simulations run (trials x scenarios, sensitivity runs included).
    pub simulations: usize,
    /// The failed ones; the tables leave them out, and the run counts as failed.
    pub failures: Vec<SimulationFailure>,
    /// Per-scenario timing of the main run.
    pub timing: Vec<ScenarioTiming>,
    /// Wall time of the simulations of the main run, s.
    pub wall_seconds: f64,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Settings of [`run_study`].
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Filter reading.
    pub filter: FilterReading,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// The trial whose AP CoP and PSD are drawn in Figure 3 (by name); `None`: the first
    /// level-walking trial, else the first trial.
    pub figure3_trial: Option<String>,
    /// Text about the inputs for the report (data source, implant, mesh).
    pub provenance: Vec<String>,
    /// Coulomb friction coefficient of the analysis model's contact (regularised,
    /// arthro-contact's `Friction` with its default elastic slip); 0: frictionless.
    pub friction: f64,
}

/// The simulations of one data set: per trial, per scenario, the outputs or the failure.
pub(crate) struct Batch {
    pub trials: Vec<TrialInput>,
    /// `results[trial][scenario]`.
    pub results: Vec<Vec<Result<run::Simulated, SimulationFailure>>>,
    pub timing: Vec<ScenarioTiming>,
    pub wall_seconds: f64,
}

/// A data set ready to simulate: the filtered trials and the study's (trial, scenario) jobs,
/// trial by trial and in [`SCENARIOS`] order within a trial.
pub(crate) struct Planned {
    trials: Vec<TrialInput>,
    jobs: Vec<(usize, usize)>,
}

/// Filters `trials` and lists their jobs.
pub(crate) fn plan(trials: Vec<TrialInput>, options: &StudyOptions) -> Result<Planned, Error> {
    let trials: Vec<TrialInput> = trials
        .into_iter()
        .map(|t| t.filtered(options.filter))
        .collect::<Result<_, _>>()?;
    let jobs = (0..trials.len())
        .flat_map(|t| (0..SCENARIOS.len()).map(move |s| (t, s)))
        .collect();
    Ok(Planned { trials, jobs })
}

/// One simulation's result and the CPU seconds it took.
type JobResult = (Result<run::Simulated, SimulationFailure>, f64);

/// Runs the jobs of `planned` that `selected` picks (by their index in the plan), in parallel;
/// returns their results in plan order (`None` for the others) and the wall time, s. The
/// results do not depend on the thread count (each simulation is serial and independent).
fn simulate_jobs(
    planned: &Planned,
    implant: &LoadedImplant,
    options: &StudyOptions,
    what: &str,
    selected: impl Fn(usize) -> bool,
) -> Result<(Vec<Option<JobResult>>, f64), Error> {
    // One joint model for the batch: the driver gives each simulation its own contact cache.
    let friction = arthro::contact::Friction::coulomb(options.friction)
        .map_err(|e| Error::Input(format!("--friction: {e}")))?;
    let model = arthro::scenarios::JointModel::new(implant.model.clone()).with_friction(friction);
    let chosen: Vec<usize> = (0..planned.jobs.len()).filter(|&j| selected(j)).collect();
    let batch: Vec<TrialJob<'_, AnyLaw>> = chosen
        .iter()
        .map(|&j| {
            let (t, s) = planned.jobs[j];
            TrialJob {
                name: trial_name(&planned.trials[t].measured),
                model: &model,
                trial: &planned.trials[t].measured,
                scenario: &SCENARIOS[s],
            }
        })
        .collect();
    let clock = JobClock::new(chosen.len(), what, options.progress);
    let start = Instant::now();
    let outputs = simulate_batch(&batch, &run::driver_options(), &clock);
    clock.bar.finish_and_clear();
    let wall_seconds = start.elapsed().as_secs_f64();
    let mut results: Vec<Option<JobResult>> = (0..planned.jobs.len()).map(|_| None).collect();
    for ((r, secs), &j) in outputs.into_iter().zip(clock.seconds()).zip(&chosen) {
        let (t, s) = planned.jobs[j];
        let trial = &planned.trials[t];
        let name = format!("{} {}", trial.name, label(SCENARIOS[s]));
        results[j] = Some((run::reduce(name, trial.measured.len(), r), secs));
    }
    Ok((results, wall_seconds))
}

/// The batch of `planned` from every job's result (plan order).
fn assemble(planned: Planned, done: Vec<JobResult>, wall_seconds: f64) -> Batch {
    let mut timing: Vec<ScenarioTiming> = SCENARIOS
        .iter()
        .map(|p| ScenarioTiming {
            scenario: label(*p),
            frames: 0,
            iterations: 0,
            cpu_seconds: 0.0,
        })
        .collect();
    let mut results: Vec<Vec<_>> = (0..planned.trials.len()).map(|_| Vec::new()).collect();
    for (&(t, s), (r, secs)) in planned.jobs.iter().zip(done) {
        timing[s].cpu_seconds += secs;
        if let Ok(sim) = &r {
            timing[s].frames += sim.frames;
            timing[s].iterations += sim.iterations;
        }
        results[t].push(r);
    }
    Batch {
        trials: planned.trials,
        results,
        timing,
        wall_seconds,
    }
}

/// Filters `trials` and runs the three scenarios on each, in parallel over (trial, scenario).
pub(crate) fn simulate_all(
    trials: Vec<TrialInput>,
    implant: &LoadedImplant,
    options: &StudyOptions,
    what: &str,
) -> Result<Batch, Error> {
    let planned = plan(trials, options)?;
    let (results, wall) = simulate_jobs(&planned, implant, options, what, |_| true)?;
    let done = results.into_iter().flatten().collect();
    Ok(assemble(planned, done, wall))
}

/// The batch's progress bar and the time each simulation took (seconds from its start to its
/// end on its worker thread: the CPU time of a serial simulation).
struct JobClock {
    bar: indicatif::ProgressBar,
    started: Vec<std::sync::Mutex<Option<Instant>>>,
    seconds: Vec<std::sync::Mutex<f64>>,
}

impl JobClock {
    fn new(len: usize, what: &str, progress: bool) -> Self {
        Self {
            bar: crate::study::progress_bar(len, what, progress),
            started: (0..len).map(|_| std::sync::Mutex::new(None)).collect(),
            seconds: (0..len).map(|_| std::sync::Mutex::new(0.0)).collect(),
        }
    }

    fn seconds(&self) -> Vec<f64> {
        self.seconds
            .iter()
            .map(|s| *s.lock().unwrap_or_else(std::sync::PoisonError::into_inner))
            .collect()
    }
}

impl Progress for JobClock {
    fn job_started(&self, job: usize) {
        if let Some(s) = self.started.get(job) {
            *s.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(Instant::now());
        }
    }

    fn job_done(&self, job: usize) {
        let t0 = self
            .started
            .get(job)
            .and_then(|s| *s.lock().unwrap_or_else(std::sync::PoisonError::into_inner));
        if let (Some(t0), Some(s)) = (t0, self.seconds.get(job)) {
            *s.lock().unwrap_or_else(std::sync::PoisonError::into_inner) =
                t0.elapsed().as_secs_f64();
        }
        self.bar.inc(1);
    }
}

fn has_complete(batch: &Batch) -> bool {
    batch.results.iter().any(|r| r.iter().all(Result::is_ok))
}

pub(crate) fn failures(batch: &Batch) -> Vec<SimulationFailure> {
    batch
        .results
        .iter()
        .flatten()
        .filter_map(|r| r.as_ref().err().cloned())
        .collect()
}

/// Runs the study on `trials` (the main data set) and, for each `(scale, trials)` of
/// `sensitivity`, on the same trials at that kinematic error scale; writes the tables, figures,
/// `claims.csv` and the report into `out`.
///
/// # Errors
/// Unusable inputs (missing channels, uneven sampling, no trials), or writing the outputs.
/// Failed simulations are not errors: they are listed in [`Outcome::failures`] and the report.
pub fn run_study(
    trials: Vec<TrialInput>,
    sensitivity: Vec<(f64, Vec<TrialInput>)>,
    implant: &LoadedImplant,
    options: &StudyOptions,
    out: &Path,
) -> Result<Outcome, Error> {
    if trials.is_empty() {
        return Err(Error::Input("no trials to simulate".into()));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let main = simulate_all(trials, implant, options, "lc/dc/ldcs")?;
    let mut extra = Vec::new();
    for (scale, trials) in sensitivity {
        let batch = simulate_all(trials, implant, options, &format!("error x{scale}"))?;
        extra.push((scale, batch));
    }
    finish(main, extra, implant, options, out)
}

/// The study's batches in simulation-number order: the main data set, then each sensitivity
/// scale, each planned ([`plan`]).
fn plan_all(
    trials: Vec<TrialInput>,
    sensitivity: Vec<(f64, Vec<TrialInput>)>,
    options: &StudyOptions,
) -> Result<Vec<(Option<f64>, Planned)>, Error> {
    if trials.is_empty() {
        return Err(Error::Input("no trials to simulate".into()));
    }
    let mut plans = vec![(None, plan(trials, options)?)];
    for (scale, t) in sensitivity {
        plans.push((Some(scale), plan(t, options)?));
    }
    Ok(plans)
}

/// Runs slice `shard` of the study's simulations (numbered as [`crate::study::shard`] says)
/// and writes their results to `out/shard.json`, with `arguments` (the study's arguments,
/// recorded for `merge`).
///
/// # Errors
/// As [`run_study`].
pub fn run_shard(
    trials: Vec<TrialInput>,
    sensitivity: Vec<(f64, Vec<TrialInput>)>,
    implant: &LoadedImplant,
    options: &StudyOptions,
    shard: Shard,
    arguments: Vec<String>,
    out: &Path,
) -> Result<ShardOutcome, Error> {
    let plans = plan_all(trials, sensitivity, options)?;
    let total: usize = plans.iter().map(|(_, p)| p.jobs.len()).sum();
    let (mut offset, mut records, mut walls, mut failures) =
        (0, Vec::new(), Vec::new(), Vec::new());
    for (scale, planned) in &plans {
        let what = match scale {
            None => format!("lc/dc/ldcs shard {}/{}", shard.index, shard.count),
            Some(s) => format!("error x{s} shard {}/{}", shard.index, shard.count),
        };
        let (results, wall) =
            simulate_jobs(planned, implant, options, &what, |j| shard.owns(offset + j))?;
        walls.push(wall);
        for (j, r) in results.into_iter().enumerate() {
            if let Some((result, secs)) = r {
                if let Err(f) = &result {
                    let mut f = f.clone();
                    if let Some(s) = scale {
                        f.simulation = format!("{} (error x{s})", f.simulation);
                    }
                    failures.push(f);
                }
                records.push(Record {
                    job: offset + j,
                    seconds: secs,
                    result,
                });
            }
        }
        offset += planned.jobs.len();
    }
    let simulations = records.len();
    let file = ShardFile::new(STUDY, arguments, shard, total, walls, records).write(out)?;
    Ok(ShardOutcome {
        simulations,
        total,
        failures,
        file,
    })
}

/// Assembles the study from its shards' results (`merged`, whose arguments gave `trials`,
/// `sensitivity` and `options`) and writes what [`run_study`] writes into `out`; the report's
/// wall time is the longest shard's.
///
/// # Errors
/// As [`run_study`]; a merged set whose simulations do not match the plan.
pub(crate) fn merge_study(
    trials: Vec<TrialInput>,
    sensitivity: Vec<(f64, Vec<TrialInput>)>,
    implant: &LoadedImplant,
    options: &StudyOptions,
    merged: Merged<Result<run::Simulated, SimulationFailure>>,
    out: &Path,
) -> Result<Outcome, Error> {
    let plans = plan_all(trials, sensitivity, options)?;
    let total: usize = plans.iter().map(|(_, p)| p.jobs.len()).sum();
    if merged.results.len() != total {
        return Err(Error::Input(format!(
            "the shards hold {} simulations, the study with their arguments has {total}",
            merged.results.len()
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut results = merged.results.into_iter();
    let mut batches = Vec::new();
    for (k, (scale, planned)) in plans.into_iter().enumerate() {
        let done: Vec<JobResult> = results.by_ref().take(planned.jobs.len()).collect();
        let wall = merged.wall_seconds.get(k).copied().unwrap_or(0.0);
        batches.push((scale, assemble(planned, done, wall)));
    }
    let mut batches = batches.into_iter();
    let Some((_, main)) = batches.next() else {
        return Err(Error::Input("no trials to simulate".into()));
    };
    let extra = batches
        .map(|(scale, b)| (scale.unwrap_or(1.0), b))
        .collect();
    finish(main, extra, implant, options, out)
}

/// The study's subcommand, as shard files name it.
pub const STUDY: &str = "lc-dc-ldcs";

/// Tables, figures, claims and report of the simulated batches.
fn finish(
    main: Batch,
    extra: Vec<(f64, Batch)>,
    implant: &LoadedImplant,
    options: &StudyOptions,
    out: &Path,
) -> Result<Outcome, Error> {
    let mut all_failures = failures(&main);
    let mut simulations = main.trials.len() * SCENARIOS.len();
    for (scale, batch) in &extra {
        simulations += batch.trials.len() * SCENARIOS.len();
        all_failures.extend(failures(batch).into_iter().map(|mut f| {
            f.simulation = format!("{} (error x{scale})", f.simulation);
            f
        }));
    }
    // Only the main batch decides whether there is anything to tabulate: failures of the
    // sensitivity batches are reported but must not suppress the main tables (they did, when the
    // count of all failures was compared with the size of the main batch).
    if !has_complete(&main) {
        // Nothing to tabulate: report the failures, write no tables.
        return Ok(Outcome {
            simulations,
            failures: all_failures,
            timing: main.timing.clone(),
            wall_seconds: main.wall_seconds,
            files: Vec::new(),
        });
    }
    let computed = tables::compute(&main, &extra, options)?;
    let mut files = tables::write(&computed, out)?;
    files.extend(figures::draw(&computed, implant, out)?);
    files.push(crate::study::write_claims(
        out,
        &report::claims(&computed).0,
    )?);
    let report = report::render(&computed, &main, implant, options, &all_failures);
    files.push(crate::study::write_file(out, "report.md", &report)?);
    Ok(Outcome {
        simulations,
        failures: all_failures,
        timing: main.timing.clone(),
        wall_seconds: main.wall_seconds,
        files,
    })
}
