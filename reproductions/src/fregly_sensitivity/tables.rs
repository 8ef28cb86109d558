//! Tables 1-4 and the lift-off counts from the simulations' contact series.
//!
//! # The "% change" (our reading of Fregly et al. 2008, papers.md B)
//!
//! For a perturbed simulation, a side `s` (medial, lateral) and a quantity `x` (axial contact
//! force, peak pressure, contact area), over the frames `K` that are valid in both the nominal
//! and the perturbed simulation:
//!
//! ```text
//! change(s, x) = 100 * (max_{k in K} x_pert(s, k) - max_{k in K} x_nom(s, k)) / max_{k in K} x_nom(s, k)
//! ```
//!
//! (arthro-metrics' [`percent_change_of_max`]). A table cell is the largest `|change(s, x)|`
//! over both sides and over the simulations of the row (the - and the + offset of the DOF;
//! the one split of analysis 4).

use std::path::{Path, PathBuf};

use arthro::metrics::percent_change_of_max;

use super::sims::{Case, Contact, Run};
use crate::Error;

/// The three quantities of the tables, in column order.
pub const QUANTITIES: [&str; 3] = ["force", "pressure", "area"];

/// The two sides, index 0 and 1 of [`Contact`]'s series.
pub const SIDES: [&str; 2] = ["medial", "lateral"];

/// `series[k]` for the frames `k` where `mask[k]`.
fn masked(series: &[f64], mask: &[bool]) -> Vec<f64> {
    series
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .map(|(v, _)| *v)
        .collect()
}

/// The frames valid in both simulations.
fn common(nominal: &Contact, run: &Contact) -> Result<Vec<bool>, Error> {
    if nominal.len() != run.len() {
        return Err(Error::Input(format!(
            "a perturbed simulation has {} frames, the nominal one {}",
            run.len(),
            nominal.len()
        )));
    }
    Ok(nominal
        .valid
        .iter()
        .zip(&run.valid)
        .map(|(a, b)| *a && *b)
        .collect())
}

/// The signed % change of the cycle maximum of quantity `q` (index into [`QUANTITIES`]) on
/// `side` (index into [`SIDES`]), over the frames valid in both (see the module docs).
///
/// # Errors
/// No common valid frame, or a nominal maximum of zero (that side never in contact).
pub fn side_change(nominal: &Contact, run: &Contact, q: usize, side: usize) -> Result<f64, Error> {
    let mask = common(nominal, run)?;
    let n = masked(nominal.series(q, side), &mask);
    let p = masked(run.series(q, side), &mask);
    Ok(percent_change_of_max(&n, &p)?)
}

/// A table cell per quantity: the largest absolute [`side_change`] over both sides and over
/// `runs` (percent).
///
/// # Errors
/// As [`side_change`]; no runs.
pub fn cell(nominal: &Contact, runs: &[&Contact]) -> Result<[f64; 3], Error> {
    if runs.is_empty() {
        return Err(Error::Input("a table row without simulations".into()));
    }
    let mut out = [0.0f64; 3];
    for (q, v) in out.iter_mut().enumerate() {
        for run in runs {
            for side in 0..2 {
                *v = v.max(side_change(nominal, run, q, side)?.abs());
            }
        }
    }
    Ok(out)
}

/// Frames (valid in both) in which `side` of `run` carries no contact (zero area: no element
/// in contact) while the nominal side does.
pub fn liftoff_frames(nominal: &Contact, run: &Contact, side: usize) -> Result<usize, Error> {
    let mask = common(nominal, run)?;
    Ok((0..mask.len())
        .filter(|&k| mask[k] && nominal.area[side][k] > 0.0 && run.area[side][k] <= 0.0)
        .count())
}

/// One row of a table: its label and the three cells (percent).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// `AP`, `SI`, ... or `50-50`, `70-30`.
    pub case: &'static str,
    /// Force, peak pressure and area change, percent; `None` when the row's simulations
    /// failed entirely or a side never touched in the nominal run.
    pub values: Option<[f64; 3]>,
    /// Why `values` is `None`.
    pub note: Option<String>,
}

