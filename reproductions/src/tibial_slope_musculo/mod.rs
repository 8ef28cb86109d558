//! Guo et al. 2024 (papers.md C) as the paper ran it: the posterior tibial slope (PTS) sweep
//! on the TKA musculoskeletal model, solved with COMAK frame by frame.
//!
//! - The model ([`models`]): the TKA version of lenhart2015 (arthro-musculo's `tka`: the
//!   CAMS-Knee Innex femoral component and inlay, a dome patellar button, the cruciates
//!   removed), one per slope from -5 to 19 deg in 2 deg steps: the inlay turned about its
//!   medio-lateral axis through its origin, ligament and muscle attachments on the bones. The
//!   ligaments of the paper's list are recalibrated to 2 % strain at full extension (Guo et al.
//!   2024) on every model, or once on the baseline (7 deg) with its slack lengths kept at every
//!   slope ([`models::Recalibrate`]).
//! - The activities (`job.rs`): lenhart2015's overground walking (OpenSim-JAM's COMAK walking
//!   settings, 1.21-2.32 s, 112 frames) and the double-leg squat of datasets-synthetic (5 -> 80
//!   -> 5 deg over 4 s, 201 frames), the same COMAK settings with the squat's files; the same
//!   inverse-kinematics input at every slope (the bones move as measured, the secondary knee
//!   coordinates and the muscles are solved).
//! - The 26 simulations in parallel ([`run`]), each frame reduced to the paper's quantities
//!   with arthro-musculo's `comak_outputs`: the femoral component relative to the tibial
//!   component as Grood-Suntay joint coordinates in the component frames (CAMS-Knee's Kutzner
//!   2010 axes: `x` lateral, `y` anterior, `z` superior), the contact load on the tibial
//!   component at its origin in its frame, the compartments' centres of pressure, the
//!   patellofemoral contact force, the muscle forces by group and the ligament tensions.
//! - Outputs ([`tables`], `figures`, `report`): `sweep.csv`, `spearman.csv`, `forces.csv`,
//!   `convergence.csv`, the paper's Figures 4-7 and `sweep_summary.svg`, `claims.csv` and
//!   `report.md`; the models in `models/` and the squat in `squat/`.
//!
//! Frames that do not converge are never hidden: every simulation's unconverged frames are
//! listed ([`Failure`]), the statistics of a simulation use its converged frames (the report
//! says how many, and how many converged in every model of the activity), a simulation that
//! stops with an error is left out of the tables, and the run exits non-zero.

mod figures;
mod findings;
mod job;
pub mod models;
mod report;
pub mod run;
pub mod tables;

use std::path::PathBuf;

pub use job::{Job, QUICK_FRAMES};

/// The slopes of a quick run: both ends and the baseline, deg.
pub use crate::tibial_slope::QUICK_SLOPES_DEG;
/// The paper's slopes: -5 to 19 deg in 2 deg steps (13 models), deg.
pub use crate::tibial_slope::SLOPES_DEG;
/// The baseline slope of the paper's subject (K5R), deg.
pub use crate::tibial_slope::transform::BASELINE_SLOPE_DEG;

/// The study's subcommand.
pub const STUDY: &str = "tibial-slope";

/// The activities, in table order.
pub const ACTIVITIES: [&str; 2] = ["walking", "squat"];

/// The ligaments of the paper's list (papers.md C: sMCL, dMCL, ITB, posterior capsule, PFL,
/// POL, LCL, mPFL, lPFL, patellar tendon), each as (name in the tables, lenhart2015's bundle
/// prefix: a bundle belongs to the ligament its name without the trailing digits names).
pub const LIGAMENTS: [(&str, &str); 10] = [
    ("sMCL", "MCLs"),
    ("dMCL", "MCLd"),
    ("POL", "MCLp"),
    ("LCL", "LCL"),
    ("PFL", "PFL"),
    ("pCAP", "pCAP"),
    ("ITB", "ITB"),
    ("mPFL", "mPFL"),
    ("lPFL", "lPFL"),
    ("PT", "PT"),
];

/// One simulation that did not run, stopped early, or whose frames did not all converge.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// `walking slope +7 deg`.
    pub simulation: String,
    /// Frames of the simulation's window.
    pub frames: usize,
    /// What failed.
    pub cause: FailureCause,
}

