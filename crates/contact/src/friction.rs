//! Regularised Coulomb friction per insert element, quasi-static and incremental.
//!
//! # Definition
//!
//! Each element (centroid `c`, unit normal `n`, area `A`, pressure `p`) remembers an *anchor*:
//! a femoral material point `a` (femoral frame) from which its slip is measured, set at the
//! previous converged frame ([`ContactModel::commit_friction`]; the first time, the point at
//! its centroid, `a = R0^T (c - p0)` for that frame's pose `(R0, p0)`:
//! [`ContactModel::reset_friction`]). At the current pose `(R, p)` the anchor lies at
//! `x = R a + p`, and the *slip* of the femoral surface over the element is its tangential
//! part
//!
//! ```text
//! s = (I - n n^T) (x - c)            (mm, tibial frame)
//! ```
//!
//! The femur drags the element along its slip with the regularised Coulomb force
//!
//! ```text
//! f = mu p A s / max(|s|, s_e)       (N, on the tibial component, at c)
//! ```
//!
//! so the traction on the femur opposes its sliding. Below the elastic slip `s_e` the element
//! sticks elastically (tangential stiffness `mu p / s_e`, MPa/mm); beyond it slides at the
//! Coulomb bound `|f| = mu p A`. The work of the friction force along the slip,
//! `f . s = mu p A |s|^2 / max(|s|, s_e)`, is never negative ([`ContactResult::friction_dissipation`]).
//!
//! The state carried from frame to frame is the anchors (in the [`ContactCache`]), updated at
//! each converged frame by the return mapping of elasto-plastic friction: an element that slid
//! beyond `s_e` has its anchor dragged along so that its slip is exactly `s_e` (it keeps pulling
//! at the Coulomb bound if the sliding continues, and unloads elastically if it reverses); one
//! that sticks keeps its anchor, and with it its stored elastic slip (so a constant shear below
//! the bound holds the femur without creep); one out of contact is re-anchored at its centroid.
//! The traction thus opposes the sliding since the previous converged frame, with the stored
//! elastic slip of the frames before. Without a state (the first frame of a trial) there is no
//! slip and no friction. The normal pressure,
//! the centres of pressure, areas and the elastic energy are those of the frictionless pass;
//! the friction forces enter the wrench ([`ContactResult::wrench`], and its friction part
//! [`ContactResult::friction`]) and its derivative.
//!
//! # Derivative
//!
//! With `u_i = omega_i x (x - p) + v_i` the velocity of the material point `x` per unit of
//! coordinate `q_i` ([`arthro_geometry::JointJacobian::point_velocity`]),
//! `ds/dq_i = (I - n n^T) u_i`, and with `dd/dq_i` the depth derivative of the normal pass
//! ([`crate::derivative`]),
//!
//! ```text
//! df/dq_i = mu A [ (dp/dd) (dd/dq_i) s / max(|s|, s_e) + p D(s) ds/dq_i ]
//! D(s) = I / s_e                           for |s| < s_e (stick)
//! D(s) = (I - s s^T / |s|^2) / |s|         for |s| > s_e (slide)
//! ```
//!
//! exact away from `|s| = s_e`, where the force is continuous and its derivative jumps.
//!
//! # Merit
//!
//! The force derives, at frozen pressure, from the potential `Phi = sum mu p A phi(|s|)` with
//! `phi(r) = r^2 / (2 s_e)` below `s_e` and `r - s_e / 2` beyond
//! ([`ContactResult::friction_potential`]); a solver may add it to the elastic energy for its
//! line search (arthro-scenarios does).
//!
//! [`ContactModel::commit_friction`]: crate::ContactModel::commit_friction
//! [`ContactModel::reset_friction`]: crate::ContactModel::reset_friction
//! [`ContactCache`]: crate::ContactCache
//! [`ContactResult::friction_dissipation`]: crate::ContactResult::friction_dissipation
//! [`ContactResult::friction_potential`]: crate::ContactResult::friction_potential
//! [`ContactResult::wrench`]: crate::ContactResult::wrench
//! [`ContactResult::friction`]: crate::ContactResult::friction

use nalgebra::Vector3;

use crate::ContactError;

