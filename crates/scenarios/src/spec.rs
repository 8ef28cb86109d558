//! Scenario specifications: how each DOF is controlled, independent of any frame's values, in
//! a form a scenario file can hold. A [`ScenarioSpec`] plus one frame's [`FrameTargets`]
//! gives that frame's [`Scenario`].
//!
//! In TOML (`arthro simulate --scenario FILE.toml`), one table per DOF:
//!
//! ```toml
//! fe = { control = "displacement" }
//! aa = { control = "load" }
//! ie = { control = "tracked", stiffness = 10.0, bound = 1.0 }   # N*m/deg, deg; exponent 7
//! ml = { control = "free" }
//! ap = { control = "tracked", stiffness = 280.0, bound = 1.0 }  # N/mm, mm
//! si = { control = "load" }
//! ```

use arthro_geometry::Dof;

use crate::control::{Control, FrameTargets, Scenario, ScenarioPreset};
use crate::error::ScenarioError;
use crate::spring::{LDCS_EXPONENT, PowerLawSpring};

/// How one DOF is controlled, before a frame supplies the values.
///
/// Reading one refuses keys the kind does not use (serde's `deny_unknown_fields` does not
/// reach the unit variants of an internally tagged enum, so the check is done here).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(
    tag = "control",
    rename_all = "kebab-case",
    deny_unknown_fields,
    try_from = "RawControl"
)]
pub enum ControlKind {
    /// Prescribed at the frame's measured coordinate.
    Displacement,
    /// Under the frame's measured loads.
    Load,
    /// Under the frame's measured loads, with a power-law spring to a tracking point at the
    /// frame's measured coordinate. Units as people write them: `stiffness` in N/mm and
    /// `bound` in mm for translations, N*m/deg and deg for rotations; `exponent` defaults to
    /// the LDCS value 7.
    Tracked {
        /// Spring stiffness at the bound (N/mm or N*m/deg).
        stiffness: f64,
        /// Bound (mm or deg).
        bound: f64,
        /// Exponent `m` of `F = k |D/a|^m D`.
        exponent: f64,
    },
    /// No load.
    Free,
    /// Held at the previous frame's value.
    Fixed,
}

/// A DOF's table as written in a scenario file, checked into a [`ControlKind`].
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControl {
    control: String,
    stiffness: Option<f64>,
    bound: Option<f64>,
    exponent: Option<f64>,
}

impl TryFrom<RawControl> for ControlKind {
    type Error = String;

    fn try_from(r: RawControl) -> Result<Self, String> {
        let simple = match r.control.as_str() {
            "displacement" => Some(ControlKind::Displacement),
            "load" => Some(ControlKind::Load),
            "free" => Some(ControlKind::Free),
            "fixed" => Some(ControlKind::Fixed),
            "tracked" => None,
            other => {
                return Err(format!(
                    "unknown control {other:?}, expected one of displacement, load, tracked, free, fixed"
                ));
            }
        };
        if let Some(kind) = simple {
            for (key, v) in [
                ("stiffness", r.stiffness),
                ("bound", r.bound),
                ("exponent", r.exponent),
            ] {
                if v.is_some() {
                    return Err(format!(
                        "key `{key}` does not apply to control {:?} (only to \"tracked\")",
                        r.control
                    ));
                }
            }
            return Ok(kind);
        }
        let (Some(stiffness), Some(bound)) = (r.stiffness, r.bound) else {
            return Err("control \"tracked\" needs `stiffness` and `bound`".into());
        };
        let exponent = r.exponent.unwrap_or(LDCS_EXPONENT);
        // The spring's own checks, at reading time so that the error points at the file.
        PowerLawSpring::new(stiffness, bound, exponent).map_err(|e| e.to_string())?;
        Ok(ControlKind::Tracked {
            stiffness,
            bound,
            exponent,
        })
    }
}

impl ControlKind {
    /// This DOF's control for one frame.
    pub fn control(&self, dof: Dof, frame: &FrameTargets) -> Result<Control, ScenarioError> {
        Ok(match *self {
            ControlKind::Displacement => Control::Displacement(frame.coordinates.get(dof)),
            ControlKind::Load => Control::Load(frame.loads),
            ControlKind::Tracked {
                stiffness,
                bound,
                exponent,
            } => {
                let spring = if dof.is_rotation() {
                    // N*m/deg -> N*mm/rad; deg -> rad.
                    PowerLawSpring::new(
                        stiffness * 1000.0 / 1f64.to_radians(),
                        bound.to_radians(),
                        exponent,
                    )?
                } else {
                    PowerLawSpring::new(stiffness, bound, exponent)?
                };
                Control::Tracked {
                    load: frame.loads,
                    target: frame.coordinates.get(dof),
                    spring,
                }
            }
            ControlKind::Free => Control::Free,
            ControlKind::Fixed => Control::Fixed,
        })
    }
}

