//! Per-DOF control of a frame (displacement, load, tracked with a spring, free, fixed) and the
//! presets of the LDCS paper (Table 1) and of Fregly et al. 2008.
//!
//! Loads are a [`Wrench`]: what the femur exerts on the tibial component, at the tibial origin,
//! in the tibial frame (forces in N, moments in N*mm; the compressive axial force is `-F_z`).
//! A DOF under load control receives the generalized force of its wrench by virtual work,
//! `Q_i = J_i^T W = F . (v_i - omega_i x p) + M . omega_i` (see [`Wrench::generalized_force`]),
//! evaluated at the current pose, so loads given in the tibial frame and the contact wrench meet
//! consistently in the non-orthogonal Grood-Suntay coordinates.

use std::fmt;
use std::str::FromStr;

pub use arthro_geometry::Wrench;
use arthro_geometry::{Dof, JointCoordinates};

use crate::spring::PowerLawSpring;

/// What a frame's controls are built from: the measured loads and kinematics of one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameTargets {
    /// Measured loads (femur on tibial component, tibial origin, tibial frame; N, N*mm).
    pub loads: Wrench,
    /// Measured joint coordinates (radians, millimetres).
    pub coordinates: JointCoordinates,
}

impl FrameTargets {
    /// The targets from the twelve canonical channel values of one frame, in
    /// `arthro_data::CanonicalChannel::ALL` order (deg, mm, N, N*m): the one mapping between
    /// trials and targets (module documentation of the driver).
    pub fn from_canonical(v: [f64; 12]) -> Self {
        Self {
            coordinates: JointCoordinates::from_degrees_mm(v[0], v[1], v[2], v[3], v[4], v[5]),
            loads: Wrench::from_newton_and_newton_metres([v[6], v[7], v[8]], [v[9], v[10], v[11]]),
        }
    }

    /// The inverse of [`FrameTargets::from_canonical`]: the twelve canonical channel values
    /// (deg, mm, N, N*m).
    pub fn to_canonical(&self) -> [f64; 12] {
        let (force_n, moment_nm) = self.loads.to_newton_and_newton_metres();
        let mut v = [0.0; 12];
        for (o, x) in v.iter_mut().zip(
            self.coordinates
                .to_degrees_mm()
                .into_iter()
                .chain(force_n)
                .chain(moment_nm),
        ) {
            *o = x;
        }
        v
    }
}

/// How one DOF is controlled in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    /// The coordinate is prescribed (radians or mm); it is not an unknown.
    Displacement(f64),
    /// The DOF receives the generalized force of this wrench (applied to the femur); the model's
    /// internal forces must balance it.
    Load(Wrench),
    /// LDCS: the wrench is applied as under [`Control::Load`], the tracking point sits at
    /// `target` (radians or mm) and the spring joins it to the component, pulling the DOF with
    /// `-F(q_i - target)`.
    Tracked {
        /// Applied load.
        load: Wrench,
        /// Position of the tracking point (the measured coordinate), radians or mm.
        target: f64,
        /// The spring between component and tracking point.
        spring: PowerLawSpring,
    },
    /// No load in this DOF: the model's generalized force in it must vanish.
    Free,
    /// Held at its starting value (the previous frame's); not an unknown.
    Fixed,
}

impl Control {
    /// Whether the coordinate is solved for (load, tracked or free).
    pub fn is_unknown(&self) -> bool {
        matches!(
            self,
            Control::Load(_) | Control::Tracked { .. } | Control::Free
        )
    }
}

/// One [`Control`] per DOF, in `Dof::ALL` order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    controls: [Control; 6],
}

impl Scenario {
    /// A scenario from one control per DOF in `Dof::ALL` order (`FE, AA, IE, ML, AP, SI`).
    pub fn new(controls: [Control; 6]) -> Self {
        Self { controls }
    }

    /// The control of `dof`.
    pub fn control(&self, dof: Dof) -> &Control {
        &self.controls[dof.index()]
    }

    /// Replaces the control of `dof`.
    pub fn set(&mut self, dof: Dof, control: Control) {
        self.controls[dof.index()] = control;
    }

