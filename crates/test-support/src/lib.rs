//! # arthro-test-support
//!
//! What the workspace's fuzz tests share, in one place: byte-level mutation of a valid file
//! ([`mutate`], with the [`edits`] strategy), text made of a reader's own vocabulary
//! ([`line_soup`], [`token_soup`]), and a property run whose number of cases is capped
//! whatever `PROPTEST_CASES` says ([`capped_config`], [`run_property`]). A dev-dependency
//! only (`publish = false`): no library crate uses it in its normal build.
//!
//! ```
//! use arthro_test_support::{capped_config, edits, mutate, run_property};
//!
//! let seed = b"time_s,a\n0,1\n".to_vec();
//! let cases = run_property(
//!     capped_config(10, 16),
//!     file!(),
//!     "doc_example",
//!     edits(1..8),
//!     |e| {
//!         let bytes = mutate(seed.clone(), &e);
//!         assert!(bytes.len() <= seed.len() + e.len());
//!         Ok(())
//!     },
//! );
//! assert!((1..=16).contains(&cases));
//! ```
#![forbid(unsafe_code)]

use std::cell::Cell;
use std::ops::Range;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

/// One byte edit: `(kind, position, byte)`. `kind % 4` picks overwrite, insert, delete or
/// truncate; `position` is taken modulo the length plus one.
pub type Edit = (u8, usize, u8);

/// Applies `edits` to `bytes` in order: overwrite the byte at the position, insert `byte`
/// there, delete the byte there, or truncate there (overwrite and delete past the end do
/// nothing).
pub fn mutate(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for &(kind, pos, b) in edits {
        let n = bytes.len();
        let at = if n == 0 { 0 } else { pos % (n + 1) };
        match kind % 4 {
            0 if at < n => bytes[at] = b,
            1 => bytes.insert(at, b),
            2 if at < n => {
                bytes.remove(at);
            }
            3 => bytes.truncate(at),
            _ => {}
        }
    }
    bytes
}

/// Between `count.start` and `count.end - 1` random [`Edit`]s for [`mutate`].
pub fn edits(count: Range<usize>) -> impl Strategy<Value = Vec<Edit>> {
    proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), count)
}

/// Text of `count` lines drawn from `lines` (repeats allowed), each ending in a newline: a
/// reader's own header lines, keywords and rows in an order no valid file has.
pub fn line_soup(
    lines: &'static [&'static str],
    count: Range<usize>,
) -> impl Strategy<Value = String> {
    proptest::collection::vec(proptest::sample::select(lines), count)
        .prop_map(|v| v.iter().map(|l| format!("{l}\n")).collect())
}

/// Text of `count` tokens drawn from `words`, each followed by a newline or a space.
pub fn token_soup(
    words: &'static [&'static str],
    count: Range<usize>,
) -> impl Strategy<Value = String> {
    proptest::collection::vec((proptest::sample::select(words), any::<bool>()), count).prop_map(
        |v| {
            v.iter()
                .map(|(w, nl)| format!("{w}{}", if *nl { "\n" } else { " " }))
                .collect()
        },
    )
}

/// proptest's configuration for an expensive property: the default (which has read
/// `PROPTEST_CASES` and proptest's other environment variables) with a `divisor`-th of its
/// cases, at least 1 and at most `cap`.
///
/// Run it with [`run_property`], not in a `proptest!` block: the macro reads the environment
/// again over the configuration it is given, so `PROPTEST_CASES` would replace the cap.
pub fn capped_config(divisor: u32, cap: u32) -> Config {
    let config = Config::default();
    Config {
        cases: (config.cases / divisor.max(1)).clamp(1, cap.max(1)),
        ..config
    }
}

/// Runs the property `test` on values of `strategy` with `config` as given (the environment
/// is not read again, unlike in a `proptest!` block), and returns how many cases it ran.
/// `source_file` (`file!()`) and `test_name` place failure persistence and name the test as
/// the macro does.
///
/// # Panics
/// When the property fails (after shrinking), with proptest's message: this is a test.
pub fn run_property<S: Strategy>(
    mut config: Config,
    source_file: &'static str,
    test_name: &'static str,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) -> u32 {
    config.source_file = Some(source_file);
    config.test_name = Some(test_name);
    let runs = Cell::new(0u32);
    let mut runner = TestRunner::new(config);
    let result = runner.run(&strategy, |v| {
        runs.set(runs.get() + 1);
        test(v)
    });
    if let Err(e) = result {
        panic!("{test_name}: {e}\n{runner}");
    }
    runs.get()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::strategy::ValueTree;

    #[test]
    fn each_edit_kind_does_what_it_says() {
        let seed = b"abc".to_vec();
        assert_eq!(mutate(seed.clone(), &[(0, 1, b'X')]), b"aXc");
        assert_eq!(mutate(seed.clone(), &[(1, 3, b'X')]), b"abcX");
        assert_eq!(mutate(seed.clone(), &[(2, 0, 0)]), b"bc");
        assert_eq!(mutate(seed.clone(), &[(3, 2, 0)]), b"ab");
        // Positions wrap at the length plus one; overwrite and delete at the end do nothing.
        assert_eq!(mutate(seed.clone(), &[(0, 7, b'X')]), b"abc");
        assert_eq!(mutate(seed.clone(), &[(2, 3, 0)]), b"abc");
        assert_eq!(mutate(Vec::new(), &[(1, 5, b'X')]), b"X");
    }

    #[test]
    fn soups_use_only_the_vocabulary() {
        let mut runner = TestRunner::deterministic();
        for _ in 0..50 {
            let t = line_soup(&["a", "b"], 0..5)
                .new_tree(&mut runner)
                .unwrap()
                .current();
            assert!(t.lines().all(|l| l == "a" || l == "b"), "{t:?}");
            assert!(t.is_empty() || t.ends_with('\n'));
            let w = token_soup(&["x", "yz"], 1..6)
                .new_tree(&mut runner)
                .unwrap()
                .current();
            assert!(
                w.split([' ', '\n'])
                    .all(|x| x.is_empty() || x == "x" || x == "yz"),
                "{w:?}"
            );
        }
    }

    #[test]
    fn a_capped_config_keeps_between_one_and_cap_cases() {
        for (divisor, cap) in [(10, 256), (1, 3), (1000, 256), (0, 0)] {
            let c = capped_config(divisor, cap);
            assert!(
                c.cases >= 1 && c.cases <= cap.max(1),
                "{divisor} {cap}: {}",
                c.cases
            );
        }
    }
}
