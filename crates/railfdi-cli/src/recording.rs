//! Reading recordings: CSV with a header naming at least `time_s`,
//! `speed_mps`, `bounce`, `pitch`, `roll` (or `bounce2`, `pitch2`, `roll2`
//! for the trailing bogie); extra columns are ignored. Every problem is
//! reported with its line and column.

use std::path::Path;

use railfdi_detect::Frame;
use railfdi_vehicle::Bogie;

use crate::csv_columns::{first_irregular_step, read_increasing, short};

/// A recording of one bogie.
#[derive(Debug, Clone)]
pub(crate) struct Recording {
    pub(crate) frames: Vec<Frame>,
    pub(crate) sample_rate_hz: f64,
}

/// Reads the recording of one bogie: the leading bogie's columns are
/// `bounce,pitch,roll`, the trailing one's `bounce2,pitch2,roll2`.
pub(crate) fn read(path: &Path, bogie: Bogie) -> Result<Recording, String> {
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| format!("{name}: {e}"))?;
    parse(file, &name, bogie)
}

/// As [`read`], from any reader; `name` names it in errors.
pub(crate) fn parse<R: std::io::Read>(
    input: R,
    name: &str,
    bogie: Bogie,
) -> Result<Recording, String> {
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
    let rows = read_increasing(input, name, &wanted, "time")?;
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let frames: Vec<Frame> = rows
        .iter()
        .map(|v| Frame {
            speed_mps: v[1],
            bounce_mps2: v[2],
            pitch_radps2: v[3],
            roll_radps2: v[4],
        })
        .collect();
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
    // uniform sampling within 1 %: first the step that departs from the
    // usual (median) one, so a gap is named where it is, then against the
    // mean step the rate comes from
    if let Some((i, step, usual)) = first_irregular_step(&times, 0.01) {
        return Err(format!(
            "{name}: line {}: time step {} s differs from the record's usual step {} s (samples must be uniform: a gap in the record? split it there)",
            i + 3,
            short(step),
            short(usual)
        ));
    }
    let dt = 1.0 / sample_rate_hz;
    for (i, w) in times.windows(2).enumerate() {
        let step = w[1] - w[0];
        if (step - dt).abs() > 0.01 * dt {
            return Err(format!(
                "{name}: line {}: time step {} s differs from the mean step {} s (samples must be uniform)",
                i + 3,
                short(step),
                short(dt)
            ));
        }
    }
    Ok(Recording {
        frames,
        sample_rate_hz,
    })
}
