//! The quasi-static equilibrium solver for one frame.
//!
//! # Convention
//!
//! A [`JointForceModel`] reports, at joint coordinates `q`, the generalized force `Q(q)` that its
//! internal forces (contact, ligaments, other restraints) exert on the femur in each joint
//! coordinate (N for translations, N*mm per radian for rotations), i.e. `-dU/dq` for a
//! conservative model of energy `U`, and its derivative `dQ/dq`. For contact, whose wrench on
//! the tibial component is `W_c` (at the tibial origin, tibial frame), that is `Q = -J^T W_c`:
//! the femur feels the reaction.
//!
//! The measured loads `W` are what the femur exerts on the tibial component, so in equilibrium
//! under load control the external load on the femur is `W` itself, with generalized force
//! `J_i^T W = F . (v_i - omega_i x p) + M . omega_i` ([`Wrench::generalized_force`]). The
//! residual of an unknown DOF `i` is the total generalized force on the femur,
//!
//! ```text
//! r_i(q) = Q_i(q) + J_i(q)^T W_i - F_i(q_i - t_i)
//! ```
//!
//! with `W_i` the DOF's load (zero for [`Control::Free`]) and the last term present for
//! [`Control::Tracked`] only (spring `F_i`, tracking point `t_i`). With only contact, `r_i = 0`
//! says exactly that the contact wrench's generalized force in DOF `i` equals the target's:
//! `J_i^T W_c = J_i^T W`. Displacement-controlled and fixed DOFs are not unknowns; the
//! generalized force that holds them is reported as the reaction `-(Q_i + J_i^T W_i)` (with
//! no applied load for them, `-Q_i`).
//!
//! # Method
//!
//! Newton's method on the unknowns, `K d = r` with `K = -dr/dq`: `dQ/dq` from the model,
//! the spring's tangent stiffness, and `d(J_i^T W_i)/dq` by central differences (step 1e-5 mm
//! or rad) of the geometry-only Jacobian `JointCoordinates::jacobian`, which is cheap and
//! exact to about 1e-6 relative.
//!
//! * **Regularisation**: `(K + S + lambda D) d = r`. `S = diag(s_i)` with
//!   `s_i = tol_i / step_i` (tolerance over step bound: 2e-3 N/mm and 1.1 N*mm/rad by default)
//!   is the stiffness at which a residual of one tolerance moves a DOF by one step bound; it is
//!   negligible beside any real contact stiffness (hundreds of N/mm) and changes only the step,
//!   never the equilibrium (the residual is untouched). `lambda D`, with
//!   `D = diag(max(|K_ii|, s_i))`, is Levenberg-Marquardt damping scaled to the diagonal:
//!   `lambda` starts at 1e-6, shrinks by 4 after each full step and grows by 10 when no step is
//!   accepted. A direction without stiffness and without load (free ML on a flat insert; IE of
//!   a sphere in a spherical dish; a tracked DOF at zero deviation, where the m = 7 spring's
//!   tangent vanishes) then gets `d_i ~ (r_i / tol_i) step_i`, less than one bound once its
//!   residual is within tolerance, instead of a singular solve or a step that, clipped, would
//!   stall every other DOF; one with a load but no stiffness (a femur out of contact under a
//!   compressive load) moves at the step bound toward where stiffness appears.
//! * **Bounded step**: the step is scaled as a whole (direction kept) so that no translation
//!   moves more than `max_translation_step` (0.5 mm) and no rotation more than
//!   `max_rotation_step` (0.5 deg) per iteration.
//! * **Line search** (backtracking, halving, Armijo constant 1e-4): on the total potential
//!   energy `U(q) + sum E_spring - Q_a(q_k) . (q - q_k)` where the model provides `U`: the
//!   applied generalized loads `Q_a` are held at their value at the start of the step, since a
//!   constant wrench on a rotating body has no potential in general; the slope of this merit at
//!   `q_k` is exactly `-r . d`. Energy is the right merit for contact, where the residual can
//!   rise on the way into contact while the energy falls. A trial is also accepted when the
//!   residual norm (each DOF scaled by its tolerance) falls by the Armijo fraction: this is
//!   the only merit when the model has no energy, and it rescues steps near convergence where
//!   energy changes are lost in round-off. Where the model has an energy and `d` is not a
//!   descent direction for it (`r . d <= 0`: the stiffness is indefinite, as for a femur
//!   rocking on one condyle), the step is not tried; `lambda` grows until it is. Accepting
//!   such steps on the residual alone lets Newton cycle between two poses (seen on the
//!   ultra-congruent implant at 30 deg flexion, 2 deg IE).
//! * **Watchdog on the energy merit**: two merits joined by "or" are not a merit; a step
//!   accepted on energy can undo one accepted on the residual, and Newton can then cycle between
//!   two poses forever (seen on meshed conforming contact, where the energy merit's linearised
//!   applied work is not exact). So at most `ENERGY_ONLY_STEPS` (3) steps that the energy alone
//!   accepts while the residual norm grows may come without a new best residual; then only the
//!   residual merit accepts, until the residual norm reaches a new best (by the Armijo
//!   fraction). Steps at a constant residual (a loaded femur out of contact falling toward the
//!   insert) are not counted.
//! * **Start** from the caller's coordinates (the previous frame's solution), with the
//!   displacement-controlled DOFs set to their targets.
//! * **Status**: [`FrameStatus::Converged`] when every unknown's residual is within its
//!   tolerance and the model is not out of contact; [`FrameStatus::NoContact`] when the model
//!   reports no contact at the last iterate; otherwise [`FrameStatus::NotConverged`]. A failed
//!   frame keeps its last iterate and residuals for diagnosis and is never marked converged.

