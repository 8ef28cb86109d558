"""arthro's signal functions against scipy.signal (the reference the Rust crate ports)."""

import warnings

import numpy as np
import pytest
import scipy.signal as ss

import arthro

RNG = np.random.default_rng(17)


def noisy(n, fs=100.0):
    """A 1 Hz movement with 20 Hz noise and white noise, n samples at fs Hz."""
    t = np.arange(n) / fs
    return np.sin(2 * np.pi * t) + 0.1 * np.sin(40 * np.pi * t) + 0.05 * RNG.standard_normal(n)


def close(actual, expected, rtol=1e-12):
    """Equal to float rounding: relative to the largest magnitude of the reference."""
    expected = np.asarray(expected)
    assert np.shape(actual) == expected.shape
    scale = max(np.max(np.abs(expected)), 1e-300)
    np.testing.assert_allclose(actual, expected, rtol=0, atol=rtol * scale)


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5, 6, 8])
@pytest.mark.parametrize("btype", ["low", "high"])
@pytest.mark.parametrize("cutoff,fs", [(6.0, 100.0), (12.0, 250.0), (0.5, 2000.0), (45.0, 100.0)])
def test_butter_sos_and_ba_equal_scipy(order, btype, cutoff, fs):
    sos = arthro.butter(order, cutoff, fs, btype=btype)
    assert isinstance(sos, np.ndarray) and sos.dtype == np.float64
    close(sos, ss.butter(order, cutoff, btype=btype, fs=fs, output="sos"), 1e-13)
    b, a = arthro.butter(order, cutoff, fs, btype=btype, output="ba")
    rb, ra = ss.butter(order, cutoff, btype=btype, fs=fs, output="ba")
    close(b, rb, 1e-12)
    close(a, ra, 1e-12)


def test_butter_accepts_scipy_btype_spellings():
    np.testing.assert_array_equal(arthro.butter(2, 6, 100, "lowpass"), arthro.butter(2, 6, 100))
    np.testing.assert_array_equal(
        arthro.butter(2, 6, 100, "highpass"), arthro.butter(2, 6, 100, btype="high")
    )


@pytest.mark.parametrize("n", [13, 100, 1001])
@pytest.mark.parametrize("order", [2, 3, 4])
def test_sosfiltfilt_equals_scipy(n, order):
    x = noisy(n)
    sos = ss.butter(order, 6.0, fs=100.0, output="sos")
    if n <= 3 * (2 * sos.shape[0] + 1):
        pytest.skip("scipy's default pad is longer than the signal")
    close(arthro.sosfiltfilt(sos, x), ss.sosfiltfilt(sos, x))


@pytest.mark.parametrize("padtype", ["odd", "even", "constant", None])
@pytest.mark.parametrize("padlen", [None, 0, 7, 40])
def test_sosfiltfilt_padding_equals_scipy(padtype, padlen):
    x = noisy(300)
    sos = ss.butter(4, 8.0, fs=100.0, output="sos")
    expected = ss.sosfiltfilt(sos, x, padtype=padtype, padlen=padlen)
    close(arthro.sosfiltfilt(sos, x, padtype=padtype, padlen=padlen), expected)


@pytest.mark.parametrize("padtype", ["odd", "even", "constant", None])
@pytest.mark.parametrize("order", [1, 2, 4])
def test_filtfilt_equals_scipy(padtype, order):
    x = noisy(500)
    b, a = ss.butter(order, 10.0, fs=100.0)
    close(arthro.filtfilt(b, a, x, padtype=padtype), ss.filtfilt(b, a, x, padtype=padtype))


def test_causal_filters_equal_scipy():
    x = noisy(400)
    sos = ss.butter(5, 15.0, fs=100.0, output="sos")
    close(arthro.sosfilt(sos, x), ss.sosfilt(sos, x))
    b, a = ss.butter(3, 15.0, fs=100.0, btype="high")
    close(arthro.lfilter(b, a, x), ss.lfilter(b, a, x))


