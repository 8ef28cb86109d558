//! The error type of arthro-data.

use std::path::PathBuf;

/// Everything that can go wrong reading, writing or transforming tables and trials.
///
/// Messages are lower-case and name where the problem is: the file, the 1-based line and the
/// column (by name where the header gave one, and by 1-based number).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// The file could not be opened, read or written. Check that the path exists and is
    /// readable (or that its directory is writable).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The file has no header row (it is empty or holds only blank lines). Add a header row of
    /// column names.
    #[error("{}: the file is empty (expected a header row of column names)", path.display())]
    EmptyFile {
        /// The file.
        path: PathBuf,
    },
    /// A header cell is empty, often from a trailing separator. Name every column.
    #[error("{}:{line}: column {column} has an empty name", path.display())]
    EmptyColumnName {
        /// The file.
        path: PathBuf,
        /// 1-based line of the header.
        line: u64,
        /// 1-based column number.
        column: usize,
    },
    /// Two columns share a name. Rename one of them.
    #[error("{}:{line}: duplicate column name `{name}` (columns {first} and {second})", path.display())]
    DuplicateColumn {
        /// The file (empty when the table was built in memory).
        path: PathBuf,
        /// 1-based line of the header (0 when built in memory).
        line: u64,
        /// The repeated name.
        name: String,
        /// 1-based number of its first occurrence.
        first: usize,
        /// 1-based number of its second occurrence.
        second: usize,
    },
    /// A data row has a different number of cells than the header. Fix the row.
    #[error("{}:{line}: row has {found} cells but the header has {expected}", path.display())]
    RaggedRow {
        /// The file.
        path: PathBuf,
        /// 1-based line of the row.
        line: u64,
        /// Number of header columns.
        expected: usize,
        /// Number of cells in the row.
        found: usize,
    },
    /// A cell is not a number. Fix the cell (numbers use `.` as the decimal separator).
    #[error("{}:{line}: column {column} (`{name}`): `{cell}` is not a number", path.display())]
    NotNumeric {
        /// The file.
        path: PathBuf,
        /// 1-based line of the row.
        line: u64,
        /// 1-based column number.
        column: usize,
        /// Column name.
        name: String,
        /// The offending cell text.
        cell: String,
    },
    /// A cell is NaN, empty or infinite where only finite numbers are accepted. Fill the gap, or
    /// read with NaN allowed (`ReadOptions::allow_nan`) if gaps are expected; infinities are
    /// never accepted.
    #[error("{}:{line}: column {column} (`{name}`): `{cell}` is not a finite number{hint}", path.display(), hint = if *nan_allowed { "" } else { " (NaN and empty cells are rejected unless allowed)" })]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// 1-based line of the row.
        line: u64,
        /// 1-based column number.
        column: usize,
        /// Column name.
        name: String,
        /// The offending cell text.
        cell: String,
        /// Whether NaN was allowed by the read options (then the cell was an infinity).
        nan_allowed: bool,
    },
    /// Data that the output format cannot hold (a VTK file's triangle naming a missing point, a
    /// non-finite value in an ASCII VTK array, ...): nothing was written.
    #[error("{}: {message}", path.display())]
    CannotWrite {
        /// The file that was to be written.
        path: PathBuf,
        /// What is wrong with the data.
        message: String,
    },
    /// The file is not valid CSV (for example, invalid UTF-8 or an unterminated quote).
    #[error("{}:{line}: malformed csv: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// 1-based line where the parser stopped (0 if unknown).
        line: u64,
        /// What the parser reported.
        message: String,
    },
    /// A table or trial was built from columns of different lengths. Give every column the same
    /// number of samples.
    #[error("column `{name}` has {found} values but the table has {expected} rows")]
    LengthMismatch {
        /// The column that differs.
        name: String,
        /// Expected number of rows.
        expected: usize,
        /// Its number of values.
        found: usize,
    },
    /// A required column or channel is absent. Check the header spelling (names are
    /// case-sensitive).
    #[error("{}: no column named `{name}`", path.display())]
    MissingColumn {
        /// The file (empty when the table was built in memory).
        path: PathBuf,
        /// The missing name.
        name: String,
    },
    /// A value cannot be written so that it reads back (an infinity). Replace it.
    #[error("{}: column `{name}`, row {row}: {value} cannot be written (infinities are not stored)", path.display())]
    Unwritable {
        /// The destination file.
        path: PathBuf,
        /// Column name.
        name: String,
        /// 0-based row index.
        row: usize,
        /// The value.
        value: f64,
    },
    /// The file's format is wrong in a way not covered above (for example a malformed OpenSim
    /// header). The message says what was expected.
    #[error("{}:{line}: {message}", path.display())]
    Format {
        /// The file (empty when not from a file).
        path: PathBuf,
        /// 1-based line (0 if not tied to a line).
        line: u64,
        /// What was wrong.
        message: String,
    },
    /// An argument is outside its valid range (for example a time range that selects nothing,
    /// or a time base that is not strictly increasing). The message says which and why.
    #[error("{0}")]
    InvalidInput(String),
}
