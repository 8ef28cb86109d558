//! The study's numbers (arthro-metrics, arthro-signal) and their CSV files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use arthro::data::{CanonicalChannel, Trial};
use arthro::geometry::JointCoordinates;
use arthro::metrics::{max_abs_error, rmse};
use arthro::signal::{WelchOptions, welch};

use super::{Batch, CUTOFF_HZ, SCENARIOS, StudyOptions, label, run::Simulated};
use crate::Error;

/// Table 2's row order (issue 9): the six loads, then the six joint coordinates.
pub(crate) const COMPONENTS: [CanonicalChannel; 12] = {
    use CanonicalChannel as C;
    [
        C::ForceMl,
        C::ForceAp,
        C::ForceSi,
        C::MomentFe,
        C::MomentAa,
        C::MomentIe,
        C::Fe,
        C::Aa,
        C::Ie,
        C::Ml,
        C::Ap,
        C::Si,
    ]
};

/// Index of `c` in the simulated channels ([`CanonicalChannel::ALL`] order).
fn sim_index(c: CanonicalChannel) -> usize {
    CanonicalChannel::ALL
        .iter()
        .position(|x| *x == c)
        .unwrap_or_default()
}

/// Welch segment length, samples: 1 s at 100 Hz (our choice: 1 Hz resolution, and a few
/// averaged half-overlapping segments over a 1-3 s cycle); the trial's length if shorter.
const WELCH_SEGMENT: usize = 100;

/// The LDCS bounds of the paper: 1 mm (AP) and 1 deg (IE).
pub(crate) const BOUND_AP_MM: f64 = 1.0;
/// See [`BOUND_AP_MM`].
pub(crate) const BOUND_IE_DEG: f64 = 1.0;

/// A spectrum of one simulation's AP CoP.
pub(crate) struct Psd {
    pub scenario: usize,
    pub trial: String,
    pub freqs_hz: Vec<f64>,
    pub psd: Vec<f64>,
    pub jitter_mm: f64,
}

/// One frame of one trial under the three scenarios, for the pressure-map figure.
pub(crate) struct PressureFrame {
    pub trial: String,
    pub time_s: f64,
    /// The measured (filtered) axial load at the frame, N (compressive positive).
    pub axial_n: f64,
    /// The simulated femoral pose per scenario ([`SCENARIOS`] order).
    pub poses: [JointCoordinates; 3],
}

/// The frame of `trial`'s largest measured compressive axial load (the filtered `force_si_N`,
/// negative in compression) and the three simulated poses there.
fn pressure_frame(
    name: &str,
    measured: &Trial,
    sims: [&Simulated; 3],
) -> Result<PressureFrame, Error> {
    let si = channel(measured, CanonicalChannel::ForceSi)?;
    let frame = (0..si.len())
        .min_by(|&a, &b| si[a].total_cmp(&si[b]))
        .ok_or_else(|| Error::Input(format!("{name}: no frames")))?;
    let at = |s: &Simulated, c: CanonicalChannel| s.channels[sim_index(c)][frame];
    let poses = sims.map(|s| {
        use CanonicalChannel as C;
        JointCoordinates::from_degrees_mm(
            at(s, C::Fe),
            at(s, C::Aa),
            at(s, C::Ie),
            at(s, C::Ml),
            at(s, C::Ap),
            at(s, C::Si),
        )
    });
    Ok(PressureFrame {
        trial: name.to_string(),
        time_s: measured.time_s()[frame],
        axial_n: -si[frame],
        poses,
    })
}

