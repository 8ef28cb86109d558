//! Power-law springs, and the LDCS tracking spring as their case with exponent 7.
//!
//! A power-law spring of stiffness `k` at the bound `a` and exponent `m` has the force law
//!
//! ```text
//! F(D) = k |D / a|^m D
//! ```
//!
//! which is odd in the deviation `D`, gives `F(a) = k a`, has the secant stiffness
//! `F / D = k |D / a|^m`, the tangent stiffness `dF/dD = (m + 1) k |D / a|^m` and the energy
//! `E(D) = k |D / a|^m D^2 / (m + 2)` (the integral of `F` from 0 to `D`).
//!
//! The LDCS spring (the 2023 LDCS paper) is the case `m = 7`:
//! `k(D) = k (D / a)^7` is its secant stiffness, so `k(0.8 a) ~ 0.2 k` and `k(1.2 a) ~ 3.6 k`;
//! `k_AP = 280 N/mm` with `a = 1 mm` and `k_IE = 10 N*m/deg` with `a = 1 deg`.
//! Inside the code the rotational spring is in N*mm per radian with the bound in radians.

use crate::error::ScenarioError;

/// Exponent of the LDCS tracking spring.
pub const LDCS_EXPONENT: f64 = 7.0;
/// LDCS AP spring stiffness at the bound, N/mm.
pub const LDCS_AP_STIFFNESS_N_PER_MM: f64 = 280.0;
/// LDCS AP bound, mm.
pub const LDCS_AP_BOUND_MM: f64 = 1.0;
/// LDCS IE spring stiffness at the bound, N*m/deg.
pub const LDCS_IE_STIFFNESS_NM_PER_DEG: f64 = 10.0;
/// LDCS IE bound, degrees.
pub const LDCS_IE_BOUND_DEG: f64 = 1.0;

/// A power-law spring `F(D) = k |D/a|^m D` (see the module documentation).
///
/// Units follow the DOF it acts on: for a translation `k` in N/mm, `a` and `D` in mm, `F` in N;
/// for a rotation `k` in N*mm/rad, `a` and `D` in radians, `F` in N*mm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PowerLawSpring {
    stiffness: f64,
    bound: f64,
    exponent: f64,
}

/// Largest accepted spring exponent. At `m = 20` a deviation of ten bounds already gives
/// `|D/a|^m = 1e20`; the LDCS exponent is 7. Beyond it `powf` overflows to infinity within the
/// deviations a solver's trial steps reach, and the Newton iteration stalls.
pub const MAX_EXPONENT: f64 = 20.0;

impl PowerLawSpring {
    /// A spring of stiffness `stiffness` at the deviation `bound`, with exponent `exponent`.
    ///
    /// `stiffness >= 0` (N/mm or N*mm/rad), `bound > 0` (mm or rad), `exponent >= 0`
    /// (0 gives a linear spring) and at most [`MAX_EXPONENT`]; all finite.
    pub fn new(stiffness: f64, bound: f64, exponent: f64) -> Result<Self, ScenarioError> {
        if !(stiffness.is_finite() && stiffness >= 0.0) {
            return Err(ScenarioError::InvalidParameter {
                name: "spring stiffness",
                value: stiffness,
                reason: "must be finite and non-negative",
            });
        }
        if !(bound.is_finite() && bound > 0.0) {
            return Err(ScenarioError::InvalidParameter {
                name: "spring bound",
                value: bound,
                reason: "must be finite and positive",
            });
        }
        if !(0.0..=MAX_EXPONENT).contains(&exponent) {
            return Err(ScenarioError::InvalidParameter {
                name: "spring exponent",
                value: exponent,
                reason: "must lie in [0, 20]: steeper springs overflow (|D/a|^m reaches infinity at moderate deviations) and give the solver no usable gradient",
            });
        }
        Ok(Self {
            stiffness,
            bound,
            exponent,
        })
    }

    /// A linear spring of stiffness `stiffness` (N/mm or N*mm/rad): the case `m = 0`.
    pub fn linear(stiffness: f64) -> Result<Self, ScenarioError> {
        Self::new(stiffness, 1.0, 0.0)
    }

    /// The LDCS anterior-posterior spring: `k = 280 N/mm`, `a = 1 mm`, `m = 7`.
    pub fn ldcs_ap() -> Self {
        Self {
            stiffness: LDCS_AP_STIFFNESS_N_PER_MM,
            bound: LDCS_AP_BOUND_MM,
            exponent: LDCS_EXPONENT,
        }
    }

    /// The LDCS internal-external spring: `k = 10 N*m/deg`, `a = 1 deg`, `m = 7`, stored as
    /// `k = 10 000 * 180 / pi N*mm/rad` and `a = pi / 180 rad`.
    pub fn ldcs_ie() -> Self {
        let bound = LDCS_IE_BOUND_DEG.to_radians();
        // 10 N*m/deg = 10 000 N*mm per (pi/180) rad.
        let stiffness = LDCS_IE_STIFFNESS_NM_PER_DEG * 1000.0 / 1f64.to_radians();
        Self {
            stiffness,
            bound,
            exponent: LDCS_EXPONENT,
        }
    }

