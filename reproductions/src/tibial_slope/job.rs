//! The `tibial-slope` command: where the K5R trials and the implant come from, then
//! [`run_study`].

use std::path::PathBuf;

use arthro::data::Trial;
use arthro::geometry::implant::ImplantPreset;
use datasets_synthetic as synth;

use super::{
    ActivityInput, Outcome, QUICK_SLOPES_DEG, SLOPES_DEG, StudyOptions, merge_study, run_shard,
    run_study,
};
use crate::Error;
use crate::implant::{ElementSizes, ImplantSource, LoadedImplant, load};
use crate::lc_dc_ldcs::{FilterReading, TrialInput, load_trials};
use crate::study::shard::Shard;

/// The activities of the paper: (trial file stem, label). The paper's subject is CAMS-Knee K5R;
/// here it is the synthetic K5R of datasets-synthetic (95.6 kg, right knee), or any trials with
/// these names given with `--data`.
pub const ACTIVITIES: [(&str, &str); 2] =
    [("K5R_level_walking", "walking"), ("K5R_squat", "squat")];

/// The quick run keeps every n-th frame (our choice: a quarter of the frames).
pub const QUICK_STRIDE: usize = 4;

/// The command's settings (see `reproductions tibial-slope --help`).
#[derive(Debug, Clone)]
pub struct Job {
    /// Output directory.
    pub out: PathBuf,
    /// Trial directory (`DIR/measured/*.csv` or `DIR/*.csv`) holding `K5R_level_walking` and
    /// `K5R_squat`; `None`: the datasets-synthetic set, generated into its cache on first use.
    pub data: Option<PathBuf>,
    /// Reduced run: three slopes, coarse mesh, every fourth frame.
    pub quick: bool,
    /// Progress bar on stderr.
    pub progress: bool,
}

fn every_nth(trial: &Trial, n: usize) -> Result<Trial, Error> {
    let keep: Vec<usize> = (0..trial.len()).step_by(n.max(1)).collect();
    let time = keep.iter().map(|&k| trial.time_s()[k]).collect();
    let mut out = Trial::new(time)?;
    out.metadata = trial.metadata.clone();
    for c in trial.channels() {
        let v = keep.iter().map(|&k| c.values()[k]).collect();
        out.push_channel(c.name().to_string(), c.unit().to_string(), v)?;
    }
    Ok(out)
}

fn pick(trials: &[TrialInput], stem: &str, activity: &str) -> Result<TrialInput, Error> {
    trials
        .iter()
        .find(|t| t.name == stem)
        .or_else(|| {
            trials
                .iter()
                .find(|t| t.activity() == Some(activity.replace('_', " ").as_str()))
        })
        .cloned()
        .ok_or_else(|| {
            Error::Input(format!(
                "no trial named {stem} (or with activity {activity})"
            ))
        })
}

/// The synthetic K5R trials: the full data set in the datasets-synthetic cache if it is there
/// and current (as the lc-dc-ldcs run leaves it; only read), else the two K5R trials alone,
/// generated on first use into a `-k5r` sibling of the cache (seconds instead of minutes).
fn synthetic_k5r() -> Result<PathBuf, Error> {
    let cache = synth::generate::default_cache_dir();
    let full = synth::Options::default();
    let current = std::fs::read_to_string(cache.join(synth::generate::STAMP_FILE))
        .is_ok_and(|s| s == full.stamp());
    if current {
        return Ok(cache);
    }
    let options = synth::Options {
        only: Some(vec![
            ("K5R", synth::Activity::LevelWalking),
            ("K5R", synth::Activity::Squat),
        ]),
        ..synth::Options::default()
    };
    let name = cache
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "synthetic-data".into());
    let dir = cache.with_file_name(format!("{name}-k5r"));
    Ok(synth::ensure_dataset_with(&dir, &options)?)
}

