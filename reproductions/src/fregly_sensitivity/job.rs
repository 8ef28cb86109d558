//! The `fregly-sensitivity` command: inputs, the nominal simulation, the 32 analyses, outputs.

use std::path::PathBuf;
use std::time::Instant;

use arthro::contact::nalgebra::Vector3;
use arthro::geometry::JointCoordinates;
use arthro::scenarios::{Series, Wrench};

use super::inputs::{load_implant, measured_loads, nominal_input};
use super::report::{NominalSummary, render};
use super::sims::{
    CaseControl, NOMINAL, Plan, Run, coordinates_of, measurement_trial, run_batch, study_cases,
};
use super::{BatchTiming, FreglyImplant, Outcome, axial_at_cop, figures, tables};
use crate::Error;
use crate::implant::ElementSizes;
use crate::study::{SimulationFailure, series};

/// The command's settings (see `reproductions fregly-sensitivity --help`).
#[derive(Debug, Clone)]
pub struct Job {
    /// Output directory.
    pub out: PathBuf,
    /// Implant.
    pub implant: FreglyImplant,
    /// Trial directory (`DIR/measured` + `DIR/true`, or `DIR/*.csv`); `None`: datasets-synthetic.
    pub data: Option<PathBuf>,
    /// The trial to use (file stem); `None`: [`super::SYNTHETIC_TRIAL`] if present, else the
    /// first level-walking trial.
    pub trial: Option<String>,
    /// Reduced run: coarse mesh (same simulations).
    pub quick: bool,
    /// Progress bar on stderr.
    pub progress: bool,
}

fn timing(what: &str, runs: &[Run], wall_seconds: f64) -> BatchTiming {
    BatchTiming {
        what: what.to_string(),
        simulations: runs.len(),
        frames: runs.iter().map(|r| r.contact.len()).sum(),
        iterations: runs.iter().map(|r| r.iterations).sum(),
        wall_seconds,
    }
}

fn failures_of(runs: &[Run]) -> Vec<SimulationFailure> {
    runs.iter().filter_map(|r| r.failure.clone()).collect()
}

/// The force-weighted mean ML position (x, mm) of a side's centre of pressure over the
/// nominal run's valid frames: where analysis 4 puts that side's share of the axial force.
fn mean_cop_x(run: &Run, side: usize) -> Result<f64, Error> {
    let sim = run
        .output
        .as_ref()
        .ok_or_else(|| Error::Input("the nominal simulation did not run".into()))?;
    let x = series(sim, [Series::CopMedialMl, Series::CopLateralMl][side])?;
    let (mut sum, mut weight) = (0.0, 0.0);
    for ((x, f), ok) in x
        .iter()
        .zip(&run.contact.force[side])
        .zip(&run.contact.valid)
    {
        if *ok && *f > 0.0 && x.is_finite() {
            sum += f * x;
            weight += f;
        }
    }
    if weight > 0.0 {
        Ok(sum / weight)
    } else {
        Err(Error::Input(format!(
            "the nominal {} compartment is never in contact",
            ["medial", "lateral"][side]
        )))
    }
}