use std::fmt;

use arthro_geometry::{Dof, JointCoordinates};
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

use crate::control::{Control, Scenario, Wrench};
use crate::error::ScenarioError;

/// Whether a model's contact is active.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactState {
    /// At least one contact element carries load.
    InContact,
    /// The model has contact, and none of it is active at this pose.
    NoContact,
    /// The model has no contact (for example ligaments only).
    NotApplicable,
}

impl ContactState {
    /// Combines the states of two parts of one model.
    pub fn combine(self, other: Self) -> Self {
        use ContactState::*;
        match (self, other) {
            (InContact, _) | (_, InContact) => InContact,
            (NoContact, _) | (_, NoContact) => NoContact,
            _ => NotApplicable,
        }
    }
}

/// What a model reports at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelResponse {
    /// Generalized force of the internal forces on the femur, `Dof::ALL` order (N, N*mm/rad).
    pub generalized_force: Vector6<f64>,
    /// Its derivative, `derivative[(i, j)] = dQ_i/dq_j` (N/mm, N/rad, N*mm/mm, N*mm/rad).
    pub derivative: Matrix6<f64>,
    /// Stored energy `U` with `Q = -dU/dq`, N*mm, if the model has one.
    pub energy: Option<f64>,
    /// Contact status.
    pub contact: ContactState,
}

/// A joint model as the solver sees it: internal generalized forces and their derivative.
pub trait JointForceModel {
    /// Evaluates the model at joint coordinates `q` (radians, mm). Takes `&mut self` so that a
    /// model may keep caches between poses (the contact search does); the result must not
    /// depend on that state beyond what the model documents.
    fn evaluate(&mut self, q: &JointCoordinates) -> Result<ModelResponse, ScenarioError>;
}

impl<M: JointForceModel> JointForceModel for [M] {
    fn evaluate(&mut self, q: &JointCoordinates) -> Result<ModelResponse, ScenarioError> {
        let mut total = ModelResponse {
            generalized_force: Vector6::zeros(),
            derivative: Matrix6::zeros(),
            energy: Some(0.0),
            contact: ContactState::NotApplicable,
        };
        for m in self.iter_mut() {
            total = total.combine(m.evaluate(q)?);
        }
        Ok(total)
    }
}

