//! Blankevoort 1991 ligaments: a one-dimensional spring between a femoral and a tibial
//! attachment point, with the force-strain law of Blankevoort and Huiskes (1991) as implemented
//! by OpenSim's `Blankevoort1991Ligament` (Smith et al. 2016).
//!
//! With slack length `L0`, strain `eps = (L - L0) / L0`, stiffness `k` (N per unit strain) and
//! transition strain `eps_t`, the spring force is
//!
//! ```text
//! F_s = 0                          eps <= 0        (slack)
//! F_s = 0.5 k eps^2 / eps_t        0 < eps < eps_t (toe region)
//! F_s = k (eps - eps_t / 2)        eps >= eps_t    (linear region)
//! ```
//!
//! and the energy, OpenSim's `computePotentialEnergy`, is `k L0 eps^3 / (6 eps_t)` in the toe
//! region and `k L0 eps_t^2 / 6 + k L0 eps (eps - eps_t) / 2` beyond it (N*mm).
//!
//! The optional damping is OpenSim's: with the damping coefficient `c` (N*s per unit strain) and
//! the strain rate `deps/dt = (dL/dt) / L0`, the damping force is
//! `F_d = c (deps/dt) step(eps)` when `eps > 0` and `deps/dt > 0`, else 0, where `step` is
//! Simbody's `Function::Step(0, 1, 0, 0.01)`, the quintic `s^3 (10 - 15 s + 6 s^2)` of
//! `s = eps / 0.01` clamped to [0, 1]. The total force `max(F_s + F_d, 0)` acts in tension only.
//! Equality with OpenSim 4.6 is tested against vectors written by
//! `reference/blankevoort_opensim.py`.
//!
//! The quasi-static solver uses the spring force only (a frame has no velocity);
//! [`Ligament::total_force`] adds the damping for a pose moving with given coordinate rates.

use arthro_geometry::JointCoordinates;
use nalgebra::{Matrix6, Vector3, Vector6};

use crate::error::ScenarioError;
use crate::kinematics::femoral_point;
use crate::solver::{ContactState, JointForceModel, ModelResponse};

/// Strain at which OpenSim's damping phase-in step reaches one (Simbody `Function::Step`).
pub const DAMPING_STEP_STRAIN: f64 = 0.01;

/// The Blankevoort 1991 force-strain law (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BlankevoortLaw {
    stiffness: f64,
    transition_strain: f64,
    damping: f64,
}

impl BlankevoortLaw {
    /// A law of stiffness `stiffness` (N per unit strain, OpenSim's `linear_stiffness`) and
    /// transition strain `transition_strain` (dimensionless, OpenSim's default 0.06), without
    /// damping. Both must be finite and positive.
    pub fn new(stiffness: f64, transition_strain: f64) -> Result<Self, ScenarioError> {
        if !(stiffness.is_finite() && stiffness >= 0.0) {
            return Err(ScenarioError::InvalidParameter {
                name: "ligament stiffness",
                value: stiffness,
                reason: "must be finite and non-negative (N per unit strain)",
            });
        }
        if !(transition_strain.is_finite() && transition_strain > 0.0) {
            return Err(ScenarioError::InvalidParameter {
                name: "ligament transition strain",
                value: transition_strain,
                reason: "must be finite and positive",
            });
        }
        Ok(Self {
            stiffness,
            transition_strain,
            damping: 0.0,
        })
    }

    /// The same law with damping coefficient `damping` (N*s per unit strain, OpenSim's
    /// `damping_coefficient`, default 0.003 there); finite and non-negative.
    pub fn with_damping(mut self, damping: f64) -> Result<Self, ScenarioError> {
        if !(damping.is_finite() && damping >= 0.0) {
            return Err(ScenarioError::InvalidParameter {
                name: "ligament damping coefficient",
                value: damping,
                reason: "must be finite and non-negative (N*s per unit strain)",
            });
        }
        self.damping = damping;
        Ok(self)
    }

    /// Stiffness `k` (N per unit strain).
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// Transition strain `eps_t`.
    pub fn transition_strain(&self) -> f64 {
        self.transition_strain
    }

    /// Damping coefficient `c` (N*s per unit strain).
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// Spring force (N) at strain `eps`.
    pub fn spring_force(&self, strain: f64) -> f64 {
        let (k, et) = (self.stiffness, self.transition_strain);
        if strain <= 0.0 {
            0.0
        } else if strain < et {
            0.5 * k * strain * strain / et
        } else {
            k * (strain - 0.5 * et)
        }
    }

