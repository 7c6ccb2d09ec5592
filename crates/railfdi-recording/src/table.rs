//! Tables as columns of text, integers or numbers, written as CSV or (with
//! the `parquet` feature) Parquet by the file's name: the events and
//! summaries of a run, and indicator rows as they come.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::RecordingError;
use crate::forms::is_parquet;

/// One column of a [`Table`].
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Text, `None` for a null.
    Text(Vec<Option<String>>),
    /// Integers.
    Integer(Vec<i64>),
    /// Numbers, `None` for a null.
    Number(Vec<Option<f64>>),
}

impl Column {
    /// Its rows.
    pub fn len(&self) -> usize {
        match self {
            Column::Text(v) => v.len(),
            Column::Integer(v) => v.len(),
            Column::Number(v) => v.len(),
        }
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `i` as a CSV cell: text as it is, numbers in Rust's shortest
    /// round-trip form (`{:?}`: `1.0`, `0.1`, `1e-7`), a null empty.
    fn cell(&self, i: usize) -> String {
        match self {
            Column::Text(v) => v[i].clone().unwrap_or_default(),
            Column::Integer(v) => v[i].to_string(),
            Column::Number(v) => v[i].map(|x| format!("{x:?}")).unwrap_or_default(),
        }
    }
}

/// Named columns of equal length.
///
/// ```
/// use railfdi_recording::table::{Column, Table};
/// let t = Table::new(vec![
///     ("vehicle_id", Column::Text(vec![Some("V1".into()), None])),
///     ("bogie", Column::Integer(vec![1, 2])),
///     ("remaining", Column::Number(vec![Some(0.5), None])),
/// ])?;
/// let mut csv = Vec::new();
/// t.write_csv(&mut csv)?;
/// assert_eq!(String::from_utf8(csv).unwrap(), "vehicle_id,bogie,remaining\nV1,1,0.5\n,2,\n");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    names: Vec<String>,
    columns: Vec<Column>,
}

impl Table {
    /// The table of `columns`, which must all have the same length.
    pub fn new(columns: Vec<(&str, Column)>) -> Result<Self, RecordingError> {
        let rows = columns.first().map_or(0, |(_, c)| c.len());
        if let Some((name, c)) = columns.iter().find(|(_, c)| c.len() != rows) {
            return Err(RecordingError::ColumnLength {
                column: name.to_string(),
                rows: c.len(),
                expected: rows,
            });
        }
        let (names, columns) = columns.into_iter().map(|(n, c)| (n.to_string(), c)).unzip();
        Ok(Self { names, columns })
    }

    /// The column names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The columns, in the order of the names.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Column::len)
    }

    /// Writes the table as CSV with a header.
    pub fn write_csv<W: Write>(&self, out: W) -> Result<(), csv::Error> {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(&self.names)?;
        let mut row = Vec::with_capacity(self.columns.len());
        for i in 0..self.rows() {
            row.clear();
            row.extend(self.columns.iter().map(|c| c.cell(i)));
            w.write_record(&row)?;
        }
        w.flush()?;
        Ok(())
    }

    /// Writes the table to `path`: Parquet for a `.parquet` name (with the
    /// `parquet` feature), else CSV with a header.
    pub fn write(&self, path: &Path) -> Result<(), RecordingError> {
        if is_parquet(path) {
            return write_parquet(self, path);
        }
        let file = create(path)?;
        self.write_csv(std::io::BufWriter::new(file))
            .map_err(|e| csv_write_error(path, e))
    }
}

#[cfg(feature = "parquet")]
fn write_parquet(table: &Table, path: &Path) -> Result<(), RecordingError> {
    crate::parquet::write_table(path, &to_batch(table)?)
}

#[cfg(feature = "parquet")]
/// A [`Table`] as an Arrow batch: text as `Utf8`, integers as `Int64`,
/// numbers as `Float64`, every column nullable.
pub fn to_batch(table: &Table) -> Result<arrow_array::RecordBatch, RecordingError> {
    use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
    use arrow_schema::{Field, Schema};
    use std::sync::Arc;
    let arrays: Vec<ArrayRef> = table
        .columns()
        .iter()
        .map(|c| match c {
            Column::Text(v) => Arc::new(StringArray::from(v.clone())) as ArrayRef,
            Column::Integer(v) => Arc::new(Int64Array::from(v.clone())) as ArrayRef,
            Column::Number(v) => Arc::new(Float64Array::from(v.clone())) as ArrayRef,
        })
        .collect();
    let fields: Vec<Field> = table
        .names()
        .iter()
        .zip(&arrays)
        .map(|(n, a)| Field::new(n, a.data_type().clone(), true))
        .collect();
    RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays).map_err(|e| {
        RecordingError::Parquet {
            path: PathBuf::from("(a table)"),
            reason: e.to_string(),
        }
    })
}

