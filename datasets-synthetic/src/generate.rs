//! The data set: subjects x activities, true and measured trials, files, and the cache.

use std::path::{Path, PathBuf};
use std::time::Instant;

use arthro_data::{Metadata, StorageFormat, StorageHeader, Trial, write_storage};
use arthro_scenarios::{FrameTargets, Wrench, trial_from_targets};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::measurement::{ErrorModel, measure, trial_seed};
use crate::templates::{SubjectFactors, Template};
use crate::truth::{Misregistration, TruthModel, TruthParams};
use crate::{Activity, Error, SUBJECTS, Side, Subject};

/// Bumped whenever the generated numbers change, so cached data sets are regenerated.
pub const GENERATOR_REVISION: u32 = 3;

/// The default base seed (our choice).
pub const DEFAULT_SEED: u64 = 2017;

/// Name of the stamp file written last into a generated directory.
pub const STAMP_FILE: &str = "dataset-stamp.txt";

/// Ranges of the per-subject truth draws (our choices, see [`crate::truth`]): medial and
/// lateral wear depth (mm), misregistration angle (deg) and shift (mm).
pub const WEAR_MEDIAL_MM: (f64, f64) = (0.15, 0.30);
/// See [`WEAR_MEDIAL_MM`].
pub const WEAR_LATERAL_MM: (f64, f64) = (0.10, 0.20);
/// Misregistration rotation, deg (about a uniformly random axis).
pub const MISREGISTRATION_DEG: f64 = 0.5;
/// Misregistration shift, mm (along a uniformly random direction).
pub const MISREGISTRATION_MM: f64 = 0.5;

/// Options of [`generate_all`].
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Base seed of every draw.
    pub seed: u64,
    /// Measurement errors.
    pub error: ErrorModel,
    /// Insert element size of the truth implant, mm.
    pub insert_element_mm: f64,
    /// Femoral element size of the truth implant, mm.
    pub femur_element_mm: f64,
    /// Only these trials (`(subject, activity)`), or all 29 when `None`.
    pub only: Option<Vec<(&'static str, Activity)>>,
}

impl Default for Options {
    /// Seed [`DEFAULT_SEED`], the default error model, element sizes 1.2 mm (insert) and
    /// 0.8 mm (femur): coarser than the LDCS paper's 0.9 / 0.5 mm so that the 29 trials take
    /// about half a minute on two cores (the paper's sizes take about twice as long).
    fn default() -> Self {
        Self {
            seed: DEFAULT_SEED,
            error: ErrorModel::default(),
            insert_element_mm: 1.2,
            femur_element_mm: 0.8,
            only: None,
        }
    }
}

impl Options {
    /// The stamp text identifying a data set made with these options.
    pub fn stamp(&self) -> String {
        format!(
            "datasets-synthetic {} revision {GENERATOR_REVISION}\nseed {}\nerror {:?}\nelements insert {} femur {}\nonly {:?}\n",
            env!("CARGO_PKG_VERSION"),
            self.seed,
            self.error,
            self.insert_element_mm,
            self.femur_element_mm,
            self.only
        )
    }
}

/// What [`generate_all`] did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Summary {
    /// Trials written (each as true and measured, CSV and `.sto`).
    pub trials: usize,
    /// Frames solved in all.
    pub frames: usize,
    /// Frames kept at the truth model's acceptance tolerances.
    pub relaxed_frames: usize,
    /// Newton iterations in all.
    pub iterations: usize,
    /// Wall-clock time, s.
    pub seconds: f64,
    /// Every file written.
    pub files: Vec<PathBuf>,
}

/// One generated trial, in the recorded frame of its knee (left knees mirrored from the
/// right-knee frame in which they were simulated).
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratedTrial {
    /// The subject.
    pub subject: Subject,
    /// The activity.
    pub activity: Activity,
    /// The true trial.
    pub truth: Trial,
    /// The measured trial.
    pub measured: Trial,
    /// Frames kept at the acceptance tolerances.
    pub relaxed_frames: usize,
    /// Newton iterations.
    pub iterations: usize,
}

