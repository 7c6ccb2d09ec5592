//! Measured track profiles (CSV `distance_m,left_m,right_m`, uniform
//! spacing, any length) for `simulate`: `[track] measured = "file.csv"` in
//! a scenario file. Every problem names its line and column.

use std::path::Path;

use railfdi_track::Profile;

use railfdi_recording::csv::read_increasing;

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
    let rows = read_increasing(input, name, &wanted, "distance").map_err(|e| e.to_string())?;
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

/// The first step of `x` (increasing) that departs from the usual (median)
/// step by more than `tolerance` of it: `(i, step, usual)` for the step from
/// `x[i]` to `x[i + 1]`, so a gap is named where it is.
fn first_irregular_step(x: &[f64], tolerance: f64) -> Option<(usize, f64, f64)> {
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
fn short(x: f64) -> String {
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
