//! The `lc-dc-ldcs --quick` run end to end through the binary, on a small hand-made data set:
//! the outputs of issue 9 exist with their headers, and the paper's claims hold in direction
//! where they follow from the scenario definitions (papers.md A, Table 1).
//!
//! The data set: one 1 s "level walking" trial whose true kinematics are the load-control
//! equilibrium of smooth loads on the same coarse implant (so the truth is consistent with the
//! model), and whose measured kinematics add a known error to AP (0.8 mm) and IE (0.8 deg),
//! below the LDCS bounds.

mod common;

use std::path::Path;
use std::process::Command;

use arthro::contact::{ContactModel, FreglyLaw};
use arthro::data::{CanonicalChannel as C, Metadata, Trial};
use arthro::geometry::implant::{Implant, ImplantPreset};
use arthro::scenarios::{
    ContactJointModel, FrameTargets, Scenario, SolverOptions, Wrench, solve_frame,
};
use reproductions::implant::ElementSizes;

const FRAMES: usize = 101;
const FS: f64 = 100.0;

/// Loads of frame `k` (N, N*m): axial 600 -> 1500 -> 600 N, AP shear and IE moment that
/// change sign over the cycle (magnitudes of level walking, papers.md A).
fn loads(k: usize) -> ([f64; 3], [f64; 3], f64) {
    let s = k as f64 / (FRAMES - 1) as f64;
    let axial = 600.0 + 900.0 * (std::f64::consts::PI * s).sin();
    let fe_deg = 5.0 + 30.0 * (std::f64::consts::PI * s).sin().powi(2);
    (
        [0.0, -40.0 * (2.0 * std::f64::consts::PI * s).sin(), -axial],
        [0.0, 1.0, 2.0 * (2.0 * std::f64::consts::PI * s).cos()],
        fe_deg,
    )
}

fn write_dataset(dir: &Path) {
    let mut params = ImplantPreset::UltraCongruent.params();
    params.femur.element_size_mm = ElementSizes::COARSE.femur_mm;
    params.insert.element_size_mm = ElementSizes::COARSE.insert_mm;
    let implant = Implant::build(params).unwrap();
    let model = ContactModel::from_implant(&implant, FreglyLaw::default()).unwrap();
    let mut joint = ContactJointModel::new(&model);
    let options = SolverOptions {
        max_iterations: 200,
        force_tolerance: 1e-2,
        moment_tolerance: 1.0,
        ..SolverOptions::default()
    };
    let mut q = implant.nominal_coordinates();
    let mut truth: Vec<[f64; 12]> = Vec::new();
    for k in 0..FRAMES {
        let (f, m, fe_deg) = loads(k);
        q.fe = fe_deg.to_radians();
        let frame = FrameTargets {
            loads: Wrench::from_newton_and_newton_metres(f, m),
            coordinates: q,
        };
        let sol = solve_frame(&mut joint, &Scenario::lc(&frame), &q, &options)
            .unwrap()
            .require_converged(&options)
            .unwrap();
        q = sol.coordinates;
        let c = joint.contact_at(&q).unwrap();
        let (f, m) = c.wrench.to_newton_and_newton_metres();
        truth.push([
            q.fe.to_degrees(),
            q.aa.to_degrees(),
            q.ie.to_degrees(),
            q.ml,
            q.ap,
            q.si,
            f[0],
            f[1],
            f[2],
            m[0],
            m[1],
            m[2],
        ]);
    }
    let time: Vec<f64> = (0..FRAMES).map(|k| k as f64 / FS).collect();
    let build = |rows: &[[f64; 12]]| {
        let mut t = Trial::new(time.clone()).unwrap();
        for (i, c) in C::ALL.into_iter().enumerate() {
            t = t
                .with_canonical(c, rows.iter().map(|r| r[i]).collect())
                .unwrap();
        }
        t.metadata = Metadata {
            subject: Some("K5R".into()),
            activity: Some("level walking".into()),
            ..Metadata::default()
        };
        t
    };
    // The measurement error: a slow AP and IE bias (0.8 mm, 0.8 deg), inside the 1 mm / 1 deg
    // LDCS bounds, so LDCS can follow it and LC cannot.
    let measured: Vec<[f64; 12]> = truth
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let phase = 2.0 * std::f64::consts::PI * k as f64 / (FRAMES - 1) as f64;
            let mut r = *r;
            r[4] += 0.8 * phase.sin();
            r[2] += 0.8 * phase.cos();
            r
        })
        .collect();
    for (kind, rows) in [("true", &truth), ("measured", &measured)] {
        std::fs::create_dir_all(dir.join(kind)).unwrap();
        build(rows)
            .write_csv_atomic(dir.join(kind).join("K5R_level_walking.csv"))
            .unwrap();
    }
}