/// One line of `changes.csv`: a side's signed change for one simulation and quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// The simulation.
    pub case: Case,
    /// Side index.
    pub side: usize,
    /// Quantity index.
    pub quantity: usize,
    /// Nominal maximum over the common frames.
    pub nominal_max: f64,
    /// Perturbed maximum over the common frames.
    pub perturbed_max: f64,
    /// Signed % change.
    pub change_pct: f64,
}

/// The tables and lift-off counts of a run of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct Tables {
    /// Tables 1-4, rows in the paper's order.
    pub tables: [Vec<Row>; 4],
    /// Signed changes per simulation, side and quantity.
    pub changes: Vec<Change>,
    /// `(case, side, lift-off frames)` per simulation of analyses 1-4.
    pub liftoff: Vec<(Case, usize, usize)>,
}

fn max_over(s: &[f64], mask: &[bool]) -> f64 {
    masked(s, mask)
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Computes the tables from the nominal run and the study's runs.
pub(crate) fn compute(nominal: &Contact, runs: &[Run]) -> Tables {
    let mut tables: [Vec<Row>; 4] = Default::default();
    let mut changes = Vec::new();
    let mut liftoff = Vec::new();
    for run in runs.iter().filter(|r| r.case.analysis > 0) {
        if run.contact.is_empty() {
            continue;
        }
        let Ok(mask) = common(nominal, &run.contact) else {
            continue;
        };
        for side in 0..2 {
            for q in 0..3 {
                if let Ok(change_pct) = side_change(nominal, &run.contact, q, side) {
                    changes.push(Change {
                        case: run.case,
                        side,
                        quantity: q,
                        nominal_max: max_over(nominal.series(q, side), &mask),
                        perturbed_max: max_over(run.contact.series(q, side), &mask),
                        change_pct,
                    });
                }
            }
            if let Ok(n) = liftoff_frames(nominal, &run.contact, side) {
                liftoff.push((run.case, side, n));
            }
        }
    }
    for (a, table) in tables.iter_mut().enumerate() {
        let analysis = a as u8 + 1;
        let mut labels: Vec<&'static str> = Vec::new();
        for r in runs.iter().filter(|r| r.case.analysis == analysis) {
            if !labels.contains(&r.case.label) {
                labels.push(r.case.label);
            }
        }
        for label in labels {
            let row_runs: Vec<&Run> = runs
                .iter()
                .filter(|r| r.case.analysis == analysis && r.case.label == label)
                .collect();
            let usable: Vec<&Contact> = row_runs
                .iter()
                .filter(|r| !r.contact.is_empty())
                .map(|r| &r.contact)
                .collect();
            let (values, note) = if usable.is_empty() {
                (None, Some("every simulation of the row failed".to_string()))
            } else {
                match cell(nominal, &usable) {
                    Ok(v) => (Some(v), None),
                    Err(e) => (None, Some(e.to_string())),
                }
            };
            let note = note.or_else(|| {
                let excluded: usize = row_runs.iter().map(|r| r.failed.len()).sum();
                (excluded > 0).then(|| format!("{excluded} failed frame(s) left out"))
            });
            table.push(Row {
                case: label,
                values,
                note,
            });
        }
    }
    Tables {
        tables,
        changes,
        liftoff,
    }
}

use crate::study::write_file;

fn number(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "NaN".to_string()
    }
}