impl<M: JointForceModel> JointForceModel for Vec<M> {
    fn evaluate(&mut self, q: &JointCoordinates) -> Result<ModelResponse, ScenarioError> {
        self.as_mut_slice().evaluate(q)
    }
}

/// Two models acting together: forces, derivatives and energies add (the trial driver's
/// contact plus ligaments is [`crate::JointForces`]).
#[derive(Debug, Clone)]
pub struct Combined<A, B> {
    /// The first model.
    pub first: A,
    /// The second model.
    pub second: B,
}

impl ModelResponse {
    /// The response of two models acting together: generalized forces and derivatives add,
    /// energies add when both have one, contact states combine.
    pub fn combine(self, other: ModelResponse) -> ModelResponse {
        ModelResponse {
            generalized_force: self.generalized_force + other.generalized_force,
            derivative: self.derivative + other.derivative,
            energy: self.energy.zip(other.energy).map(|(x, y)| x + y),
            contact: self.contact.combine(other.contact),
        }
    }
}

impl<A: JointForceModel, B: JointForceModel> JointForceModel for Combined<A, B> {
    fn evaluate(&mut self, q: &JointCoordinates) -> Result<ModelResponse, ScenarioError> {
        Ok(self.first.evaluate(q)?.combine(self.second.evaluate(q)?))
    }
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Most Newton iterations per frame (each accepted or rejected step counts).
    pub max_iterations: usize,
    /// Residual tolerance of translational DOFs, N.
    pub force_tolerance: f64,
    /// Residual tolerance of rotational DOFs, N*mm per radian.
    pub moment_tolerance: f64,
    /// Largest translation per iteration, mm.
    pub max_translation_step: f64,
    /// Largest rotation per iteration, radians.
    pub max_rotation_step: f64,
}

impl Default for SolverOptions {
    /// 100 iterations; 1e-3 N and 1e-2 N*mm (1e-5 N*m); steps of 0.5 mm and 0.5 deg.
    fn default() -> Self {
        Self {
            max_iterations: 100,
            force_tolerance: 1e-3,
            moment_tolerance: 1e-2,
            max_translation_step: 0.5,
            max_rotation_step: 0.5f64.to_radians(),
        }
    }
}

impl SolverOptions {
    /// The residual tolerance of `dof` (N or N*mm).
    pub fn tolerance(&self, dof: Dof) -> f64 {
        if dof.is_rotation() {
            self.moment_tolerance
        } else {
            self.force_tolerance
        }
    }

    fn max_step(&self, dof: Dof) -> f64 {
        if dof.is_rotation() {
            self.max_rotation_step
        } else {
            self.max_translation_step
        }
    }
}

/// How a frame ended (the solver's status of a [`FrameSolution`], and the trial driver's of
/// each frame: `crate::FrameReport::status`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FrameStatus {
    /// Every unknown's residual is within tolerance and the model is in contact (or has none)
    /// (`status` code 0).
    Converged,
    /// The iteration budget ran out, or no step could be accepted, with the model in contact
    /// (code 1).
    NotConverged,
    /// The model has contact and none of it is active at the last iterate (code 2).
    NoContact,
    /// The model could not be evaluated (code 3; only the trial driver reports it, the solver
    /// returns the error); the message says why.
    ModelError(String),
}

impl FrameStatus {
    /// The `status` channel's code: 0 converged, 1 not converged, 2 no contact, 3 model error.
    pub fn code(&self) -> u8 {
        match self {
            FrameStatus::Converged => 0,
            FrameStatus::NotConverged => 1,
            FrameStatus::NoContact => 2,
            FrameStatus::ModelError(_) => 3,
        }
    }

    /// Whether the frame converged.
    pub fn is_converged(&self) -> bool {
        *self == FrameStatus::Converged
    }
}

impl fmt::Display for FrameStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FrameStatus::Converged => f.write_str("converged"),
            FrameStatus::NotConverged => f.write_str("not converged"),
            FrameStatus::NoContact => f.write_str("no contact"),
            FrameStatus::ModelError(m) => write!(f, "model error: {m}"),
        }
    }
}

