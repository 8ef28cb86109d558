//! # arthro (Python module)
//!
//! The Python binding of the arthro crates, built by maturin into `import arthro`:
//!
//! - [`signal`]: Butterworth design, zero-phase filtering and Welch spectra, equal to
//!   `scipy.signal` (arthro-signal);
//! - [`contact`]: the elastic-foundation contact model of a femoral and an insert surface
//!   (arthro-contact, arthro-geometry);
//! - [`simulate`]: a measured trial, frame by frame, under a control scenario (arthro-scenarios);
//! - [`musculo`]: OpenSim models: path lengths, moment arms and inverse dynamics
//!   (arthro-musculo, SI units).
//!
//! Units are those of the Rust crates at their I/O boundary (`docs/conventions.md`): Hz; angles
//! in degrees, lengths in mm, forces in N, moments in N*m, pressures in MPa. Arrays go in and
//! out as numpy `float64` arrays; every Rust error is raised as `arthro.ArthroError` (a
//! `ValueError`) carrying the Rust message. This file only assembles the module; each area
//! lives in its own file so that the binding stays a thin layer over the library API.

mod contact;
mod error;
mod musculo;
mod signal;
mod simulate;

use pyo3::prelude::*;

/// arthro: knee contact mechanics from Python, numpy arrays in and out.
///
/// - Signal, equal to scipy.signal: ``butter``, ``sosfilt``, ``lfilter``, ``sosfiltfilt``,
///   ``filtfilt``, ``welch``, ``periodogram`` (frequencies in Hz).
/// - Contact: ``ContactModel.from_preset`` / ``from_stl`` and ``ContactModel.evaluate(pose)``
///   -> ``ContactResult`` (poses in degrees and mm; N, N*m, mm^2, MPa).
/// - Simulation: ``simulate(model, trial, scenario)`` -> the output channels of
///   ``arthro simulate``, with the per-frame status (``model``: a ContactModel or a joint-model
///   file with ligaments).
/// - OpenSim models: ``OsimModel(path)`` with ``paths``, ``path_tables`` and
///   ``inverse_dynamics`` (SI units: m, rad, N, N*m); ``comak(settings)`` solves an
///   OpenSim-JAM COMAK setup.
///
/// Errors are raised as ``ArthroError`` (a ValueError) with the Rust message. Units and frames:
/// docs/conventions.md (tibial implant frame of a right knee).
#[pymodule]
fn arthro(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ArthroError", m.py().get_type::<error::ArthroError>())?;
    signal::register(m)?;
    contact::register(m)?;
    simulate::register(m)?;
    musculo::register(m)?;
    Ok(())
}
