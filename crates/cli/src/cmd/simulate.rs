//! `arthro simulate`: a trial, frame by frame, on a joint model under a control scenario.
//!
//! The model file is arthro-scenarios' `JointModelSpec` (TOML: the implant, a parametric preset
//! or two STL files with their unit, layer thickness and placement; the pressure law and its
//! parameters; optional ligaments and starting pose; `docs/joint-model.md`); the scenario is a
//! preset name or a scenario file (arthro-scenarios' `ScenarioSpec`). Complete examples of both
//! are in `docs/simulate.md`. The output is written atomically; failed frames are written too, marked
//! in the `status` column, listed on stderr, and make the exit status non-zero.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use arthro_contact::{AnyLaw, Friction};
use arthro_data::Trial;
use arthro_data::vtk::{PvdEntry, write_pvd};
use arthro_geometry::TriMesh;
use arthro_scenarios::driver::channels;
use arthro_scenarios::model_spec::BuildFailure;
use arthro_scenarios::{
    BuildOptions, BuiltJointModel, DriverOptions, JointModel, JointModelSpec, ModelSpecError,
    ScenarioBuilder, ScenarioPreset, ScenarioSpec, SimulatedTrial, simulate_trial,
};

/// Arguments of `arthro simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Joint model file (TOML: implant, pressure law, ligaments; the format is in
    /// docs/joint-model.md, examples in docs/simulate.md).
    #[arg(long, value_name = "MODEL.toml")]
    model: PathBuf,
    /// Input trial (canonical CSV: time_s and the twelve canonical channels).
    #[arg(long, value_name = "TRIAL.csv")]
    trial: PathBuf,
    /// Control scenario: lc, dc, ldcs, fregly-displacement, fregly-load, or a scenario file
    /// (TOML, one control per DOF).
    #[arg(long, value_name = "lc|dc|ldcs|SCENARIO.toml")]
    scenario: String,
    /// Output trial (CSV), written atomically.
    #[arg(short = 'o', long, value_name = "OUT.csv")]
    output: PathBuf,
    /// Accept STL meshes whose largest bounding-box extent lies outside 5 mm - 0.5 m (by
    /// default such a size means the wrong `unit` in the model file and is refused).
    #[arg(long)]
    allow_any_size: bool,
    /// Coulomb friction coefficient of the contact (regularised, arthro-contact's `Friction`);
    /// overrides the model file's `[contact] friction`. Frictionless by default.
    #[arg(long, value_name = "MU")]
    friction: Option<f64>,
    /// Also write a pressure map of every converged frame into DIR (created if missing):
    /// `frame_NNNNN.vtp` (the insert with `pressure_MPa`, `depth_mm`, `in_window` per triangle)
    /// and `frame_NNNNN_femur.vtp` (the femur at the frame's pose), in the model's tibial frame
    /// (mm; a left-knee trial's maps are of the mirrored, right-knee model), and
    /// `pressure_maps.pvd`, the time series ParaView opens.
    #[arg(long, value_name = "DIR")]
    pressure_maps: Option<PathBuf>,
}

/// Builds the joint model and the optional start of a model file (arthro-scenarios'
/// `JointModelSpec`; STL paths are relative to the file's folder).
fn load_model(path: &Path, allow_any_size: bool) -> anyhow::Result<BuiltJointModel> {
    let built = JointModelSpec::load(path, &BuildOptions { allow_any_size }).map_err(|e| {
        let size = matches!(
            &e,
            ModelSpecError::Build { source, .. } if matches!(**source, BuildFailure::Mesh { .. })
        );
        if size {
            anyhow::anyhow!("{e} (pass --allow-any-size if the size is intended)")
        } else {
            anyhow::Error::new(e)
        }
    })?;
    Ok(built)
}

