//! `datasets-synthetic --out DIR [--seed N] [--kinematic-scale S]`: writes the 29 synthetic
//! trials (true and measured, CSV and .sto) into DIR; with `--measured-only`, only the
//! measured trials of the error model, drawn from the true trials already in `DIR/true`, into
//! `DIR/measured-kinematic-x<S>` (no truth solve). With `--squat`, the double-leg squat of an
//! OpenSim model instead (`squat_ik.mot`, `squat_grf.mot`, `squat_ext_loads.xml` and the
//! pelvis residuals `squat_pelvis_residuals.csv`; `--model`, lenhart2015 by default).

use std::path::PathBuf;

use clap::Parser;
use datasets_synthetic::{
    ErrorModel, Options, SUBJECTS, generate_all, measured_dir_name, trial_list, trial_stem,
    write_measured,
};

/// Generate the synthetic CAMS-Knee-like data set.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// Output directory (gets `true/` and `measured/`).
    #[arg(long)]
    out: PathBuf,
    /// Base seed.
    #[arg(long, default_value_t = datasets_synthetic::generate::DEFAULT_SEED)]
    seed: u64,
    /// Scale of the kinematic measurement errors (1 nominal).
    #[arg(long, default_value_t = 1.0)]
    kinematic_scale: f64,
    /// Insert element size of the truth implant, mm.
    #[arg(long)]
    insert_element_mm: Option<f64>,
    /// Femoral element size of the truth implant, mm.
    #[arg(long)]
    femur_element_mm: Option<f64>,
    /// Only these trials, as `<subject>_<activity>` stems (repeatable), e.g. `K5R_squat`.
    #[arg(long)]
    only: Vec<String>,
    /// Write only the measured trials, from the true trials in `OUT/true` (generated before
    /// with the same seed, element sizes and `--only`), into `OUT/measured-kinematic-x<S>`
    /// (`OUT/measured` at scale 1): no truth solve.
    #[arg(long)]
    measured_only: bool,
    /// Write the double-leg squat of `--model` into OUT instead: `squat_ik.mot`,
    /// `squat_grf.mot`, `squat_ext_loads.xml` and `squat_pelvis_residuals.csv` (deterministic:
    /// `--seed` does not enter).
    #[arg(long)]
    squat: bool,
    /// The OpenSim model of `--squat` (default: lenhart2015 from arthro-musculo's data).
    #[arg(long, value_name = "M.osim", requires = "squat")]
    model: Option<PathBuf>,
}

/// The lenhart2015 model shipped with arthro-musculo.
fn default_squat_model() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../crates/musculo/data/lenhart2015/lenhart2015.osim")
}

fn run_squat(
    out: &std::path::Path,
    model: &std::path::Path,
) -> Result<(), datasets_synthetic::Error> {
    use datasets_synthetic::squat;
    let model = arthro_musculo::read_model(model)?;
    let trial = squat::generate_squat(&model, &squat::SquatOptions::default())?;
    let files = squat::write_squat(out, &model, &trial)?;
    let residuals = squat::pelvis_residuals(&model, out)?;
    squat::write_pelvis_residuals(&out.join(squat::RESIDUALS_FILE), &residuals)?;
    for f in &files {
        println!("wrote {}", f.display());
    }
    println!(
        "{} frames, body mass {:.3} kg, largest foot slip {:.1e} m, centre of mass held within {:.1e} m",
        trial.time.len(),
        trial.mass_kg,
        trial.max_foot_slip_m,
        trial.max_com_offset_m
    );
    println!("pelvis residuals of inverse dynamics, largest absolute value over the squat:");
    for (name, v) in residuals.names.iter().zip(residuals.max_abs()) {
        let unit = if name.ends_with("_moment") {
            "N m"
        } else {
            "N"
        };
        println!("  {name:<20} {v:>10.4} {unit}");
    }
    println!("wrote {}", out.join(squat::RESIDUALS_FILE).display());
    Ok(())
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    if args.squat {
        let model = args.model.clone().unwrap_or_else(default_squat_model);
        return match run_squat(&args.out, &model) {
            Ok(()) => std::process::ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                std::process::ExitCode::FAILURE
            }
        };
    }
    let defaults = Options::default();
    let options = Options {
        seed: args.seed,
        error: ErrorModel::with_kinematic_scale(args.kinematic_scale),
        insert_element_mm: args.insert_element_mm.unwrap_or(defaults.insert_element_mm),
        femur_element_mm: args.femur_element_mm.unwrap_or(defaults.femur_element_mm),
        only: None,
    };
    let mut options = options;
    if !args.only.is_empty() {
        let mut only = Vec::new();
        for stem in &args.only {
            match trial_list()
                .into_iter()
                .find(|(i, a)| trial_stem(&SUBJECTS[*i], *a) == *stem)
            {
                Some((i, a)) => only.push((SUBJECTS[i].name, a)),
                None => {
                    eprintln!("error: no trial named {stem:?}");
                    return std::process::ExitCode::FAILURE;
                }
            }
        }
        options.only = Some(only);
    }
    if args.measured_only {
        return match write_measured(&args.out, &options) {
            Ok(s) => {
                println!(
                    "{} measured trials, {} files into {}, {:.1} s",
                    s.trials,
                    s.files.len(),
                    args.out.join(measured_dir_name(&options.error)).display(),
                    s.seconds
                );
                std::process::ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::ExitCode::FAILURE
            }
        };
    }
    match generate_all(&args.out, &options) {
        Ok(s) => {
            println!(
                "{} trials, {} files, {} frames ({} at the acceptance tolerance), {} iterations, {:.1} s",
                s.trials,
                s.files.len(),
                s.frames,
                s.relaxed_frames,
                s.iterations,
                s.seconds
            );
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
