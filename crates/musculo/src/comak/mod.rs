//! A COMAK-class solver (OpenSim-JAM's `COMAKTool`): per frame, the secondary knee coordinates,
//! the muscle activations and the reserve actuators that satisfy the model's equations of
//! motion (muscles, ligaments, cartilage contact, springs, reserves against inertia, gravity and
//! the external loads; the primary accelerations equal the measured ones, the secondary ones
//! vanish) at the least COMAK cost.
//!
//! # The problem (COMAK's definitions, from OpenSim-JAM's `COMAKTool` / `COMAKTarget`)
//! - Primary and prescribed coordinates: the coordinates file, in radians, resampled linearly
//!   to `time_step`, padded and low-passed as OpenSim does and differentiated
//!   ([`crate::inverse_dynamics::process_coordinates`]).
//! - Unknowns: the activation `a_m` of every muscle (bounds `[0, 1]`), the control `u_r` of
//!   every coordinate actuator acting on a primary or secondary coordinate (the model's own and
//!   those of `force_set_file`; bounds their control range) and the secondary coordinates
//!   (bounds: the previous frame's value `+- max_change`).
//! - Muscle force: `a F_max` along the path (COMAK's override actuation: no force-length,
//!   force-velocity or passive terms).
//! - Cost: `sum_m 1e6 V_m W_m |a_m - a_des,m|^2 + sum_r 1000 |u_r F_r|^2`, with `V_m` the
//!   muscle volume `l_opt F_max / 350 kPa` normalised by the largest (OpenSim-JAM's
//!   `computeMuscleVolumes`), `W_m` and `a_des,m` the settings' `COMAKCostFunctionParameter`
//!   (default 1 and 0), exponent 2. `contact_energy_weight` other than 0 is refused.
//! - COMAK damping: on each secondary coordinate the generalized force
//!   `-comak_damping (q - q_prev) / dt`, `q_prev` the previous frame's solution; the secondary
//!   speeds are `(q - q_prev) / dt` as COMAK sets them.
//! - Settle step (`settle_secondary_coordinates_at_start`): OpenSim-JAM integrates the model
//!   forward with only the secondary coordinates free and every muscle at 2 % of its maximum
//!   isometric force, without external loads, until the secondary coordinates change by less
//!   than `settle_threshold`. arthro solves for the state that simulation settles to directly:
//!   the static equilibrium of the secondary coordinates under the same forces (Newton's
//!   method, switching to pseudo-transient continuation where Newton's stalls: `settle.rs`;
//!   stopped when the largest step is below `settle_threshold` and the largest secondary
//!   residual below the force tolerance).
//!
//! # The solver
//! Sequential quadratic programming on the exact nonlinear constraints (not COMAK's repeated
//! linearisation with a fixed iteration cap): at each iterate the constraints are linearised
//! with the Jacobian of [`eval`] (exact activation and reserve columns; contact through the
//! contact crate's exact 6x6 wrench derivative; ligament stiffness from exact moment arms; the
//! moment arms' own change with the secondary coordinates, i.e. the second derivative of a
//! wrapped path's length, and the change of the inverse-dynamics forces by central differences
//! of exact first derivatives), the quadratic subproblem with the bounds is solved by a
//! primal active-set method whose KKT systems faer factorises (`qp.rs`), and the step is
//! accepted by a line search on the reduced cost. The cost's Hessian is exact (diagonal); the
//! constraint curvature's share of the Lagrangian's Hessian is replaced by a small proximal term
//! on the secondary coordinates, which changes the path to the solution, not the solution.
//!
//! Each frame (`frame.rs`), from the previous frame's solution and active set:
//! 1. **Restoration.** Newton's method on the secondary rows alone (the routine of the settle
//!    step, `settle.rs`), with the previous frame's activations and reserves held and this
//!    frame's loads, speeds and damping, until the largest secondary residual is below 1 N or
//!    N m: the knee brought near its equilibrium under the new loads before the optimisation.
//! 2. **Feasible iterates.** Every primary and secondary coordinate has a reserve with unbounded
//!    control (`new` requires it); that reserve takes up the coordinate's residual, so every
//!    iterate satisfies the equations of motion (the force residuals reported are rounding) and
//!    its cost prices the imbalance the reserves carry. The cost of the feasible point, a
//!    function of the activations, the other reserves and the secondary coordinates, is the
//!    reduced cost `Phi`.
//! 3. **Line search on `Phi`** (Armijo). Each trial point's secondary coordinates are first
//!    corrected by up to two chord-Newton steps on the secondary rows (this iteration's
//!    secondary block of the Jacobian, the other unknowns held; a correction larger than the
//!    step itself is not taken), and when the full step is refused a **second-order
//!    correction** is tried before the step is halved: the subproblem again with its constraint
//!    corrected by the residual the full step left, `J d = -R(x) - R(x + d)` (Nocedal and
//!    Wright, *Numerical Optimization*, 2nd ed., section 18.3).
//! 4. **The proximal weight** on the secondary coordinates grows by as much as the line search
//!    shortened the step (at most 10 times) and shrinks 4 times after a full step.
//!
//! Why, measured on the total-knee model (a rigid component on UHMWPE): its contacts' depth of
//! interpenetration is a few tens of micrometres (the deepest element's, median over the walking
//! trial at 7 deg slope: 41 um tibiofemoral, 48 um patellofemoral), a hundredth of the 0.1 to
//! 5 mm the secondary coordinates move from frame to frame, so the residual is strongly
//! nonlinear over a step and has kinks at
//! the micrometre scale (an element entering contact, a femoral facet edge crossed). An l1
//! merit function `cost + nu |R|_1` with `nu` at 1.5 times the largest multiplier (thousands
//! per newton) refused the subproblem's steps for residual increases of a milli-newton (the
//! Maratos effect), its backtracking grew the proximal weight to its cap, and frames crept to
//! the iteration limit (18 of 112 walking frames at 0 deg slope). `Phi` has no penalty
//! parameter; the corrections take up the residual's curvature along the step (a residual error
//! of 1 N on a stiff secondary row costs `1000 * 1^2` in `Phi`, more than the step's predicted
//! decrease, so without them the steps shrink to micrometres); the restoration starts the
//! optimisation from the new frame's equilibrium instead of from an imbalance of 1e2 to 1e5 N.
//!
//! A frame is converged when the largest primary and secondary generalized-force residuals are
//! below [`ComakOptions::force_tolerance`] and the first-order optimality (KKT) residual below
//! [`ComakOptions::optimality_tolerance`]; every frame reports both, its iterations and its
//! largest reserve, converged or not.
//!
//! **At a kink of the contact wrench.** The residual is not differentiable where a layer
//! element of a rigid-on-layer pair enters or leaves contact, and an optimum can sit exactly
//! there: the subproblem's step (from the Jacobian of one side) takes the element across, the
//! line search refuses it, and the iterate alternates between the two sides with the one-sided
//! optimality residual of each side above the tolerance. There the first-order condition is
//! Clarke's (Clarke 1983, *Optimization and Nonsmooth Analysis*, section 6.1): the projected
//! gradient of the Lagrangian vanishes for some Jacobian of the segment between the one-sided
//! Jacobians with the element in and out of contact. When the one-sided residual fails, the
//! forces balance and exactly one element is within 1e-6 mm of zero depth, the residual is
//! also measured over that segment (`kink.rs`: the solver's exact Jacobians 1e-7 mm either side
//! of the boundary, 101 points of the segment) and the smaller of the two is the frame's
//! optimality residual. Only a frame whose one-sided residual would have failed can be decided
//! by it. Measured on the two walking frames of the tibial-slope study that stalled at the 25
//! iterations without it (19 deg at 1.21 s, 17 deg at 1.79 s): one tibiofemoral element each at
//! 3.8e-10 and -9.4e-9 mm depth, one-sided residuals 1.93e-3 / 3.97e-3 and 1.38e-3 / 1.03e-3
//! with the element in / out of contact, 4.9e-5 and 4.0e-5 over the segment; both now converge at iterations 9 and 10.
//! Clarke stationarity is necessary for a local minimum, not sufficient; that the line search
//! finds no decrease of `Phi` on either side (constant to seven digits) is the evidence of a
//! minimum there. With more than one element at its boundary the one-sided residual alone is
//! used, and so it is where the iterate does not land on the kink: in the same study at 19 deg,
//! 2.29 s, a two-cycle across a tibiofemoral element at +4.4e-5 / -2.8e-5 mm depth (and a
//! patellofemoral one at about +-7e-4 mm) stops at the 25 iterations with 2.9e-3.
//!
//! Why the default optimality tolerance is 1e-3 and not tighter: on the walking example, frames
//! whose force residuals reach 1e-8 N see their optimality residual stall between 1e-4 and
//! 3e-4, largest on the patellofemoral translation `pf_ty_r` while the patella is in light
//! contact (about 10 N), with the line search refusing the subproblem's steps. Our reading (not
//! proven): the elastic-foundation wrench is smooth only between triangles entering and leaving
//! contact, so the gradient of the reduced cost in the secondary coordinates jumps by about one
//! triangle's stiffness there, and a stationary point in the smooth sense need not exist.
//! COMAK itself checks only the accelerations (`udot_tolerance`), never optimality. On the TKA
//! model a triangle's stiffness per unit area is 38 to 57 times the cartilage pair's (the
//! foundation's `K / h`: 357 MPa/mm on the 6 mm inlay and 238 on the 9 mm button against 6.3 for
//! lenhart2015's lumped 2 x 3 mm of cartilage), so the jumps are that much larger per element;
//! the TKA model's button is therefore meshed at the native patellar cartilage's resolution
//! ([`crate::tka::BUTTON_ELEMENT_SIZE_MM`]), and the tolerance is unchanged.
//!
//! # The balance of a solved frame
//! [`ComakProblem::generalized_forces`] gives a frame's generalized forces by force group
//! (muscles, ligaments, contact, springs, reserves, COMAK's damping) on every model coordinate
//! beside what inertia, gravity and the external loads require, computed apart from the
//! solver's residual code; `arthro comak` writes them as `<prefix>_generalized_forces.sto`.
//! OpenSim 4.6 re-checks that balance at the walking example's solution, and scipy's SLSQP the
//! solver's optimum on a planar knee (the crate's README, "Checked against OpenSim 4.6" and the
//! COMAK section).

