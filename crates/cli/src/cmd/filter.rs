//! `arthro filter`: zero-lag Butterworth low-pass filtering of every numeric column of a CSV
//! file (arthro-signal's `ZeroLagFilter`), with the reading of "n-th order zero-lag" chosen
//! explicitly.

use std::path::{Path, PathBuf};

use anyhow::Context;
use arthro_data::NumericTable;
use arthro_signal::{FilterKind, ZeroLagDesign, ZeroLagFilter};

/// Which reading of "n-th order zero-lag Butterworth at the cut-off" to apply.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ZeroPhase {
    /// scipy: butter(order, cutoff) run forward and backward (sosfiltfilt); the whole filter is
    /// -6 dB at the cut-off (order 4, 6 Hz at 100 Hz: -3 dB at 5.39 Hz).
    Scipy,
    /// Winter: --order is the order of the whole zero-lag filter (even; 4 = a 2nd-order design
    /// run twice), cut-off corrected so the whole filter is -3 dB exactly at --cutoff.
    Winter,
}

/// Arguments of `arthro filter`.
///
/// Filters every column except `time_s` with a zero-lag (forward-backward) low-pass
/// Butterworth filter, padded as scipy's sosfiltfilt pads (odd extension). Columns keep their
/// units; the output has the same header and row count.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input CSV: a header row of column names, then one row of numbers per sample.
    #[arg(value_name = "IN.csv")]
    pub input: PathBuf,
    /// Output CSV (written atomically: a temporary file, then renamed).
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    pub output: PathBuf,
    /// Cut-off frequency, Hz (the -3 dB point of the whole filter with --zero-phase winter;
    /// the design cut-off of one pass with --zero-phase scipy).
    #[arg(long, value_name = "HZ")]
    pub cutoff: f64,
    /// Filter order: of one pass with --zero-phase scipy; of the whole zero-lag filter (even)
    /// with --zero-phase winter.
    #[arg(long, value_name = "N")]
    pub order: usize,
    /// Reading of "n-th order zero-lag" (no default: the two differ by ~10 % in -3 dB point).
    #[arg(long = "zero-phase", value_enum, value_name = "READING")]
    pub zero_phase: ZeroPhase,
    /// Sampling rate, Hz. Default: from the `time_s` column, which must then be evenly spaced
    /// (relative tolerance 1e-6 on each step).
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
}

/// Name of the time column, which is never filtered.
pub(crate) const TIME_COLUMN: &str = "time_s";

/// Relative tolerance on the steps of `time_s` for it to count as evenly spaced.
const SPACING_TOLERANCE: f64 = 1e-6;

/// The sampling rate in Hz: `fs` if given, else `1 / mean step` of an evenly spaced `time_s`
/// (every step within a relative 1e-6 of the median step).
pub(crate) fn sampling_rate(
    table: &NumericTable,
    fs: Option<f64>,
    path: &Path,
) -> anyhow::Result<f64> {
    if let Some(fs) = fs {
        if !(fs.is_finite() && fs > 0.0) {
            anyhow::bail!("invalid --fs {fs}: the sampling rate must be a positive number of Hz");
        }
        // A given rate still needs samples in time order: filtering a shuffled or repeated
        // time column would silently mix samples.
        if let Some(t) = table.column(TIME_COLUMN)
            && let Some(i) = t
                .windows(2)
                .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            anyhow::bail!(
                "{}: `{TIME_COLUMN}` does not increase between data rows {} and {} ({} s then {} s); sort the samples, drop repeated ones, or remove the column",
                path.display(),
                i + 1,
                i + 2,
                t[i],
                t[i + 1]
            );
        }
        return Ok(fs);
    }
    let file = path.display();
    let t = table.column(TIME_COLUMN).with_context(|| {
        format!("{file}: no `{TIME_COLUMN}` column to take the sampling rate from; pass --fs HZ")
    })?;
    if t.len() < 2 {
        anyhow::bail!(
            "{file}: `{TIME_COLUMN}` has {} sample(s); at least 2 are needed to take the sampling rate from it (or pass --fs HZ)",
            t.len()
        );
    }
    let mean_step = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if mean_step.is_nan() || mean_step <= 0.0 {
        anyhow::bail!("{file}: `{TIME_COLUMN}` does not increase; pass --fs HZ");
    }
    // Each step is compared with the median step, so that one gap is reported where it is.
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mut sorted = steps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    for (i, step) in steps.drain(..).enumerate() {
        if (step - median).abs() > SPACING_TOLERANCE * median.abs() {
            anyhow::bail!(
                "{file}: `{TIME_COLUMN}` is unevenly spaced: the step between data rows {} and {} is {step} s, the median step is {median} s (relative tolerance {SPACING_TOLERANCE}); resample the file or pass --fs HZ",
                i + 1,
                i + 2
            );
        }
    }
    Ok(1.0 / mean_step)
}

/// Runs `arthro filter`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::input::check_output(&args.output, &[&args.input])?;
    let table = NumericTable::read_csv(&args.input)?;
    let file = args.input.display();
    let fs = sampling_rate(&table, args.fs, &args.input)?;
    let design = match args.zero_phase {
        ZeroPhase::Scipy => ZeroLagDesign::ScipyOrder(args.order),
        ZeroPhase::Winter => ZeroLagDesign::WinterCorrected {
            order_total: args.order,
        },
    };
    let filter = ZeroLagFilter::new(design, FilterKind::LowPass, args.cutoff, fs)
        .with_context(|| format!("cannot design the filter for {file} (sampling rate {fs} Hz)"))?;
    let mut out = NumericTable::default();
    for (name, column) in table.iter() {
        let values = if name == TIME_COLUMN {
            column.to_vec()
        } else {
            filter
                .apply(column)
                .with_context(|| format!("{file}: column `{name}`"))?
        };
        out.push_column(name, values)?;
    }
    // Keep the `#` metadata lines (subject, side, ...) so a filtered trial is still a trial.
    out.set_comments(table.comments().to_vec());
    out.write_csv_atomic(&args.output)?;
    Ok(())
}
