//! `arthro comak` run as a binary on OpenSim-JAM's walking settings for lenhart2015 (the copy
//! in `crates/musculo/data/lenhart2015/`), over two frames: the five result files with
//! OpenSim-JAM's column names and arthro's header, and exit status 1 when a frame
//! does not converge.

use std::path::PathBuf;
use std::process::Command;

mod common;
use common::sto::sto_columns as columns;

fn arthro() -> Command {
    Command::new(env!("CARGO_BIN_EXE_arthro"))
}

fn settings() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../musculo/data/lenhart2015/walking_comak_settings.xml")
}

#[test]
fn two_walking_frames_write_the_five_tables() {
    let dir = tempfile::tempdir().unwrap();
    let out = arthro()
        .args(["comak", "--no-progress", "--stop", "1.225", "--settings"])
        .arg(settings())
        .arg("--results-dir")
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("2 of 2 frames converged"), "{stderr}");
    let (head, act, _) = columns(&dir.path().join("walking_activation.sto"));
    assert!(head.contains("arthro_version=") && head.contains("model_file="));
    assert!(head.contains("walking_comak_settings.xml"));
    assert!(act.contains(&"/forceset/vasmed_r".to_string()), "{act:?}");
    assert!(act.contains(&"/forceset/knee_flex_r_reserve".to_string()));
    let (_, force, _) = columns(&dir.path().join("walking_force.sto"));
    assert_eq!(force, act);
    let (_, kin, _) = columns(&dir.path().join("walking_kinematics.sto"));
    for c in ["value", "speed", "acc"] {
        assert!(kin.contains(&format!("/jointset/knee_r/knee_tx_r/{c}")));
    }
    let (_, conv, _) = columns(&dir.path().join("walking_convergence.sto"));
    for c in [
        "converged",
        "iterations",
        "kkt_residual",
        "primary_residual_max",
        "secondary_residual_max",
    ] {
        assert!(conv.contains(&c.to_string()), "{conv:?}");
    }
    let (_, cont, _) = columns(&dir.path().join("walking_contact.sto"));
    for c in [
        "tf_force_y_N",
        "tf_medial_force_z_N",
        "tf_lateral_force_y_N",
        "tf_cop_x_m",
        "tf_peak_pressure_MPa",
        "tf_area_mm2",
        "pf_force_x_N",
        "pf_area_mm2",
    ] {
        assert!(cont.contains(&c.to_string()), "{cont:?}");
    }
}

#[test]
fn an_unconverged_frame_exits_with_status_1() {
    let dir = tempfile::tempdir().unwrap();
    let out = arthro()
        .args([
            "comak",
            "--no-progress",
            "--stop",
            "1.215",
            "--max-iterations",
            "1",
            "--settings",
        ])
        .arg(settings())
        .arg("--results-dir")
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("did not converge"), "{stderr}");
    // The results are still written, the frame marked.
    let text = std::fs::read_to_string(dir.path().join("walking_convergence.sto")).unwrap();
    let row = text.lines().last().unwrap();
    assert_eq!(row.split('\t').nth(1), Some("0.0"), "{row}");
}

