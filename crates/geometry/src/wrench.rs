//! A force and a moment about a reference point, in one frame: the loads of the femur on the
//! tibial component, the contact's resultant, a measured load.
//!
//! A [`Wrench`] holds its force `F` (N) and its moment `M` (N*mm) about the origin of the frame
//! its components are written in; which frame and which origin is the caller's (in arthro:
//! the right-knee tibial implant frame and its origin, `docs/conventions.md`). The operations
//! are the rigid-body rules:
//!
//! - another reference point `c` of the same frame: `M_c = M - c x F` ([`Wrench::about`]);
//! - another frame with axes `R` (columns: the new axes in the current frame) and origin `o`:
//!   `F' = R^T F`, `M' = R^T (M - o x F)` ([`Wrench::in_frame`], inverse
//!   [`Wrench::from_frame`]); a rotation alone about the common origin ([`Wrench::rotated`]);
//! - the generalized force on the Grood-Suntay coordinates by virtual work,
//!   `Q_i = F . (v_i - omega_i x p) + M . omega_i` with the twist columns of
//!   [`JointJacobian`] ([`Wrench::generalized_force`]), and its derivative with respect to the
//!   coordinates, the wrench held fixed, from a [`JacobianDerivative`] computed once per pose
//!   ([`Wrench::generalized_force_derivative`]);
//! - the centre of pressure on a plane ([`Wrench::centre_of_pressure`]).
//!
//! ```
//! use arthro_geometry::{JointCoordinates, Wrench};
//! use nalgebra::Vector3;
//!
//! // 1000 N of compression acting 5 mm anterior, 20 mm medial (x < 0) of the tibial origin.
//! let w = Wrench::force_at_point(Vector3::new(0.0, 0.0, -1000.0), Vector3::new(-20.0, 5.0, 0.0));
//! let cop = w.centre_of_pressure(&Vector3::zeros(), &Vector3::z()).unwrap();
//! assert!((cop - Vector3::new(-20.0, 5.0, 0.0)).norm() < 1e-12);
//! // About the point of application the moment vanishes.
//! assert!(w.about(&cop).moment.norm() < 1e-9);
//! // At 30 deg flexion, the generalized SI force of a pure axial load is F_z (e3 = z).
//! let q = JointCoordinates::from_degrees_mm(30.0, 0.0, 0.0, 0.0, 0.0, 25.0);
//! let g = w.generalized_force(&q.jacobian());
//! assert!((g[5] + 1000.0).abs() < 1e-9);
//! ```

use nalgebra::{Matrix6, Rotation3, Vector3, Vector6};

use crate::error::GeometryError;
use crate::joint::{JointCoordinates, JointJacobian};

/// A force (N) and its moment (N*mm) about the origin of the frame its components are written
/// in (in arthro: the tibial frame and the tibial origin, exerted by the femur on the tibial
/// component unless said otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// Force, N.
    pub force: Vector3<f64>,
    /// Moment about the frame's origin, N*mm.
    pub moment: Vector3<f64>,
}

impl Wrench {
    /// A wrench from its force (N) and its moment about the origin (N*mm).
    pub fn new(force: Vector3<f64>, moment: Vector3<f64>) -> Self {
        Self { force, moment }
    }

    /// A wrench from a force in N and a moment in N*m (the units of published loads).
    pub fn from_newton_and_newton_metres(force_n: [f64; 3], moment_nm: [f64; 3]) -> Self {
        Self {
            force: Vector3::from(force_n),
            moment: Vector3::from(moment_nm) * 1000.0,
        }
    }

    /// The force in N and the moment in N*m (the units of published loads and of the
    /// canonical trial channels `force_*_N`, `moment_*_Nm`), in x, y, z order: the inverse of
    /// [`Wrench::from_newton_and_newton_metres`] (the moment, N*mm, divided by 1000).
    pub fn to_newton_and_newton_metres(&self) -> ([f64; 3], [f64; 3]) {
        (self.force.into(), (self.moment / 1000.0).into())
    }

    /// A force `force` (N) acting at `point` (mm), moved to the origin: moment
    /// `point x force` (N*mm). This is how Fregly et al. (2008) apply the axial force at a
    /// centre of pressure.
    pub fn force_at_point(force: Vector3<f64>, point: Vector3<f64>) -> Self {
        Self {
            force,
            moment: point.cross(&force),
        }
    }

