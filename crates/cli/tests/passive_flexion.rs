//! `arthro passive-flexion` run as a binary on lenhart2015 (the copy in
//! `crates/musculo/data/lenhart2015/`) over a short sweep: the result files with OpenSim-JAM's
//! column names, the recalibration table, exit status 1 when an angle does not converge, and a
//! clear error for a coordinate the model lacks.

use std::path::PathBuf;
use std::process::Command;

mod common;
use common::sto::sto_columns as columns;

fn arthro() -> Command {
    Command::new(env!("CARGO_BIN_EXE_arthro"))
}

fn model() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../musculo/data/lenhart2015/lenhart2015.osim")
}

#[test]
fn short_sweep_with_recalibration_writes_the_tables() {
    let dir = tempfile::tempdir().unwrap();
    let out = arthro()
        .args(["passive-flexion", "--no-progress", "--stop-deg", "10"])
        .args(["--step-deg", "5", "--recalibrate-strain", "0.02", "--model"])
        .arg(model())
        .arg("--results-dir")
        .arg(dir.path())
        .arg("--write-osim")
        .arg(dir.path().join("recalibrated.osim"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("3 of 3 angles converged"), "{stderr}");
    assert!(stderr.contains("(76 slack lengths set)"), "{stderr}");
    // The written model differs from the source in the 76 bundles' slack_length lines only.
    let source = std::fs::read_to_string(model()).unwrap();
    let written = std::fs::read_to_string(dir.path().join("recalibrated.osim")).unwrap();
    let (a, b): (Vec<_>, Vec<_>) = (source.lines().collect(), written.lines().collect());
    assert_eq!(a.len(), b.len());
    let changed: Vec<_> = a.iter().zip(&b).filter(|(x, y)| x != y).collect();
    assert_eq!(changed.len(), 76);
    assert!(changed.iter().all(|(x, y)| {
        x.trim_start().starts_with("<slack_length>") && y.trim_start().starts_with("<slack_length>")
    }));
    assert!(
        stderr.contains("MCLd1") && stderr.contains("strain before"),
        "{stderr}"
    );
    let file = |w: &str| dir.path().join(format!("passive_flexion_{w}"));
    let (head, kin, rows) = columns(&file("kinematics.sto"));
    assert!(head.contains("arthro_version=") && head.contains("lenhart2015.osim"));
    assert_eq!(rows, 3);
    for c in ["knee_r/knee_flex_r", "knee_r/knee_tx_r", "pf_r/pf_flex_r"] {
        assert!(kin.contains(&format!("/jointset/{c}/value")), "{kin:?}");
    }
    let (_, lig, _) = columns(&file("ligaments.sto"));
    for c in ["length", "strain", "total_force"] {
        assert!(lig.contains(&format!("/forceset/MCLs1/{c}")), "{lig:?}");
    }
    let (_, cont, _) = columns(&file("contact.sto"));
    for c in ["tf_force_y_N", "tf_cop_x_m", "tf_area_mm2", "pf_force_x_N"] {
        assert!(cont.contains(&c.to_string()), "{cont:?}");
    }
    let (_, conv, _) = columns(&file("convergence.sto"));
    for c in ["converged", "iterations", "secondary_residual_max"] {
        assert!(conv.contains(&c.to_string()), "{conv:?}");
    }
    let strains = std::fs::read_to_string(file("strains.csv")).unwrap();
    assert!(strains.starts_with("knee_flex_r_deg,MCLd1,"));
    assert_eq!(strains.lines().count(), 4);
    let recal = std::fs::read_to_string(file("recalibration.csv")).unwrap();
    assert!(recal.starts_with("ligament,recalibrated,slack_length_before_m"));
    assert_eq!(recal.lines().count(), 77);
}

#[test]
fn an_unconverged_angle_exits_with_status_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = arthro()
        .args(["passive-flexion", "--no-progress", "--stop-deg", "0"])
        .args(["--max-iterations", "1", "--model"])
        .arg(model())
        .arg("--results-dir")
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("did not converge (0.0 deg)"), "{stderr}");
    assert!(dir.path().join("passive_flexion_convergence.sto").exists());
}

#[test]
fn an_unknown_coordinate_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = arthro()
        .args([
            "passive-flexion",
            "--no-progress",
            "--coordinate",
            "hip_flx=30",
        ])
        .arg("--model")
        .arg(model())
        .arg("--results-dir")
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("`hip_flx` is not a coordinate"), "{stderr}");
}
