//! The driver's output: the per-frame [`FrameReport`], the [`Series`] of a
//! [`SimulatedTrial`] and the rows of its output [`Trial`].

use arthro_contact::{CompartmentResult, ContactResult};
use arthro_data::{CanonicalChannel, Trial};
use arthro_geometry::{Dof, JointCoordinates};

use crate::error::ScenarioError;
use crate::solver::{FrameSolution, FrameStatus};

/// Names of the output channels beyond the twelve canonical ones.
pub mod channels {
    /// Centre of pressure of the whole insert, y (anterior), mm.
    pub const COP_AP: &str = "cop_ap_mm";
    /// Centre of pressure of the whole insert, x (lateral), mm.
    pub const COP_ML: &str = "cop_ml_mm";
    /// Medial centre of pressure, y, mm.
    pub const COP_MEDIAL_AP: &str = "cop_medial_ap_mm";
    /// Medial centre of pressure, x, mm.
    pub const COP_MEDIAL_ML: &str = "cop_medial_ml_mm";
    /// Lateral centre of pressure, y, mm.
    pub const COP_LATERAL_AP: &str = "cop_lateral_ap_mm";
    /// Lateral centre of pressure, x, mm.
    pub const COP_LATERAL_ML: &str = "cop_lateral_ml_mm";
    /// Compressive axial contact force of the whole insert, `-F_z`, N.
    pub const FORCE_AXIAL: &str = "force_axial_N";
    /// Compressive axial force of the medial compartment, N.
    pub const FORCE_MEDIAL: &str = "force_medial_N";
    /// Compressive axial force of the lateral compartment, N.
    pub const FORCE_LATERAL: &str = "force_lateral_N";
    /// Contact area of the whole insert, mm^2.
    pub const AREA: &str = "area_mm2";
    /// Medial contact area, mm^2.
    pub const AREA_MEDIAL: &str = "area_medial_mm2";
    /// Lateral contact area, mm^2.
    pub const AREA_LATERAL: &str = "area_lateral_mm2";
    /// Peak pressure of the whole insert, MPa.
    pub const PEAK_PRESSURE: &str = "peak_pressure_MPa";
    /// Medial peak pressure, MPa.
    pub const PEAK_PRESSURE_MEDIAL: &str = "peak_pressure_medial_MPa";
    /// Lateral peak pressure, MPa.
    pub const PEAK_PRESSURE_LATERAL: &str = "peak_pressure_lateral_MPa";
    /// AP tracking-spring force, N.
    pub const SPRING_AP: &str = "spring_ap_N";
    /// IE tracking-spring moment, N*m.
    pub const SPRING_IE: &str = "spring_ie_Nm";
    /// Frame status code: 0 converged, 1 not converged, 2 no contact, 3 model error.
    pub const STATUS: &str = "status";
    /// Newton iterations of the frame.
    pub const ITERATIONS: &str = "iterations";
    /// Largest residual over its tolerance (at most 1 when converged).
    pub const RESIDUAL_RATIO: &str = "residual_ratio";

    /// The output channel of the ligament called `name`: `ligament_<name>_N` (tension, N).
    pub fn ligament(name: &str) -> String {
        format!("ligament_{name}_N")
    }
}

/// One series of the driver's output, addressed by what it is rather than by its channel
/// name ([`Series::name`] gives the name of its column in [`SimulatedTrial::output`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Series {
    /// A canonical kinematic (deg, mm) or load channel (N, N*m): the model's coordinates and
    /// the contact wrench at the tibial origin.
    Canonical(CanonicalChannel),
    /// Centre of pressure of the whole insert, y (anterior), mm.
    CopAp,
    /// Centre of pressure of the whole insert, x (lateral), mm.
    CopMl,
    /// Medial centre of pressure, y, mm (NaN without medial contact).
    CopMedialAp,
    /// Medial centre of pressure, x, mm.
    CopMedialMl,
    /// Lateral centre of pressure, y, mm (NaN without lateral contact).
    CopLateralAp,
    /// Lateral centre of pressure, x, mm.
    CopLateralMl,
    /// Compressive axial contact force of the whole insert, `-F_z`, N.
    ForceAxial,
    /// Compressive axial force of the medial compartment, N.
    ForceMedial,
    /// Compressive axial force of the lateral compartment, N.
    ForceLateral,
    /// Contact area of the whole insert, mm^2.
    Area,
    /// Medial contact area, mm^2.
    AreaMedial,
    /// Lateral contact area, mm^2.
    AreaLateral,
    /// Peak pressure of the whole insert, MPa.
    PeakPressure,
    /// Medial peak pressure, MPa.
    PeakPressureMedial,
    /// Lateral peak pressure, MPa.
    PeakPressureLateral,
    /// AP tracking-spring force, N (0 where AP is not tracked).
    SpringAp,
    /// IE tracking-spring moment, N*m (0 where IE is not tracked).
    SpringIe,
    /// Frame status code ([`FrameStatus::code`]).
    Status,
    /// Newton iterations of the frame.
    Iterations,
    /// Largest residual over its tolerance (at most 1 when converged).
    ResidualRatio,
}

