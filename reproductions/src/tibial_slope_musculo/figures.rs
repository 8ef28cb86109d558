//! The paper's Figures 4-7 (one curve per slope over the cycle, walking and squat side by side)
//! and a summary of the sweep, as SVG through the studies' figure kit.
//!
//! - `figure4_kinematics_cop.svg`: AP translation and internal rotation of the femoral
//!   component relative to the tibial component, the medial and lateral AP centres of
//!   pressure;
//! - `figure5_contact_forces.svg`: total AP and axial contact force on the tibial component;
//! - `figure6_muscle_ligament_forces.svg`: quadriceps, hamstrings and gastrocnemius, the
//!   patellofemoral contact force, the patellar tendon, the MCL (superficial and deep), the
//!   ITB, the popliteofibular ligament and the LCL;
//! - `figure7_contact_moments.svg`: FE, AA and IE contact moments at the component's origin;
//! - `sweep_summary.svg`: every output of `sweep.csv` against the slope.
//!
//! Only converged frames are drawn, with no line across an unconverged one.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::run::{Batch, Series};
use super::tables::{Computed, OUTPUTS};
use crate::Error;
use crate::study::figure::{
    PanelLayout, SweepPoint, legend_box, line_key, padded_range, panel, slope_colour, svg_figure,
    sweep_summary,
};

/// One unbroken run of converged frames: (% of the window, value).
type Segment = Vec<(f64, f64)>;

/// A panel: its label (quantity and unit) and the series it draws (owned: sums of ligaments).
type Pick = (&'static str, fn(&Series) -> Vec<f64>);

pub(crate) fn draw(b: &Batch, c: &Computed, out: &Path) -> Result<Vec<PathBuf>, Error> {
    let fig4: [Pick; 4] = [
        ("femoral AP translation (mm, + anterior)", |s| {
            s.ap_mm.clone()
        }),
        ("internal rotation (deg, + internal)", |s| s.ie_deg.clone()),
        ("medial CoP AP (mm, + anterior)", |s| {
            s.cop_medial_ap_mm.clone()
        }),
        ("lateral CoP AP (mm, + anterior)", |s| {
            s.cop_lateral_ap_mm.clone()
        }),
    ];
    let fig5: [Pick; 2] = [
        ("AP contact force (N, + anterior on the tibia)", |s| {
            s.force_ap_n.clone()
        }),
        ("axial contact force F_z (N, - compression)", |s| {
            s.force_si_n.clone()
        }),
    ];
    let fig6: [Pick; 9] = [
        ("quadriceps (N)", |s| s.quadriceps_n.clone()),
        ("hamstrings (N)", |s| s.hamstrings_n.clone()),
        ("gastrocnemius (N)", |s| s.gastrocnemius_n.clone()),
        ("patellofemoral contact force (N)", |s| {
            s.patellofemoral_n.clone()
        }),
        ("patellar tendon (N)", |s| s.ligament("PT").to_vec()),
        ("MCL, superficial and deep (N)", |s| {
            let d = s.ligament("dMCL");
            s.ligament("sMCL")
                .iter()
                .zip(d)
                .map(|(a, b)| a + b)
                .collect()
        }),
        ("ITB (N)", |s| s.ligament("ITB").to_vec()),
        ("popliteofibular ligament (N)", |s| {
            s.ligament("PFL").to_vec()
        }),
        ("LCL (N)", |s| s.ligament("LCL").to_vec()),
    ];
    let fig7: [Pick; 3] = [
        ("FE contact moment (N m)", |s| s.moment_fe_nm.clone()),
        ("AA contact moment (N m)", |s| s.moment_aa_nm.clone()),
        ("IE contact moment (N m)", |s| s.moment_ie_nm.clone()),
    ];
    Ok(vec![
        grid(
            b,
            out,
            "figure4_kinematics_cop.svg",
            "Femoral component relative to the tibial component, and AP centres of pressure, per posterior tibial slope",
            &fig4,
        )?,
        grid(
            b,
            out,
            "figure5_contact_forces.svg",
            "Total contact forces on the tibial component per posterior tibial slope",
            &fig5,
        )?,
        grid(
            b,
            out,
            "figure6_muscle_ligament_forces.svg",
            "Muscle, patellofemoral and ligament forces per posterior tibial slope",
            &fig6,
        )?,
        grid(
            b,
            out,
            "figure7_contact_moments.svg",
            "Contact moments on the tibial component (at its origin) per posterior tibial slope",
            &fig7,
        )?,
        summary(c, b, out)?,
    ])
}

/// Converged frames of one series as (% of the window, value), split where a frame did not
/// converge (no line is drawn across an unconverged frame).
fn segments(time: &[f64], s: &Series, values: &[f64]) -> Vec<Segment> {
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0),
    );
    let span = (t1 - t0).max(1e-9);
    let mut out: Vec<Segment> = vec![Vec::new()];
    for (k, v) in values.iter().enumerate() {
        if s.converged.get(k).copied().unwrap_or(false) && v.is_finite() {
            if let Some(last) = out.last_mut() {
                last.push((100.0 * (time[k] - t0) / span, *v));
            }
        } else if out.last().is_some_and(|l| !l.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|l| !l.is_empty());
    out
}