impl Job {
    /// Runs the study and writes its outputs into [`Job::out`].
    ///
    /// # Errors
    /// Unusable inputs (implant, trial), a nominal simulation that cannot be used, or writing
    /// the outputs. Failed simulations are not errors: they are in [`Outcome::failures`] and
    /// the report, and the tables use the frames that converged.
    pub fn run(&self) -> Result<Outcome, Error> {
        let started = Instant::now();
        let sizes = if self.quick {
            ElementSizes::COARSE
        } else {
            ElementSizes::PAPER
        };
        let implant = load_implant(&self.implant, sizes)?;
        let input = nominal_input(self.data.as_deref(), self.trial.as_deref())?;
        let measured = measured_loads(&input.trial)?;
        let loads: Vec<Wrench> = measured
            .axial_n
            .iter()
            .zip(&measured.cop_mm)
            .map(|(a, c)| axial_at_cop(*a, *c))
            .collect();
        let model = arthro::scenarios::JointModel::new(implant.model.clone());
        std::fs::create_dir_all(&self.out).map_err(|e| Error::io(&self.out, e))?;

        // 1. The nominal simulation.
        let trial_q: Vec<JointCoordinates> =
            measured.targets.iter().map(|t| t.coordinates).collect();
        let start = implant.start_si_mm.map(|si| JointCoordinates {
            si,
            aa: 0.0,
            ml: 0.0,
            ..trial_q[0]
        });
        let t0 = Instant::now();
        let nominal_plan = Plan {
            case: NOMINAL,
            coordinates: &trial_q,
            loads: loads.clone(),
        };
        let mut nominal = run_batch(
            &model,
            &input.trial,
            std::slice::from_ref(&nominal_plan),
            start,
            "nominal",
            self.progress,
        );
        let nominal = nominal.remove(0);
        let mut batches = vec![timing(
            "nominal",
            std::slice::from_ref(&nominal),
            t0.elapsed().as_secs_f64(),
        )];
        let mut failures = failures_of(std::slice::from_ref(&nominal));
        let Some(nominal_sim) = &nominal.output else {
            return Err(Error::Input(format!(
                "the nominal simulation could not run: {}",
                nominal
                    .failure
                    .as_ref()
                    .map(ToString::to_string)
                    .unwrap_or_default()
            )));
        };
        let nominal_q = coordinates_of(nominal_sim)?;
        let perfect = measurement_trial(&input.trial, &nominal_q, &loads)?;
        let split_x = [mean_cop_x(&nominal, 0)?, mean_cop_x(&nominal, 1)?];

        // 2. Analyses 1-4 (and the zero-offset check), in two batches for the timing.
        let plans: Vec<Plan<'_>> = study_cases()
            .into_iter()
            .map(|case| {
                let loads = match case.control {
                    CaseControl::Prescribed => Vec::new(),
                    CaseControl::Loaded => loads.clone(),
                    CaseControl::Split(medial) => measured
                        .axial_n
                        .iter()
                        .zip(&measured.cop_mm)
                        .map(|(a, c)| {
                            Wrench::axial_split(
                                *a,
                                medial,
                                Vector3::new(split_x[0], c[1], 0.0),
                                Vector3::new(split_x[1], c[1], 0.0),
                            )
                            .map_err(|e| Error::Input(e.to_string()))
                        })
                        .collect::<Result<_, _>>()?,
                };
                Ok(Plan {
                    case,
                    coordinates: &nominal_q,
                    loads,
                })
            })
            .collect::<Result<_, Error>>()?;
        let (prescribed, loaded): (Vec<Plan<'_>>, Vec<Plan<'_>>) = plans
            .into_iter()
            .partition(|p| p.case.control == CaseControl::Prescribed);
        let mut runs = Vec::new();
        for (what, batch) in [("analyses 1-2", prescribed), ("analyses 3-4", loaded)] {
            let t = Instant::now();
            let done = run_batch(&model, &perfect, &batch, None, what, self.progress);
            batches.push(timing(what, &done, t.elapsed().as_secs_f64()));
            failures.extend(failures_of(&done));
            runs.extend(done);
        }

        // 3. Outputs.
        let computed = tables::compute(&nominal.contact, &runs);
        let mut files = tables::write(&computed, &self.out)?;
        let path = self.out.join("nominal.csv");
        nominal_sim.output.write_csv_atomic(&path)?;
        files.push(path);
        files.extend(figures::draw(&nominal, &runs, &self.out)?);
        let mut summary = NominalSummary::new(
            &nominal,
            &runs,
            split_x,
            &implant.description,
            &input.provenance,
            &input.name,
            self.quick,
        );
        summary.uc_truth_on_cr =
            input.synthetic_truth && matches!(self.implant, FreglyImplant::CruciateRetaining);
        let simulations = 1 + runs.len();
        let wall_seconds = started.elapsed().as_secs_f64();
        files.push(crate::study::write_claims(
            &self.out,
            &super::report::conclusions(&computed),
        )?);
        let report = render(&computed, &summary, &failures, &batches, wall_seconds);
        files.push(crate::study::write_file(&self.out, "report.md", &report)?);
        Ok(Outcome {
            simulations,
            failures,
            timing: batches,
            wall_seconds,
            files,
        })
    }
}
