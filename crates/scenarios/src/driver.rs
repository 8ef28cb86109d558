//! The frame-by-frame trial driver: a [`Trial`] of measured loads and kinematics, a
//! [`JointModel`] and a scenario give an output [`Trial`] of what the model produces, with a
//! [`FrameReport`] per frame.
//!
//! # Input
//!
//! All twelve canonical channels of arthro-data ([`CanonicalChannel::ALL`]), finite at every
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
//! For each frame the [`ScenarioBuilder`] (a [`Preset`], a [`ScenarioSpec`] or a closure)
//! builds the frame's [`Scenario`] and [`solve_frame`] solves it. Starts, tried in turn until one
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

use arthro_contact::{CompartmentResult, ContactResult, PressureLaw};
use arthro_data::{CanonicalChannel, Trial};
use arthro_geometry::{Dof, JointCoordinates};
use rayon::prelude::*;

use crate::control::{FrameTargets, Preset, Scenario};
use crate::error::ScenarioError;
use crate::joint_model::JointModel;
use crate::solver::{FrameSolution, FrameStatus, SolverOptions, solve_frame};
use crate::spec::ScenarioSpec;

/// Names of the output channels beyond the twelve canonical ones.
pub mod channels {
    /// Centre of pressure of the whole insert, y (anterior), mm.
    pub const COP_AP: &str = "cop_ap_mm";
    /// Centre of pressure of the whole insert, x (lateral), mm.
    pub const COP_ML: &str = "cop_ml_mm";
    /// Medial centre of pressure, y, mm.
    pub const COP_MEDIAL_AP: &str = "cop_medial_ap_mm";
    /// Medial centre of pressure, x, mm.
    pub const COP_MEDIAL_ML: &str = "cop_medial_ml_mm";
    /// Lateral centre of pressure, y, mm.
    pub const COP_LATERAL_AP: &str = "cop_lateral_ap_mm";
    /// Lateral centre of pressure, x, mm.
    pub const COP_LATERAL_ML: &str = "cop_lateral_ml_mm";
    /// Compressive axial contact force of the whole insert, `-F_z`, N.
    pub const FORCE_AXIAL: &str = "force_axial_N";
    /// Compressive axial force of the medial compartment, N.
    pub const FORCE_MEDIAL: &str = "force_medial_N";
    /// Compressive axial force of the lateral compartment, N.
    pub const FORCE_LATERAL: &str = "force_lateral_N";
    /// Contact area of the whole insert, mm^2.
    pub const AREA: &str = "area_mm2";
    /// Medial contact area, mm^2.
    pub const AREA_MEDIAL: &str = "area_medial_mm2";
    /// Lateral contact area, mm^2.
    pub const AREA_LATERAL: &str = "area_lateral_mm2";
    /// Peak pressure of the whole insert, MPa.
    pub const PEAK_PRESSURE: &str = "peak_pressure_MPa";
    /// Medial peak pressure, MPa.
    pub const PEAK_PRESSURE_MEDIAL: &str = "peak_pressure_medial_MPa";
    /// Lateral peak pressure, MPa.
    pub const PEAK_PRESSURE_LATERAL: &str = "peak_pressure_lateral_MPa";
    /// AP tracking-spring force, N.
    pub const SPRING_AP: &str = "spring_ap_N";
    /// IE tracking-spring moment, N*m.
    pub const SPRING_IE: &str = "spring_ie_Nm";
    /// Frame status code: 0 converged, 1 not converged, 2 no contact, 3 model error.
    pub const STATUS: &str = "status";
    /// Newton iterations of the frame.
    pub const ITERATIONS: &str = "iterations";
    /// Largest residual over its tolerance (at most 1 when converged).
    pub const RESIDUAL_RATIO: &str = "residual_ratio";

    /// The output channel of the ligament called `name`: `ligament_<name>_N` (tension, N).
    pub fn ligament(name: &str) -> String {
        format!("ligament_{name}_N")
    }
}