impl Series {
    /// The contact and spring series, in output order (after the twelve canonical channels,
    /// before the ligaments).
    pub const CONTACT: [Series; 17] = [
        Series::CopAp,
        Series::CopMl,
        Series::CopMedialAp,
        Series::CopMedialMl,
        Series::CopLateralAp,
        Series::CopLateralMl,
        Series::ForceAxial,
        Series::ForceMedial,
        Series::ForceLateral,
        Series::Area,
        Series::AreaMedial,
        Series::AreaLateral,
        Series::PeakPressure,
        Series::PeakPressureMedial,
        Series::PeakPressureLateral,
        Series::SpringAp,
        Series::SpringIe,
    ];

    /// The solver's series, last in the output: status, iterations, residual ratio.
    pub const SOLVER: [Series; 3] = [Series::Status, Series::Iterations, Series::ResidualRatio];

    /// The name of the series' column in the output trial (and its CSV header), for example
    /// `cop_ap_mm`.
    pub fn name(self) -> &'static str {
        use channels::*;
        match self {
            Series::Canonical(c) => c.name(),
            Series::CopAp => COP_AP,
            Series::CopMl => COP_ML,
            Series::CopMedialAp => COP_MEDIAL_AP,
            Series::CopMedialMl => COP_MEDIAL_ML,
            Series::CopLateralAp => COP_LATERAL_AP,
            Series::CopLateralMl => COP_LATERAL_ML,
            Series::ForceAxial => FORCE_AXIAL,
            Series::ForceMedial => FORCE_MEDIAL,
            Series::ForceLateral => FORCE_LATERAL,
            Series::Area => AREA,
            Series::AreaMedial => AREA_MEDIAL,
            Series::AreaLateral => AREA_LATERAL,
            Series::PeakPressure => PEAK_PRESSURE,
            Series::PeakPressureMedial => PEAK_PRESSURE_MEDIAL,
            Series::PeakPressureLateral => PEAK_PRESSURE_LATERAL,
            Series::SpringAp => SPRING_AP,
            Series::SpringIe => SPRING_IE,
            Series::Status => STATUS,
            Series::Iterations => ITERATIONS,
            Series::ResidualRatio => RESIDUAL_RATIO,
        }
    }
}

/// The solver's report of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameReport {
    /// 0-based frame index.
    pub frame: usize,
    /// The frame's time, s.
    pub time_s: f64,
    /// How the frame ended.
    pub status: FrameStatus,
    /// Newton iterations used.
    pub iterations: usize,
    /// The unknown DOF with the largest residual relative to its tolerance.
    pub worst_dof: Dof,
    /// That residual, N or N*mm (NaN after a model error).
    pub worst_residual: f64,
    /// That residual over its tolerance (at most 1 when converged; NaN after a model error).
    pub residual_ratio: f64,
}

impl std::fmt::Display for FrameReport {
    /// `frame 12 (t = 0.12 s): not converged after 200 iterations, largest residual 1.234e0 in
    /// SI` (N or N*mm).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "frame {} (t = {} s): {} after {} iterations, largest residual {:.3e} in {}",
            self.frame,
            self.time_s,
            self.status,
            self.iterations,
            self.worst_residual,
            self.worst_dof.name()
        )
    }
}