    /// All six controls in `Dof::ALL` order.
    pub fn controls(&self) -> &[Control; 6] {
        &self.controls
    }

    /// The DOFs solved for, in `Dof::ALL` order.
    pub fn unknowns(&self) -> Vec<Dof> {
        Dof::ALL
            .into_iter()
            .filter(|d| self.control(*d).is_unknown())
            .collect()
    }

    fn table1(frame: &FrameTargets, ap: Control, ie: Control) -> Self {
        let q = &frame.coordinates;
        let w = frame.loads;
        Self::new([
            Control::Displacement(q.fe),
            Control::Load(w),
            ie,
            Control::Free,
            ap,
            Control::Load(w),
        ])
    }

    /// Load control, LDCS paper Table 1: FE prescribed; SI, AA, AP and IE under
    /// the measured loads; ML free.
    pub fn lc(frame: &FrameTargets) -> Self {
        let w = frame.loads;
        Self::table1(frame, Control::Load(w), Control::Load(w))
    }

    /// Displacement control, LDCS paper Table 1: FE, AP and IE prescribed; SI and AA under the
    /// measured loads; ML free.
    pub fn dc(frame: &FrameTargets) -> Self {
        let q = &frame.coordinates;
        Self::table1(
            frame,
            Control::Displacement(q.ap),
            Control::Displacement(q.ie),
        )
    }

    /// LDCS with the paper's springs ([`PowerLawSpring::ldcs_ap`], [`PowerLawSpring::ldcs_ie`]):
    /// as [`Scenario::dc`] for FE, SI, AA, ML; AP and IE under the measured loads with the
    /// tracking point at the measured coordinate and a spring between them.
    pub fn ldcs(frame: &FrameTargets) -> Self {
        Self::ldcs_with_springs(frame, PowerLawSpring::ldcs_ap(), PowerLawSpring::ldcs_ie())
    }

    /// LDCS with custom AP (N/mm, mm) and IE (N*mm/rad, rad) springs.
    pub fn ldcs_with_springs(
        frame: &FrameTargets,
        ap_spring: PowerLawSpring,
        ie_spring: PowerLawSpring,
    ) -> Self {
        let q = &frame.coordinates;
        let w = frame.loads;
        Self::table1(
            frame,
            Control::Tracked {
                load: w,
                target: q.ap,
                spring: ap_spring,
            },
            Control::Tracked {
                load: w,
                target: q.ie,
                spring: ie_spring,
            },
        )
    }

    /// Fregly et al. 2008, sensitivity analyses 1-2: all six DOFs prescribed.
    pub fn fregly_displacement(frame: &FrameTargets) -> Self {
        let q = frame.coordinates.to_array();
        Self::new(q.map(Control::Displacement))
    }

    /// Fregly et al. 2008, analyses 3-4: AP, IE and FE prescribed; SI, AA (VV) and ML under the
    /// frame's loads (build them with [`Wrench::force_at_point`] to apply the axial force at a
    /// centre of pressure or at a chosen ML split).
    pub fn fregly_load(frame: &FrameTargets) -> Self {
        let q = &frame.coordinates;
        let w = frame.loads;
        Self::new([
            Control::Displacement(q.fe),
            Control::Load(w),
            Control::Displacement(q.ie),
            Control::Load(w),
            Control::Displacement(q.ap),
            Control::Load(w),
        ])
    }
}

/// The named control presets (`lc`, `dc`, `ldcs`, ...), for command lines and scenario files.
///
/// (The implant designs `ultra-congruent` and `cruciate-retaining` are arthro-geometry's
/// `ImplantPreset`.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScenarioPreset {
    /// [`Scenario::lc`].
    Lc,
    /// [`Scenario::dc`].
    Dc,
    /// [`Scenario::ldcs`].
    Ldcs,
    /// [`Scenario::fregly_displacement`].
    FreglyDisplacement,
    /// [`Scenario::fregly_load`].
    FreglyLoad,
}

