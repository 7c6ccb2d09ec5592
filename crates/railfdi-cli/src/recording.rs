//! Reading recordings: CSV with a header naming at least `time_s`,
//! `speed_mps`, `bounce`, `pitch`, `roll` (or `bounce2`, `pitch2`, `roll2`
//! for the trailing bogie); extra columns are ignored. Every problem is
//! reported with its line and column.

use std::path::Path;

use railfdi_detect::Frame;
use railfdi_vehicle::Bogie;

/// A recording of one bogie.
#[derive(Debug, Clone)]
pub(crate) struct Recording {
    pub(crate) frames: Vec<Frame>,
    pub(crate) sample_rate_hz: f64,
}

/// Reads the recording of one bogie: the leading bogie's columns are
/// `bounce,pitch,roll`, the trailing one's `bounce2,pitch2,roll2`.
pub(crate) fn read(path: &Path, bogie: Bogie) -> Result<Recording, String> {
    let name = path.display();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| format!("{name}: {e}"))?;
    let headers = reader
        .headers()
        .map_err(|e| format!("{name}: header: {e}"))?
        .clone();
    if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
        return Err(format!("{name}: empty file (no header line)"));
    }
    let suffix = match bogie {
        Bogie::Leading => "",
        Bogie::Trailing => "2",
    };
    let wanted = [
        "time_s".to_string(),
        "speed_mps".to_string(),
        format!("bounce{suffix}"),
        format!("pitch{suffix}"),
        format!("roll{suffix}"),
    ];
    let mut cols = [0usize; 5];
    for (c, w) in cols.iter_mut().zip(&wanted) {
        *c = headers.iter().position(|h| h == w).ok_or_else(|| {
            format!(
                "{name}: line 1: no column `{w}` (header: {})",
                headers.iter().collect::<Vec<_>>().join(",")
            )
        })?;
    }
    let mut frames = Vec::new();
    let mut times: Vec<f64> = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            format!("{name}: line {line}: {e}")
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let mut v = [0.0f64; 5];
        for (k, (c, w)) in cols.iter().zip(&wanted).enumerate() {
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
        if let Some(&last) = times.last() {
            if v[0] <= last {
                return Err(format!(
                    "{name}: line {line}, column {} (`time_s`): time {} does not increase (previous {last})",
                    cols[0] + 1,
                    v[0]
                ));
            }
        }
        times.push(v[0]);
        frames.push(Frame {
            speed_mps: v[1],
            bounce_mps2: v[2],
            pitch_radps2: v[3],
            roll_radps2: v[4],
        });
    }
    if frames.len() < 2 {
        return Err(format!(
            "{name}: {} data rows; need at least 2",
            frames.len()
        ));
    }
    let span = times[times.len() - 1] - times[0];
    // the rate the time column implies, to a microhertz (printed times are rounded)
    let sample_rate_hz = ((times.len() - 1) as f64 / span * 1e6).round() / 1e6;
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(format!(
            "{name}: the time column spans {span} s; cannot infer a sample rate"
        ));
    }
    // uniform sampling within 1 %
    let dt = 1.0 / sample_rate_hz;
    for (i, w) in times.windows(2).enumerate() {
        let step = w[1] - w[0];
        if (step - dt).abs() > 0.01 * dt {
            return Err(format!(
                "{name}: line {}: time step {step} s differs from the mean step {dt} s (samples must be uniform)",
                i + 3
            ));
        }
    }
    Ok(Recording {
        frames,
        sample_rate_hz,
    })
}