/// The (x, y) points of every `<polyline>` of an SVG.
fn polylines(svg: &str) -> Vec<Vec<(f64, f64)>> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .map(|n| {
            n.attribute("points")
                .unwrap()
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

/// The columns `names` of a `.sto` table, by name.
fn table(path: &std::path::Path, names: &[&str]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let (_, body) = text.split_once("endheader\n").unwrap();
    let mut lines = body.lines();
    let cols: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split('\t').map(|v| v.parse().unwrap()).collect())
        .collect();
    names
        .iter()
        .map(|n| {
            let c = cols
                .iter()
                .position(|c| c == n)
                .unwrap_or_else(|| panic!("{n}"));
            rows.iter().map(|r| r[c]).collect()
        })
        .collect()
}

/// The pixel heights `y` of a line against the `values` it draws: the least-squares affine map
/// `y = a + b v` (slope b, offset a) and its largest misfit (px).
fn affine_fit(values: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = values.len() as f64;
    let (mv, my) = (values.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = values.iter().zip(y).map(|(v, y)| (v - mv) * (y - my)).sum();
    let sxx: f64 = values.iter().map(|v| (v - mv).powi(2)).sum();
    let b = sxy / sxx;
    let a = my - b * mv;
    let misfit = values
        .iter()
        .zip(y)
        .map(|(v, y)| (a + b * v - y).abs())
        .fold(0.0, f64::max);
    (b, a, misfit)
}

#[test]
fn the_figure_draws_the_group_sums_and_the_contact_forces_in_body_weights() {
    let dir = tempfile::tempdir().unwrap();
    let out = arthro()
        .args(["comak", "--no-progress", "--stop", "1.3", "--settings"])
        .arg(settings())
        .arg("--results-dir")
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        !stderr.contains("figure:"),
        "lenhart2015 has every group: {stderr}"
    );
    let svg = std::fs::read_to_string(dir.path().join("walking_figure.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect();
    for want in [
        "quadriceps",
        "hamstrings",
        "gastrocnemius",
        "tibiofemoral",
        "tibiofemoral medial",
        "tibiofemoral lateral",
        "patellofemoral",
        "muscle force (N)",
        "contact force (BW)",
        "time (s)",
        "right stance",
    ] {
        assert!(texts.iter().any(|t| t == want), "{want} not in {texts:?}");
    }
    // 10 frames (1.21 to 1.30 s, the right heel strikes at 1.263 s in the loads file): 3 group
    // lines and 4 contact lines of 10 points, in the order drawn (the legend keys have 2
    // points).
    let lines: Vec<Vec<(f64, f64)>> = polylines(&svg)
        .into_iter()
        .filter(|l| l.len() > 2)
        .collect();
    assert_eq!(lines.len(), 7, "{lines:?}");
    assert!(lines.iter().all(|l| l.len() == 10));
    let y = |k: usize| lines[k].iter().map(|p| p.1).collect::<Vec<_>>();
    // Each line of a panel draws its value from the tables on one axis: the affine map from
    // value to pixel height, fitted on all of the panel's lines at once, misses no point by a
    // pixel (plotters rounds to whole pixels). Muscle forces: the group sums of the force
    // table's columns, N.
    let cols = |file: &str, names: &[&str]| table(&dir.path().join(file), names);
    let sum = |cols: &[Vec<f64>]| -> Vec<f64> {
        (0..10).map(|i| cols.iter().map(|c| c[i]).sum()).collect()
    };
    let groups: Vec<Vec<f64>> = [
        &["recfem_r", "vasint_r", "vaslat_r", "vasmed_r"][..],
        &["semimem_r", "semiten_r", "bflh_r", "bfsh_r"],
        &["gasmed_r", "gaslat_r"],
    ]
    .iter()
    .map(|g| {
        let names: Vec<String> = g.iter().map(|m| format!("/forceset/{m}")).collect();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        sum(&cols("walking_force.sto", &names))
    })
    .collect();
    // The y axis's tick labels (the first right-aligned texts after the axis's description) give the
    // axis's own slope: the lines' slope matches it, so the values are drawn in the axis's unit.
    let tick_slope = |desc: &str| {
        let nodes: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .collect();
        let at = nodes
            .iter()
            .position(|n| n.text().unwrap_or("").trim() == desc)
            .unwrap();
        let ticks: Vec<(f64, f64)> = nodes[at + 1..]
            .iter()
            .skip_while(|n| n.attribute("text-anchor") != Some("end"))
            .take_while(|n| n.attribute("text-anchor") == Some("end"))
            .map(|n| {
                let v: f64 = n.text().unwrap().trim().parse().unwrap();
                (v, n.attribute("y").unwrap().parse().unwrap())
            })
            .collect();
        assert!(ticks.len() >= 3, "{desc}: {ticks:?}");
        let (v, px): (Vec<f64>, Vec<f64>) = ticks.into_iter().unzip();
        affine_fit(&v, &px).0
    };
    let on_one_axis = |values: &[Vec<f64>], first: usize, desc: &str| {
        let v: Vec<f64> = values.concat();
        let px: Vec<f64> = (first..first + values.len()).flat_map(y).collect();
        let (b, _, misfit) = affine_fit(&v, &px);
        assert!(
            misfit < 1.0 && b < 0.0,
            "slope {b} px per unit, misfit {misfit} px"
        );
        let axis = tick_slope(desc);
        assert!(
            (b / axis - 1.0).abs() < 0.01,
            "{desc}: lines {b}, axis {axis} px per unit"
        );
    };
    on_one_axis(&groups, 0, "muscle force (N)");
    // Contact forces: |force| of the contact table's columns over 62 kg * 9.80665 m/s^2.
    let bw = 62.0 * 9.80665;
    let norm = |pre: &str| -> Vec<f64> {
        let c = cols(
            "walking_contact.sto",
            &[
                &format!("{pre}_x_N"),
                &format!("{pre}_y_N"),
                &format!("{pre}_z_N"),
            ],
        );
        (0..10)
            .map(|i| (c[0][i].powi(2) + c[1][i].powi(2) + c[2][i].powi(2)).sqrt() / bw)
            .collect()
    };
    let contact: Vec<Vec<f64>> = [
        "tf_force",
        "tf_medial_force",
        "tf_lateral_force",
        "pf_force",
    ]
    .iter()
    .map(|p| norm(p))
    .collect();
    assert!(contact[0].iter().any(|&v| v > 0.5), "{:?} BW", contact[0]);
    on_one_axis(&contact, 3, "contact force (BW)");
}
