//! Parquet recordings of every column type the reader takes, read back
//! sample for sample, and tables written as Parquet and as CSV.
#![cfg(feature = "parquet")]

use std::path::PathBuf;
use std::sync::Arc;

use arrow_array::{
    ArrayRef, Float32Array, Float64Array, Int8Array, LargeStringArray, RecordBatch, UInt16Array,
};
use arrow_schema::{Field, Schema};
use railfdi_core::Bogie;
use railfdi_recording::parquet::{file_schema, write_table, ParquetSamples};
use railfdi_recording::table::{Column, NumberTableWriter, Table};
use railfdi_recording::RecordingError;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railfdi-recording-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("a directory");
    d
}

fn batch(columns: Vec<(&str, ArrayRef)>) -> RecordBatch {
    let fields: Vec<Field> = columns
        .iter()
        .map(|(n, a)| Field::new(*n, a.data_type().clone(), true))
        .collect();
    RecordBatch::try_new(
        Arc::new(Schema::new(fields)),
        columns.into_iter().map(|(_, a)| a).collect(),
    )
    .expect("a batch")
}

#[test]
fn narrow_numbers_small_integers_and_large_strings_are_read_as_written() {
    let d = scratch("types");
    let path = d.join("long.parquet");
    let n = 10;
    let t: Vec<f64> = (0..2 * n).map(|k| (k % n) as f64 / 1000.0).collect();
    let bogie: Vec<i8> = (0..2 * n).map(|k| if k < n { 1 } else { 2 }).collect();
    let b = batch(vec![
        (
            "vehicle_id",
            Arc::new(LargeStringArray::from(vec!["V9"; 2 * n])),
        ),
        ("bogie", Arc::new(Int8Array::from(bogie))),
        ("time_s", Arc::new(Float64Array::from(t))),
        (
            "speed_mps",
            Arc::new(Float32Array::from(vec![50.5f32; 2 * n])),
        ),
        (
            "bounce",
            Arc::new(Float32Array::from(
                (0..2 * n).map(|k| k as f32 * 0.25).collect::<Vec<_>>(),
            )),
        ),
        ("pitch", Arc::new(Float64Array::from(vec![0.125; 2 * n]))),
        ("roll", Arc::new(Float64Array::from(vec![-0.5; 2 * n]))),
    ]);
    write_table(&path, &b).expect("written");
    let mut r = ParquetSamples::open(&path, Bogie::Trailing).expect("a recording");
    let mut rows = Vec::new();
    while let Some(s) = r.next_sample().expect("a sample") {
        rows.push(s);
    }
    assert_eq!(r.vehicle_id(), Some("V9"));
    assert_eq!(rows.len(), n);
    for (k, s) in rows.iter().enumerate() {
        // the trailing bogie's rows are the file's rows n+1.. (1-based)
        assert_eq!(s.line, (n + k + 1) as u64);
        assert_eq!(s.time_s, k as f64 / 1000.0);
        assert_eq!(s.frame.speed_mps, 50.5);
        assert_eq!(s.frame.bounce_mps2, (n + k) as f64 * 0.25);
        assert_eq!((s.frame.pitch_radps2, s.frame.roll_radps2), (0.125, -0.5));
    }
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn a_bogie_column_of_another_kind_and_a_null_are_named() {
    let d = scratch("bad");
    let path = d.join("long.parquet");
    let numbers = |v: f64| Arc::new(Float64Array::from(vec![v; 3])) as ArrayRef;
    let b = batch(vec![
        (
            "vehicle_id",
            Arc::new(LargeStringArray::from(vec!["V1"; 3])),
        ),
        ("bogie", Arc::new(UInt16Array::from(vec![1, 1, 1]))),
        (
            "time_s",
            Arc::new(Float64Array::from(vec![0.0, 0.001, 0.002])),
        ),
        ("speed_mps", numbers(50.0)),
        (
            "bounce",
            Arc::new(Float64Array::from(vec![Some(0.1), None, Some(0.1)])),
        ),
        ("pitch", numbers(0.0)),
        ("roll", numbers(0.0)),
    ]);
    write_table(&path, &b).expect("written");
    let mut r = ParquetSamples::open(&path, Bogie::Leading).expect("a recording");
    assert!(r.next_sample().expect("row 1").is_some());
    let e = r.next_sample().expect_err("row 2 is null");
    assert!(
        matches!(&e, RecordingError::Value { row: 2, column, .. } if column == "bounce"),
        "{e}"
    );
    // a bogie column of floats is refused with its type
    let path = d.join("float-bogie.parquet");
    let b = batch(vec![
        (
            "vehicle_id",
            Arc::new(LargeStringArray::from(vec!["V1"; 3])),
        ),
        ("bogie", numbers(1.0)),
        ("time_s", numbers(0.0)),
        ("speed_mps", numbers(50.0)),
        ("bounce", numbers(0.0)),
        ("pitch", numbers(0.0)),
        ("roll", numbers(0.0)),
    ]);
    write_table(&path, &b).expect("written");
    let e = ParquetSamples::open(&path, Bogie::Leading).expect_err("floats");
    assert!(
        matches!(&e, RecordingError::ColumnType { column, .. } if column == "bogie"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn tables_are_written_as_parquet_or_csv_by_name() {
    let d = scratch("tables");
    let t = Table::new(vec![
        ("vehicle_id", Column::Text(vec![Some("V1".into()), None])),
        ("bogie", Column::Integer(vec![1, 2])),
        ("remaining", Column::Number(vec![Some(0.5), None])),
    ])
    .expect("a table");
    t.write(&d.join("t.csv")).expect("CSV");
    assert_eq!(
        std::fs::read_to_string(d.join("t.csv")).expect("read"),
        "vehicle_id,bogie,remaining\nV1,1,0.5\n,2,\n"
    );
    t.write(&d.join("t.parquet")).expect("Parquet");
    let schema = file_schema(&d.join("t.parquet")).expect("a Parquet file");
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    assert_eq!(names, ["vehicle_id", "bogie", "remaining"]);
    // rows of numbers, more than a batch, streamed to Parquet
    let path = d.join("rows.parquet");
    let mut w = NumberTableWriter::create(&path, &["t".into(), "x".into()]).expect("made");
    for k in 0..20_000 {
        w.push(&[k as f64, -(k as f64)]).expect("pushed");
    }
    w.finish().expect("closed");
    assert_eq!(file_schema(&path).expect("read").fields().len(), 2);
    std::fs::remove_dir_all(&d).expect("cleaned");
}
