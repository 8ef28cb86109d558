//! The series of a simulation as the studies read them: by their
//! [`Series`](arthro::scenarios::Series), checked to hold one value per frame.

use arthro::scenarios::{Series, SimulatedTrial};

use crate::Error;

fn checked(sim: &SimulatedTrial, name: &str, values: Option<&[f64]>) -> Result<Vec<f64>, Error> {
    let frames = sim.frames.len();
    match values {
        Some(v) if v.len() == frames => Ok(v.to_vec()),
        other => Err(Error::Series {
            simulation: sim.name.clone(),
            series: name.to_string(),
            values: other.map_or(0, <[f64]>::len),
            frames,
        }),
    }
}

/// The values of `series` in `sim`, one per frame (units of [`Series`]).
///
/// # Errors
/// [`Error::Series`] when the output lacks the series or it is not one value per frame: a
/// study never reads a short or missing series as if it were complete.
pub fn series(sim: &SimulatedTrial, series: Series) -> Result<Vec<f64>, Error> {
    checked(sim, series.name(), Some(sim.series(series)))
}

/// The tension of the ligament called `name` in `sim`, N, one value per frame.
///
/// # Errors
/// [`Error::Series`] when the model has no such ligament or the series is not one value per
/// frame.
pub fn ligament_tension(sim: &SimulatedTrial, name: &str) -> Result<Vec<f64>, Error> {
    let channel = arthro::scenarios::driver::channels::ligament(name);
    checked(sim, &channel, sim.ligament_tension(name))
}