/// What made a simulation fail.
#[derive(Debug, Clone, PartialEq)]
pub enum FailureCause {
    /// The model or its inputs could not be set up, or the settle step failed (the error's
    /// message): no frame was solved.
    NotRun(String),
    /// Frames that did not meet COMAK's tolerances (they are left out of the tables), and
    /// whether the simulation stopped before the end of its window.
    Frames {
        /// Their times, s.
        times: Vec<f64>,
        /// The largest first-order optimality residual among them.
        worst_kkt: f64,
        /// The largest primary or secondary generalized-force residual among them, N or N m.
        worst_residual: f64,
        /// Where the simulation stopped with an error, if it did.
        stopped: Option<Stop>,
    },
}

/// A simulation that stopped with an error after solving some frames: the frames from
/// `at_s` on were not solved, and the simulation is left out of the tables.
#[derive(Debug, Clone, PartialEq)]
pub struct Stop {
    /// The time of the first frame not solved, s.
    pub at_s: f64,
    /// The error.
    pub message: String,
}

impl std::fmt::Display for Failure {
    /// `walking slope +7 deg: 3 of 112 frames did not converge (t = 1.21, 1.25, 1.27 s;
    /// largest KKT residual 2.2e-3, largest force residual 3.9e-3 N or N m)`, with `; stopped
    /// at t = 1.85 s: ...` when it stopped, or `...: could not run: ...`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.cause {
            FailureCause::NotRun(m) => write!(f, "{}: could not run: {m}", self.simulation),
            FailureCause::Frames {
                times,
                worst_kkt,
                worst_residual,
                stopped,
            } => {
                let t: Vec<String> = times.iter().map(|t| format!("{t:.2}")).collect();
                write!(
                    f,
                    "{}: {} of {} frames did not converge",
                    self.simulation,
                    times.len(),
                    self.frames
                )?;
                if !times.is_empty() {
                    write!(
                        f,
                        " (t = {} s; largest KKT residual {worst_kkt:.1e}, largest force \
                         residual {worst_residual:.1e} N or N m)",
                        t.join(", ")
                    )?;
                }
                if let Some(s) = stopped {
                    write!(
                        f,
                        "; stopped at t = {:.2} s, the frames from there on not solved and the \
                         simulation left out of the tables: {}",
                        s.at_s, s.message
                    )?;
                }
                Ok(())
            }
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Simulations run.
    pub simulations: usize,
    /// The simulations that did not run or have unconverged frames (the run counts as
    /// failed).
    pub failures: Vec<Failure>,
    /// Frames solved, all simulations.
    pub frames: usize,
    /// Frames that converged.
    pub converged_frames: usize,
    /// Wall time of the 26 simulations, s.
    pub wall_seconds: f64,
    /// CPU time of their frames (COMAK's per-frame clock, summed), s.
    pub cpu_seconds: f64,
    /// Wall time of building and recalibrating the models, s.
    pub setup_seconds: f64,
    /// Files written (the models and the squat's inputs not counted).
    pub files: Vec<PathBuf>,
}

#[cfg(test)]
mod tests {
    use super::{Failure, FailureCause, Stop};

    fn frames(stopped: Option<Stop>) -> Failure {
        Failure {
            simulation: "walking slope +7 deg".into(),
            frames: 112,
            cause: FailureCause::Frames {
                times: vec![1.21, 1.25, 1.27],
                worst_kkt: 2.2e-3,
                worst_residual: 3.9e-3,
                stopped,
            },
        }
    }

    /// The line the run prints on stderr and in the report for each failed simulation, as its
    /// documentation (`Failure`'s `Display`) spells it: the quick test no longer sees one, since
    /// every quick frame converges.
    #[test]
    fn a_failure_line_names_the_simulation_its_frames_and_residuals() {
        assert_eq!(
            frames(None).to_string(),
            "walking slope +7 deg: 3 of 112 frames did not converge (t = 1.21, 1.25, 1.27 s; \
             largest KKT residual 2.2e-3, largest force residual 3.9e-3 N or N m)"
        );
        let stopped = frames(Some(Stop {
            at_s: 1.85,
            message: "the KKT system is singular".into(),
        }))
        .to_string();
        assert!(
            stopped.ends_with(
                "; stopped at t = 1.85 s, the frames from there on not solved and the simulation \
                 left out of the tables: the KKT system is singular"
            ),
            "{stopped}"
        );
        let not_run = Failure {
            simulation: "squat slope -5 deg".into(),
            frames: 201,
            cause: FailureCause::NotRun("settle step: 200 iterations".into()),
        };
        assert_eq!(
            not_run.to_string(),
            "squat slope -5 deg: could not run: settle step: 200 iterations"
        );
    }
}
