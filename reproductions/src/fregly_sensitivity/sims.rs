//! The simulations of the study: the cases, how each builds its frames, and the series each
//! gives back (through arthro-scenarios' trial driver and `simulate_batch`).

use arthro::contact::AnyLaw;
use arthro::data::{CanonicalChannel, Trial};
use arthro::geometry::{Dof, JointCoordinates};
use arthro::scenarios::{
    Control, DriverOptions, FrameStatus, FrameTargets, JointModel, Scenario, ScenarioBuilder,
    ScenarioError, Series, SimulatedTrial, TrialJob, Wrench, simulate_batch,
};

use crate::Error;
use crate::study::{SimulationFailure, series};

/// The DOFs of Tables 1 and 2 in the paper's row order, with their row labels (AA is VV).
pub const TABLE12_DOFS: [(&str, Dof); 6] = [
    ("AP", Dof::Ap),
    ("SI", Dof::Si),
    ("ML", Dof::Ml),
    ("VV", Dof::Aa),
    ("IE", Dof::Ie),
    ("FE", Dof::Fe),
];

/// The prescribed DOFs of Table 3 in the paper's row order.
pub const TABLE3_DOFS: [(&str, Dof); 3] = [("AP", Dof::Ap), ("IE", Dof::Ie), ("FE", Dof::Fe)];

/// The constant medial-lateral splits of Table 4: (label, medial fraction of the axial force).
pub const SPLITS: [(&str, f64); 2] = [("50-50", 0.5), ("70-30", 0.7)];

/// The offset magnitudes of analyses 1, 2 and 3 (mm or deg), papers.md B.
pub const OFFSETS: [f64; 3] = [0.1, 0.5, 0.5];

/// How the DOFs of a case are controlled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CaseControl {
    /// All six DOFs prescribed (analyses 1 and 2).
    Prescribed,
    /// AP, IE, FE prescribed; SI, AA, ML under the nominal loads (the nominal run, analysis 3).
    Loaded,
    /// As `Loaded`, with the axial force split at a constant medial fraction (analysis 4).
    Split(f64),
}

/// One simulation of the study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Analysis 1-4; 0 for the nominal simulation and for the zero-offset check.
    pub analysis: u8,
    /// Row label: `AP`, `SI`, `ML`, `VV`, `IE`, `FE`, `50-50`, `70-30`, `nominal`, `check`.
    pub label: &'static str,
    /// The offset DOF, if any.
    pub dof: Option<Dof>,
    /// Offset, mm or deg (signed); 0 without one.
    pub offset: f64,
    /// Control of the DOFs.
    pub control: CaseControl,
}

impl Case {
    /// The case's name in messages: `analysis 2 SI +0.5`.
    pub fn name(&self) -> String {
        match (self.analysis, self.dof) {
            (0, _) => self.label.to_string(),
            (_, Some(_)) => format!(
                "analysis {} {} {:+}",
                self.analysis, self.label, self.offset
            ),
            (_, None) => format!("analysis {} {}", self.analysis, self.label),
        }
    }

    /// The offset in the code's units (mm, or radians for rotations).
    fn offset_internal(&self) -> f64 {
        match self.dof {
            Some(d) if d.is_rotation() => self.offset.to_radians(),
            _ => self.offset,
        }
    }
}

/// The cases of analyses 1-4 in table order (for each DOF the - offset, then the +), and the
/// zero-offset check of the prescribed runs (it must give the nominal contact back).
pub fn study_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    for (a, &mag) in OFFSETS.iter().enumerate() {
        let analysis = a as u8 + 1;
        let (dofs, control): (&[(&'static str, Dof)], _) = if analysis < 3 {
            (&TABLE12_DOFS, CaseControl::Prescribed)
        } else {
            (&TABLE3_DOFS, CaseControl::Loaded)
        };
        for &(label, dof) in dofs {
            for sign in [-1.0, 1.0] {
                cases.push(Case {
                    analysis,
                    label,
                    dof: Some(dof),
                    offset: sign * mag,
                    control,
                });
            }
        }
    }
    for (label, fraction) in SPLITS {
        cases.push(Case {
            analysis: 4,
            label,
            dof: None,
            offset: 0.0,
            control: CaseControl::Split(fraction),
        });
    }
    cases.push(Case {
        analysis: 0,
        label: "check",
        dof: None,
        offset: 0.0,
        control: CaseControl::Prescribed,
    });
    cases
}

/// The nominal simulation's case.
pub const NOMINAL: Case = Case {
    analysis: 0,
    label: "nominal",
    dof: None,
    offset: 0.0,
    control: CaseControl::Loaded,
};

/// What a case's frames are built from.
pub(crate) struct Plan<'a> {
    /// The case.
    pub case: Case,
    /// Per frame: the coordinates the prescribed DOFs follow (before the offset).
    pub coordinates: &'a [JointCoordinates],
    /// Per frame: the loads of the load-controlled DOFs; empty when all DOFs are prescribed.
    pub loads: Vec<Wrench>,
}

