//! `arthro psd`: power spectral density of every numeric column of a CSV file (arthro-signal's
//! `welch` / `periodogram`, scipy's defaults).

use std::path::PathBuf;

use arthro_data::NumericTable;
use arthro_signal::{PeriodogramOptions, WelchOptions, periodogram, welch};

use super::filter::{TIME_COLUMN, sampling_rate};

/// Spectral estimator.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Welch: periodic Hann segments of --nperseg samples, half overlap, mean removed per
    /// segment, averaged (scipy.signal.welch defaults).
    Welch,
    /// Periodogram of the whole column: boxcar window, mean removed (scipy.signal.periodogram).
    Periodogram,
}

/// Arguments of `arthro psd`.
///
/// Writes one-sided PSDs, one column per input column except `time_s`, each in (its unit)^2/Hz
/// (`ap_mm` -> mm^2/Hz), after a first column `freq_Hz` of bin frequencies in Hz.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Input CSV: a header row of column names, then one row of numbers per sample.
    #[arg(value_name = "IN.csv")]
    pub input: PathBuf,
    /// Output CSV (written atomically): `freq_Hz` (Hz), then each column's PSD in unit^2/Hz.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    pub output: PathBuf,
    /// Sampling rate, Hz. Default: from the `time_s` column, which must then be evenly spaced
    /// (relative tolerance 1e-6 on each step).
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// Welch segment length, samples (default 256, shortened to the signal length when the
    /// signal is shorter, with a warning, as scipy does; an explicit value longer than the
    /// signal is an error).
    #[arg(long, value_name = "SAMPLES")]
    pub nperseg: Option<usize>,
    /// Spectral estimator.
    #[arg(long, value_enum, default_value = "welch")]
    pub method: Method,
}

/// Runs `arthro psd`.
pub fn run(args: Args) -> anyhow::Result<()> {
    super::input::check_output(&args.output, &[&args.input])?;
    let table = NumericTable::read_csv(&args.input)?;
    let file = args.input.display();
    let fs = sampling_rate(&table, args.fs, &args.input)?;
    if args.method == Method::Periodogram && args.nperseg.is_some() {
        anyhow::bail!(
            "--nperseg applies to --method welch only (a periodogram uses the whole signal)"
        );
    }
    let mut out = NumericTable::default();
    let mut warned = false;
    for (name, column) in table.iter().filter(|(n, _)| *n != TIME_COLUMN) {
        let spectrum = match args.method {
            Method::Welch => {
                let opts = WelchOptions {
                    nperseg: args.nperseg,
                    ..WelchOptions::default()
                };
                welch(column, fs, &opts)
            }
            Method::Periodogram => periodogram(column, fs, &PeriodogramOptions::default()),
        }
        .map_err(|e| anyhow::anyhow!("{file}: column `{name}`: {e}"))?;
        if spectrum.nperseg_clipped && !warned {
            eprintln!(
                "arthro psd: warning: nperseg = 256 is greater than the signal length {}, using nperseg = {}",
                column.len(),
                spectrum.nperseg
            );
            warned = true;
        }
        if out.width() == 0 {
            out.push_column("freq_Hz", spectrum.freqs_hz)?;
        }
        out.push_column(name, spectrum.psd)?;
    }
    if out.width() == 0 {
        anyhow::bail!("{file}: no column other than `{TIME_COLUMN}` to analyse");
    }
    out.write_csv_atomic(&args.output)?;
    Ok(())
}