/// One series of the driver's output, addressed by what it is rather than by its channel
/// name ([`Series::name`] gives the name of its column in [`SimulatedTrial::output`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Series {
    /// A canonical kinematic (deg, mm) or load channel (N, N*m): the model's coordinates and
    /// the contact wrench at the tibial origin.
    Canonical(CanonicalChannel),
    /// Centre of pressure of the whole insert, y (anterior), mm.
    CopAp,
    /// Centre of pressure of the whole insert, x (lateral), mm.
    CopMl,
    /// Medial centre of pressure, y, mm (NaN without medial contact).
    CopMedialAp,
    /// Medial centre of pressure, x, mm.
    CopMedialMl,
    /// Lateral centre of pressure, y, mm (NaN without lateral contact).
    CopLateralAp,
    /// Lateral centre of pressure, x, mm.
    CopLateralMl,
    /// Compressive axial contact force of the whole insert, `-F_z`, N.
    ForceAxial,
    /// Compressive axial force of the medial compartment, N.
    ForceMedial,
    /// Compressive axial force of the lateral compartment, N.
    ForceLateral,
    /// Contact area of the whole insert, mm^2.
    Area,
    /// Medial contact area, mm^2.
    AreaMedial,
    /// Lateral contact area, mm^2.
    AreaLateral,
    /// Peak pressure of the whole insert, MPa.
    PeakPressure,
    /// Medial peak pressure, MPa.
    PeakPressureMedial,
    /// Lateral peak pressure, MPa.
    PeakPressureLateral,
    /// AP tracking-spring force, N (0 where AP is not tracked).
    SpringAp,
    /// IE tracking-spring moment, N*m (0 where IE is not tracked).
    SpringIe,
    /// Frame status code ([`FrameStatus::code`]).
    Status,
    /// Newton iterations of the frame.
    Iterations,
    /// Largest residual over its tolerance (at most 1 when converged).
    ResidualRatio,
}

impl Series {
    /// The contact and spring series, in output order (after the twelve canonical channels,
    /// before the ligaments).
    pub const CONTACT: [Series; 17] = [
        Series::CopAp,
        Series::CopMl,
        Series::CopMedialAp,
        Series::CopMedialMl,
        Series::CopLateralAp,
        Series::CopLateralMl,
        Series::ForceAxial,
        Series::ForceMedial,
        Series::ForceLateral,
        Series::Area,
        Series::AreaMedial,
        Series::AreaLateral,
        Series::PeakPressure,
        Series::PeakPressureMedial,
        Series::PeakPressureLateral,
        Series::SpringAp,
        Series::SpringIe,
    ];

    /// The solver's series, last in the output: status, iterations, residual ratio.
    pub const SOLVER: [Series; 3] = [Series::Status, Series::Iterations, Series::ResidualRatio];

    /// The name of the series' column in the output trial (and its CSV header), for example
    /// `cop_ap_mm`.
    pub fn name(self) -> &'static str {
        use channels::*;
        match self {
            Series::Canonical(c) => c.name(),
            Series::CopAp => COP_AP,
            Series::CopMl => COP_ML,
            Series::CopMedialAp => COP_MEDIAL_AP,
            Series::CopMedialMl => COP_MEDIAL_ML,
            Series::CopLateralAp => COP_LATERAL_AP,
            Series::CopLateralMl => COP_LATERAL_ML,
            Series::ForceAxial => FORCE_AXIAL,
            Series::ForceMedial => FORCE_MEDIAL,
            Series::ForceLateral => FORCE_LATERAL,
            Series::Area => AREA,
            Series::AreaMedial => AREA_MEDIAL,
            Series::AreaLateral => AREA_LATERAL,
            Series::PeakPressure => PEAK_PRESSURE,
            Series::PeakPressureMedial => PEAK_PRESSURE_MEDIAL,
            Series::PeakPressureLateral => PEAK_PRESSURE_LATERAL,
            Series::SpringAp => SPRING_AP,
            Series::SpringIe => SPRING_IE,
            Series::Status => STATUS,
            Series::Iterations => ITERATIONS,
            Series::ResidualRatio => RESIDUAL_RATIO,
        }
    }
}

