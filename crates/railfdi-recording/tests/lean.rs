//! Without the `parquet` feature a `.parquet` recording or table is
//! refused by name, with the feature that reads it, before any file is
//! touched; CSV still works (`cargo test -p railfdi-recording
//! --no-default-features`).
#![cfg(not(feature = "parquet"))]

use std::path::Path;

use railfdi_core::Bogie;
use railfdi_recording::samples::open;
use railfdi_recording::table::{Column, NumberTableWriter, Table};
use railfdi_recording::RecordingError;

fn refused(result: Result<(), RecordingError>, path: &Path) {
    match result {
        Err(e @ RecordingError::ParquetNotBuilt { .. }) => {
            let text = e.to_string();
            assert!(text.contains("the `parquet` feature"), "{text}");
            assert!(text.contains(&path.display().to_string()), "{text}");
        }
        other => panic!("{path:?}: {other:?}"),
    }
    assert!(!path.exists(), "{path:?} was created");
}

#[test]
fn a_parquet_file_is_refused_with_the_feature_that_reads_it() {
    let dir = std::env::temp_dir().join(format!("railfdi-lean-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a directory");
    let run = dir.join("run.parquet");
    refused(open(&run, Bogie::Leading).map(|_| ()), &run);
    let events = dir.join("events.parquet");
    let table = Table::new(vec![("time_s", Column::Number(vec![Some(1.0)]))]).expect("a table");
    refused(table.write(&events), &events);
    let rows = dir.join("indicators.parquet");
    refused(
        NumberTableWriter::create(&rows, &["time_s".to_string()]).map(|_| ()),
        &rows,
    );
    // the same table as CSV is written
    let csv = dir.join("events.csv");
    table.write(&csv).expect("CSV needs no feature");
    let text = std::fs::read_to_string(&csv).expect("written");
    assert_eq!(text.lines().next(), Some("time_s"));
    std::fs::remove_dir_all(&dir).expect("removed");
}