mod contact_table;
pub mod eval;
mod frame;
mod generalized;
mod kink;
mod qp;
mod settle;

pub use contact_table::contact_table;
pub(crate) use settle::{SettleLimits, settle_static};

use std::path::Path;

use nalgebra::{DMatrix, Vector3};
use roxmltree::Document;

use crate::comak_settings::ComakSettings;
use crate::contact::{ArticularContactCache, ArticularContactForces, ArticularContactModel};
use crate::error::{MusculoError, Result};
use crate::external_loads::ExternalLoads;
use crate::inverse_dynamics::{ProcessedCoordinates, process_coordinates};
use crate::model::{Model, MotionType};
use crate::motion::CoordinateTrajectory;
pub use eval::Reserve;
use eval::{Evaluator, FrameState};
pub use generalized::GeneralizedForces;
use qp::Bound;

/// COMAK's muscle specific tension for the volumes, Pa.
const SPECIFIC_TENSION: f64 = 350_000.0;
/// COMAK's settle step's muscle force, fraction of the maximum isometric force.
const SETTLE_ACTIVATION: f64 = 0.02;

/// Solver settings (the model and trial settings come from [`ComakSettings`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ComakOptions {
    /// Largest SQP iterations per frame (default: the settings' `max_iterations`).
    pub max_iterations: u32,
    /// Largest primary and secondary generalized-force residual of a converged frame (N or
    /// N m; default 1e-3).
    pub force_tolerance: f64,
    /// Largest first-order optimality residual of a converged frame, relative to the cost
    /// gradient's largest entry (default 1e-3; see the module documentation).
    pub optimality_tolerance: f64,
    /// Largest Newton iterations of the settle step (default 200).
    pub settle_iterations: u32,
    /// The physiological muscle (default false: COMAK's `a F_max`): the tendon force
    /// `F_max (a f_L + f_PE) cos(alpha)` of a Millard 2012 muscle with a rigid tendon and a
    /// static fibre (force-velocity multiplier 1, no fibre damping), `f_L` and `f_PE` the
    /// muscle's active and passive force-length curves as OpenSim 4.6 defines them at the
    /// fibre length the path length gives ([`crate::muscle_curves::RigidTendonFiber`]).
    /// Applied to every muscle, `Thelen2003Muscle`s included (with Millard's curves: a
    /// Thelen muscle's own curves are not read). The cost is unchanged.
    pub physiological_muscles: bool,
}