fn read_csv(path: &Path) -> (String, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// `table[component] = [LC, DC, LDCS]` from a `component,unit,LC,DC,LDCS` file.
fn rmse_row(rows: &[Vec<String>], component: &str) -> [f64; 3] {
    let r = rows.iter().find(|r| r[0] == component).unwrap();
    [2, 3, 4].map(|i| r[i].parse().unwrap())
}

#[test]
fn quick_run_writes_every_output_and_the_claims_hold_in_direction() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let out = tmp.path().join("out");
    write_dataset(&data);
    let status = Command::new(env!("CARGO_BIN_EXE_reproductions"))
        .args(["lc-dc-ldcs", "--quick", "--no-progress", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&status.stdout),
        String::from_utf8_lossy(&status.stderr)
    );
    let expect = [
        ("table2_rmse.csv", "component,unit,LC,DC,LDCS"),
        ("table2_rmse_vs_truth.csv", "component,unit,LC,DC,LDCS"),
        ("figure2_max_error.csv", "component,scenario,min,max"),
        ("figure3_psd.csv", "scenario,trial,freq_Hz,psd"),
        ("jitter.csv", "scenario,trial,jitter_mm"),
        ("spring_loads.csv", "dof,unit,mean,sd"),
        ("bounds.csv", "dof,fraction_within"),
        ("sensitivity.csv", "error_scale,scenario,component,rmse"),
    ];
    for (file, header) in expect {
        assert_eq!(read_csv(&out.join(file)).0, header, "{file}");
    }
    for svg in [
        "figure2_max_error.svg",
        "figure3_cop.svg",
        "figure3_psd.svg",
        "figure_pressure_maps.svg",
    ] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap();
        assert!(text.starts_with("<svg") && text.contains("<text"), "{svg}");
    }
    // Three maps of the same insert: the polygons (one per insert triangle and map) come in
    // three equal thirds, and each map has contact.
    let maps = std::fs::read_to_string(out.join("figure_pressure_maps.svg")).unwrap();
    let fills: Vec<&str> = maps
        .split("<polygon")
        .skip(1)
        .map(|p| {
            p.split("fill=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
        })
        .collect();
    assert!(
        !fills.is_empty() && fills.len().is_multiple_of(3),
        "{}",
        fills.len()
    );
    for third in fills.chunks(fills.len() / 3) {
        assert!(
            third.iter().any(|f| !f.eq_ignore_ascii_case("#E1E1E1")),
            "a map without contact"
        );
    }
    for scenario in ["LC: ", "DC: ", "LDCS: "] {
        assert!(maps.contains(scenario), "{scenario}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains(
        "| # | claim (paper) | paper | ours | direction | magnitude (test) | by construction |"
    ));
    // The 15 claims of papers.md A ("Results to reproduce").
    common::assert_claims(&out, 15);

    let (_, rows) = read_csv(&out.join("table2_rmse.csv"));
    assert_eq!(rows.len(), 12);
    // Table 1: DC prescribes the measured AP and IE, so it has the smallest kinematic RMSE there.
    for kin in ["ap_mm", "ie_deg"] {
        let r = rmse_row(&rows, kin);
        assert!(r[1] < r[0] && r[1] <= r[2], "{kin}: {r:?}");
    }
    // LC applies the measured AP force and IE moment, so it reproduces them best; LDCS, whose
    // springs take up part of the load, lies between LC and DC.
    for load in ["force_ap_N", "moment_ie_Nm"] {
        let r = rmse_row(&rows, load);
        assert!(r[0] < r[2] && r[2] < r[1], "{load}: {r:?}");
    }
    // The error added (0.8 mm, 0.8 deg) is inside the bounds: LDCS stays inside them.
    let (_, bounds) = read_csv(&out.join("bounds.csv"));
    for r in &bounds {
        assert!(r[1].parse::<f64>().unwrap() > 0.9, "{r:?}");
    }
    // Against the truth (the LC equilibrium of the true loads), LC is closest in AP and IE.
    let (_, truth) = read_csv(&out.join("table2_rmse_vs_truth.csv"));
    for kin in ["ap_mm", "ie_deg"] {
        let r = rmse_row(&truth, kin);
        assert!(r[0] < r[1], "{kin} vs truth: {r:?}");
    }
}

