//! The `trial` bench's 101-frame lc trial (`benches/common/trial.rs`) timed in user CPU seconds
//! of this process, which other processes on the machine disturb far less than wall time: for
//! comparing two builds on a shared machine (run them in turn). The contact pass runs serially,
//! as in a study that runs several trials at once; the model (and its distance grid) is built
//! once and shared by the trials, as a study's is. One untimed trial first, then `N` timed.
//!
//! Run: `cargo run --release -p arthro-scenarios --example trial_cpu -- (uc | cams) N`

#[path = "../benches/common/trial.rs"]
mod trial;

use arthro_contact::ContactOptions;
use arthro_scenarios::{DriverOptions, ScenarioPreset, simulate_trial};

/// User CPU time of this process (s), from `/proc/self/stat` (Linux; clock ticks of 10 ms).
fn user_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name, which is in parentheses: utime is the 12th.
    let fields: Vec<&str> = stat.rsplit(')').next()?.split_whitespace().collect();
    Some(fields.get(11)?.parse::<f64>().ok()? / 100.0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: trial_cpu (uc | cams) N";
    let [which, n] = args.as_slice() else {
        return Err(usage.into());
    };
    let n: usize = n.parse().map_err(|_| usage)?;
    let (model, q0) = match which.as_str() {
        "uc" => trial::ultra_congruent(),
        "cams" => {
            trial::cams_knee().ok_or(format!("no CAMS-Knee surfaces in {}", trial::CAMS_DIR))?
        }
        _ => return Err(usage.into()),
    };
    let model = model.with_contact_options(ContactOptions {
        parallel: false,
        ..ContactOptions::default()
    })?;
    let t = trial::trial(&q0);
    let opts = DriverOptions::default();
    let cpu = || user_cpu_s().ok_or("no /proc/self/stat");
    let u = cpu()?;
    let first = simulate_trial(&model, &t, &ScenarioPreset::Lc, &opts)?;
    let first_ms = (cpu()? - u) * 1e3;
    assert!(first.failures().is_empty(), "every frame converges");
    let (u, w) = (cpu()?, std::time::Instant::now());
    for _ in 0..n {
        simulate_trial(&model, &t, &ScenarioPreset::Lc, &opts)?;
    }
    println!(
        "{which}: first trial {first_ms:.0} ms CPU; then {:.1} ms user CPU per trial, {:.1} ms wall",
        (cpu()? - u) * 1e3 / n as f64,
        w.elapsed().as_secs_f64() * 1e3 / n as f64
    );
    Ok(())
}