impl ScenarioBuilder for Plan<'_> {
    fn build(&self, frame: usize, _targets: &FrameTargets) -> Result<Scenario, ScenarioError> {
        let none = Wrench::default();
        let load = if self.loads.is_empty() {
            Some(&none)
        } else {
            self.loads.get(frame)
        };
        let (Some(q), Some(w)) = (self.coordinates.get(frame), load) else {
            return Err(ScenarioError::InvalidParameter {
                name: "frame",
                value: frame as f64,
                reason: "beyond the nominal simulation",
            });
        };
        let mut q = *q;
        if let Some(dof) = self.case.dof {
            q.set(dof, q.get(dof) + self.case.offset_internal());
        }
        let targets = FrameTargets {
            loads: *w,
            coordinates: q,
        };
        Ok(match self.case.control {
            CaseControl::Prescribed => Scenario::new(q.to_array().map(Control::Displacement)),
            CaseControl::Loaded | CaseControl::Split(_) => Scenario::fregly_load(&targets),
        })
    }
}

/// Medial (0) and lateral (1) contact series of one simulation, per frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Contact {
    /// Compressive axial force of each side, N.
    pub force: [Vec<f64>; 2],
    /// Peak pressure of each side, MPa.
    pub pressure: [Vec<f64>; 2],
    /// Contact area of each side, mm^2.
    pub area: [Vec<f64>; 2],
    /// Whether the frame counts (it did not fail).
    pub valid: Vec<bool>,
}