/// Builds the scenario of each frame from its targets.
///
/// Implemented by [`Preset`] and [`ScenarioSpec`] (the same controls at every frame) and by
/// closures `Fn(usize, &FrameTargets) -> Result<Scenario, ScenarioError>` (frame index,
/// targets), for scenarios that change along the trial.
pub trait ScenarioBuilder: Sync {
    /// The scenario of frame `frame` (0-based) with these targets.
    fn build(&self, frame: usize, targets: &FrameTargets) -> Result<Scenario, ScenarioError>;
}

impl ScenarioBuilder for Preset {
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

/// The solver's report of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameReport {
    /// 0-based frame index.
    pub frame: usize,
    /// The frame's time, s.
    pub time_s: f64,
    /// How the frame ended.
    pub status: FrameStatus,
    /// Newton iterations used.
    pub iterations: usize,
    /// The unknown DOF with the largest residual relative to its tolerance.
    pub worst_dof: Dof,
    /// That residual, N or N*mm (NaN after a model error).
    pub worst_residual: f64,
    /// That residual over its tolerance (at most 1 when converged; NaN after a model error).
    pub residual_ratio: f64,
}

impl std::fmt::Display for FrameReport {
    /// `frame 12 (t = 0.12 s): not converged after 200 iterations, largest residual 1.234e0 in
    /// SI` (N or N*mm).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "frame {} (t = {} s): {} after {} iterations, largest residual {:.3e} in {}",
            self.frame,
            self.time_s,
            self.status,
            self.iterations,
            self.worst_residual,
            self.worst_dof.name()
        )
    }
}

/// A simulated trial: the output [`Trial`] and one [`FrameReport`] per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedTrial {
    /// The trial's name (in error messages).
    pub name: String,
    /// The output channels (see the module documentation), one row per input frame.
    pub output: Trial,
    /// Per-frame solver reports, in frame order.
    pub frames: Vec<FrameReport>,
}

impl SimulatedTrial {
    /// The values of `series`, one per frame (see [`Series`] for units). Empty only if the
    /// series was removed from [`SimulatedTrial::output`] after the run.
    pub fn series(&self, series: Series) -> &[f64] {
        self.output.values(series.name()).unwrap_or(&[])
    }

    /// The tension of the model's ligament called `name`, N, one per frame; `None` when the
    /// model has no such ligament.
    pub fn ligament_tension(&self, name: &str) -> Option<&[f64]> {
        self.output.values(&channels::ligament(name))
    }

    /// The joint coordinates the model ends at, one per frame (radians, mm; NaN after a model
    /// error).
    pub fn coordinates(&self) -> Vec<JointCoordinates> {
        let cols: Vec<&[f64]> = CanonicalChannel::ALL[..6]
            .iter()
            .map(|c| self.series(Series::Canonical(*c)))
            .collect();
        (0..self.frames.len())
            .map(|k| {
                let v = |i: usize| cols[i].get(k).copied().unwrap_or(f64::NAN);
                JointCoordinates::from_degrees_mm(v(0), v(1), v(2), v(3), v(4), v(5))
            })
            .collect()
    }

    /// The frames that did not converge, in frame order.
    pub fn failures(&self) -> Vec<&FrameReport> {
        self.frames
            .iter()
            .filter(|f| !f.status.is_converged())
            .collect()
    }

    /// Whether every frame converged.
    pub fn all_converged(&self) -> bool {
        self.frames.iter().all(|f| f.status.is_converged())
    }

    /// This trial if every frame converged, else [`ScenarioError::TrialFailed`] naming the trial,
    /// the number of failed frames and the first one's index, time, status, worst DOF and
    /// residual.
    pub fn require_all_converged(self) -> Result<Self, ScenarioError> {
        let failures = self.failures();
        let Some(first) = failures.first() else {
            return Ok(self);
        };
        Err(ScenarioError::TrialFailed {
            trial: self.name.clone(),
            failed: failures.len(),
            frames: self.frames.len(),
            frame: first.frame,
            time_s: first.time_s,
            status: first.status.to_string(),
            dof: first.worst_dof.name(),
            residual: first.worst_residual,
        })
    }
}