/// The result of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSolution {
    /// The last iterate (the solution if converged), radians and mm.
    pub coordinates: JointCoordinates,
    /// How the frame ended; check it before using the numbers.
    pub status: FrameStatus,
    /// Newton iterations used.
    pub iterations: usize,
    /// Residual (total generalized force) per DOF, `Dof::ALL` order, N or N*mm; zero for the
    /// displacement-controlled and fixed DOFs.
    pub residual: [f64; 6],
    /// Generalized force needed to hold each displacement-controlled or fixed DOF,
    /// `-(Q_i + J_i^T W_i)`, N or N*mm; zero for the unknowns.
    pub reaction: [f64; 6],
    /// Tracking-spring force `F(q_i - t_i)` per tracked DOF (positive when the component is
    /// ahead of its tracking point), N or N*mm; zero elsewhere.
    pub spring_load: [f64; 6],
    /// The model's response at the last iterate.
    pub model: ModelResponse,
}

impl FrameSolution {
    /// Whether the frame converged.
    pub fn is_converged(&self) -> bool {
        self.status == FrameStatus::Converged
    }

    /// This solution if it converged, else [`ScenarioError::FrameFailed`] naming the worst DOF.
    pub fn require_converged(self, options: &SolverOptions) -> Result<Self, ScenarioError> {
        if self.is_converged() {
            return Ok(self);
        }
        let (dof, residual) = self.worst_residual(options);
        Err(ScenarioError::FrameFailed {
            status: self.status.to_string(),
            iterations: self.iterations,
            dof: dof.name(),
            residual,
        })
    }

    /// The DOF with the largest residual relative to its tolerance, and that residual.
    pub fn worst_residual(&self, options: &SolverOptions) -> (Dof, f64) {
        Dof::ALL
            .into_iter()
            .map(|d| (d, self.residual[d.index()]))
            .max_by(|a, b| {
                (a.1.abs() / options.tolerance(a.0))
                    .total_cmp(&(b.1.abs() / options.tolerance(b.0)))
            })
            .unwrap_or((Dof::Fe, 0.0))
    }
}

/// Everything evaluated at one iterate.
struct Evaluation {
    q: JointCoordinates,
    model: ModelResponse,
    /// Total generalized force per DOF (meaningful for unknowns).
    residual: Vector6<f64>,
    /// `-dr/dq`.
    stiffness: Matrix6<f64>,
    /// Applied generalized load per DOF (`J_i^T W_i`), held in the energy merit.
    applied: Vector6<f64>,
    /// Spring energy, N*mm.
    spring_energy: f64,
    spring_load: [f64; 6],
}

const ARMIJO: f64 = 1e-4;
const MAX_HALVINGS: usize = 10;
const LAMBDA_START: f64 = 1e-6;
/// Steps accepted on the energy merit alone (the residual did not fall) allowed in a row
/// without a new best residual; then only the residual merit accepts steps (a watchdog).
const ENERGY_ONLY_STEPS: usize = 3;
const LAMBDA_MIN: f64 = 1e-12;
const LAMBDA_MAX: f64 = 1e10;

fn load_of(control: &Control) -> Option<&Wrench> {
    match control {
        Control::Load(w) | Control::Tracked { load: w, .. } => Some(w),
        _ => None,
    }
}

