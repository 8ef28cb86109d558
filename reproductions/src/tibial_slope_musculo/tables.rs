//! `sweep.csv` (per model, means and peaks over the cycle), `forces.csv` (the other muscle
//! and ligament peaks of the paper's Figure 6), `spearman.csv` (every output's rank correlation
//! with the slope, per activity), `convergence.csv` (per simulation) and `frames.csv` (every
//! solved frame's values, the data behind the figures).
//!
//! A simulation's statistics use its own converged frames (an unconverged frame is left out;
//! the report gives every simulation's count), and a simulation that stopped before the end of
//! its window has no row. (The frames that converged in every model of the activity, the
//! joint-level study's rule, are used only for the per-frame correlation of finding 1 and
//! counted in the report: with the earlier COMAK solver they were too few to stand for the
//! cycle, 21 of 112 in walking, and with today's a frame left out of one model would be left
//! out of all 13, as walking's 1.79 s, near the axial peak, would be. Once every frame
//! converges the two rules agree.) Definitions, as the joint-level study's where the column is
//! the same:
//!
//! | column | statistic |
//! |---|---|
//! | `ap_mean_mm` | mean AP translation of the femoral component relative to the tibial component (+ anterior) |
//! | `ap_peak_posterior_mm` | its minimum (the most posterior position) |
//! | `cop_medial_ap_mean_mm`, `cop_lateral_ap_mean_mm` | mean AP of each compartment's centre of pressure on the inlay (frames with contact there) |
//! | `force_ap_peak_N`, `force_si_peak_N` | the contact force's peak in the direction of the baseline model's peak (signed; `force_si` negative in compression) |
//! | `moment_fe_peak_Nm`, `moment_aa_peak_Nm`, `moment_ie_peak_Nm` | the contact moment's peak in the direction of the baseline model's peak (signed) |
//! | `ie_peak_deg` | maximum internal rotation (+ internal) |
//! | `quadriceps_peak_N` | maximum of the summed quadriceps force |
//! | `patellofemoral_force_peak_N` | maximum of the patellofemoral contact force's magnitude |
//! | `patellar_tendon_peak_N`, `mcl_peak_N`, `pfl_peak_N`, `lcl_peak_N` | maxima of the summed tension of the patellar tendon's, the MCL's (superficial and deep), the popliteofibular ligament's and the LCL's bundles |
//!
//! "In the direction of the baseline model's peak": the baseline model's (7 deg, else the slope
//! nearest to it) value of largest magnitude fixes the direction and every model reports its
//! extreme in that direction (the joint-level study's rule, `tibial_slope/tables.rs`).

use std::path::{Path, PathBuf};

use arthro::metrics::spearman;

use super::run::{Batch, Series};
use super::{BASELINE_SLOPE_DEG, LIGAMENTS};
use crate::Error;

/// A per-frame series of a simulation.
pub type Pick = fn(&Series) -> &[f64];

/// How an output summarises its series over the used frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum Stat {
    #[default]
    Mean,
    Min,
    Max,
    /// The extreme in the direction of the baseline model's largest magnitude.
    BaselinePeak,
}

/// The columns of `sweep.csv` after `activity,slope_deg`.
pub const OUTPUTS: [&str; 16] = [
    "ap_mean_mm",
    "ap_peak_posterior_mm",
    "cop_medial_ap_mean_mm",
    "cop_lateral_ap_mean_mm",
    "force_ap_peak_N",
    "force_si_peak_N",
    "moment_fe_peak_Nm",
    "moment_aa_peak_Nm",
    "moment_ie_peak_Nm",
    "ie_peak_deg",
    "quadriceps_peak_N",
    "patellofemoral_force_peak_N",
    "patellar_tendon_peak_N",
    "mcl_peak_N",
    "pfl_peak_N",
    "lcl_peak_N",
];

/// The columns of `forces.csv` after `activity,slope_deg`: the other muscle groups and every
/// ligament of the paper's list, maxima of the summed force (N).
pub const FORCE_OUTPUTS: [&str; 11] = [
    "hamstrings_peak_N",
    "gastrocnemius_peak_N",
    "smcl_peak_N",
    "dmcl_peak_N",
    "pol_peak_N",
    "pcap_peak_N",
    "itb_peak_N",
    "mpfl_peak_N",
    "lpfl_peak_N",
    "medial_axial_peak_N",
    "lateral_axial_peak_N",
];