impl ScenarioPreset {
    /// The scenario of this preset for one frame's targets.
    pub fn scenario(self, frame: &FrameTargets) -> Scenario {
        match self {
            ScenarioPreset::Lc => Scenario::lc(frame),
            ScenarioPreset::Dc => Scenario::dc(frame),
            ScenarioPreset::Ldcs => Scenario::ldcs(frame),
            ScenarioPreset::FreglyDisplacement => Scenario::fregly_displacement(frame),
            ScenarioPreset::FreglyLoad => Scenario::fregly_load(frame),
        }
    }

    /// The preset's name: `lc`, `dc`, `ldcs`, `fregly-displacement`, `fregly-load`.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioPreset::Lc => "lc",
            ScenarioPreset::Dc => "dc",
            ScenarioPreset::Ldcs => "ldcs",
            ScenarioPreset::FreglyDisplacement => "fregly-displacement",
            ScenarioPreset::FreglyLoad => "fregly-load",
        }
    }
}

impl fmt::Display for ScenarioPreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error of [`ScenarioPreset::from_str`]: the name is not one of the presets.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown scenario preset {0:?} (expected lc, dc, ldcs, fregly-displacement or fregly-load)"
)]
pub struct UnknownPreset(pub String);

impl FromStr for ScenarioPreset {
    type Err = UnknownPreset;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "lc" => Ok(ScenarioPreset::Lc),
            "dc" => Ok(ScenarioPreset::Dc),
            "ldcs" => Ok(ScenarioPreset::Ldcs),
            "fregly-displacement" => Ok(ScenarioPreset::FreglyDisplacement),
            "fregly-load" => Ok(ScenarioPreset::FreglyLoad),
            _ => Err(UnknownPreset(s.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn newton_metres_round_trip() {
        // 1 N*m = 1000 N*mm (SI): 2.5 N*m about x is 2500 N*mm.
        let w = Wrench::from_newton_and_newton_metres([10.0, -20.0, -1500.0], [2.5, -0.75, 12.0]);
        assert_eq!(w.moment, Vector3::new(2500.0, -750.0, 12000.0));
        let (f, m) = w.to_newton_and_newton_metres();
        assert_eq!(f, [10.0, -20.0, -1500.0]);
        assert_eq!(m, [2.5, -0.75, 12.0]);
        let back = Wrench::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-40.0, 5.0, 600.0));
        let (f, m) = back.to_newton_and_newton_metres();
        assert_eq!(m, [-0.04, 0.005, 0.6]);
        assert_eq!(Wrench::from_newton_and_newton_metres(f, m), back);
    }

    #[test]
    fn axial_split_puts_the_force_at_the_weighted_centre() {
        // 1000 N, 70 % medial at x = -23.75, 30 % lateral at x = +23.75 (y = 2): one force of
        // -1000 N z at x = 0.7 * -23.75 + 0.3 * 23.75 = -9.5 mm, y = 2 mm; moment r x F =
        // (y F_z, -x F_z, 0) = (-2000, -9500, 0) N*mm.
        let w = Wrench::axial_split(
            1000.0,
            0.7,
            Vector3::new(-23.75, 2.0, 0.0),
            Vector3::new(23.75, 2.0, 0.0),
        )
        .unwrap();
        assert_eq!(w.force, Vector3::new(0.0, 0.0, -1000.0));
        assert!((w.moment - Vector3::new(-2000.0, -9500.0, 0.0)).norm() < 1e-9);
        assert!(Wrench::axial_split(1000.0, 1.5, Vector3::zeros(), Vector3::zeros()).is_err());
    }

    fn frame() -> FrameTargets {
        FrameTargets {
            loads: Wrench::from_newton_and_newton_metres([10.0, -40.0, -1500.0], [2.0, 5.0, -1.5]),
            coordinates: JointCoordinates::from_degrees_mm(30.0, 1.0, -4.0, 0.5, 2.0, 21.0),
        }
    }

