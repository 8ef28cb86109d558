//! Studies split over machines: `--shard K/N` runs the K-th of N deterministic slices of a
//! study's simulations and writes their raw results to `shard.json` in its output folder;
//! `reproductions merge <study> --out DIR SHARD_DIR...` reads the N files back and assembles the
//! tables, figures and report as the unsplit run does.
//!
//! The slices: a study numbers its simulations 0, 1, ... in its own fixed order (for lc-dc-ldcs:
//! the main batch, trial by trial and LC, DC, LDCS within a trial, then each sensitivity batch
//! in the order of `--error-scales`), and slice K of N holds the simulations whose number is
//! `K - 1` modulo N, so that long and short trials spread over the slices.
//!
//! A shard file records the study, the arguments it ran with (so that `merge` needs none),
//! K and N, the number of simulations in all, and each of its simulations' result or failure.
//! Every `f64` is stored as its IEEE-754 bits (`f64::to_bits`), so that a merged run computes
//! from exactly the numbers an unsplit run would have, NaN included.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use arthro::geometry::Dof;
use arthro::scenarios::{FrameReport, FrameStatus};
use serde::{Deserialize, Serialize};

use super::failure::{FailureCause, SimulationFailure};
use crate::Error;

/// The file a shard writes into its output folder.
pub const SHARD_FILE: &str = "shard.json";

/// The format tag of [`SHARD_FILE`].
const FORMAT: &str = "arthro-reproductions-shard/1";

/// Slice `index` (1-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 1 to [`Self::count`].
    pub index: usize,
    /// N, at least 1.
    pub count: usize,
}

impl Shard {
    /// Whether simulation number `job` (0-based, in the study's order) belongs to this slice.
    pub fn owns(&self, job: usize) -> bool {
        job % self.count == self.index - 1
    }
}

impl FromStr for Shard {
    type Err = Error;

    /// `K/N` with 1 <= K <= N.
    fn from_str(s: &str) -> Result<Self, Error> {
        let bad = || {
            Error::Input(format!(
                "--shard {s:?}: give K/N with 1 <= K <= N (e.g. 2/8)"
            ))
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

/// `f64` values as their bits in a shard file.
pub(crate) mod bits {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// One value.
    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        x.to_bits().serialize(s)
    }

    /// One value.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        u64::deserialize(d).map(f64::from_bits)
    }

    /// A series.
    pub mod vec {
        use super::*;

        /// A series.
        pub fn serialize<S: Serializer>(x: &[f64], s: S) -> Result<S::Ok, S::Error> {
            x.iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
                .serialize(s)
        }

        /// A series.
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
            Vec::<u64>::deserialize(d).map(|v| v.into_iter().map(f64::from_bits).collect())
        }
    }

    /// Several series.
    pub mod vecs {
        use super::*;

        /// Several series.
        pub fn serialize<S: Serializer>(x: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
            x.iter()
                .map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                .collect::<Vec<_>>()
                .serialize(s)
        }

        /// Several series.
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
            Vec::<Vec<u64>>::deserialize(d).map(|v| {
                v.into_iter()
                    .map(|s| s.into_iter().map(f64::from_bits).collect())
                    .collect()
            })
        }
    }
}

/// A [`FrameReport`] in a shard file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RecordedFrame {
    frame: usize,
    #[serde(with = "bits")]
    time_s: f64,
    /// [`FrameStatus::code`].
    status: u8,
    /// The message of a model error.
    message: Option<String>,
    iterations: usize,
    /// [`Dof::name`].
    worst_dof: String,
    #[serde(with = "bits")]
    worst_residual: f64,
    #[serde(with = "bits")]
    residual_ratio: f64,
}

impl From<&FrameReport> for RecordedFrame {
    fn from(f: &FrameReport) -> Self {
        Self {
            frame: f.frame,
            time_s: f.time_s,
            status: f.status.code(),
            message: match &f.status {
                FrameStatus::ModelError(m) => Some(m.clone()),
                _ => None,
            },
            iterations: f.iterations,
            worst_dof: f.worst_dof.name().to_string(),
            worst_residual: f.worst_residual,
            residual_ratio: f.residual_ratio,
        }
    }
}