fn lig(s: &Series, name: &str) -> Vec<f64> {
    s.ligament(name).to_vec()
}

/// The series behind an output and its statistic (owned: the MCL is a sum of two ligaments);
/// `None` for a name that is not an output.
fn series_of(output: &str, s: &Series) -> Option<(Vec<f64>, Stat)> {
    use Stat::*;
    let v = |x: &[f64]| x.to_vec();
    Some(match output {
        "ap_mean_mm" => (v(&s.ap_mm), Mean),
        "ap_peak_posterior_mm" => (v(&s.ap_mm), Min),
        "cop_medial_ap_mean_mm" => (v(&s.cop_medial_ap_mm), Mean),
        "cop_lateral_ap_mean_mm" => (v(&s.cop_lateral_ap_mm), Mean),
        "force_ap_peak_N" => (v(&s.force_ap_n), BaselinePeak),
        "force_si_peak_N" => (v(&s.force_si_n), BaselinePeak),
        "moment_fe_peak_Nm" => (v(&s.moment_fe_nm), BaselinePeak),
        "moment_aa_peak_Nm" => (v(&s.moment_aa_nm), BaselinePeak),
        "moment_ie_peak_Nm" => (v(&s.moment_ie_nm), BaselinePeak),
        "ie_peak_deg" => (v(&s.ie_deg), Max),
        "quadriceps_peak_N" => (v(&s.quadriceps_n), Max),
        "patellofemoral_force_peak_N" => (v(&s.patellofemoral_n), Max),
        "patellar_tendon_peak_N" => (lig(s, "PT"), Max),
        "mcl_peak_N" => {
            let d = s.ligament("dMCL");
            let m = s
                .ligament("sMCL")
                .iter()
                .zip(d)
                .map(|(a, b)| a + b)
                .collect();
            (m, Max)
        }
        "pfl_peak_N" => (lig(s, "PFL"), Max),
        "lcl_peak_N" => (lig(s, "LCL"), Max),
        "hamstrings_peak_N" => (v(&s.hamstrings_n), Max),
        "gastrocnemius_peak_N" => (v(&s.gastrocnemius_n), Max),
        "smcl_peak_N" => (lig(s, "sMCL"), Max),
        "dmcl_peak_N" => (lig(s, "dMCL"), Max),
        "pol_peak_N" => (lig(s, "POL"), Max),
        "pcap_peak_N" => (lig(s, "pCAP"), Max),
        "itb_peak_N" => (lig(s, "ITB"), Max),
        "mpfl_peak_N" => (lig(s, "mPFL"), Max),
        "lpfl_peak_N" => (lig(s, "lPFL"), Max),
        "medial_axial_peak_N" => (v(&s.medial_axial_n), Max),
        "lateral_axial_peak_N" => (v(&s.lateral_axial_n), Max),
        _ => return None,
    })
}

/// One row of `sweep.csv` or `forces.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// `walking` or `squat`.
    pub activity: &'static str,
    /// Posterior tibial slope, deg.
    pub slope_deg: f64,
    /// The outputs, in [`OUTPUTS`] (or [`FORCE_OUTPUTS`]) order.
    pub values: Vec<f64>,
}

/// One row of `spearman.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpearmanRow {
    /// Activity.
    pub activity: &'static str,
    /// Output column.
    pub output: &'static str,
    /// Spearman's rank correlation with the slope, or why it is undefined.
    pub r_s: Result<f64, String>,
}