/// One [`ControlKind`] per DOF.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Flexion-extension.
    pub fe: ControlKind,
    /// Adduction-abduction.
    pub aa: ControlKind,
    /// Internal-external rotation.
    pub ie: ControlKind,
    /// Medio-lateral translation.
    pub ml: ControlKind,
    /// Anterior-posterior translation.
    pub ap: ControlKind,
    /// Superior-inferior translation.
    pub si: ControlKind,
}

impl ScenarioSpec {
    /// The kinds in `Dof::ALL` order.
    pub fn kinds(&self) -> [ControlKind; 6] {
        [self.fe, self.aa, self.ie, self.ml, self.ap, self.si]
    }

    /// The scenario of one frame.
    pub fn scenario(&self, frame: &FrameTargets) -> Result<Scenario, ScenarioError> {
        let kinds = self.kinds();
        let mut controls = [Control::Free; 6];
        for dof in Dof::ALL {
            controls[dof.index()] = kinds[dof.index()].control(dof, frame)?;
        }
        Ok(Scenario::new(controls))
    }

    /// The specification of a preset.
    pub fn preset(preset: ScenarioPreset) -> Self {
        use ControlKind::*;
        let ldcs_ap = Tracked {
            stiffness: crate::spring::LDCS_AP_STIFFNESS_N_PER_MM,
            bound: crate::spring::LDCS_AP_BOUND_MM,
            exponent: LDCS_EXPONENT,
        };
        let ldcs_ie = Tracked {
            stiffness: crate::spring::LDCS_IE_STIFFNESS_NM_PER_DEG,
            bound: crate::spring::LDCS_IE_BOUND_DEG,
            exponent: LDCS_EXPONENT,
        };
        let (fe, aa, ie, ml, ap, si) = match preset {
            ScenarioPreset::Lc => (Displacement, Load, Load, Free, Load, Load),
            ScenarioPreset::Dc => (Displacement, Load, Displacement, Free, Displacement, Load),
            ScenarioPreset::Ldcs => (Displacement, Load, ldcs_ie, Free, ldcs_ap, Load),
            ScenarioPreset::FreglyDisplacement => (
                Displacement,
                Displacement,
                Displacement,
                Displacement,
                Displacement,
                Displacement,
            ),
            ScenarioPreset::FreglyLoad => {
                (Displacement, Load, Displacement, Load, Displacement, Load)
            }
        };
        Self {
            fe,
            aa,
            ie,
            ml,
            ap,
            si,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Wrench;
    use arthro_geometry::JointCoordinates;

    fn frame() -> FrameTargets {
        FrameTargets {
            loads: Wrench::from_newton_and_newton_metres([3.0, -20.0, -900.0], [1.0, 2.0, -0.5]),
            coordinates: JointCoordinates::from_degrees_mm(25.0, 1.0, -3.0, 0.4, 1.5, 20.0),
        }
    }

    #[test]
    fn preset_specs_give_the_preset_scenarios() {
        let f = frame();
        for p in [
            ScenarioPreset::Lc,
            ScenarioPreset::Dc,
            ScenarioPreset::Ldcs,
            ScenarioPreset::FreglyDisplacement,
            ScenarioPreset::FreglyLoad,
        ] {
            let s = ScenarioSpec::preset(p).scenario(&f).unwrap();
            let reference = p.scenario(&f);
            for dof in Dof::ALL {
                match (s.control(dof), reference.control(dof)) {
                    (
                        Control::Tracked {
                            load,
                            target,
                            spring,
                        },
                        Control::Tracked {
                            load: l2,
                            target: t2,
                            spring: s2,
                        },
                    ) => {
                        assert_eq!((load, target), (l2, t2));
                        // The unit conversion N*m/deg -> N*mm/rad is done in two ways
                        // (here and in PowerLawSpring::ldcs_ie): equal to rounding.
                        assert!((spring.stiffness() / s2.stiffness() - 1.0).abs() < 1e-14);
                        assert!((spring.bound() / s2.bound() - 1.0).abs() < 1e-14);
                        assert_eq!(spring.exponent(), s2.exponent());
                    }
                    (a, b) => assert_eq!(a, b, "{p} {dof:?}"),
                }
            }
        }
    }

    #[test]
    fn a_toml_scenario_file_parses() {
        let text = r#"
            fe = { control = "displacement" }
            aa = { control = "load" }
            ie = { control = "tracked", stiffness = 10.0, bound = 1.0 }
            ml = { control = "free" }
            ap = { control = "tracked", stiffness = 280.0, bound = 1.0 }
            si = { control = "load" }
        "#;
        let spec: ScenarioSpec = toml::from_str(text).unwrap();
        assert_eq!(spec, ScenarioSpec::preset(ScenarioPreset::Ldcs));
        let bad = text.replace("free", "loose");
        assert!(toml::from_str::<ScenarioSpec>(&bad).is_err());
        let f = frame();
        let invalid = ScenarioSpec {
            ap: ControlKind::Tracked {
                stiffness: 280.0,
                bound: 0.0,
                exponent: 7.0,
            },
            ..spec
        };
        assert!(invalid.scenario(&f).is_err());
    }
}