impl RecordedFrame {
    fn report(&self) -> Result<FrameReport, String> {
        let status = match (self.status, &self.message) {
            (0, None) => FrameStatus::Converged,
            (1, None) => FrameStatus::NotConverged,
            (2, None) => FrameStatus::NoContact,
            (3, Some(m)) => FrameStatus::ModelError(m.clone()),
            (c, _) => return Err(format!("frame status code {c}")),
        };
        let worst_dof = Dof::ALL
            .into_iter()
            .find(|d| d.name() == self.worst_dof)
            .ok_or_else(|| format!("DOF {:?}", self.worst_dof))?;
        Ok(FrameReport {
            frame: self.frame,
            time_s: self.time_s,
            status,
            iterations: self.iterations,
            worst_dof,
            worst_residual: self.worst_residual,
            residual_ratio: self.residual_ratio,
        })
    }
}

/// A [`SimulationFailure`] in a shard file (its serde form).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RecordedFailure {
    simulation: String,
    frames: usize,
    not_run: Option<String>,
    output: Option<String>,
    failed: Option<(usize, RecordedFrame)>,
}

impl From<SimulationFailure> for RecordedFailure {
    fn from(f: SimulationFailure) -> Self {
        Self::from(&f)
    }
}

impl TryFrom<RecordedFailure> for SimulationFailure {
    type Error = String;

    fn try_from(r: RecordedFailure) -> Result<Self, String> {
        r.failure()
    }
}

impl From<&SimulationFailure> for RecordedFailure {
    fn from(f: &SimulationFailure) -> Self {
        let mut r = Self {
            simulation: f.simulation.clone(),
            frames: f.frames,
            not_run: None,
            output: None,
            failed: None,
        };
        match &f.cause {
            FailureCause::NotRun(m) => r.not_run = Some(m.clone()),
            FailureCause::Output(m) => r.output = Some(m.clone()),
            FailureCause::Frames { failed, first } => r.failed = Some((*failed, first.into())),
        }
        r
    }
}

impl RecordedFailure {
    fn failure(&self) -> Result<SimulationFailure, String> {
        let cause = match (&self.not_run, &self.output, &self.failed) {
            (Some(m), None, None) => FailureCause::NotRun(m.clone()),
            (None, Some(m), None) => FailureCause::Output(m.clone()),
            (None, None, Some((failed, first))) => FailureCause::Frames {
                failed: *failed,
                first: first.report()?,
            },
            _ => {
                return Err(format!(
                    "failure of {:?} has no single cause",
                    self.simulation
                ));
            }
        };
        Ok(SimulationFailure {
            simulation: self.simulation.clone(),
            frames: self.frames,
            cause,
        })
    }
}

/// One simulation of a shard: its number, the CPU seconds it took, its result (the study's
/// own reduced type).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Record<T> {
    pub job: usize,
    #[serde(with = "bits")]
    pub seconds: f64,
    pub result: T,
}

/// What one shard writes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct ShardFile<T> {
    format: String,
    /// The study's subcommand (`lc-dc-ldcs`).
    pub study: String,
    /// The study's arguments, without `--shard`, `--out` and `--no-progress`.
    pub arguments: Vec<String>,
    /// K and N.
    pub shard: (usize, usize),
    /// Simulations of the whole study.
    pub jobs: usize,
    /// Wall time of this shard's simulations, s, per batch of the study (the main batch first).
    pub wall_seconds: Vec<f64>,
    /// This shard's simulations, in number order.
    pub records: Vec<Record<T>>,
}

