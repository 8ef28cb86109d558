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

#[cfg(test)]
mod tests {
    use super::*;
    use arthro::data::{CanonicalChannel, Trial};
    use arthro::geometry::Dof;
    use arthro::scenarios::{FrameReport, FrameStatus};

    fn sim(frames: usize) -> SimulatedTrial {
        let time: Vec<f64> = (0..frames).map(|k| k as f64 / 100.0).collect();
        let output = Trial::new(time)
            .unwrap()
            .with_canonical(CanonicalChannel::Ap, vec![1.5; frames])
            .unwrap();
        SimulatedTrial {
            name: "K5R_squat LC".into(),
            output,
            frames: (0..frames)
                .map(|frame| FrameReport {
                    frame,
                    time_s: frame as f64 / 100.0,
                    status: FrameStatus::Converged,
                    iterations: 3,
                    worst_dof: Dof::Ap,
                    worst_residual: 0.0,
                    residual_ratio: 0.0,
                })
                .collect(),
        }
    }

    #[test]
    fn a_series_is_read_whole_or_named_as_missing() {
        let s = sim(4);
        assert_eq!(
            series(&s, Series::Canonical(CanonicalChannel::Ap)).unwrap(),
            vec![1.5; 4]
        );
        // The driver writes every contact series; this hand-made output has none: an error
        // naming the simulation, the series and the counts, never an empty series.
        let e = series(&s, Series::CopAp).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "K5R_squat LC: the output's `{}` has 0 values for 4 frames",
                Series::CopAp.name()
            )
        );
        let e = ligament_tension(&s, "sMCL1").unwrap_err();
        assert!(e.to_string().contains("sMCL1"), "{e}");
    }
}