impl ComakOptions {
    /// The defaults with the iteration limit of `settings`.
    pub fn from_settings(settings: &ComakSettings) -> Self {
        Self {
            max_iterations: settings.max_iterations.max(1),
            force_tolerance: 1e-3,
            optimality_tolerance: 1e-3,
            settle_iterations: 200,
            physiological_muscles: false,
        }
    }
}

/// The files a settings file names, read.
#[derive(Debug, Clone)]
pub struct ComakInputs {
    /// The model.
    pub model: Model,
    /// The coordinates as read (radians, metres).
    pub trajectory: CoordinateTrajectory,
    /// The external loads, if any.
    pub loads: Option<ExternalLoads>,
    /// The coordinate actuators of `force_set_file`.
    pub force_set: Vec<Reserve>,
}

impl ComakInputs {
    /// Reads the model, coordinates, external loads and force set of `settings`.
    ///
    /// # Errors
    /// The reading errors of each file (naming it); [`MusculoError::InvalidInput`] for
    /// `replace_force_set` (not supported) and for a force set element other than
    /// `CoordinateActuator`.
    pub fn read(settings: &ComakSettings) -> Result<Self> {
        if settings.replace_force_set {
            return Err(MusculoError::InvalidInput(format!(
                "{}: replace_force_set = true is not supported (the model's forces are kept)",
                settings.file.display()
            )));
        }
        let model = crate::read_model(&settings.model_file)?;
        let trajectory = CoordinateTrajectory::read(&model, &settings.coordinates_file)?;
        let loads = settings
            .external_loads_file
            .as_ref()
            .map(|f| ExternalLoads::read(&model, f))
            .transpose()?;
        let force_set = match &settings.force_set_file {
            Some(f) => read_force_set(&model, f)?,
            None => Vec::new(),
        };
        Ok(Self {
            model,
            trajectory,
            loads,
            force_set,
        })
    }
}

