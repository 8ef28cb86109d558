//! Butterworth design: a port of `scipy.signal.butter` (via `iirfilter`, `buttap`,
//! `lp2lp_zpk` / `lp2hp_zpk`, `bilinear_zpk`, `zpk2sos`, `zpk2tf`) for low- and high-pass
//! digital filters, with the same operation order so coefficients agree to a few ulp.

use crate::complex::{C64, div, poly, prod};
use crate::error::{SignalError, check_fs};
use crate::zpk2sos::{Section, zpk2sos};

/// Pass band of a filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FilterKind {
    /// Keeps frequencies below the cut-off (`btype='lowpass'`).
    LowPass,
    /// Keeps frequencies above the cut-off (`btype='highpass'`).
    HighPass,
}

/// Zeros, poles (in the z-plane) and gain of a digital filter, as `output='zpk'` gives them.
#[derive(Debug, Clone, PartialEq)]
pub struct Zpk {
    /// Zeros, real and imaginary parts.
    pub zeros: Vec<(f64, f64)>,
    /// Poles, real and imaginary parts.
    pub poles: Vec<(f64, f64)>,
    /// Gain (dimensionless).
    pub gain: f64,
}

/// Transfer-function coefficients `b` (numerator) and `a` (denominator) in scipy's order,
/// `H(z) = (b[0] + b[1] z^-1 + ...) / (a[0] + a[1] z^-1 + ...)`.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    /// Numerator coefficients.
    pub b: Vec<f64>,
    /// Denominator coefficients, `a[0] = 1` for Butterworth designs.
    pub a: Vec<f64>,
}

struct ZpkC {
    z: Vec<C64>,
    p: Vec<C64>,
    k: f64,
}

/// Highest accepted filter order. Biomechanical data use orders 2-8; far above, the poles
/// crowd the unit circle, the sections lose every digit (order 1000 gives NaN coefficients) and
/// the design and padding grow without bound (order 10^5 runs for ever, 4e9 exhausts memory).
pub const MAX_ORDER: usize = 64;

/// Lowest accepted normalised cut-off `fc / (fs / 2)`. Below it the poles of the digital
/// filter round onto `z = 1` in `f64` and the filter has no usable steady state.
pub const MIN_NORMALISED_CUTOFF: f64 = 1e-6;

/// Checks order, sampling rate and cut-off as `scipy.signal.iirfilter` does, and bounds the
/// order by [`MAX_ORDER`] and the normalised cut-off from below by [`MIN_NORMALISED_CUTOFF`].
pub(crate) fn check_design(order: usize, cutoff_hz: f64, fs_hz: f64) -> Result<(), SignalError> {
    if order == 0 {
        return Err(SignalError::ZeroOrder { order });
    }
    if order > MAX_ORDER {
        return Err(SignalError::OrderTooHigh {
            order,
            max: MAX_ORDER,
        });
    }
    check_fs(fs_hz)?;
    let nyquist_hz = fs_hz / 2.0;
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < nyquist_hz) {
        return Err(SignalError::InvalidCutoff {
            cutoff_hz,
            nyquist_hz,
        });
    }
    // scipy tests the normalised frequency Wn = fc / (fs / 2) against (0, 1); rounding can put
    // a cut-off a hair below Nyquist at Wn = 1.
    let wn = cutoff_hz / (fs_hz / 2.0);
    if !(wn > 0.0 && wn < 1.0) {
        return Err(SignalError::InvalidCutoff {
            cutoff_hz,
            nyquist_hz,
        });
    }
    if wn < MIN_NORMALISED_CUTOFF {
        return Err(SignalError::CutoffTooLow {
            cutoff_hz,
            min_hz: MIN_NORMALISED_CUTOFF * nyquist_hz,
        });
    }
    Ok(())
}

