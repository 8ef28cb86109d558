//! Simulate (to come).
use pyo3::prelude::*;
/// Registers simulate.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
