//! `arthro.butter`, `sosfilt`, `lfilter`, `sosfiltfilt`, `filtfilt`, `welch`, `periodogram`:
//! arthro-signal with numpy arrays, equal to `scipy.signal` (1.17) to float rounding.

use arthro_signal::{
    Detrend, FiltFiltOptions, FilterKind, PadType, PeriodogramOptions, Scaling, Section,
    SignalError, Spectrum, WelchOptions, Window,
};
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2};
use pyo3::prelude::*;
use pyo3::types::PyBool;

use crate::error::{arthro_error, to_py};

/// Registers the signal functions on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(butter, m)?)?;
    m.add_function(wrap_pyfunction!(sosfilt, m)?)?;
    m.add_function(wrap_pyfunction!(lfilter, m)?)?;
    m.add_function(wrap_pyfunction!(sosfiltfilt, m)?)?;
    m.add_function(wrap_pyfunction!(filtfilt, m)?)?;
    m.add_function(wrap_pyfunction!(welch, m)?)?;
    m.add_function(wrap_pyfunction!(periodogram, m)?)?;
    Ok(())
}

type Vector<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;
type Matrix<'py> = PyArrayLike2<'py, f64, AllowTypeChange>;

fn err(e: SignalError) -> PyErr {
    to_py(&e)
}

fn to_vec(x: &Vector<'_>) -> Vec<f64> {
    x.as_array().to_vec()
}

/// An `(n_sections, 6)` array as sections `[b0, b1, b2, a0, a1, a2]`.
fn to_sections(sos: &Matrix<'_>) -> PyResult<Vec<Section>> {
    let a = sos.as_array();
    if a.ncols() != 6 {
        return Err(arthro_error(format!(
            "sos must have shape (n_sections, 6), got ({}, {})",
            a.nrows(),
            a.ncols()
        )));
    }
    Ok(a.rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]])
        .collect())
}

fn sections_to_py<'py>(py: Python<'py>, sos: &[Section]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((sos.len(), 6), |(i, j)| sos[i][j]).into_pyarray(py)
}

fn filter_kind(btype: &str) -> PyResult<FilterKind> {
    match btype.to_ascii_lowercase().as_str() {
        "low" | "lowpass" => Ok(FilterKind::LowPass),
        "high" | "highpass" => Ok(FilterKind::HighPass),
        other => Err(arthro_error(format!(
            "btype {other:?} is not supported; use \"low\" (\"lowpass\") or \"high\" (\"highpass\")"
        ))),
    }
}

fn filtfilt_options(padtype: Option<&str>, padlen: Option<usize>) -> PyResult<FiltFiltOptions> {
    let pad_type = match padtype {
        None => PadType::None,
        Some(p) => match p {
            "odd" => PadType::Odd,
            "even" => PadType::Even,
            "constant" => PadType::Constant,
            other => {
                return Err(arthro_error(format!(
                    "padtype {other:?} is not supported; use \"odd\", \"even\", \"constant\" or None"
                )));
            }
        },
    };
    Ok(FiltFiltOptions {
        pad_type,
        pad_len: padlen,
    })
}

fn window_kind(window: &str) -> PyResult<Window> {
    match window {
        "hann" | "hanning" => Ok(Window::Hann),
        "boxcar" | "rectangular" | "rect" | "ones" => Ok(Window::Boxcar),
        other => Err(arthro_error(format!(
            "window {other:?} is not supported; use \"hann\" or \"boxcar\""
        ))),
    }
}

/// scipy's `detrend`: `"constant"`, `"linear"` or `False`.
fn detrend_kind(detrend: &Bound<'_, PyAny>) -> PyResult<Detrend> {
    if let Ok(b) = detrend.cast::<PyBool>() {
        if !b.is_true() {
            return Ok(Detrend::None);
        }
    } else if let Ok(s) = detrend.extract::<String>() {
        match s.as_str() {
            "constant" => return Ok(Detrend::Constant),
            "linear" => return Ok(Detrend::Linear),
            _ => {}
        }
    }
    Err(arthro_error(format!(
        "detrend {} is not supported; use \"constant\", \"linear\" or False",
        detrend.repr()?
    )))
}

