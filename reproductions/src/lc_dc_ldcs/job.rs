//! The `lc-dc-ldcs` command: where the trials and the implant come from, then [`run_study`].

use std::path::{Path, PathBuf};

use super::inputs::load_trial_dirs;
use super::run::Simulated;
use super::{
    FilterReading, Outcome, STUDY, ShardOutcome, StudyOptions, TrialInput, load_trials,
    merge_study, run_shard, run_study,
};
use crate::Error;
use crate::implant::{ElementSizes, ImplantSource, LoadedImplant, load};
use crate::study::SimulationFailure;
use crate::study::shard::{Shard, read_shards};
use datasets_synthetic as synth;
use synth::generate::default_cache_dir;

/// The command's settings (see `reproductions lc-dc-ldcs --help`).
#[derive(Debug, Clone)]
pub struct Job {
    /// Output directory.
    pub out: PathBuf,
    /// Implant.
    pub implant: ImplantSource,
    /// Trial directory (`DIR/measured`, `DIR/true`, or `DIR/*.csv`); `None`: the synthetic
    /// data set of datasets-synthetic, generated into its cache on first use.
    pub data: Option<PathBuf>,
    /// Kinematic error scales of the sensitivity study (synthetic data only).
    pub error_scales: Vec<f64>,
    /// Reduced run: few trials, coarse mesh.
    pub quick: bool,
    /// Filter reading.
    pub filter: FilterReading,
    /// Progress bar on stderr.
    pub progress: bool,
    /// Coulomb friction coefficient of the analysis model's contact (0: frictionless; the
    /// paper's FE model used 0.04).
    pub friction: f64,
}

/// Trials of the quick run (our choice: one walking, one squat, one left knee), by file stem.
pub const QUICK_TRIALS: [&str; 3] = ["K5R_level_walking", "K5R_squat", "K1L_stair_descent"];

const QUICK_SYNTHETIC: [(&str, synth::Activity); 3] = [
    ("K5R", synth::Activity::LevelWalking),
    ("K5R", synth::Activity::Squat),
    ("K1L", synth::Activity::StairDescent),
];

fn keep_quick(trials: Vec<TrialInput>) -> Vec<TrialInput> {
    let kept: Vec<TrialInput> = trials
        .iter()
        .filter(|t| QUICK_TRIALS.contains(&t.name.as_str()))
        .cloned()
        .collect();
    if kept.is_empty() {
        trials.into_iter().take(QUICK_TRIALS.len()).collect()
    } else {
        kept
    }
}

/// The synthetic data set's directory in `cache` (the quick trials only in a `-quick`
/// sibling) and its options at kinematic error scale `scale`.
fn synthetic_options(cache: &Path, scale: f64, quick: bool) -> (PathBuf, synth::Options) {
    let mut options = synth::Options {
        error: synth::ErrorModel::with_kinematic_scale(scale),
        ..synth::Options::default()
    };
    let mut dir = cache.to_path_buf();
    if quick {
        options.only = Some(QUICK_SYNTHETIC.to_vec());
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        dir = dir.with_file_name(format!("{name}-quick"));
    }
    (dir, options)
}

/// The true and measured trial directories of the synthetic data set at kinematic error
/// scale `scale` (1: the generator's default data set, `dir/true` and `dir/measured`; others
/// share `dir/true` and have `dir/measured-kinematic-x<scale>`). Generated on first use
/// (datasets-synthetic's stamps decide): the truth once, each scale's measurements from it.
fn synthetic(cache: &Path, scale: f64, quick: bool) -> Result<synth::DatasetDirs, Error> {
    let (dir, options) = synthetic_options(cache, scale, quick);
    Ok(synth::ensure_measured(&dir, &options)?)
}

fn require_dir(dir: &Path) -> Result<(), Error> {
    if dir.is_dir() {
        Ok(())
    } else {
        Err(Error::Input(format!("{}: not a directory", dir.display())))
    }
}

