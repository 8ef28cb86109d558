//! How the posterior tibial slope enters the model: the tibial component rotated about the
//! medio-lateral axis of the tibial bone frame.
//!
//! # Frames
//!
//! - **Bone frame** `B`: the tibial bone frame (right knee): `+x` lateral, `+y` anterior, `+z`
//!   along the tibial long axis (superior). The ligaments' tibial attachments live here.
//! - **Component frame** `C(s)`: the tibial component (insert) frame of arthro at slope `s`,
//!   with the same origin (the dish lowest points' level, the CAMS-Knee tibial reference
//!   point). A posterior slope `s` tilts the component's superior axis posteriorly:
//!   `R_BC(s) = Rx(s)`, so `z_C = (0, -sin s, cos s)` and `y_C = (0, cos s, sin s)` in `B`
//!   (the bearing surface descends posteriorly). The rotation is about the component origin
//!   (our choice: the CAMS-Knee tibial reference point, at which the loads are measured, so
//!   the loads need no change of moment arm).
//!
//! # What changes with the slope (baseline `s0` = 7 deg, the K5R implant)
//!
//! The measured trials are in the component frame of the patient's implant, that is `C(s0)`.
//! With `d = s - s0`:
//!
//! 1. **Loads.** The measured loads are taken as the net load across the joint expressed in the
//!    bone frame: `W_B = R_BC(s0) W_meas`; in the model at slope `s` they are
//!    `W_C = R_BC(s)^T W_B = Rx(-d) W_meas` (force and moment rotate alike; the moment is about
//!    the common origin, so no moment-arm term).
//! 2. **Ligament tibial attachments** (bone frame) are expressed in the component frame:
//!    `p_C = R_BC(s)^T p_B = Rx(-s) p_B`; femoral attachments do not change.
//! 3. **Prescribed flexion.** Flexion is prescribed relative to the bone (it is the primary
//!    coordinate of the musculoskeletal model); relative to the component it is
//!    `fe_C = fe_B - s`, so the measured (component) flexion becomes `fe_meas - d`. This is
//!    exact when AA and IE are zero, because `Rx(-d) Rz(-ie) Ry(-aa) Rx(fe)` equals
//!    `Rz(-ie) Ry(-aa) Rx(fe - d)` only then; with the few degrees of AA and IE of these
//!    trials the difference is second order (our choice: prescribe the Grood-Suntay flexion of
//!    the component frame, the coordinate the solver has).
//! 4. **Outputs** are in the component frame: AP is the femoral origin relative to the tibial
//!    component (posterior negative), as the contact loads and CoPs.

use arthro::contact::nalgebra::{Rotation3, Vector3};
use arthro::scenarios::Wrench;

/// The slope of the K5R implant, the baseline of the sweep (papers.md C: PTS 7 deg), deg.
pub const BASELINE_SLOPE_DEG: f64 = 7.0;

/// The tibial component of one model of the sweep, relative to the bone and to the baseline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopeTransform {
    slope_deg: f64,
    baseline_deg: f64,
}

impl SlopeTransform {
    /// The component at posterior slope `slope_deg` (deg) for data measured at
    /// `baseline_deg` (deg).
    pub fn new(slope_deg: f64, baseline_deg: f64) -> Self {
        Self {
            slope_deg,
            baseline_deg,
        }
    }

    /// The component at `slope_deg` for the K5R data ([`BASELINE_SLOPE_DEG`]).
    pub fn k5r(slope_deg: f64) -> Self {
        Self::new(slope_deg, BASELINE_SLOPE_DEG)
    }

    /// The slope, deg.
    pub fn slope_deg(&self) -> f64 {
        self.slope_deg
    }

    /// The change from the baseline `d = s - s0`, radians.
    pub fn change_rad(&self) -> f64 {
        (self.slope_deg - self.baseline_deg).to_radians()
    }