fn evaluate<M: JointForceModel + ?Sized>(
    model: &mut M,
    scenario: &Scenario,
    q: JointCoordinates,
) -> Result<Evaluation, ScenarioError> {
    let response = model.evaluate(&q)?;
    let finite = response.generalized_force.iter().all(|v| v.is_finite())
        && response.derivative.iter().all(|v| v.is_finite())
        && response.energy.is_none_or(f64::is_finite);
    if !finite {
        return Err(ScenarioError::NonFinite { at: q.to_string() });
    }
    let mut residual = response.generalized_force;
    let mut stiffness = -response.derivative;
    let mut applied = Vector6::zeros();
    let mut spring_energy = 0.0;
    let mut spring_load = [0.0; 6];
    let jac = q.jacobian();
    let qa = q.to_array();
    // The Jacobians around q, computed once for every load of the frame, and the derivative of
    // the last wrench seen (the load-controlled DOFs of a preset share one wrench).
    let mut around: Option<arthro_geometry::JacobianDerivative> = None;
    let mut last: Option<(Wrench, Matrix6<f64>)> = None;
    for dof in Dof::ALL {
        let i = dof.index();
        let control = scenario.control(dof);
        if let Some(w) = load_of(control).filter(|w| !w.is_zero()) {
            applied[i] = w.generalized_force(&jac)[i];
            let dg = match &last {
                Some((seen, dg)) if seen == w => *dg,
                _ => {
                    let around = around.get_or_insert_with(|| q.jacobian_derivative());
                    let dg = w.generalized_force_derivative(around);
                    last = Some((*w, dg));
                    dg
                }
            };
            for j in 0..6 {
                stiffness[(i, j)] -= dg[(i, j)];
            }
        }
        if let Control::Tracked { target, spring, .. } = control {
            let dev = qa[i] - target;
            let f = spring.force(dev);
            spring_load[i] = f;
            residual[i] -= f;
            stiffness[(i, i)] += spring.tangent_stiffness(dev);
            spring_energy += spring.energy(dev);
        }
    }
    residual += applied;
    Ok(Evaluation {
        q,
        model: response,
        residual,
        stiffness,
        applied,
        spring_energy,
        spring_load,
    })
}

