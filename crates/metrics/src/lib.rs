//! # arthro-metrics
//!
//! Error and agreement metrics for biomechanical time series: how far a simulated curve is
//! from a measured one (RMSE, maximum and mean absolute error, the range of the signed error),
//! how much a peak changed (percent change of the maximum, as Fregly et al. 2008 report it),
//! and how two quantities co-vary (Pearson's r; Spearman's r_s with tied ranks averaged, as
//! `scipy.stats.spearmanr`).
//!
//! Every function takes plain `&[f64]` slices of equal length, returns a value in the unit of
//! its inputs (percent for percent change; dimensionless for correlations) and returns a
//! [`MetricsError`] instead of NaN for empty input, length mismatch, NaN or infinite samples
//! and constant series in correlations. Nothing here knows about knees.
//!
//! ```
//! use arthro_metrics::{max_abs_error, percent_change_of_max, rmse, spearman};
//!
//! let measured = [0.0, 1.0, 2.0, 3.0];   // mm
//! let simulated = [0.0, 1.5, 2.0, 2.0];  // mm
//! assert_eq!(rmse(&measured, &simulated)?, (1.25f64 / 4.0).sqrt()); // mm
//! assert_eq!(max_abs_error(&measured, &simulated)?, 1.0);           // mm
//!
//! // A peak contact force rising from 1000 N to 1086 N is a change of +8.6 %.
//! let change = percent_change_of_max(&[200.0, 1000.0, 300.0], &[210.0, 1086.0, 290.0])?;
//! assert!((change - 8.6).abs() < 1e-12);
//!
//! // Spearman's r_s sees only order: any increasing transform gives 1.
//! let slope = [-5.0, -3.0, -1.0, 1.0, 3.0];
//! let force = slope.map(f64::exp);
//! assert_eq!(spearman(&slope, &force)?, 1.0);
//! # Ok::<(), arthro_metrics::MetricsError>(())
//! ```
#![deny(missing_docs)]

pub mod correlation;
mod error;
pub mod errors;

pub use correlation::{average_ranks, pearson, spearman};
pub use error::{MetricsError, Series};
pub use errors::{
    ErrorRange, error_range, largest_abs_percent_change_of_max, max_abs_error, mean_abs_error,
    percent_change_of_max, rmse,
};

/// Compiles (and, where it needs no files, runs) the README's example as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
