//! `arthro comak` run as a binary on OpenSim-JAM's walking settings for lenhart2015 (the copy
//! in `crates/musculo/data/lenhart2015/`), over two frames: the five result files with
//! OpenSim-JAM's and issue 20's column names and arthro's header, and exit status 1 when a frame
//! does not converge.

use std::path::PathBuf;
use std::process::Command;

fn arthro() -> Command {
    Command::new(env!("CARGO_BIN_EXE_arthro"))
}

fn settings() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../musculo/data/lenhart2015/walking_comak_settings.xml")
}

fn columns(path: &std::path::Path) -> (String, Vec<String>) {
    let text = std::fs::read_to_string(path).unwrap();
    let (head, body) = text.split_once("endheader\n").unwrap();
    let cols = body
        .lines()
        .next()
        .unwrap()
        .split('\t')
        .map(String::from)
        .collect();
    (head.to_string(), cols)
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
    let (head, act) = columns(&dir.path().join("walking_activation.sto"));
    assert!(head.contains("arthro_version=") && head.contains("model_file="));
    assert!(head.contains("walking_comak_settings.xml"));
    assert!(act.contains(&"/forceset/vasmed_r".to_string()), "{act:?}");
    assert!(act.contains(&"/forceset/knee_flex_r_reserve".to_string()));
    let (_, force) = columns(&dir.path().join("walking_force.sto"));
    assert_eq!(force, act);
    let (_, kin) = columns(&dir.path().join("walking_kinematics.sto"));
    for c in ["value", "speed", "acc"] {
        assert!(kin.contains(&format!("/jointset/knee_r/knee_tx_r/{c}")));
    }
    let (_, conv) = columns(&dir.path().join("walking_convergence.sto"));
    for c in [
        "converged",
        "iterations",
        "kkt_residual",
        "primary_residual_max",
        "secondary_residual_max",
    ] {
        assert!(conv.contains(&c.to_string()), "{conv:?}");
    }
    let (_, cont) = columns(&dir.path().join("walking_contact.sto"));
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