/// Solves one frame: finds the coordinates of the unknown DOFs of `scenario` at which the
/// generalized forces balance, starting from `start` (the previous frame's solution).
///
/// Returns `Err` only when the model cannot be evaluated or returns non-finite values; a frame
/// that does not converge or loses contact is an `Ok` whose [`FrameSolution::status`] says so.
pub fn solve_frame<M: JointForceModel + ?Sized>(
    model: &mut M,
    scenario: &Scenario,
    start: &JointCoordinates,
    options: &SolverOptions,
) -> Result<FrameSolution, ScenarioError> {
    let unknowns = scenario.unknowns();
    let n = unknowns.len();
    let mut q = *start;
    for dof in Dof::ALL {
        if let Control::Displacement(v) = scenario.control(dof) {
            q.set(dof, *v);
        }
    }
    let mut current = evaluate(model, scenario, q)?;
    let tol: Vec<f64> = unknowns.iter().map(|d| options.tolerance(*d)).collect();
    let scaled_norm2 = |e: &Evaluation| -> f64 {
        unknowns
            .iter()
            .zip(&tol)
            .map(|(d, t)| (e.residual[d.index()] / t).powi(2))
            .sum()
    };
    let converged = |e: &Evaluation| -> bool {
        unknowns
            .iter()
            .zip(&tol)
            .all(|(d, t)| e.residual[d.index()].abs() <= *t)
    };
    let mut lambda = LAMBDA_START;
    let mut best_phi = scaled_norm2(&current);
    let mut energy_only_left = ENERGY_ONLY_STEPS;
    let mut iterations = 0;
    let mut done = converged(&current);
    while !done && iterations < options.max_iterations {
        iterations += 1;
        // Reduced system K_uu d = r_u with the Levenberg-Marquardt term.
        let mut k = DMatrix::zeros(n, n);
        let mut r = DVector::zeros(n);
        for (a, da) in unknowns.iter().enumerate() {
            r[a] = current.residual[da.index()];
            for (b, db) in unknowns.iter().enumerate() {
                k[(a, b)] = current.stiffness[(da.index(), db.index())];
            }
        }
        for (a, dof) in unknowns.iter().enumerate() {
            // The floor is the stiffness at which a residual of one tolerance moves the DOF by
            // one step bound: a DOF without stiffness whose residual is within tolerance moves
            // less than one bound, whatever the other DOFs do.
            let floor = tol[a] / options.max_step(*dof);
            let d = k[(a, a)].abs().max(floor);
            k[(a, a)] += floor + lambda * d;
        }
        let Some(mut d) = k.lu().solve(&r) else {
            lambda *= 10.0;
            if lambda > LAMBDA_MAX {
                break;
            }
            continue;
        };
        let scale = unknowns
            .iter()
            .enumerate()
            .map(|(a, dof)| d[a].abs() / options.max_step(*dof))
            .fold(0.0, f64::max);
        if scale > 1.0 {
            d /= scale;
        }
        let slope = r.dot(&d); // -dPi/dalpha at alpha = 0
        let phi0 = scaled_norm2(&current);
        let energy0 = current.model.energy.map(|u| u + current.spring_energy);
        if energy0.is_some() && slope <= 0.0 {
            // Not a descent direction for the energy: K + S is indefinite (a near-null direction
            // whose tiny stiffness changes sign, as for a femur rocking on one condyle). Newton
            // would step uphill and, clipped, can cycle; more damping turns d toward the
            // steepest descent r / (lambda D).
            lambda *= 10.0;
            if lambda > LAMBDA_MAX {
                break;
            }
            continue;
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..=MAX_HALVINGS {
            let mut trial_q = current.q.to_array();
            for (a, dof) in unknowns.iter().enumerate() {
                trial_q[dof.index()] += alpha * d[a];
            }
            // A trial the model cannot evaluate (say an overclosed element) is rejected like one
            // that does not decrease the merit; only the starting pose must evaluate.
            let Ok(trial) = evaluate(model, scenario, JointCoordinates::from_array(trial_q)) else {
                alpha *= 0.5;
                continue;
            };
            let energy_ok = match (energy0, trial.model.energy) {
                (Some(e0), Some(u)) if slope > 0.0 => {
                    let work: f64 = unknowns
                        .iter()
                        .enumerate()
                        .map(|(a, dof)| current.applied[dof.index()] * alpha * d[a])
                        .sum();
                    u + trial.spring_energy - work <= e0 - ARMIJO * alpha * slope
                }
                _ => false,
            };
            let residual_ok = scaled_norm2(&trial) <= (1.0 - ARMIJO * alpha) * phi0;
            if residual_ok || (energy_ok && energy_only_left > 0) {
                accepted = Some((alpha, trial, residual_ok));
                break;
            }
            alpha *= 0.5;
        }
        match accepted {
            Some((alpha, trial, residual_ok)) => {
                current = trial;
                let phi = scaled_norm2(&current);
                if phi <= (1.0 - ARMIJO) * best_phi {
                    best_phi = phi;
                    energy_only_left = ENERGY_ONLY_STEPS;
                } else if !residual_ok && phi > phi0 {
                    // Accepted on energy while the residual grew. (Out of contact, a loaded
                    // femur falls toward the insert at a constant residual: those steps are
                    // not counted.)
                    energy_only_left -= 1;
                }
                if alpha == 1.0 {
                    lambda = (lambda / 4.0).max(LAMBDA_MIN);
                }
                done = converged(&current);
            }
            None => {
                lambda *= 10.0;
                if lambda > LAMBDA_MAX {
                    break;
                }
            }
        }
    }
    let status = if current.model.contact == ContactState::NoContact {
        FrameStatus::NoContact
    } else if done {
        FrameStatus::Converged
    } else {
        FrameStatus::NotConverged
    };
    let mut residual = [0.0; 6];
    let mut reaction = [0.0; 6];
    for dof in Dof::ALL {
        let i = dof.index();
        if scenario.control(dof).is_unknown() {
            residual[i] = current.residual[i];
        } else {
            reaction[i] = -current.residual[i];
        }
    }
    Ok(FrameSolution {
        coordinates: current.q,
        status,
        iterations,
        residual,
        reaction,
        spring_load: current.spring_load,
        model: current.model,
    })
}

#[cfg(test)]
#[path = "solver_tests.rs"]
mod tests;
