//! Pressure laws of the elastic foundation: the pressure of one element as a function of its
//! depth of interpenetration and the thickness of the layer under it.
//!
//! A law gives, for a depth `d > 0` (mm) and a layer thickness `h` (mm), the pressure `p` (MPa),
//! its derivative `dp/dd` (MPa/mm) and the elastic energy stored per unit area
//! `U(d) = integral_0^d p(s) ds` (N/mm, that is N*mm per mm^2), so that a solver can take Newton
//! steps with the exact stiffness and line-search on the energy.
//!
//! - [`LinearLaw`]: `p = K d / h` (Bei and Fregly 2004; Fregly et al. 2008 eq. (1) with constant E).
//! - [`FreglyLaw`]: Fregly et al. 2008 eq. (1) with the UHMWPE power-law modulus of eq. (3).
//! - [`LogLaw`]: `p = -K ln(1 - d/h)`, the large-strain option of OpenSim-JAM.
//! - [`AnyLaw`]: one of the three, chosen at run time.
//!
//! where `K = (1 - nu) E / ((1 + nu)(1 - 2 nu))` ([`foundation_modulus`]).

mod fregly;
mod linear;
mod log;

pub use fregly::FreglyLaw;
pub use linear::LinearLaw;
pub use log::LogLaw;

use crate::ContactError;

/// The pressure, its derivative and the stored energy of one element at one depth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LawPoint {
    /// Contact pressure `p` (MPa = N/mm^2), non-negative.
    pub pressure: f64,
    /// Tangent stiffness `dp/dd` (MPa/mm).
    pub stiffness: f64,
    /// Elastic energy per unit area `U(d) = integral_0^d p(s) ds` (N/mm = N*mm/mm^2).
    pub energy: f64,
}

/// A pressure law of an elastic foundation (one independent spring per element).
///
/// Implementations must return the zero point for `depth <= 0` (no contact), be monotone
/// non-decreasing in depth, and report unrepresentable depths as an error, never as a NaN.
pub trait PressureLaw: Send + Sync + std::fmt::Debug {
    /// Pressure (MPa), `dp/dd` (MPa/mm) and energy per area (N/mm) at depth `depth` (mm) for a
    /// layer of thickness `thickness` (mm, > 0).
    ///
    /// # Errors
    /// [`ContactError::Overclosed`] when the law has no value at that depth.
    fn evaluate(&self, depth: f64, thickness: f64) -> Result<LawPoint, ContactError>;

    /// Runs `visitor` on the concrete law behind `self`: `self` itself by default, the law it
    /// holds for [`AnyLaw`]. A loop over many elements written as a [`LawVisitor`] is so
    /// compiled for the concrete law and dispatches once, not once per element. The result is
    /// the same either way (the held law evaluates exactly as the enum does).
    #[doc(hidden)]
    #[inline]
    fn visit_concrete<V: LawVisitor>(&self, visitor: V) -> V::Output
    where
        Self: Sized,
    {
        visitor.visit(self)
    }
}

/// A computation generic over the pressure law, run by [`PressureLaw::visit_concrete`] on the
/// concrete law (an implementation detail of the contact pass).
#[doc(hidden)]
pub trait LawVisitor {
    /// What the computation returns.
    type Output;
    /// Runs the computation with `law`.
    fn visit<L: PressureLaw>(self, law: &L) -> Self::Output;
}

impl<L: PressureLaw + ?Sized> PressureLaw for &L {
    fn evaluate(&self, depth: f64, thickness: f64) -> Result<LawPoint, ContactError> {
        (**self).evaluate(depth, thickness)
    }
}

impl<L: PressureLaw + ?Sized> PressureLaw for Box<L> {
    fn evaluate(&self, depth: f64, thickness: f64) -> Result<LawPoint, ContactError> {
        (**self).evaluate(depth, thickness)
    }
}

/// One of the built-in pressure laws, chosen at run time (for example from a model file:
/// arthro-scenarios' `JointModelSpec`). It evaluates exactly as the law it holds.
///
/// ```
/// use arthro_contact::{AnyLaw, FreglyLaw, PressureLaw};
/// let law = AnyLaw::from(FreglyLaw::default());
/// assert_eq!(law.evaluate(0.1, 6.0).unwrap(), FreglyLaw::default().evaluate(0.1, 6.0).unwrap());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AnyLaw {
    /// [`LinearLaw`].
    Linear(LinearLaw),
    /// [`LogLaw`].
    Log(LogLaw),
    /// [`FreglyLaw`].
    Fregly(FreglyLaw),
}

impl PressureLaw for AnyLaw {
    #[inline]
    fn evaluate(&self, depth: f64, thickness: f64) -> Result<LawPoint, ContactError> {
        match self {
            AnyLaw::Linear(l) => l.evaluate(depth, thickness),
            AnyLaw::Log(l) => l.evaluate(depth, thickness),
            AnyLaw::Fregly(l) => l.evaluate(depth, thickness),
        }
    }

    #[inline]
    fn visit_concrete<V: LawVisitor>(&self, visitor: V) -> V::Output {
        match self {
            AnyLaw::Linear(l) => visitor.visit(l),
            AnyLaw::Log(l) => visitor.visit(l),
            AnyLaw::Fregly(l) => visitor.visit(l),
        }
    }
}

impl From<LinearLaw> for AnyLaw {
    fn from(law: LinearLaw) -> Self {
        AnyLaw::Linear(law)
    }
}

impl From<LogLaw> for AnyLaw {
    fn from(law: LogLaw) -> Self {
        AnyLaw::Log(law)
    }
}

impl From<FreglyLaw> for AnyLaw {
    fn from(law: FreglyLaw) -> Self {
        AnyLaw::Fregly(law)
    }
}

/// The foundation (confined, uniaxial-strain) modulus `K = (1 - nu) E / ((1 + nu)(1 - 2 nu))`
/// (MPa) of a layer of Young's modulus `E` (MPa) and Poisson ratio `nu`
/// (Fregly et al. 2008, eq. (1); Bei and Fregly 2004).
///
/// # Errors
/// [`ContactError::InvalidParameter`] unless `0 < E <= MAX_MODULUS_MPA` and `-1 < nu < 0.5`.
pub fn foundation_modulus(youngs_modulus: f64, poisson_ratio: f64) -> Result<f64, ContactError> {
    check_modulus(youngs_modulus)?;
    let nu = check_poisson(poisson_ratio)?;
    Ok((1.0 - nu) * youngs_modulus / ((1.0 + nu) * (1.0 - 2.0 * nu)))
}

/// Largest accepted Young's modulus (MPa): 10 TPa, ten times diamond's. Larger values are no
/// material and let the pressure overflow to infinity.
pub const MAX_MODULUS_MPA: f64 = 1e7;

pub(crate) fn check_modulus(e: f64) -> Result<f64, ContactError> {
    if e.is_finite() && e > 0.0 && e <= MAX_MODULUS_MPA {
        Ok(e)
    } else {
        Err(ContactError::param(
            "youngs_modulus",
            format!("must lie in (0, {MAX_MODULUS_MPA}] MPa, got {e}"),
        ))
    }
}

pub(crate) fn check_poisson(nu: f64) -> Result<f64, ContactError> {
    if nu.is_finite() && nu > -1.0 && nu < 0.5 {
        Ok(nu)
    } else {
        Err(ContactError::param(
            "poisson_ratio",
            format!("must lie in (-1, 0.5), got {nu}"),
        ))
    }
}