    /// Derivative of the spring force with respect to strain, `dF_s/deps` (N per unit strain):
    /// `0`, `k eps / eps_t`, `k` in the three regions (continuous).
    pub fn spring_force_derivative(&self, strain: f64) -> f64 {
        let (k, et) = (self.stiffness, self.transition_strain);
        if strain <= 0.0 {
            0.0
        } else if strain < et {
            k * strain / et
        } else {
            k
        }
    }

    /// Damping force (N) at strain `eps` and strain rate `deps/dt` (1/s), OpenSim's law.
    pub fn damping_force(&self, strain: f64, strain_rate: f64) -> f64 {
        if strain > 0.0 && strain_rate > 0.0 {
            self.damping * strain_rate * smooth_step(strain / DAMPING_STEP_STRAIN)
        } else {
            0.0
        }
    }

    /// Total force (N), `max(F_s + F_d, 0)`.
    pub fn total_force(&self, strain: f64, strain_rate: f64) -> f64 {
        (self.spring_force(strain) + self.damping_force(strain, strain_rate)).max(0.0)
    }

    /// Strain energy (N*mm) at strain `eps` for slack length `slack_length` (mm).
    pub fn energy(&self, strain: f64, slack_length: f64) -> f64 {
        let (k, et, l0) = (self.stiffness, self.transition_strain, slack_length);
        if strain <= 0.0 {
            0.0
        } else if strain < et {
            k * l0 * strain.powi(3) / (6.0 * et)
        } else {
            k * l0 * et * et / 6.0 + 0.5 * k * l0 * strain * (strain - et)
        }
    }

    /// The strain at which the spring force equals `force` (N); 0 for `force <= 0`
    /// (OpenSim's `calcInverseForceStrainCurve`).
    pub fn strain_at_force(&self, force: f64) -> f64 {
        let (k, et) = (self.stiffness, self.transition_strain);
        if force <= 0.0 || k == 0.0 {
            0.0
        } else if force < 0.5 * k * et {
            (2.0 * et * force / k).sqrt()
        } else {
            force / k + 0.5 * et
        }
    }
}

/// Simbody's `Function::Step` from 0 to 1 over `s` in [0, 1]: `s^3 (10 - 15 s + 6 s^2)`.
fn smooth_step(s: f64) -> f64 {
    if s <= 0.0 {
        0.0
    } else if s >= 1.0 {
        1.0
    } else {
        s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    }
}

/// A straight-line Blankevoort ligament from a femoral to a tibial attachment point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ligament {
    law: BlankevoortLaw,
    slack_length: f64,
    femoral_point: Vector3<f64>,
    tibial_point: Vector3<f64>,
}

/// A ligament's state at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LigamentState {
    /// Length between the attachments, mm.
    pub length: f64,
    /// Strain `(L - L0) / L0`.
    pub strain: f64,
    /// Spring force, N (tension positive).
    pub force: f64,
}

/// Shortest ligament length (mm) at which the line of action is still defined.
const MIN_LENGTH_MM: f64 = 1e-9;

impl Ligament {
    /// A ligament with the given slack length (mm, positive), attachment points in the femoral
    /// frame (`femoral_point`, mm) and the tibial frame (`tibial_point`, mm).
    pub fn with_slack_length(
        law: BlankevoortLaw,
        femoral_point: Vector3<f64>,
        tibial_point: Vector3<f64>,
        slack_length: f64,
    ) -> Result<Self, ScenarioError> {
        if !(slack_length.is_finite() && slack_length > 0.0) {
            return Err(ScenarioError::InvalidParameter {
                name: "ligament slack length",
                value: slack_length,
                reason: "must be finite and positive (mm)",
            });
        }
        Ok(Self {
            law,
            slack_length,
            femoral_point,
            tibial_point,
        })
    }

    /// A ligament whose strain is `reference_strain` at the pose `reference` (OpenSim's
    /// `setSlackLengthFromReferenceStrain`: `L0 = L_ref / (1 + eps_ref)`).
    pub fn with_reference_strain(
        law: BlankevoortLaw,
        femoral_point: Vector3<f64>,
        tibial_point: Vector3<f64>,
        reference_strain: f64,
        reference: &JointCoordinates,
    ) -> Result<Self, ScenarioError> {
        if !(reference_strain.is_finite() && reference_strain > -1.0) {
            return Err(ScenarioError::InvalidParameter {
                name: "ligament reference strain",
                value: reference_strain,
                reason: "must be finite and greater than -1",
            });
        }
        let x = femoral_point_position(reference, &femoral_point);
        let length = (x - tibial_point).norm();
        Self::with_slack_length(
            law,
            femoral_point,
            tibial_point,
            length / (1.0 + reference_strain),
        )
    }