#[test]
fn quick_run_with_friction_converges_and_says_which_mu_it_used() {
    // `--friction 0.04` (the paper's FE value): every simulation still converges (the run would
    // list failures and exit non-zero otherwise), the report names the coefficient, and LC
    // still reproduces the AP force it applies best (friction is part of the contact, which
    // balances the applied loads in LC as without it).
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let out = tmp.path().join("out");
    write_dataset(&data);
    let status = Command::new(env!("CARGO_BIN_EXE_reproductions"))
        .args([
            "lc-dc-ldcs",
            "--quick",
            "--no-progress",
            "--friction",
            "0.04",
            "--data",
        ])
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&status.stdout),
        String::from_utf8_lossy(&status.stderr)
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("regularised Coulomb friction mu = 0.04"),
        "{report}"
    );
    assert!(!report.contains("simulation(s) failed"), "{report}");
    let (_, rows) = read_csv(&out.join("table2_rmse.csv"));
    let r = rmse_row(&rows, "force_ap_N");
    assert!(r[0] < r[2] && r[2] < r[1], "{r:?}");
}

fn reproductions(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_reproductions"))
        .args(args)
        .output()
        .unwrap()
}

/// The report without its timing section (wall and CPU times differ between any two runs).
fn without_timing(report: &str) -> &str {
    report.split("## Timing").next().unwrap()
}

#[test]
fn a_study_run_in_shards_and_merged_equals_the_unsplit_run() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    write_dataset(&data);
    let d = data.to_str().unwrap();
    let dir = |name: &str| tmp.path().join(name).to_str().unwrap().to_string();
    let study = [
        "lc-dc-ldcs",
        "--quick",
        "--no-progress",
        "--friction",
        "0.04",
        "--data",
        d,
    ];
    let ok = |out: std::process::Output| {
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    ok(reproductions(
        &[&study[..], &["--out", &dir("whole")]].concat(),
    ));
    for k in ["1/2", "2/2"] {
        let name = format!("shard{}", &k[..1]);
        let said = ok(reproductions(
            &[&study[..], &["--shard", k, "--out", &dir(&name)]].concat(),
        ));
        assert!(said.contains(&format!("shard {k}:")), "{said}");
    }
    // The merge reads the study's arguments from the shards; their order does not matter.
    ok(reproductions(&[
        "merge",
        "lc-dc-ldcs",
        "--out",
        &dir("merged"),
        &dir("shard2"),
        &dir("shard1"),
    ]));
    let whole = tmp.path().join("whole");
    let mut names: Vec<_> = std::fs::read_dir(&whole)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert!(names.len() > 10, "{names:?}");
    for name in &names {
        let a = std::fs::read(whole.join(name)).unwrap();
        let b = std::fs::read(tmp.path().join("merged").join(name)).unwrap();
        if name == "report.md" {
            let (a, b) = (String::from_utf8(a).unwrap(), String::from_utf8(b).unwrap());
            assert_eq!(without_timing(&a), without_timing(&b));
            assert!(
                a.contains("mu = 0.04") || a.contains("0.04"),
                "the friction was recorded"
            );
        } else {
            assert!(
                a == b,
                "{name} differs between the unsplit and the merged run"
            );
        }
    }
    // An incomplete or doubled set of shards is refused, naming what is wrong.
    let out = reproductions(&["merge", "lc-dc-ldcs", "--out", &dir("bad"), &dir("shard1")]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("shard 2/2 is missing"));
    let out = reproductions(&[
        "merge",
        "lc-dc-ldcs",
        "--out",
        &dir("bad"),
        &dir("shard1"),
        &dir("shard1"),
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("is given twice"));
}
