//! Numeric columns of a CSV file, read by name, with every problem named
//! by its line and column: the reader of recordings and of measured track
//! profiles.

use crate::error::RecordingError;

/// Rows of the numeric columns `wanted` (by header name, any order, extra
/// columns ignored), read one at a time: each value finite, every problem
/// named by line and column. Memory does not grow with the file.
///
/// ```
/// use railfdi_recording::csv::ColumnReader;
/// let text = "b,a\n2,1\n4,3\n";
/// let mut r = ColumnReader::new(text.as_bytes(), "t.csv", ["a".to_string(), "b".to_string()])?;
/// assert_eq!(r.next_row()?, Some((2, [1.0, 2.0])));
/// assert_eq!(r.next_row()?, Some((3, [3.0, 4.0])));
/// assert_eq!(r.next_row()?, None);
/// # Ok::<(), railfdi_recording::RecordingError>(())
/// ```
pub struct ColumnReader<R: std::io::Read, const N: usize> {
    reader: csv::Reader<R>,
    record: csv::StringRecord,
    cols: [usize; N],
    wanted: [String; N],
    name: String,
}

impl<R: std::io::Read, const N: usize> std::fmt::Debug for ColumnReader<R, N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ColumnReader")
            .field("name", &self.name)
            .field("wanted", &self.wanted)
            .finish_non_exhaustive()
    }
}

impl<R: std::io::Read, const N: usize> ColumnReader<R, N> {
    /// Reads the header of `input` and finds the columns; `name` names the
    /// input in errors.
    pub fn new(input: R, name: &str, wanted: [String; N]) -> Result<Self, RecordingError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            // rows of any length reach the checks below, which name the
            // missing column rather than only the count of fields
            .flexible(true)
            .from_reader(input);
        let headers = reader
            .headers()
            .map_err(|e| RecordingError::CsvHeader {
                name: name.to_string(),
                reason: e.to_string(),
            })?
            .clone();
        if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
            return Err(RecordingError::EmptyCsv {
                name: name.to_string(),
            });
        }
        let mut cols = [0usize; N];
        for (c, w) in cols.iter_mut().zip(&wanted) {
            let mut at = headers.iter().enumerate().filter(|(_, h)| h == w);
            *c = at
                .next()
                .map(|(i, _)| i)
                .ok_or_else(|| RecordingError::NoCsvColumn {
                    name: name.to_string(),
                    column: w.clone(),
                    header: header_summary(&headers),
                })?;
            if let Some((again, _)) = at.next() {
                return Err(RecordingError::DuplicateCsvColumn {
                    name: name.to_string(),
                    column: w.clone(),
                    first: *c + 1,
                    second: again + 1,
                });
            }
        }
        Ok(Self {
            reader,
            record: csv::StringRecord::new(),
            cols,
            wanted,
            name: name.to_string(),
        })
    }

    /// The name the input goes by in errors.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The wanted column `k`'s header name and its 1-based column number.
    pub fn column(&self, k: usize) -> (&str, usize) {
        (&self.wanted[k], self.cols[k] + 1)
    }

    /// The next row: its line and the wanted values; `None` at the end.
    pub fn next_row(&mut self) -> Result<Option<(u64, [f64; N])>, RecordingError> {
        let more =
            self.reader
                .read_record(&mut self.record)
                .map_err(|e| RecordingError::CsvSyntax {
                    name: self.name.clone(),
                    line: e.position().map_or(0, |p| p.line()),
                    reason: e.to_string(),
                })?;
        if !more {
            return Ok(None);
        }
        let line = self.record.position().map_or(0, |p| p.line());
        let mut v = [0.0f64; N];
        for (k, (c, w)) in self.cols.iter().zip(&self.wanted).enumerate() {
            let cell = self
                .record
                .get(*c)
                .ok_or_else(|| RecordingError::MissingCell {
                    name: self.name.clone(),
                    line,
                    column: w.clone(),
                    number: c + 1,
                })?;
            let bad = |parsed| RecordingError::BadCell {
                name: self.name.clone(),
                line,
                column: w.clone(),
                number: c + 1,
                cell: cell.to_string(),
                parsed,
            };
            let x: f64 = cell.parse().map_err(|_| bad(false))?;
            if !x.is_finite() {
                return Err(bad(true));
            }
            v[k] = x;
        }
        Ok(Some((line, v)))
    }
}

/// The rows of the columns `wanted` ([`ColumnReader`]), the first column
/// increasing (`quantity` names it in the error, e.g. `distance`).
pub fn read_increasing<R: std::io::Read, const N: usize>(
    input: R,
    name: &str,
    wanted: &[String; N],
    quantity: &'static str,
) -> Result<Vec<[f64; N]>, RecordingError> {
    let mut reader = ColumnReader::new(input, name, wanted.clone())?;
    let mut rows: Vec<[f64; N]> = Vec::new();
    while let Some((line, v)) = reader.next_row()? {
        if let Some(last) = rows.last() {
            if v[0] <= last[0] {
                let (w, c) = reader.column(0);
                return Err(RecordingError::NotIncreasing {
                    name: name.to_string(),
                    line,
                    column: w.to_string(),
                    number: c,
                    quantity,
                    value: v[0],
                    previous: last[0],
                });
            }
        }
        rows.push(v);
    }
    Ok(rows)
}

/// The header as the errors quote it: the first eight names (each cut at 40
/// characters), then how many more, so a huge or binary header does not
/// flood the message.
fn header_summary(headers: &csv::StringRecord) -> String {
    let mut shown: Vec<String> = headers
        .iter()
        .take(8)
        .map(|h| {
            if h.chars().count() > 40 {
                format!("{}…", h.chars().take(40).collect::<String>())
            } else {
                h.to_string()
            }
        })
        .collect();
    if headers.len() > 8 {
        shown.push(format!("… {} columns in all", headers.len()));
    }
    shown.join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vec<[f64; 2]>, RecordingError> {
        read_increasing(
            text.as_bytes(),
            "p.csv",
            &["x".to_string(), "y".to_string()],
            "distance",
        )
    }

    #[test]
    fn every_problem_is_named_by_line_and_column() {
        assert_eq!(
            read("x,y\n1,2\n2,3\n").expect("read"),
            vec![[1.0, 2.0], [2.0, 3.0]]
        );
        let cases = [
            ("", "p.csv: empty file (no header line)"),
            ("x,z\n1,2\n", "p.csv: line 1: no column `y` (header: x,z)"),
            (
                "x,y,y\n1,2,3\n",
                "p.csv: line 1: column `y` appears twice (columns 2 and 3); which one to read is not clear",
            ),
            ("x,y\n1\n", "p.csv: line 2: missing column `y` (column 2)"),
            ("x,y\n1,a\n", "p.csv: line 2, column 2 (`y`): `a` is not a number"),
            ("x,y\n1,inf\n", "p.csv: line 2, column 2 (`y`): inf is not finite"),
            (
                "x,y\n1,2\n1,3\n",
                "p.csv: line 3, column 1 (`x`): distance 1 does not increase (previous 1)",
            ),
        ];
        for (text, message) in cases {
            assert_eq!(read(text).expect_err(text).to_string(), message);
        }
    }
}