fn design(order: usize, cutoff_hz: f64, fs_hz: f64, kind: FilterKind) -> Result<ZpkC, SignalError> {
    check_design(order, cutoff_hz, fs_hz)?;
    let n = order;
    // buttap: p = -exp(1j * pi * m / (2 N)), m = -N+1, -N+3, ..., N-1
    let p_analog: Vec<C64> = (0..n)
        .map(|i| {
            let m = -(n as f64) + 1.0 + 2.0 * i as f64;
            let theta = std::f64::consts::PI * m / (2 * n) as f64;
            C64::new(-theta.cos(), -theta.sin())
        })
        .collect();
    // iirfilter: Wn = Wn / (fs / 2); fs = 2; warped = 2 * fs * tan(pi * Wn / fs)
    let wn = cutoff_hz / (fs_hz / 2.0);
    let fs_design = 2.0;
    let warped = 2.0 * fs_design * (std::f64::consts::PI * wn / fs_design).tan();
    let (z_a, p_a, k_a) = match kind {
        FilterKind::LowPass => {
            // lp2lp_zpk: scale radially; k = wo ** degree
            let p: Vec<C64> = p_analog.iter().map(|p| p * warped).collect();
            (Vec::new(), p, warped.powf(n as f64))
        }
        FilterKind::HighPass => {
            // lp2hp_zpk: p = wo / p, zeros at the origin, k = real(prod(-z) / prod(-p))
            let wo = C64::new(warped, 0.0);
            let p: Vec<C64> = p_analog.iter().map(|&p| div(wo, p)).collect();
            let k = div(C64::new(1.0, 0.0), prod(p_analog.iter().map(|p| -p))).re;
            (vec![C64::new(0.0, 0.0); n], p, k)
        }
    };
    // bilinear_zpk with fs = 2: fs2 = 4; z -> (fs2 + z) / (fs2 - z), zeros at infinity -> -1
    let fs2 = C64::new(2.0 * fs_design, 0.0);
    let degree = p_a.len() - z_a.len();
    let mut z: Vec<C64> = z_a.iter().map(|&z| div(fs2 + z, fs2 - z)).collect();
    z.extend(std::iter::repeat_n(C64::new(-1.0, 0.0), degree));
    let p: Vec<C64> = p_a.iter().map(|&p| div(fs2 + p, fs2 - p)).collect();
    let k = k_a
        * div(
            prod(z_a.iter().map(|&z| fs2 - z)),
            prod(p_a.iter().map(|&p| fs2 - p)),
        )
        .re;
    Ok(ZpkC { z, p, k })
}

/// Butterworth design as second-order sections, identical (to float rounding) to
/// `scipy.signal.butter(order, cutoff_hz, btype, fs=fs_hz, output='sos')`.
///
/// `cutoff_hz` is the -3 dB frequency of one causal pass, in hertz; `fs_hz` the sampling rate in
/// hertz. The digital design is the bilinear transform of the analog prototype with the cut-off
/// pre-warped, `w_a = 4 tan(pi f_c / f_s)` in scipy's normalisation (Oppenheim & Schafer,
/// *Discrete-Time Signal Processing*, 3rd ed., section 7.1.2).
///
/// # Errors
/// [`SignalError::ZeroOrder`] for order 0, [`SignalError::InvalidSamplingRate`], and
/// [`SignalError::InvalidCutoff`] unless `0 < cutoff_hz < fs_hz / 2`.
///
/// ```
/// use arthro_signal::{butter_sos, FilterKind};
/// let sos = butter_sos(4, 6.0, 100.0, FilterKind::LowPass)?;
/// assert_eq!(sos.len(), 2);
/// # Ok::<(), arthro_signal::SignalError>(())
/// ```
pub fn butter_sos(
    order: usize,
    cutoff_hz: f64,
    fs_hz: f64,
    kind: FilterKind,
) -> Result<Vec<Section>, SignalError> {
    let d = design(order, cutoff_hz, fs_hz, kind)?;
    Ok(zpk2sos(&d.z, &d.p, d.k))
}

/// Butterworth design as a transfer function `(b, a)`, identical (to float rounding) to
/// `scipy.signal.butter(order, cutoff_hz, btype, fs=fs_hz, output='ba')`.
///
/// The polynomial form loses precision quickly as the order rises and the cut-off falls
/// (a well-known property of expanded polynomials, see the scipy `butter` notes); prefer
/// [`butter_sos`] for filtering.
///
/// # Errors
/// As [`butter_sos`].
pub fn butter_ba(
    order: usize,
    cutoff_hz: f64,
    fs_hz: f64,
    kind: FilterKind,
) -> Result<TransferFunction, SignalError> {
    let d = design(order, cutoff_hz, fs_hz, kind)?;
    // zpk2tf: b = k * poly(z), a = poly(p) (real parts: both sets are conjugate-closed)
    let b = poly(&d.z).iter().map(|c| d.k * c.re).collect();
    let a = poly(&d.p).iter().map(|c| c.re).collect();
    Ok(TransferFunction { b, a })
}

/// Butterworth design as zeros, poles and gain, as `scipy.signal.butter(..., output='zpk')`.
///
/// # Errors
/// As [`butter_sos`].
pub fn butter_zpk(
    order: usize,
    cutoff_hz: f64,
    fs_hz: f64,
    kind: FilterKind,
) -> Result<Zpk, SignalError> {
    let d = design(order, cutoff_hz, fs_hz, kind)?;
    Ok(Zpk {
        zeros: d.z.iter().map(|c| (c.re, c.im)).collect(),
        poles: d.p.iter().map(|c| (c.re, c.im)).collect(),
        gain: d.k,
    })
}
