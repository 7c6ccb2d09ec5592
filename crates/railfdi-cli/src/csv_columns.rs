//! Numeric columns of a CSV file, read by name, with every problem named
//! by its line and column: the shared reader of recordings and measured
//! profiles.

use std::path::Path;

/// The rows of the columns `wanted` (by header name, any order, extra
/// columns ignored): each value finite, the first column increasing
/// (`quantity` names it in the error, e.g. `time`).
pub(crate) fn read_increasing<const N: usize>(
    path: &Path,
    wanted: &[String; N],
    quantity: &str,
) -> Result<Vec<[f64; N]>, String> {
    let name = path.display();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        // rows of any length reach the checks below, which name the
        // missing column rather than only the count of fields
        .flexible(true)
        .from_path(path)
        .map_err(|e| format!("{name}: {e}"))?;
    let headers = reader
        .headers()
        .map_err(|e| format!("{name}: header: {e}"))?
        .clone();
    if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
        return Err(format!("{name}: empty file (no header line)"));
    }
    let mut cols = [0usize; N];
    for (c, w) in cols.iter_mut().zip(wanted) {
        let mut at = headers.iter().enumerate().filter(|(_, h)| h == w);
        *c = at.next().map(|(i, _)| i).ok_or_else(|| {
            format!(
                "{name}: line 1: no column `{w}` (header: {})",
                headers.iter().collect::<Vec<_>>().join(",")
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
    let mut rows: Vec<[f64; N]> = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            format!("{name}: line {line}: {e}")
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let mut v = [0.0f64; N];
        for (k, (c, w)) in cols.iter().zip(wanted).enumerate() {
            let cell = record.get(*c).ok_or_else(|| {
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
        if let Some(last) = rows.last() {
            if v[0] <= last[0] {
                return Err(format!(
                    "{name}: line {line}, column {} (`{}`): {quantity} {} does not increase (previous {})",
                    cols[0] + 1,
                    wanted[0],
                    v[0],
                    last[0]
                ));
            }
        }
        rows.push(v);
    }
    Ok(rows)
}
