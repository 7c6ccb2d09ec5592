//! The crate's error type.

use std::path::PathBuf;

use railfdi_core::timeline::TimelineError;

/// Why a recording or a table could not be read or written. Each variant
/// names the input (a file's path, or `standard input`) and, where there is
/// one, the line or row and the column.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    /// A file that cannot be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A file that is not Parquet, or that the Parquet reader or writer
    /// refuses.
    #[error("{path}: {reason}")]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The reader's or writer's message.
        reason: String,
    },
    /// A Parquet recording without a column it needs.
    #[error("{path}: no column `{column}` (columns: {found}); a recording needs {needed}")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The missing column.
        column: String,
        /// The columns the file has.
        found: String,
        /// The columns a recording needs.
        needed: &'static str,
    },
    /// A Parquet column of the wrong type.
    #[error("{path}: column `{column}` is {found}; expected {expected}")]
    ColumnType {
        /// The file.
        path: PathBuf,
        /// The column.
        column: String,
        /// Its type.
        found: String,
        /// What it should be.
        expected: &'static str,
    },
    /// A bad value in a row of a Parquet file.
    #[error("{path}: row {row}, column `{column}`: {reason}")]
    Value {
        /// The file.
        path: PathBuf,
        /// Row, 1-based.
        row: u64,
        /// The column.
        column: String,
        /// What is wrong.
        reason: String,
    },
    /// A CSV input without a header line.
    #[error("{name}: empty file (no header line)")]
    EmptyCsv {
        /// The input.
        name: String,
    },
    /// A CSV header without a column the reader needs.
    #[error("{name}: line 1: no column `{column}` (header: {header})")]
    NoCsvColumn {
        /// The input.
        name: String,
        /// The column looked for.
        column: String,
        /// The header, shortened for the message.
        header: String,
    },
    /// A CSV header the parser refuses (bad UTF-8, a read error).
    #[error("{name}: header: {reason}")]
    CsvHeader {
        /// The input.
        name: String,
        /// The parser's message.
        reason: String,
    },
    /// A CSV header naming a needed column twice.
    #[error("{name}: line 1: column `{column}` appears twice (columns {first} and {second}); which one to read is not clear")]
    DuplicateCsvColumn {
        /// The input.
        name: String,
        /// The column.
        column: String,
        /// Its first position, 1-based.
        first: usize,
        /// Its second position, 1-based.
        second: usize,
    },
    /// A CSV line the parser refuses (bad quoting, bad UTF-8, a read error).
    #[error("{name}: line {line}: {reason}")]
    CsvSyntax {
        /// The input.
        name: String,
        /// Line, 1-based (0 when the parser does not know it).
        line: u64,
        /// The parser's message.
        reason: String,
    },
    /// A CSV line shorter than a needed column.
    #[error("{name}: line {line}: missing column `{column}` (column {number})")]
    MissingCell {
        /// The input.
        name: String,
        /// Line, 1-based.
        line: u64,
        /// The column's name.
        column: String,
        /// Its position, 1-based.
        number: usize,
    },
    /// A CSV cell that is not a number, or not a finite one.
    #[error("{name}: line {line}, column {number} (`{column}`): {}", cell_problem(cell, *parsed))]
    BadCell {
        /// The input.
        name: String,
        /// Line, 1-based.
        line: u64,
        /// The column's name.
        column: String,
        /// Its position, 1-based.
        number: usize,
        /// The cell's text.
        cell: String,
        /// Whether it parsed as a number (then it is not finite).
        parsed: bool,
    },
    /// A column that must increase (a profile's distance) does not.
    #[error("{name}: line {line}, column {number} (`{column}`): {quantity} {value} does not increase (previous {previous})")]
    NotIncreasing {
        /// The input.
        name: String,
        /// Line, 1-based.
        line: u64,
        /// The column's name.
        column: String,
        /// Its position, 1-based.
        number: usize,
        /// What the column holds, e.g. `distance`.
        quantity: &'static str,
        /// The value on this line.
        value: f64,
        /// The value before it.
        previous: f64,
    },
    /// Fewer data rows than the reader needs.
    #[error("{name}: {rows} data rows; need at least {needed}")]
    TooFewRows {
        /// The input.
        name: String,
        /// Rows found.
        rows: usize,
        /// Rows needed.
        needed: usize,
    },
    /// The first rows' times imply no sample rate.
    #[error("{name}: the time column's first {rows} rows run from {first_s} s to {last_s} s; cannot infer a sample rate")]
    NoSampleRate {
        /// The input.
        name: String,
        /// Rows looked at.
        rows: usize,
        /// The first time, s.
        first_s: f64,
        /// The last time, s.
        last_s: f64,
    },
    /// A recording sampled at another rate than its calibration.
    #[error(
        "the recording is sampled at {recording_hz:.1} Hz, the calibration at {expected_hz:.1} Hz"
    )]
    RateMismatch {
        /// The recording's rate, Hz.
        recording_hz: f64,
        /// The rate asked for, Hz.
        expected_hz: f64,
    },
    /// A timestamp the timeline refuses, where it is.
    #[error("{name}: {position}: {source}")]
    Time {
        /// The input.
        name: String,
        /// Where: `line 12, column 1 (`time_s`)` or `row 12, column `time_s``.
        position: String,
        /// Why.
        source: TimelineError,
    },
    /// A sample rate the timeline cannot use.
    #[error("{name}: {source}")]
    Timeline {
        /// The input.
        name: String,
        /// Why.
        source: TimelineError,
    },
    /// A CSV table the writer refuses (other than for the file itself).
    #[error("{path}: {reason}")]
    CsvWrite {
        /// The table's file.
        path: PathBuf,
        /// The writer's message.
        reason: String,
    },
    /// A Parquet file asked of a build without the `parquet` feature.
    #[error("{path}: Parquet needs railfdi built with the `parquet` feature (e.g. `cargo install --path crates/railfdi-cli --features parquet`); CSV works without it")]
    ParquetNotBuilt {
        /// The file.
        path: PathBuf,
    },
    /// A table whose columns differ in length.
    #[error("table column `{column}` has {rows} rows, the first {expected}")]
    ColumnLength {
        /// The column.
        column: String,
        /// Its rows.
        rows: usize,
        /// The first column's rows.
        expected: usize,
    },
    /// A table row of the wrong width.
    #[error("{path}: a row of {values} values for {columns} columns")]
    RowWidth {
        /// The table.
        path: PathBuf,
        /// Values given.
        values: usize,
        /// Columns of the table.
        columns: usize,
    },
}

fn cell_problem(cell: &str, parsed: bool) -> String {
    if parsed {
        format!("{cell} is not finite")
    } else {
        format!("`{cell}` is not a number")
    }
}
