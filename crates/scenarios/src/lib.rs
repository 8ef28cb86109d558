//! # arthro-scenarios
//!
//! A knee joint model and the trial driver that runs it. Most users want two things:
//! [`JointModel`] (an arthro-contact model plus named ligaments) and [`simulate_trial`], which
//! drives it through a whole [`arthro_data::Trial`] under a control [`ScenarioPreset`] (`lc`, `dc`,
//! `ldcs`, ...) and returns a [`SimulatedTrial`]: per-frame status, the output trial, and typed
//! series ([`SimulatedTrial::series`] with a [`Series`]). [`simulate_batch`] runs many trials in
//! parallel with a [`Progress`] callback. The README's example runs a five-frame trial start to
//! end.
//!
//! Underneath: per-DOF load/displacement control, LDCS tracking springs, Blankevoort ligaments
//! and the quasi-static equilibrium solver of a knee joint, frame by frame. "The LDCS paper" is
//! "A novel method to accurately recreate in vivo loads and kinematics in computational models of
//! the knee" (Computer Methods in Biomechanics and Biomedical Engineering, 2023).
//!
//! Units inside: millimetres, radians, newtons, newton-millimetres. Loads are what the femur
//! exerts on the tibial component, at the tibial origin, in the tibial frame ([`Wrench`]); each
//! DOF is controlled by a [`Control`] ([`Scenario::lc`], [`Scenario::dc`], [`Scenario::ldcs`]
//! follow Table 1 of the LDCS paper); [`solve_frame`] finds the equilibrium of any
//! [`JointForceModel`] (contact through [`ContactJointModel`], [`Ligament`]s, their sums) and
//! reports a [`FrameStatus`] that is never `Converged` for a failed frame.
//!
//! ```
//! use arthro_geometry::{Dof, JointCoordinates};
//! use arthro_scenarios::{
//!     BlankevoortLaw, Control, FrameStatus, Ligament, PowerLawSpring, Scenario, SolverOptions,
//!     Wrench, solve_frame,
//! };
//! use nalgebra::Vector3;
//!
//! // The LDCS anterior-posterior tracking spring: 280 N at the 1 mm bound, odd in D.
//! let ap = PowerLawSpring::ldcs_ap();
//! assert!((ap.force(1.0) - 280.0).abs() < 1e-12);
//!
//! // A vertical ligament, slack at 30 mm, holds the femur against a 100 N distraction
//! // (SI load-controlled, the other DOFs prescribed at zero).
//! let law = BlankevoortLaw::new(2000.0, 0.06).unwrap();
//! let mut lig = Ligament::with_slack_length(law, Vector3::zeros(), Vector3::new(0.0, 0.0, -30.0), 30.0)
//!     .unwrap();
//! let mut controls = [0.0; 6].map(Control::Displacement);
//! controls[Dof::Si.index()] = Control::Load(Wrench::new(Vector3::new(0.0, 0.0, 100.0), Vector3::zeros()));
//! let sol = solve_frame(&mut lig, &Scenario::new(controls), &JointCoordinates::default(),
//!     &SolverOptions::default()).unwrap();
//! assert_eq!(sol.status, FrameStatus::Converged);
//! // 100 N > 0.5 k eps_t = 60 N: linear region, eps = F/k + eps_t/2 = 0.08, so si = 2.4 mm;
//! // the 1e-3 N residual tolerance over k / L0 = 67 N/mm allows 1.5e-5 mm.
//! assert!((sol.coordinates.si - 2.4).abs() < 2e-5);
//! ```
#![deny(missing_docs)]

pub mod contact_model;
pub mod control;
pub mod driver;
pub mod error;
pub mod filter;
pub mod joint_model;
mod kinematics;
pub mod ligament;
pub mod model_spec;
pub mod solver;
pub mod spec;
pub mod spring;

pub use contact_model::ContactJointModel;
pub use control::{Control, FrameTargets, Scenario, ScenarioPreset, Wrench};
pub use driver::{
    DriverOptions, FrameReport, Progress, ScenarioBuilder, Series, SimulatedTrial, TrialJob,
    frame_targets, simulate_batch, simulate_trial, solve_frame_with_restarts, trial_from_targets,
};
pub use error::ScenarioError;
pub use filter::low_pass_trial;
pub use joint_model::{JointForces, JointModel, NamedLigament};
pub use ligament::{BlankevoortLaw, Ligament, LigamentState};
pub use model_spec::{
    BuildFailure, BuildOptions, BuiltJointModel, ContactSpec, ImplantSpec, JointModelSpec, LawSpec,
    LigamentSlack, LigamentSpec, ModelSpecError, Placement, PoseSpec, PresetImplant, StlImplant,
};
pub use solver::{
    Combined, ContactState, FrameSolution, FrameStatus, JointForceModel, ModelResponse,
    SolverOptions, solve_frame,
};
pub use spec::{ControlKind, ScenarioSpec};
pub use spring::{MAX_EXPONENT, PowerLawSpring};

/// Compiles (and, where it needs no files, runs) the README's example as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
