//! The claims of a paper judged against our numbers: the verdict ([`Judged`]), the magnitude
//! rules ([`within_factor`], [`correlation_holds`]), the claim ([`Claim`]), its `claims.csv`
//! row and the counts the reports print ([`ClaimCounts`]), and the claims table of a report
//! ([`ClaimsTable`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::write_file;
use crate::Error;

/// A claim judged in direction or in magnitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Judged {
    /// Our number passes the test (for magnitude: its `threshold`).
    Holds,
    /// Our number fails the claim's test.
    DoesNotHold,
    /// Nothing to test: the paper gives no number (magnitude), or our model has no output to
    /// compare with (direction).
    NotTestable,
}

impl From<bool> for Judged {
    fn from(holds: bool) -> Self {
        Self::from_test(Some(holds))
    }
}

impl Judged {
    /// `holds` / `does not hold` for a test that was run, `not testable` for none.
    pub fn from_test(test: Option<bool>) -> Self {
        match test {
            Some(true) => Self::Holds,
            Some(false) => Self::DoesNotHold,
            None => Self::NotTestable,
        }
    }

    /// The word written in `claims.csv` and the reports.
    pub fn word(self) -> &'static str {
        match self {
            Self::Holds => "holds",
            Self::DoesNotHold => "does not hold",
            Self::NotTestable => "not testable",
        }
    }
}

/// The magnitude rule for a ratio or an absolute value: `ours` within a factor `factor` of
/// `paper` (same sign, `paper / factor <= ours <= paper * factor` in magnitude). Not finite
/// or of opposite sign: fails. The studies use a factor of 2.
pub fn within_factor(ours: f64, paper: f64, factor: f64) -> bool {
    if !(ours.is_finite() && paper.is_finite()) || ours * paper <= 0.0 {
        return false;
    }
    let q = ours / paper;
    q >= 1.0 / factor && q <= factor
}

/// The magnitude rule for a Spearman correlation: `r_s` has the sign of `paper_sign` and
/// `|r_s| >= min` (0.8; 0.9 where the paper quotes 0.90-1.00). An undefined `r_s` fails.
pub fn correlation_holds(r_s: f64, paper_sign: f64, min: f64) -> bool {
    r_s.is_finite() && r_s * paper_sign.signum() >= min
}

/// One claim of a paper judged against our numbers: a row of `claims.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The claim, as the paper makes it (our short wording).
    pub claim: String,
    /// The paper's number or statement.
    pub paper: String,
    /// Our number (units in the text).
    pub ours: String,
    /// Whether the claim holds in direction (which is larger, the sign of a trend).
    pub direction: Judged,
    /// Whether it holds in magnitude against `threshold`.
    pub magnitude: Judged,
    /// The magnitude test, in words (`within x2 of 0.25`, `r_s <= -0.8`, ...), or why there
    /// is none.
    pub threshold: String,
    /// Whether the claim holds by construction of the scenario (LC reproduces the loads it
    /// applies, DC the kinematics it prescribes, LDCS lies between them): not evidence.
    pub by_construction: bool,
}

/// The header of `claims.csv`.
pub const CLAIMS_HEADER: &str = "claim,paper,ours,direction,magnitude,threshold,by_construction";

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `claims` as CSV (RFC 4180 quoting), header [`CLAIMS_HEADER`], one row per claim.
pub fn claims_csv(claims: &[Claim]) -> String {
    let mut o = String::from(CLAIMS_HEADER);
    o.push('\n');
    for c in claims {
        let row = [
            c.claim.as_str(),
            c.paper.as_str(),
            c.ours.as_str(),
            c.direction.word(),
            c.magnitude.word(),
            c.threshold.as_str(),
            if c.by_construction { "yes" } else { "no" },
        ];
        let row: Vec<String> = row.iter().map(|f| csv_field(f)).collect();
        o.push_str(&row.join(","));
        o.push('\n');
    }
    o
}

/// Writes `claims.csv` into `out` ([`write_file`]).
///
/// # Errors
/// [`Error::Io`] for a refused or unwritable path.
pub fn write_claims(out: &Path, claims: &[Claim]) -> Result<PathBuf, Error> {
    write_file(out, "claims.csv", &claims_csv(claims))
}

