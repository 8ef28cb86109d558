//! Whether this crate was compiled optimised, and the notice a study prints when it was not.
//!
//! The workspace's dev profile optimises the dependencies and the hot crates, so
//! `cargo run -p reproductions -- lc-dc-ldcs` runs within a small factor of `--release`
//! (`docs/performance.md`). A build whose profile turns optimisation off anyway (for example
//! `CARGO_PROFILE_DEV_OPT_LEVEL=0`, or a workspace of the user's own that depends on these
//! crates) runs the studies some fifty times slower; the binary then says so once at start.
//!
//! The level comes from the `OPT_LEVEL` that cargo gives the build script for the profile being
//! built (`build.rs`), not from `debug_assertions`, which the dev profile keeps on.

/// The optimisation level cargo compiled this crate at: `"0"`, `"1"`, `"2"`, `"3"`, `"s"` or
/// `"z"` (cargo's `OPT_LEVEL`), or `"unknown"` if the build script did not see one.
pub const OPT_LEVEL: &str = env!("REPRODUCTIONS_OPT_LEVEL");

/// The notice for a binary compiled at `opt_level` and run with the command-line `args`
/// (without the program name): `None` when optimised, else one line that says the run will be
/// slow and gives the faster command.
///
/// ```
/// use reproductions::optimisation::unoptimised_notice;
///
/// assert!(unoptimised_notice("3", &["lc-dc-ldcs".to_string()]).is_none());
/// let notice = unoptimised_notice("0", &["lc-dc-ldcs".to_string()]).unwrap();
/// assert!(notice.contains("cargo run --release -p reproductions -- lc-dc-ldcs"));
/// ```
pub fn unoptimised_notice(opt_level: &str, args: &[String]) -> Option<String> {
    if opt_level != "0" {
        return None;
    }
    let mut command = String::from("cargo run --release -p reproductions --");
    for a in args {
        command.push(' ');
        command.push_str(a);
    }
    Some(format!(
        "reproductions: this binary was compiled without optimisation (opt-level 0, a profile \
         that overrides the workspace's dev profile); the studies will run some 50 times slower \
         than optimised. Faster: {command}"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_opt_level_zero_gives_a_notice() {
        let args = vec!["tibial-slope".to_string(), "--quick".to_string()];
        for level in ["1", "2", "3", "s", "z", "unknown"] {
            assert_eq!(unoptimised_notice(level, &args), None, "level {level}");
        }
        let notice = unoptimised_notice("0", &args).expect("a notice at opt-level 0");
        assert!(notice.ends_with("cargo run --release -p reproductions -- tibial-slope --quick"));
    }

    #[test]
    fn the_test_build_sees_its_own_level() {
        // The build script ran: the level is one of cargo's values, never the fallback.
        assert!(
            ["0", "1", "2", "3", "s", "z"].contains(&OPT_LEVEL),
            "{OPT_LEVEL}"
        );
    }
}