def test_inputs_lists_ints_and_strided_views():
    x = noisy(400)
    sos = ss.butter(4, 6.0, fs=100.0, output="sos")
    strided = x[::2]
    assert not strided.flags.c_contiguous
    close(arthro.sosfiltfilt(sos, strided), ss.sosfiltfilt(sos, strided))
    close(arthro.sosfiltfilt(sos.tolist(), list(x)), ss.sosfiltfilt(sos, x))
    ints = np.arange(200) % 7
    close(arthro.sosfiltfilt(sos, ints), ss.sosfiltfilt(sos, ints.astype(float)))


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"nperseg": 64},
        {"nperseg": 100, "noverlap": 25},
        {"nperseg": 64, "nfft": 256},
        {"nperseg": 128, "detrend": "linear"},
        {"nperseg": 128, "detrend": False},
        {"nperseg": 128, "scaling": "spectrum"},
        {"nperseg": 90, "window": "boxcar"},
    ],
)
def test_welch_equals_scipy(kwargs):
    x = noisy(1000)
    f, p = arthro.welch(x, 100.0, **kwargs)
    rf, rp = ss.welch(x, 100.0, **kwargs)
    close(f, rf, 1e-14)
    close(p, rp)


def test_welch_default_nperseg_is_clipped_like_scipy():
    x = noisy(150)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy warns that nperseg = 256 > 150
        rf, rp = ss.welch(x, 100.0)
    f, p = arthro.welch(x, 100.0)
    close(f, rf, 1e-14)
    close(p, rp)


@pytest.mark.parametrize(
    "kwargs", [{}, {"window": "hann"}, {"nfft": 512}, {"nfft": 300}, {"detrend": "linear"},
               {"scaling": "spectrum"}]
)
def test_periodogram_equals_scipy(kwargs):
    x = noisy(401)
    f, p = arthro.periodogram(x, 250.0, **kwargs)
    rf, rp = ss.periodogram(x, 250.0, **kwargs)
    close(f, rf, 1e-14)
    close(p, rp)


# Error paths: each is an arthro.ArthroError (a ValueError, as scipy raises) with the Rust message.


def test_error_is_a_value_error():
    assert issubclass(arthro.ArthroError, ValueError)


@pytest.mark.parametrize(
    "call,message",
    [
        (lambda: arthro.butter(0, 6.0, 100.0), "order must be at least 1"),
        (lambda: arthro.butter(4, 50.0, 100.0), "Nyquist = 50 Hz"),
        (lambda: arthro.butter(4, 6.0, -1.0), "sampling rate"),
        (lambda: arthro.butter(4, 6.0, 100.0, btype="bandpass"), "btype"),
        (lambda: arthro.butter(4, 6.0, 100.0, output="zpk"), "output"),
        (lambda: arthro.sosfiltfilt(np.ones((2, 5)), np.ones(50)), "shape (n_sections, 6)"),
        (lambda: arthro.sosfiltfilt(arthro.butter(2, 6, 100), np.ones(5)), "longer than the pad length 9"),
        (lambda: arthro.sosfiltfilt(arthro.butter(2, 6, 100), np.ones(50), padtype="wrap"),
         "padtype"),
        (lambda: arthro.filtfilt([1.0], [0.0], np.ones(50)), "nonzero `a` coefficient"),
        (lambda: arthro.welch(np.ones(100), 100.0, nperseg=200), "nperseg"),
        (lambda: arthro.welch(np.ones(100), 100.0, window="flattop"), "window"),
        (lambda: arthro.welch(np.ones(100), 100.0, detrend="quadratic"), "detrend"),
        (lambda: arthro.welch(np.ones(100), 100.0, scaling="psd"), "scaling"),
        (lambda: arthro.welch([], 100.0), "empty"),
    ],
)
def test_invalid_input_raises_arthro_error(call, message):
    with pytest.raises(arthro.ArthroError) as info:
        call()
    assert message in str(info.value)


def test_non_finite_sample_is_named():
    x = np.ones(100)
    x[42] = np.nan
    with pytest.raises(arthro.ArthroError, match="index 42"):
        arthro.sosfiltfilt(arthro.butter(2, 6, 100), x)


def test_wrong_array_rank_is_a_type_error():
    # numpy's own conversion refuses a 2-D signal before arthro sees it
    with pytest.raises(TypeError):
        arthro.sosfiltfilt(arthro.butter(2, 6, 100), np.ones((10, 10)))