/// Everything the figures, findings and report need.
#[derive(Debug, Clone)]
pub(crate) struct Computed {
    pub sweep: Vec<Row>,
    pub forces: Vec<Row>,
    pub spearman: Vec<SpearmanRow>,
    /// Per activity: the frames that converged in every model, frames of the window.
    pub frames_used: Vec<(&'static str, usize, usize)>,
    /// Per activity: the frames converged in every model at which the AP translation's r_s
    /// with the slope is <= -0.8, and those frames with an r_s.
    pub ap_posterior_frames: Vec<(&'static str, usize, usize)>,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

fn pick<'a>(x: &'a [f64], used: &'a [usize]) -> impl Iterator<Item = f64> + 'a {
    used.iter()
        .filter_map(move |&k| x.get(k).copied())
        .filter(|v| v.is_finite())
}

fn largest_magnitude(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(f64::NAN, |m, x| {
        if m.is_nan() || x.abs() > m.abs() {
            x
        } else {
            m
        }
    })
}

fn statistic(x: &[f64], used: &[usize], stat: Stat, dir: f64) -> f64 {
    let it = pick(x, used);
    match stat {
        Stat::Mean => mean(it),
        Stat::Min => it.fold(f64::INFINITY, f64::min),
        Stat::Max => it.fold(f64::NEG_INFINITY, f64::max),
        Stat::BaselinePeak if dir > 0.0 => it.fold(f64::NEG_INFINITY, f64::max),
        Stat::BaselinePeak => it.fold(f64::INFINITY, f64::min),
    }
}

/// Frames that converged in every simulation of the activity that ran.
pub(crate) fn common_frames(per_slope: &[Result<Series, String>], n: usize) -> Vec<usize> {
    (0..n)
        .filter(|&k| {
            per_slope
                .iter()
                .filter_map(|r| r.as_ref().ok())
                .all(|s| s.converged.get(k).copied().unwrap_or(false))
        })
        .collect()
}

/// The rows of `outputs` for one activity: every simulation that solved its whole window,
/// each over its own converged frames, the peak directions fixed by `base`.
fn rows(
    label: &'static str,
    slopes: &[f64],
    per_slope: &[Result<Series, String>],
    base: Option<&Series>,
    outputs: &[&'static str],
) -> Vec<Row> {
    let dirs: Vec<f64> = outputs
        .iter()
        .map(|o| {
            base.map_or(1.0, |b| {
                let (x, _) = series_of(o, b).unwrap_or_default();
                if largest_magnitude(pick(&x, &b.converged_indices())) >= 0.0 {
                    1.0
                } else {
                    -1.0
                }
            })
        })
        .collect();
    slopes
        .iter()
        .zip(per_slope)
        .filter_map(|(s, r)| r.as_ref().ok().filter(|x| x.complete()).map(|x| (s, x)))
        .map(|(s, series)| {
            let used = series.converged_indices();
            Row {
                activity: label,
                slope_deg: *s,
                values: outputs
                    .iter()
                    .zip(&dirs)
                    .map(|(o, d)| {
                        series_of(o, series)
                            .map_or(f64::NAN, |(x, stat)| statistic(&x, &used, stat, *d))
                    })
                    .collect(),
            }
        })
        .collect()
}

fn correlations(label: &'static str, rows: &[Row], outputs: &[&'static str]) -> Vec<SpearmanRow> {
    let slopes: Vec<f64> = rows.iter().map(|r| r.slope_deg).collect();
    outputs
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let c: Vec<f64> = rows.iter().map(|r| r.values[i]).collect();
            let r_s = if c.iter().any(|v| !v.is_finite()) {
                Err("an output is not finite (no contact in a compartment?)".to_string())
            } else {
                spearman(&slopes, &c).map_err(|e| e.to_string())
            };
            SpearmanRow {
                activity: label,
                output: o,
                r_s,
            }
        })
        .collect()
}

/// Per used frame, Spearman's r_s of the AP translation with the slope: how many are <= -0.8,
/// of how many with one.
fn ap_posterior_frames(
    slopes: &[f64],
    per_slope: &[Result<Series, String>],
    used: &[usize],
) -> (usize, usize) {
    let ok: Vec<(f64, &Series)> = slopes
        .iter()
        .zip(per_slope)
        .filter_map(|(s, r)| r.as_ref().ok().map(|x| (*s, x)))
        .collect();
    let xs: Vec<f64> = ok.iter().map(|(s, _)| *s).collect();
    let mut n = 0;
    let mut posterior = 0;
    for &k in used {
        let ys: Vec<f64> = ok.iter().map(|(_, x)| x.ap_mm[k]).collect();
        if let Ok(r) = spearman(&xs, &ys) {
            n += 1;
            if r <= -0.8 {
                posterior += 1;
            }
        }
    }
    (posterior, n)
}

pub(crate) fn compute(batch: &Batch) -> Computed {
    let mut c = Computed {
        sweep: Vec::new(),
        forces: Vec::new(),
        spearman: Vec::new(),
        frames_used: Vec::new(),
        ap_posterior_frames: Vec::new(),
    };
    for a in &batch.activities {
        let common = common_frames(&a.per_slope, a.time_s.len());
        c.frames_used.push((a.label, common.len(), a.time_s.len()));
        // The baseline model (or the complete one nearest to it) fixes the peak directions.
        let base = batch
            .slopes_deg
            .iter()
            .zip(&a.per_slope)
            .filter_map(|(s, r)| r.as_ref().ok().filter(|x| x.complete()).map(|x| (s, x)))
            .min_by(|x, y| {
                let d = |s: &f64| (s - BASELINE_SLOPE_DEG).abs();
                d(x.0).total_cmp(&d(y.0))
            })
            .map(|(_, x)| x);
        let sweep = rows(a.label, &batch.slopes_deg, &a.per_slope, base, &OUTPUTS);
        let forces = rows(
            a.label,
            &batch.slopes_deg,
            &a.per_slope,
            base,
            &FORCE_OUTPUTS,
        );
        c.spearman.extend(correlations(a.label, &sweep, &OUTPUTS));
        c.spearman
            .extend(correlations(a.label, &forces, &FORCE_OUTPUTS));
        let (p, n) = ap_posterior_frames(&batch.slopes_deg, &a.per_slope, &common);
        c.ap_posterior_frames.push((a.label, p, n));
        c.sweep.extend(sweep);
        c.forces.extend(forces);
    }
    c
}

fn table(header: &[&str], rows: &[Row]) -> String {
    let mut t = format!("activity,slope_deg,{}\n", header.join(","));
    for r in rows {
        t.push_str(&format!("{},{}", r.activity, r.slope_deg));
        for v in &r.values {
            t.push_str(&format!(",{v:.6}"));
        }
        t.push('\n');
    }
    t
}

/// The per-frame columns of `frames.csv` after `activity,slope_deg,time_s,converged`.
pub const FRAME_COLUMNS: [&str; 22] = [
    "fe_deg",
    "aa_deg",
    "ie_deg",
    "ml_mm",
    "ap_mm",
    "si_mm",
    "cop_medial_ap_mm",
    "cop_lateral_ap_mm",
    "force_ml_N",
    "force_ap_N",
    "force_si_N",
    "moment_fe_Nm",
    "moment_aa_Nm",
    "moment_ie_Nm",
    "medial_axial_N",
    "lateral_axial_N",
    "patellofemoral_N",
    "quadriceps_N",
    "hamstrings_N",
    "gastrocnemius_N",
    "kkt_residual",
    "force_residual",
];

fn frame_values(s: &Series) -> [&[f64]; 22] {
    [
        &s.fe_deg,
        &s.aa_deg,
        &s.ie_deg,
        &s.ml_mm,
        &s.ap_mm,
        &s.si_mm,
        &s.cop_medial_ap_mm,
        &s.cop_lateral_ap_mm,
        &s.force_ml_n,
        &s.force_ap_n,
        &s.force_si_n,
        &s.moment_fe_nm,
        &s.moment_aa_nm,
        &s.moment_ie_nm,
        &s.medial_axial_n,
        &s.lateral_axial_n,
        &s.patellofemoral_n,
        &s.quadriceps_n,
        &s.hamstrings_n,
        &s.gastrocnemius_n,
        &s.kkt,
        &s.residual,
    ]
}

/// `frames.csv`: every solved frame of every simulation, converged or not (the `converged`
/// column, 1 or 0), with the series the figures draw and each ligament's tension (`<name>_N`).
fn frames_csv(batch: &Batch) -> String {
    let mut t = format!(
        "activity,slope_deg,time_s,converged,{},{}\n",
        FRAME_COLUMNS.join(","),
        LIGAMENTS
            .iter()
            .map(|(n, _)| format!("{n}_N"))
            .collect::<Vec<_>>()
            .join(",")
    );
    for a in &batch.activities {
        for (slope, r) in batch.slopes_deg.iter().zip(&a.per_slope) {
            let Ok(s) = r else { continue };
            let cols = frame_values(s);
            for k in 0..s.time_s.len() {
                t.push_str(&format!(
                    "{},{slope},{},{}",
                    a.label,
                    s.time_s[k],
                    u8::from(s.converged[k])
                ));
                for c in cols
                    .iter()
                    .copied()
                    .chain(s.ligament_n.iter().map(Vec::as_slice))
                {
                    t.push_str(&format!(",{:.6}", c[k]));
                }
                t.push('\n');
            }
        }
    }
    t
}

/// Writes `sweep.csv`, `forces.csv`, `spearman.csv`, `convergence.csv` and `frames.csv` into
/// `out`.
pub(crate) fn write_tables(batch: &Batch, c: &Computed, out: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut rs = String::from("activity,output,r_s\n");
    for r in &c.spearman {
        match &r.r_s {
            Ok(v) => rs.push_str(&format!("{},{},{v:.6}\n", r.activity, r.output)),
            Err(_) => rs.push_str(&format!("{},{},NaN\n", r.activity, r.output)),
        }
    }
    let mut conv = String::from(
        "activity,slope_deg,frames,converged,settle_converged,settle_iterations,\
         mean_iterations,largest_kkt_residual,cpu_seconds\n",
    );
    for a in &batch.activities {
        for (s, r) in batch.slopes_deg.iter().zip(&a.per_slope) {
            match r {
                Ok(x) => {
                    let (sc, si) = x.settle.map_or((String::new(), String::new()), |(c, i)| {
                        (c.to_string(), i.to_string())
                    });
                    let it = x.iterations.iter().map(|&i| f64::from(i));
                    let worst = x.kkt.iter().copied().fold(0.0, f64::max);
                    conv.push_str(&format!(
                        "{},{s},{},{},{sc},{si},{:.2},{worst:.3e},{:.2}\n",
                        a.label,
                        x.time_s.len(),
                        x.converged_frames(),
                        mean(it),
                        x.cpu_seconds
                    ));
                }
                Err(_) => conv.push_str(&format!("{},{s},{},0,,,,,\n", a.label, a.time_s.len())),
            }
        }
    }
    Ok(vec![
        crate::study::write_file(out, "sweep.csv", &table(&OUTPUTS, &c.sweep))?,
        crate::study::write_file(out, "forces.csv", &table(&FORCE_OUTPUTS, &c.forces))?,
        crate::study::write_file(out, "spearman.csv", &rs)?,
        crate::study::write_file(out, "convergence.csv", &conv)?,
        crate::study::write_file(out, "frames.csv", &frames_csv(batch))?,
    ])
}

/// The ligament names of the tables, for the report.
pub(crate) fn ligament_names() -> Vec<&'static str> {
    LIGAMENTS.iter().map(|(n, _)| *n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(converged: Vec<bool>) -> Series {
        Series {
            converged,
            ..Series::default()
        }
    }

    #[test]
    fn common_frames_drop_a_frame_that_failed_in_any_model() {
        let per = vec![
            Ok(series(vec![true, true, false, true])),
            Ok(series(vec![true, false, true, true])),
            Err("could not run".into()),
        ];
        assert_eq!(common_frames(&per, 4), vec![0, 3]);
    }

    #[test]
    fn the_mcl_is_the_superficial_and_deep_bundles_summed() {
        let mut s = Series {
            ligament_n: vec![vec![0.0; 2]; LIGAMENTS.len()],
            ..Series::default()
        };
        s.ligament_n[0] = vec![10.0, 30.0]; // sMCL
        s.ligament_n[1] = vec![5.0, 1.0]; // dMCL
        s.ligament_n[2] = vec![100.0, 100.0]; // POL: not the MCL of the table
        let (x, stat) = series_of("mcl_peak_N", &s).unwrap();
        assert_eq!(x, vec![15.0, 31.0]);
        assert_eq!(statistic(&x, &[0, 1], stat, 1.0), 31.0);
    }

    #[test]
    fn every_output_names_a_series() {
        let s = Series {
            ligament_n: vec![vec![1.0]; LIGAMENTS.len()],
            ..Series::default()
        };
        for o in OUTPUTS.iter().chain(&FORCE_OUTPUTS) {
            assert!(series_of(o, &s).is_some(), "{o}");
        }
        assert!(series_of("not_an_output", &s).is_none());
        assert_eq!(series_of("itb_peak_N", &s).unwrap().0, vec![1.0]);
    }
}
