//! `arthro simulate`: a trial, frame by frame, on a joint model under a control scenario.
//!
//! The model file (TOML) names the implant (a parametric preset, or two STL files with their
//! unit and the insert thickness), the pressure law and its parameters, optional ligaments and
//! an optional starting pose; the scenario is a preset name or a scenario file
//! (arthro-scenarios' `ScenarioSpec`). Both formats are documented with complete examples in
//! `docs/simulate.md`. The output is written atomically; failed frames are written too, marked
//! in the `status` column, listed on stderr, and make the exit status non-zero.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use arthro_contact::nalgebra::Vector3;
use arthro_contact::{
    ContactOptions, DEFAULT_ELASTIC_SLIP_MM, FreglyLaw, Friction, LinearLaw, LogLaw, PressureLaw,
};
use arthro_data::Trial;
use arthro_geometry::{Implant, JointCoordinates, LengthUnit, Preset as ImplantPreset};
use arthro_geometry::{StlOptions, read_stl};
use arthro_scenarios::driver::channels;
use arthro_scenarios::{
    BlankevoortLaw, DriverOptions, JointModel, Ligament, Preset, ScenarioBuilder, ScenarioSpec,
    simulate_trial,
};
use serde::Deserialize;

/// Arguments of `arthro simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Joint model file (TOML: implant, pressure law, ligaments; see docs/simulate.md).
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
}

/// The model file.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    implant: ImplantSpec,
    law: LawSpec,
    #[serde(default)]
    contact: ContactSpec,
    #[serde(default, rename = "ligament")]
    ligaments: Vec<LigamentSpec>,
    start: Option<PoseSpec>,
}

#[derive(Deserialize, Debug)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
enum ImplantSpec {
    Preset {
        preset: String,
        element_size_mm: Option<f64>,
    },
    Stl {
        femur: PathBuf,
        insert: PathBuf,
        unit: String,
        insert_thickness_mm: f64,
    },
}

#[derive(Deserialize, Debug)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
enum LawSpec {
    Linear {
        #[serde(rename = "modulus_MPa")]
        modulus_mpa: f64,
        #[serde(default = "default_poisson")]
        poisson: f64,
    },
    Log {
        #[serde(rename = "modulus_MPa")]
        modulus_mpa: f64,
        #[serde(default = "default_poisson")]
        poisson: f64,
    },
    Fregly {
        eps0: Option<f64>,
        #[serde(rename = "p0_MPa")]
        p0_mpa: Option<f64>,
        exponent: Option<f64>,
        #[serde(default = "default_poisson")]
        poisson: f64,
    },
}

