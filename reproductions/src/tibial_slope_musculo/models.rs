//! The 13 TKA models of the sweep, with the ligaments recalibrated as Guo et al. 2024.
//!
//! Each model is arthro-musculo's TKA version of lenhart2015 (`tka::build_tka_model`, the
//! default placement of `TkaPlacement::from_native`) with the inlay turned by the slope
//! (`TkaPlacement::with_tibial_slope`). The ligaments are recalibrated as Guo et al. 2024 (the
//! bundles of `passive::GUO2024_RECALIBRATED` to 2 % strain at full extension, the knee settled
//! with the muscles at 2 %, iterated to 0.01 %: the command of arthro-musculo's README, "The TKA
//! model end to end") on each model ([`Recalibrate::PerSlope`], the default) or once on the
//! baseline model with those slack lengths kept at every slope ([`Recalibrate::Baseline`]).
//! Every model is written with its slack lengths (`passive::write_recalibrated_osim`) as
//! `models/lenhart2015_tka_slope_<s>deg.osim`, beside the three meshes they share: the files the
//! simulations read, which `arthro comak` and OpenSim-JAM read too.

use std::path::{Path, PathBuf};
use std::time::Instant;

use arthro::musculo::passive::{
    GUO2024_RECALIBRATED, PassiveFlexion, PassiveFlexionOptions, Recalibration,
    RecalibrationOptions, write_recalibrated_osim,
};
use arthro::musculo::read_model;
use arthro::musculo::tka::{TkaGaps, TkaImplant, TkaPlacement, build_tka_model, default_button};
use rayon::prelude::*;

use super::BASELINE_SLOPE_DEG;
use crate::Error;

/// The recalibration's target strain at full extension (Guo et al. 2024).
pub const TARGET_STRAIN: f64 = 0.02;
/// Slack-length updates allowed (the README's command).
pub const RECALIBRATION_ITERATIONS: u32 = 50;

/// Which models the ligaments are recalibrated on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recalibrate {
    /// On every model: each slope's ligaments at 2 % strain at its own full extension (papers.md
    /// C: "slack lengths set for 2 % strain at full extension", read as a step of building
    /// each of the 13 models).
    PerSlope,
    /// Once, on the baseline model (7 deg), those slack lengths kept at every slope (the
    /// ligaments calibrated on the patient's implant, the slope changed afterwards).
    Baseline,
}

impl Recalibrate {
    /// `per-slope` or `baseline`.
    pub fn name(self) -> &'static str {
        match self {
            Self::PerSlope => "per-slope",
            Self::Baseline => "baseline",
        }
    }
}

/// The sweep's models.
#[derive(Debug, Clone)]
pub struct Models {
    /// Slopes, deg, ascending.
    pub slopes_deg: Vec<f64>,
    /// Each slope's recalibrated model, in `slopes_deg` order.
    pub osim: Vec<PathBuf>,
    /// Each slope's smallest initial gaps at lenhart2015's default pose (negative: overlap).
    pub gaps: Vec<TkaGaps>,
    /// How the ligaments were recalibrated.
    pub mode: Recalibrate,
    /// Each slope's recalibration (per slope), or the baseline's once (baseline).
    pub recalibrations: Vec<Recalibration>,
    /// Wall time of building and recalibrating, s.
    pub seconds: f64,
}

/// The file name of the model at `slope_deg` (`lenhart2015_tka_slope_+7deg.osim`).
pub fn model_name(slope_deg: f64) -> String {
    format!("lenhart2015_tka_slope_{slope_deg:+}deg.osim")
}

/// Recalibrates the model at `osim` (the README's command, as a library call).
fn recalibrate(osim: &Path) -> Result<Recalibration, Error> {
    let model = read_model(osim)?;
    let r = PassiveFlexion::new(&model, PassiveFlexionOptions::default())?.recalibrate(
        RecalibrationOptions {
            target_strain: TARGET_STRAIN,
            max_iterations: RECALIBRATION_ITERATIONS,
            bundles: GUO2024_RECALIBRATED.iter().map(|s| s.to_string()).collect(),
            ..RecalibrationOptions::default()
        },
    )?;
    if !r.converged {
        return Err(Error::Input(format!(
            "the recalibration of {} did not reach 0.01 % strain in {RECALIBRATION_ITERATIONS} \
             updates (largest error {:.4} %)",
            osim.display(),
            100.0 * r.history.last().copied().unwrap_or(f64::NAN)
        )));
    }
    Ok(r)
}

/// Builds the models of `slopes_deg` from the native model `native` and the CAMS-Knee Innex
/// folder `cams` into `dir`, recalibrated as `mode` says (in parallel over the slopes).
///
/// # Errors
/// The model reader's and writer's errors (naming the file); a recalibration that does not
/// meet its tolerance.
pub fn build(
    native: &Path,
    cams: &Path,
    slopes_deg: &[f64],
    mode: Recalibrate,
    dir: &Path,
) -> Result<Models, Error> {
    let clock = Instant::now();
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let model = read_model(native)?;
    let implant = TkaImplant::read_dir(cams, default_button())?;
    let placement = TkaPlacement::from_native(&model, &implant)?;
    let at = |s: f64| placement.with_tibial_slope(s.to_radians());
    // The models as built (lenhart2015's slack lengths), removed once recalibrated. Built one
    // after the other: they write the same three meshes into `dir`.
    let mut slopes: Vec<f64> = slopes_deg.to_vec();
    if mode == Recalibrate::Baseline && !slopes.contains(&BASELINE_SLOPE_DEG) {
        slopes.push(BASELINE_SLOPE_DEG);
    }
    let built = slopes
        .iter()
        .map(|&s| {
            let name = format!("unrecalibrated_{}", model_name(s));
            build_tka_model(native, &implant, &at(s), dir, &name)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let recalibrations: Vec<Recalibration> = match mode {
        Recalibrate::PerSlope => built[..slopes_deg.len()]
            .par_iter()
            .with_max_len(1)
            .map(|b| recalibrate(&b.osim))
            .collect::<Result<_, _>>()?,
        Recalibrate::Baseline => {
            let k = slopes
                .iter()
                .position(|s| *s == BASELINE_SLOPE_DEG)
                .unwrap_or(0);
            vec![recalibrate(&built[k].osim)?]
        }
    };
    let mut osim = Vec::new();
    for (k, &s) in slopes_deg.iter().enumerate() {
        let r = &recalibrations[if mode == Recalibrate::PerSlope { k } else { 0 }];
        let path = dir.join(model_name(s));
        write_recalibrated_osim(&built[k].osim, &path, r)?;
        osim.push(path);
    }
    for b in &built {
        std::fs::remove_file(&b.osim).map_err(|e| Error::io(&b.osim, e))?;
    }
    Ok(Models {
        slopes_deg: slopes_deg.to_vec(),
        osim,
        gaps: built
            .iter()
            .take(slopes_deg.len())
            .map(|b| b.gaps)
            .collect(),
        mode,
        recalibrations,
        seconds: clock.elapsed().as_secs_f64(),
    })
}