/// The counts of a study's claims: all, and the evidence (those not holding by construction).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClaimCounts {
    /// Claims in all.
    pub claims: usize,
    /// Claims that hold by construction (not evidence).
    pub by_construction: usize,
    /// Evidence claims (not by construction) whose direction our model lets us test.
    pub direction_testable: usize,
    /// Evidence claims that hold in direction.
    pub direction_holds: usize,
    /// Evidence claims whose magnitude the paper lets us test.
    pub magnitude_testable: usize,
    /// Evidence claims that hold in magnitude.
    pub magnitude_holds: usize,
}

impl ClaimCounts {
    /// Counts `claims`.
    pub fn of(claims: &[Claim]) -> Self {
        let evidence: Vec<&Claim> = claims.iter().filter(|c| !c.by_construction).collect();
        Self {
            claims: claims.len(),
            by_construction: claims.len() - evidence.len(),
            direction_testable: evidence
                .iter()
                .filter(|c| c.direction != Judged::NotTestable)
                .count(),
            direction_holds: evidence
                .iter()
                .filter(|c| c.direction == Judged::Holds)
                .count(),
            magnitude_testable: evidence
                .iter()
                .filter(|c| c.magnitude != Judged::NotTestable)
                .count(),
            magnitude_holds: evidence
                .iter()
                .filter(|c| c.magnitude == Judged::Holds)
                .count(),
        }
    }

    /// The sentence the reports print: both counts, over the evidence.
    pub fn sentence(&self) -> String {
        let evidence = self.claims - self.by_construction;
        format!(
            "Of {} claims, {} {} by construction and {} not evidence. Of the other {evidence}: \
             {} of the {} testable in direction hold in direction, and {} of the {} with a number \
             to test hold in magnitude (`claims.csv`).",
            self.claims,
            self.by_construction,
            if self.by_construction == 1 {
                "holds"
            } else {
                "hold"
            },
            if self.by_construction == 1 {
                "is"
            } else {
                "are"
            },
            self.direction_holds,
            self.direction_testable,
            self.magnitude_holds,
            self.magnitude_testable
        )
    }
}

/// A report's claims table in Markdown: one row per claim with the paper's number, ours, the
/// direction and magnitude verdicts (the magnitude with its test), and optionally a `#` column
/// and a `by construction` column.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimsTable<'a> {
    /// The heading of the claim column (`claim (paper)`, `finding (papers.md C)`).
    pub claim_heading: &'a str,
    /// The labels of a leading `#` column, one per claim (`1`, `2`, ... or the paper's `1a`);
    /// `None`: no such column.
    pub ids: Option<Vec<String>>,
    /// Whether the table ends with a `by construction` column (`yes` / `no`).
    pub by_construction: bool,
}