/// The file stem of a trial: `<subject>_<activity>` (e.g. `K5R_level_walking`).
pub fn trial_stem(subject: &Subject, activity: Activity) -> String {
    format!("{}_{}", subject.name, activity.name())
}

fn subject_rng(seed: u64, subject_index: usize) -> ChaCha8Rng {
    // Subject draws use seeds 900.. within the trial seed space of `trial_seed`.
    ChaCha8Rng::seed_from_u64(trial_seed(seed, 90, subject_index))
}

fn uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    let u: f64 = rand_distr::StandardUniform.sample(rng);
    lo + (hi - lo) * u
}

fn unit_vector(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    // A normalised standard-normal 3-vector is uniform on the sphere.
    loop {
        let v: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
        if let Some(u) = v.try_normalize(1e-9) {
            return u;
        }
    }
}

/// A subject's seeded draws: template factors and truth parameters (see [`SubjectFactors`] and
/// [`crate::truth`] for the ranges). `subject_index` indexes [`SUBJECTS`].
pub fn subject_draws(
    seed: u64,
    subject_index: usize,
    options: &Options,
) -> (SubjectFactors, TruthParams) {
    let mut rng = subject_rng(seed, subject_index);
    let r = SubjectFactors::RANGES;
    let factors = SubjectFactors {
        axial: uniform(&mut rng, r[0]),
        shear: uniform(&mut rng, r[1]),
        moment: uniform(&mut rng, r[2]),
        flexion: uniform(&mut rng, r[3]),
    };
    let medial = uniform(&mut rng, WEAR_MEDIAL_MM);
    let lateral = uniform(&mut rng, WEAR_LATERAL_MM);
    let axis = unit_vector(&mut rng);
    let direction = unit_vector(&mut rng);
    let mut params = TruthParams::new(
        medial,
        lateral,
        Misregistration::new(axis, MISREGISTRATION_DEG, direction, MISREGISTRATION_MM),
    );
    params.insert_element_mm = options.insert_element_mm;
    params.femur_element_mm = options.femur_element_mm;
    (factors, params)
}

/// The template's loads at every sample as wrenches (N, N*mm) and the flexion (radians).
pub fn template_inputs(template: &Template) -> (Vec<f64>, Vec<Wrench>) {
    (0..template.activity.samples())
        .map(|i| {
            let s = template.normalised_time(i);
            let l = template.loads(s);
            (
                template.flexion_deg(s).to_radians(),
                Wrench::from_newton_and_newton_metres(
                    [l.force_ml_n, l.force_ap_n, l.force_si_n],
                    [l.moment_fe_nm, l.moment_aa_nm, l.moment_ie_nm],
                ),
            )
        })
        .unzip()
}

/// Generates one trial with `truth` (the subject's truth model) and the subject's `factors`.
///
/// # Errors
/// Those of [`TruthModel::solve_lc`] and [`measure`].
pub fn generate_trial(
    subject_index: usize,
    activity: Activity,
    factors: SubjectFactors,
    truth: &TruthModel,
    options: &Options,
) -> Result<GeneratedTrial, Error> {
    let subject = SUBJECTS[subject_index];
    let template = Template {
        activity,
        body_mass_kg: subject.mass_kg,
        factors,
    };
    let stem = trial_stem(&subject, activity);
    let (fe, loads) = template_inputs(&template);
    let sol = truth.solve_lc(&fe, &loads, &stem)?;
    // The canonical channels of the solution (kinematics in deg and mm, loads in N and N*m).
    let targets: Vec<FrameTargets> = sol
        .coordinates
        .iter()
        .zip(&sol.loads)
        .map(|(q, w)| FrameTargets {
            coordinates: *q,
            loads: *w,
        })
        .collect();
    let mut right = trial_from_targets(template.times_s(), &targets)?;
    right.metadata = Metadata {
        subject: Some(subject.name.to_string()),
        activity: Some(activity.label().to_string()),
        side: Some(match subject.side {
            Side::Left => arthro_data::Side::Left,
            Side::Right => arthro_data::Side::Right,
        }),
        body_mass_kg: Some(subject.mass_kg),
        mirrored_x: false,
    };
    // Left knees are simulated in the right-knee frame and written in their own (recorded)
    // frame, as a left knee's instrumented tray and fluoroscopy report them.
    let truth = if subject.side == Side::Left {
        let mut m = right.mirrored_x();
        m.metadata.mirrored_x = false;
        m
    } else {
        right
    };
    // The measurement is drawn from the recorded truth exactly as `write_measured` draws it
    // from the true file, so both give the same bits.
    let measured = measure_recorded(&truth, subject_index, activity, options)?;
    Ok(GeneratedTrial {
        subject,
        activity,
        truth,
        measured,
        relaxed_frames: sol.relaxed_frames,
        iterations: sol.iterations.iter().sum(),
    })
}