impl Contact {
    /// The series of quantity `q` (0 force, 1 peak pressure, 2 area) on `side`.
    pub fn series(&self, q: usize, side: usize) -> &[f64] {
        match q {
            0 => &self.force[side],
            1 => &self.pressure[side],
            _ => &self.area[side],
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.valid.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.valid.is_empty()
    }
}

/// One simulation's outputs.
pub(crate) struct Run {
    pub case: Case,
    /// The driver's output (absent when the driver refused the job).
    pub output: Option<SimulatedTrial>,
    /// Contact series (empty when the driver refused the job).
    pub contact: Contact,
    /// Failed frames (0-based).
    pub failed: Vec<usize>,
    /// The failure, for the failure list (none when every frame counts).
    pub failure: Option<SimulationFailure>,
    /// Newton iterations in all.
    pub iterations: usize,
}

/// Whether a frame's outcome is a failure. With every DOF prescribed nothing is solved, so
/// "no contact" is a result (both sides lifted off, zero force), not a failure.
fn failed(case: &Case, outcome: &FrameStatus) -> bool {
    match outcome {
        FrameStatus::Converged => false,
        FrameStatus::NoContact => case.control != CaseControl::Prescribed,
        _ => true,
    }
}

/// The medial and lateral contact series of `sim`, frames that `valid` says count.
fn contact(sim: &SimulatedTrial, valid: Vec<bool>) -> Result<Contact, Error> {
    Ok(Contact {
        force: [
            series(sim, Series::ForceMedial)?,
            series(sim, Series::ForceLateral)?,
        ],
        pressure: [
            series(sim, Series::PeakPressureMedial)?,
            series(sim, Series::PeakPressureLateral)?,
        ],
        area: [
            series(sim, Series::AreaMedial)?,
            series(sim, Series::AreaLateral)?,
        ],
        valid,
    })
}

fn reduce(case: Case, frames: usize, result: Result<SimulatedTrial, ScenarioError>) -> Run {
    let sim = match result {
        Ok(s) => s,
        Err(e) => {
            return Run {
                case,
                output: None,
                contact: Contact::default(),
                failed: vec![0],
                failure: Some(SimulationFailure::not_run(case.name(), frames, &e)),
                iterations: 0,
            };
        }
    };
    let counts = |f: &arthro::scenarios::FrameReport| failed(&case, &f.status);
    let failed_frames: Vec<usize> = sim
        .frames
        .iter()
        .filter(|f| counts(f))
        .map(|f| f.frame)
        .collect();
    let mut failure = SimulationFailure::of_frames(case.name(), &sim, counts);
    let mut valid = vec![true; sim.frames.len()];
    for &k in &failed_frames {
        valid[k] = false;
    }
    let (contact, failed_frames) = match contact(&sim, valid) {
        Ok(c) => (c, failed_frames),
        // Never silently dropped: an unreadable output fails every frame of the run.
        Err(e) => {
            failure = Some(SimulationFailure::unreadable(case.name(), &sim, &e));
            (Contact::default(), (0..sim.frames.len()).collect())
        }
    };
    Run {
        case,
        iterations: sim.frames.iter().map(|f| f.iterations).sum(),
        output: Some(sim),
        contact,
        failed: failed_frames,
        failure,
    }
}

pub(crate) use crate::study::solver_options;

/// Runs `plans` on `trial` in parallel (arthro-scenarios' `simulate_batch`), in order.
pub(crate) fn run_batch(
    model: &JointModel<AnyLaw>,
    trial: &Trial,
    plans: &[Plan<'_>],
    start: Option<JointCoordinates>,
    what: &str,
    progress: bool,
) -> Vec<Run> {
    let jobs: Vec<TrialJob<'_, AnyLaw>> = plans
        .iter()
        .map(|p| TrialJob {
            name: p.case.name(),
            model,
            trial,
            scenario: p,
        })
        .collect();
    let bar = crate::study::progress_bar(jobs.len(), what, progress);
    let options = DriverOptions {
        solver: solver_options(),
        start,
    };
    let results = simulate_batch(&jobs, &options, &|| bar.inc(1));
    bar.finish_and_clear();
    plans
        .iter()
        .zip(results)
        .map(|(p, r)| reduce(p.case, trial.len(), r))
        .collect()
}

/// The coordinates per frame of a driver output (radians, mm). A frame without finite
/// coordinates (a model error) takes the previous frame's, or the next finite one's at the
/// start; such a frame is a failure of the run and is left out of every table.
pub(crate) fn coordinates_of(sim: &SimulatedTrial) -> Result<Vec<JointCoordinates>, Error> {
    let mut out: Vec<Option<JointCoordinates>> = sim
        .coordinates()
        .into_iter()
        .map(|q| q.to_array().iter().all(|x| x.is_finite()).then_some(q))
        .collect();
    let first = out.iter().flatten().next().copied().ok_or_else(|| {
        Error::Input("the nominal simulation has no frame with finite coordinates".into())
    })?;
    let mut last = first;
    for q in &mut out {
        match q {
            Some(v) => last = *v,
            None => *q = Some(last),
        }
    }
    Ok(out.into_iter().flatten().collect())
}

/// The "perfect measurement" trial the analyses run on: the nominal time base and metadata,
/// kinematics from `coordinates`, loads from `loads` (N, N*m), all finite.
pub(crate) fn measurement_trial(
    template: &Trial,
    coordinates: &[JointCoordinates],
    loads: &[Wrench],
) -> Result<Trial, Error> {
    let mut t = Trial::new(template.time_s().to_vec())?;
    t.metadata = template.metadata.clone();
    let rows: Vec<[f64; 12]> = coordinates
        .iter()
        .zip(loads)
        .map(|(q, w)| {
            let k = q.to_degrees_mm();
            [
                k[0],
                k[1],
                k[2],
                k[3],
                k[4],
                k[5],
                w.force.x,
                w.force.y,
                w.force.z,
                w.moment.x / 1e3,
                w.moment.y / 1e3,
                w.moment.z / 1e3,
            ]
        })
        .collect();
    for (i, c) in CanonicalChannel::ALL.into_iter().enumerate() {
        t = t.with_canonical(c, rows.iter().map(|r| r[i]).collect())?;
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_study_has_the_papers_32_simulations_and_a_check() {
        // papers.md B: 12 + 12 prescribed, 6 load-controlled with offsets, 2 splits.
        let cases = study_cases();
        let count = |a: u8| cases.iter().filter(|c| c.analysis == a).count();
        assert_eq!([count(1), count(2), count(3), count(4)], [12, 12, 6, 2]);
        assert_eq!(cases.len(), 33);
        assert!(
            cases
                .iter()
                .filter(|c| c.analysis == 2)
                .all(|c| c.offset.abs() == 0.5)
        );
    }

    #[test]
    fn a_plan_offsets_one_dof_in_its_unit() {
        let q = [JointCoordinates::from_degrees_mm(
            10.0, 0.0, 2.0, 0.0, -1.0, 40.0,
        )];
        let case = Case {
            analysis: 1,
            label: "FE",
            dof: Some(Dof::Fe),
            offset: 0.1,
            control: CaseControl::Prescribed,
        };
        let plan = Plan {
            case,
            coordinates: &q,
            loads: Vec::new(),
        };
        let s = plan.build(0, &FrameTargets::default()).unwrap();
        let Control::Displacement(fe) = *s.control(Dof::Fe) else {
            panic!("FE is not prescribed");
        };
        assert!((fe - 10.1f64.to_radians()).abs() < 1e-15);
        assert_eq!(*s.control(Dof::Si), Control::Displacement(40.0));
        assert!(s.unknowns().is_empty());
        assert!(plan.build(1, &FrameTargets::default()).is_err());
    }
}
