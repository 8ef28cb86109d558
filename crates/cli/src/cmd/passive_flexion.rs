//! `arthro passive-flexion --model M.osim`: knee flexion swept with the secondary knee
//! coordinates settled under ligaments, contact, springs, gravity and constant muscle forces
//! (arthro-musculo's `passive`), optionally after recalibrating the ligaments' slack lengths to
//! a strain at full extension.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use arthro_data::{StorageHeader, Trial, write_storage, write_text_atomic};
use arthro_musculo::comak::contact_table;
use arthro_musculo::model::MotionType;
use arthro_musculo::passive::{
    LENHART_FLEXION, PassiveFlexion, PassiveFlexionOptions, PassiveFrame, Recalibration,
    RecalibrationOptions, apply_slack_lengths, write_recalibrated_osim,
};
use arthro_musculo::{Model, read_model};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `arthro passive-flexion`.
#[derive(Parser, Debug)]
pub struct Args {
    /// The OpenSim model (`.osim`).
    #[arg(long)]
    pub model: PathBuf,
    /// Results directory.
    #[arg(long)]
    pub results_dir: PathBuf,
    /// Prefix of the result files.
    #[arg(long, default_value = "passive_flexion")]
    pub prefix: String,
    /// First flexion angle, deg.
    #[arg(long, default_value_t = 0.0)]
    pub start_deg: f64,
    /// Last flexion angle, deg.
    #[arg(long, default_value_t = 90.0)]
    pub stop_deg: f64,
    /// Flexion step, deg.
    #[arg(long, default_value_t = 1.0)]
    pub step_deg: f64,
    /// The swept coordinate.
    #[arg(long, default_value = LENHART_FLEXION)]
    pub flexion_coordinate: String,
    /// The settled coordinates, comma-separated (default: lenhart2015's five tibiofemoral and
    /// six patellofemoral ones).
    #[arg(long, value_delimiter = ',')]
    pub secondary: Option<Vec<String>>,
    /// A coordinate held at a value other than its default, `NAME=VALUE` (deg for rotations,
    /// m for translations); repeatable. OpenSim-JAM's example lies the subject on a table
    /// with `pelvis_tilt=90`.
    #[arg(long = "coordinate", value_name = "NAME=VALUE")]
    pub coordinates: Vec<String>,
    /// Every muscle's force as a fraction of its maximum isometric force (0: no muscles).
    #[arg(long, default_value_t = 0.02)]
    pub muscle_activation: f64,
    /// Newton iterations per angle (a first angle that starts in overlap needs about 200).
    #[arg(long, default_value_t = 400)]
    pub max_iterations: u32,
    /// Recalibrate the ligaments' slack lengths to this strain at full extension first
    /// (Guo et al. 2024: 0.02).
    #[arg(long)]
    pub recalibrate_strain: Option<f64>,
    /// Name prefixes of the bundles to recalibrate, comma-separated (default: every bundle).
    #[arg(long, value_delimiter = ',')]
    pub recalibrate_bundles: Option<Vec<String>>,
    /// Settle-and-update rounds of the recalibration (1: a single pass).
    #[arg(long, default_value_t = 1)]
    pub recalibrate_iterations: u32,
    /// Write the model with the recalibrated slack lengths to this `.osim` (only the
    /// `slack_length` of each recalibrated bundle changes; relative mesh paths resolve
    /// against its folder). Needs `--recalibrate-strain`.
    #[arg(long, value_name = "OUT.osim", requires = "recalibrate_strain")]
    pub write_osim: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub no_progress: bool,
}

/// Parses `NAME=VALUE` into the model's units.
fn held(model: &Model, spec: &str) -> anyhow::Result<(String, f64)> {
    let (name, value) = spec
        .split_once('=')
        .with_context(|| format!("--coordinate `{spec}`: expected NAME=VALUE"))?;
    let c = model.coordinate_index(name).with_context(|| {
        format!("--coordinate `{spec}`: `{name}` is not a coordinate of the model")
    })?;
    let v: f64 = value
        .trim()
        .parse()
        .with_context(|| format!("--coordinate `{spec}`: `{value}` is not a number"))?;
    let v = match model.coordinates[c].motion_type {
        MotionType::Translational => v,
        _ => v.to_radians(),
    };
    Ok((name.to_string(), v))
}

