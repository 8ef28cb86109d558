//! # arthro-signal
//!
//! Digital filtering and spectra for biomechanical signals, numerically identical to
//! `scipy.signal` (1.17) so that results can be checked against the tool most labs use:
//!
//! - Butterworth design, low- and high-pass, any order, as second-order sections
//!   ([`butter_sos`], scipy's `zpk2sos` pairing, odd orders included) or as a transfer function
//!   ([`butter_ba`]);
//! - causal filtering ([`sosfilt`], [`lfilter`]) with steady-state initial conditions
//!   ([`sosfilt_zi`], [`lfilter_zi`]);
//! - zero-phase filtering ([`sosfiltfilt`], [`filtfilt`]) with scipy's padding;
//! - the biomechanics "n-th order zero-lag" filter with an explicit choice between scipy's and
//!   Winter's reading ([`ZeroLagFilter`], [`ZeroLagDesign`]);
//! - frequency responses ([`sos_response`], [`ba_response`]);
//! - Welch PSD and periodogram ([`welch`], [`periodogram`]) built on `realfft`;
//! - band power and the CoP jitter index ([`band_power`], [`jitter_index`]).
//!
//! Frequencies are in hertz, sampling rates in hertz; signals keep their own unit, and a PSD is
//! in unit^2/Hz.
//!
//! ## The two readings of "4th-order zero-lag Butterworth, 6 Hz" (at 100 Hz)
//!
//! | reading | design | -3 dB of the whole filter |
//! |---|---|---|
//! | [`ZeroLagDesign::ScipyOrder`]`(4)` | `butter(4, 6 Hz)` then `sosfiltfilt` | 5.387 Hz |
//! | [`ZeroLagDesign::WinterCorrected`]` { order_total: 4 }` | `butter(2, 7.431 Hz)` forward and backward | 6.000 Hz |
//!
//! ```
//! use arthro_signal::{FilterKind, ZeroLagDesign, ZeroLagFilter, welch, WelchOptions};
//!
//! // 2 s of a 1 Hz movement with 20 Hz noise, sampled at 100 Hz.
//! let fs = 100.0;
//! let x: Vec<f64> = (0..200)
//!     .map(|i| {
//!         let t = i as f64 / fs;
//!         (2.0 * std::f64::consts::PI * t).sin() + 0.1 * (40.0 * std::f64::consts::PI * t).sin()
//!     })
//!     .collect();
//!
//! // The caller says which reading of "4th order, 6 Hz" is meant.
//! let filter = ZeroLagFilter::new(
//!     ZeroLagDesign::WinterCorrected { order_total: 4 },
//!     FilterKind::LowPass,
//!     6.0,
//!     fs,
//! )?;
//! assert!((filter.minus_3db_hz() - 6.0).abs() < 1e-9);
//! let y = filter.apply(&x)?;
//! assert_eq!(y.len(), x.len());
//!
//! // The 20 Hz noise is gone: its power above 10 Hz drops by orders of magnitude.
//! let before = welch(&x, fs, &WelchOptions::default())?.band_power(10.0, 50.0)?;
//! let after = welch(&y, fs, &WelchOptions::default())?.band_power(10.0, 50.0)?;
//! assert!(after < 1e-3 * before);
//! # Ok::<(), arthro_signal::SignalError>(())
//! ```
#![deny(missing_docs)]

mod band_power;
mod butter;
mod complex;
mod error;
mod filtfilt;
mod freqz;
mod lfilter;
mod welch;
mod zero_lag;
mod zpk2sos;

pub use band_power::{band_power, jitter_index};
pub use butter::{
    FilterKind, MAX_ORDER, MIN_NORMALISED_CUTOFF, TransferFunction, Zpk, butter_ba, butter_sos,
    butter_zpk,
};
pub use error::SignalError;
pub use filtfilt::{FiltFiltOptions, PadType, filtfilt, sosfiltfilt, sosfiltfilt_default_pad_len};
pub use freqz::{ba_response, sos_response};
pub use lfilter::{lfilter, lfilter_zi, sosfilt, sosfilt_zi};
pub use welch::{
    Detrend, PeriodogramOptions, Scaling, Spectrum, WelchOptions, Window, periodogram, welch,
    window,
};
pub use zero_lag::{ZeroLagDesign, ZeroLagFilter};
pub use zpk2sos::Section;

/// Compiles and runs the README's example as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
