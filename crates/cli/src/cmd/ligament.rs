//! `arthro ligament`: the Blankevoort 1991 ligament force at given lengths, so that people can
//! check a parameter set (arthro-scenarios' `BlankevoortLaw`, the law of OpenSim's
//! `Blankevoort1991Ligament` without damping).

use anyhow::Context;
use arthro_scenarios::BlankevoortLaw;

/// Arguments of `arthro ligament`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Stiffness k, N per unit strain (OpenSim's `linear_stiffness`).
    #[arg(long = "stiffness", value_name = "K_N")]
    pub stiffness: f64,
    /// Transition strain eps_t between toe and linear region (OpenSim's default is 0.06).
    #[arg(long = "transition-strain", value_name = "E")]
    pub transition_strain: f64,
    /// Slack length L0, mm.
    #[arg(long = "slack-length", value_name = "L_mm")]
    pub slack_length: f64,
    /// Lengths at which to evaluate the force, mm, comma-separated.
    #[arg(
        long = "lengths",
        value_name = "L1,L2,...",
        value_delimiter = ',',
        required = true
    )]
    pub lengths: Vec<f64>,
    /// Print `{"length_mm": [...], "strain": [...], "force_N": [...]}` instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The strain and force at each length.
#[derive(serde::Serialize, Debug)]
struct Table {
    length_mm: Vec<f64>,
    strain: Vec<f64>,
    #[serde(rename = "force_N")]
    force_n: Vec<f64>,
}

fn table(args: &Args) -> anyhow::Result<Table> {
    let law = BlankevoortLaw::new(args.stiffness, args.transition_strain)
        .context("invalid ligament parameters")?;
    if !(args.slack_length.is_finite() && args.slack_length > 0.0) {
        anyhow::bail!(
            "invalid --slack-length {}: must be a positive length in mm",
            args.slack_length
        );
    }
    let mut t = Table {
        length_mm: Vec::with_capacity(args.lengths.len()),
        strain: Vec::with_capacity(args.lengths.len()),
        force_n: Vec::with_capacity(args.lengths.len()),
    };
    for (i, &length) in args.lengths.iter().enumerate() {
        if !(length.is_finite() && length >= 0.0) {
            anyhow::bail!(
                "invalid length {length} at position {} of --lengths: must be a non-negative length in mm",
                i + 1
            );
        }
        let strain = length / args.slack_length - 1.0;
        t.length_mm.push(length);
        t.strain.push(strain);
        let force = law.spring_force(strain);
        if !force.is_finite() {
            anyhow::bail!(
                "the force at length {length} mm (position {} of --lengths) overflows to {force} with --stiffness {}: the parameters are out of any physical range",
                i + 1,
                args.stiffness
            );
        }
        t.force_n.push(force);
    }
    Ok(t)
}

/// Runs `arthro ligament`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let t = table(&args)?;
    if args.json {
        println!("{}", serde_json::to_string(&t)?);
    } else {
        println!("length_mm,strain,force_N");
        for i in 0..t.length_mm.len() {
            println!("{},{},{}", t.length_mm[i], t.strain[i], t.force_n[i]);
        }
    }
    Ok(())
}