impl ClaimsTable<'_> {
    /// The table of `claims`: a header, the separator and one line per claim, each ending in a
    /// newline. A claim without an id (more claims than [`ClaimsTable::ids`]) gets an empty cell.
    pub fn render(&self, claims: &[Claim]) -> String {
        let mut heading = vec![
            self.claim_heading,
            "paper",
            "ours",
            "direction",
            "magnitude (test)",
        ];
        if self.ids.is_some() {
            heading.insert(0, "#");
        }
        if self.by_construction {
            heading.push("by construction");
        }
        let mut o = format!(
            "| {} |\n|{}\n",
            heading.join(" | "),
            "---|".repeat(heading.len())
        );
        for (i, k) in claims.iter().enumerate() {
            let magnitude = format!("{} ({})", k.magnitude.word(), k.threshold);
            let mut cells = vec![
                k.claim.as_str(),
                k.paper.as_str(),
                k.ours.as_str(),
                k.direction.word(),
                magnitude.as_str(),
            ];
            if let Some(ids) = &self.ids {
                cells.insert(0, ids.get(i).map_or("", String::as_str));
            }
            if self.by_construction {
                cells.push(if k.by_construction { "yes" } else { "no" });
            }
            let _ = writeln!(o, "| {} |", cells.join(" | "));
        }
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_of_two_rule_on_hand_computed_cases() {
        // LDCS paper claim 7: ratio 0.25; 0.40 / 0.25 = 1.6 <= 2 holds, 0.55 / 0.25 = 2.2 fails.
        assert!(within_factor(0.40, 0.25, 2.0));
        assert!(!within_factor(0.55, 0.25, 2.0));
        // The bounds themselves: 0.5 and 2 times the paper's number pass.
        assert!(within_factor(0.125, 0.25, 2.0));
        assert!(within_factor(0.5, 0.25, 2.0));
        // 141.5 N against 23.5 N is a factor 6.0: fails; 1.73 Nm against 0.9 Nm is 1.92: holds.
        assert!(!within_factor(141.5, 23.5, 2.0));
        assert!(within_factor(1.73, 0.9, 2.0));
        // Opposite sign, zero and NaN fail.
        assert!(!within_factor(-18.8, 15.8, 2.0));
        assert!(!within_factor(0.0, 15.8, 2.0));
        assert!(!within_factor(f64::NAN, 1.0, 2.0));
    }

    #[test]
    fn correlation_rule_on_hand_computed_cases() {
        assert!(correlation_holds(-0.85, -1.0, 0.8));
        assert!(!correlation_holds(-0.85, -1.0, 0.9));
        assert!(!correlation_holds(0.95, -1.0, 0.8));
        assert!(correlation_holds(0.99, 0.99, 0.9));
        assert!(!correlation_holds(0.79, 1.0, 0.8));
        assert!(!correlation_holds(f64::NAN, 1.0, 0.8));
    }

    #[test]
    fn claims_csv_quotes_commas_and_counts_the_evidence() {
        let c = |direction: bool, magnitude, by_construction| Claim {
            claim: "LC: loads match".into(),
            paper: "AP 1 mm, IE 2.5 deg".into(),
            ours: "say \"x\"".into(),
            direction: direction.into(),
            magnitude,
            threshold: "within x2".into(),
            by_construction,
        };
        let claims = [
            c(true, Judged::Holds, true),
            c(true, Judged::DoesNotHold, false),
            c(false, Judged::NotTestable, false),
            c(true, Judged::Holds, false),
        ];
        let s = claims_csv(&claims);
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], CLAIMS_HEADER);
        assert_eq!(lines.len(), 5);
        assert_eq!(
            lines[1],
            "LC: loads match,\"AP 1 mm, IE 2.5 deg\",\"say \"\"x\"\"\",holds,holds,within x2,yes"
        );
        let n = ClaimCounts::of(&claims);
        assert_eq!(
            n,
            ClaimCounts {
                claims: 4,
                by_construction: 1,
                direction_testable: 3,
                direction_holds: 2,
                magnitude_testable: 2,
                magnitude_holds: 1
            }
        );
    }

    #[test]
    fn the_claims_table_has_the_columns_asked_for() {
        let k = Claim {
            claim: "c".into(),
            paper: "p".into(),
            ours: "o".into(),
            direction: Judged::Holds,
            magnitude: Judged::NotTestable,
            threshold: "none".into(),
            by_construction: true,
        };
        let full = ClaimsTable {
            claim_heading: "claim (paper)",
            ids: Some(vec!["1a".into()]),
            by_construction: true,
        }
        .render(std::slice::from_ref(&k));
        assert_eq!(
            full,
            "| # | claim (paper) | paper | ours | direction | magnitude (test) | by construction |\n\
             |---|---|---|---|---|---|---|\n\
             | 1a | c | p | o | holds | not testable (none) | yes |\n"
        );
        let short = ClaimsTable {
            claim_heading: "claim (paper)",
            ids: None,
            by_construction: false,
        }
        .render(&[k]);
        assert_eq!(
            short,
            "| claim (paper) | paper | ours | direction | magnitude (test) |\n|---|---|---|---|---|\n\
             | c | p | o | holds | not testable (none) |\n"
        );
    }
}
