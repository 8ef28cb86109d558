//! The cap of [`capped_config`] holds whatever `PROPTEST_CASES` says: this test runs the
//! ignored `capped_run_in_a_child` in a child process of this test binary with the variable
//! set, and reads how many cases it ran.

use std::process::Command;

use arthro_test_support::{capped_config, run_property};
use proptest::test_runner::{Config, contextualize_config};

const CAP: u32 = 256;

#[test]
#[ignore = "run by the_cap_holds_whatever_proptest_cases_says, in a child with PROPTEST_CASES set"]
fn capped_run_in_a_child() {
    let config = capped_config(10, CAP);
    // What a `proptest!` block would have run with this configuration: it reads the
    // environment over it (the cause of the uncapped long run).
    let by_macro = contextualize_config(config.clone()).cases;
    let ran = run_property(config, file!(), "capped_run_in_a_child", 0u8..4, |_| Ok(()));
    println!(
        "default {} ran {ran} macro {by_macro}",
        Config::default().cases
    );
}

fn child(cases: &str) -> (u32, u32, u32) {
    let out = Command::new(std::env::current_exe().expect("the test binary"))
        .args([
            "--exact",
            "capped_run_in_a_child",
            "--ignored",
            "--nocapture",
        ])
        .env("PROPTEST_CASES", cases)
        .output()
        .expect("the test binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("default "))
        .unwrap_or_else(|| panic!("no count in {stdout}"));
    let n: Vec<u32> = line.split(' ').filter_map(|w| w.parse().ok()).collect();
    (n[0], n[1], n[2])
}

#[test]
fn the_cap_holds_whatever_proptest_cases_says() {
    // The long run: a tenth of 100000 is 10000, capped at 256; the proptest! macro would run
    // all 100000.
    assert_eq!(child("100000"), (100_000, CAP, 100_000));
    // CI's default: a tenth of 256.
    assert_eq!(child("256"), (256, 25, 256));
    // A tenth of 5 rounds to none: at least one case runs.
    assert_eq!(child("5"), (5, 1, 5));
}