/// Default elastic slip `s_e` (mm): Abaqus's default slip tolerance for penalty friction, 0.005
/// times the characteristic contact element length, at 1 mm elements (the LDCS paper's FE inlay
/// had 0.9 mm elements; papers.md A).
pub const DEFAULT_ELASTIC_SLIP_MM: f64 = 0.005;

/// Largest friction coefficient accepted (no bearing couple comes near it; a guard against a
/// unit or typing mistake).
pub const MAX_FRICTION_COEFFICIENT: f64 = 2.0;

/// Regularised Coulomb friction: coefficient `mu` and elastic slip `s_e` (module docs).
///
/// ```
/// use arthro_contact::Friction;
/// let f = Friction::coulomb(0.04).unwrap();
/// assert_eq!(f.mu(), 0.04);
/// assert!(f.is_active() && !Friction::NONE.is_active());
/// assert!(Friction::new(-0.1, 0.005).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    mu: f64,
    elastic_slip_mm: f64,
}

impl Default for Friction {
    /// No friction ([`Friction::NONE`]).
    fn default() -> Self {
        Self::NONE
    }
}

impl Friction {
    /// Frictionless contact (`mu = 0`): the contact pass is the frictionless one, bit for bit.
    pub const NONE: Self = Self {
        mu: 0.0,
        elastic_slip_mm: DEFAULT_ELASTIC_SLIP_MM,
    };

    /// Friction coefficient `mu` (dimensionless) with elastic slip `elastic_slip_mm` (mm).
    ///
    /// # Errors
    /// [`ContactError::InvalidParameter`] unless `0 <= mu <= MAX_FRICTION_COEFFICIENT` and
    /// `0 < elastic_slip_mm <= 1` mm.
    pub fn new(mu: f64, elastic_slip_mm: f64) -> Result<Self, ContactError> {
        if !(0.0..=MAX_FRICTION_COEFFICIENT).contains(&mu) {
            return Err(ContactError::param(
                "friction coefficient",
                format!("must lie in [0, {MAX_FRICTION_COEFFICIENT}], got {mu}"),
            ));
        }
        if !(elastic_slip_mm > 0.0 && elastic_slip_mm <= 1.0) {
            return Err(ContactError::param(
                "elastic slip",
                format!("must lie in (0, 1] mm, got {elastic_slip_mm}"),
            ));
        }
        Ok(Self {
            mu,
            elastic_slip_mm,
        })
    }

    /// Friction coefficient `mu` with the default elastic slip [`DEFAULT_ELASTIC_SLIP_MM`].
    ///
    /// # Errors
    /// As [`Friction::new`].
    pub fn coulomb(mu: f64) -> Result<Self, ContactError> {
        Self::new(mu, DEFAULT_ELASTIC_SLIP_MM)
    }

    /// The friction coefficient (dimensionless).
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// The elastic slip `s_e` (mm) below which an element sticks elastically.
    pub fn elastic_slip_mm(&self) -> f64 {
        self.elastic_slip_mm
    }

    /// Whether there is any friction (`mu > 0`).
    pub fn is_active(&self) -> bool {
        self.mu > 0.0
    }

    /// `1 / max(|s|, s_e)` (1/mm) for the slip `s`.
    #[inline]
    pub(crate) fn gain(&self, s: &Vector3<f64>) -> f64 {
        1.0 / s.norm().max(self.elastic_slip_mm)
    }

    /// `phi(|s|)` (mm): the potential per unit `mu p A`.
    #[inline]
    pub(crate) fn potential(&self, s: &Vector3<f64>) -> f64 {
        let r = s.norm();
        let e = self.elastic_slip_mm;
        if r < e {
            r * r / (2.0 * e)
        } else {
            r - 0.5 * e
        }
    }

    /// `D(s) ds`: the derivative of `s / max(|s|, s_e)` along `ds` (1/mm times mm).
    #[inline]
    pub(crate) fn direction_derivative(&self, s: &Vector3<f64>, ds: &Vector3<f64>) -> Vector3<f64> {
        let r = s.norm();
        if r < self.elastic_slip_mm {
            ds / self.elastic_slip_mm
        } else {
            let unit = s / r;
            (ds - unit * unit.dot(ds)) / r
        }
    }
}
