//! `arthro comak --settings comak_settings.xml`: OpenSim-JAM's COMAK setup run unchanged
//! through arthro-musculo's COMAK solver; results as OpenSim-JAM names them, plus a
//! convergence and a contact table, and a figure of the muscle and contact forces
//! ([`super::comak_figure`]).

use std::path::{Path, PathBuf};

use anyhow::Context;
use arthro_data::{StorageHeader, Trial, write_storage, write_text_atomic};
use arthro_musculo::comak::{
    ComakInputs, ComakOptions, ComakProblem, FrameSolution, GeneralizedForces, contact_table,
};
use arthro_musculo::comak_settings::ComakSettings;
use arthro_musculo::model::MotionType;
use clap::Parser;

use super::comak_figure::comak_figure;
use indicatif::{ProgressBar, ProgressStyle};

/// One force group's generalized forces in a frame's [`GeneralizedForces`].
type GroupOf = fn(&GeneralizedForces) -> &[f64];

/// Arguments of `arthro comak`.
#[derive(Parser, Debug)]
pub struct Args {
    /// OpenSim-JAM `COMAKTool` settings file (relative paths in it are relative to it).
    #[arg(long)]
    pub settings: PathBuf,
    /// Results directory (default: the settings' `results_directory`).
    #[arg(long)]
    pub results_dir: Option<PathBuf>,
    /// Largest solver iterations per frame (default: the settings' `max_iterations`).
    #[arg(long)]
    pub max_iterations: Option<u32>,
    /// First time (s; default: the settings' `start_time`).
    #[arg(long)]
    pub start: Option<f64>,
    /// Last time (s; default: the settings' `stop_time`).
    #[arg(long)]
    pub stop: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub no_progress: bool,
    /// Physiological muscles: Millard's active force-length and passive force at the
    /// rigid-tendon fibre length instead of COMAK's `a F_max` (see arthro-musculo's
    /// `ComakOptions::physiological_muscles`).
    #[arg(long)]
    pub physiological_muscles: bool,
    /// No `<prefix>_figure.svg` (the muscle forces by group and the contact forces over the
    /// frames, drawn by default).
    #[arg(long)]
    pub no_figure: bool,
}

/// The header of every output: arthro's version, the commit when the build knew it, the
/// settings file and the model.
fn header(name: &str, settings: &ComakSettings) -> StorageHeader {
    let mut h = super::input::provenance_header(name);
    h.extra
        .push(("settings_file".into(), settings.file.display().to_string()));
    h.extra.push((
        "model_file".into(),
        settings.model_file.display().to_string(),
    ));
    h
}