/// The trials of the data set, `(subject index, activity)`, in subject then activity order.
pub fn trial_list() -> Vec<(usize, Activity)> {
    SUBJECTS
        .iter()
        .enumerate()
        .flat_map(|(i, s)| {
            Activity::ALL
                .into_iter()
                .filter(move |a| s.has_downhill || *a != Activity::DownhillWalking)
                .map(move |a| (i, a))
        })
        .collect()
}

/// Generates the trials of `options` into `out_dir/true/` and `out_dir/measured/` (canonical
/// CSV and OpenSim 4 `.sto` with `inDegrees=yes`), trials in parallel on the rayon pool.
/// The files depend only on the options, not on the thread count.
///
/// # Errors
/// Any trial's error (the first in trial order), or [`Error::Io`] creating the directories.
pub fn generate_all(out_dir: &Path, options: &Options) -> Result<Summary, Error> {
    let start = Instant::now();
    let list = selected_trials(options);
    let mut models = Vec::with_capacity(SUBJECTS.len());
    for i in 0..SUBJECTS.len() {
        let (factors, params) = subject_draws(options.seed, i, options);
        models.push((factors, TruthModel::new(params)?));
    }
    for kind in ["true", "measured"] {
        let d = out_dir.join(kind);
        std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
    }
    let results: Vec<Result<(GeneratedTrial, Vec<PathBuf>), Error>> = list
        .par_iter()
        .map(|&(i, a)| {
            let (factors, model) = &models[i];
            let trial = generate_trial(i, a, *factors, model, options)?;
            let files = write_trial(out_dir, &trial)?;
            Ok((trial, files))
        })
        .collect();
    let mut summary = Summary::default();
    for r in results {
        let (trial, files) = r?;
        summary.trials += 1;
        summary.frames += trial.truth.len();
        summary.relaxed_frames += trial.relaxed_frames;
        summary.iterations += trial.iterations;
        summary.files.extend(files);
    }
    summary.seconds = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// Writes a trial's four files; returns their paths.
fn write_trial(out_dir: &Path, trial: &GeneratedTrial) -> Result<Vec<PathBuf>, Error> {
    let stem = trial_stem(&trial.subject, trial.activity);
    let mut files = Vec::with_capacity(4);
    for (kind, t) in [("true", &trial.truth), ("measured", &trial.measured)] {
        let csv = out_dir.join(kind).join(format!("{stem}.csv"));
        t.write_csv_atomic(&csv)?;
        let sto = out_dir.join(kind).join(format!("{stem}.sto"));
        let header = StorageHeader::new(StorageFormat::OpenSim4, format!("{stem}_{kind}"), true);
        write_storage(&sto, &header, t)?;
        files.push(csv);
        files.push(sto);
    }
    Ok(files)
}

/// The (subject index, activity) pairs of [`trial_list`] that `options.only` keeps (all when
/// it is `None`).
fn selected_trials(options: &Options) -> Vec<(usize, Activity)> {
    let mut list = trial_list();
    if let Some(only) = &options.only {
        list.retain(|(i, a)| only.contains(&(SUBJECTS[*i].name, *a)));
    }
    list
}

/// Environment variable naming the cache directory of [`default_cache_dir`].
pub const CACHE_DIR_VAR: &str = "ARTHRO_SYNTHETIC_DIR";

/// The cache directory for [`ensure_dataset`]: `$ARTHRO_SYNTHETIC_DIR` if set, else
/// `target/synthetic-data` at the workspace root (beside this crate's directory).
pub fn default_cache_dir() -> PathBuf {
    match std::env::var_os(CACHE_DIR_VAR) {
        Some(d) if !d.is_empty() => PathBuf::from(d),
        // The workspace root is the crate directory's parent.
        _ => {
            let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
            crate_dir
                .parent()
                .unwrap_or(crate_dir)
                .join("target")
                .join("synthetic-data")
        }
    }
}

/// The data set with the default [`Options`] in `dir`, generated there first if `dir` has no
/// stamp file matching these options (absent, or written by another generator revision, seed
/// or error model). Returns `dir`.
///
/// # Errors
/// Those of [`generate_all`], and [`Error::Io`] writing the stamp.
pub fn ensure_dataset(dir: &Path) -> Result<PathBuf, Error> {
    ensure_dataset_with(dir, &Options::default())
}

/// As [`ensure_dataset`] with explicit options. Every call with another error model solves
/// the truth again (a full data set in `dir`); to share the truth between error models use
/// [`ensure_measured`].
///
/// # Errors
/// As [`ensure_dataset`].
pub fn ensure_dataset_with(dir: &Path, options: &Options) -> Result<PathBuf, Error> {
    ensure_stamped(dir, &options.stamp(), || generate_all(dir, options))?;
    Ok(dir.to_path_buf())
}

/// Runs `write` unless `dir`'s stamp file holds `stamp`, then writes the stamp. A stale stamp
/// is removed first, so an interrupted write is never taken as complete.
fn ensure_stamped(
    dir: &Path,
    stamp: &str,
    write: impl FnOnce() -> Result<Summary, Error>,
) -> Result<(), Error> {
    let stamp_path = dir.join(STAMP_FILE);
    if std::fs::read_to_string(&stamp_path).is_ok_and(|s| s == stamp) {
        return Ok(());
    }
    if stamp_path.exists() {
        std::fs::remove_file(&stamp_path).map_err(|e| Error::io(&stamp_path, e))?;
    }
    write()?;
    std::fs::write(&stamp_path, stamp).map_err(|e| Error::io(&stamp_path, e))
}

/// The name of the directory, inside a data set directory, that holds the measured trials of
/// `error`: `measured` for the default [`ErrorModel`], else `measured` followed by what differs
/// from it, e.g. `measured-kinematic-x0.5` ([`ErrorModel::with_kinematic_scale`]`(0.5)`),
/// `measured-load-x2`, `measured-sd-1-1-1-2.5-1-1` (kinematic SDs, deg and mm). Distinct
/// models give distinct names (values in shortest round-trip form).
pub fn measured_dir_name(error: &ErrorModel) -> String {
    let nominal = ErrorModel::default();
    let mut name = String::from("measured");
    if error.kinematic_sd != nominal.kinematic_sd {
        name.push_str("-sd");
        for sd in error.kinematic_sd {
            name.push_str(&format!("-{sd}"));
        }
    }
    if error.kinematic_scale != nominal.kinematic_scale {
        name.push_str(&format!("-kinematic-x{}", error.kinematic_scale));
    }
    if error.load_scale != nominal.load_scale {
        name.push_str(&format!("-load-x{}", error.load_scale));
    }
    name
}

/// Where the trials of one error model are: the true trials (`DIR/true`, shared by every
/// error model) and the measured ones (`DIR/<measured_dir_name>`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DatasetDirs {
    /// The true trials, `<subject>_<activity>.csv|.sto`.
    pub truth: PathBuf,
    /// The measured trials of the error model, same file names.
    pub measured: PathBuf,
}