/// The name of a trial from its metadata (`subject activity`), or `trial`.
pub fn trial_name(trial: &Trial) -> String {
    let parts: Vec<&str> = [&trial.metadata.subject, &trial.metadata.activity]
        .into_iter()
        .flatten()
        .map(String::as_str)
        .collect();
    if parts.is_empty() {
        "trial".to_string()
    } else {
        parts.join(" ")
    }
}

/// The targets of every frame of `trial` (see the module documentation for the mapping).
///
/// # Errors
/// [`ScenarioError::MissingChannel`] when a canonical channel is absent,
/// [`ScenarioError::NonFiniteSample`] for a NaN or infinite sample,
/// [`ScenarioError::UnmirroredLeftKnee`] for a left knee not yet mirrored.
pub fn frame_targets(trial: &Trial) -> Result<Vec<FrameTargets>, ScenarioError> {
    frame_targets_named(&trial_name(trial), trial)
}

fn frame_targets_named(name: &str, trial: &Trial) -> Result<Vec<FrameTargets>, ScenarioError> {
    if trial.is_unmirrored_left_knee() {
        return Err(ScenarioError::UnmirroredLeftKnee {
            trial: name.to_string(),
        });
    }
    let mut columns = Vec::with_capacity(12);
    for c in CanonicalChannel::ALL {
        let values = trial
            .canonical(c)
            .ok_or_else(|| ScenarioError::MissingChannel {
                trial: name.to_string(),
                channel: c.name(),
            })?;
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(ScenarioError::NonFiniteSample {
                trial: name.to_string(),
                frame: k,
                time_s: trial.time_s()[k],
                channel: c.name(),
                value: values[k],
            });
        }
        columns.push(values);
    }
    Ok((0..trial.len())
        .map(|k| FrameTargets::from_canonical(std::array::from_fn(|i| columns[i][k])))
        .collect())
}

/// A trial of the twelve canonical channels from per-frame targets on the time base `time_s`
/// (s): the inverse of [`frame_targets`] ([`FrameTargets::to_canonical`]), without metadata.
///
/// # Errors
/// arthro-data's error when the time base is invalid or its length differs from the number of
/// targets.
pub fn trial_from_targets(
    time_s: Vec<f64>,
    targets: &[FrameTargets],
) -> Result<Trial, arthro_data::DataError> {
    let values: Vec<[f64; 12]> = targets.iter().map(FrameTargets::to_canonical).collect();
    let mut trial = Trial::new(time_s)?;
    for (i, c) in CanonicalChannel::ALL.into_iter().enumerate() {
        trial = trial.with_canonical(c, values.iter().map(|v| v[i]).collect())?;
    }
    Ok(trial)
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
/// use arthro_scenarios::{DriverOptions, JointModel, Preset, Series, simulate_trial};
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
/// let sim = simulate_trial(&model, &trial, &Preset::Lc, &DriverOptions::default())?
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

/// One job of a batch: a model, a trial and a scenario, with a name for messages.
pub struct TrialJob<'a, L> {
    /// The job's name (in error messages and [`SimulatedTrial::name`]).
    pub name: String,
    /// The joint model.
    pub model: &'a JointModel<L>,
    /// The input trial.
    pub trial: &'a Trial,
    /// How each frame is controlled.
    pub scenario: &'a dyn ScenarioBuilder,
}

/// Told of a batch's progress: [`Progress::job_done`] is called once per finished job, from
/// the worker thread that ran it (in any order). The library itself prints nothing; a
/// terminal progress bar lives in the application (the CLI and the reproductions wrap
/// indicatif's bar in this trait).
///
/// Implemented by closures `Fn()` (called once per finished job) and by `()` (ignores
/// progress).
pub trait Progress: Sync {
    /// One more job of the batch has finished.
    fn job_done(&self);
}

impl Progress for () {
    fn job_done(&self) {}
}

impl<F: Fn() + Sync> Progress for F {
    fn job_done(&self) {
        self()
    }
}

