//! Fregly, Banks, D'Lima and Colwell 2008 (papers.md B): the sensitivity of tibial contact
//! forces, peak pressures and areas to errors in the kinematics that drive a contact model.
//!
//! Pipeline ([`Job::run`]):
//!
//! 1. **Nominal simulation**: one level-walking cycle ([`inputs::SYNTHETIC_TRIAL`] of
//!    datasets-synthetic, or a trial of `--data`), AP, IE and FE prescribed from the trial,
//!    SI, AA (VV) and ML under load control with the trial's axial force at its centre of
//!    pressure ([`axial_and_cop`], [`axial_at_cop`]), the Fregly law with nu = 0.46, the
//!    parametric cruciate-retaining implant. Its kinematics and contact are the "perfect
//!    measurement" of the analyses.
//! 2. **Analyses 1 and 2**: all six DOFs prescribed on the nominal kinematics plus a constant
//!    offset of +-0.1 (analysis 1) or +-0.5 (analysis 2) mm or deg on one DOF at a time
//!    (24 simulations; nothing is solved, each frame is one contact evaluation). A 25th run
//!    with no offset checks that the prescribed path gives the nominal contact back.
//! 3. **Analysis 3**: as the nominal simulation (same loads), +-0.5 on AP, IE or FE (6).
//! 4. **Analysis 4**: as the nominal simulation, no offsets, the axial force split 50-50 or
//!    70-30 (medial-lateral) at constant medial and lateral points (2).
//!
//! Then Tables 1-4 ([`tables`], the "% change" reading is in its docs), `liftoff.csv`,
//! Figures 2-5 (medial and lateral force over the cycle with the range of the offsets shaded)
//! and `report.md` with the paper's numbers beside ours. Nothing here computes mechanics:
//! the solver, the contact and the percent change are the library crates'.

mod figures;
pub mod inputs;
mod job;
pub mod paper;
mod report;
pub mod sims;
pub mod tables;

use std::path::PathBuf;

pub use crate::study::SimulationFailure;
pub use inputs::{FreglyImplant, SYNTHETIC_TRIAL, axial_and_cop, axial_at_cop};
pub use job::Job;

/// Timing of one batch of simulations.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchTiming {
    /// What the batch holds (`nominal`, `analyses 1-2`, `analyses 3-4`).
    pub what: String,
    /// Simulations in the batch.
    pub simulations: usize,
    /// Frames simulated in all.
    pub frames: usize,
    /// Newton iterations in all.
    pub iterations: usize,
    /// Wall time of the batch, s.
    pub wall_seconds: f64,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Simulations run (the nominal and the check included).
    pub simulations: usize,
    /// The failed simulations; the run counts as failed when this is not empty.
    pub failures: Vec<SimulationFailure>,
    /// Per batch timing.
    pub timing: Vec<BatchTiming>,
    /// Wall time of everything (inputs, simulations, outputs), s.
    pub wall_seconds: f64,
    /// Files written.
    pub files: Vec<PathBuf>,
}
