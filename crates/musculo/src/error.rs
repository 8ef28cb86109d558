//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong reading or evaluating a model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MusculoError {
    /// A file could not be read or written; check the path and its permissions.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is not well-formed XML; the message says where the parser stopped.
    #[error("{}:{line}: not well-formed XML: {message}", path.display())]
    Xml {
        /// The file.
        path: PathBuf,
        /// Line (1-based).
        line: u32,
        /// The XML parser's message.
        message: String,
    },
    /// An element of the model is invalid or refers to something that does not exist; fix the
    /// element named.
    #[error("{}:{line}: <{element}>: {message}", path.display())]
    Element {
        /// The file.
        path: PathBuf,
        /// Line of the element (1-based).
        line: u32,
        /// The element's tag (and name, when it has one).
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A coordinates or loads table lacks what the operation needs.
    #[error("{0}")]
    Data(#[from] arthro_data::DataError),
    /// A name given by the caller is not in the model (a coordinate for a moment arm, say).
    #[error("unknown {kind} `{name}` in the model")]
    UnknownName {
        /// What kind of component was looked up (`coordinate`, `body`, ...).
        kind: &'static str,
        /// The name asked for.
        name: String,
    },
    /// The input to an evaluation is inconsistent (a coordinate vector of the wrong length, a
    /// time window outside the data).
    #[error("{0}")]
    InvalidInput(String),
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, MusculoError>;
