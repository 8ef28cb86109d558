//! The linear elastic foundation.

use super::{LawPoint, PressureLaw, foundation_modulus};
use crate::ContactError;

/// Linear elastic foundation: `p = K d / h`, `dp/dd = K / h`, `U = K d^2 / (2 h)`, with
/// `K = (1 - nu) E / ((1 + nu)(1 - 2 nu))` (Fregly et al. 2008, eq. (1) with constant `E`;
/// Bei and Fregly 2004).
///
/// Like [`super::LogLaw`], the law has no value at `d >= h`: the layer cannot be compressed
/// below zero thickness, and a linear spring there would report arbitrarily large forces
/// ([`ContactError::Overclosed`]).
///
/// ```
/// use arthro_contact::{LinearLaw, PressureLaw};
/// let law = LinearLaw::new(463.0, 0.46).unwrap();
/// let p = law.evaluate(0.1, 6.0).unwrap();
/// assert!((p.pressure - law.foundation_modulus() * 0.1 / 6.0).abs() < 1e-12);
/// assert!(law.evaluate(6.0, 6.0).is_err()); // fully compressed
/// // OpenSim-JAM's foundation has a value at every depth.
/// let jam = law.without_thickness_bound();
/// let p = jam.evaluate(7.0, 6.0).unwrap();
/// assert!((p.pressure - law.foundation_modulus() * 7.0 / 6.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearLaw {
    k: f64,
    bounded: bool,
}

impl LinearLaw {
    /// A linear law from Young's modulus (MPa) and Poisson ratio.
    ///
    /// # Errors
    /// [`ContactError::InvalidParameter`] unless `E > 0` and `-1 < nu < 0.5`.
    pub fn new(youngs_modulus: f64, poisson_ratio: f64) -> Result<Self, ContactError> {
        Ok(Self {
            k: foundation_modulus(youngs_modulus, poisson_ratio)?,
            bounded: true,
        })
    }

    /// The same law without the thickness bound: `p = K d / h` at every depth, `d >= h`
    /// included, as OpenSim-JAM's `Smith2018ArticularContactForce` evaluates its linear
    /// foundation (it does not bound the proximity by the thickness). arthro-musculo's
    /// rigid-on-layer pairs use it, so that they keep the semantics of the model they read
    /// (a sliver triangle of a mesh, whose ray meets the other surface far away, contributes
    /// its small force instead of failing the evaluation).
    pub fn without_thickness_bound(self) -> Self {
        Self {
            bounded: false,
            ..self
        }
    }

    /// Whether depths `d >= h` are refused ([`ContactError::Overclosed`]); true unless made
    /// by [`LinearLaw::without_thickness_bound`].
    pub fn is_bounded(&self) -> bool {
        self.bounded
    }

    /// The foundation modulus `K` (MPa).
    pub fn foundation_modulus(&self) -> f64 {
        self.k
    }
}

impl PressureLaw for LinearLaw {
    fn evaluate(&self, depth: f64, thickness: f64) -> Result<LawPoint, ContactError> {
        if depth <= 0.0 {
            return Ok(LawPoint::default());
        }
        if self.bounded && depth >= thickness {
            return Err(ContactError::Overclosed { depth, thickness });
        }
        let s = self.k / thickness;
        Ok(LawPoint {
            pressure: s * depth,
            stiffness: s,
            energy: 0.5 * s * depth * depth,
        })
    }
}
