//! Property-based fuzzing of the scenario-file reader (`ScenarioSpec` from TOML): random text,
//! mutated valid files and key soup never panic; what parses builds a frame's scenario or an
//! error.
//!
//! CI runs proptest's default 256 cases per property; the documented long run is
//! `PROPTEST_CASES=100000 cargo test --release -p arthro-scenarios --test fuzz_spec`
//! (docs/conventions.md, "Input rules").

use arthro_scenarios::ScenarioSpec;
use arthro_test_support::{edits, mutate};
use proptest::prelude::*;

const SEED: &str = "fe = { control = \"displacement\" }\naa = { control = \"load\" }\nie = { control = \"tracked\", stiffness = 10.0, bound = 1.0 }\nml = { control = \"free\" }\nap = { control = \"tracked\", stiffness = 280.0, bound = 1.0, exponent = 7 }\nsi = { control = \"fixed\" }\n";

fn parse(text: &str) {
    if let Ok(spec) = toml::from_str::<ScenarioSpec>(text) {
        // Every accepted tracked spring is a valid spring.
        for kind in spec.kinds() {
            if let arthro_scenarios::ControlKind::Tracked {
                stiffness,
                bound,
                exponent,
            } = kind
            {
                assert!(stiffness.is_finite() && bound > 0.0 && (0.0..=20.0).contains(&exponent));
            }
        }
    }
}

const DOFS: [&str; 7] = ["fe", "aa", "ie", "ml", "ap", "si", "xx"];
const CONTROLS: [&str; 6] = ["displacement", "load", "tracked", "free", "fixed", "bogus"];
const VALUES: [&str; 7] = ["1", "-1", "0", "nan", "inf", "1e308", "1000"];

proptest! {
    #[test]
    fn random_text(text in "\\PC{0,200}") {
        parse(&text);
    }

    #[test]
    fn mutated_file(edits in edits(1..8)) {
        let bytes = mutate(SEED.as_bytes().to_vec(), &edits);
        parse(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn key_soup(rows in proptest::collection::vec((0usize..7, 0usize..6, proptest::collection::vec((0usize..4, 0usize..7), 0..4)), 0..8)) {
        let keys = ["stiffness", "bound", "exponent", "other"];
        let text: String = rows
            .iter()
            .map(|(d, c, kv)| {
                let extra: String = kv.iter().map(|&(k, v)| format!(", {} = {}", keys[k], VALUES[v])).collect();
                format!("{} = {{ control = \"{}\"{extra} }}\n", DOFS[*d], CONTROLS[*c])
            })
            .collect();
        parse(&text);
    }
}
