//! The error type of arthro-signal.

/// Everything that can go wrong in arthro-signal.
///
/// Every fallible function of the crate returns this type; none of them panics on user input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SignalError {
    /// The input signal (or coefficient vector) has no samples. Pass at least one sample.
    #[error("empty input: {what} has no samples")]
    Empty {
        /// Which input was empty.
        what: &'static str,
    },
    /// A sample is NaN or infinite. Clean or interpolate the signal before filtering.
    #[error("non-finite value {value} in {what} at index {index}")]
    NonFinite {
        /// Which input holds the value.
        what: &'static str,
        /// Index of the first non-finite value (0-based).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The filter order is 0. Use an order of at least 1.
    #[error("filter order must be at least 1, got {order}")]
    ZeroOrder {
        /// The order given.
        order: usize,
    },
    /// The filter order exceeds [`crate::MAX_ORDER`].
    #[error(
        "filter order {order} is above the maximum {max}: such a Butterworth filter cannot be represented in f64 (data filtering uses orders 2-8)"
    )]
    OrderTooHigh {
        /// The order given.
        order: usize,
        /// The largest accepted order.
        max: usize,
    },
    /// The cut-off is so low relative to the sampling rate that the filter's poles round onto
    /// `z = 1`; raise the cut-off or downsample first.
    #[error(
        "cut-off {cutoff_hz} Hz is too low for the sampling rate: below {min_hz} Hz (1e-6 of Nyquist) the filter's poles round onto z = 1"
    )]
    CutoffTooLow {
        /// The cut-off given, Hz.
        cutoff_hz: f64,
        /// The lowest accepted cut-off at this sampling rate, Hz.
        min_hz: f64,
    },
    /// Winter's reading needs an even total order (a design of half that order run twice).
    #[error(
        "the zero-lag total order must be even and at least 2 (a design of half that order run forward and backward), got {order_total}"
    )]
    OddZeroLagOrder {
        /// The total order given.
        order_total: usize,
    },
    /// The sampling rate is not a finite positive number of hertz.
    #[error("sampling rate must be finite and > 0 Hz, got {fs_hz} Hz")]
    InvalidSamplingRate {
        /// The sampling rate given, Hz.
        fs_hz: f64,
    },
    /// The cut-off is not strictly between 0 and the Nyquist frequency `fs / 2`.
    #[error("cut-off must satisfy 0 < cut-off < Nyquist = {nyquist_hz} Hz, got {cutoff_hz} Hz")]
    InvalidCutoff {
        /// The cut-off given, Hz.
        cutoff_hz: f64,
        /// The Nyquist frequency `fs / 2`, Hz.
        nyquist_hz: f64,
    },
    /// The Winter-corrected cut-off would reach the Nyquist frequency: lower the cut-off.
    #[error(
        "Winter's correction moves the design cut-off from {cutoff_hz} Hz to {corrected_hz} Hz, at or above Nyquist = {nyquist_hz} Hz"
    )]
    CorrectedCutoffTooHigh {
        /// The requested -3 dB point, Hz.
        cutoff_hz: f64,
        /// The corrected design cut-off, Hz.
        corrected_hz: f64,
        /// The Nyquist frequency, Hz.
        nyquist_hz: f64,
    },
    /// The signal is not longer than the pad length of zero-phase filtering.
    /// Use a longer signal, a shorter `pad_len`, or `PadType::None`.
    #[error(
        "signal of {len} samples is too short for zero-phase filtering: it must be longer than the pad length {pad_len}"
    )]
    TooShortForPad {
        /// Number of samples given.
        len: usize,
        /// Pad length (samples at each end).
        pad_len: usize,
    },
    /// `nperseg` was given explicitly and exceeds the signal length.
    #[error("nperseg = {nperseg} is larger than the signal length {len}")]
    NpersegTooLarge {
        /// The segment length asked for, samples.
        nperseg: usize,
        /// The signal length, samples.
        len: usize,
    },
    /// A spectral option is inconsistent (nperseg 0, noverlap >= nperseg, nfft < nperseg).
    #[error("invalid spectral options: {reason}")]
    InvalidSpectralOptions {
        /// What is wrong.
        reason: String,
    },
    /// Filter coefficients are unusable (leading denominator zero, `sos[3] != 1`, bad shapes).
    #[error("invalid filter coefficients: {reason}")]
    InvalidCoefficients {
        /// What is wrong.
        reason: String,
    },
    /// The frequency band is empty, reversed or not finite.
    #[error("invalid frequency band [{f_lo_hz}, {f_hi_hz}] Hz: {reason}")]
    InvalidBand {
        /// Lower edge, Hz.
        f_lo_hz: f64,
        /// Upper edge, Hz.
        f_hi_hz: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// Two inputs that must have the same length do not.
    #[error("length mismatch: {what} has {got} elements, expected {expected}")]
    LengthMismatch {
        /// Which input.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length required.
        expected: usize,
    },
}

/// Checks that `x` is non-empty and every value is finite.
pub(crate) fn check_signal(what: &'static str, x: &[f64]) -> Result<(), SignalError> {
    if x.is_empty() {
        return Err(SignalError::Empty { what });
    }
    check_finite(what, x)
}

/// Checks that every value of `x` is finite.
pub(crate) fn check_finite(what: &'static str, x: &[f64]) -> Result<(), SignalError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SignalError::NonFinite {
            what,
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}

/// Checks a sampling rate in hertz.
pub(crate) fn check_fs(fs_hz: f64) -> Result<(), SignalError> {
    if fs_hz.is_finite() && fs_hz > 0.0 {
        Ok(())
    } else {
        Err(SignalError::InvalidSamplingRate { fs_hz })
    }
}
