//! Guo et al. 2024 (papers.md C): the posterior tibial slope (PTS) sweep, joint-level.
//!
//! The part of the paper's COMAK study that a tibiofemoral model with ligaments can answer:
//! the ultra-congruent implant ([`crate::implant`]) with the paper's ligament bundles
//! ([`ligaments`]), flexion prescribed and the other five DOFs under the synthetic K5R walking
//! and squat loads taken in the tibial bone frame ([`model`]), the tibial component rotated
//! about the medio-lateral axis from -5 to 19 deg in 2 deg steps ([`transform`]), 13 models per
//! activity run in parallel ([`arthro::scenarios::simulate_batch`]). Outputs: `sweep.csv`,
//! `spearman.csv` and `bone_frame.csv` ([`tables`]), the SVG figures `figure4_kinematics_cop`,
//! `figure5_contact_forces`, `figure7_contact_moments` and `sweep_summary`, and `report.md`
//! (each finding of the paper beside ours).
//!
//! Muscles, the patella and the patellofemoral joint are not modelled: the paper's findings on
//! the quadriceps, the patellofemoral contact and the patellar tendon cannot be tested here.

mod figures;
mod job;
pub mod ligaments;
pub mod model;
mod report;
mod run;
pub mod tables;
pub mod transform;

use std::path::{Path, PathBuf};

use arthro::data::Trial;
use arthro::geometry::JointCoordinates;

use crate::Error;
use crate::implant::LoadedImplant;
use crate::study::shard::{Record, Shard, ShardFile, read_shards};

pub use crate::study::SimulationFailure;
pub use job::{ACTIVITIES, Job};

/// The sweep of the paper: -5 to 19 deg in 2 deg steps (13 models), deg.
pub const SLOPES_DEG: [f64; 13] = [
    -5.0, -3.0, -1.0, 1.0, 3.0, 5.0, 7.0, 9.0, 11.0, 13.0, 15.0, 17.0, 19.0,
];

/// The slopes of a quick run (our choice: both ends and the baseline), deg.
pub const QUICK_SLOPES_DEG: [f64; 3] = [-5.0, 7.0, 19.0];

/// The ligaments, in table and report order (names of `data/lenhart2015_ligaments.csv`).
pub const LIGAMENTS: [&str; 7] = ["sMCL", "dMCL", "POL", "LCL", "PFL", "pCAP", "ITB"];

/// One activity's input: its label and the filtered right-knee trial.
#[derive(Debug, Clone)]
pub struct ActivityInput {
    /// `walking` or `squat`.
    pub label: &'static str,
    /// Where it came from (for the report).
    pub source: String,
    /// The trial (canonical channels, right knee, low-passed).
    pub trial: Trial,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Simulations run.
    pub simulations: usize,
    /// The simulations with failed frames; the tables use the frames that converged in every
    /// model of the activity, and the run counts as failed.
    pub failures: Vec<SimulationFailure>,
    /// Wall time of the batch, s.
    pub wall_seconds: f64,
    /// Frames solved (all simulations).
    pub frames: usize,
    /// Newton iterations (all simulations).
    pub iterations: usize,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Settings of [`run_study`].
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Slopes, deg (ascending).
    pub slopes_deg: Vec<f64>,
    /// Progress bar on stderr.
    pub progress: bool,
    /// Text about the inputs for the report.
    pub provenance: Vec<String>,
}

/// The study's subcommand, as shard files name it.
pub const STUDY: &str = "tibial-slope";

/// What the sweep's simulations need besides the inputs: the ligament bundles and the nominal
/// pose of the baseline implant.
fn setup(
    inputs: &[ActivityInput],
    params: &arthro::geometry::implant::ImplantParams,
    options: &StudyOptions,
) -> Result<(Vec<ligaments::Bundle>, JointCoordinates), Error> {
    if inputs.is_empty() || options.slopes_deg.len() < 2 {
        return Err(Error::Input(
            "the sweep needs at least one activity and two slopes".into(),
        ));
    }
    let bundles = ligaments::bundles(
        params,
        &transform::SlopeTransform::k5r(transform::BASELINE_SLOPE_DEG),
    )?;
    let nominal = JointCoordinates {
        si: params.femur.distal_radius_mm,
        ..JointCoordinates::default()
    };
    Ok((bundles, nominal))
}