/// Writes `table1.csv` ... `table4.csv`, `changes.csv` and `liftoff.csv` into `out`.
pub(crate) fn write(t: &Tables, out: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut files = Vec::new();
    for (a, rows) in t.tables.iter().enumerate() {
        let mut s = String::from("case,force_pct,pressure_pct,area_pct\n");
        for r in rows {
            let v = r.values.unwrap_or([f64::NAN; 3]);
            s.push_str(&format!(
                "{},{},{},{}\n",
                r.case,
                number(v[0]),
                number(v[1]),
                number(v[2])
            ));
        }
        files.push(write_file(out, &format!("table{}.csv", a + 1), &s)?);
    }
    let mut s =
        String::from("analysis,case,offset,side,quantity,nominal_max,perturbed_max,change_pct\n");
    for c in &t.changes {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            c.case.analysis,
            c.case.label,
            c.case.offset,
            SIDES[c.side],
            QUANTITIES[c.quantity],
            number(c.nominal_max),
            number(c.perturbed_max),
            number(c.change_pct)
        ));
    }
    files.push(write_file(out, "changes.csv", &s)?);
    let mut s = String::from("analysis,case,offset,side,liftoff_frames\n");
    for (case, side, n) in &t.liftoff {
        s.push_str(&format!(
            "{},{},{},{},{n}\n",
            case.analysis, case.label, case.offset, SIDES[*side]
        ));
    }
    files.push(write_file(out, "liftoff.csv", &s)?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A contact whose three quantities are `f`, `f / 100` and `f * 2` on both sides scaled by
    /// `medial` and `lateral`.
    fn contact(medial: &[f64], lateral: &[f64]) -> Contact {
        let scale = |s: &[f64], k: f64| s.iter().map(|v| v * k).collect::<Vec<_>>();
        Contact {
            force: [medial.to_vec(), lateral.to_vec()],
            pressure: [scale(medial, 0.01), scale(lateral, 0.01)],
            area: [scale(medial, 2.0), scale(lateral, 2.0)],
            valid: vec![true; medial.len()],
        }
    }

    #[test]
    fn side_change_is_the_change_of_the_cycle_maximum() {
        // Nominal medial maximum 400 (frame 1), perturbed maximum 500 (frame 2, another frame):
        // 100 (500 - 400) / 400 = +25 %. Lateral 200 -> 150: -25 %.
        let n = contact(&[100.0, 400.0, 300.0], &[200.0, 100.0, 50.0]);
        let p = contact(&[100.0, 300.0, 500.0], &[150.0, 0.0, 0.0]);
        assert!((side_change(&n, &p, 0, 0).unwrap() - 25.0).abs() < 1e-12);
        assert!((side_change(&n, &p, 0, 1).unwrap() + 25.0).abs() < 1e-12);
        // The quantities scale, so the percent changes are the same.
        assert!((side_change(&n, &p, 2, 0).unwrap() - 25.0).abs() < 1e-12);
    }

    #[test]
    fn a_cell_is_the_largest_absolute_change_over_sides_and_offsets() {
        // Offset -: medial 400 -> 420 (+5 %), lateral 200 -> 140 (-30 %);
        // offset +: medial 400 -> 600 (+50 %), lateral 200 -> 210 (+5 %). Cell: 50.
        let n = contact(&[400.0, 100.0], &[100.0, 200.0]);
        let minus = contact(&[420.0, 0.0], &[100.0, 140.0]);
        let plus = contact(&[100.0, 600.0], &[210.0, 0.0]);
        let c = cell(&n, &[&minus, &plus]).unwrap();
        for v in c {
            assert!((v - 50.0).abs() < 1e-12, "{c:?}");
        }
        // With only the - offset the lateral -30 % dominates.
        let c = cell(&n, &[&minus]).unwrap();
        assert!((c[0] - 30.0).abs() < 1e-12);
        assert!(cell(&n, &[]).is_err());
    }

    #[test]
    fn invalid_frames_are_left_out_of_both_maxima() {
        // Frame 1 failed in the perturbed run: the nominal maximum over frames 0 and 2 is 300,
        // the perturbed 330: +10 % (with frame 1 it would be 300 vs 1000).
        let n = contact(&[200.0, 1000.0, 300.0], &[1.0, 1.0, 1.0]);
        let mut p = contact(&[200.0, 5.0, 330.0], &[1.0, 1.0, 1.0]);
        p.valid[1] = false;
        assert!((side_change(&n, &p, 0, 0).unwrap() - 10.0).abs() < 1e-12);
    }

    #[test]
    fn liftoff_counts_frames_that_lose_a_contact_the_nominal_has() {
        let n = contact(&[100.0, 100.0, 0.0, 100.0], &[1.0; 4]);
        let p = contact(&[0.0, 50.0, 0.0, 0.0], &[1.0; 4]);
        // Frames 0 and 3; frame 2 had no nominal contact either.
        assert_eq!(liftoff_frames(&n, &p, 0).unwrap(), 2);
        assert_eq!(liftoff_frames(&n, &p, 1).unwrap(), 0);
    }

    #[test]
    fn a_side_never_in_contact_has_no_percent_change() {
        let n = contact(&[0.0, 0.0], &[1.0, 1.0]);
        let p = contact(&[1.0, 0.0], &[1.0, 1.0]);
        assert!(side_change(&n, &p, 0, 0).is_err());
        assert!(cell(&n, &[&p]).is_err());
    }
}
