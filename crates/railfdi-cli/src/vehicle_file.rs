//! Vehicle parameter files (TOML) for `simulate --vehicle` and
//! `calibrate --vehicle`: the field names of `VehicleParams` (thesis Table
//! 2.1, units in the names), every key optional and defaulting to the
//! thesis vehicle; `examples/vehicle.toml` lists them all.

use std::path::Path;

use railfdi_vehicle::{CheckedParams, VehicleParams};

/// Reads and checks a vehicle file; errors name the line and column, or
/// the field and its bad value.
pub(crate) fn load(path: &Path) -> Result<CheckedParams, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse(path, &text)
}

/// Checks the vehicle file `path` whose contents are `text`.
pub(crate) fn parse(path: &Path, text: &str) -> Result<CheckedParams, String> {
    let params: VehicleParams = crate::toml_text::parse(path, text)?;
    params
        .check()
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(name: &str, text: &str) -> std::path::PathBuf {
        let p = std::env::temp_dir().join(format!("railfdi-vehicle-{}-{name}", std::process::id()));
        std::fs::write(&p, text).expect("written");
        p
    }

    #[test]
    fn the_example_file_is_the_thesis_vehicle() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/vehicle.toml");
        assert_eq!(load(&p), Ok(CheckedParams::default()));
    }

    #[test]
    fn keys_default_and_bad_ones_are_named() {
        let p = file("one", "primary_damping_ns_per_m = 21480.0\n");
        let v = load(&p).expect("valid");
        assert_eq!(v.primary_damping_ns_per_m, 21_480.0);
        assert_eq!(v.bogie_mass_kg, VehicleParams::default().bogie_mass_kg);
        for (text, want) in [
            ("bogie_mass = 1.0\n", "unknown field `bogie_mass`"),
            (
                "bogie_mass_kg = -1.0\n",
                "`bogie_mass_kg` must be finite and > 0, got -1",
            ),
            ("bogie_mass_kg = \"heavy\"\n", "line 1, column 17"),
            (
                "primary_damping_factors = [1.0]\n",
                "expected an array of length 8",
            ),
        ] {
            let p = file("bad", text);
            let e = load(&p).expect_err(text);
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