/// Runs `jobs` in parallel on the current rayon thread pool; the results come back in input
/// order and do not depend on the number of threads. `progress` is told of each finished job
/// ([`Progress`]; pass `&()` to ignore it).
///
/// ```
/// use std::sync::atomic::{AtomicUsize, Ordering};
/// use arthro_contact::FreglyLaw;
/// use arthro_data::{CanonicalChannel, Trial};
/// use arthro_geometry::{Implant, ImplantParams};
/// use arthro_scenarios::{DriverOptions, JointModel, Preset, TrialJob, simulate_batch};
///
/// let implant = Implant::build(ImplantParams::ultra_congruent().with_element_size(2.0))?;
/// let model = JointModel::from_implant(&implant, FreglyLaw::default())?;
/// let mut trial = Trial::new(vec![0.0, 0.1])?;
/// for c in CanonicalChannel::ALL {
///     let v = match c {
///         CanonicalChannel::Si => vec![37.2; 2],
///         CanonicalChannel::ForceSi => vec![-1000.0; 2],
///         _ => vec![0.0; 2],
///     };
///     trial = trial.with_canonical(c, v)?;
/// }
/// let jobs: Vec<TrialJob<'_, FreglyLaw>> = (0..2)
///     .map(|i| TrialJob { name: format!("job {i}"), model: &model, trial: &trial, scenario: &Preset::Lc })
///     .collect();
/// let done = AtomicUsize::new(0);
/// let results = simulate_batch(&jobs, &DriverOptions::default(), &|| {
///     done.fetch_add(1, Ordering::Relaxed);
/// });
/// assert_eq!(done.load(Ordering::Relaxed), 2);
/// assert!(results.iter().all(|r| r.as_ref().is_ok_and(|s| s.all_converged())));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simulate_batch<L: PressureLaw, P: Progress + ?Sized>(
    jobs: &[TrialJob<'_, L>],
    options: &DriverOptions,
    progress: &P,
) -> Vec<Result<SimulatedTrial, ScenarioError>> {
    jobs.par_iter()
        .map(|job| {
            let result = run(
                job.name.clone(),
                job.model,
                job.trial,
                job.scenario,
                options,
            );
            progress.job_done();
            result
        })
        .collect()
}

/// The output channel names in row order, for `ligaments` named ligaments.
fn output_names(ligaments: &[String]) -> Vec<String> {
    let mut names: Vec<String> = CanonicalChannel::ALL
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    names.extend(Series::CONTACT.iter().map(|s| s.name().to_string()));
    names.extend(ligaments.iter().map(|l| channels::ligament(l)));
    names.extend(Series::SOLVER.iter().map(|s| s.name().to_string()));
    names
}

fn cop(c: &CompartmentResult) -> [f64; 2] {
    c.cop.map_or([f64::NAN; 2], |p| [p.y, p.x])
}

/// One output row of a solved frame, in [`output_names`] order.
fn row(sol: &FrameSolution, contact: &ContactResult, ligament_forces: &[f64]) -> Vec<f64> {
    let mut r = Vec::with_capacity(32 + ligament_forces.len());
    r.extend(sol.coordinates.to_degrees_mm());
    let (force_n, moment_nm) = contact.wrench.to_newton_and_newton_metres();
    r.extend(force_n);
    r.extend(moment_nm);
    r.extend(cop(&contact.total));
    r.extend(cop(&contact.medial));
    r.extend(cop(&contact.lateral));
    for c in [&contact.total, &contact.medial, &contact.lateral] {
        r.push(c.axial_force());
    }
    for c in [&contact.total, &contact.medial, &contact.lateral] {
        r.push(c.area);
    }
    for c in [&contact.total, &contact.medial, &contact.lateral] {
        r.push(c.peak_pressure);
    }
    r.push(sol.spring_load[Dof::Ap.index()]);
    r.push(sol.spring_load[Dof::Ie.index()] / 1000.0);
    r.extend_from_slice(ligament_forces);
    r
}