fn scaling_kind(scaling: &str) -> PyResult<Scaling> {
    match scaling {
        "density" => Ok(Scaling::Density),
        "spectrum" => Ok(Scaling::Spectrum),
        other => Err(arthro_error(format!(
            "scaling {other:?} is not supported; use \"density\" or \"spectrum\""
        ))),
    }
}

type SpectrumArrays<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

fn spectrum_to_py(py: Python<'_>, s: Spectrum) -> SpectrumArrays<'_> {
    (s.freqs_hz.into_pyarray(py), s.psd.into_pyarray(py))
}

/// Digital Butterworth filter design, equal to
/// ``scipy.signal.butter(order, cutoff, btype, fs=fs, output=output)``.
///
/// Parameters
/// ----------
/// order : int
///     Filter order, >= 1 (odd orders included).
/// cutoff : float
///     -3 dB frequency of the single (causal) pass, Hz, 0 < cutoff < fs / 2.
/// fs : float
///     Sampling rate, Hz.
/// btype : {"low", "lowpass", "high", "highpass"}
///     Pass band.
/// output : {"sos", "ba"}
///     Second-order sections (scipy's ``zpk2sos`` pairing) or a transfer function.
///
/// Returns
/// -------
/// numpy.ndarray or tuple of numpy.ndarray
///     ``output="sos"``: an ``(n_sections, 6)`` array of rows ``[b0, b1, b2, a0, a1, a2]``;
///     ``output="ba"``: ``(b, a)``, numerator and denominator (dimensionless).
///
/// Raises
/// ------
/// ArthroError
///     Order 0, a cut-off outside (0, fs / 2), an invalid sampling rate.
#[pyfunction]
#[pyo3(signature = (order, cutoff, fs, btype = "low", output = "sos"))]
fn butter<'py>(
    py: Python<'py>,
    order: usize,
    cutoff: f64,
    fs: f64,
    btype: &str,
    output: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let kind = filter_kind(btype)?;
    match output {
        "sos" => {
            let sos = arthro_signal::butter_sos(order, cutoff, fs, kind).map_err(err)?;
            Ok(sections_to_py(py, &sos).into_any())
        }
        "ba" => {
            let tf = arthro_signal::butter_ba(order, cutoff, fs, kind).map_err(err)?;
            let pair = (tf.b.into_pyarray(py), tf.a.into_pyarray(py));
            Ok(pair.into_pyobject(py)?.into_any())
        }
        other => Err(arthro_error(format!(
            "output {other:?} is not supported; use \"sos\" or \"ba\""
        ))),
    }
}

/// Causal filtering by second-order sections from rest, equal to
/// ``scipy.signal.sosfilt(sos, x)``.
///
/// Parameters
/// ----------
/// sos : array_like, shape (n_sections, 6)
///     Sections ``[b0, b1, b2, a0, a1, a2]`` (as from :func:`butter`).
/// x : array_like, shape (n,)
///     Signal, finite samples, any unit.
///
/// Returns
/// -------
/// numpy.ndarray, shape (n,)
///     The filtered signal, in the unit of ``x``.
#[pyfunction]
fn sosfilt<'py>(
    py: Python<'py>,
    sos: Matrix<'py>,
    x: Vector<'py>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (sos, x) = (to_sections(&sos)?, to_vec(&x));
    let (y, _) = py
        .detach(|| arthro_signal::sosfilt(&sos, &x, None))
        .map_err(err)?;
    Ok(y.into_pyarray(py))
}