    fn kind(c: &Control) -> &'static str {
        match c {
            Control::Displacement(_) => "D",
            Control::Load(_) => "L",
            Control::Tracked { .. } => "T",
            Control::Free => "free",
            Control::Fixed => "fixed",
        }
    }

    #[test]
    fn presets_follow_table_1_of_the_ldcs_paper() {
        // papers.md A, Table 1, in Dof::ALL order FE, AA, IE, ML, AP, SI.
        let f = frame();
        let expect = [
            (ScenarioPreset::Lc, ["D", "L", "L", "free", "L", "L"]),
            (ScenarioPreset::Dc, ["D", "L", "D", "free", "D", "L"]),
            (ScenarioPreset::Ldcs, ["D", "L", "T", "free", "T", "L"]),
            (
                ScenarioPreset::FreglyDisplacement,
                ["D", "D", "D", "D", "D", "D"],
            ),
            (ScenarioPreset::FreglyLoad, ["D", "L", "D", "L", "D", "L"]),
        ];
        for (preset, kinds) in expect {
            let s = preset.scenario(&f);
            let got: Vec<_> = s.controls().iter().map(kind).collect();
            assert_eq!(got, kinds, "{preset}");
            assert_eq!(preset.name().parse::<ScenarioPreset>().unwrap(), preset);
        }
        let s = Scenario::ldcs(&f);
        match s.control(Dof::Ap) {
            Control::Tracked {
                load,
                target,
                spring,
            } => {
                assert_eq!(*load, f.loads);
                assert_eq!(*target, f.coordinates.ap);
                assert_eq!(*spring, PowerLawSpring::ldcs_ap());
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            *Scenario::dc(&f).control(Dof::Ie),
            Control::Displacement(f.coordinates.ie)
        );
        assert!("xyz".parse::<ScenarioPreset>().is_err());
    }

    #[test]
    fn generalized_force_matches_virtual_work_of_a_moved_point() {
        // Independent check: the power of F at the femur-fixed point at the tibial origin plus
        // M . omega, with the point's velocity from central differences of the pose.
        let q = JointCoordinates::from_degrees_mm(40.0, 3.0, -6.0, 1.0, -2.0, 22.0);
        let w = Wrench::from_newton_and_newton_metres([15.0, -30.0, -900.0], [3.0, -4.0, 2.0]);
        let g = w.generalized_force(&q.jacobian());
        let pose = q.to_pose();
        let x_f = pose.inverse() * nalgebra::Point3::origin();
        let h = 1e-6;
        for i in 0..6 {
            let mut qp = q.to_array();
            let mut qm = q.to_array();
            qp[i] += h;
            qm[i] -= h;
            let pp = JointCoordinates::from_array(qp).to_pose();
            let pm = JointCoordinates::from_array(qm).to_pose();
            let vel = ((pp * x_f) - (pm * x_f)) / (2.0 * h);
            // omega from dR R^T (skew part).
            let dr = (pp.rotation.to_rotation_matrix().into_inner()
                - pm.rotation.to_rotation_matrix().into_inner())
                / (2.0 * h);
            let s = dr * pose.rotation.to_rotation_matrix().into_inner().transpose();
            let omega = Vector3::new(s[(2, 1)], s[(0, 2)], s[(1, 0)]);
            let reference = w.force.dot(&vel) + w.moment.dot(&omega);
            // Central differences, truncation ~h^2 and rounding ~1e-16 * 1e4 / 1e-6 = 1e-6.
            assert!(
                (g[i] - reference).abs() < 1e-4,
                "{i}: {} vs {reference}",
                g[i]
            );
        }
        // A pure axial force: generalized SI force is F_z exactly (e3 = z).
        let axial = Wrench::new(Vector3::new(0.0, 0.0, -1000.0), Vector3::zeros());
        assert_eq!(axial.generalized_force(&q.jacobian())[5], -1000.0);
    }

    #[test]
    fn force_at_point_moves_the_force_to_the_origin() {
        let w =
            Wrench::force_at_point(Vector3::new(0.0, 0.0, -100.0), Vector3::new(20.0, 5.0, 0.0));
        // r x F = (5 * -100 - 0, 0 - 20 * -100, 0) = (-500, 2000, 0) N*mm.
        assert_eq!(w.moment, Vector3::new(-500.0, 2000.0, 0.0));
    }
}
