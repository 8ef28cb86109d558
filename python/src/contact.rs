//! Contact (to come).
use pyo3::prelude::*;
/// Registers the contact model.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
