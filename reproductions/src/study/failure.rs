//! A simulation that failed, the one type every study lists in its `Outcome::failures`, its
//! report and on stderr.

use arthro::scenarios::{FrameReport, ScenarioError, SimulatedTrial};

use crate::Error;

/// One simulation that failed: it could not run, frames did not converge, or its output could
/// not be read. Failed simulations are not errors of a run: a study lists them, leaves them
/// (or their failed frames) out of its tables and exits non-zero.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(
    into = "crate::study::shard::RecordedFailure",
    try_from = "crate::study::shard::RecordedFailure"
)]
pub struct SimulationFailure {
    /// The simulation, as the study names it (`K5R_squat LDCS`, `walking slope +7 deg`,
    /// `analysis 2 SI +0.5`).
    pub simulation: String,
    /// Frames of the trial.
    pub frames: usize,
    /// What failed.
    pub cause: FailureCause,
}

/// What made a simulation fail.
#[derive(Debug, Clone, PartialEq)]
pub enum FailureCause {
    /// The trial driver refused the job (its error's message): no frame was simulated.
    NotRun(String),
    /// `failed` frames did not converge; `first` is the first of them.
    Frames {
        /// Frames counted as failed.
        failed: usize,
        /// The solver's report of the first.
        first: FrameReport,
    },
    /// The output lacks a series the study reads (the message of [`Error::Series`]).
    Output(String),
}

impl SimulationFailure {
    /// A simulation of a `frames`-frame trial that the driver refused with `error`.
    pub fn not_run(simulation: impl Into<String>, frames: usize, error: &ScenarioError) -> Self {
        Self {
            simulation: simulation.into(),
            frames,
            cause: FailureCause::NotRun(error.to_string()),
        }
    }

    /// The failure of `sim`, named `simulation`, if any of its frames `counts` as failed
    /// (most studies: every frame that did not converge, [`SimulationFailure::of_unconverged`]).
    pub fn of_frames(
        simulation: impl Into<String>,
        sim: &SimulatedTrial,
        counts: impl Fn(&FrameReport) -> bool,
    ) -> Option<Self> {
        let mut failed = sim.frames.iter().filter(|f| counts(f));
        let first = failed.next()?.clone();
        Some(Self {
            simulation: simulation.into(),
            frames: sim.frames.len(),
            cause: FailureCause::Frames {
                failed: 1 + failed.count(),
                first,
            },
        })
    }

    /// The failure of `sim` if any of its frames did not converge.
    pub fn of_unconverged(simulation: impl Into<String>, sim: &SimulatedTrial) -> Option<Self> {
        Self::of_frames(simulation, sim, |f| !f.status.is_converged())
    }

    /// `sim`'s output could not be read: `error` (an [`Error::Series`]).
    pub fn unreadable(simulation: impl Into<String>, sim: &SimulatedTrial, error: &Error) -> Self {
        Self {
            simulation: simulation.into(),
            frames: sim.frames.len(),
            cause: FailureCause::Output(error.to_string()),
        }
    }

    /// The first failed frame (0-based); `None` when the simulation did not run or its output
    /// could not be read.
    pub fn first_frame(&self) -> Option<usize> {
        match &self.cause {
            FailureCause::Frames { first, .. } => Some(first.frame),
            _ => None,
        }
    }

    /// Frames counted as failed: all of them when the simulation did not run or its output
    /// could not be read.
    pub fn failed_frames(&self) -> usize {
        match &self.cause {
            FailureCause::Frames { failed, .. } => *failed,
            _ => self.frames,
        }
    }
}

impl std::fmt::Display for SimulationFailure {
    /// `K5R_squat LDCS: 3 of 120 frames failed; first: frame 12 (t = 0.12 s): not converged
    /// after 200 iterations, largest residual 1.234e0 in SI`, `...: could not run: ...`, or
    /// `...: unreadable output: ...`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.cause {
            FailureCause::NotRun(m) => write!(f, "{}: could not run: {m}", self.simulation),
            FailureCause::Frames { failed, first } => write!(
                f,
                "{}: {failed} of {} frames failed; first: {first}",
                self.simulation, self.frames
            ),
            FailureCause::Output(m) => write!(f, "{}: unreadable output: {m}", self.simulation),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arthro::data::Trial;
    use arthro::geometry::Dof;
    use arthro::scenarios::FrameStatus;

    fn report(frame: usize, status: FrameStatus) -> FrameReport {
        FrameReport {
            frame,
            time_s: frame as f64 / 100.0,
            status,
            iterations: 200,
            worst_dof: Dof::Si,
            worst_residual: 1.234,
            residual_ratio: 123.4,
        }
    }

    fn sim(statuses: &[FrameStatus]) -> SimulatedTrial {
        SimulatedTrial {
            name: "t".into(),
            output: Trial::new((0..statuses.len()).map(|k| k as f64 / 100.0).collect()).unwrap(),
            frames: statuses
                .iter()
                .enumerate()
                .map(|(k, s)| report(k, s.clone()))
                .collect(),
        }
    }

    #[test]
    fn the_first_failed_frame_and_the_count_are_listed() {
        use FrameStatus::*;
        let s = sim(&[Converged, NoContact, NotConverged, NotConverged]);
        let f = SimulationFailure::of_unconverged("K5R_squat LDCS", &s).unwrap();
        assert_eq!(
            (f.first_frame(), f.failed_frames(), f.frames),
            (Some(1), 3, 4)
        );
        assert_eq!(
            f.to_string(),
            "K5R_squat LDCS: 3 of 4 frames failed; first: frame 1 (t = 0.01 s): no contact \
             after 200 iterations, largest residual 1.234e0 in SI"
        );
        // A study may count only some statuses as failures (no contact is a result when
        // nothing is solved).
        let g = SimulationFailure::of_frames("x", &s, |r| r.status == NotConverged).unwrap();
        assert_eq!((g.first_frame(), g.failed_frames()), (Some(2), 2));
        assert!(SimulationFailure::of_unconverged("x", &sim(&[Converged])).is_none());
    }

    #[test]
    fn a_simulation_that_did_not_run_counts_every_frame() {
        let e = ScenarioError::InvalidParameter {
            name: "frame",
            value: 3.0,
            reason: "beyond the trial",
        };
        let f = SimulationFailure::not_run("walking slope +7 deg", 10, &e);
        assert_eq!((f.first_frame(), f.failed_frames()), (None, 10));
        assert!(
            f.to_string()
                .starts_with("walking slope +7 deg: could not run: "),
            "{f}"
        );
    }
}
