//! What every study shares: the solver settings and the progress bar.

use arthro::scenarios::SolverOptions;
use indicatif::{ProgressBar, ProgressStyle};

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