/// A preset name, or else a scenario file.
fn load_scenario(arg: &str) -> anyhow::Result<Box<dyn ScenarioBuilder>> {
    if let Ok(p) = arg.parse::<ScenarioPreset>() {
        return Ok(Box::new(p));
    }
    let path = Path::new(arg);
    if !path.exists() {
        bail!(
            "scenario {arg:?} is neither a preset (lc, dc, ldcs, fregly-displacement, fregly-load) nor an existing file"
        );
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the scenario file {}", path.display()))?;
    let spec: ScenarioSpec =
        toml::from_str(&text).with_context(|| format!("scenario file {}", path.display()))?;
    Ok(Box::new(spec))
}

/// Output channels that are x components (change sign when a left knee is mirrored back).
const ODD_OUTPUTS: [&str; 4] = [
    channels::COP_ML,
    channels::COP_MEDIAL_ML,
    channels::COP_LATERAL_ML,
    channels::SPRING_IE,
];

/// The time series of `--pressure-maps`.
const PVD_NAME: &str = "pressure_maps.pvd";

/// Writes the pressure map of every converged frame of `sim` into `dir` and the `.pvd` series
/// of them; returns how many frames were written.
fn write_maps(
    dir: &Path,
    model: &JointModel<AnyLaw>,
    femur: &TriMesh,
    insert: &TriMesh,
    sim: &SimulatedTrial,
) -> anyhow::Result<usize> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating the pressure-map folder {}", dir.display()))?;
    let contact = model.contact();
    let window = contact.options().window;
    let mut cache = contact.new_cache();
    let mut names = Vec::new();
    for (frame, q) in sim.frames.iter().zip(sim.coordinates()) {
        if !frame.status.is_converged() {
            continue;
        }
        let pose = q.to_pose();
        let r = contact
            .evaluate(&pose, &mut cache)
            .with_context(|| format!("pressure map of frame {}", frame.frame))?;
        let file = format!("frame_{:05}.vtp", frame.frame);
        let map = dir.join(&file);
        super::pressure_map::write_pressure_map(&map, insert, femur, &pose, &r, window)?;
        let femur_file = super::pressure_map::femur_path(Path::new(&file));
        names.push((frame.time_s, file, femur_file.display().to_string()));
    }
    if names.is_empty() {
        bail!(
            "no frame converged: no pressure map to write into {}",
            dir.display()
        );
    }
    let entries: Vec<PvdEntry> = names
        .iter()
        .flat_map(|(t, insert, femur)| {
            [
                PvdEntry {
                    time: *t,
                    file: insert,
                    part: 0,
                },
                PvdEntry {
                    time: *t,
                    file: femur,
                    part: 1,
                },
            ]
        })
        .collect();
    write_pvd(&dir.join(PVD_NAME), &entries)?;
    Ok(names.len())
}

/// Runs `arthro simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // Check the output before the run, not after it.
    super::input::check_output(
        &args.output,
        &[&args.model, &args.trial, Path::new(&args.scenario)],
    )?;
    let built = load_model(&args.model, args.allow_any_size)?;
    let (mut model, start) = (built.model, built.start);
    if let Some(mu) = args.friction {
        let slip = model.contact().friction().elastic_slip_mm();
        model = model.with_friction(Friction::new(mu, slip).context("--friction")?);
    }
    let scenario = load_scenario(&args.scenario)?;
    let input = Trial::read_csv(&args.trial)
        .with_context(|| format!("reading the trial {}", args.trial.display()))?;
    // Models are right knees: a left knee is mirrored in and its results mirrored back.
    let left = input.is_unmirrored_left_knee();
    let trial = if left { input.mirrored_x() } else { input };
    let options = DriverOptions {
        start,
        ..DriverOptions::default()
    };
    let mut sim = simulate_trial(&model, &trial, scenario.as_ref(), &options)
        .with_context(|| format!("simulating {}", args.trial.display()))?;
    sim.name = args.trial.display().to_string();
    let output = if left {
        sim.output.mirrored_x_with(&ODD_OUTPUTS)
    } else {
        sim.output.clone()
    };
    output
        .write_csv_atomic(&args.output)
        .with_context(|| format!("writing {}", args.output.display()))?;
    if let Some(dir) = &args.pressure_maps {
        let written = write_maps(dir, &model, &built.femur_mesh, &built.insert_mesh, &sim)?;
        eprintln!(
            "arthro: wrote {written} pressure maps and {}",
            dir.join(PVD_NAME).display()
        );
    }
    let failures = sim.failures();
    let total = sim.frames.len();
    if failures.is_empty() {
        let its: usize = sim.frames.iter().map(|f| f.iterations).sum();
        eprintln!(
            "arthro: {total} frames converged ({:.1} iterations per frame); wrote {}",
            its as f64 / total as f64,
            args.output.display()
        );
        return Ok(());
    }
    for f in &failures {
        eprintln!("arthro: {f}");
    }
    bail!(
        "{} of {total} frames failed (their rows are written to {}, marked in the status column)",
        failures.len(),
        args.output.display()
    )
}