fn write(
    dir: &Path,
    prefix: &str,
    what: &str,
    settings: &ComakSettings,
    trial: &Trial,
) -> anyhow::Result<()> {
    let path = dir.join(format!("{prefix}_{what}.sto"));
    write_storage(&path, &header(what, settings), trial)
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Runs the command.
///
/// # Errors
/// Unreadable or invalid settings, model, coordinates, loads or force set; an output that
/// cannot be written; and, after the outputs are written, frames that did not converge.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut settings = ComakSettings::read(&args.settings)?;
    if let Some(t) = args.start {
        settings.start_time = t;
    }
    if let Some(t) = args.stop {
        settings.stop_time = t;
    }
    for (e, line) in &settings.not_understood {
        eprintln!(
            "arthro comak: note: {}:{line}: <{e}> is not used",
            settings.file.display()
        );
    }
    let inputs = ComakInputs::read(&settings)?;
    let mut options = ComakOptions::from_settings(&settings);
    if let Some(n) = args.max_iterations {
        options.max_iterations = n.max(1);
    }
    options.physiological_muscles = args.physiological_muscles;
    let mut problem = ComakProblem::new(&inputs, &settings, options)?;
    let n = problem.times().len();
    let bar = if args.no_progress {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(n as u64)
    };
    if let Ok(style) =
        ProgressStyle::with_template("comak [{elapsed_precise}] {bar:40} {pos}/{len} frames {msg}")
    {
        bar.set_style(style);
    }
    let (settle, frames) = problem.run(|_, _, s: &FrameSolution| {
        bar.set_message(format!("t {:.2} s", s.time));
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    if let Some(s) = &settle {
        eprintln!(
            "arthro comak: settle step: {} after {} iterations, largest secondary residual {:.2e}",
            if s.converged {
                "converged"
            } else {
                "NOT converged"
            },
            s.iterations,
            s.residual_max
        );
    }
    let dir = args
        .results_dir
        .clone()
        .unwrap_or_else(|| settings.results_directory.clone());
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let prefix = settings.results_prefix.clone();
    let time: Vec<f64> = frames.iter().map(|f| f.time).collect();
    let model = problem.model();

    // Activations and forces, OpenSim-JAM's `/forceset/<name>` columns.
    let mut act = Trial::new(time.clone())?;
    let mut force = Trial::new(time.clone())?;
    for (m, name) in problem.muscle_names().iter().enumerate() {
        let col = format!("/forceset/{name}");
        act.push_channel(
            col.clone(),
            "",
            frames.iter().map(|f| f.activations[m]).collect(),
        )?;
        force.push_channel(
            col,
            "N",
            frames.iter().map(|f| f.muscle_forces[m]).collect(),
        )?;
    }
    for (r, res) in problem.reserves().iter().enumerate() {
        let col = format!("/forceset/{}", res.name);
        act.push_channel(
            col.clone(),
            "",
            frames.iter().map(|f| f.reserve_controls[r]).collect(),
        )?;
        force.push_channel(
            col,
            "",
            frames
                .iter()
                .map(|f| f.reserve_controls[r] * res.optimal_force)
                .collect(),
        )?;
    }
    write(&dir, &prefix, "activation", &settings, &act)?;
    write(&dir, &prefix, "force", &settings, &force)?;

    // Kinematics, `/jointset/<joint>/<coordinate>/value|speed|acc` (radians, metres).
    let mut kin = Trial::new(time.clone())?;
    for (c, coord) in model.coordinates.iter().enumerate() {
        kin.push_channel(
            format!("{}/value", coord.path),
            "",
            frames.iter().map(|f| f.q[c]).collect(),
        )?;
        kin.push_channel(
            format!("{}/speed", coord.path),
            "",
            frames.iter().map(|f| f.qd[c]).collect(),
        )?;
        kin.push_channel(
            format!("{}/acc", coord.path),
            "",
            frames.iter().map(|f| f.qdd[c]).collect(),
        )?;
    }
    write(&dir, &prefix, "kinematics", &settings, &kin)?;

    // Generalized forces by force group, per coordinate, beside the requirement of inertia,
    // gravity and the external loads (`<coordinate path>/<group>`, N or N*m).
    let gf = frames
        .iter()
        .map(|f| problem.generalized_forces(f))
        .collect::<Result<Vec<_>, _>>()?;
    let mut gforce = Trial::new(time.clone())?;
    for (c, coord) in model.coordinates.iter().enumerate() {
        let unit = match coord.motion_type {
            MotionType::Translational => "N",
            _ => "N*m",
        };
        let groups: [(&str, GroupOf); 7] = [
            ("muscles", |g| &g.muscles),
            ("ligaments", |g| &g.ligaments),
            ("contact", |g| &g.contact),
            ("springs", |g| &g.springs),
            ("reserves", |g| &g.reserves),
            ("damping", |g| &g.damping),
            ("inverse_dynamics", |g| &g.inverse_dynamics),
        ];
        for (name, get) in groups {
            gforce.push_channel(
                format!("{}/{name}", coord.path),
                unit,
                gf.iter().map(|g| get(g)[c]).collect(),
            )?;
        }
        gforce.push_channel(
            format!("{}/residual", coord.path),
            unit,
            gf.iter().map(|g| g.residual()[c]).collect(),
        )?;
    }
    write(&dir, &prefix, "generalized_forces", &settings, &gforce)?;

    // Convergence.
    let mut conv = Trial::new(time.clone())?;
    let col = |t: &mut Trial, name: &str, unit: &str, v: Vec<f64>| t.push_channel(name, unit, v);
    col(
        &mut conv,
        "converged",
        "",
        frames
            .iter()
            .map(|f| if f.converged { 1.0 } else { 0.0 })
            .collect(),
    )?;
    col(
        &mut conv,
        "iterations",
        "",
        frames.iter().map(|f| f64::from(f.iterations)).collect(),
    )?;
    col(
        &mut conv,
        "kkt_residual",
        "",
        frames.iter().map(|f| f.kkt_residual).collect(),
    )?;
    col(
        &mut conv,
        "primary_residual_max",
        "N or N*m",
        frames.iter().map(|f| f.primary_residual_max).collect(),
    )?;
    col(
        &mut conv,
        "secondary_residual_max",
        "N or N*m",
        frames.iter().map(|f| f.secondary_residual_max).collect(),
    )?;
    col(
        &mut conv,
        "reserve_max",
        "N or N*m",
        frames.iter().map(|f| f.reserve_max).collect(),
    )?;
    col(
        &mut conv,
        "seconds",
        "s",
        frames.iter().map(|f| f.seconds).collect(),
    )?;
    write(&dir, &prefix, "convergence", &settings, &conv)?;

    // Contact: per pair, `<pair>_` columns with the unit as a suffix.
    let contacts: Vec<&[_]> = frames.iter().map(|f| f.contacts.as_slice()).collect();
    let cont = contact_table(time.clone(), &contacts)?;
    write(&dir, &prefix, "contact", &settings, &cont)?;

    // The figure: muscle forces by group and contact forces over the frames.
    if args.no_figure {
    } else if frames.len() < 2 {
        eprintln!(
            "arthro comak: note: {} frame(s): no figure (a time series needs 2)",
            frames.len()
        );
    } else {
        let title = format!(
            "{}: {}, {:.2}-{:.2} s",
            prefix,
            settings
                .model_file
                .file_name()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
            time[0],
            time[time.len() - 1]
        );
        let mut note = |m: String| eprintln!("arthro comak: note: figure: {m}");
        if let Some(svg) = comak_figure(
            model,
            inputs.loads.as_ref(),
            &problem.muscle_names(),
            &frames,
            &title,
            &mut note,
        )? {
            let path = dir.join(format!("{prefix}_figure.svg"));
            write_text_atomic(&path, &svg)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }

    let failed: Vec<&FrameSolution> = frames.iter().filter(|f| !f.converged).collect();
    let total: f64 = frames.iter().map(|f| f.seconds).sum();
    eprintln!(
        "arthro comak: {} of {} frames converged in {:.1} s ({:.3} s per frame); results in {}",
        frames.len() - failed.len(),
        frames.len(),
        total,
        total / frames.len().max(1) as f64,
        dir.display()
    );
    if !failed.is_empty() {
        let times: Vec<String> = failed.iter().map(|f| format!("{:.3}", f.time)).collect();
        anyhow::bail!(
            "{} frame(s) did not converge (t = {} s): see {}_convergence.sto",
            failed.len(),
            times.join(", "),
            prefix
        );
    }
    Ok(())
}