impl<T: Serialize> ShardFile<T> {
    /// A shard's file.
    pub fn new(
        study: &str,
        arguments: Vec<String>,
        shard: Shard,
        jobs: usize,
        wall_seconds: Vec<f64>,
        records: Vec<Record<T>>,
    ) -> Self {
        Self {
            format: FORMAT.into(),
            study: study.into(),
            arguments,
            shard: (shard.index, shard.count),
            jobs,
            wall_seconds,
            records,
        }
    }

    /// Writes it to `out/`[`SHARD_FILE`].
    ///
    /// # Errors
    /// Writing the file.
    pub fn write(&self, out: &Path) -> Result<PathBuf, Error> {
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let text = serde_json::to_string(self)
            .map_err(|e| Error::Input(format!("shard file of {}: {e}", out.display())))?;
        super::write_file(out, SHARD_FILE, &text)
    }
}

/// What a shard did: the simulations it ran, the failed ones, the shard file.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardOutcome {
    /// Simulations this shard ran.
    pub simulations: usize,
    /// Simulations of the whole study.
    pub total: usize,
    /// The failed ones among them.
    pub failures: Vec<SimulationFailure>,
    /// The shard file written.
    pub file: PathBuf,
}

/// The simulations of a study, merged from its shards.
pub(crate) struct Merged<T> {
    /// Every simulation's result and CPU seconds, in number order.
    pub results: Vec<(T, f64)>,
    /// Per batch, the longest of the shards' wall times, s.
    pub wall_seconds: Vec<f64>,
}

/// The arguments a shard records: `args` without `--shard`, `--out` (either spelling, with
/// their values) and `--no-progress`.
pub fn recorded_arguments(args: &[String]) -> Vec<String> {
    let mut kept = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--shard" | "--out" => {
                it.next();
            }
            "--no-progress" => {}
            s if s.starts_with("--shard=") || s.starts_with("--out=") => {}
            _ => kept.push(a.clone()),
        }
    }
    kept
}

/// The study and the arguments that the shard file in `dir` records (what `merge` rebuilds the
/// study's job from; the merge then checks the whole split).
///
/// # Errors
/// A missing or unreadable shard file.
pub fn recorded(dir: &Path) -> Result<(String, Vec<String>), Error> {
    let path = dir.join(SHARD_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::Input(format!("{}: not a shard file: {e}", path.display())))?;
    let study = v["study"].as_str().map(String::from);
    let arguments: Option<Vec<String>> = v["arguments"]
        .as_array()
        .and_then(|a| a.iter().map(|x| x.as_str().map(String::from)).collect());
    match (study, arguments) {
        (Some(s), Some(a)) => Ok((s, a)),
        _ => Err(Error::Input(format!(
            "{}: not a shard file (no study or arguments)",
            path.display()
        ))),
    }
}