fn header(name: &str, model: &Path, independent: &str) -> StorageHeader {
    let mut h = super::input::provenance_header(name);
    h.extra
        .push(("model_file".into(), model.display().to_string()));
    h.extra.push((
        "time_column".into(),
        format!("{independent} in degrees (the sweep's angle, not a time)"),
    ));
    h
}

/// The recalibration's table: one row per bundle.
fn recalibration_csv(r: &Recalibration) -> String {
    let mut s = String::from(
        "ligament,recalibrated,slack_length_before_m,slack_length_after_m,strain_before,strain_after\n",
    );
    for k in 0..r.names.len() {
        let _ = writeln!(
            s,
            "{},{},{:.9},{:.9},{:.6},{:.6}",
            r.names[k],
            u8::from(r.recalibrated[k]),
            r.slack_before[k],
            r.slack_after[k],
            r.strain_before[k],
            r.strain_after[k]
        );
    }
    s
}

/// Runs the command.
///
/// # Errors
/// An unreadable or invalid model, bad options, an output that cannot be written; and, after
/// the outputs are written, angles that did not converge.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut model =
        read_model(&args.model).with_context(|| format!("cannot read {}", args.model.display()))?;
    let mut options = PassiveFlexionOptions {
        flexion_coordinate: args.flexion_coordinate.clone(),
        start: args.start_deg.to_radians(),
        stop: args.stop_deg.to_radians(),
        step: args.step_deg.to_radians(),
        held: args
            .coordinates
            .iter()
            .map(|c| held(&model, c))
            .collect::<anyhow::Result<_>>()?,
        max_iterations: args.max_iterations,
        muscle_activation: args.muscle_activation,
        ..PassiveFlexionOptions::default()
    };
    if let Some(s) = &args.secondary {
        options.secondary_coordinates = s.clone();
    }
    std::fs::create_dir_all(&args.results_dir)
        .with_context(|| format!("cannot create {}", args.results_dir.display()))?;
    let out = |what: &str| args.results_dir.join(format!("{}_{what}", args.prefix));

    if let Some(target) = args.recalibrate_strain {
        let ropts = RecalibrationOptions {
            target_strain: target,
            max_iterations: args.recalibrate_iterations.max(1),
            bundles: args.recalibrate_bundles.clone().unwrap_or_default(),
            ..RecalibrationOptions::default()
        };
        let r = PassiveFlexion::new(&model, options.clone())?.recalibrate(ropts.clone())?;
        eprintln!(
            "arthro passive-flexion: recalibration to {:.2} % strain at {:.1} deg, {} update(s):",
            100.0 * target,
            ropts.extension.to_degrees(),
            r.iterations
        );
        eprintln!(
            "  bundle        strain before   strain after   slack before (m)  slack after (m)"
        );
        for k in 0..r.names.len() {
            eprintln!(
                "  {:<12} {:>10.3} %   {:>10.3} %   {:>14.6}  {:>14.6}{}",
                r.names[k],
                100.0 * r.strain_before[k],
                100.0 * r.strain_after[k],
                r.slack_before[k],
                r.slack_after[k],
                if r.recalibrated[k] { "" } else { "  (kept)" }
            );
        }
        eprintln!(
            "  largest |strain - target| at the settled extension: {:.4} % (tolerance {:.4} %): {}",
            100.0 * r.history.last().copied().unwrap_or(f64::NAN),
            100.0 * ropts.tolerance,
            if r.converged { "met" } else { "NOT met" }
        );
        let path = out("recalibration.csv");
        write_text_atomic(&path, &recalibration_csv(&r))
            .with_context(|| format!("cannot write {}", path.display()))?;
        apply_slack_lengths(&mut model, &r)?;
        if let Some(o) = &args.write_osim {
            write_recalibrated_osim(&args.model, o, &r)
                .with_context(|| format!("cannot write {}", o.display()))?;
            eprintln!(
                "arthro passive-flexion: wrote {} ({} slack lengths set)",
                o.display(),
                r.recalibrated.iter().filter(|&&x| x).count()
            );
        }
    }

    let mut tool = PassiveFlexion::new(&model, options)?;
    let n = tool.angles().len();
    let bar = if args.no_progress {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(n as u64)
    };
    if let Ok(style) = ProgressStyle::with_template(
        "passive-flexion [{elapsed_precise}] {bar:40} {pos}/{len} angles {msg}",
    ) {
        bar.set_style(style);
    }
    let frames = tool.run(|_, _, f: &PassiveFrame| {
        bar.set_message(format!("{:.1} deg", f.flexion.to_degrees()));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    let names = tool.ligament_names();
    let deg: Vec<f64> = frames.iter().map(|f| f.flexion.to_degrees()).collect();
    let flex = &args.flexion_coordinate;
    let write = |what: &str, trial: &Trial| -> anyhow::Result<()> {
        let path = out(&format!("{what}.sto"));
        write_storage(&path, &header(what, &args.model, flex), trial)
            .with_context(|| format!("cannot write {}", path.display()))
    };

    // Kinematics: `/jointset/<joint>/<coordinate>/value` (rad, m).
    let mut kin = Trial::new(deg.clone())?;
    for (c, coord) in model.coordinates.iter().enumerate() {
        kin.push_channel(
            format!("{}/value", coord.path),
            "",
            frames.iter().map(|f| f.q[c]).collect(),
        )?;
    }
    write("kinematics", &kin)?;

    // Ligaments: `/forceset/<bundle>/{length,strain,total_force}` (m, -, N).
    let mut lig = Trial::new(deg.clone())?;
    for (k, name) in names.iter().enumerate() {
        lig.push_channel(
            format!("/forceset/{name}/length"),
            "m",
            frames.iter().map(|f| f.ligaments[k].length).collect(),
        )?;
        lig.push_channel(
            format!("/forceset/{name}/strain"),
            "",
            frames.iter().map(|f| f.ligaments[k].strain).collect(),
        )?;
        lig.push_channel(
            format!("/forceset/{name}/total_force"),
            "N",
            frames.iter().map(|f| f.ligaments[k].force).collect(),
        )?;
    }
    write("ligaments", &lig)?;

    let contacts: Vec<&[_]> = frames.iter().map(|f| f.contacts.as_slice()).collect();
    write("contact", &contact_table(deg.clone(), &contacts)?)?;

    let mut conv = Trial::new(deg.clone())?;
    conv.push_channel(
        "converged",
        "",
        frames
            .iter()
            .map(|f| if f.converged { 1.0 } else { 0.0 })
            .collect(),
    )?;
    conv.push_channel(
        "iterations",
        "",
        frames.iter().map(|f| f64::from(f.iterations)).collect(),
    )?;
    conv.push_channel(
        "secondary_residual_max",
        "N or N*m",
        frames.iter().map(|f| f.residual_max).collect(),
    )?;
    conv.push_channel(
        "holding_moment_Nm",
        "N*m",
        frames.iter().map(|f| f.holding_moment).collect(),
    )?;
    conv.push_channel("seconds", "s", frames.iter().map(|f| f.seconds).collect())?;
    write("convergence", &conv)?;

    // Bundle strains as CSV: one row per angle.
    let mut csv = format!("{flex}_deg");
    for name in &names {
        let _ = write!(csv, ",{name}");
    }
    csv.push('\n');
    for (f, d) in frames.iter().zip(&deg) {
        let _ = write!(csv, "{d}");
        for b in &f.ligaments {
            let _ = write!(csv, ",{:.6}", b.strain);
        }
        csv.push('\n');
    }
    let path = out("strains.csv");
    write_text_atomic(&path, &csv).with_context(|| format!("cannot write {}", path.display()))?;

    let failed: Vec<&PassiveFrame> = frames.iter().filter(|f| !f.converged).collect();
    let total: f64 = frames.iter().map(|f| f.seconds).sum();
    let iters: u32 = frames.iter().map(|f| f.iterations).sum();
    eprintln!(
        "arthro passive-flexion: {} of {} angles converged in {:.1} s ({} Newton iterations, \
         largest secondary residual {:.1e} N or N m); results in {}",
        frames.len() - failed.len(),
        frames.len(),
        total,
        iters,
        frames.iter().map(|f| f.residual_max).fold(0.0, f64::max),
        args.results_dir.display()
    );
    if !failed.is_empty() {
        let at: Vec<String> = failed
            .iter()
            .map(|f| format!("{:.1}", f.flexion.to_degrees()))
            .collect();
        anyhow::bail!(
            "{} angle(s) did not converge ({} deg): see {}_convergence.sto",
            failed.len(),
            at.join(", "),
            args.prefix
        );
    }
    Ok(())
}
