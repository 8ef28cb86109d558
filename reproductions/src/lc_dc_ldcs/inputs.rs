//! The trials of the study: reading them, the right-knee frame, the low-pass filter.

use std::path::{Path, PathBuf};

use arthro::data::{CamsKneeOptions, CanonicalChannel, Side, Trial, read_cams_knee};
use arthro::signal::{FilterKind, ZeroLagFilter};

use super::{CUTOFF_HZ, FilterReading};
use crate::Error;

/// One trial: its measured data and, for synthetic data, the truth behind them.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialInput {
    /// Name (file stem, for example `K5R_level_walking`).
    pub name: String,
    /// The measured trial (canonical channels), right-knee frame.
    pub measured: Trial,
    /// The true trial on the same time base, right-knee frame; `None` for real data.
    pub truth: Option<Trial>,
}

impl TrialInput {
    /// A trial from its parts, both put into the right-knee frame (a left knee as recorded is
    /// mirrored: [`Trial::to_right_knee_frame`]).
    pub fn new(name: impl Into<String>, measured: Trial, truth: Option<Trial>) -> Self {
        Self {
            name: name.into(),
            measured: measured.to_right_knee_frame(),
            truth: truth.map(|t| t.to_right_knee_frame()),
        }
    }

    /// The activity from the measured trial's metadata, if any.
    pub fn activity(&self) -> Option<&str> {
        self.measured.metadata.activity.as_deref()
    }

    /// The measured trial's twelve canonical channels low-passed at [`CUTOFF_HZ`] with
    /// `reading` (the truth is left as it is: it is what the filtered measurement estimates).
    ///
    /// # Errors
    /// A missing canonical channel, an uneven time base, or a trial too short to filter.
    pub fn filtered(mut self, reading: FilterReading) -> Result<Self, Error> {
        let fs = self.measured.sampling_rate_hz().ok_or_else(|| {
            Error::Input(format!(
                "{}: the time base is not evenly spaced (resample it first)",
                self.name
            ))
        })?;
        let filter = ZeroLagFilter::new(reading.design(), FilterKind::LowPass, CUTOFF_HZ, fs)?;
        for c in CanonicalChannel::ALL {
            let x = self
                .measured
                .values_mut(c.name())
                .ok_or_else(|| Error::Input(format!("{}: no `{}` channel", self.name, c.name())))?;
            let y = filter.apply(x)?;
            x.copy_from_slice(&y);
        }
        if let Some(t) = &self.truth
            && t.len() != self.measured.len()
        {
            return Err(Error::Input(format!(
                "{}: the true trial has {} frames, the measured one {}",
                self.name,
                t.len(),
                self.measured.len()
            )));
        }
        Ok(self)
    }
}

fn csv_files(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("csv")))
        .collect();
    files.sort();
    Ok(files)
}

/// A canonical CSV trial, else the CAMS-Knee processed CSV layout (side from the file name's
/// subject code, `K1L` -> left, as CAMS-Knee names them; right when it has none).
fn read_trial(path: &Path) -> Result<Trial, Error> {
    match Trial::read_csv(path) {
        Ok(t) => Ok(t),
        Err(canonical) => {
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            let options = stem
                .split(['_', '-', ' '])
                .find_map(|code| CamsKneeOptions::for_subject(code).ok())
                .unwrap_or_else(|| CamsKneeOptions::new(Side::Right));
            read_cams_knee(path, &options).map_err(|_| Error::Data(canonical))
        }
    }
}

/// The trials in `dir`: `dir/measured/*.csv` with their `dir/true/*.csv` when `dir/measured`
/// exists (the datasets-synthetic layout), else `dir/*.csv` as measured trials without truth
/// (canonical CSV or the CAMS-Knee layout). Sorted by file name.
///
/// # Errors
/// Reading a directory or a file; a measured trial without its true file; no trials.
pub fn load_trials(dir: &Path) -> Result<Vec<TrialInput>, Error> {
    let measured_dir = dir.join("measured");
    if measured_dir.is_dir() {
        load_trial_dirs(&measured_dir, Some(&dir.join("true")))
    } else {
        load_trial_dirs(dir, None)
    }
}

/// The trials `measured/*.csv` (canonical CSV or the CAMS-Knee layout), each with the true
/// trial of the same file name in `truth` if given (canonical CSV; for instance the
/// datasets-synthetic `DIR/true` and one error model's `DIR/measured-kinematic-x0.5`).
/// Sorted by file name.
///
/// # Errors
/// Reading a directory or a file; a measured trial without its true file; no trials.
pub(crate) fn load_trial_dirs(
    measured: &Path,
    truth: Option<&Path>,
) -> Result<Vec<TrialInput>, Error> {
    let mut out = Vec::new();
    for path in csv_files(measured)? {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("trial")
            .to_string();
        let measured_trial = read_trial(&path)?;
        let true_trial = match truth {
            Some(dir) => {
                let t = dir.join(format!("{name}.csv"));
                if !t.exists() {
                    return Err(Error::Input(format!(
                        "{}: no true trial {}",
                        path.display(),
                        t.display()
                    )));
                }
                Some(Trial::read_csv(&t)?)
            }
            None => None,
        };
        out.push(TrialInput::new(name, measured_trial, true_trial));
    }
    if out.is_empty() {
        return Err(Error::Input(format!(
            "no .csv trials in {}",
            measured.display()
        )));
    }
    Ok(out)
}
