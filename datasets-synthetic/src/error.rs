//! The crate's error type.

use std::path::PathBuf;

/// What went wrong while generating or reading a synthetic data set.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The truth model could not be built or evaluated (meshing, contact model, solver input).
    /// The message names the part; fix the parameters it names.
    #[error("truth model, {what}: {message}")]
    Model {
        /// Which part or frame.
        what: String,
        /// The underlying error.
        message: String,
    },
    /// A frame of the truth model did not converge: the trial's loads cannot be carried by the
    /// truth implant there. Reduce the template's loads or check the implant parameters.
    #[error("{trial}: frame {frame} {status}, worst residual {residual} in {dof} at {at}")]
    FrameFailed {
        /// `<subject>_<activity>`.
        trial: String,
        /// 0-based frame index.
        frame: usize,
        /// The solver's status.
        status: String,
        /// The DOF with the largest residual relative to its tolerance.
        dof: &'static str,
        /// That residual (N or N*mm).
        residual: f64,
        /// The last iterate's coordinates.
        at: String,
    },
    /// Reading or writing a trial file failed.
    #[error(transparent)]
    Data(#[from] arthro_data::DataError),
    /// The musculoskeletal model or its trial files could not be read or evaluated (a missing
    /// coordinate or body, an unreadable `.osim`, `.mot` or external-loads file).
    #[error(transparent)]
    Musculo(#[from] arthro_musculo::MusculoError),
    /// A file-system operation on a path failed.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An option is out of its range; the message says which and why.
    #[error("invalid option {name}: {message}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
}

impl Error {
    pub(crate) fn model(what: &str, e: &dyn std::fmt::Display) -> Self {
        Error::Model {
            what: what.to_string(),
            message: e.to_string(),
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