    /// An axial force `axial_force` (N, positive in compression: the femur pushes down with
    /// `F_z = -axial_force`) shared between the medial and the lateral compartment, the
    /// fraction `medial_fraction` (0..=1) acting at `medial_point` and the rest at
    /// `lateral_point` (mm), moved to the origin. Fregly et al. (2008), analysis 4, use 50-50
    /// and 70-30 splits.
    ///
    /// # Errors
    /// [`GeometryError::InvalidParameter`] when `medial_fraction` is outside [0, 1] or
    /// `axial_force` is not finite.
    pub fn axial_split(
        axial_force: f64,
        medial_fraction: f64,
        medial_point: Vector3<f64>,
        lateral_point: Vector3<f64>,
    ) -> Result<Self, GeometryError> {
        if !(medial_fraction.is_finite() && (0.0..=1.0).contains(&medial_fraction)) {
            return Err(GeometryError::InvalidParameter {
                name: "medial_fraction",
                reason: format!("must lie in [0, 1], got {medial_fraction}"),
            });
        }
        if !axial_force.is_finite() {
            return Err(GeometryError::InvalidParameter {
                name: "axial_force",
                reason: format!("must be finite, got {axial_force}"),
            });
        }
        let down = |f: f64| Vector3::new(0.0, 0.0, -f);
        let m = Self::force_at_point(down(axial_force * medial_fraction), medial_point);
        let l = Self::force_at_point(down(axial_force * (1.0 - medial_fraction)), lateral_point);
        Ok(Self::new(m.force + l.force, m.moment + l.moment))
    }

    /// Whether force and moment are both exactly zero.
    pub fn is_zero(&self) -> bool {
        self.force == Vector3::zeros() && self.moment == Vector3::zeros()
    }

    /// The same wrench with its moment about `point` (same frame, mm): `M - point x F`.
    pub fn about(&self, point: &Vector3<f64>) -> Self {
        Self {
            force: self.force,
            moment: self.moment - point.cross(&self.force),
        }
    }

    /// The same wrench in a frame rotated about the common origin: both vectors multiplied by
    /// `rotation`, the map from the current frame's components to the new frame's.
    pub fn rotated(&self, rotation: &Rotation3<f64>) -> Self {
        Self {
            force: rotation * self.force,
            moment: rotation * self.moment,
        }
    }

    /// The same wrench in the frame whose axes are the columns of `axes` and whose origin is
    /// `origin` (mm), both given in the current frame: `F' = R^T F`, `M' = R^T (M - o x F)`
    /// (the moment about the new origin, in the new axes).
    pub fn in_frame(&self, axes: &Rotation3<f64>, origin: &Vector3<f64>) -> Self {
        let rt = axes.inverse();
        Self {
            force: rt * self.force,
            moment: rt * (self.moment - origin.cross(&self.force)),
        }
    }

    /// The inverse of [`Wrench::in_frame`]: a wrench given in the frame (`axes`, `origin`)
    /// written in the current frame, `F = R F'`, `M = R M' + o x F`.
    pub fn from_frame(&self, axes: &Rotation3<f64>, origin: &Vector3<f64>) -> Self {
        let force = axes * self.force;
        Self {
            force,
            moment: axes * self.moment + origin.cross(&force),
        }
    }

    /// The centre of pressure on the plane through `point` with normal `normal` (any length):
    /// the point `p` of the plane about which the moment has no component in the plane,
    /// `p = c + n x M_c / (n . F)` with `M_c` the moment about `c`. For the transverse plane
    /// through the origin this is `(-M_y / F_z, M_x / F_z, 0)`.
    ///
    /// `None` when the force has no component along the normal (or a value is not finite).
    pub fn centre_of_pressure(
        &self,
        point: &Vector3<f64>,
        normal: &Vector3<f64>,
    ) -> Option<Vector3<f64>> {
        let n = normal.try_normalize(0.0)?;
        let fn_ = n.dot(&self.force);
        if fn_ == 0.0 || !fn_.is_finite() {
            return None;
        }
        let m = if *point == Vector3::zeros() {
            self.moment
        } else {
            self.about(point).moment
        };
        let offset = n.cross(&m) / fn_;
        let p = if *point == Vector3::zeros() {
            offset
        } else {
            point + offset
        };
        p.iter().all(|v| v.is_finite()).then_some(p)
    }

