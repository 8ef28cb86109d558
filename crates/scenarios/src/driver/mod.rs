//! The frame-by-frame trial driver: a [`Trial`] of measured loads and kinematics, a
//! [`JointModel`] and a scenario give an output [`Trial`] of what the model produces, with a
//! [`FrameReport`] per frame.
//!
//! # Input
//!
//! All twelve canonical channels of arthro-data
//! ([`CanonicalChannel::ALL`](arthro_data::CanonicalChannel::ALL)), finite at every
//! frame, right knee (a left-knee trial must be mirrored first, [`Trial::mirrored_x`]). Frame
//! `k` becomes a [`FrameTargets`] without sign changes, since arthro-data's channels and this
//! crate share the frame of `docs/conventions.md` (loads of the femur on the tibial component,
//! at the tibial origin, tibial frame):
//!
//! | channels | [`FrameTargets`] |
//! |---|---|
//! | `force_ml_N`, `force_ap_N`, `force_si_N` | `loads.force` x, y, z (N) |
//! | `moment_fe_Nm`, `moment_aa_Nm`, `moment_ie_Nm` | `loads.moment` x, y, z (x 1000: N*mm) |
//! | `fe_deg`, `aa_deg`, `ie_deg` | `coordinates.fe`, `.aa`, `.ie` (radians) |
//! | `ml_mm`, `ap_mm`, `si_mm` | `coordinates.ml`, `.ap`, `.si` (mm) |
//!
//! # Method
//!
//! For each frame the [`ScenarioBuilder`] (a [`ScenarioPreset`], a [`ScenarioSpec`] or a closure)
//! builds the frame's [`Scenario`] and [`solve_frame`](crate::solve_frame) solves it. Starts, tried in turn until one
//! converges:
//!
//! 1. when the two previous frames converged, the linear extrapolation of their solutions in
//!    time (second-order accurate on a smooth trial), else the last converged solution; the
//!    first frame starts from [`DriverOptions::start`] if given, else from its measured
//!    kinematics (displacement-controlled DOFs are set to their targets by the solver in any
//!    case);
//! 2. after an extrapolated start, the last converged solution itself;
//! 3. the last start *seated*: SI alone solved under its load with every other unknown held,
//!    then the full frame from there. This rescues starts that interpenetrate deeply (measured
//!    kinematics that the model does not share), where the coupled Newton iteration spends its
//!    bounded steps on stiff modes.
//!
//! The frame's `iterations` count every attempt. A frame that fails does not become the start
//! of the next one: the next frame starts again from the last converged solution.
//!
//! With friction in the contact model ([`JointModel::with_friction`]), each converged frame's
//! pose becomes the reference from which the next frames' slips are measured
//! ([`ContactJointModel::commit_friction`](crate::ContactJointModel::commit_friction)): the
//! first frame, and every frame after a failed one until one converges, slides from the last
//! converged pose (the first frame has none, so no friction).
//!
//! # Output
//!
//! One row per input frame, on the input's time base, with the input's metadata:
//!
//! - the six canonical kinematic channels: the coordinates the model ends at;
//! - the six canonical load channels: the contact wrench on the tibial component at the tibial
//!   origin (N, N*m), that is the contact alone (ligament forces are in their own channels);
//! - `cop_ap_mm`, `cop_ml_mm` (the whole insert's centre of pressure, y and x),
//!   `cop_medial_ap_mm`, `cop_medial_ml_mm`, `cop_lateral_ap_mm`, `cop_lateral_ml_mm`
//!   (NaN where the compartment has no contact);
//! - `force_axial_N`, `force_medial_N`, `force_lateral_N`: compressive axial force `-F_z`;
//! - `area_mm2`, `area_medial_mm2`, `area_lateral_mm2`; `peak_pressure_MPa`,
//!   `peak_pressure_medial_MPa`, `peak_pressure_lateral_MPa`;
//! - `spring_ap_N`, `spring_ie_Nm`: the LDCS tracking-spring loads `F(q - target)` (0 where the
//!   DOF is not tracked);
//! - `ligament_<name>_N` per ligament of the model: its tension;
//! - `status`: 0 converged, 1 not converged, 2 no contact, 3 model error (the model could not
//!   be evaluated; every other value of the row is NaN); `iterations`: Newton iterations;
//!   `residual_ratio`: the largest residual over its tolerance (at most 1 when converged).
//!
//! Read a series by what it is with [`SimulatedTrial::series`] and a [`Series`] (its column name
//! is [`Series::name`]), the ligaments with [`SimulatedTrial::ligament_tension`] and the
//! coordinates with [`SimulatedTrial::coordinates`]; the output [`Trial`] is the canonical form
//! for files ([`Trial::write_csv_atomic`]). [`trial_from_targets`] is the inverse of the input
//! mapping.
//!
//! A failed frame's row holds the solver's last iterate and is marked by its `status`; it is
//! also listed by [`SimulatedTrial::failures`] and turned into an error by
//! [`SimulatedTrial::require_all_converged`].
//!
//! # Batches
//!
//! [`simulate_batch`] runs independent [`TrialJob`]s on the rayon thread pool and returns the
//! results in input order. Each job has its own force model and contact cache, and
//! arthro-contact's parallel element pass does not depend on the thread count, so the results
//! are the same bits whatever the number of threads.