/// Reads the `CoordinateActuator`s of an OpenSim `ForceSet` file (its `defaults` filling
/// missing properties as OpenSim does: optimal force 1, controls unbounded).
///
/// # Errors
/// [`MusculoError::Io`], [`MusculoError::Xml`]; [`MusculoError::Element`] naming the line for
/// an unknown coordinate, a value that does not parse, or a force other than a
/// `CoordinateActuator`.
pub fn read_force_set(model: &Model, path: &Path) -> Result<Vec<Reserve>> {
    let text = std::fs::read_to_string(path).map_err(|source| MusculoError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let doc = Document::parse(&text).map_err(|e| MusculoError::Xml {
        path: path.to_path_buf(),
        line: e.pos().row,
        message: e.to_string(),
    })?;
    let err = |node: roxmltree::Node, message: String| MusculoError::Element {
        path: path.to_path_buf(),
        line: doc.text_pos_at(node.range().start).row,
        element: node.tag_name().name().to_string(),
        message,
    };
    let mut out = Vec::new();
    let Some(objects) = doc
        .descendants()
        .find(|n| n.has_tag_name("ForceSet"))
        .and_then(|fs| fs.children().find(|n| n.has_tag_name("objects")))
    else {
        return Ok(out);
    };
    for f in objects.children().filter(|n| n.is_element()) {
        if !f.has_tag_name("CoordinateActuator") {
            return Err(err(
                f,
                "only CoordinateActuator is read from a COMAK force set".into(),
            ));
        }
        let text_of = |tag: &str| {
            f.children()
                .find(|n| n.has_tag_name(tag))
                .and_then(|n| n.text())
                .map(str::trim)
        };
        let number = |tag: &str, default: f64| -> Result<f64> {
            match text_of(tag) {
                None | Some("") => Ok(default),
                Some(t) => match t {
                    "Inf" | "inf" | "+Inf" => Ok(f64::INFINITY),
                    "-Inf" | "-inf" => Ok(f64::NEG_INFINITY),
                    _ => t
                        .parse::<f64>()
                        .map_err(|_| err(f, format!("<{tag}> `{t}` is not a number"))),
                },
            }
        };
        if matches!(text_of("appliesForce"), Some("false")) {
            continue;
        }
        let name = f.attribute("name").unwrap_or("").to_string();
        let coord = text_of("coordinate").unwrap_or("");
        let coord = coord.rsplit('/').next().unwrap_or(coord);
        let coordinate = model.coordinate_index(coord).ok_or_else(|| {
            err(
                f,
                format!("`{name}`: coordinate `{coord}` is not in the model"),
            )
        })?;
        out.push(Reserve {
            name,
            coordinate,
            optimal_force: number("optimal_force", 1.0)?,
            control_range: [
                number("min_control", f64::NEG_INFINITY)?,
                number("max_control", f64::INFINITY)?,
            ],
        });
    }
    Ok(out)
}

/// Linear resampling of a trajectory to step `dt` from its first time (OpenSim's
/// `Storage::resampleLinear`).
fn resample(traj: &CoordinateTrajectory, dt: f64) -> CoordinateTrajectory {
    let (t0, t1) = (traj.time[0], traj.time[traj.time.len() - 1]);
    let n = ((t1 - t0) / dt + 1e-9).floor() as usize + 1;
    let mut out = traj.clone();
    out.time = (0..n).map(|k| t0 + k as f64 * dt).collect();
    out.frames = out
        .time
        .iter()
        .map(|&t| {
            let i = traj
                .time
                .partition_point(|&x| x <= t)
                .clamp(1, traj.time.len() - 1);
            let (ta, tb) = (traj.time[i - 1], traj.time[i]);
            let w = if tb > ta {
                ((t - ta) / (tb - ta)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            traj.frames[i - 1]
                .iter()
                .zip(&traj.frames[i])
                .map(|(a, b)| a + w * (b - a))
                .collect()
        })
        .collect();
    out
}

/// One contact pair's results in its casting mesh frame (OpenSim-JAM's `casting_mesh`
/// outputs), SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSummary {
    /// The contact force's name.
    pub name: String,
    /// Total force on the casting mesh (tibia, patella), its frame, N.
    pub force: Vector3<f64>,
    /// The share of the elements with centroid `z < 0` in the casting mesh's body frame
    /// (medial for a right knee, whose body frames have `z` lateral), N: casting triangles of
    /// a cartilage pair, layer triangles of a rigid-on-layer pair.
    pub medial_force: Vector3<f64>,
    /// The share of the elements with centroid `z >= 0` (lateral for a right knee), N.
    pub lateral_force: Vector3<f64>,
    /// Centre of pressure in the casting frame, m (`None` without contact).
    pub centre_of_pressure: Option<Vector3<f64>>,
    /// Largest triangle pressure, Pa.
    pub peak_pressure: f64,
    /// Contact area, m^2.
    pub area: f64,
}

pub(crate) fn summarize_contact(
    pair: &ArticularContactModel,
    f: &ArticularContactForces,
) -> ContactSummary {
    let r = &f.in_casting_frame;
    ContactSummary {
        name: pair.name.clone(),
        force: r.force,
        medial_force: r.medial_force,
        lateral_force: r.lateral_force,
        centre_of_pressure: r.centre_of_pressure.map(|p| p / 1000.0),
        peak_pressure: r.peak_pressure * 1e6,
        area: r.contact_area * 1e-6,
    }
}

/// The outcome of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSolution {
    /// Time, s.
    pub time: f64,
    /// Whether the frame met both tolerances.
    pub converged: bool,
    /// SQP iterations.
    pub iterations: u32,
    /// First-order optimality residual: the projected gradient of the Lagrangian with
    /// least-squares multipliers, relative to the cost gradient's largest entry, the unknowns
    /// measured in activations, reserve controls, radians and (secondary translations)
    /// millimetres; the value depends on those units. At a kink of the contact wrench (one
    /// layer element at its contact boundary) the smaller of that and the residual over the
    /// segment of one-sided Jacobians (the module documentation).
    pub kkt_residual: f64,
    /// Largest primary generalized-force residual, N or N m.
    pub primary_residual_max: f64,
    /// Largest secondary generalized-force residual, N or N m.
    pub secondary_residual_max: f64,
    /// Largest reserve generalized force `|u F_r|`, N or N m.
    pub reserve_max: f64,
    /// Iterations whose quadratic subproblem stopped at its iteration limit (a feasible but
    /// not optimal step; the frame's convergence is judged on its own residuals).
    pub unsettled_subproblems: u32,
    /// Muscle activations (in [`ComakProblem::muscle_names`] order).
    pub activations: Vec<f64>,
    /// Muscle (tendon) forces, N: `a F_max`, or with physiological muscles
    /// `F_max (a f_L + f_PE) cos(alpha)`.
    pub muscle_forces: Vec<f64>,
    /// Reserve controls (in [`ComakProblem::reserve_names`] order).
    pub reserve_controls: Vec<f64>,
    /// All coordinates: value, speed, acceleration (radians, metres, per s, per s^2).
    pub q: Vec<f64>,
    /// Speeds.
    pub qd: Vec<f64>,
    /// Accelerations.
    pub qdd: Vec<f64>,
    /// The contact pairs.
    pub contacts: Vec<ContactSummary>,
    /// Wall time of the frame, s.
    pub seconds: f64,
}

/// The settle step's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleReport {
    /// Whether it met its tolerances.
    pub converged: bool,
    /// Newton iterations.
    pub iterations: u32,
    /// Largest secondary residual at the end, N or N m.
    pub residual_max: f64,
    /// The settled secondary coordinates.
    pub secondary: Vec<f64>,
}

