//! Property-based fuzzing of the joint-model file reader (`JointModelSpec` from TOML): random
//! text and mutated valid files never panic; what parses validates or is refused with an error,
//! and its law builds or is refused.
//!
//! CI runs proptest's default 256 cases per property; the documented long run is
//! `PROPTEST_CASES=100000 cargo test --release -p arthro-scenarios --test fuzz_model_spec`
//! (docs/conventions.md, "Input rules").

use arthro_scenarios::JointModelSpec;
use arthro_test_support::{edits, mutate};
use proptest::prelude::*;

const SEED: &str = "[implant]\nkind = \"stl\"\nfemur = \"femur.stl\"\ninsert = \"insert.stl\"\nunit = \"mm\"\ninsert_thickness_mm = 6.0\n\n[law]\nkind = \"linear\"\nmodulus_MPa = 463.0\npoisson = 0.46\n\n[contact]\nwindow_mm = 3.0\n\n[start]\nsi_mm = 37.2\n\n[[ligament]]\nname = \"MCL\"\nstiffness_N = 2000.0\ntransition_strain = 0.06\nfemoral_point_mm = [-40.0, 0.0, 0.0]\ntibial_point_mm = [-38.0, -5.0, -30.0]\nreference_strain = 0.02\n";

fn parse(text: &str) {
    if let Ok(spec) = JointModelSpec::from_toml_str(text) {
        let _ = spec.validate();
        let _ = spec.law.build();
    }
}

#[test]
fn the_seed_is_a_valid_model_file() {
    let spec = JointModelSpec::from_toml_str(SEED).expect("the seed parses");
    spec.validate().expect("the seed is valid");
    assert_eq!(spec.ligaments.len(), 1);
}

proptest! {
    #[test]
    fn model_file_random_text(text in "\\PC{0,200}") {
        parse(&text);
    }

    #[test]
    fn model_file_mutated(edits in edits(1..8)) {
        let bytes = mutate(SEED.as_bytes().to_vec(), &edits);
        parse(&String::from_utf8_lossy(&bytes));
    }
}