/// Fregly et al. 2008: nu = 0.46 for UHMWPE.
fn default_poisson() -> f64 {
    0.46
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct ContactSpec {
    window_mm: Option<f64>,
    /// Coulomb friction coefficient (arthro-contact's `Friction`); frictionless when absent.
    friction: Option<f64>,
    /// Elastic slip of the regularised friction, mm (arthro-contact's default when absent).
    elastic_slip_mm: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct LigamentSpec {
    name: String,
    #[serde(rename = "stiffness_N")]
    stiffness_n: f64,
    transition_strain: f64,
    femoral_point_mm: [f64; 3],
    tibial_point_mm: [f64; 3],
    slack_length_mm: Option<f64>,
    reference_strain: Option<f64>,
    reference_pose: Option<PoseSpec>,
}

/// A pose in degrees and millimetres; omitted fields are 0.
#[derive(Deserialize, Debug, Default, Clone, Copy)]
#[serde(deny_unknown_fields, default)]
struct PoseSpec {
    fe_deg: f64,
    aa_deg: f64,
    ie_deg: f64,
    ml_mm: f64,
    ap_mm: f64,
    si_mm: f64,
}

impl PoseSpec {
    fn coordinates(&self) -> JointCoordinates {
        JointCoordinates::from_degrees_mm(
            self.fe_deg,
            self.aa_deg,
            self.ie_deg,
            self.ml_mm,
            self.ap_mm,
            self.si_mm,
        )
    }
}

type DynLaw = Box<dyn PressureLaw>;

fn law(spec: &LawSpec) -> anyhow::Result<DynLaw> {
    Ok(match *spec {
        LawSpec::Linear {
            modulus_mpa,
            poisson,
        } => Box::new(LinearLaw::new(modulus_mpa, poisson)?),
        LawSpec::Log {
            modulus_mpa,
            poisson,
        } => Box::new(LogLaw::new(modulus_mpa, poisson)?),
        LawSpec::Fregly {
            eps0,
            p0_mpa,
            exponent,
            poisson,
        } => {
            let (e0, p0, n, _) = FreglyLaw::default().parameters();
            Box::new(FreglyLaw::new(
                eps0.unwrap_or(e0),
                p0_mpa.unwrap_or(p0),
                exponent.unwrap_or(n),
                poisson,
            )?)
        }
    })
}

/// Builds the joint model and the optional start of a model file; paths are relative to the
/// file's folder.
fn load_model(
    path: &Path,
    allow_any_size: bool,
) -> anyhow::Result<(JointModel<DynLaw>, Option<JointCoordinates>)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the model file {}", path.display()))?;
    let file: ModelFile =
        toml::from_str(&text).with_context(|| format!("model file {}", path.display()))?;
    let law = law(&file.law).with_context(|| format!("{}: [law]", path.display()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut model = match &file.implant {
        ImplantSpec::Preset {
            preset,
            element_size_mm,
        } => {
            let p = ImplantPreset::ALL
                .into_iter()
                .find(|p| p.name() == preset)
                .with_context(|| {
                    format!(
                        "{}: [implant] unknown preset {preset:?} (expected ultra-congruent or cruciate-retaining)",
                        path.display()
                    )
                })?;
            let mut params = p.params();
            if let Some(size) = element_size_mm {
                params = params.with_element_size(*size);
            }
            let implant = Implant::build(params)
                .with_context(|| format!("{}: [implant] {preset}", path.display()))?;
            JointModel::from_implant(&implant, law)?
        }
        ImplantSpec::Stl {
            femur,
            insert,
            unit,
            insert_thickness_mm,
        } => {
            let unit: LengthUnit = unit
                .parse()
                .with_context(|| format!("{}: [implant] unit", path.display()))?;
            let opts = StlOptions::new(unit);
            let (femur_path, insert_path) = (base.join(femur), base.join(insert));
            let (femur, _) = read_stl(&femur_path, &opts)
                .with_context(|| format!("reading the femur {}", femur_path.display()))?;
            let (insert, _) = read_stl(&insert_path, &opts)
                .with_context(|| format!("reading the insert {}", insert_path.display()))?;
            let size = |mesh, p: &Path| {
                super::input::check_mesh_size(mesh, unit, p, allow_any_size).with_context(|| {
                    format!("{}: [implant] unit = {:?}", path.display(), unit.symbol())
                })
            };
            size(&femur, &femur_path)?;
            size(&insert, &insert_path)?;
            JointModel::from_meshes(&femur, &insert, *insert_thickness_mm, law)?
        }
    };
    if file.contact.friction.is_some() || file.contact.elastic_slip_mm.is_some() {
        let friction = Friction::new(
            file.contact.friction.unwrap_or(0.0),
            file.contact
                .elastic_slip_mm
                .unwrap_or(DEFAULT_ELASTIC_SLIP_MM),
        )
        .with_context(|| format!("{}: [contact] friction", path.display()))?;
        model = model.with_friction(friction);
    }
    if let Some(window) = file.contact.window_mm {
        model = model.with_contact_options(ContactOptions {
            window,
            ..ContactOptions::default()
        })?;
    }
    for l in &file.ligaments {
        let what = || format!("{}: ligament {}", path.display(), l.name);
        let blankevoort =
            BlankevoortLaw::new(l.stiffness_n, l.transition_strain).with_context(what)?;
        let (f, t) = (
            Vector3::from(l.femoral_point_mm),
            Vector3::from(l.tibial_point_mm),
        );
        let ligament = match (l.slack_length_mm, l.reference_strain) {
            (Some(slack), None) => Ligament::with_slack_length(blankevoort, f, t, slack),
            (None, Some(strain)) => {
                let pose = l.reference_pose.unwrap_or_default().coordinates();
                Ligament::with_reference_strain(blankevoort, f, t, strain, &pose)
            }
            _ => bail!(
                "{}: give exactly one of slack_length_mm and reference_strain",
                what()
            ),
        }
        .with_context(what)?;
        model = model.with_ligament(l.name.clone(), ligament)?;
    }
    if let Some(s) = &file.start {
        let values = [s.fe_deg, s.aa_deg, s.ie_deg, s.ml_mm, s.ap_mm, s.si_mm];
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            bail!(
                "{}: [start] holds the non-finite value {v}; every start value must be a finite number",
                path.display()
            );
        }
    }
    Ok((model, file.start.map(|s| s.coordinates())))
}

/// A preset name, or else a scenario file.
fn load_scenario(arg: &str) -> anyhow::Result<Box<dyn ScenarioBuilder>> {
    if let Ok(p) = arg.parse::<Preset>() {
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

/// Runs `arthro simulate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // Check the output before the run, not after it.
    super::input::check_output(
        &args.output,
        &[&args.model, &args.trial, Path::new(&args.scenario)],
    )?;
    let (mut model, start) = load_model(&args.model, args.allow_any_size)?;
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

/// Property-based fuzzing of the model-file reader: random and mutated model files never panic
/// when parsed and their law built. CI runs proptest's default 256 cases; the long run is
/// `PROPTEST_CASES=100000 cargo test --release -p arthro-cli --bin arthro model_file`.
#[cfg(test)]
mod fuzz {
    use proptest::prelude::*;

    const SEED: &str = "[implant]\nkind = \"stl\"\nfemur = \"femur.stl\"\ninsert = \"insert.stl\"\nunit = \"mm\"\ninsert_thickness_mm = 6.0\n\n[law]\nkind = \"linear\"\nmodulus_MPa = 463.0\npoisson = 0.46\n\n[contact]\nwindow_mm = 3.0\n\n[start]\nsi_mm = 37.2\n\n[[ligament]]\nname = \"MCL\"\nstiffness_N = 2000.0\ntransition_strain = 0.06\nfemoral_point_mm = [-40.0, 0.0, 0.0]\ntibial_point_mm = [-38.0, -5.0, -30.0]\nreference_strain = 0.02\n";

    fn parse(text: &str) {
        if let Ok(file) = toml::from_str::<super::ModelFile>(text) {
            let _ = super::law(&file.law);
        }
    }

    proptest! {
        #[test]
        fn model_file_random_text(text in "\\PC{0,200}") {
            parse(&text);
        }

        #[test]
        fn model_file_mutated(edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..8)) {
            let mut bytes = SEED.as_bytes().to_vec();
            for (kind, pos, b) in edits {
                let n = bytes.len();
                let at = pos % (n + 1);
                match kind % 4 {
                    0 if at < n => bytes[at] = b,
                    1 => bytes.insert(at, b),
                    2 if at < n => {
                        bytes.remove(at);
                    }
                    3 => bytes.truncate(at),
                    _ => {}
                }
            }
            parse(&String::from_utf8_lossy(&bytes));
        }
    }
}