/// A COMAK problem over a trial: the model's forces, the processed coordinates, the frames.
#[derive(Debug)]
pub struct ComakProblem<'m> {
    ev: Evaluator<'m>,
    processed: ProcessedCoordinates,
    time: Vec<f64>,
    /// Indices into the processed trajectory of the frames to solve.
    frames: Vec<usize>,
    /// Per frame, per muscle: `1e6 V W`.
    muscle_weight: Vec<Vec<f64>>,
    desired: Vec<Vec<f64>>,
    max_change: Vec<f64>,
    /// Internal unit of each secondary (1 for radians, 1e-3 for metres: steps in mm).
    scale: Vec<f64>,
    /// Per constrained row, the unbounded reserve that gives the subproblem its feasible start.
    reserve_row_owner: Vec<Option<usize>>,
    settle_threshold: f64,
    settle: bool,
    options: ComakOptions,
    contact_caches: Vec<ArticularContactCache>,
}

/// The iterate of the SQP.
#[derive(Debug, Clone)]
struct Iterate {
    a: Vec<f64>,
    u: Vec<f64>,
    s: Vec<f64>,
    active: Vec<Bound>,
}

impl<'m> ComakProblem<'m> {
    /// Sets the problem up from `settings` and the files it names (`inputs`).
    ///
    /// # Errors
    /// [`MusculoError::InvalidInput`] naming the setting for an unknown coordinate or actuator,
    /// a coordinate both primary and secondary, a time window without frames,
    /// `contact_energy_weight != 0`; the contact models' errors (missing meshes).
    pub fn new(
        inputs: &'m ComakInputs,
        settings: &ComakSettings,
        options: ComakOptions,
    ) -> Result<Self> {
        let model = &inputs.model;
        let bad =
            |m: String| MusculoError::InvalidInput(format!("{}: {m}", settings.file.display()));
        if settings.contact_energy_weight != 0.0 {
            return Err(bad(format!(
                "contact_energy_weight = {} is not supported (only 0)",
                settings.contact_energy_weight
            )));
        }
        let coord = |name: &str| {
            model
                .coordinate_index(name)
                .ok_or_else(|| bad(format!("coordinate `{name}` is not in the model")))
        };
        let primary: Vec<usize> = settings
            .primary_coordinates
            .iter()
            .map(|n| coord(n))
            .collect::<Result<_>>()?;
        let secondary: Vec<usize> = settings
            .secondary_coordinates
            .iter()
            .map(|s| coord(&s.coordinate))
            .collect::<Result<_>>()?;
        if let Some(c) = primary.iter().find(|c| secondary.contains(c)) {
            return Err(bad(format!(
                "coordinate `{}` is both primary and secondary",
                model.coordinates[*c].name
            )));
        }
        let mut cons = primary.clone();
        cons.extend(&secondary);
        let mut row_of = vec![None; model.coordinates.len()];
        for (r, &c) in cons.iter().enumerate() {
            row_of[c] = Some(r);
        }
        let path_coords = eval::path_coordinates(model)?;
        let muscles: Vec<usize> = (0..model.muscles.len())
            .filter(|&m| model.muscles[m].applies_force)
            .collect();
        let muscle_force: Vec<f64> = muscles
            .iter()
            .map(|&m| model.muscles[m].max_isometric_force)
            .collect();
        let volumes: Vec<f64> = muscles
            .iter()
            .map(|&m| {
                model.muscles[m].optimal_fiber_length * model.muscles[m].max_isometric_force
                    / SPECIFIC_TENSION
            })
            .collect();
        let vmax = volumes.iter().copied().fold(0.0, f64::max);
        let reserves: Vec<Reserve> = model
            .actuators
            .iter()
            .map(|a| Reserve {
                name: a.name.clone(),
                coordinate: a.coordinate,
                optimal_force: a.optimal_force,
                control_range: a.control_range,
            })
            .chain(inputs.force_set.iter().cloned())
            .filter(|r| row_of[r.coordinate].is_some())
            .collect();
        let mut reserve_row_owner = vec![None; cons.len()];
        for (k, r) in reserves.iter().enumerate() {
            let row = row_of[r.coordinate].unwrap_or(0);
            if reserve_row_owner[row].is_none()
                && r.optimal_force != 0.0
                && r.control_range[0] == f64::NEG_INFINITY
                && r.control_range[1] == f64::INFINITY
            {
                reserve_row_owner[row] = Some(k);
            }
        }
        if let Some(row) = reserve_row_owner.iter().position(Option::is_none) {
            return Err(bad(format!(
                "coordinate `{}` has no reserve actuator with unbounded control: arthro's COMAK \
                 needs one on every primary and secondary coordinate (the model's or \
                 force_set_file's CoordinateActuator)",
                model.coordinates[cons[row]].name
            )));
        }
        let ligaments = eval::ligament_terms(model)?;
        let contacts = eval::contact_models(model)?;
        let contact_caches = contacts.iter().map(|c| c.new_cache()).collect();
        // Cost parameters: by muscle name (the path's last element).
        let mut desired_fn: Vec<Option<&crate::function::Function>> = vec![None; muscles.len()];
        let mut weight_fn: Vec<Option<&crate::function::Function>> = vec![None; muscles.len()];
        for p in &settings.cost_parameters {
            let name = p.actuator.trim().rsplit('/').next().unwrap_or("");
            let k = muscles
                .iter()
                .position(|&m| model.muscles[m].name == name)
                .ok_or_else(|| {
                    bad(format!(
                        "cost parameter `{}`: `{name}` is not a muscle of the model",
                        p.name
                    ))
                })?;
            weight_fn[k] = Some(&p.weight);
            desired_fn[k] = Some(&p.desired_activation);
        }
        // Coordinates: resampled, processed.
        let mut traj = inputs.trajectory.clone();
        if let Some(dt) = settings.time_step {
            let file_dt = traj.time.get(1).map_or(dt, |t1| t1 - traj.time[0]);
            if (file_dt - dt).abs() > 1e-9 * dt {
                traj = resample(&traj, dt);
            }
        }
        let processed = process_coordinates(&traj, settings.lowpass_filter_frequency)?;
        let tol = 1e-9;
        let frames: Vec<usize> = (0..traj.time.len())
            .filter(|&i| {
                traj.time[i] >= settings.start_time - tol
                    && traj.time[i] <= settings.stop_time + tol
            })
            .collect();
        if frames.is_empty() {
            return Err(bad(format!(
                "no coordinate frame between start_time {} and stop_time {} s",
                settings.start_time, settings.stop_time
            )));
        }
        let time: Vec<f64> = frames.iter().map(|&i| traj.time[i]).collect();
        let desired = time
            .iter()
            .map(|&t| {
                desired_fn
                    .iter()
                    .map(|f| f.map_or(0.0, |f| f.eval(t).0))
                    .collect()
            })
            .collect();
        let muscle_weight = time
            .iter()
            .map(|&t| {
                weight_fn
                    .iter()
                    .zip(&volumes)
                    .map(|(f, v)| 1e6 * f.map_or(1.0, |f| f.eval(t).0) * v / vmax)
                    .collect()
            })
            .collect();
        let scale = secondary
            .iter()
            .map(|&c| match model.coordinates[c].motion_type {
                MotionType::Translational => 1e-3,
                _ => 1.0,
            })
            .collect();
        let ev = Evaluator {
            model,
            loads: inputs.loads.as_ref(),
            n_primary: primary.len(),
            cons,
            damping: settings
                .secondary_coordinates
                .iter()
                .map(|s| s.comak_damping)
                .collect(),
            secondary,
            muscles,
            muscle_force,
            physiological_muscles: options.physiological_muscles,
            reserves,
            ligaments,
            path_coords,
            contacts,
            row_of,
        };
        Ok(Self {
            ev,
            processed,
            time,
            frames,
            muscle_weight,
            desired,
            max_change: settings
                .secondary_coordinates
                .iter()
                .map(|s| s.max_change)
                .collect(),
            scale,
            reserve_row_owner,
            settle_threshold: settings.settle.threshold,
            settle: settings.settle.at_start,
            options,
            contact_caches,
        })
    }