    /// The force-strain law.
    pub fn law(&self) -> &BlankevoortLaw {
        &self.law
    }

    /// Slack length `L0`, mm.
    pub fn slack_length(&self) -> f64 {
        self.slack_length
    }

    /// Femoral attachment in the femoral frame, mm.
    pub fn femoral_point(&self) -> Vector3<f64> {
        self.femoral_point
    }

    /// Tibial attachment in the tibial frame, mm.
    pub fn tibial_point(&self) -> Vector3<f64> {
        self.tibial_point
    }

    /// Length (mm), strain and spring force (N) at the joint coordinates `q`.
    pub fn state(&self, q: &JointCoordinates) -> LigamentState {
        let x = femoral_point_position(q, &self.femoral_point);
        let length = (x - self.tibial_point).norm();
        let strain = length / self.slack_length - 1.0;
        LigamentState {
            length,
            strain,
            force: self.law.spring_force(strain),
        }
    }

    /// Lengthening speed (mm/s) at `q` moving with `q_dot` (rad/s and mm/s, `Dof::ALL`
    /// order): `dL/dt = sum_i (u . dX/dq_i) q_dot_i`.
    pub fn lengthening_speed(&self, q: &JointCoordinates, q_dot: &[f64; 6]) -> f64 {
        let k = femoral_point(q, &self.femoral_point);
        let d = k.x - self.tibial_point;
        let length = d.norm();
        if length < MIN_LENGTH_MM {
            return 0.0;
        }
        let u = d / length;
        (0..6).map(|i| u.dot(&k.g[i]) * q_dot[i]).sum()
    }

    /// Total force (N), spring plus OpenSim's damping, at `q` moving with `q_dot` (see
    /// [`BlankevoortLaw::total_force`]); strain rate `(dL/dt) / L0`.
    pub fn total_force(&self, q: &JointCoordinates, q_dot: &[f64; 6]) -> f64 {
        let strain = self.state(q).strain;
        let rate = self.lengthening_speed(q, q_dot) / self.slack_length;
        self.law.total_force(strain, rate)
    }

    /// Strain energy at `q`, N*mm.
    pub fn energy(&self, q: &JointCoordinates) -> f64 {
        self.law.energy(self.state(q).strain, self.slack_length)
    }

    /// The generalized force of the ligament's tension on the six joint coordinates (N for
    /// translations, N*mm per radian for rotations, `Dof::ALL` order) and its derivative
    /// `dQ_i/dq_j`.
    ///
    /// The tension `T` pulls the femoral attachment `X(q)` toward the tibial one `Y`; by virtual
    /// work `Q_i = -T u . dX/dq_i = -T dL/dq_i`, with `u = (X - Y)/L`. Differentiating,
    /// `dQ_i/dq_j = -T'(L) L_i L_j - T L_ij` with `L_i = u . X_i` and
    /// `L_ij = (X_i . X_j - L_i L_j)/L + u . X_ij` (`X_i`, `X_ij` from the exact point
    /// kinematics, `T' = (dF_s/deps) / L0`). A ligament shorter than 1e-9 mm has no line of
    /// action and returns zeros.
    pub fn generalized_force(&self, q: &JointCoordinates) -> (Vector6<f64>, Matrix6<f64>) {
        let k = femoral_point(q, &self.femoral_point);
        let d = k.x - self.tibial_point;
        let length = d.norm();
        if length < MIN_LENGTH_MM {
            return (Vector6::zeros(), Matrix6::zeros());
        }
        let u = d / length;
        let strain = length / self.slack_length - 1.0;
        let t = self.law.spring_force(strain);
        let dt = self.law.spring_force_derivative(strain) / self.slack_length;
        let mut grad = Vector6::zeros();
        for i in 0..6 {
            grad[i] = u.dot(&k.g[i]);
        }
        let force = -grad * t;
        let mut deriv = Matrix6::zeros();
        if t > 0.0 || dt > 0.0 {
            for i in 0..6 {
                for j in 0..6 {
                    let lij =
                        (k.g[i].dot(&k.g[j]) - grad[i] * grad[j]) / length + u.dot(&k.h[i][j]);
                    deriv[(i, j)] = -dt * grad[i] * grad[j] - t * lij;
                }
            }
        }
        (force, deriv)
    }
}

fn femoral_point_position(q: &JointCoordinates, x_f: &Vector3<f64>) -> Vector3<f64> {
    (q.to_pose() * nalgebra::Point3::from(*x_f)).coords
}

