//! Canonical CSV files of trials.
//!
//! Layout: optional metadata lines starting with `#` as `# key = value` (keys `subject`,
//! `activity`, `side` (`left`/`right`), `body_mass_kg`, `mirrored_x` (`true`/`false`); other
//! keys are ignored), then a header row whose first column is `time_s`, then one row per
//! sample. Example:
//!
//! ```text
//! # subject = K5R
//! # activity = level walking
//! # side = right
//! # body_mass_kg = 95.6
//! time_s,fe_deg,force_si_N
//! 0,5.2,-310
//! 0.01,5.9,-352.5
//! ```
//!
//! Tools that skip `#` comment lines (pandas `comment='#'`, for instance) read the same file,
//! and [`NumericTable`] keeps them as comments, so a table-level tool (such as `arthro
//! filter`) passes the metadata through.

use std::path::Path;

use crate::error::DataError;
use crate::table::{NumericTable, ReadOptions, format_value};
use crate::trial::{Metadata, Side, TIME_COLUMN, Trial};

impl Trial {
    /// Reads a canonical CSV trial (see the module docs of `csv_trial` in the crate docs);
    /// NaN and empty cells are errors. The first column must be `time_s`.
    ///
    /// # Errors
    /// Those of [`NumericTable::read_csv`], plus [`DataError::Format`] for a malformed
    /// metadata line or a first column other than `time_s`, and [`DataError::InvalidInput`]
    /// for a time base that is not strictly increasing (naming file and line).
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Trial, DataError> {
        Self::read_csv_with(path, ReadOptions::default())
    }