mod batch;
mod output;
mod start;
mod targets;

pub use batch::{Progress, TrialJob, simulate_batch};
pub use output::{FrameReport, Series, SimulatedTrial, channels};
pub use start::solve_frame_with_restarts;
pub use targets::{frame_targets, trial_from_targets, trial_name};

use arthro_contact::PressureLaw;
use arthro_data::Trial;
use arthro_geometry::{Dof, JointCoordinates};

use crate::control::{FrameTargets, Scenario, ScenarioPreset};
use crate::error::ScenarioError;
use crate::joint_model::JointModel;
use crate::solver::{FrameStatus, SolverOptions};
use crate::spec::ScenarioSpec;
use output::{output_names, row};
use start::starts;
use targets::frame_targets_named;

/// Builds the scenario of each frame from its targets.
///
/// Implemented by [`ScenarioPreset`] and [`ScenarioSpec`] (the same controls at every frame) and by
/// closures `Fn(usize, &FrameTargets) -> Result<Scenario, ScenarioError>` (frame index,
/// targets), for scenarios that change along the trial.
pub trait ScenarioBuilder: Sync {
    /// The scenario of frame `frame` (0-based) with these targets.
    fn build(&self, frame: usize, targets: &FrameTargets) -> Result<Scenario, ScenarioError>;
}

impl ScenarioBuilder for ScenarioPreset {
    fn build(&self, _frame: usize, targets: &FrameTargets) -> Result<Scenario, ScenarioError> {
        Ok(self.scenario(targets))
    }
}

impl ScenarioBuilder for ScenarioSpec {
    fn build(&self, _frame: usize, targets: &FrameTargets) -> Result<Scenario, ScenarioError> {
        self.scenario(targets)
    }
}

impl<F> ScenarioBuilder for F
where
    F: Fn(usize, &FrameTargets) -> Result<Scenario, ScenarioError> + Sync,
{
    fn build(&self, frame: usize, targets: &FrameTargets) -> Result<Scenario, ScenarioError> {
        self(frame, targets)
    }
}

/// Settings of the driver.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriverOptions {
    /// The solver's settings for every frame.
    pub solver: SolverOptions,
    /// Where the first frame starts (radians, mm); `None`: the first frame's measured
    /// kinematics. Give a start when the measured kinematics are not those of the model (another
    /// origin, or a load-controlled SI far from contact).
    pub start: Option<JointCoordinates>,
}

/// Simulates `trial` frame by frame on `model` under `scenario` (see the module documentation).
///
/// Returns `Err` for unusable input (missing or non-finite channels, an unmirrored left knee,
/// a scenario that cannot be built); failed frames are reported in the result, never dropped.
///
/// ```
/// use arthro_contact::FreglyLaw;
/// use arthro_data::{CanonicalChannel, Trial};
/// use arthro_geometry::{Implant, ImplantParams};
/// use arthro_scenarios::{DriverOptions, JointModel, ScenarioPreset, Series, simulate_trial};
///
/// // Three frames of 1000 N at 0, 10, 20 deg flexion on a coarse ultra-congruent implant.
/// let implant = Implant::build(ImplantParams::ultra_congruent().with_element_size(2.0))?;
/// let model = JointModel::from_implant(&implant, FreglyLaw::default())?;
/// let mut trial = Trial::new(vec![0.0, 0.1, 0.2])?;
/// for c in CanonicalChannel::ALL {
///     let v = match c {
///         CanonicalChannel::Fe => vec![0.0, 10.0, 20.0],
///         CanonicalChannel::Si => vec![37.2; 3],       // start just above contact
///         CanonicalChannel::ForceSi => vec![-1000.0; 3],
///         _ => vec![0.0; 3],
///     };
///     trial = trial.with_canonical(c, v)?;
/// }
/// let sim = simulate_trial(&model, &trial, &ScenarioPreset::Lc, &DriverOptions::default())?
///     .require_all_converged()?;
/// let axial = sim.series(Series::ForceAxial);
/// // Load control of SI: the contact carries the applied 1000 N (1e-3 N tolerance).
/// assert!(axial.iter().all(|f| (f - 1000.0).abs() < 1e-2));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate_trial<L: PressureLaw, S: ScenarioBuilder + ?Sized>(
    model: &JointModel<L>,
    trial: &Trial,
    scenario: &S,
    options: &DriverOptions,
) -> Result<SimulatedTrial, ScenarioError> {
    run(trial_name(trial), model, trial, scenario, options)
}

