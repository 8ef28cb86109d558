//! One simulation: a filtered trial under one preset, through arthro-scenarios' trial driver
//! (its batch runner), reduced to the series the study uses.

use arthro::data::CanonicalChannel;
use arthro::scenarios::{DriverOptions, ScenarioError, Series, SimulatedTrial};

use crate::study::solver_options;

/// The per-frame outputs of one simulation (public units: deg, mm, N, N*m).
#[derive(Debug, Clone, Default)]
pub(crate) struct Simulated {
    /// Canonical kinematics and loads, in [`CanonicalChannel::ALL`] order: one series each.
    pub channels: Vec<Vec<f64>>,
    /// AP centre of pressure of the whole insert, mm.
    pub cop_ap_mm: Vec<f64>,
    /// LDCS spring load in AP (N) and IE (N*m) per frame (zero for LC and DC).
    pub spring_ap_n: Vec<f64>,
    /// See `spring_ap_n`.
    pub spring_ie_nm: Vec<f64>,
    /// Frames solved (the length of every series).
    pub frames: usize,
    /// Newton iterations in all.
    pub iterations: usize,
}

/// The first frame that failed, for the failure list.
#[derive(Debug, Clone)]
pub(crate) struct Failure {
    pub frame: usize,
    pub message: String,
}

/// The driver's settings of every simulation of the study.
pub(crate) fn driver_options() -> DriverOptions {
    DriverOptions {
        solver: solver_options(),
        start: None,
    }
}

/// One simulation of a preset over a trial (right knee, filtered), from arthro-scenarios'
/// batch runner, reduced to the study's series. A simulation with any frame that did not
/// converge is a [`Failure`] naming the first such frame.
pub(crate) fn reduce(result: Result<SimulatedTrial, ScenarioError>) -> Result<Simulated, Failure> {
    let sim = result.map_err(|e| Failure {
        frame: 0,
        message: e.to_string(),
    })?;
    let failed = sim.failures();
    if let Some(f) = failed.first() {
        return Err(Failure {
            frame: f.frame,
            message: format!(
                "{} after {} iterations, largest residual {:.3e} in {} ({} failed frames in all)",
                f.status,
                f.iterations,
                f.worst_residual,
                f.worst_dof.name(),
                failed.len()
            ),
        });
    }
    let series = |s: Series| sim.series(s).to_vec();
    let channels = CanonicalChannel::ALL
        .iter()
        .map(|c| series(Series::Canonical(*c)))
        .collect();
    Ok(Simulated {
        frames: sim.frames.len(),
        iterations: sim.frames.iter().map(|f| f.iterations).sum(),
        cop_ap_mm: series(Series::CopAp),
        spring_ap_n: series(Series::SpringAp),
        spring_ie_nm: series(Series::SpringIe),
        channels,
    })
}
