//! Numeric columns of a CSV file, read by name, with every problem named
//! by its line and column: the shared reader of recordings and measured
//! profiles.

/// Rows of the numeric columns `wanted` (by header name, any order, extra
/// columns ignored), read one at a time: each value finite, every problem
/// named by line and column. Memory does not grow with the file.
pub(crate) struct ColumnReader<R: std::io::Read, const N: usize> {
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
    pub(crate) fn new(input: R, name: &str, wanted: [String; N]) -> Result<Self, String> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            // rows of any length reach the checks below, which name the
            // missing column rather than only the count of fields
            .flexible(true)
            .from_reader(input);
        let headers = reader
            .headers()
            .map_err(|e| format!("{name}: header: {e}"))?
            .clone();
        if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
            return Err(format!("{name}: empty file (no header line)"));
        }
        let mut cols = [0usize; N];
        for (c, w) in cols.iter_mut().zip(&wanted) {
            let mut at = headers.iter().enumerate().filter(|(_, h)| h == w);
            *c = at.next().map(|(i, _)| i).ok_or_else(|| {
                format!(
                    "{name}: line 1: no column `{w}` (header: {})",
                    header_summary(&headers)
                )
            })?;
            if let Some((again, _)) = at.next() {
                return Err(format!(
                    "{name}: line 1: column `{w}` appears twice (columns {} and {}); which one to read is not clear",
                    *c + 1,
                    again + 1
                ));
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
    pub(crate) fn name(&self) -> &str {
        &self.name
    }

    /// The wanted column `k`'s header name and its 1-based column number.
    pub(crate) fn column(&self, k: usize) -> (&str, usize) {
        (&self.wanted[k], self.cols[k] + 1)
    }

    /// The next row: its line and the wanted values; `None` at the end.
    pub(crate) fn next_row(&mut self) -> Result<Option<(u64, [f64; N])>, String> {
        let name = &self.name;
        let more = self.reader.read_record(&mut self.record).map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            format!("{name}: line {line}: {e}")
        })?;
        if !more {
            return Ok(None);
        }
        let line = self.record.position().map_or(0, |p| p.line());
        let mut v = [0.0f64; N];
        for (k, (c, w)) in self.cols.iter().zip(&self.wanted).enumerate() {
            let cell = self.record.get(*c).ok_or_else(|| {
                format!(
                    "{name}: line {line}: missing column `{w}` (column {})",
                    c + 1
                )
            })?;
            let x: f64 = cell.parse().map_err(|_| {
                format!(
                    "{name}: line {line}, column {} (`{w}`): `{cell}` is not a number",
                    c + 1
                )
            })?;
            if !x.is_finite() {
                return Err(format!(
                    "{name}: line {line}, column {} (`{w}`): {cell} is not finite",
                    c + 1
                ));
            }
            v[k] = x;
        }
        Ok(Some((line, v)))
    }
}

/// The rows of the columns `wanted` ([`ColumnReader`]), the first column
/// increasing (`quantity` names it in the error, e.g. `distance`).
pub(crate) fn read_increasing<R: std::io::Read, const N: usize>(
    input: R,
    name: &str,
    wanted: &[String; N],
    quantity: &str,
) -> Result<Vec<[f64; N]>, String> {
    let mut reader = ColumnReader::new(input, name, wanted.clone())?;
    let mut rows: Vec<[f64; N]> = Vec::new();
    while let Some((line, v)) = reader.next_row()? {
        if let Some(last) = rows.last() {
            if v[0] <= last[0] {
                let (w, c) = reader.column(0);
                return Err(format!(
                    "{name}: line {line}, column {c} (`{w}`): {quantity} {} does not increase (previous {})",
                    v[0], last[0]
                ));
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

/// The first step of `x` (increasing) that departs from the usual (median)
/// step by more than `tolerance` of it: `(i, step, usual)` for the step from
/// `x[i]` to `x[i + 1]`, so a gap is named where it is.
pub(crate) fn first_irregular_step(x: &[f64], tolerance: f64) -> Option<(usize, f64, f64)> {
    if x.len() < 2 {
        return None;
    }
    let mut steps: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let mid = steps.len() / 2;
    let usual = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
    x.windows(2)
        .map(|w| w[1] - w[0])
        .enumerate()
        .find(|(_, step)| (step - usual).abs() > tolerance * usual)
        .map(|(i, step)| (i, step, usual))
}

/// `x` to nine decimals without trailing zeros, for messages (a difference
/// of printed times is 0.001, not 0.0010000000000000009).
pub(crate) fn short(x: f64) -> String {
    let s = format!("{x:.9}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_irregular_step_is_found_where_it_is() {
        let x = [0.0, 1.0, 2.0, 4.0, 5.0];
        assert_eq!(first_irregular_step(&x, 0.01), Some((2, 2.0, 1.0)));
        assert_eq!(first_irregular_step(&[0.0, 1.0, 2.0], 0.01), None);
        assert_eq!(first_irregular_step(&[0.0], 0.01), None);
        assert_eq!(short(0.002 - 0.001), "0.001");
        assert_eq!(short(2.5), "2.5");
        assert_eq!(short(3.0), "3");
        assert_eq!(short(1.0 / 3000.0), "0.000333333");
    }
}
