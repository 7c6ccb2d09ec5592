//! The forms a recording comes in: the columns of the wide form (as
//! `railfdi simulate` writes CSV) and of the long form (as a fleet archive
//! keeps it), and the file name that says Parquet.

use std::path::Path;

use railfdi_core::Bogie;

/// The columns of a long-form recording, in order.
pub const LONG_COLUMNS: [&str; 7] = [
    "vehicle_id",
    "bogie",
    "time_s",
    "speed_mps",
    "bounce",
    "pitch",
    "roll",
];

/// The wide form's columns of `bogie`, as the CSV recordings name them:
/// `time_s, speed_mps, bounce, pitch, roll`, with `2` after the last three
/// for the trailing bogie.
pub fn wide_columns(bogie: Bogie) -> [String; 5] {
    let s = match bogie {
        Bogie::Leading => "",
        Bogie::Trailing => "2",
    };
    [
        "time_s".to_string(),
        "speed_mps".to_string(),
        format!("bounce{s}"),
        format!("pitch{s}"),
        format!("roll{s}"),
    ]
}

/// Whether `path` names a Parquet file (its extension is `parquet`).
pub fn is_parquet(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "parquet")
}
