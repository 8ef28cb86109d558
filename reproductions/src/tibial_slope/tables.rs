//! `sweep.csv` (means and peaks over the cycle per model) and `spearman.csv` (their rank
//! correlation with the slope, per activity).
//!
//! Statistics use the frames that converged in every simulation of the activity, so that each
//! slope is summarised over the same part of the cycle (a frame that failed in one model is left
//! out of all; the report says how many). Definitions:
//!
//! | column | statistic |
//! |---|---|
//! | `ap_mean_mm` | mean of `ap_mm` (femoral origin relative to the tibial component, + anterior) |
//! | `ap_peak_posterior_mm` | minimum of `ap_mm` (the most posterior position) |
//! | `cop_medial_ap_mean_mm`, `cop_lateral_ap_mean_mm` | mean AP of each compartment's CoP (frames with contact there) |
//! | `force_ap_peak_N`, `force_si_peak_N` | the contact force's peak in the direction of the baseline model's peak (signed; `force_si` is negative in compression) |
//! | `moment_fe_peak_Nm`, `moment_aa_peak_Nm`, `moment_ie_peak_Nm` | the contact moment's peak in the direction of the baseline model's peak (signed) |
//! | `ie_peak_deg` | maximum of `ie_deg` (peak internal rotation, + internal) |
//!
//! "In the direction of the baseline model's peak": the baseline model's (slope 7 deg, else the
//! slope nearest to it) value of largest magnitude fixes the direction (maximum if positive,
//! minimum if negative) and every model of the activity reports its extreme in that direction
//! (our choice: a load with positive and negative peaks of similar size would otherwise switch
//! between them from one slope to the next, which says nothing about the slope).

use std::path::{Path, PathBuf};

use arthro::metrics::spearman;

use super::run::{Batch, Series};
use super::transform::BASELINE_SLOPE_DEG;
use crate::Error;

/// The header of `sweep.csv` (issue 8).
pub const SWEEP_HEADER: &str = "activity,slope_deg,ap_mean_mm,ap_peak_posterior_mm,cop_medial_ap_mean_mm,cop_lateral_ap_mean_mm,force_ap_peak_N,force_si_peak_N,moment_fe_peak_Nm,moment_aa_peak_Nm,moment_ie_peak_Nm,ie_peak_deg";

/// The output columns of `sweep.csv` after `activity,slope_deg`.
pub const OUTPUTS: [&str; 10] = [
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
];

/// One row of `sweep.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// `walking` or `squat`.
    pub activity: &'static str,
    /// Posterior tibial slope, deg.
    pub slope_deg: f64,
    /// The ten outputs in [`OUTPUTS`] order.
    pub values: [f64; 10],
}

/// One row of `spearman.csv`: `r_s` or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub struct SpearmanRow {
    /// Activity.
    pub activity: &'static str,
    /// Output column.
    pub output: &'static str,
    /// Spearman's rank correlation with the slope, or the reason it is undefined.
    pub r_s: Result<f64, String>,
}

