//! Measured track profiles (CSV `distance_m,left_m,right_m`, uniform
//! spacing, any length) for `simulate`: `[track] measured = "file.csv"` in
//! a scenario file. Every problem names its line and column.

use std::path::Path;

use railfdi_track::Profile;

/// Spacing may differ from the mean by this share of it (printed distances
/// are rounded).
const SPACING_TOLERANCE: f64 = 1e-3;

/// Reads a measured profile: distance must increase in uniform steps,
/// elevations (m) must be finite.
pub(crate) fn read(path: &Path) -> Result<Profile, String> {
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
    let wanted = ["distance_m", "left_m", "right_m"];
    let mut cols = [0usize; 3];
    for (c, w) in cols.iter_mut().zip(wanted) {
        *c = headers.iter().position(|h| h == w).ok_or_else(|| {
            format!(
                "{name}: line 1: no column `{w}` (header: {})",
                headers.iter().collect::<Vec<_>>().join(",")
            )
        })?;
    }
    let (mut distance, mut left, mut right) = (Vec::new(), Vec::new(), Vec::new());
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            format!("{name}: line {line}: {e}")
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let mut v = [0.0f64; 3];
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
        if let Some(&last) = distance.last() {
            if v[0] <= last {
                return Err(format!(
                    "{name}: line {line}, column {} (`distance_m`): distance {} does not increase (previous {last})",
                    cols[0] + 1,
                    v[0]
                ));
            }
        }
        distance.push(v[0]);
        left.push(v[1]);
        right.push(v[2]);
    }
    if distance.len() < railfdi_track::MIN_MEASURED_POINTS {
        return Err(format!(
            "{name}: {} data rows; need at least {}",
            distance.len(),
            railfdi_track::MIN_MEASURED_POINTS
        ));
    }
    let n = distance.len();
    let spacing = (distance[n - 1] - distance[0]) / (n - 1) as f64;
    for (i, w) in distance.windows(2).enumerate() {
        let step = w[1] - w[0];
        if (step - spacing).abs() > SPACING_TOLERANCE * spacing {
            return Err(format!(
                "{name}: line {}: distance step {step} m differs from the mean spacing {spacing} m (the profile must be uniformly spaced)",
                i + 3
            ));
        }
    }
    Profile::from_measured(distance[0], spacing, left, right).map_err(|e| format!("{name}: {e}"))
}
