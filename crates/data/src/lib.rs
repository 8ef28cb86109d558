//! # arthro-data
//!
//! Time-series data of knee trials and the files they come in.
//!
//! - [`Trial`]: a time base in seconds and named channels with units, with the twelve
//!   [`CanonicalChannel`]s (`fe_deg, aa_deg, ie_deg, ml_mm, ap_mm, si_mm, force_ml_N,
//!   force_ap_N, force_si_N, moment_fe_Nm, moment_aa_Nm, moment_ie_Nm`: what the femur exerts
//!   on the tibial component, at the tibial origin, in the tibial frame, +x lateral,
//!   +y anterior, +z superior for a right knee) and [`Metadata`] (subject, activity, side,
//!   body mass). [`Trial::mirrored_x`] maps a left knee into the right-knee frame (derivation
//!   in its docs); [`Trial::cut`] cuts one cycle; [`Trial::resample`] interpolates onto a
//!   new time base (linear or natural cubic spline, [`resample`]).
//! - Files: canonical CSV ([`Trial::read_csv`], [`Trial::write_csv_atomic`], module
//!   [`csv_trial`]), OpenSim `.sto`/`.mot` ([`opensim`]), the CAMS-Knee processed CSV layout
//!   ([`cams_knee`]), and the plain [`NumericTable`] underneath (strict CSV reading, atomic
//!   writing that round-trips every value bit for bit).
//! - Surfaces for ParaView ([`vtk`]): VTK XML PolyData (`.vtp`) with per-triangle values and
//!   `.pvd` time series, as OpenSim-JAM writes its contact output.
//! - Every reader's errors ([`DataError`]) name the file, the 1-based line and the column.
//!
//! ```
//! use arthro_data::{CanonicalChannel, Interpolation, NumericTable, Side, Trial};
//!
//! // A two-channel left-knee trial, mirrored into the right-knee frame.
//! let mut trial = Trial::new(vec![0.0, 0.01, 0.02, 0.03])?
//!     .with_canonical(CanonicalChannel::Ml, vec![1.0, 1.5, 2.0, 2.5])?   // mm
//!     .with_canonical(CanonicalChannel::ForceSi, vec![-900.0, -1000.0, -1100.0, -1000.0])?; // N
//! trial.metadata.side = Some(Side::Left);
//! let right = trial.mirrored_x();
//! assert_eq!(right.canonical(CanonicalChannel::Ml), Some(&[-1.0, -1.5, -2.0, -2.5][..]));
//! assert_eq!(right.canonical(CanonicalChannel::ForceSi), trial.canonical(CanonicalChannel::ForceSi));
//!
//! // Resample onto 7 evenly spaced times, write, read back.
//! let fine = right.resample_evenly(7, Interpolation::Linear)?;
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("trial.csv");
//! fine.write_csv_atomic(&path)?;
//! let back = Trial::read_csv(&path)?;
//! assert_eq!(back, fine);
//!
//! // A bad cell is an error naming the file, line and column.
//! std::fs::write(&path, "time_s,ap_mm\n0,1\n0.01,abc\n")?;
//! let err = NumericTable::read_csv(&path).unwrap_err();
//! assert!(err.to_string().ends_with("trial.csv:3: column 2 (`ap_mm`): `abc` is not a number"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod atomic;
pub mod cams_knee;
pub mod csv_trial;
mod error;
pub mod opensim;
pub mod resample;
pub mod table;
pub mod trial;
pub mod vtk;

pub use atomic::{check_output_path, write_atomic, write_text_atomic};
pub use cams_knee::{CamsKneeLayout, CamsKneeOptions, read_cams_knee};
pub use error::DataError;
pub use opensim::{StorageFormat, StorageHeader, read_storage, write_storage};
pub use resample::Interpolation;
pub use table::{NumericTable, ReadOptions};
pub use trial::{CanonicalChannel, Channel, Metadata, Side, TIME_COLUMN, Trial};

/// Compiles (and, where it needs no files, runs) the README's example as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