    /// Times of the frames to solve, s.
    pub fn times(&self) -> &[f64] {
        &self.time
    }

    /// The muscles' names (the activation unknowns, in order).
    pub fn muscle_names(&self) -> Vec<String> {
        self.ev
            .muscles
            .iter()
            .map(|&m| self.ev.model.muscles[m].name.clone())
            .collect()
    }

    /// The reserves' names (the coordinate actuators on primary or secondary coordinates).
    pub fn reserve_names(&self) -> Vec<String> {
        self.ev.reserves.iter().map(|r| r.name.clone()).collect()
    }

    /// The reserves.
    pub fn reserves(&self) -> &[Reserve] {
        &self.ev.reserves
    }

    /// Each muscle's maximum isometric force, N.
    pub fn muscle_forces(&self) -> &[f64] {
        &self.ev.muscle_force
    }

    /// The secondary coordinates (indices into the model's coordinates).
    pub fn secondary_coordinates(&self) -> &[usize] {
        &self.ev.secondary
    }

    /// The model.
    pub fn model(&self) -> &'m Model {
        self.ev.model
    }

    fn state(&self, k: usize, s_prev: &[f64], dynamic: bool) -> FrameState {
        let i = self.frames[k];
        FrameState {
            time: self.time[k],
            q: self.processed.q[i].clone(),
            qd: self.processed.qd[i].clone(),
            qdd: self.processed.qdd[i].clone(),
            s_prev: s_prev.to_vec(),
            dt: dynamic.then_some(self.processed.dt),
            with_loads: dynamic,
        }
    }

    /// The settle step at the first frame, from the coordinates file's secondary values.
    ///
    /// # Errors
    /// Evaluation errors (a contact the contact crate refuses).
    pub fn settle(&mut self) -> Result<SettleReport> {
        let i0 = self.frames[0];
        let s: Vec<f64> = self
            .ev
            .secondary
            .iter()
            .map(|&c| self.processed.q[i0][c])
            .collect();
        let st = self.state(0, &s, false);
        let a = vec![SETTLE_ACTIVATION; self.ev.muscles.len()];
        let u = vec![0.0; self.ev.reserves.len()];
        let mut caches = std::mem::take(&mut self.contact_caches);
        let limits = SettleLimits {
            force_tolerance: self.options.force_tolerance,
            step_threshold: self.settle_threshold,
            max_iterations: self.options.settle_iterations,
        };
        let out = settle_static(&self.ev, &st, s, &a, &u, &self.scale, limits, &mut caches);
        self.contact_caches = caches;
        out
    }

    fn cost(&self, k: usize, a: &[f64], u: &[f64]) -> f64 {
        let mut f = 0.0;
        for (m, &am) in a.iter().enumerate() {
            let d = am - self.desired[k][m];
            f += self.muscle_weight[k][m] * d * d;
        }
        for (r, &ur) in self.ev.reserves.iter().zip(u) {
            let v = ur * r.optimal_force;
            f += 1000.0 * v * v;
        }
        f
    }

    /// Solves every frame, starting with the settle step when the settings ask for it.
    /// `progress` is called after each frame with its index and the frame count.
    ///
    /// # Errors
    /// Evaluation errors (a contact the contact crate refuses, a singular KKT system); frames
    /// that do not converge are reported in their [`FrameSolution`], not as errors.
    pub fn run(
        &mut self,
        mut progress: impl FnMut(usize, usize, &FrameSolution),
    ) -> Result<(Option<SettleReport>, Vec<FrameSolution>)> {
        let settle = if self.settle {
            Some(self.settle()?)
        } else {
            None
        };
        let i0 = self.frames[0];
        let s0 = match &settle {
            Some(r) => r.secondary.clone(),
            None => self
                .ev
                .secondary
                .iter()
                .map(|&c| self.processed.q[i0][c])
                .collect(),
        };
        let n = self.ev.muscles.len() + self.ev.reserves.len() + self.ev.secondary.len();
        let mut x = Iterate {
            a: vec![SETTLE_ACTIVATION; self.ev.muscles.len()],
            u: vec![0.0; self.ev.reserves.len()],
            s: s0,
            active: vec![Bound::Free; n],
        };
        let mut out = Vec::with_capacity(self.frames.len());
        for k in 0..self.frames.len() {
            let (sol, next) = self.solve_frame(k, x)?;
            x = next;
            progress(k, self.frames.len(), &sol);
            out.push(sol);
        }
        Ok((settle, out))
    }

    /// The solver's secondary Jacobian `dR/ds` (rows x secondaries) at a reported frame (for
    /// tests that compare it with central differences of an independent residual).
    #[doc(hidden)]
    pub fn secondary_jacobian_at(
        &mut self,
        k: usize,
        s_prev: &[f64],
        sol: &FrameSolution,
    ) -> Result<DMatrix<f64>> {
        let st = self.state(k, s_prev, true);
        let s: Vec<f64> = self.ev.secondary.iter().map(|&c| sol.q[c]).collect();
        let mut caches: Vec<ArticularContactCache> =
            self.ev.contacts.iter().map(|c| c.new_cache()).collect();
        let g = self.ev.geometry(&st, &s, &mut caches, true)?;
        self.ev.secondary_jacobian(&st, &s, &sol.activations, &g)
    }
}