    /// Stiffness at the bound, `k` (N/mm or N*mm/rad).
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The bound `a` (mm or rad).
    pub fn bound(&self) -> f64 {
        self.bound
    }

    /// The exponent `m`.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// `|D/a|^m`, with `0^0 = 1` so that the linear case is exact at zero.
    fn ratio_power(&self, deviation: f64) -> f64 {
        (deviation / self.bound).abs().powf(self.exponent)
    }

    /// Force (N or N*mm) at deviation `D`: `k |D/a|^m D`.
    pub fn force(&self, deviation: f64) -> f64 {
        self.stiffness * self.ratio_power(deviation) * deviation
    }

    /// Secant stiffness `F(D) / D = k |D/a|^m` (N/mm or N*mm/rad); `k` times `0^m` at zero.
    pub fn secant_stiffness(&self, deviation: f64) -> f64 {
        self.stiffness * self.ratio_power(deviation)
    }

    /// Tangent stiffness `dF/dD = (m + 1) k |D/a|^m` (N/mm or N*mm/rad).
    pub fn tangent_stiffness(&self, deviation: f64) -> f64 {
        (self.exponent + 1.0) * self.stiffness * self.ratio_power(deviation)
    }

    /// Stored energy `k |D/a|^m D^2 / (m + 2)` (N*mm for both kinds of spring).
    pub fn energy(&self, deviation: f64) -> f64 {
        self.stiffness * self.ratio_power(deviation) * deviation * deviation / (self.exponent + 2.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Closed-form references: F(a) = k a; secant k(0.8a) = 0.8^7 k = 0.2097 k and
    // k(1.2a) = 1.2^7 k = 3.583 k (papers.md A writes ~0.2 and ~3.6).
    #[test]
    fn ldcs_ap_spring_gives_280_newton_at_one_millimetre() {
        let s = PowerLawSpring::ldcs_ap();
        // Exact arithmetic: 280 * 1^7 * 1; rounding only.
        assert!((s.force(1.0) - 280.0).abs() < 1e-12);
        assert!((s.force(-1.0) + 280.0).abs() < 1e-12);
    }

    #[test]
    fn ldcs_ie_spring_gives_10_newton_metres_at_one_degree() {
        let s = PowerLawSpring::ldcs_ie();
        let one_deg = 1f64.to_radians();
        // 10 N*m = 10 000 N*mm; relative rounding of the deg/rad conversion ~1e-15.
        assert!((s.force(one_deg) - 10_000.0).abs() < 1e-9);
        assert!((s.force(-one_deg) + 10_000.0).abs() < 1e-9);
    }

    #[test]
    fn secant_stiffness_matches_the_papers_ratios() {
        let s = PowerLawSpring::ldcs_ap();
        let r08 = s.secant_stiffness(0.8) / s.stiffness();
        let r12 = s.secant_stiffness(1.2) / s.stiffness();
        // papers.md gives one significant digit: 0.2 and 3.6; closed form 0.8^7, 1.2^7.
        assert!((r08 - 0.2).abs() < 0.05, "{r08}");
        assert!((r12 - 3.6).abs() < 0.05, "{r12}");
        assert!((r08 - 0.8f64.powi(7)).abs() < 1e-14);
        assert!((r12 - 1.2f64.powi(7)).abs() < 1e-13);
    }

    #[test]
    fn force_is_odd_and_tangent_and_energy_are_consistent() {
        let s = PowerLawSpring::new(3.0, 0.7, 2.5).unwrap();
        for &d in &[-1.9, -0.7, -0.2, 0.0, 0.3, 0.7, 1.4] {
            assert_eq!(s.force(-d), -s.force(d));
            // Central differences with h = 1e-6: truncation ~h^2 * F''' ~ 1e-11,
            // rounding ~1e-16 * E / h ~ 1e-9 at most here.
            let h = 1e-6;
            let df = (s.force(d + h) - s.force(d - h)) / (2.0 * h);
            assert!((df - s.tangent_stiffness(d)).abs() < 1e-6, "d = {d}");
            let de = (s.energy(d + h) - s.energy(d - h)) / (2.0 * h);
            assert!((de - s.force(d)).abs() < 1e-6, "d = {d}");
        }
        // Tangent of the m = 7 spring at zero deviation is zero (the awkward case for Newton).
        assert_eq!(PowerLawSpring::ldcs_ap().tangent_stiffness(0.0), 0.0);
    }

    #[test]
    fn linear_case_is_hooke() {
        let s = PowerLawSpring::linear(5.0).unwrap();
        assert_eq!(s.force(0.0), 0.0);
        assert!((s.force(2.0) - 10.0).abs() < 1e-15);
        assert!((s.tangent_stiffness(0.0) - 5.0).abs() < 1e-15);
        assert!((s.energy(2.0) - 10.0).abs() < 1e-14);
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(PowerLawSpring::new(-1.0, 1.0, 7.0).is_err());
        assert!(PowerLawSpring::new(1.0, 0.0, 7.0).is_err());
        assert!(PowerLawSpring::new(1.0, 1.0, f64::NAN).is_err());
    }
}