/// A simulated trial: the output [`Trial`] and one [`FrameReport`] per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedTrial {
    /// The trial's name (in error messages).
    pub name: String,
    /// The output channels (see the module documentation), one row per input frame.
    pub output: Trial,
    /// Per-frame solver reports, in frame order.
    pub frames: Vec<FrameReport>,
}

impl SimulatedTrial {
    /// The values of `series`, one per frame (see [`Series`] for units). Empty only if the
    /// series was removed from [`SimulatedTrial::output`] after the run.
    pub fn series(&self, series: Series) -> &[f64] {
        self.output.values(series.name()).unwrap_or(&[])
    }

    /// The tension of the model's ligament called `name`, N, one per frame; `None` when the
    /// model has no such ligament.
    pub fn ligament_tension(&self, name: &str) -> Option<&[f64]> {
        self.output.values(&channels::ligament(name))
    }

    /// The joint coordinates the model ends at, one per frame (radians, mm; NaN after a model
    /// error).
    pub fn coordinates(&self) -> Vec<JointCoordinates> {
        let cols: Vec<&[f64]> = CanonicalChannel::ALL[..6]
            .iter()
            .map(|c| self.series(Series::Canonical(*c)))
            .collect();
        (0..self.frames.len())
            .map(|k| {
                let v = |i: usize| cols[i].get(k).copied().unwrap_or(f64::NAN);
                JointCoordinates::from_degrees_mm(v(0), v(1), v(2), v(3), v(4), v(5))
            })
            .collect()
    }

    /// The frames that did not converge, in frame order.
    pub fn failures(&self) -> Vec<&FrameReport> {
        self.frames
            .iter()
            .filter(|f| !f.status.is_converged())
            .collect()
    }

    /// Whether every frame converged.
    pub fn all_converged(&self) -> bool {
        self.frames.iter().all(|f| f.status.is_converged())
    }

    /// This trial if every frame converged, else [`ScenarioError::TrialFailed`] naming the trial,
    /// the number of failed frames and the first one's index, time, status, worst DOF and
    /// residual.
    pub fn require_all_converged(self) -> Result<Self, ScenarioError> {
        let failures = self.failures();
        let Some(first) = failures.first() else {
            return Ok(self);
        };
        Err(ScenarioError::TrialFailed {
            trial: self.name.clone(),
            failed: failures.len(),
            frames: self.frames.len(),
            frame: first.frame,
            time_s: first.time_s,
            status: first.status.to_string(),
            dof: first.worst_dof.name(),
            residual: first.worst_residual,
        })
    }
}

/// The output channel names in row order, for `ligaments` named ligaments.
pub(super) fn output_names(ligaments: &[String]) -> Vec<String> {
    let mut names: Vec<String> = CanonicalChannel::ALL
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    names.extend(Series::CONTACT.iter().map(|s| s.name().to_string()));
    names.extend(ligaments.iter().map(|l| channels::ligament(l)));
    names.extend(Series::SOLVER.iter().map(|s| s.name().to_string()));
    names
}

fn cop(c: &CompartmentResult) -> [f64; 2] {
    c.cop.map_or([f64::NAN; 2], |p| [p.y, p.x])
}

/// One output row of a solved frame, in [`output_names`] order.
pub(super) fn row(
    sol: &FrameSolution,
    contact: &ContactResult,
    ligament_forces: &[f64],
) -> Vec<f64> {
    let mut r = Vec::with_capacity(32 + ligament_forces.len());
    r.extend(sol.coordinates.to_degrees_mm());
    let (force_n, moment_nm) = contact.wrench.to_newton_and_newton_metres();
    r.extend(force_n);
    r.extend(moment_nm);
    r.extend(cop(&contact.total));
    r.extend(cop(&contact.medial));
    r.extend(cop(&contact.lateral));
    for c in [&contact.total, &contact.medial, &contact.lateral] {
        r.push(c.axial_force());
    }
    for c in [&contact.total, &contact.medial, &contact.lateral] {
        r.push(c.area);
    }
    for c in [&contact.total, &contact.medial, &contact.lateral] {
        r.push(c.peak_pressure);
    }
    r.push(sol.spring_load[Dof::Ap.index()]);
    r.push(sol.spring_load[Dof::Ie.index()] / 1000.0);
    r.extend_from_slice(ligament_forces);
    r
}
