//! Recordings and tables as Parquet (the Apache Arrow `parquet` crate,
//! without a query engine), with the column names of the CSV forms.
//!
//! A recording is in one of two forms:
//! * **wide**, as `railfdi simulate` writes CSV: `time_s, speed_mps,
//!   bounce, pitch, roll` and, for a trailing bogie, `bounce2, pitch2,
//!   roll2`;
//! * **long**, as a fleet archive keeps it: `vehicle_id, bogie, time_s,
//!   speed_mps, bounce, pitch, roll`, one row per bogie and sample.
//!
//! Numbers may be `Float64` or `Float32`, the bogie any integer type, the
//! vehicle a string. Files are read a batch at a time.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float32Type, Float64Type, Int16Type, Int32Type, Int64Type, Int8Type, UInt16Type, UInt32Type,
    UInt64Type, UInt8Type,
};
use arrow_array::{Array, ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::arrow_reader::{ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder};
use parquet::arrow::ArrowWriter;
use railfdi_core::{Bogie, Frame};

use crate::forms::{wide_columns, Sample, LONG_COLUMNS};

use crate::error::RecordingError;

const LONG_NEEDED: &str = "vehicle_id, bogie, time_s, speed_mps, bounce, pitch, roll";
const WIDE_NEEDED: &str = "time_s, speed_mps, bounce, pitch, roll (bounce2, pitch2, roll2 for bogie 2), or the long form vehicle_id, bogie, time_s, speed_mps, bounce, pitch, roll";

/// Rows per batch read.
pub const BATCH_ROWS: usize = 8192;

fn parquet_err(path: &Path, e: impl std::fmt::Display) -> RecordingError {
    RecordingError::Parquet {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// The Arrow schema of a Parquet file (its footer only).
pub fn file_schema(path: &Path) -> Result<SchemaRef, RecordingError> {
    let file = File::open(path).map_err(|source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| parquet_err(path, e))?;
    Ok(builder.schema().clone())
}

/// What a column must be.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Text,
    Integer,
    Number,
}

impl Kind {
    fn accepts(self, t: &DataType) -> bool {
        match self {
            Kind::Text => matches!(t, DataType::Utf8 | DataType::LargeUtf8 | DataType::Utf8View),
            Kind::Integer => t.is_integer(),
            Kind::Number => matches!(t, DataType::Float64 | DataType::Float32),
        }
    }

    fn expected(self) -> &'static str {
        match self {
            Kind::Text => "a string",
            Kind::Integer => "an integer (1 or 2)",
            Kind::Number => "Float64 or Float32",
        }
    }
}

fn column_names(schema: &Schema) -> String {
    let names: Vec<&str> = schema
        .fields()
        .iter()
        .map(|f| f.name().as_str())
        .take(12)
        .collect();
    let more = schema.fields().len().saturating_sub(names.len());
    if more > 0 {
        format!("{}, … {} more", names.join(", "), more)
    } else {
        names.join(", ")
    }
}

/// Checks `columns` of `schema` (of the file `path`) against their kinds.
fn check_columns(
    path: &Path,
    schema: &Schema,
    columns: &[(&str, Kind)],
    needed: &'static str,
) -> Result<(), RecordingError> {
    for (name, kind) in columns {
        let field = schema
            .field_with_name(name)
            .map_err(|_| RecordingError::MissingColumn {
                path: path.to_path_buf(),
                column: name.to_string(),
                found: column_names(schema),
                needed,
            })?;
        if !kind.accepts(field.data_type()) {
            return Err(RecordingError::ColumnType {
                path: path.to_path_buf(),
                column: name.to_string(),
                found: field.data_type().to_string(),
                expected: kind.expected(),
            });
        }
    }
    Ok(())
}

/// Checks that the file `path` is a long-form recording.
pub fn check_long_schema(path: &Path, schema: &Schema) -> Result<(), RecordingError> {
    let kinds = [
        Kind::Text,
        Kind::Integer,
        Kind::Number,
        Kind::Number,
        Kind::Number,
        Kind::Number,
        Kind::Number,
    ];
    let columns: Vec<(&str, Kind)> = LONG_COLUMNS.iter().copied().zip(kinds).collect();
    check_columns(path, schema, &columns, LONG_NEEDED)
}

/// The samples of one bogie in a Parquet recording (wide or long form),
/// a batch at a time.
pub struct ParquetSamples {
    path: PathBuf,
    reader: ParquetRecordBatchReader,
    /// Long form: the bogie's number, whose rows are kept.
    long_bogie: Option<i64>,
    columns: [String; 5],
    /// The current batch as columns: time, speed, bounce, pitch, roll.
    batch: Vec<Float64Array>,
    /// Long form: the bogie of each row of the batch.
    bogies: Option<Int64Array>,
    vehicle: Option<String>,
    at: usize,
    row: u64,
}

impl std::fmt::Debug for ParquetSamples {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParquetSamples")
            .field("path", &self.path)
            .field("long_bogie", &self.long_bogie)
            .field("row", &self.row)
            .finish_non_exhaustive()
    }
}