    /// The generalized force of this wrench, applied to the femur, on the six joint coordinates
    /// (N for translations, N*mm per radian for rotations, `Dof::ALL` order).
    ///
    /// By virtual work: the femur-fixed point at the tibial origin moves as
    /// `v_i + omega_i x (0 - p) = v_i - omega_i x p` per unit of `q_i` (the twist columns of
    /// [`JointJacobian`]), so `Q_i = F . (v_i - omega_i x p) + M . omega_i`.
    pub fn generalized_force(&self, jacobian: &JointJacobian) -> Vector6<f64> {
        let mut q = Vector6::zeros();
        for i in 0..6 {
            let w = jacobian.angular[i];
            let v = jacobian.linear[i] - w.cross(&jacobian.origin);
            q[i] = self.force.dot(&v) + self.moment.dot(&w);
        }
        q
    }

    /// The derivative of [`Wrench::generalized_force`] with respect to the joint coordinates,
    /// the wrench held fixed: `d(J_i(q)^T W)/dq_j` (N/mm, N/rad, N*mm/mm, N*mm/rad), from the
    /// Jacobians of `derivative` ([`JointCoordinates::jacobian_derivative`], computed once per
    /// pose and shared by every wrench applied there).
    pub fn generalized_force_derivative(&self, derivative: &JacobianDerivative) -> Matrix6<f64> {
        let mut d = Matrix6::zeros();
        for j in 0..6 {
            let gp = self.generalized_force(&derivative.plus[j]);
            let gm = self.generalized_force(&derivative.minus[j]);
            d.set_column(j, &((gp - gm) / (2.0 * JacobianDerivative::STEP)));
        }
        d
    }
}

/// The derivative of the pose Jacobian with respect to the joint coordinates, in the form the
/// generalized forces need: the Jacobians one step [`JacobianDerivative::STEP`] (mm or rad)
/// above and below the pose in each coordinate, for central differences.
///
/// The step's truncation error, ~1e-10 |W| |p|, and its round-off, ~1e-16 |W| |p| / 1e-5, are
/// both far below the contact stiffnesses the result is added to. Computing it costs twelve
/// Jacobians; do it once per pose ([`JointCoordinates::jacobian_derivative`]) and apply it to
/// every wrench ([`Wrench::generalized_force_derivative`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianDerivative {
    /// `plus[j]`: the Jacobian at `q + STEP e_j`.
    pub plus: [JointJacobian; 6],
    /// `minus[j]`: the Jacobian at `q - STEP e_j`.
    pub minus: [JointJacobian; 6],
}

impl JacobianDerivative {
    /// The central-difference step, mm or rad.
    pub const STEP: f64 = 1e-5;
}