    /// `R_BC(s) = Rx(s)`: component axes expressed in the bone frame.
    pub fn bone_from_component(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::x_axis(), self.slope_deg.to_radians())
    }

    /// A measured load (component frame of the baseline implant, N and N*mm about the common
    /// origin) in the component frame of this model: `Rx(-d) W`.
    pub fn load_in_component(&self, measured: &Wrench) -> Wrench {
        measured.rotated(&Rotation3::from_axis_angle(
            &Vector3::x_axis(),
            -self.change_rad(),
        ))
    }

    /// A point of the tibial bone (bone frame, mm) in the component frame: `Rx(-s) p`.
    pub fn bone_point_in_component(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.bone_from_component().inverse() * p
    }

    /// The prescribed component flexion for a measured flexion (radians): `fe - d`.
    pub fn component_flexion(&self, measured_fe: f64) -> f64 {
        measured_fe - self.change_rad()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Rotations of unit-size vectors: rounding only (a few ulps of 1e3).
    const TOL: f64 = 1e-9;

    #[test]
    fn the_baseline_model_sees_the_measured_loads_unchanged() {
        let t = SlopeTransform::k5r(BASELINE_SLOPE_DEG);
        let w = Wrench::new(
            Vector3::new(10.0, -50.0, -2000.0),
            Vector3::new(3e3, -4e3, 5e3),
        );
        let c = t.load_in_component(&w);
        assert!((c.force - w.force).norm() < TOL && (c.moment - w.moment).norm() < TOL);
        assert_eq!(t.component_flexion(0.3), 0.3);
    }

    #[test]
    fn an_axial_load_gains_a_posterior_shear_of_f_sin_d() {
        // 12 deg more slope: a bone-vertical 2000 N compression seen by the component is
        // (0, -2000 sin 12, -2000 cos 12): it pushes the femur down the slope (posteriorly).
        let t = SlopeTransform::k5r(19.0);
        let d = 12f64.to_radians();
        let w = Wrench::new(Vector3::new(0.0, 0.0, -2000.0), Vector3::zeros());
        let c = t.load_in_component(&w);
        let expect = Vector3::new(0.0, -2000.0 * d.sin(), -2000.0 * d.cos());
        assert!((c.force - expect).norm() < TOL, "{:?}", c.force);
        // A moment about z (IE) tips toward +y by the same angle; one about x (FE) is kept.
        let m = Wrench::new(Vector3::zeros(), Vector3::new(7.0, 0.0, 1000.0));
        let cm = t.load_in_component(&m).moment;
        let expect = Vector3::new(7.0, 1000.0 * d.sin(), 1000.0 * d.cos());
        assert!((cm - expect).norm() < TOL, "{cm:?}");
        // Less slope (-5 deg, d = -12 deg) gives the opposite shear.
        let c = SlopeTransform::k5r(-5.0).load_in_component(&w);
        assert!((c.force.y - 2000.0 * d.sin()).abs() < TOL);
    }

    #[test]
    fn bone_points_and_axes_follow_rx_of_the_slope() {
        let t = SlopeTransform::new(10.0, 0.0);
        let s = 10f64.to_radians();
        // A point on the bone's long axis lies anterior of the component's posteriorly tilted
        // z axis: (0, h sin s, h cos s).
        let p = t.bone_point_in_component(&Vector3::new(0.0, 0.0, -50.0));
        assert!((p - Vector3::new(0.0, -50.0 * s.sin(), -50.0 * s.cos())).norm() < TOL);
        // The component's superior axis in the bone frame tilts posteriorly.
        let z = t.bone_from_component() * Vector3::z();
        assert!((z - Vector3::new(0.0, -s.sin(), s.cos())).norm() < 1e-15);
        // Medio-lateral coordinates are untouched; lengths are kept.
        let q = Vector3::new(-40.0, 12.0, -60.0);
        let qc = t.bone_point_in_component(&q);
        assert_eq!(qc.x, -40.0);
        assert!((qc.norm() - q.norm()).abs() < TOL);
    }

    #[test]
    fn flexion_relative_to_the_component_falls_by_the_slope_change() {
        let t = SlopeTransform::k5r(15.0);
        let fe = 20f64.to_radians();
        assert!((t.component_flexion(fe) - 12f64.to_radians()).abs() < 1e-15);
        // Pure flexion: Rx(-d) Rx(fe) = Rx(fe - d) exactly (the composition the module
        // documents), checked against nalgebra's rotation product.
        let d = t.change_rad();
        let lhs = Rotation3::from_axis_angle(&Vector3::x_axis(), -d)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), fe);
        let rhs = Rotation3::from_axis_angle(&Vector3::x_axis(), t.component_flexion(fe));
        assert!((lhs.matrix() - rhs.matrix()).norm() < 1e-15);
    }
}
