//! One simulation: a filtered trial under one preset, through arthro-scenarios' trial driver
//! (its batch runner), reduced to the series the study uses.

use arthro::data::CanonicalChannel;
use arthro::scenarios::{DriverOptions, ScenarioError, Series, SimulatedTrial};

use crate::study::{SimulationFailure, series, solver_options};

/// The per-frame outputs of one simulation (public units: deg, mm, N, N*m); what a shard
/// stores of each simulation (`crate::study::shard`, values as bits).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Simulated {
    /// Canonical kinematics and loads, in [`CanonicalChannel::ALL`] order: one series each.
    #[serde(with = "crate::study::shard::bits::vecs")]
    pub channels: Vec<Vec<f64>>,
    /// AP centre of pressure of the whole insert, mm.
    #[serde(with = "crate::study::shard::bits::vec")]
    pub cop_ap_mm: Vec<f64>,
    /// LDCS spring load in AP (N) and IE (N*m) per frame (zero for LC and DC).
    #[serde(with = "crate::study::shard::bits::vec")]
    pub spring_ap_n: Vec<f64>,
    /// See `spring_ap_n`.
    #[serde(with = "crate::study::shard::bits::vec")]
    pub spring_ie_nm: Vec<f64>,
    /// Frames solved (the length of every series).
    pub frames: usize,
    /// Newton iterations in all.
    pub iterations: usize,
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
/// converge, or whose output lacks a series, is a [`SimulationFailure`] named `name`.
pub(crate) fn reduce(
    name: String,
    frames: usize,
    result: Result<SimulatedTrial, ScenarioError>,
) -> Result<Simulated, SimulationFailure> {
    let sim = result.map_err(|e| SimulationFailure::not_run(name.clone(), frames, &e))?;
    if let Some(f) = SimulationFailure::of_unconverged(name.clone(), &sim) {
        return Err(f);
    }
    let read = || -> Result<Simulated, crate::Error> {
        Ok(Simulated {
            frames: sim.frames.len(),
            iterations: sim.frames.iter().map(|f| f.iterations).sum(),
            cop_ap_mm: series(&sim, Series::CopAp)?,
            spring_ap_n: series(&sim, Series::SpringAp)?,
            spring_ie_nm: series(&sim, Series::SpringIe)?,
            channels: CanonicalChannel::ALL
                .iter()
                .map(|c| series(&sim, Series::Canonical(*c)))
                .collect::<Result<_, _>>()?,
        })
    };
    read().map_err(|e| SimulationFailure::unreadable(name, &sim, &e))
}
