//! What the quick-run tests share: the check of a study's `claims.csv`.

use std::path::Path;

/// The fields of one CSV line (RFC 4180 quoting, no embedded newlines).
fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match (ch, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(String::new()),
            (c, _) => out.last_mut().unwrap().push(c),
        }
    }
    out
}

/// `out/claims.csv` has the issue-21 header and `n` rows of seven fields whose verdict columns
/// hold only the allowed words, and `out/report.md` counts the same `n` claims.
pub fn assert_claims(out: &Path, n: usize) {
    let text = std::fs::read_to_string(out.join("claims.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("claim,paper,ours,direction,magnitude,threshold,by_construction")
    );
    let rows: Vec<Vec<String>> = lines.map(fields).collect();
    assert_eq!(rows.len(), n, "one row per claim:\n{text}");
    let verdicts = ["holds", "does not hold", "not testable"];
    for r in &rows {
        assert_eq!(r.len(), 7, "{r:?}");
        assert!(!r[0].is_empty() && !r[5].is_empty(), "{r:?}");
        assert!(verdicts.contains(&r[3].as_str()), "direction {r:?}");
        assert!(verdicts.contains(&r[4].as_str()), "magnitude {r:?}");
        assert!(["yes", "no"].contains(&r[6].as_str()), "{r:?}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let by_construction = rows.iter().filter(|r| r[6] == "yes").count();
    assert!(
        report.contains(&format!("Of {n} claims, {by_construction} ")),
        "the report counts the claims of claims.csv"
    );
}