pub(super) fn run<L: PressureLaw, S: ScenarioBuilder + ?Sized>(
    name: String,
    model: &JointModel<L>,
    trial: &Trial,
    scenario: &S,
    options: &DriverOptions,
) -> Result<SimulatedTrial, ScenarioError> {
    let targets = frame_targets_named(&name, trial)?;
    let ligament_names: Vec<String> = model.ligaments().iter().map(|l| l.name.clone()).collect();
    let names = output_names(&ligament_names);
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(targets.len());
    let mut frames = Vec::with_capacity(targets.len());
    let mut forces = model.force_model();
    let first_start = options.start.unwrap_or(targets[0].coordinates);
    // The last two converged frames (index, solution): the start of the next frame.
    let mut history: Vec<(usize, JointCoordinates)> = Vec::with_capacity(2);
    let opts = &options.solver;
    for (k, t) in targets.iter().enumerate() {
        let time_s = trial.time_s()[k];
        let scenario = scenario.build(k, t)?;
        let tries = starts(&history, k, trial.time_s(), first_start);
        let solved =
            solve_frame_with_restarts(&mut forces, &scenario, (tries[0], &tries[1..]), opts)
                .and_then(|sol| {
                    let contact = forces.contact.contact_at(&sol.coordinates)?;
                    if sol.is_converged() {
                        // The next frames' friction slips are measured from here.
                        forces.contact.commit_friction(&sol.coordinates)?;
                    }
                    Ok((sol, contact))
                });
        match solved {
            Ok((sol, contact)) => {
                let (worst_dof, worst_residual) = sol.worst_residual(opts);
                let ratio = worst_residual.abs() / opts.tolerance(worst_dof);
                let status = sol.status.clone();
                let ligament_forces: Vec<f64> = forces
                    .ligaments
                    .iter()
                    .map(|l| l.state(&sol.coordinates).force)
                    .collect();
                let mut values = row(&sol, &contact, &ligament_forces);
                values.extend([f64::from(status.code()), sol.iterations as f64, ratio]);
                rows.push(values);
                if status.is_converged() {
                    if history.len() == 2 {
                        history.remove(0);
                    }
                    history.push((k, sol.coordinates));
                }
                frames.push(FrameReport {
                    frame: k,
                    time_s,
                    status,
                    iterations: sol.iterations,
                    worst_dof,
                    worst_residual,
                    residual_ratio: ratio,
                });
            }
            Err(e) => {
                let status = FrameStatus::ModelError(e.to_string());
                let mut values = vec![f64::NAN; names.len()];
                let n = values.len();
                values[n - 3] = f64::from(status.code());
                values[n - 2] = 0.0;
                rows.push(values);
                frames.push(FrameReport {
                    frame: k,
                    time_s,
                    status,
                    iterations: 0,
                    worst_dof: Dof::Fe,
                    worst_residual: f64::NAN,
                    residual_ratio: f64::NAN,
                });
            }
        }
    }
    let mut output = Trial::new(trial.time_s().to_vec())?;
    output.metadata = trial.metadata.clone();
    for (i, n) in names.iter().enumerate() {
        let unit = arthro_data::trial::unit_from_name(n).to_string();
        output.push_channel(n.clone(), unit, rows.iter().map(|r| r[i]).collect())?;
    }
    Ok(SimulatedTrial {
        name,
        output,
        frames,
    })
}

#[cfg(test)]
#[path = "../driver_tests.rs"]
mod tests;