/// Causal filtering by a transfer function from rest, equal to
/// ``scipy.signal.lfilter(b, a, x)``.
///
/// Parameters
/// ----------
/// b, a : array_like
///     Numerator and denominator coefficients (normalised by ``a[0]``).
/// x : array_like, shape (n,)
///     Signal, finite samples, any unit.
///
/// Returns
/// -------
/// numpy.ndarray, shape (n,)
///     The filtered signal, in the unit of ``x``.
#[pyfunction]
fn lfilter<'py>(
    py: Python<'py>,
    b: Vector<'py>,
    a: Vector<'py>,
    x: Vector<'py>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (b, a, x) = (to_vec(&b), to_vec(&a), to_vec(&x));
    let (y, _) = py
        .detach(|| arthro_signal::lfilter(&b, &a, &x, None))
        .map_err(err)?;
    Ok(y.into_pyarray(py))
}

/// Zero-phase (forward-backward) filtering by second-order sections, equal to
/// ``scipy.signal.sosfiltfilt(sos, x, padtype=padtype, padlen=padlen)``.
///
/// The magnitude response is the square of the single pass's: ``butter(4, 6, 100)`` run
/// forward and backward is -3 dB at 5.387 Hz, not 6 Hz.
///
/// Parameters
/// ----------
/// sos : array_like, shape (n_sections, 6)
///     Sections ``[b0, b1, b2, a0, a1, a2]`` (as from :func:`butter`).
/// x : array_like, shape (n,)
///     Signal, finite samples, any unit; longer than the pad length.
/// padtype : {"odd", "even", "constant", None}
///     Extension at both ends (None: none).
/// padlen : int or None
///     Samples added at each end; None is scipy's default,
///     ``3 * (2 * n_sections + 1 - min(zeros of b2, zeros of a2))``.
///
/// Returns
/// -------
/// numpy.ndarray, shape (n,)
///     The filtered signal, in the unit of ``x``.
#[pyfunction]
#[pyo3(signature = (sos, x, padtype = Some("odd"), padlen = None))]
fn sosfiltfilt<'py>(
    py: Python<'py>,
    sos: Matrix<'py>,
    x: Vector<'py>,
    padtype: Option<&str>,
    padlen: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let opts = filtfilt_options(padtype, padlen)?;
    let (sos, x) = (to_sections(&sos)?, to_vec(&x));
    let y = py
        .detach(|| arthro_signal::sosfiltfilt(&sos, &x, &opts))
        .map_err(err)?;
    Ok(y.into_pyarray(py))
}

/// Zero-phase (forward-backward) filtering by a transfer function, equal to
/// ``scipy.signal.filtfilt(b, a, x, padtype=padtype, padlen=padlen)`` (``method="pad"``).
///
/// Parameters
/// ----------
/// b, a : array_like
///     Numerator and denominator coefficients (as from ``butter(..., output="ba")``).
/// x : array_like, shape (n,)
///     Signal, finite samples, any unit; longer than the pad length.
/// padtype : {"odd", "even", "constant", None}
///     Extension at both ends (None: none).
/// padlen : int or None
///     Samples added at each end; None is scipy's default, ``3 * max(len(a), len(b))``.
///
/// Returns
/// -------
/// numpy.ndarray, shape (n,)
///     The filtered signal, in the unit of ``x``.
#[pyfunction]
#[pyo3(signature = (b, a, x, padtype = Some("odd"), padlen = None))]
fn filtfilt<'py>(
    py: Python<'py>,
    b: Vector<'py>,
    a: Vector<'py>,
    x: Vector<'py>,
    padtype: Option<&str>,
    padlen: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let opts = filtfilt_options(padtype, padlen)?;
    let (b, a, x) = (to_vec(&b), to_vec(&a), to_vec(&x));
    let y = py
        .detach(|| arthro_signal::filtfilt(&b, &a, &x, &opts))
        .map_err(err)?;
    Ok(y.into_pyarray(py))
}