/// The study's inputs: the main trials, the sensitivity batches, the implant and the options.
struct Inputs {
    trials: Vec<TrialInput>,
    sensitivity: Vec<(f64, Vec<TrialInput>)>,
    implant: LoadedImplant,
    options: StudyOptions,
}

impl Job {
    /// Runs the job: loads the implant and the trials, runs the study, writes the outputs.
    ///
    /// # Errors
    /// As [`run_study`], and loading the implant or the trials.
    pub fn run(&self) -> Result<Outcome, Error> {
        let i = self.inputs()?;
        run_study(i.trials, i.sensitivity, &i.implant, &i.options, &self.out)
    }

    /// Runs slice `shard` of the study and writes its results to `out/shard.json`
    /// ([`crate::study::shard`]), recording `arguments` (the study's command-line arguments:
    /// `reproductions merge` runs the study's assembly with them).
    ///
    /// # Errors
    /// As [`Job::run`].
    pub fn run_shard(&self, shard: Shard, arguments: Vec<String>) -> Result<ShardOutcome, Error> {
        let i = self.inputs()?;
        run_shard(
            i.trials,
            i.sensitivity,
            &i.implant,
            &i.options,
            shard,
            arguments,
            &self.out,
        )
    }

    /// Assembles the study from the shards in `dirs` (this job built from the arguments they
    /// recorded: `crate::study::shard::recorded`) into `out`.
    ///
    /// # Errors
    /// As [`Job::run`]; shards that are not one complete split of this study.
    pub fn merge(&self, dirs: &[PathBuf]) -> Result<Outcome, Error> {
        let merged = read_shards::<Result<Simulated, SimulationFailure>>(STUDY, dirs)?;
        let i = self.inputs()?;
        merge_study(
            i.trials,
            i.sensitivity,
            &i.implant,
            &i.options,
            merged,
            &self.out,
        )
    }

    fn inputs(&self) -> Result<Inputs, Error> {
        let sizes = if self.quick {
            ElementSizes::COARSE
        } else {
            ElementSizes::PAPER
        };
        let implant = load(&self.implant, sizes)?;
        let mut provenance = Vec::new();
        let mut sensitivity = Vec::new();
        let mut trials = match &self.data {
            Some(data) => {
                require_dir(data)?;
                provenance.push(format!("trials: {}", data.display()));
                if !self.error_scales.is_empty() {
                    provenance.push(
                        "sensitivity study skipped: it needs the synthetic generator (no --data)"
                            .into(),
                    );
                }
                load_trials(data)?
            }
            None => {
                let cache = default_cache_dir();
                let dirs = synthetic(&cache, 1.0, self.quick)?;
                provenance.push(format!(
                    "trials: datasets-synthetic (seed {}, nominal error model), cached in {}",
                    synth::generate::DEFAULT_SEED,
                    dirs.measured.parent().unwrap_or(&dirs.measured).display()
                ));
                for &scale in &self.error_scales {
                    let d = synthetic(&cache, scale, self.quick)?;
                    let mut t = load_trial_dirs(&d.measured, Some(&d.truth))?;
                    if self.quick {
                        t = keep_quick(t);
                    }
                    sensitivity.push((scale, t));
                }
                if !self.error_scales.is_empty() {
                    provenance.push(format!(
                        "sensitivity: the same trials at kinematic error scales {:?}",
                        self.error_scales
                    ));
                }
                load_trial_dirs(&dirs.measured, Some(&dirs.truth))?
            }
        };
        if self.quick {
            trials = keep_quick(trials);
            provenance.push(format!(
                "quick run: {} trials, coarse mesh ({} mm femur, {} mm insert)",
                trials.len(),
                sizes.femur_mm,
                sizes.insert_mm
            ));
        }
        let options = StudyOptions {
            filter: self.filter,
            progress: self.progress,
            figure3_trial: None,
            provenance,
            friction: self.friction,
        };
        Ok(Inputs {
            trials,
            sensitivity,
            implant,
            options,
        })
    }
}
