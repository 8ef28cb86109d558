//! Property-based fuzzing of the readers: canonical trial CSV, generic numeric CSV and OpenSim
//! storage (`.sto`/`.mot`). Random bytes, mutated valid files and line soup never panic and
//! end in a value or an error within the case.
//!
//! CI runs proptest's default 256 cases per property; the documented long run is
//! `PROPTEST_CASES=100000 cargo test --release -p arthro-data --test fuzz_parsers`
//! (docs/conventions.md, "Input rules").

use arthro_data::opensim::parse_storage;
use arthro_data::{NumericTable, ReadOptions, Trial};
use arthro_test_support::{edits, line_soup, mutate};
use proptest::prelude::*;

const TRIAL: &str = "# subject = s1\n# side = left\ntime_s,fe_deg,aa_deg,ie_deg,ml_mm,ap_mm,si_mm,force_ml_N,force_ap_N,force_si_N,moment_fe_Nm,moment_aa_Nm,moment_ie_Nm\n0,1,0,0,0,0,37,0,0,-1000,0,0,0\n0.01,2,0,0,0,0,37,0,0,-1000,0,0,0\n0.02,3,0,0,0,0,37,0,0,-1000,0,0,0\n";

const STO: &str = "Coordinates\nversion=1\nnRows=3\nnColumns=3\ninDegrees=yes\nendheader\ntime\tknee_angle_r\tpelvis_tx\n0\t1\t0.5\n0.01\t2\t0.5\n0.02\t3\t0.5\n";

const STO4: &str = "inDegrees=no\nDataType=double\nversion=3\nOpenSimVersion=4.5\nendheader\ntime\tknee_angle_r\n0\t0.1\n0.01\t0.2\n";

fn parse_all(bytes: &[u8]) {
    for options in [ReadOptions::default(), ReadOptions::allowing_nan()] {
        if let Ok(t) = Trial::parse_csv(bytes, "fuzz.csv", options) {
            assert!(t.time_s().iter().all(|x| x.is_finite()));
        }
        let _ = NumericTable::read_csv_from(bytes, "fuzz.csv", options);
        if let Ok(text) = std::str::from_utf8(bytes) {
            let _ = parse_storage(text, "fuzz.sto", options);
        }
    }
}

const LINES: [&str; 12] = [
    "endheader",
    "nRows=2",
    "nColumns=2",
    "inDegrees=yes",
    "time\tknee_angle_r",
    "time_s,fe_deg",
    "0\t1",
    "0,1",
    "nan,inf",
    "# side = right",
    "1e400\t-0",
    "",
];

proptest! {
    #[test]
    fn random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        parse_all(&bytes);
    }

    #[test]
    fn mutated_files(which in 0usize..3, edits in edits(1..8)) {
        let seed = [TRIAL, STO, STO4][which];
        parse_all(&mutate(seed.as_bytes().to_vec(), &edits));
    }

    #[test]
    fn lines_in_any_order(text in line_soup(&LINES, 0..30)) {
        parse_all(text.as_bytes());
    }
}