impl Job {
    /// The trials of the study, filtered (6 Hz, the LDCS paper's processing, our choice for
    /// this study too) and, for a quick run, thinned.
    fn inputs(&self) -> Result<(Vec<ActivityInput>, String), Error> {
        let (dir, what) = match &self.data {
            Some(d) => {
                if !d.is_dir() {
                    return Err(Error::Input(format!("{}: not a directory", d.display())));
                }
                (d.clone(), format!("trials from {}", d.display()))
            }
            None => {
                let dir = synthetic_k5r()?;
                let what = format!(
                    "datasets-synthetic measured trials of the synthetic K5R (seed {}, nominal error \
                     model), cached in {}",
                    synth::generate::DEFAULT_SEED,
                    dir.display()
                );
                (dir, what)
            }
        };
        let trials = load_trials(&dir)?;
        let mut out = Vec::new();
        for (stem, label) in ACTIVITIES {
            let activity = stem.trim_start_matches("K5R_");
            let t = pick(&trials, stem, activity)?.filtered(FilterReading::Scipy)?;
            let trial = if self.quick {
                every_nth(&t.measured, QUICK_STRIDE)?
            } else {
                t.measured
            };
            out.push(ActivityInput {
                label,
                source: t.name.clone(),
                trial,
            });
        }
        Ok((out, what))
    }

    /// Runs the job.
    ///
    /// # Errors
    /// As [`run_study`], and loading the implant or the trials.
    pub fn run(&self) -> Result<Outcome, Error> {
        let (implant, params, inputs, options) = self.setup()?;
        run_study(&inputs, &implant, &params, &options, &self.out)
    }

    /// Runs slice `shard` of the sweep and writes its results to `out/shard.json`, recording
    /// `arguments` (the study's command-line arguments) for `reproductions merge`.
    ///
    /// # Errors
    /// As [`Job::run`].
    pub fn run_shard(
        &self,
        shard: Shard,
        arguments: Vec<String>,
    ) -> Result<crate::study::shard::ShardOutcome, Error> {
        let (implant, params, inputs, options) = self.setup()?;
        run_shard(
            &inputs, &implant, &params, &options, shard, arguments, &self.out,
        )
    }

    /// Assembles the sweep from the shards in `dirs` into `out`.
    ///
    /// # Errors
    /// As [`Job::run`]; shards that are not one complete split of this sweep.
    pub fn merge(&self, dirs: &[PathBuf]) -> Result<Outcome, Error> {
        let (implant, params, inputs, options) = self.setup()?;
        merge_study(&inputs, &implant, &params, &options, dirs, &self.out)
    }

    #[allow(clippy::type_complexity)]
    fn setup(
        &self,
    ) -> Result<
        (
            LoadedImplant,
            arthro::geometry::implant::ImplantParams,
            Vec<ActivityInput>,
            StudyOptions,
        ),
        Error,
    > {
        let sizes = if self.quick {
            ElementSizes::COARSE
        } else {
            ElementSizes::PAPER
        };
        let implant = load(&ImplantSource::UltraCongruent, sizes)?;
        let mut params = ImplantPreset::UltraCongruent.params();
        params.femur.element_size_mm = sizes.femur_mm;
        params.insert.element_size_mm = sizes.insert_mm;
        let (inputs, what) = self.inputs()?;
        let mut provenance = vec![what];
        let slopes: Vec<f64> = if self.quick {
            provenance.push(format!(
                "quick run: slopes {QUICK_SLOPES_DEG:?} deg, coarse mesh ({} mm femur, {} mm \
                 insert), every {QUICK_STRIDE}th frame",
                sizes.femur_mm, sizes.insert_mm
            ));
            QUICK_SLOPES_DEG.to_vec()
        } else {
            SLOPES_DEG.to_vec()
        };
        let options = StudyOptions {
            slopes_deg: slopes,
            progress: self.progress,
            provenance,
        };
        Ok((implant, params, inputs, options))
    }
}
