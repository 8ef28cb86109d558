//! `arthro.ArthroError`: every Rust error, raised with its message and its chain of causes.

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;

create_exception!(
    arthro,
    ArthroError,
    PyValueError,
    "An error reported by the arthro library (invalid input, unreadable file, failed model), \
     with the Rust message. A subclass of ValueError."
);

/// The error and its causes, `outer: inner: innermost`, as `arthro.ArthroError`.
pub fn to_py(err: &(dyn std::error::Error + 'static)) -> PyErr {
    ArthroError::new_err(message(err))
}

/// The error and its causes as one message, `outer: inner: innermost` (a cause already quoted
/// by its parent's message is not repeated).
pub fn message(err: &(dyn std::error::Error + 'static)) -> String {
    let mut msg = err.to_string();
    let mut source = err.source();
    while let Some(s) = source {
        let text = s.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        source = s.source();
    }
    msg
}

/// An `arthro.ArthroError` with this message (for checks made in the binding itself).
pub fn arthro_error(msg: impl Into<String>) -> PyErr {
    ArthroError::new_err(msg.into())
}