/// Runs the sweep on `inputs` and writes every output into `out`.
///
/// # Errors
/// Unusable inputs, a model that cannot be built, or writing the outputs. Failed frames are
/// not errors: they are listed in [`Outcome::failures`] and the report.
pub fn run_study(
    inputs: &[ActivityInput],
    implant: &LoadedImplant,
    params: &arthro::geometry::implant::ImplantParams,
    options: &StudyOptions,
    out: &Path,
) -> Result<Outcome, Error> {
    let (bundles, nominal) = setup(inputs, params, options)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let (outcomes, wall) = run::simulate(
        inputs,
        &options.slopes_deg,
        implant,
        &bundles,
        nominal,
        options.progress,
        |_| true,
    )?;
    let batch = run::assemble(
        inputs,
        &options.slopes_deg,
        outcomes.into_iter().flatten().collect(),
        wall,
    )?;
    finish(&batch, &bundles, implant, inputs, options, out)
}

/// Runs slice `shard` of the sweep's simulations (activity by activity, slope by slope) and
/// writes their results to `out/shard.json` with `arguments` (recorded for `merge`); returns
/// the simulations run, the study's total, the failures and the file.
///
/// # Errors
/// As [`run_study`].
pub fn run_shard(
    inputs: &[ActivityInput],
    implant: &LoadedImplant,
    params: &arthro::geometry::implant::ImplantParams,
    options: &StudyOptions,
    shard: Shard,
    arguments: Vec<String>,
    out: &Path,
) -> Result<crate::study::shard::ShardOutcome, Error> {
    let (bundles, nominal) = setup(inputs, params, options)?;
    let (outcomes, wall) = run::simulate(
        inputs,
        &options.slopes_deg,
        implant,
        &bundles,
        nominal,
        options.progress,
        |j| shard.owns(j),
    )?;
    let total = outcomes.len();
    let records: Vec<Record<run::JobOutcome>> = outcomes
        .into_iter()
        .enumerate()
        .filter_map(|(job, o)| {
            o.map(|result| Record {
                job,
                seconds: 0.0,
                result,
            })
        })
        .collect();
    let failures = records
        .iter()
        .flat_map(|r| r.result.failures().to_vec())
        .collect();
    let simulations = records.len();
    let file = ShardFile::new(STUDY, arguments, shard, total, vec![wall], records).write(out)?;
    Ok(crate::study::shard::ShardOutcome {
        simulations,
        total,
        failures,
        file,
    })
}

/// Assembles the sweep from its shards (read from `dirs`; this job's arguments are theirs) and
/// writes what [`run_study`] writes; the wall time is the longest shard's.
///
/// # Errors
/// As [`run_study`]; shards that are not one complete split of this sweep.
pub fn merge_study(
    inputs: &[ActivityInput],
    implant: &LoadedImplant,
    params: &arthro::geometry::implant::ImplantParams,
    options: &StudyOptions,
    dirs: &[PathBuf],
    out: &Path,
) -> Result<Outcome, Error> {
    let (bundles, _) = setup(inputs, params, options)?;
    let merged = read_shards::<run::JobOutcome>(STUDY, dirs)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let wall = merged.wall_seconds.first().copied().unwrap_or(0.0);
    let outcomes = merged.results.into_iter().map(|(o, _)| o).collect();
    let batch = run::assemble(inputs, &options.slopes_deg, outcomes, wall)?;
    finish(&batch, &bundles, implant, inputs, options, out)
}

/// Tables, figures, claims and report of the simulated sweep.
fn finish(
    batch: &run::Batch,
    bundles: &[ligaments::Bundle],
    implant: &LoadedImplant,
    inputs: &[ActivityInput],
    options: &StudyOptions,
    out: &Path,
) -> Result<Outcome, Error> {
    let computed = tables::compute(batch);
    let mut files = tables::write_tables(&computed, out)?;
    files.extend(figures::draw(batch, &computed, out)?);
    let claims: Vec<_> = report::findings(batch, &computed)
        .into_iter()
        .map(|(_, k)| k)
        .collect();
    files.push(crate::study::write_claims(out, &claims)?);
    let text = report::render(batch, &computed, bundles, implant, inputs, options);
    files.push(crate::study::write_file(out, "report.md", &text)?);
    Ok(Outcome {
        simulations: inputs.len() * options.slopes_deg.len(),
        failures: batch.failures.clone(),
        wall_seconds: batch.wall_seconds,
        frames: batch.frames,
        iterations: batch.iterations,
        files,
    })
}