/// Everything the figures and the report need.
pub(crate) struct Computed {
    pub sweep: Vec<SweepRow>,
    pub spearman: Vec<SpearmanRow>,
    /// Per activity: frames used / frames in the trial.
    pub frames_used: Vec<(&'static str, usize, usize)>,
    /// Per activity, per slope: mean tension of each ligament over the used frames, N.
    pub ligament_means: Vec<Vec<Option<Vec<f64>>>>,
    /// `bone_frame.csv` rows: activity, slope (deg), mean and most posterior AP of the femoral
    /// origin in the tibial bone frame (mm).
    pub bone_ap: Vec<(&'static str, f64, f64, f64)>,
    /// Per activity: r_s of the bone-frame mean AP with the slope.
    pub bone_ap_rs: Vec<(&'static str, Result<f64, String>)>,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

fn signed_extreme(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(f64::NAN, |m, x| {
        if m.is_nan() || x.abs() > m.abs() {
            x
        } else {
            m
        }
    })
}

fn pick<'a>(x: &'a [f64], used: &'a [usize]) -> impl Iterator<Item = f64> + 'a {
    used.iter().map(move |&k| x[k]).filter(|v| v.is_finite())
}

/// The extreme of `v` in direction `dir` (maximum for `dir > 0`, minimum otherwise).
fn extreme(v: impl Iterator<Item = f64>, dir: f64) -> f64 {
    if dir > 0.0 {
        v.fold(f64::NEG_INFINITY, f64::max)
    } else {
        v.fold(f64::INFINITY, f64::min)
    }
}

/// The five signed load series of `s` (AP and axial force, FE, AA, IE moment).
fn loads(s: &Series) -> [&[f64]; 5] {
    [
        &s.force_ap_n,
        &s.force_si_n,
        &s.moment_fe_nm,
        &s.moment_aa_nm,
        &s.moment_ie_nm,
    ]
}

/// The peak directions (+1 maximum, -1 minimum) of the five loads: the signs of the baseline
/// series' values of largest magnitude.
pub(crate) fn peak_directions(baseline: &Series, used: &[usize]) -> [f64; 5] {
    loads(baseline).map(|x| {
        if signed_extreme(pick(x, used)) >= 0.0 {
            1.0
        } else {
            -1.0
        }
    })
}

/// The ten outputs of one simulation over the frames `used`, the loads' peaks in `dirs`.
pub(crate) fn outputs(s: &Series, used: &[usize], dirs: &[f64; 5]) -> [f64; 10] {
    let l = loads(s);
    [
        mean(pick(&s.ap_mm, used)),
        pick(&s.ap_mm, used).fold(f64::INFINITY, f64::min),
        mean(pick(&s.cop_medial_ap_mm, used)),
        mean(pick(&s.cop_lateral_ap_mm, used)),
        extreme(pick(l[0], used), dirs[0]),
        extreme(pick(l[1], used), dirs[1]),
        extreme(pick(l[2], used), dirs[2]),
        extreme(pick(l[3], used), dirs[3]),
        extreme(pick(l[4], used), dirs[4]),
        pick(&s.ie_deg, used).fold(f64::NEG_INFINITY, f64::max),
    ]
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

pub(crate) fn compute(batch: &Batch) -> Computed {
    let mut sweep = Vec::new();
    let mut spearman_rows = Vec::new();
    let mut frames_used = Vec::new();
    let mut ligament_means = Vec::new();
    let mut bone_ap = Vec::new();
    let mut bone_ap_rs = Vec::new();
    for a in &batch.activities {
        let mut bone_mean = Vec::new();
        let used = common_frames(&a.per_slope, a.time_s.len());
        // The baseline model (or the one nearest to it that ran) fixes the peak directions.
        let base = batch
            .slopes_deg
            .iter()
            .zip(&a.per_slope)
            .filter_map(|(s, r)| r.as_ref().ok().map(|x| (s, x)))
            .min_by(|x, y| {
                let d = |s: &f64| (s - BASELINE_SLOPE_DEG).abs();
                d(x.0).total_cmp(&d(y.0))
            });
        let dirs = base.map_or([1.0; 5], |(_, x)| peak_directions(x, &used));
        frames_used.push((a.label, used.len(), a.time_s.len()));
        let mut lig = Vec::new();
        let mut slopes = Vec::new();
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); OUTPUTS.len()];
        for (s, r) in batch.slopes_deg.iter().zip(&a.per_slope) {
            match r {
                Ok(series) if !used.is_empty() => {
                    let values = outputs(series, &used, &dirs);
                    sweep.push(SweepRow {
                        activity: a.label,
                        slope_deg: *s,
                        values,
                    });
                    slopes.push(*s);
                    let m = mean(pick(&series.ap_bone_mm, &used));
                    let lo = pick(&series.ap_bone_mm, &used).fold(f64::INFINITY, f64::min);
                    bone_ap.push((a.label, *s, m, lo));
                    bone_mean.push(m);
                    for (c, v) in columns.iter_mut().zip(values) {
                        c.push(v);
                    }
                    lig.push(Some(
                        series
                            .ligament_n
                            .iter()
                            .map(|f| mean(pick(f, &used)))
                            .collect(),
                    ));
                }
                _ => lig.push(None),
            }
        }
        ligament_means.push(lig);
        bone_ap_rs.push((
            a.label,
            spearman(&slopes, &bone_mean).map_err(|e| e.to_string()),
        ));
        for (name, c) in OUTPUTS.iter().zip(&columns) {
            let r_s = if c.iter().any(|v| !v.is_finite()) {
                Err("an output is not finite (no contact in a compartment?)".to_string())
            } else {
                spearman(&slopes, c).map_err(|e| e.to_string())
            };
            spearman_rows.push(SpearmanRow {
                activity: a.label,
                output: name,
                r_s,
            });
        }
    }
    Computed {
        sweep,
        spearman: spearman_rows,
        frames_used,
        ligament_means,
        bone_ap,
        bone_ap_rs,
    }
}

fn write(path: &Path, text: &str) -> Result<PathBuf, Error> {
    let (dir, name) = (
        path.parent().unwrap_or(Path::new(".")),
        path.file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default(),
    );
    crate::study::write_file(dir, name, text)
}

/// Writes `sweep.csv`, `spearman.csv` and `bone_frame.csv` (the femoral AP position in the
/// tibial bone frame, `activity,slope_deg,ap_bone_mean_mm,ap_bone_peak_posterior_mm`) into
/// `out`.
pub(crate) fn write_tables(c: &Computed, out: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut sweep = format!("{SWEEP_HEADER}\n");
    for r in &c.sweep {
        sweep.push_str(&format!("{},{}", r.activity, r.slope_deg));
        for v in r.values {
            sweep.push_str(&format!(",{v:.6}"));
        }
        sweep.push('\n');
    }
    let mut rs = String::from("activity,output,r_s\n");
    for r in &c.spearman {
        match &r.r_s {
            Ok(v) => rs.push_str(&format!("{},{},{v:.6}\n", r.activity, r.output)),
            Err(_) => rs.push_str(&format!("{},{},NaN\n", r.activity, r.output)),
        }
    }
    let mut bone = String::from("activity,slope_deg,ap_bone_mean_mm,ap_bone_peak_posterior_mm\n");
    for (a, s, m, lo) in &c.bone_ap {
        bone.push_str(&format!("{a},{s},{m:.6},{lo:.6}\n"));
    }
    Ok(vec![
        write(&out.join("sweep.csv"), &sweep)?,
        write(&out.join("spearman.csv"), &rs)?,
        write(&out.join("bone_frame.csv"), &bone)?,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_extreme_keeps_the_sign_of_the_largest_magnitude() {
        assert_eq!(signed_extreme([3.0, -5.0, 4.0].into_iter()), -5.0);
        assert_eq!(signed_extreme([-1.0, 2.0].into_iter()), 2.0);
        assert!(signed_extreme(std::iter::empty()).is_nan());
    }

    #[test]
    fn peaks_follow_the_direction_of_the_baseline_peak() {
        let series = |ie: Vec<f64>| Series {
            moment_ie_nm: ie,
            force_ap_n: vec![0.0; 3],
            force_si_n: vec![-1.0; 3],
            moment_fe_nm: vec![0.0; 3],
            moment_aa_nm: vec![0.0; 3],
            ..Series::default()
        };
        // Baseline: peaks +6 and -5, so the direction is "maximum"; another model with +5.5
        // and -6 reports +5.5, not -6.
        let used = [0, 1, 2];
        let dirs = peak_directions(&series(vec![6.0, -5.0, 0.0]), &used);
        assert_eq!(dirs, [1.0, -1.0, 1.0, 1.0, 1.0]);
        let other = series(vec![5.5, -6.0, 0.0]);
        assert_eq!(extreme(pick(&other.moment_ie_nm, &used), dirs[4]), 5.5);
        assert_eq!(extreme(pick(&other.force_si_n, &used), dirs[1]), -1.0);
    }

    #[test]
    fn common_frames_drop_a_frame_that_failed_in_any_model() {
        let ok = |c: Vec<bool>| -> Result<Series, String> {
            Ok(Series {
                converged: c,
                ..Series::default()
            })
        };
        let per = vec![
            ok(vec![true, true, false, true]),
            ok(vec![true, false, true, true]),
            Err("model error".into()),
        ];
        assert_eq!(common_frames(&per, 4), vec![0, 3]);
    }
}
