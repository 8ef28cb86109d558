//! The study kit: what every study shares. The solver settings ([`solver_options`]), the
//! progress bar ([`progress_bar`]), the one atomic file writer ([`write_file`]), the series of
//! a simulation read by their [`Series`](arthro::scenarios::Series) ([`series`]), the failed
//! simulation ([`SimulationFailure`]), the figures' canvas and panels ([`figure`]) and the
//! claims with their verdicts, `claims.csv` and the reports' claims table ([`claims`]), and the
//! split of a study over machines ([`shard`]).

pub mod claims;
pub mod failure;
pub mod figure;
mod series;
pub mod shard;

use std::path::{Path, PathBuf};

use arthro::scenarios::SolverOptions;
use indicatif::{ProgressBar, ProgressStyle};

use crate::Error;

pub use claims::{
    CLAIMS_HEADER, Claim, ClaimCounts, ClaimsTable, Judged, claims_csv, correlation_holds,
    within_factor, write_claims,
};
pub use failure::SimulationFailure;
pub use series::{ligament_tension, series};

/// The studies' solver settings: residual tolerances 1e-2 N and 1 N*mm per radian (three orders
/// of magnitude below the load errors of the trials, tens of N), 200 iterations per attempt.
/// datasets-synthetic's truth model uses the same tolerances.
pub fn solver_options() -> SolverOptions {
    SolverOptions {
        max_iterations: 200,
        force_tolerance: 1e-2,
        moment_tolerance: 1.0,
        ..SolverOptions::default()
    }
}

/// A progress bar over `len` simulations labelled `message`, or a hidden one when `enabled`
/// is false (`--no-progress`).
pub fn progress_bar(len: usize, message: &str, enabled: bool) -> ProgressBar {
    if !enabled {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{msg} [{elapsed_precise}] {bar:40} {pos}/{len} simulations")
    {
        bar.set_style(style);
    }
    bar.set_message(message.to_string());
    bar
}

/// Writes `text` to `out/name` atomically (arthro-data's [`arthro::data::write_text_atomic`]),
/// the one way the studies write their tables, figures and reports. An existing `out/name`
/// that is not a writable regular file (a directory, a symbolic link, a device) is refused
/// rather than replaced (arthro-data's [`arthro::data::check_output_path`]).
///
/// # Errors
/// [`Error::Data`] naming the path when it is refused or cannot be written.
pub fn write_file(out: &Path, name: &str, text: &str) -> Result<PathBuf, Error> {
    let path = out.join(name);
    arthro::data::write_text_atomic(&path, text)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_file_writes_atomically_and_refuses_a_path_that_is_not_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = write_file(dir.path(), "t.csv", "a,b\n").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "a,b\n");
        std::fs::create_dir(dir.path().join("d.csv")).unwrap();
        let e = write_file(dir.path(), "d.csv", "x").unwrap_err();
        assert!(e.to_string().contains("d.csv"), "{e}");
        assert!(dir.path().join("d.csv").is_dir());
    }
}