    /// As [`Trial::read_csv`], with options (for example NaN gaps allowed in the channels;
    /// the time column must still be finite).
    pub fn read_csv_with(path: impl AsRef<Path>, options: ReadOptions) -> Result<Trial, DataError> {
        let path = path.as_ref();
        let text = std::fs::read(path).map_err(|source| DataError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse_csv(&text, path, options)
    }

    /// Parses canonical CSV text; `source` names it in messages.
    pub fn parse_csv(
        text: &[u8],
        source: impl AsRef<Path>,
        options: ReadOptions,
    ) -> Result<Trial, DataError> {
        let path = source.as_ref();
        let parsed = NumericTable::parse_bytes(text, path, options, 0, b',')?;
        let table = &parsed.table;
        if table.names().first().map(String::as_str) != Some(TIME_COLUMN) {
            return Err(DataError::Format {
                path: path.to_path_buf(),
                line: parsed.comment_lines.last().map_or(1, |l| l + 1),
                message: format!(
                    "the first column must be `{TIME_COLUMN}`, found `{}`",
                    table.names().first().map_or("", String::as_str)
                ),
            });
        }
        let mut trial = Trial::from_table_lines(table, TIME_COLUMN, path, Some(&parsed.row_lines))?;
        trial.metadata = metadata_from_comments(table.comments(), path, &parsed.comment_lines)?;
        Ok(trial)
    }

    /// The trial as a table: `time_s` first, then the channels by name; the metadata that is
    /// set becomes `key = value` comments (see the module documentation).
    pub fn to_table(&self) -> NumericTable {
        let mut names = Vec::with_capacity(self.channels().len() + 1);
        let mut columns = Vec::with_capacity(self.channels().len() + 1);
        names.push(TIME_COLUMN.to_string());
        columns.push(self.time_s().to_vec());
        for c in self.channels() {
            names.push(c.name().to_string());
            columns.push(c.values().to_vec());
        }
        // The trial's invariants (unique names, `time_s` reserved, equal lengths) are the
        // table's.
        NumericTable::from_valid_parts(names, columns, metadata_to_comments(&self.metadata))
    }

    /// A trial from a table whose column `time_column` is the time base in seconds; the other
    /// columns become channels, with the unit read from the name suffix ([`crate::trial::unit_from_name`]);
    /// `key = value` comments give the metadata (see the module documentation). `source` names the
    /// file in error messages.
    ///
    /// # Errors
    /// [`DataError::MissingColumn`] if there is no time column; [`DataError::InvalidInput`] if
    /// the time base is empty, not finite or not strictly increasing; [`DataError::Format`]
    /// for a malformed metadata comment.
    pub fn from_table(
        table: &NumericTable,
        time_column: &str,
        source: impl AsRef<Path>,
    ) -> Result<Trial, DataError> {
        let source = source.as_ref();
        let mut trial = Self::from_table_lines(table, time_column, source, None)?;
        trial.metadata = metadata_from_comments(table.comments(), source, &[])?;
        Ok(trial)
    }

    /// Writes the trial as canonical CSV, atomically (temporary file in the same directory,
    /// then rename). Metadata fields that are set are written as `# key = value` lines; values
    /// use shortest round-trip formatting, so reading back gives the same bits.
    ///
    /// # Errors
    /// [`DataError::Unwritable`] for an infinite value; [`DataError::Io`] on I/O failure.
    pub fn write_csv_atomic(&self, path: impl AsRef<Path>) -> Result<(), DataError> {
        self.to_table().write_csv_atomic(path)
    }
}

/// The metadata as `key = value` comment lines (only the fields that are set).
pub(crate) fn metadata_to_comments(m: &Metadata) -> Vec<String> {
    let one_line = |s: &str| s.replace(['\n', '\r'], " ");
    let mut out = Vec::new();
    if let Some(s) = &m.subject {
        out.push(format!("subject = {}", one_line(s)));
    }
    if let Some(s) = &m.activity {
        out.push(format!("activity = {}", one_line(s)));
    }
    if let Some(s) = m.side {
        out.push(format!("side = {}", s.as_str()));
    }
    if let Some(mass) = m.body_mass_kg {
        out.push(format!("body_mass_kg = {}", format_value(mass)));
    }
    if m.mirrored_x {
        out.push("mirrored_x = true".to_string());
    }
    out
}

/// Metadata from `key = value` comments; other comments are ignored. `lines` gives each
/// comment's file line for messages (0 where unknown).
pub(crate) fn metadata_from_comments(
    comments: &[String],
    path: &Path,
    lines: &[u64],
) -> Result<Metadata, DataError> {
    let mut m = Metadata::default();
    for (i, c) in comments.iter().enumerate() {
        parse_metadata_line(c, &mut m, path, lines.get(i).copied().unwrap_or(0))?;
    }
    Ok(m)
}

fn parse_metadata_line(
    body: &str,
    m: &mut Metadata,
    path: &Path,
    line: u64,
) -> Result<(), DataError> {
    let Some((key, value)) = body.split_once('=').or_else(|| body.split_once(':')) else {
        return Ok(()); // a free comment
    };
    let (key, value) = (key.trim(), value.trim());
    let bad = |what: &str| DataError::Format {
        path: path.to_path_buf(),
        line,
        message: format!("metadata `{key}`: `{value}` is not {what}"),
    };
    match key {
        "subject" => m.subject = Some(value.to_string()),
        "activity" => m.activity = Some(value.to_string()),
        "side" => m.side = Some(Side::parse(value).ok_or_else(|| bad("`left` or `right`"))?),
        "body_mass_kg" => {
            let mass: f64 = value.parse().map_err(|_| bad("a number (kg)"))?;
            if !(mass.is_finite() && mass > 0.0) {
                return Err(bad("a positive mass (kg)"));
            }
            m.body_mass_kg = Some(mass);
        }
        "mirrored_x" => {
            m.mirrored_x = match value {
                "true" => true,
                "false" => false,
                _ => return Err(bad("`true` or `false`")),
            }
        }
        _ => {}
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trial::CanonicalChannel;

    #[test]
    fn round_trip_with_metadata_is_bit_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let mut t = Trial::new(vec![0.0, 0.01, 0.02])
            .unwrap()
            .with_canonical(CanonicalChannel::Fe, vec![0.1, 0.2, 1.0 / 3.0])
            .unwrap()
            .with_canonical(CanonicalChannel::ForceSi, vec![-300.0, -1e-7, f64::NAN])
            .unwrap();
        t.metadata = Metadata {
            subject: Some("K1L".into()),
            activity: Some("squat".into()),
            side: Some(Side::Left),
            body_mass_kg: Some(95.6),
            mirrored_x: true,
        };
        t.write_csv_atomic(&path).unwrap();
        assert!(Trial::read_csv(&path).is_err(), "NaN needs allow_nan");
        let back = Trial::read_csv_with(&path, ReadOptions::allowing_nan()).unwrap();
        assert_eq!(back.metadata, t.metadata);
        assert_eq!(back.time_s(), t.time_s());
        assert_eq!(
            back.values("fe_deg").unwrap()[2].to_bits(),
            (1.0f64 / 3.0).to_bits()
        );
        assert!(back.values("force_si_N").unwrap()[2].is_nan());
        assert_eq!(back.channel("force_si_N").unwrap().unit(), "N");
    }

    #[test]
    fn metadata_survives_a_table_level_tool() {
        // What `arthro filter` does: read a NumericTable, change columns, write it.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let mut t = Trial::new(vec![0.0, 0.01])
            .unwrap()
            .with_canonical(CanonicalChannel::Ap, vec![1.0, 2.0])
            .unwrap();
        t.metadata.subject = Some("K2L".into());
        t.metadata.side = Some(Side::Left);
        t.metadata.mirrored_x = true;
        t.write_csv_atomic(&path).unwrap();
        let table = NumericTable::read_csv(&path).unwrap();
        let doubled: Vec<f64> = table
            .column("ap_mm")
            .unwrap()
            .iter()
            .map(|v| 2.0 * v)
            .collect();
        let mut out = NumericTable::new(
            table.names().to_vec(),
            vec![table.column("time_s").unwrap().to_vec(), doubled],
        )
        .unwrap();
        out.set_comments(table.comments().to_vec());
        out.write_csv_atomic(&path).unwrap();
        let back = Trial::read_csv(&path).unwrap();
        assert_eq!(back.metadata, t.metadata);
        assert_eq!(back.values("ap_mm").unwrap(), [2.0, 4.0]);
        assert_eq!(Trial::from_table(&table, TIME_COLUMN, &path).unwrap(), t);
    }

    #[test]
    fn errors_give_file_lines_after_metadata() {
        let text = b"# subject = K5R\n# note: free text\ntime_s,ap_mm\n0,1\n0.1,oops\n";
        let err = Trial::parse_csv(text, "x.csv", ReadOptions::default()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "x.csv:5: column 2 (`ap_mm`): `oops` is not a number"
        );
        let text = b"# side = up\ntime_s\n0\n";
        let err = Trial::parse_csv(text, "x.csv", ReadOptions::default()).unwrap_err();
        assert!(
            err.to_string().starts_with("x.csv:1: metadata `side`"),
            "{err}"
        );
        let text = b"ap_mm,time_s\n0,1\n";
        let err = Trial::parse_csv(text, "x.csv", ReadOptions::default()).unwrap_err();
        assert!(
            err.to_string().contains("first column must be `time_s`"),
            "{err}"
        );
        let text = b"# a = b\ntime_s,x\n0,1\n\n0,2\n";
        let err = Trial::parse_csv(text, "x.csv", ReadOptions::default()).unwrap_err();
        assert!(
            err.to_string().starts_with("x.csv:5: column `time_s`"),
            "{err}"
        );
    }
}