/// Reads the shard files of `dirs` (each `DIR/`[`SHARD_FILE`]) of `study` and checks that they
/// are one split: the same study, arguments and N, every K once, every simulation once.
///
/// # Errors
/// [`Error::Input`] naming the folder of a missing, unreadable or mismatched file, a K given
/// twice or missing, a simulation missing.
pub(crate) fn read_shards<T: for<'de> Deserialize<'de>>(
    study: &str,
    dirs: &[PathBuf],
) -> Result<Merged<T>, Error> {
    let mut files: Vec<(PathBuf, ShardFile<T>)> = Vec::new();
    for dir in dirs {
        let path = dir.join(SHARD_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        let file: ShardFile<T> = serde_json::from_str(&text)
            .map_err(|e| Error::Input(format!("{}: not a shard file: {e}", path.display())))?;
        if file.format != FORMAT {
            return Err(Error::Input(format!(
                "{}: format {:?}, this program reads {FORMAT:?}",
                path.display(),
                file.format
            )));
        }
        if file.study != study {
            return Err(Error::Input(format!(
                "{}: a shard of {}, not of {study}",
                path.display(),
                file.study
            )));
        }
        files.push((path, file));
    }
    let Some((first_path, first)) = files.first() else {
        return Err(Error::Input("merge: give the shards' folders".into()));
    };
    let (n, jobs, arguments) = (first.shard.1, first.jobs, &first.arguments);
    let mut seen = vec![None::<&Path>; n];
    for (path, f) in &files {
        if f.shard.1 != n || f.jobs != jobs || &f.arguments != arguments {
            return Err(Error::Input(format!(
                "{} and {} are not of one split: shard {}/{} of {} simulations with arguments {:?} against {}/{} of {} with {:?}",
                path.display(),
                first_path.display(),
                f.shard.0,
                f.shard.1,
                f.jobs,
                f.arguments,
                first.shard.0,
                n,
                jobs,
                arguments
            )));
        }
        let k = f.shard.0;
        if k == 0 || k > n {
            return Err(Error::Input(format!("{}: shard {k}/{n}", path.display())));
        }
        if let Some(other) = seen[k - 1] {
            return Err(Error::Input(format!(
                "shard {k}/{n} is given twice: {} and {}",
                other.display(),
                path.display()
            )));
        }
        seen[k - 1] = Some(path);
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        return Err(Error::Input(format!(
            "shard {}/{n} is missing: give the folders of all {n} shards",
            k + 1
        )));
    }
    let batches = first.wall_seconds.len();
    let mut wall_seconds = vec![0.0f64; batches];
    let mut results: Vec<Option<(T, f64)>> = (0..jobs).map(|_| None).collect();
    for (path, f) in files {
        for (w, s) in wall_seconds.iter_mut().zip(&f.wall_seconds) {
            *w = w.max(*s);
        }
        let shard = Shard {
            index: f.shard.0,
            count: n,
        };
        for r in f.records {
            if r.job >= jobs || !shard.owns(r.job) || results[r.job].is_some() {
                return Err(Error::Input(format!(
                    "{}: simulation {} does not belong to shard {}/{n} or is there twice",
                    path.display(),
                    r.job,
                    shard.index
                )));
            }
            results[r.job] = Some((r.result, r.seconds));
        }
    }
    let results = results
        .into_iter()
        .enumerate()
        .map(|(j, r)| {
            r.ok_or_else(|| {
                Error::Input(format!(
                    "simulation {j} is in no shard (shard {}/{n} should hold it)",
                    j % n + 1
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(Merged {
        results,
        wall_seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_own_every_job_once() {
        let n = 3;
        let shards: Vec<Shard> = (1..=n)
            .map(|k| format!("{k}/{n}").parse().unwrap())
            .collect();
        for job in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.owns(job)).count(), 1);
        }
        for bad in ["0/2", "3/2", "1", "a/b", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn recorded_arguments_drop_the_shard_the_output_and_the_progress_bar() {
        let args: Vec<String> = [
            "--quick",
            "--shard",
            "1/2",
            "--out",
            "x",
            "--no-progress",
            "--out=y",
            "--friction",
            "0.04",
        ]
        .map(String::from)
        .to_vec();
        assert_eq!(recorded_arguments(&args), ["--quick", "--friction", "0.04"]);
    }

    #[test]
    fn failures_round_trip_through_the_record_bit_for_bit() {
        let f = SimulationFailure {
            simulation: "K5R_squat LDCS".into(),
            frames: 120,
            cause: FailureCause::Frames {
                failed: 3,
                first: FrameReport {
                    frame: 12,
                    time_s: 0.12,
                    status: FrameStatus::ModelError("overlap".into()),
                    iterations: 200,
                    worst_dof: Dof::Si,
                    worst_residual: f64::NAN,
                    residual_ratio: 0.1 + 0.2,
                },
            },
        };
        let text = serde_json::to_string(&f).unwrap();
        let back: SimulationFailure = serde_json::from_str(&text).unwrap();
        assert_eq!(back.to_string(), f.to_string());
        let FailureCause::Frames { first, .. } = back.cause else {
            panic!()
        };
        assert!(first.worst_residual.is_nan());
        assert_eq!(first.residual_ratio.to_bits(), (0.1f64 + 0.2).to_bits());
    }
}
