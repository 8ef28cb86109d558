//! The `fregly-sensitivity --quick` run end to end through the binary (the datasets-synthetic
//! K5R level-walking trial, generated on first use; the cruciate-retaining preset on the coarse
//! mesh): every output of issue 7 exists with its header and rows, and the directions of the
//! paper's tables hold (Fregly et al. 2008, papers.md B):
//!
//! - Table 2: SI and VV change force, peak pressure and area more than AP, ML, IE and FE do;
//! - Table 3 vs Table 2: with SI, VV and ML load-controlled, the same +-0.5 offsets on AP, IE
//!   and FE change the contact force less than with all DOFs prescribed.
//!
//! The second check is on the force only: under load control the force changes by well under
//! 1 %, while peak pressure and area on the quick mesh (1.8 mm insert elements) move by a few
//! percent with where the contact falls on the element grid, which is of the size of the
//! prescribed runs' IE and FE changes (report.md discusses it; the full mesh halves it).

mod common;

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

fn read_csv(path: &Path) -> (String, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default().to_string();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// `case -> [force, pressure, area]` of a `tableN.csv`.
fn table(out: &Path, n: usize) -> HashMap<String, [f64; 3]> {
    let (header, rows) = read_csv(&out.join(format!("table{n}.csv")));
    assert_eq!(header, "case,force_pct,pressure_pct,area_pct", "table{n}");
    rows.iter()
        .map(|r| {
            let v = [1, 2, 3].map(|i| r[i].parse::<f64>().unwrap());
            (r[0].clone(), v)
        })
        .collect()
}

#[test]
fn quick_run_writes_every_output_and_the_papers_directions_hold() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_reproductions"))
        .args(["fregly-sensitivity", "--quick", "--no-progress", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    // Every simulation converges (since the solver fixes of issue 5), so the run exits 0 and
    // lists no failures.
    assert_eq!(run.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(!stderr.contains("failed:"), "{stderr}");
    eprintln!("{stdout}{stderr}");

    let expected_rows = [
        (1, vec!["AP", "SI", "ML", "VV", "IE", "FE"]),
        (2, vec!["AP", "SI", "ML", "VV", "IE", "FE"]),
        (3, vec!["AP", "IE", "FE"]),
        (4, vec!["50-50", "70-30"]),
    ];
    let mut tables = HashMap::new();
    for (n, cases) in expected_rows {
        let t = table(&out, n);
        let mut got: Vec<&str> = t.keys().map(String::as_str).collect();
        got.sort_unstable();
        let mut want = cases.clone();
        want.sort_unstable();
        assert_eq!(got, want, "table{n}");
        tables.insert(n, t);
    }
    let (header, rows) = read_csv(&out.join("liftoff.csv"));
    assert_eq!(header, "analysis,case,offset,side,liftoff_frames");
    // 12 + 12 + 6 + 2 simulations, two sides each.
    assert_eq!(rows.len(), 64);
    for n in 2..=5 {
        let text = std::fs::read_to_string(out.join(format!("figure{n}.svg"))).unwrap();
        assert!(
            text.starts_with("<svg") && text.contains("<text"),
            "figure{n}"
        );
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("| claim (paper) | paper | ours | direction | magnitude (test) |"));
    // papers.md B: SI and VV dominate in Tables 1 and 2 (x3 quantities each), lift-off in
    // analysis 2, the 3 % bound of analysis 3, its three DOFs against Table 2, no lift-off in
    // analysis 3, analysis 4 against analysis 3.
    common::assert_claims(&out, 6 + 1 + 1 + 3 + 1 + 1);
    // The paper's Table 2 SI force change beside ours.
    assert!(report.contains("1156.6"));

    // Table 2 (papers.md B): SI and VV dominate every quantity.
    let t2 = &tables[&2];
    for (q, quantity) in ["force", "pressure", "area"].into_iter().enumerate() {
        let others = ["AP", "ML", "IE", "FE"].map(|c| t2[c][q]);
        let largest_other = others.into_iter().fold(f64::NEG_INFINITY, f64::max);
        for dominant in ["SI", "VV"] {
            assert!(
                t2[dominant][q] > largest_other,
                "table 2 {quantity}: {dominant} {} vs {largest_other}",
                t2[dominant][q]
            );
        }
    }
    // Table 3 vs Table 2 (papers.md B): load control of SI, VV, ML shrinks the force change of
    // the same AP, IE, FE offsets.
    let t3 = &tables[&3];
    for c in ["AP", "IE", "FE"] {
        assert!(
            t3[c][0] < t2[c][0],
            "{c}: load control {} vs prescribed {}",
            t3[c][0],
            t2[c][0]
        );
    }
}
