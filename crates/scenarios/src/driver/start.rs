//! The one start strategy of a frame: time extrapolation, the last solution, then seated in
//! SI (module documentation of the driver).

use arthro_geometry::{Dof, JointCoordinates};

use crate::control::Scenario;
use crate::error::ScenarioError;
use crate::solver::{FrameSolution, SolverOptions, solve_frame};

/// The starts to try for frame `k`, best first: the linear extrapolation of the last two
/// converged frames when they are frames `k - 2` and `k - 1` (an error of second order in the
/// time step on a smooth trial, where the last solution alone is first order), then the last
/// converged solution; `first` (the driver's start) before any frame has converged.
pub(super) fn starts(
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
    // A start deeper than twice the window (a trial's kinematics on a component they were not
    // measured on) stays too deep for the contact pass after the first lift, so the lift doubles
    // until the femur starts clear of the insert.
    let lifted = |mm: f64| {
        let mut q = *start;
        q.si += mm;
        q
    };
    let mut spent = 0;
    for from in [
        *start,
        lifted(SEAT_LIFT_MM),
        lifted(2.0 * SEAT_LIFT_MM),
        lifted(4.0 * SEAT_LIFT_MM),
    ] {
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
/// from that start and from 3, 6 and 12 mm above it), then the full frame from there: the driver's start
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
    let mut sol = match solve_frame(model, scenario, &first, options) {
        Ok(sol) => sol,
        // A first start the model cannot evaluate (say the femur deeper in the insert than the
        // contact search window) is seated like one that does not converge; if it cannot be
        // seated, the frame fails with the model's reason.
        Err(e) => {
            let (seat, its) = seated(model, scenario, &first, options);
            let Some(seat) = seat else { return Err(e) };
            let mut retry = solve_frame(model, scenario, &seat, options)?;
            retry.iterations += its;
            return Ok(retry);
        }
    };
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
