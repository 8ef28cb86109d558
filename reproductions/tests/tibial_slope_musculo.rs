//! `tibial-slope --quick` on the TKA musculoskeletal model end to end through the binary: three
//! slopes (-5, 7, 19 deg), the first ten COMAK frames of walking and of the squat. The outputs
//! exist with the columns, the findings are all in `claims.csv` and the report, the
//! loads point as they must (the femur presses on the inlay, the quadriceps pull, the patella
//! is in contact), and every one of the 60 frames converges (so the run exits with status 0 and
//! the report says so).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn musculo_data() -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../crates/musculo/data");
    if d.join("lenhart2015/lenhart2015.osim").exists() && d.join("cams-innex").is_dir() {
        return Some(d);
    }
    assert!(
        !std::env::var("CI").is_ok_and(|v| v == "true"),
        "arthro-musculo's data/ is missing (CI=true: fails)"
    );
    None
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

fn column(header: &str, name: &str) -> usize {
    header
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {header}"))
}

#[test]
fn quick_musculoskeletal_sweep_writes_every_output_and_converges_in_every_frame() {
    let Some(data) = musculo_data() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_reproductions"))
        .args(["tibial-slope", "--quick", "--no-progress", "--musculo-data"])
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stdout.contains("6 simulations"), "{stdout}\n{stderr}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();

    // Convergence: per simulation, ten frames; unconverged ones listed, never hidden.
    let (header, conv) = read_csv(&out.join("convergence.csv"));
    assert!(
        header.starts_with("activity,slope_deg,frames,converged"),
        "{header}"
    );
    assert_eq!(conv.len(), 6, "2 activities x 3 slopes");
    let unconverged: usize = conv
        .iter()
        .map(|r| r[2].parse::<usize>().unwrap() - r[3].parse::<usize>().unwrap())
        .sum();
    assert!(conv.iter().all(|r| r[2] == "10"), "{conv:?}");
    // A regression check, not a reference: with COMAK's frame restoration, reduced-cost line
    // search and optimality at a contact kink (arthro-musculo's `comak/frame.rs`, `kink.rs`)
    // and the TKA model's 0.7 mm button, all 60 of these frames converge (the earlier 1.21 s
    // stall at 19 deg was such a kink). A run with unconverged frames exits non-zero and lists
    // each simulation's on stderr and in the report (`Failure`'s `Display`).
    assert_eq!(
        unconverged, 0,
        "{unconverged} of 60 quick frames did not converge: {conv:?}\n{stderr}"
    );
    assert!(run.status.success(), "{stdout}\n{stderr}");
    assert!(report.contains("Every frame of every simulation converged."));
    assert!(!report.contains("did not converge"), "{report}");

    let (header, sweep) = read_csv(&out.join("sweep.csv"));
    assert_eq!(
        header,
        "activity,slope_deg,ap_mean_mm,ap_peak_posterior_mm,cop_medial_ap_mean_mm,\
         cop_lateral_ap_mean_mm,force_ap_peak_N,force_si_peak_N,moment_fe_peak_Nm,\
         moment_aa_peak_Nm,moment_ie_peak_Nm,ie_peak_deg,quadriceps_peak_N,\
         patellofemoral_force_peak_N,patellar_tendon_peak_N,mcl_peak_N,pfl_peak_N,lcl_peak_N"
    );
    assert_eq!(sweep.len(), 6, "2 activities x 3 slopes");
    for r in &sweep {
        let v = |name: &str| -> f64 { r[column(&header, name)].parse().unwrap() };
        assert!(
            v("force_si_peak_N") < -100.0,
            "compression on the inlay: {r:?}"
        );
        assert!(v("quadriceps_peak_N") > 0.0, "{r:?}");
        assert!(v("patellofemoral_force_peak_N") > 0.0, "{r:?}");
        assert!(v("patellar_tendon_peak_N") > 0.0, "{r:?}");
    }
    let (header, forces) = read_csv(&out.join("forces.csv"));
    assert!(header.contains("hamstrings_peak_N") && header.contains("itb_peak_N"));
    assert_eq!(forces.len(), 6);
    let (header, rs) = read_csv(&out.join("spearman.csv"));
    assert_eq!(header, "activity,output,r_s");
    assert_eq!(
        rs.len(),
        2 * (16 + 11),
        "2 activities x the outputs of both tables"
    );

    for svg in [
        "figure4_kinematics_cop.svg",
        "figure5_contact_forces.svg",
        "figure6_muscle_ligament_forces.svg",
        "figure7_contact_moments.svg",
        "sweep_summary.svg",
    ] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap();
        assert!(text.starts_with("<svg") && text.contains("PTS"), "{svg}");
    }
    for s in ["-5", "+7", "+19"] {
        let m = out.join(format!("models/lenhart2015_tka_slope_{s}deg.osim"));
        assert!(m.is_file(), "{}", m.display());
    }
    assert!(out.join("squat/squat_ik.mot").is_file());

    // The eleven findings of Guo et al. 2024 and the rest of its Figure 6, each with a verdict.
    common::assert_claims(&out, 12);
    assert!(report.contains(
        "| # | finding (Guo et al. 2024) | paper | ours | direction | magnitude (test) | by construction |"
    ));
    assert!(report.contains("## Timing") && report.contains("--model contact-only"));
}