fn grid(b: &Batch, out: &Path, name: &str, title: &str, rows: &[Pick]) -> Result<PathBuf, Error> {
    const LAYOUT: PanelLayout = PanelLayout {
        caption_px: 15,
        margin: 10,
        x_label_area: 35,
        y_label_area: 60,
    };
    let cols = b.activities.len().max(1);
    let size = (700 * cols as u32, 300 * rows.len() as u32 + 40);
    svg_figure(out, name, size, Some(title), |root| {
        let panels = root.split_evenly((rows.len(), cols));
        let n = b.slopes_deg.len();
        for (ri, (label, get)) in rows.iter().enumerate() {
            for (ai, a) in b.activities.iter().enumerate() {
                let area = &panels[ri * cols + ai];
                let curves: Vec<(usize, Vec<Segment>)> = a
                    .per_slope
                    .iter()
                    .enumerate()
                    .filter_map(|(si, r)| {
                        r.as_ref()
                            .ok()
                            .map(|ser| (si, segments(&a.time_s, ser, &get(ser))))
                    })
                    .collect();
                let (lo, hi) = padded_range(
                    curves
                        .iter()
                        .flat_map(|(_, p)| p.iter().flatten().map(|q| q.1)),
                );
                let caption = format!("{}: {label}", a.label);
                let mut chart = panel(area, &caption, LAYOUT, 0f64..100f64, lo..hi)?;
                chart
                    .configure_mesh()
                    .x_desc("simulated window (%)")
                    .y_desc(
                        label
                            .split(" (")
                            .nth(1)
                            .map_or(String::new(), |u| format!("({u}")),
                    )
                    .draw()?;
                for (si, parts) in curves {
                    let col = slope_colour(si, n);
                    for (pi, pts) in parts.into_iter().enumerate() {
                        let line = chart.draw_series(LineSeries::new(pts, col.stroke_width(2)))?;
                        if pi == 0 {
                            line.label(format!("PTS {:+} deg", b.slopes_deg[si]))
                                .legend(line_key(col.stroke_width(2), 18));
                        }
                    }
                }
                if ri == 0 && ai == 0 {
                    legend_box(&mut chart, Some(SeriesLabelPosition::UpperRight), Some(11))?;
                }
            }
        }
        Ok(())
    })
}

fn summary(c: &Computed, b: &Batch, out: &Path) -> Result<PathBuf, Error> {
    let activities: Vec<&str> = b.activities.iter().map(|a| a.label).collect();
    let rows: Vec<SweepPoint<'_>> = c
        .sweep
        .iter()
        .map(|r| SweepPoint {
            activity: r.activity,
            slope_deg: r.slope_deg,
            values: &r.values[..],
        })
        .collect();
    sweep_summary(
        out,
        (1600, 1300),
        (4, 4),
        &OUTPUTS,
        &b.slopes_deg,
        &activities,
        &rows,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_curve_breaks_at_an_unconverged_frame() {
        let s = Series {
            converged: vec![true, true, false, true, true],
            ..Series::default()
        };
        let time = [0.0, 1.0, 2.0, 3.0, 4.0];
        let v = [1.0, 2.0, 3.0, 4.0, f64::NAN];
        let parts = segments(&time, &s, &v);
        assert_eq!(
            parts,
            vec![vec![(0.0, 1.0), (25.0, 2.0)], vec![(75.0, 4.0)]]
        );
    }
}