impl ParquetSamples {
    /// Opens the recording `path` for `bogie`: the wide form's columns of
    /// that bogie, or the long form's rows of it (the file must then hold
    /// one vehicle).
    pub fn open(path: &Path, bogie: Bogie) -> Result<Self, RecordingError> {
        let file = File::open(path).map_err(|source| RecordingError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let builder = ParquetRecordBatchReaderBuilder::try_new(file)
            .map_err(|e| parquet_err(path, e))?
            .with_batch_size(BATCH_ROWS);
        let schema = builder.schema().clone();
        let long = schema.field_with_name("bogie").is_ok();
        let columns: [String; 5] = if long {
            check_long_schema(path, &schema)?;
            ["time_s", "speed_mps", "bounce", "pitch", "roll"].map(String::from)
        } else {
            let c = wide_columns(bogie);
            let kinds: Vec<(&str, Kind)> = c.iter().map(|n| (n.as_str(), Kind::Number)).collect();
            check_columns(path, &schema, &kinds, WIDE_NEEDED)?;
            c
        };
        let reader = builder.build().map_err(|e| parquet_err(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            reader,
            long_bogie: long.then_some(bogie.number() as i64),
            columns,
            batch: Vec::new(),
            bogies: None,
            vehicle: None,
            at: 0,
            row: 0,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The vehicle of a long-form file (after its first row).
    pub fn vehicle_id(&self) -> Option<&str> {
        self.vehicle.as_deref()
    }

    fn next_batch(&mut self) -> Result<bool, RecordingError> {
        let Some(batch) = self.reader.next() else {
            return Ok(false);
        };
        let batch = batch.map_err(|e| parquet_err(&self.path, e))?;
        self.batch.clear();
        for name in &self.columns {
            let col = batch
                .column_by_name(name)
                .ok_or_else(|| parquet_err(&self.path, format!("column `{name}` vanished")))?;
            let col = to_f64(col)
                .ok_or_else(|| parquet_err(&self.path, format!("column `{name}` changed type")))?;
            self.batch.push(col);
        }
        if self.long_bogie.is_some() {
            let b = batch
                .column_by_name("bogie")
                .ok_or_else(|| parquet_err(&self.path, "column `bogie` vanished"))?;
            let b =
                to_i64(b).ok_or_else(|| parquet_err(&self.path, "column `bogie` changed type"))?;
            self.bogies = Some(b);
            let v = batch
                .column_by_name("vehicle_id")
                .ok_or_else(|| parquet_err(&self.path, "column `vehicle_id` vanished"))?;
            if !Kind::Text.accepts(v.data_type()) {
                return Err(parquet_err(&self.path, "column `vehicle_id` changed type"));
            }
            for i in 0..v.len() {
                let id = text_at(v, i);
                let Some(id) = id else {
                    return Err(self.value_error(self.row + i as u64 + 1, "vehicle_id", "null"));
                };
                match &self.vehicle {
                    None => self.vehicle = Some(id.to_string()),
                    Some(known) if known != id => {
                        return Err(self.value_error(
                            self.row + i as u64 + 1,
                            "vehicle_id",
                            format!("vehicle `{id}` after `{known}`: the file holds more than one vehicle; `railfdi fleet` runs a fleet"),
                        ));
                    }
                    Some(_) => {}
                }
            }
        }
        self.at = 0;
        Ok(true)
    }

    fn value_error(&self, row: u64, column: &str, reason: impl Into<String>) -> RecordingError {
        RecordingError::Value {
            path: self.path.clone(),
            row,
            column: column.to_string(),
            reason: reason.into(),
        }
    }

    /// The next sample of the bogie; `None` at the end of the file.
    pub fn next_sample(&mut self) -> Result<Option<Sample>, RecordingError> {
        loop {
            if self.batch.is_empty() || self.at >= self.batch[0].len() {
                if !self.next_batch()? {
                    return Ok(None);
                }
                continue;
            }
            let i = self.at;
            self.at += 1;
            self.row += 1;
            if let (Some(want), Some(b)) = (self.long_bogie, &self.bogies) {
                if b.is_null(i) {
                    return Err(self.value_error(self.row, "bogie", "null"));
                }
                if b.value(i) != want {
                    continue;
                }
            }
            let mut v = [0.0; 5];
            for (k, col) in self.batch.iter().enumerate() {
                if col.is_null(i) {
                    return Err(self.value_error(self.row, &self.columns[k], "null"));
                }
                let x = col.value(i);
                if !x.is_finite() {
                    return Err(self.value_error(
                        self.row,
                        &self.columns[k],
                        format!("{x} is not finite"),
                    ));
                }
                v[k] = x;
            }
            return Ok(Some(Sample::from_row(self.row, v)));
        }
    }
}

/// A number column (`Float64` or `Float32`) as `Float64`, nulls kept;
/// `None` for another type.
fn to_f64(col: &ArrayRef) -> Option<Float64Array> {
    match col.data_type() {
        DataType::Float64 => Some(col.as_primitive::<Float64Type>().clone()),
        DataType::Float32 => Some(
            col.as_primitive::<Float32Type>()
                .unary::<_, Float64Type>(f64::from),
        ),
        _ => None,
    }
}

/// An integer column of any width and sign as `Int64`, nulls kept; an
/// unsigned value beyond `i64::MAX` becomes `i64::MAX` (no bogie has that
/// number); `None` for another type.
fn to_i64(col: &ArrayRef) -> Option<Int64Array> {
    macro_rules! widen {
        ($t:ty) => {
            col.as_primitive::<$t>()
                .unary::<_, Int64Type>(|x| i64::try_from(x).unwrap_or(i64::MAX))
        };
    }
    Some(match col.data_type() {
        DataType::Int64 => col.as_primitive::<Int64Type>().clone(),
        DataType::Int32 => widen!(Int32Type),
        DataType::Int16 => widen!(Int16Type),
        DataType::Int8 => widen!(Int8Type),
        DataType::UInt64 => widen!(UInt64Type),
        DataType::UInt32 => widen!(UInt32Type),
        DataType::UInt16 => widen!(UInt16Type),
        DataType::UInt8 => widen!(UInt8Type),
        _ => return None,
    })
}

/// Row `i` of a text column (`Utf8`, `LargeUtf8` or `Utf8View`); `None`
/// for a null.
fn text_at(col: &ArrayRef, i: usize) -> Option<&str> {
    if col.is_null(i) {
        return None;
    }
    match col.data_type() {
        DataType::Utf8 => Some(col.as_string::<i32>().value(i)),
        DataType::LargeUtf8 => Some(col.as_string::<i64>().value(i)),
        DataType::Utf8View => Some(col.as_string_view().value(i)),
        _ => None,
    }
}

/// Writes `batch` to `path` as Parquet.
pub fn write_table(path: &Path, batch: &RecordBatch) -> Result<(), RecordingError> {
    let file = File::create(path).map_err(|source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut w =
        ArrowWriter::try_new(file, batch.schema(), None).map_err(|e| parquet_err(path, e))?;
    w.write(batch).map_err(|e| parquet_err(path, e))?;
    w.close().map_err(|e| parquet_err(path, e))?;
    Ok(())
}

/// One bogie's samples for [`long_batch`]: times and frames.
#[derive(Debug, Clone, Copy)]
pub struct BogieRecord<'a> {
    /// Bogie.
    pub bogie: Bogie,
    /// Sample times, s.
    pub time_s: &'a [f64],
    /// Frames, as long as the times.
    pub frames: &'a [Frame],
}

/// A long-form recording of one vehicle as a batch (both bogies' rows, the
/// first bogie's first).
pub fn long_batch(
    vehicle_id: &str,
    bogies: &[BogieRecord<'_>],
) -> Result<RecordBatch, RecordingError> {
    let n: usize = bogies.iter().map(|b| b.frames.len()).sum();
    let mut bogie = Vec::with_capacity(n);
    let mut cols: [Vec<f64>; 5] = std::array::from_fn(|_| Vec::with_capacity(n));
    for b in bogies {
        for (t, f) in b.time_s.iter().zip(b.frames) {
            bogie.push(b.bogie.number() as i64);
            for (c, x) in cols.iter_mut().zip([
                *t,
                f.speed_mps,
                f.bounce_mps2,
                f.pitch_radps2,
                f.roll_radps2,
            ]) {
                c.push(x);
            }
        }
    }
    let mut arrays: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from(vec![vehicle_id; bogie.len()])),
        Arc::new(Int64Array::from(bogie)),
    ];
    arrays.extend(
        cols.into_iter()
            .map(|c| Arc::new(Float64Array::from(c)) as ArrayRef),
    );
    let fields: Vec<Field> = LONG_COLUMNS
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let t = match i {
                0 => DataType::Utf8,
                1 => DataType::Int64,
                _ => DataType::Float64,
            };
            Field::new(*name, t, false)
        })
        .collect();
    RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays).map_err(|e| {
        RecordingError::Parquet {
            path: PathBuf::from(format!("(the long-form batch of {vehicle_id})")),
            reason: e.to_string(),
        }
    })
}