/// The measured trial of the true trial `truth` as written by [`generate_all`] (recorded
/// frame of its knee), drawn with `error` and the trial's seed: the same values, bit for bit,
/// as the measured trial [`generate_trial`] makes alongside the truth (the CSV round-trip and
/// the mirroring of left knees are exact).
fn measure_recorded(
    truth: &Trial,
    subject_index: usize,
    activity: Activity,
    options: &Options,
) -> Result<Trial, Error> {
    let subject = SUBJECTS[subject_index];
    let activity_index = Activity::ALL
        .iter()
        .position(|a| *a == activity)
        .unwrap_or(0);
    let seed = trial_seed(options.seed, subject_index, activity_index);
    if subject.side == Side::Left {
        // Simulated (and measured) in the right-knee frame, written in the recorded frame.
        let mut m = measure(&truth.mirrored_x(), &options.error, seed)?.mirrored_x();
        m.metadata.mirrored_x = false;
        Ok(m)
    } else {
        measure(truth, &options.error, seed)
    }
}

/// Writes the measured trials of `options.error` for the true trials in `dir/true` (as
/// [`generate_all`] wrote them with the same seed, element sizes and `only`) into
/// `dir/<measured_dir_name>` (canonical CSV and `.sto`, each file atomically), without
/// solving the truth model: the files are byte-identical to the `measured/` files that
/// [`generate_all`] writes with these options. No stamp is written (see [`ensure_measured`]).
///
/// # Errors
/// [`Error::Data`] when a true trial is missing or unreadable, the errors of
/// [`measure`], and [`Error::Io`] creating the directory.
pub fn write_measured(dir: &Path, options: &Options) -> Result<Summary, Error> {
    let start = Instant::now();
    let list = selected_trials(options);
    let out = dir.join(measured_dir_name(&options.error));
    std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
    let mut summary = Summary {
        files: Vec::with_capacity(2 * list.len()),
        ..Summary::default()
    };
    for (i, a) in list {
        let stem = trial_stem(&SUBJECTS[i], a);
        let truth = Trial::read_csv(dir.join("true").join(format!("{stem}.csv")))?;
        let measured = measure_recorded(&truth, i, a, options)?;
        let csv = out.join(format!("{stem}.csv"));
        measured.write_csv_atomic(&csv)?;
        let sto = out.join(format!("{stem}.sto"));
        let header = StorageHeader::new(StorageFormat::OpenSim4, format!("{stem}_measured"), true);
        write_storage(&sto, &header, &measured)?;
        summary.trials += 1;
        summary.frames += measured.len();
        summary.files.extend([csv, sto]);
    }
    summary.seconds = start.elapsed().as_secs_f64();
    Ok(summary)
}