/// Everything the files, figures and report are made of.
pub(crate) struct Computed {
    /// Trials whose three simulations all succeeded (the tables use only these).
    pub complete: Vec<usize>,
    pub trial_names: Vec<String>,
    /// `rmse[component][scenario]` against the filtered measurement, pooled over frames of
    /// the complete trials.
    pub rmse: [[f64; 3]; 12],
    /// The same against the truth (synthetic data only).
    pub rmse_truth: Option<[[f64; 3]; 12]>,
    /// Per-trial maximum absolute error against the measurement: min and max over trials.
    pub max_error: [[(f64, f64); 3]; 12],
    pub psd: Vec<Psd>,
    /// LDCS spring loads over every frame: (mean, sd) for AP (N) and IE (N*m).
    pub spring_ap: (f64, f64),
    pub spring_ie: (f64, f64),
    /// LDCS: fraction of frames with |AP - measured| <= 1 mm and |IE - measured| <= 1 deg.
    pub within_ap: f64,
    pub within_ie: f64,
    /// Largest AP CoP range (max - min) over the level-walking trials, per scenario, mm.
    pub cop_range_walking: Option<[f64; 3]>,
    /// Figure 3: trial name, time (s) and AP CoP per scenario.
    pub figure3: (String, Vec<f64>, [Vec<f64>; 3]),
    /// The pressure-map figure: Figure 3's trial at its peak measured axial load.
    pub pressure_frame: PressureFrame,
    /// (error scale, rmse[component][scenario]) for 1 and every sensitivity scale.
    pub sensitivity: Vec<(f64, [[f64; 3]; 12])>,
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    if x.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    // Sample standard deviation (n - 1), as a paper's mean +- SD is usually reported.
    let var = if x.len() > 1 {
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

fn ok_sims(batch: &Batch, t: usize) -> Option<[&Simulated; 3]> {
    let r = &batch.results[t];
    match (&r[0], &r[1], &r[2]) {
        (Ok(a), Ok(b), Ok(c)) => Some([a, b, c]),
        _ => None,
    }
}

fn channel(trial: &Trial, c: CanonicalChannel) -> Result<&[f64], Error> {
    trial
        .canonical(c)
        .ok_or_else(|| Error::Input(format!("trial has no `{}` channel", c.name())))
}

/// Pooled RMSE per component and scenario against `reference(trial)` over `trials`.
fn pooled_rmse(
    batch: &Batch,
    trials: &[usize],
    reference: impl Fn(usize) -> Option<Trial>,
) -> Result<Option<[[f64; 3]; 12]>, Error> {
    let mut out = [[0.0; 3]; 12];
    for (ci, c) in COMPONENTS.iter().enumerate() {
        for s in 0..3 {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for &t in trials {
                let Some(sims) = ok_sims(batch, t) else {
                    continue;
                };
                let Some(r) = reference(t) else {
                    return Ok(None);
                };
                a.extend_from_slice(channel(&r, *c)?);
                b.extend_from_slice(&sims[s].channels[sim_index(*c)]);
            }
            out[ci][s] = rmse(&a, &b)?;
        }
    }
    Ok(Some(out))
}

pub(crate) fn compute(
    main: &Batch,
    extra: &[(f64, Batch)],
    options: &StudyOptions,
) -> Result<Computed, Error> {
    let complete: Vec<usize> = (0..main.trials.len())
        .filter(|&t| ok_sims(main, t).is_some())
        .collect();
    if complete.is_empty() {
        return Err(Error::Input(
            "no trial has all three simulations converged: nothing to tabulate".into(),
        ));
    }
    let rmse_measured = pooled_rmse(main, &complete, |t| Some(main.trials[t].measured.clone()))?
        .ok_or_else(|| Error::Input("no measured reference".into()))?;
    let rmse_truth = pooled_rmse(main, &complete, |t| main.trials[t].truth.clone())?;

    let mut max_error = [[(f64::INFINITY, f64::NEG_INFINITY); 3]; 12];
    for &t in &complete {
        let sims = ok_sims(main, t).ok_or_else(|| Error::Input("lost a trial".into()))?;
        for (ci, c) in COMPONENTS.iter().enumerate() {
            let m = channel(&main.trials[t].measured, *c)?;
            for s in 0..3 {
                let e = max_abs_error(m, &sims[s].channels[sim_index(*c)])?;
                let (lo, hi) = &mut max_error[ci][s];
                *lo = lo.min(e);
                *hi = hi.max(e);
            }
        }
    }

    let mut psd = Vec::new();
    for &t in &complete {
        let sims = ok_sims(main, t).ok_or_else(|| Error::Input("lost a trial".into()))?;
        let fs = main.trials[t].measured.sampling_rate_hz().unwrap_or(100.0);
        for (s, sim) in sims.iter().enumerate() {
            let n = sim.cop_ap_mm.len();
            let opts = WelchOptions {
                nperseg: Some(WELCH_SEGMENT.min(n)),
                ..WelchOptions::default()
            };
            let spectrum = welch(&sim.cop_ap_mm, fs, &opts)?;
            let jitter_mm = spectrum.jitter_index(CUTOFF_HZ)?;
            psd.push(Psd {
                scenario: s,
                trial: main.trials[t].name.clone(),
                freqs_hz: spectrum.freqs_hz,
                psd: spectrum.psd,
                jitter_mm,
            });
        }
    }

    let (mut ap, mut ie) = (Vec::new(), Vec::new());
    let (mut in_ap, mut in_ie, mut frames) = (0usize, 0usize, 0usize);
    for &t in &complete {
        let sims = ok_sims(main, t).ok_or_else(|| Error::Input("lost a trial".into()))?;
        let ldcs = sims[2];
        ap.extend_from_slice(&ldcs.spring_ap_n);
        ie.extend_from_slice(&ldcs.spring_ie_nm);
        let m = &main.trials[t].measured;
        let (map, mie) = (
            channel(m, CanonicalChannel::Ap)?,
            channel(m, CanonicalChannel::Ie)?,
        );
        let (sap, sie) = (
            &ldcs.channels[sim_index(CanonicalChannel::Ap)],
            &ldcs.channels[sim_index(CanonicalChannel::Ie)],
        );
        for k in 0..map.len().min(sap.len()) {
            frames += 1;
            in_ap += usize::from((sap[k] - map[k]).abs() <= BOUND_AP_MM);
            in_ie += usize::from((sie[k] - mie[k]).abs() <= BOUND_IE_DEG);
        }
    }
    let frac = |n: usize| n as f64 / frames.max(1) as f64;

    let is_walking = |t: usize| {
        main.trials[t]
            .activity()
            .is_some_and(|a| a.eq_ignore_ascii_case("level walking"))
            || main.trials[t].name.contains("level_walking")
    };
    let walking: Vec<usize> = complete
        .iter()
        .copied()
        .filter(|&t| is_walking(t))
        .collect();
    let cop_range_walking = (!walking.is_empty()).then(|| {
        let mut r = [0.0f64; 3];
        for &t in &walking {
            if let Some(sims) = ok_sims(main, t) {
                for s in 0..3 {
                    let x = &sims[s].cop_ap_mm;
                    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
                    r[s] = r[s].max(hi - lo);
                }
            }
        }
        r
    });
    let f3 = options
        .figure3_trial
        .as_ref()
        .and_then(|name| {
            complete
                .iter()
                .copied()
                .find(|&t| &main.trials[t].name == name)
        })
        .or_else(|| walking.first().copied())
        .unwrap_or(complete[0]);
    let f3_sims = ok_sims(main, f3).ok_or_else(|| Error::Input("lost a trial".into()))?;
    let pressure_frame = pressure_frame(&main.trials[f3].name, &main.trials[f3].measured, f3_sims)?;
    let figure3 = (
        main.trials[f3].name.clone(),
        main.trials[f3].measured.time_s().to_vec(),
        f3_sims.map(|s| s.cop_ap_mm.clone()),
    );

    let mut sensitivity = vec![(1.0, rmse_measured)];
    for (scale, batch) in extra {
        let done: Vec<usize> = (0..batch.trials.len())
            .filter(|&t| ok_sims(batch, t).is_some())
            .collect();
        if done.is_empty() {
            continue;
        }
        if let Some(r) = pooled_rmse(batch, &done, |t| Some(batch.trials[t].measured.clone()))? {
            sensitivity.push((*scale, r));
        }
    }
    sensitivity.sort_by(|a, b| a.0.total_cmp(&b.0));

    Ok(Computed {
        trial_names: main.trials.iter().map(|t| t.name.clone()).collect(),
        complete,
        rmse: rmse_measured,
        rmse_truth,
        max_error,
        psd,
        spring_ap: mean_sd(&ap),
        spring_ie: mean_sd(&ie),
        within_ap: frac(in_ap),
        within_ie: frac(in_ie),
        cop_range_walking,
        figure3,
        pressure_frame,
        sensitivity,
    })
}

/// The unit of a component as Table 2 writes it (`N`, `Nm`, `deg`, `mm`).
pub(crate) fn unit(c: CanonicalChannel) -> &'static str {
    c.unit()
}

use crate::study::write_file;

fn rmse_table(r: &[[f64; 3]; 12]) -> String {
    let mut s = String::from("component,unit,LC,DC,LDCS\n");
    for (ci, c) in COMPONENTS.iter().enumerate() {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            c.name(),
            unit(*c),
            r[ci][0],
            r[ci][1],
            r[ci][2]
        );
    }
    s
}