/// A ligament alone as a joint model (its tension's generalized force, the exact derivative
/// and its energy; no contact).
impl JointForceModel for Ligament {
    fn evaluate(&mut self, q: &JointCoordinates) -> Result<ModelResponse, ScenarioError> {
        let (generalized_force, derivative) = self.generalized_force(q);
        Ok(ModelResponse {
            generalized_force,
            derivative,
            energy: Some(self.energy(q)),
            contact: ContactState::NotApplicable,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One row of `reference/blankevoort_opensim.csv` (OpenSim 4.6 output).
    struct Row {
        k: f64,
        et: f64,
        c: f64,
        l0: f64,
        length: f64,
        speed: f64,
        strain: f64,
        spring: f64,
        damping: f64,
        total: f64,
        energy: f64,
    }

    fn reference_rows() -> Vec<Row> {
        let text = include_str!("../reference/blankevoort_opensim.csv");
        text.lines()
            .skip(1)
            .map(|line| {
                let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
                Row {
                    k: v[0],
                    et: v[1],
                    c: v[2],
                    l0: v[3],
                    length: v[4],
                    speed: v[5],
                    strain: v[6],
                    spring: v[8],
                    damping: v[9],
                    total: v[10],
                    energy: v[11],
                }
            })
            .collect()
    }

    #[test]
    fn law_matches_opensim_blankevoort1991ligament() {
        let rows = reference_rows();
        assert_eq!(rows.len(), 144);
        for r in rows {
            let law = BlankevoortLaw::new(r.k, r.et)
                .unwrap()
                .with_damping(r.c)
                .unwrap();
            let strain = r.length / r.l0 - 1.0;
            let rate = r.speed / r.l0;
            // Same double-precision formulas; OpenSim's strain passes through its own length
            // computation, so allow relative rounding of 1e-12 of the largest force (~500 N).
            let tol = 1e-12 * r.k;
            assert!((strain - r.strain).abs() < 1e-14);
            assert!((law.spring_force(strain) - r.spring).abs() < tol, "spring");
            assert!(
                (law.damping_force(strain, rate) - r.damping).abs() < tol,
                "damping"
            );
            assert!(
                (law.total_force(strain, rate) - r.total).abs() < tol,
                "total"
            );
            assert!(
                (law.energy(strain, r.l0) - r.energy).abs() < tol * r.l0,
                "energy"
            );
        }
    }

    #[test]
    fn law_is_continuous_and_its_derivative_matches_differences() {
        let law = BlankevoortLaw::new(2000.0, 0.06).unwrap();
        // Continuity at the transition: 0.5 k et from both sides (closed form: 60 N).
        let et = 0.06;
        assert!((law.spring_force(et - 1e-12) - 60.0).abs() < 1e-8);
        assert!((law.spring_force(et) - 60.0).abs() < 1e-12);
        for &e in &[-0.01, 0.001, 0.03, 0.059, 0.061, 0.1] {
            let h = 1e-7;
            let fd = (law.spring_force(e + h) - law.spring_force(e - h)) / (2.0 * h);
            // Piecewise quadratic/linear: central differences exact up to rounding
            // (~1e-16 * 200 N / 1e-7 = 2e-7), away from the kinks at 0 and et.
            assert!(
                (fd - law.spring_force_derivative(e)).abs() < 1e-5,
                "eps = {e}"
            );
            let fe = (law.energy(e + h, 30.0) - law.energy(e - h, 30.0)) / (2.0 * h);
            // dE/deps = L0 F_s (energy is the integral of F dL = F L0 deps).
            assert!((fe - 30.0 * law.spring_force(e)).abs() < 1e-3, "eps = {e}");
        }
        assert!((law.strain_at_force(law.spring_force(0.02)) - 0.02).abs() < 1e-14);
        assert!((law.strain_at_force(law.spring_force(0.09)) - 0.09).abs() < 1e-14);
    }

    fn sample_ligament() -> (Ligament, JointCoordinates) {
        let law = BlankevoortLaw::new(3000.0, 0.06).unwrap();
        let reference = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, 20.0);
        let lig = Ligament::with_reference_strain(
            law,
            Vector3::new(-35.0, 5.0, 10.0),
            Vector3::new(-38.0, 0.0, -25.0),
            0.02,
            &reference,
        )
        .unwrap();
        (lig, reference)
    }

    #[test]
    fn reference_strain_sets_the_slack_length() {
        let (lig, reference) = sample_ligament();
        let s = lig.state(&reference);
        // Defined exactly: L0 = L_ref / 1.02; rounding only.
        assert!((s.strain - 0.02).abs() < 1e-14);
        assert!((s.force - 0.5 * 3000.0 * 0.02 * 0.02 / 0.06).abs() < 1e-10);
    }

    #[test]
    fn generalized_force_is_minus_the_energy_gradient_and_its_derivative_matches_differences() {
        let (lig, _) = sample_ligament();
        // Poses in the toe and the linear region.
        for q in [
            JointCoordinates::from_degrees_mm(20.0, 2.0, -5.0, 1.0, -2.0, 21.0),
            JointCoordinates::from_degrees_mm(60.0, -3.0, 8.0, -1.0, 3.0, 23.0),
        ] {
            let (f, d) = lig.generalized_force(&q);
            assert!(lig.state(&q).strain > 0.0);
            let h = 1e-6;
            for j in 0..6 {
                let mut qp = q.to_array();
                let mut qm = q.to_array();
                qp[j] += h;
                qm[j] -= h;
                let (qp, qm) = (
                    JointCoordinates::from_array(qp),
                    JointCoordinates::from_array(qm),
                );
                // Q_j = -dE/dq_j. Central differences: truncation ~h^2 E''' and rounding
                // ~1e-16 E / h with E ~ 1e3 N*mm: both below 1e-6 N (or N*mm).
                let de = (lig.energy(&qp) - lig.energy(&qm)) / (2.0 * h);
                assert!((f[j] + de).abs() < 1e-5 * (1.0 + f[j].abs()), "Q_{j}");
                let (fp, _) = lig.generalized_force(&qp);
                let (fm, _) = lig.generalized_force(&qm);
                for i in 0..6 {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    // Entries up to ~1e5 N*mm/rad; rounding 1e-16 * 1e4 / 1e-6 = 1e-6.
                    assert!(
                        (fd - d[(i, j)]).abs() < 1e-5 * (1.0 + d[(i, j)].abs()),
                        "dQ_{i}/dq_{j}: fd {fd} analytic {}",
                        d[(i, j)]
                    );
                }
            }
        }
    }

    #[test]
    fn lengthening_speed_matches_the_length_change_and_damping_adds_force() {
        let (lig, _) = sample_ligament();
        let lig = Ligament::with_slack_length(
            lig.law().with_damping(0.5).unwrap(),
            lig.femoral_point(),
            lig.tibial_point(),
            lig.slack_length(),
        )
        .unwrap();
        let q = JointCoordinates::from_degrees_mm(20.0, 2.0, -5.0, 1.0, -2.0, 21.0);
        let q_dot = [0.5, -0.1, 0.2, 3.0, -4.0, 10.0];
        let dt = 1e-6;
        let mut qp = q.to_array();
        let mut qm = q.to_array();
        for i in 0..6 {
            qp[i] += q_dot[i] * dt;
            qm[i] -= q_dot[i] * dt;
        }
        let fd = (lig.state(&JointCoordinates::from_array(qp)).length
            - lig.state(&JointCoordinates::from_array(qm)).length)
            / (2.0 * dt);
        // Central difference in time: truncation ~dt^2, round-off 1e-16 * 50 mm / 1e-6 = 5e-9.
        let speed = lig.lengthening_speed(&q, &q_dot);
        assert!((fd - speed).abs() < 1e-6, "{fd} vs {speed}");
        let s = lig.state(&q);
        let expect = lig.law().total_force(s.strain, speed / lig.slack_length());
        assert_eq!(lig.total_force(&q, &q_dot), expect);
        if speed > 0.0 {
            assert!(lig.total_force(&q, &q_dot) > s.force);
        } else {
            assert_eq!(lig.total_force(&q, &q_dot), s.force);
        }
    }

    #[test]
    fn slack_ligament_exerts_nothing() {
        let (lig, _) = sample_ligament();
        let q = JointCoordinates::from_degrees_mm(0.0, 0.0, 0.0, 0.0, 0.0, 10.0);
        assert!(lig.state(&q).strain < 0.0);
        let (f, d) = lig.generalized_force(&q);
        assert_eq!(f, Vector6::zeros());
        assert_eq!(d, Matrix6::zeros());
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(BlankevoortLaw::new(-1.0, 0.06).is_err());
        assert!(BlankevoortLaw::new(1.0, 0.0).is_err());
        assert!(
            BlankevoortLaw::new(1.0, 0.06)
                .unwrap()
                .with_damping(-1.0)
                .is_err()
        );
        let law = BlankevoortLaw::new(1.0, 0.06).unwrap();
        assert!(Ligament::with_slack_length(law, Vector3::zeros(), Vector3::x(), 0.0).is_err());
    }
}