impl JointCoordinates {
    /// The Jacobians around this pose for [`Wrench::generalized_force_derivative`].
    pub fn jacobian_derivative(&self) -> JacobianDerivative {
        let qa = self.to_array();
        let at = |j: usize, s: f64| {
            let mut q = qa;
            q[j] += s;
            JointCoordinates::from_array(q).jacobian()
        };
        JacobianDerivative {
            plus: std::array::from_fn(|j| at(j, JacobianDerivative::STEP)),
            minus: std::array::from_fn(|j| at(j, -JacobianDerivative::STEP)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Wrench {
        Wrench::from_newton_and_newton_metres([15.0, -30.0, -900.0], [3.0, -4.0, 2.0])
    }

    #[test]
    fn a_change_of_reference_point_keeps_the_power_of_every_rigid_motion() {
        // Closed form: for a rigid velocity field v(x) = v0 + w x x, the power F . v(c) + M_c . w
        // does not depend on the reference point c.
        let w = sample();
        let (v0, om) = (
            Vector3::new(0.3, -1.0, 2.0),
            Vector3::new(0.01, 0.02, -0.03),
        );
        let power = |c: &Vector3<f64>| {
            let wc = w.about(c);
            wc.force.dot(&(v0 + om.cross(c))) + wc.moment.dot(&om)
        };
        let p0 = power(&Vector3::zeros());
        for c in [
            Vector3::new(10.0, -5.0, 3.0),
            Vector3::new(-40.0, 2.0, 30.0),
        ] {
            assert!((power(&c) - p0).abs() < 1e-9 * p0.abs().max(1.0));
        }
    }

    #[test]
    fn in_frame_and_from_frame_are_inverse_and_match_the_rigid_body_rule() {
        let w = sample();
        let r = Rotation3::from_euler_angles(0.1, -0.2, 0.3);
        let o = Vector3::new(4.0, -2.0, 7.0);
        let l = w.in_frame(&r, &o);
        // F' = R^T F; the moment about o, in the new axes.
        assert!((r * l.force - w.force).norm() < 1e-9);
        assert!((r * l.moment - w.about(&o).moment).norm() < 1e-9);
        let back = l.from_frame(&r, &o);
        assert!((back.force - w.force).norm() < 1e-9 && (back.moment - w.moment).norm() < 1e-9);
        // A pure rotation about the common origin is in_frame with o = 0.
        let rot = w.rotated(&r.inverse());
        let same = w.in_frame(&r, &Vector3::zeros());
        assert!(
            (rot.force - same.force).norm() < 1e-12 && (rot.moment - same.moment).norm() < 1e-9
        );
    }

    #[test]
    fn the_centre_of_pressure_is_the_point_of_application_on_any_plane_through_it() {
        let f = Vector3::new(30.0, -20.0, -1000.0);
        let p = Vector3::new(-12.0, 6.0, 2.0);
        // A free moment about the normal does not move the CoP.
        let mut w = Wrench::force_at_point(f, p);
        w.moment += Vector3::new(0.0, 0.0, 500.0);
        let c = w
            .centre_of_pressure(&Vector3::new(0.0, 0.0, 2.0), &Vector3::z())
            .unwrap();
        assert!((c - p).norm() < 1e-9, "{c:?}");
        // The transverse plane through the origin: (-M_y / F_z, M_x / F_z, 0) (papers.md B).
        let c0 = w
            .centre_of_pressure(&Vector3::zeros(), &Vector3::z())
            .unwrap();
        let expect = Vector3::new(-w.moment.y / f.z, w.moment.x / f.z, 0.0);
        assert_eq!(c0, expect);
        // A tilted plane through p, the force alone (a free moment about z has a component in
        // a tilted plane and would move the CoP).
        let n = Vector3::new(0.0, -0.2, 1.0);
        let ct = Wrench::force_at_point(f, p).centre_of_pressure(&p, &n);
        assert!(ct.is_some_and(|c| (c - p).norm() < 1e-9));
        // No normal component: no CoP.
        let shear = Wrench::new(Vector3::new(10.0, 0.0, 0.0), Vector3::zeros());
        assert!(
            shear
                .centre_of_pressure(&Vector3::zeros(), &Vector3::z())
                .is_none()
        );
    }

    #[test]
    fn the_generalized_force_derivative_matches_differences_of_the_generalized_force() {
        // Reference: central differences (step 1e-4, an independent step) of Q(q) = J(q)^T W.
        let w = sample();
        let q = JointCoordinates::from_degrees_mm(40.0, 3.0, -6.0, 1.0, -2.0, 22.0);
        let d = w.generalized_force_derivative(&q.jacobian_derivative());
        let h = 1e-4;
        for j in 0..6 {
            let (mut qp, mut qm) = (q.to_array(), q.to_array());
            qp[j] += h;
            qm[j] -= h;
            let gp = w.generalized_force(&JointCoordinates::from_array(qp).jacobian());
            let gm = w.generalized_force(&JointCoordinates::from_array(qm).jacobian());
            let col = (gp - gm) / (2.0 * h);
            for i in 0..6 {
                assert!((d[(i, j)] - col[i]).abs() < 1e-4, "({i}, {j})");
            }
        }
    }

    #[test]
    fn an_axial_split_rejects_a_fraction_outside_zero_one() {
        let (m, l) = (Vector3::new(-20.0, 0.0, 0.0), Vector3::new(20.0, 0.0, 0.0));
        let w = Wrench::axial_split(1000.0, 0.7, m, l).unwrap();
        // 700 N at x = -20 and 300 N at x = 20: the CoP is at x = -8.
        let c = w
            .centre_of_pressure(&Vector3::zeros(), &Vector3::z())
            .unwrap();
        assert!((c.x + 8.0).abs() < 1e-12 && w.force.z == -1000.0);
        assert!(Wrench::axial_split(1000.0, 1.5, m, l).is_err());
        assert!(Wrench::axial_split(f64::NAN, 0.5, m, l).is_err());
    }
}