/// The true trials of `options` and their measured trials under `options.error`, generated on
/// first use, the truth only once for every error model:
///
/// 1. `dir` is made the data set of `options` with the default error model, by
///    [`ensure_dataset_with`] (`dir/true`, `dir/measured`, `dir/dataset-stamp.txt`: the
///    expensive truth solve, only when that stamp is missing or stale);
/// 2. for another error model, `dir/<measured_dir_name>` gets the measured trials from the
///    true files ([`write_measured`], seconds), with its own `dataset-stamp.txt` (the stamp
///    of `options`, written last, so an interrupted or stale set is written again).
///
/// The measured files equal those of [`generate_all`] with `options` byte for byte.
///
/// # Errors
/// Those of [`ensure_dataset_with`] and [`write_measured`], and [`Error::Io`] on the stamp.
pub fn ensure_measured(dir: &Path, options: &Options) -> Result<DatasetDirs, Error> {
    let nominal = Options {
        error: ErrorModel::default(),
        ..options.clone()
    };
    ensure_dataset_with(dir, &nominal)?;
    let dirs = DatasetDirs {
        truth: dir.join("true"),
        measured: dir.join(measured_dir_name(&options.error)),
    };
    if options.error == nominal.error {
        return Ok(dirs);
    }
    ensure_stamped(&dirs.measured, &options.stamp(), || {
        write_measured(dir, options)
    })?;
    Ok(dirs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measured_directories_are_named_after_what_differs() {
        assert_eq!(measured_dir_name(&ErrorModel::default()), "measured");
        assert_eq!(
            measured_dir_name(&ErrorModel::with_kinematic_scale(0.5)),
            "measured-kinematic-x0.5"
        );
        assert_eq!(
            measured_dir_name(&ErrorModel::with_kinematic_scale(2.0)),
            "measured-kinematic-x2"
        );
        let other = ErrorModel {
            kinematic_sd: [1.0, 1.0, 1.0, 3.0, 1.0, 1.0],
            load_scale: 2.0,
            ..ErrorModel::default()
        };
        assert_eq!(measured_dir_name(&other), "measured-sd-1-1-1-3-1-1-load-x2");
    }
}
