//! Measured track profiles (CSV `distance_m,left_m,right_m`, uniform
//! spacing, any length) for `simulate`: `[track] measured = "file.csv"` in
//! a scenario file. Every problem names its line and column.

use std::path::Path;

use railfdi_track::Profile;

use crate::csv_columns::{first_irregular_step, read_increasing, short};

/// Spacing may differ from the mean by this share of it (printed distances
/// are rounded).
const SPACING_TOLERANCE: f64 = 1e-3;

/// Reads a measured profile: distance must increase in uniform steps,
/// elevations (m) must be finite.
pub(crate) fn read(path: &Path) -> Result<Profile, String> {
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| format!("{name}: {e}"))?;
    parse(file, &name)
}

/// As [`read`], from any reader; `name` names it in errors.
pub(crate) fn parse<R: std::io::Read>(input: R, name: &str) -> Result<Profile, String> {
    let wanted = ["distance_m", "left_m", "right_m"].map(String::from);
    let rows = read_increasing(input, name, &wanted, "distance")?;
    let distance: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let left: Vec<f64> = rows.iter().map(|r| r[1]).collect();
    let right: Vec<f64> = rows.iter().map(|r| r[2]).collect();
    if distance.len() < railfdi_track::MIN_MEASURED_POINTS {
        return Err(format!(
            "{name}: {} data rows; need at least {}",
            distance.len(),
            railfdi_track::MIN_MEASURED_POINTS
        ));
    }
    let n = distance.len();
    let spacing = (distance[n - 1] - distance[0]) / (n - 1) as f64;
    if let Some((i, step, usual)) = first_irregular_step(&distance, SPACING_TOLERANCE) {
        return Err(format!(
            "{name}: line {}: distance step {} m differs from the profile's usual spacing {} m (the profile must be uniformly spaced)",
            i + 3,
            short(step),
            short(usual)
        ));
    }
    for (i, w) in distance.windows(2).enumerate() {
        let step = w[1] - w[0];
        if (step - spacing).abs() > SPACING_TOLERANCE * spacing {
            return Err(format!(
                "{name}: line {}: distance step {} m differs from the mean spacing {} m (the profile must be uniformly spaced)",
                i + 3,
                short(step),
                short(spacing)
            ));
        }
    }
    Profile::from_measured(distance[0], spacing, left, right).map_err(|e| format!("{name}: {e}"))
}