/// Rows of numbers written to a Parquet file a batch at a time (the
/// Parquet side of [`NumberTableWriter`](crate::table::NumberTableWriter)).
pub(crate) struct NumberBatches {
    path: PathBuf,
    schema: SchemaRef,
    columns: Vec<Vec<f64>>,
    writer: ArrowWriter<File>,
}

impl std::fmt::Debug for NumberBatches {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NumberBatches")
            .field("path", &self.path)
            .field("columns", &self.columns.len())
            .finish_non_exhaustive()
    }
}

impl NumberBatches {
    /// Creates `path` with the columns `names` (all `Float64`).
    pub(crate) fn create(path: &Path, names: &[String]) -> Result<Self, RecordingError> {
        let schema: SchemaRef = Arc::new(Schema::new(
            names
                .iter()
                .map(|n| Field::new(n, DataType::Float64, false))
                .collect::<Vec<_>>(),
        ));
        let file = File::create(path).map_err(|source| RecordingError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let writer =
            ArrowWriter::try_new(file, schema.clone(), None).map_err(|e| parquet_err(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            columns: vec![Vec::with_capacity(BATCH_ROWS); names.len()],
            schema,
            writer,
        })
    }

    /// Appends a row (its width checked by the caller).
    pub(crate) fn push(&mut self, row: &[f64]) -> Result<(), RecordingError> {
        for (c, x) in self.columns.iter_mut().zip(row) {
            c.push(*x);
        }
        if self.columns[0].len() >= BATCH_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), RecordingError> {
        if self.columns.first().is_none_or(Vec::is_empty) {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = self
            .columns
            .iter_mut()
            .map(|c| Arc::new(Float64Array::from(std::mem::take(c))) as ArrayRef)
            .collect();
        let batch = RecordBatch::try_new(self.schema.clone(), arrays)
            .map_err(|e| parquet_err(&self.path, e))?;
        self.writer
            .write(&batch)
            .map_err(|e| parquet_err(&self.path, e))
    }

    /// Writes what is left and closes the file.
    pub(crate) fn finish(mut self) -> Result<(), RecordingError> {
        self.flush()?;
        self.writer
            .close()
            .map_err(|e| parquet_err(&self.path, e))?;
        Ok(())
    }
}