/// The first-order optimality residual at `x`: with the variables off their bounds free, the
/// least-squares multipliers `lambda = argmin |g_F + J_F^T lambda|`, then the largest entry of
/// the projected gradient of the Lagrangian (free: `|z|`; at a lower bound: `max(-z, 0)`; at an
/// upper bound: `max(z, 0)`), relative to `max(1, |g|_inf)`. Returns it and the variable where
/// it is largest.
pub(crate) fn kkt_residual(
    grad: &[f64],
    jac: &DMatrix<f64>,
    x: &[f64],
    lo: &[f64],
    hi: &[f64],
) -> (f64, usize) {
    let n = grad.len();
    let m = jac.nrows();
    // An infinite bound is never active (`x - (-inf) <= inf` would hold in IEEE arithmetic and
    // take the unbounded reserves out of the check).
    let at_lo = |i: usize| lo[i].is_finite() && x[i] - lo[i] <= 1e-10 * (1.0 + lo[i].abs());
    let at_hi = |i: usize| hi[i].is_finite() && hi[i] - x[i] <= 1e-10 * (1.0 + hi[i].abs());
    let free: Vec<usize> = (0..n).filter(|&i| !at_lo(i) && !at_hi(i)).collect();
    let mut a = faer::Mat::<f64>::zeros(m, m);
    let mut b = faer::Mat::<f64>::zeros(m, 1);
    for r in 0..m {
        for c in 0..m {
            a[(r, c)] = free.iter().map(|&i| jac[(r, i)] * jac[(c, i)]).sum();
        }
        b[(r, 0)] = -free.iter().map(|&i| jac[(r, i)] * grad[i]).sum::<f64>();
    }
    use faer::linalg::solvers::Solve;
    let lambda = a.partial_piv_lu().solve(&b);
    let gscale = grad.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let mut worst = (0.0, 0);
    for i in 0..n {
        let z = grad[i] + (0..m).map(|r| jac[(r, i)] * lambda[(r, 0)]).sum::<f64>();
        let v = if at_lo(i) && !at_hi(i) {
            (-z).max(0.0)
        } else if at_hi(i) && !at_lo(i) {
            z.max(0.0)
        } else if at_lo(i) && at_hi(i) {
            0.0
        } else {
            z.abs()
        };
        let v = if v.is_finite() {
            v / gscale
        } else {
            f64::INFINITY
        };
        if v > worst.0 || !v.is_finite() {
            worst = (v, i);
        }
    }
    worst
}