/// The starts to try for frame `k`, best first: the linear extrapolation of the last two
/// converged frames when they are frames `k - 2` and `k - 1` (an error of second order in the
/// time step on a smooth trial, where the last solution alone is first order), then the last
/// converged solution; `first` (the driver's start) before any frame has converged.
fn starts(
    history: &[(usize, JointCoordinates)],
    k: usize,
    time_s: &[f64],
    first: JointCoordinates,
) -> Vec<JointCoordinates> {
    match history {
        [] => vec![first],
        [(_, q)] => vec![*q],
        [(i, a), (j, b), ..] => {
            let (dt0, dt1) = (time_s[*j] - time_s[*i], time_s[k] - time_s[*j]);
            if *j + 1 == k && *i + 1 == *j && dt0 > 0.0 {
                let (qa, qb) = (a.to_array(), b.to_array());
                let s = dt1 / dt0;
                let predicted = std::array::from_fn(|d| qb[d] + s * (qb[d] - qa[d]));
                vec![JointCoordinates::from_array(predicted), *b]
            } else {
                vec![*b]
            }
        }
    }
}

/// The start moved to where the scenario's SI load alone is balanced, every other unknown held
/// at its start value: a one-dimensional, well-conditioned problem. When the start interpenetrates
/// deeply (measured kinematics that the model does not share), the full Newton iteration spends
/// its bounded steps on the stiff coupled modes and may not reach equilibrium; seated first, it
/// starts near the contact it needs. `None` when SI is not an unknown or the seating fails;
/// with the Newton iterations the seating spent.
fn seated<M: crate::solver::JointForceModel + ?Sized>(
    model: &mut M,
    scenario: &Scenario,
    start: &JointCoordinates,
    options: &SolverOptions,
) -> (Option<JointCoordinates>, usize) {
    if !scenario.control(Dof::Si).is_unknown() {
        return (None, 0);
    }
    let mut si_only = *scenario;
    for dof in scenario.unknowns() {
        if dof != Dof::Si {
            si_only.set(dof, crate::control::Control::Displacement(start.get(dof)));
        }
    }
    // From the start itself, then lifted clear of the insert: an element deeper than the contact
    // search window sees no surface, so from very deep starts the energy is no guide; from above,
    // the femur descends at the step bound until the contact carries the load.
    let mut lifted = *start;
    lifted.si += SEAT_LIFT_MM;
    let mut spent = 0;
    for from in [*start, lifted] {
        // A seating attempt the model cannot evaluate is one that failed.
        let Ok(sol) = solve_frame(model, &si_only, &from, options) else {
            continue;
        };
        spent += sol.iterations;
        if sol.is_converged() {
            return (Some(sol.coordinates), spent);
        }
    }
    (None, spent)
}

/// How far above a failed start a seating attempt begins (mm): the default contact search
/// window of arthro-contact (`ContactOptions::window`).
const SEAT_LIFT_MM: f64 = 3.0;

/// Solves one frame from each of `first` and `others` in turn until one converges, and finally
/// from the last start *seated* (SI alone solved under its load with every other unknown held,
/// from that start and from 3 mm above it), then the full frame from there: the driver's start
/// strategy (module documentation), for callers that run their own frame loop. The returned
/// [`FrameSolution::iterations`] count every attempt; if none converges, the solution from the
/// last start is returned with its status.
///
/// # Errors
/// Those of [`solve_frame`].
pub fn solve_frame_with_restarts<M: crate::solver::JointForceModel + ?Sized>(
    model: &mut M,
    scenario: &Scenario,
    (first, others): (JointCoordinates, &[JointCoordinates]),
    options: &SolverOptions,
) -> Result<FrameSolution, ScenarioError> {
    let mut sol = solve_frame(model, scenario, &first, options)?;
    let mut spent = sol.iterations;
    let mut base = first;
    for start in others {
        if sol.is_converged() {
            break;
        }
        sol = solve_frame(model, scenario, start, options)?;
        spent += sol.iterations;
        base = *start;
    }
    if !sol.is_converged() {
        let (seat, its) = seated(model, scenario, &base, options);
        spent += its;
        if let Some(seat) = seat {
            let retry = solve_frame(model, scenario, &seat, options)?;
            spent += retry.iterations;
            if retry.is_converged() {
                sol = retry;
            }
        }
    }
    sol.iterations = spent;
    Ok(sol)
}

fn run<L: PressureLaw, S: ScenarioBuilder + ?Sized>(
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
#[path = "driver_tests.rs"]
mod tests;
