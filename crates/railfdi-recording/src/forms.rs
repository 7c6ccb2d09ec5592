//! The forms a recording comes in: the columns of the wide form (as
//! `railfdi simulate` writes CSV) and of the long form (as a fleet archive
//! keeps it), and the file name that says Parquet.

use std::path::Path;

use railfdi_core::{Bogie, Frame};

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

/// One sample of a recording: where it was in the input, its time and
/// its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Line of a CSV file, or row of a Parquet file (1-based).
    pub line: u64,
    /// Its timestamp, s.
    pub time_s: f64,
    /// Speed and accelerations.
    pub frame: Frame,
}

impl Sample {
    /// The sample of the values of the wide form's columns, in their order
    /// ([`wide_columns`]: time, speed, bounce, pitch, roll), read on `line`.
    pub fn from_row(line: u64, v: [f64; 5]) -> Self {
        Sample {
            line,
            time_s: v[0],
            frame: Frame {
                speed_mps: v[1],
                bounce_mps2: v[2],
                pitch_radps2: v[3],
                roll_radps2: v[4],
            },
        }
    }
}
