//! The generalized forces of a solved COMAK frame by force group, on every model coordinate,
//! beside the generalized force that inertia, gravity and the external loads require: the
//! balance of a frame, as a user (or an independent check) reads it.
//!
//! Computed here from the frame's pose, speeds and accelerations, activations and reserve
//! controls alone, not from the solver's residual code ([`super::eval`]), so that the sum of
//! the groups minus the requirement, on the primary and secondary coordinates, re-checks the
//! solver's residual.

use crate::contact::ArticularContactCache;

use super::{ComakProblem, FrameSolution};
use crate::error::{MusculoError, Result};
use crate::inverse_dynamics::generalized_forces;
use crate::kinematics::Kinematics;
use crate::muscle_curves::RigidTendonFiber;
use crate::path::{OpenSimWrapping, length_and_moment_arms};

/// One frame's generalized forces by force group, per model coordinate (in the model's
/// coordinate order), N for translational coordinates and N m for rotational ones.
///
/// On a primary or secondary coordinate of a converged frame the groups add up to the
/// requirement: `muscles + ligaments + contact + springs + reserves + damping =
/// inverse_dynamics` within the solver's force tolerance ([`GeneralizedForces::residual`]). On
/// the other coordinates (prescribed, or outside the problem) nothing balances them and the
/// difference is the force the problem leaves to the prescribed motion.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralizedForces {
    /// Time, s.
    pub time: f64,
    /// Muscles: `sum_m F_m r_mc` (moment arms `-dL/dq` of each muscle's path), `F_m = a_m F_max`
    /// or, with physiological muscles, the tendon force `F_max (a f_L + f_PE) cos(alpha)`.
    pub muscles: Vec<f64>,
    /// `Blankevoort1991Ligament`s: tension (with its damping at the path's lengthening speed)
    /// times moment arm.
    pub ligaments: Vec<f64>,
    /// Cartilage contact (`Smith2018ArticularContactForce`), both bodies of each pair.
    pub contact: Vec<f64>,
    /// Springs and other passive generalized forces (`SpringGeneralizedForce`:
    /// `-k (q - q0) - c q'`).
    pub springs: Vec<f64>,
    /// Reserves and the other coordinate actuators: `u F_opt` on their coordinate.
    pub reserves: Vec<f64>,
    /// COMAK's damping on the secondary coordinates: `-comak_damping q'` (`q'` the frame's
    /// secondary speed `(q - q_prev) / dt`); zero elsewhere.
    pub damping: Vec<f64>,
    /// What inertia, gravity and the external loads require: `M q'' + C - G - J^T F_ext` at the
    /// frame's accelerations (zero on the secondary coordinates).
    pub inverse_dynamics: Vec<f64>,
}

impl GeneralizedForces {
    /// Per coordinate, the sum of the force groups minus the requirement (N or N m): the
    /// equation of motion's residual.
    pub fn residual(&self) -> Vec<f64> {
        (0..self.muscles.len())
            .map(|c| {
                self.muscles[c]
                    + self.ligaments[c]
                    + self.contact[c]
                    + self.springs[c]
                    + self.reserves[c]
                    + self.damping[c]
                    - self.inverse_dynamics[c]
            })
            .collect()
    }
}

impl ComakProblem<'_> {
    /// The generalized forces of `sol` (a frame of this problem, or any pose, speeds,
    /// accelerations, activations and reserve controls of its shape) by force group, on every
    /// model coordinate.
    ///
    /// # Errors
    /// [`MusculoError::InvalidInput`] when the vectors of `sol` do not match the problem's
    /// coordinates, muscles or reserves; kinematics and contact evaluation errors.
    pub fn generalized_forces(&self, sol: &FrameSolution) -> Result<GeneralizedForces> {
        let ev = &self.ev;
        let model = ev.model;
        let nc = model.coordinates.len();
        if sol.q.len() != nc
            || sol.qd.len() != nc
            || sol.qdd.len() != nc
            || sol.activations.len() != ev.muscles.len()
            || sol.reserve_controls.len() != ev.reserves.len()
        {
            return Err(MusculoError::InvalidInput(format!(
                "t {:.3} s: a frame of {} coordinates, {} activations and {} reserve controls \
                 does not fit a problem of {nc}, {} and {}",
                sol.time,
                sol.q.len(),
                sol.activations.len(),
                sol.reserve_controls.len(),
                ev.muscles.len(),
                ev.reserves.len()
            )));
        }
        let kin = Kinematics::new(model, &sol.q)?;
        let loads = ev.loads.map_or_else(Vec::new, |l| l.at(sol.time, &kin));
        let inverse_dynamics = generalized_forces(&kin, &sol.qd, &sol.qdd, &loads);
        // A path's length, moment arms about every coordinate that can change it, and its
        // lengthening speed.
        let path = |p: usize| {
            let coords = &ev.path_coords[p];
            let (eval, arms) =
                length_and_moment_arms(&kin, &model.paths[p], coords, &OpenSimWrapping);
            let speed: f64 = -arms
                .iter()
                .zip(coords)
                .map(|(a, &c)| a * sol.qd[c])
                .sum::<f64>();
            (eval.length, arms, speed)
        };
        let mut muscles = vec![0.0; nc];
        for (k, &m) in ev.muscles.iter().enumerate() {
            let p = model.muscles[m].path;
            let (length, arms, _) = path(p);
            let force = if ev.physiological_muscles {
                RigidTendonFiber::new(&model.muscles[m], length)
                    .tendon_force(ev.muscle_force[k], sol.activations[k])
            } else {
                sol.activations[k] * ev.muscle_force[k]
            };
            for (a, &c) in arms.iter().zip(&ev.path_coords[p]) {
                muscles[c] += force * a;
            }
        }
        let mut ligaments = vec![0.0; nc];
        for lig in &ev.ligaments {
            let (length, arms, speed) = path(lig.path);
            let tension = lig.law.total_force(
                (length - lig.slack_length) / lig.slack_length,
                speed / lig.slack_length,
            );
            for (a, &c) in arms.iter().zip(&ev.path_coords[lig.path]) {
                ligaments[c] += tension * a;
            }
        }
        let mut contact = vec![0.0; nc];
        for pair in &ev.contacts {
            let mut cache: ArticularContactCache = pair.new_cache();
            let f = pair.evaluate(&kin, &mut cache)?;
            for (c, v) in f.generalized_forces.iter().enumerate() {
                contact[c] += v;
            }
        }
        let mut springs = vec![0.0; nc];
        for sp in &model.springs {
            let c = sp.coordinate;
            springs[c] += -sp.stiffness * (sol.q[c] - sp.rest_length) - sp.viscosity * sol.qd[c];
        }
        let mut reserves = vec![0.0; nc];
        for (r, &u) in ev.reserves.iter().zip(&sol.reserve_controls) {
            reserves[r.coordinate] += u * r.optimal_force;
        }
        let mut damping = vec![0.0; nc];
        for (k, &c) in ev.secondary.iter().enumerate() {
            damping[c] = -ev.damping[k] * sol.qd[c];
        }
        Ok(GeneralizedForces {
            time: sol.time,
            muscles,
            ligaments,
            contact,
            springs,
            reserves,
            damping,
            inverse_dynamics,
        })
    }
}