pub(crate) fn write(c: &Computed, out: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut files = vec![write_file(out, "table2_rmse.csv", &rmse_table(&c.rmse))?];
    if let Some(t) = &c.rmse_truth {
        files.push(write_file(out, "table2_rmse_vs_truth.csv", &rmse_table(t))?);
    }
    let mut s = String::from("component,scenario,min,max\n");
    for (ci, comp) in COMPONENTS.iter().enumerate() {
        for (si, p) in SCENARIOS.iter().enumerate() {
            let (lo, hi) = c.max_error[ci][si];
            let _ = writeln!(s, "{},{},{lo},{hi}", comp.name(), label(*p));
        }
    }
    files.push(write_file(out, "figure2_max_error.csv", &s)?);
    let mut s = String::from("scenario,trial,freq_Hz,psd\n");
    for p in &c.psd {
        for (f, v) in p.freqs_hz.iter().zip(&p.psd) {
            let _ = writeln!(s, "{},{},{f},{v}", label(SCENARIOS[p.scenario]), p.trial);
        }
    }
    files.push(write_file(out, "figure3_psd.csv", &s)?);
    let mut s = String::from("scenario,trial,jitter_mm\n");
    for p in &c.psd {
        let _ = writeln!(
            s,
            "{},{},{}",
            label(SCENARIOS[p.scenario]),
            p.trial,
            p.jitter_mm
        );
    }
    files.push(write_file(out, "jitter.csv", &s)?);
    let s = format!(
        "dof,unit,mean,sd\nap,N,{},{}\nie,Nm,{},{}\n",
        c.spring_ap.0, c.spring_ap.1, c.spring_ie.0, c.spring_ie.1
    );
    files.push(write_file(out, "spring_loads.csv", &s)?);
    let s = format!(
        "dof,fraction_within\nap,{}\nie,{}\n",
        c.within_ap, c.within_ie
    );
    files.push(write_file(out, "bounds.csv", &s)?);
    let mut s = String::from("error_scale,scenario,component,rmse\n");
    for (scale, r) in &c.sensitivity {
        for (si, p) in SCENARIOS.iter().enumerate() {
            for (ci, comp) in COMPONENTS.iter().enumerate() {
                let _ = writeln!(s, "{scale},{},{},{}", label(*p), comp.name(), r[ci][si]);
            }
        }
    }
    files.push(write_file(out, "sensitivity.csv", &s)?);
    Ok(files)
}