/// Welch's averaged-periodogram power spectral density, one-sided, equal to
/// ``scipy.signal.welch(x, fs, window, nperseg, noverlap, nfft, detrend, scaling=scaling)``
/// (mean averaging).
///
/// Parameters
/// ----------
/// x : array_like, shape (n,)
///     Signal, finite samples, any unit.
/// fs : float
///     Sampling rate, Hz.
/// window : {"hann", "boxcar"}
///     Segment window (periodic Hann as ``get_window("hann", nperseg)``).
/// nperseg : int or None
///     Segment length, samples; None: 256, clipped to ``n`` as scipy does. An explicit value
///     larger than ``n`` is an error.
/// noverlap : int or None
///     Overlap, samples; None: ``nperseg // 2``.
/// nfft : int or None
///     FFT length, >= nperseg; None: nperseg.
/// detrend : {"constant", "linear", False}
///     Trend removed from each segment.
/// scaling : {"density", "spectrum"}
///     unit^2/Hz or unit^2.
///
/// Returns
/// -------
/// f : numpy.ndarray
///     Bin frequencies, Hz, ``k * fs / nfft`` for ``k = 0 .. nfft // 2``.
/// Pxx : numpy.ndarray
///     Power per bin, unit^2/Hz (density) or unit^2 (spectrum).
#[pyfunction]
#[pyo3(signature = (
    x, fs, window = "hann", nperseg = None, noverlap = None, nfft = None,
    detrend = None, scaling = "density"
))]
#[pyo3(
    text_signature = "(x, fs, window=\"hann\", nperseg=None, noverlap=None, nfft=None, detrend=\"constant\", scaling=\"density\")"
)]
#[allow(clippy::too_many_arguments)]
fn welch<'py>(
    py: Python<'py>,
    x: Vector<'py>,
    fs: f64,
    window: &str,
    nperseg: Option<usize>,
    noverlap: Option<usize>,
    nfft: Option<usize>,
    detrend: Option<&Bound<'py, PyAny>>,
    scaling: &str,
) -> PyResult<SpectrumArrays<'py>> {
    let opts = WelchOptions {
        window: window_kind(window)?,
        nperseg,
        noverlap,
        nfft,
        detrend: detrend.map_or(Ok(Detrend::Constant), detrend_kind)?,
        scaling: scaling_kind(scaling)?,
    };
    let x = to_vec(&x);
    let s = py
        .detach(|| arthro_signal::welch(&x, fs, &opts))
        .map_err(err)?;
    Ok(spectrum_to_py(py, s))
}

/// Periodogram of the whole signal, one-sided, equal to
/// ``scipy.signal.periodogram(x, fs, window, nfft, detrend, scaling=scaling)``.
///
/// Parameters
/// ----------
/// x : array_like, shape (n,)
///     Signal, finite samples, any unit.
/// fs : float
///     Sampling rate, Hz.
/// window : {"boxcar", "hann"}
///     Window over the whole signal.
/// nfft : int or None
///     FFT length; None: n. Shorter than n truncates the signal, longer zero-pads it.
/// detrend : {"constant", "linear", False}
///     Trend removed.
/// scaling : {"density", "spectrum"}
///     unit^2/Hz or unit^2.
///
/// Returns
/// -------
/// f : numpy.ndarray
///     Bin frequencies, Hz.
/// Pxx : numpy.ndarray
///     Power per bin, unit^2/Hz (density) or unit^2 (spectrum).
#[pyfunction]
#[pyo3(signature = (x, fs, window = "boxcar", nfft = None, detrend = None, scaling = "density"))]
#[pyo3(
    text_signature = "(x, fs, window=\"boxcar\", nfft=None, detrend=\"constant\", scaling=\"density\")"
)]
fn periodogram<'py>(
    py: Python<'py>,
    x: Vector<'py>,
    fs: f64,
    window: &str,
    nfft: Option<usize>,
    detrend: Option<&Bound<'py, PyAny>>,
    scaling: &str,
) -> PyResult<SpectrumArrays<'py>> {
    let opts = PeriodogramOptions {
        window: window_kind(window)?,
        nfft,
        detrend: detrend.map_or(Ok(Detrend::Constant), detrend_kind)?,
        scaling: scaling_kind(scaling)?,
    };
    let x = to_vec(&x);
    let s = py
        .detach(|| arthro_signal::periodogram(&x, fs, &opts))
        .map_err(err)?;
    Ok(spectrum_to_py(py, s))
}
