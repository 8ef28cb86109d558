//! The `arthro` command: knee contact mechanics on your own trials and implant meshes.
//!
//! Each subcommand lives in its own module under `cmd/` and only wires library crates together.

use clap::{Parser, Subcommand};

mod cmd;

/// Joint-level knee contact mechanics: filtering, spectra, implant meshes, contact, simulation.
///
/// Units at the command line: millimetres, degrees, newtons, newton-metres, MPa, hertz.
#[derive(Parser, Debug)]
#[command(name = "arthro", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Low-pass filter every numeric column of a CSV file (Butterworth; cut-off in Hz).
    #[command(allow_negative_numbers = true)]
    Filter(cmd::filter::Args),
    /// Power spectral density of every numeric column of a CSV file (PSD in unit^2/Hz).
    #[command(allow_negative_numbers = true)]
    Psd(cmd::psd::Args),
    /// Generate parametric implant meshes or report statistics of an STL mesh (mm).
    #[command(allow_negative_numbers = true)]
    Mesh(cmd::mesh::Args),
    /// Evaluate elastic-foundation contact at one pose, or at every pose of a CSV file with
    /// --poses (N, N*m, mm, MPa).
    #[command(allow_negative_numbers = true)]
    Contact(cmd::contact::Args),
    /// Blankevoort 1991 ligament force at given lengths (N, mm).
    #[command(allow_negative_numbers = true)]
    Ligament(cmd::ligament::Args),
    /// Simulate a trial under a control scenario (lc, dc, ldcs or a scenario file).
    #[command(allow_negative_numbers = true)]
    Simulate(cmd::simulate::Args),
    /// OpenSim musculoskeletal models: info, path lengths and moment arms, inverse dynamics, the
    /// TKA version of a native knee (m, rad, N).
    Model(cmd::model::Args),
    /// COMAK on an OpenSim-JAM COMAKTool settings file: muscles, ligaments, contact and the
    /// secondary knee coordinates per frame (SI, OpenSim-JAM's column names).
    #[command(allow_negative_numbers = true)]
    Comak(cmd::comak::Args),
    /// Passive knee flexion: the secondary knee coordinates settled under ligaments, contact
    /// and gravity over a flexion sweep, optionally after recalibrating the ligaments' slack
    /// lengths (SI, OpenSim-JAM's column names).
    #[command(allow_negative_numbers = true)]
    PassiveFlexion(cmd::passive_flexion::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Filter(args) => cmd::filter::run(args),
        Command::Psd(args) => cmd::psd::run(args),
        Command::Mesh(args) => cmd::mesh::run(args),
        Command::Contact(args) => cmd::contact::run(args),
        Command::Ligament(args) => cmd::ligament::run(args),
        Command::Simulate(args) => cmd::simulate::run(args),
        Command::Model(args) => cmd::model::run(args),
        Command::Comak(args) => cmd::comak::run(args),
        Command::PassiveFlexion(args) => cmd::passive_flexion::run(args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // The chain of causes, each once: a cause whose text its parent already shows
            // (an I/O error quoted in the message above it) is not repeated.
            let mut message = String::new();
            for cause in e.chain() {
                let text = cause.to_string();
                if !message.contains(&text) {
                    if !message.is_empty() {
                        message.push_str(": ");
                    }
                    message.push_str(&text);
                }
            }
            eprintln!("arthro: error: {message}");
            std::process::ExitCode::FAILURE
        }
    }
}