#[cfg(not(feature = "parquet"))]
fn write_parquet(_: &Table, path: &Path) -> Result<(), RecordingError> {
    Err(RecordingError::ParquetNotBuilt {
        path: path.to_path_buf(),
    })
}

pub(crate) fn create(path: &Path) -> Result<File, RecordingError> {
    File::create(path).map_err(|source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn csv_write_error(path: &Path, e: csv::Error) -> RecordingError {
    let reason = e.to_string();
    match e.into_kind() {
        csv::ErrorKind::Io(source) => RecordingError::Io {
            path: path.to_path_buf(),
            source,
        },
        _ => RecordingError::CsvWrite {
            path: path.to_path_buf(),
            reason,
        },
    }
}

/// Rows of numbers written to a table as they come, so memory does not
/// grow with the rows: CSV with a header, or Parquet for a `.parquet` name
/// (with the `parquet` feature, a batch at a time).
#[derive(Debug)]
pub struct NumberTableWriter {
    path: PathBuf,
    columns: usize,
    sink: Sink,
}

#[derive(Debug)]
enum Sink {
    Csv(Box<csv::Writer<std::io::BufWriter<File>>>),
    #[cfg(feature = "parquet")]
    Parquet(Box<crate::parquet::NumberBatches>),
}

impl NumberTableWriter {
    /// Creates `path` with the columns `names`.
    pub fn create(path: &Path, names: &[String]) -> Result<Self, RecordingError> {
        let sink = if is_parquet(path) {
            #[cfg(feature = "parquet")]
            {
                Sink::Parquet(Box::new(crate::parquet::NumberBatches::create(
                    path, names,
                )?))
            }
            #[cfg(not(feature = "parquet"))]
            {
                return Err(RecordingError::ParquetNotBuilt {
                    path: path.to_path_buf(),
                });
            }
        } else {
            let mut w = csv::Writer::from_writer(std::io::BufWriter::new(create(path)?));
            w.write_record(names)
                .map_err(|e| csv_write_error(path, e))?;
            Sink::Csv(Box::new(w))
        };
        Ok(Self {
            path: path.to_path_buf(),
            columns: names.len(),
            sink,
        })
    }

    /// Appends a row (as long as the names).
    pub fn push(&mut self, row: &[f64]) -> Result<(), RecordingError> {
        if row.len() != self.columns {
            return Err(RecordingError::RowWidth {
                path: self.path.clone(),
                values: row.len(),
                columns: self.columns,
            });
        }
        match &mut self.sink {
            Sink::Csv(w) => {
                for x in row {
                    w.write_field(format!("{x:?}"))
                        .map_err(|e| csv_write_error(&self.path, e))?;
                }
                w.write_record(None::<&[u8]>)
                    .map_err(|e| csv_write_error(&self.path, e))
            }
            #[cfg(feature = "parquet")]
            Sink::Parquet(w) => w.push(row),
        }
    }

    /// Writes what is left and closes the file.
    pub fn finish(self) -> Result<(), RecordingError> {
        match self.sink {
            Sink::Csv(mut w) => w.flush().map_err(|source| RecordingError::Io {
                path: self.path,
                source,
            }),
            #[cfg(feature = "parquet")]
            Sink::Parquet(w) => w.finish(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_of_other_lengths_are_refused_by_name() {
        let e = Table::new(vec![
            ("a", Column::Integer(vec![1, 2])),
            ("b", Column::Number(vec![Some(1.0)])),
        ])
        .expect_err("unequal");
        assert_eq!(e.to_string(), "table column `b` has 1 rows, the first 2");
    }

    #[test]
    fn number_rows_stream_to_csv() {
        let d = std::env::temp_dir().join(format!("railfdi-table-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("a directory");
        let path = d.join("rows.csv");
        let mut w =
            NumberTableWriter::create(&path, &["t".to_string(), "x".to_string()]).expect("made");
        w.push(&[0.0, 1.5]).expect("pushed");
        w.push(&[0.001, -2e-9]).expect("pushed");
        assert!(matches!(
            w.push(&[1.0]),
            Err(RecordingError::RowWidth {
                values: 1,
                columns: 2,
                ..
            })
        ));
        w.finish().expect("closed");
        let text = std::fs::read_to_string(&path).expect("read");
        assert_eq!(text, "t,x\n0.0,1.5\n0.001,-2e-9\n");
        std::fs::remove_dir_all(&d).expect("cleaned");
    }
}
