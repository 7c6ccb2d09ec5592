//! `railfdi_events`, the vehicle's monitor as a DataFusion user-defined
//! window function.
//!
//! ```sql
//! railfdi_events(vehicle_id, bogie, time_s, speed_mps, bounce, pitch, roll)
//!     OVER (PARTITION BY vehicle_id ORDER BY bogie, time_s)
//! ```
//!
//! The engine sorts each vehicle's partition by bogie and time and hands
//! it to one evaluator, which looks up the vehicle's calibration and runs
//! its [`Monitor`] over the rows in order, every bogie's rows through its
//! own pipeline, as `railfdi detect` runs one file. The value at a row is
//! the list of events the row caused (NULL for none);
//! the partition's last row also carries a `summary` event per bogie
//! (samples, rows, alarms, dropouts and the isolation after the first
//! alarm, at that bogie's last time) and the vehicle's `finding` ([`FleetEvent::finding`]: the damper among all the
//! vehicle's monitored dampers, or that no single damper fits). Each event
//! carries its own bogie (0 for a finding about the whole vehicle).

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

use datafusion::arrow::array::{
    Array, ArrayRef, AsArray, Float64Array, Int64Array, ListArray, StringArray, StructArray,
};
use datafusion::arrow::buffer::{NullBuffer, OffsetBuffer};
use datafusion::arrow::compute::cast;
use datafusion::arrow::datatypes::{DataType, Field, FieldRef, Fields};
use datafusion::error::{DataFusionError, Result};
use datafusion::logical_expr::function::{PartitionEvaluatorArgs, WindowUDFFieldArgs};
use datafusion::logical_expr::{PartitionEvaluator, Signature, Volatility, WindowUDFImpl};
use railfdi_core::Bogie;
use railfdi_detect::{Frame, Monitor, VehicleCalibration};

use crate::error::FleetError;
use railfdi_recording::{BogieSummary, EventRecorder, FleetEvent};

/// Each vehicle's calibration (one or both bogies) by `vehicle_id`.
pub type Calibrations = HashMap<String, Arc<VehicleCalibration>>;

/// The name of the function in SQL.
pub const NAME: &str = "railfdi_events";

/// The fields of one event, in order: `kind, bogie, time_s, statistic,
/// threshold, speed_mps, indicator, onset_s, damper, remaining, detail`,
/// then the summary's `samples, rows, alarms, dropouts, rejected,
/// first_alarm_s, hours` (the fields of [`FleetEvent`] and
/// [`BogieSummary`]).
pub fn event_fields() -> Fields {
    let f = |n: &str, t: DataType| Field::new(n, t, n != "kind" && n != "bogie");
    Fields::from(vec![
        f("kind", DataType::Utf8),
        f("bogie", DataType::Int64),
        f("time_s", DataType::Float64),
        f("statistic", DataType::Float64),
        f("threshold", DataType::Float64),
        f("speed_mps", DataType::Float64),
        f("indicator", DataType::Utf8),
        f("onset_s", DataType::Float64),
        f("damper", DataType::Utf8),
        f("remaining", DataType::Float64),
        f("detail", DataType::Utf8),
        f("samples", DataType::Int64),
        f("rows", DataType::Int64),
        f("alarms", DataType::Int64),
        f("dropouts", DataType::Int64),
        f("rejected", DataType::Int64),
        f("first_alarm_s", DataType::Float64),
        f("hours", DataType::Float64),
    ])
}

/// The type of the function's value: a list of event structs.
pub fn events_type() -> DataType {
    DataType::List(Arc::new(Field::new(
        "item",
        DataType::Struct(event_fields()),
        true,
    )))
}

/// The window function, holding the fleet's calibrations.
#[derive(Debug)]
pub struct EventsFunction {
    signature: Signature,
    calibrations: Arc<Calibrations>,
}

impl EventsFunction {
    /// The function with these calibrations.
    pub fn new(calibrations: Arc<Calibrations>) -> Self {
        Self {
            signature: Signature::any(7, Volatility::Immutable),
            calibrations,
        }
    }
}

impl PartialEq for EventsFunction {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.calibrations, &other.calibrations)
    }
}

impl Eq for EventsFunction {}

impl Hash for EventsFunction {
    fn hash<H: Hasher>(&self, state: &mut H) {
        NAME.hash(state);
        (Arc::as_ptr(&self.calibrations) as usize).hash(state);
    }
}

impl WindowUDFImpl for EventsFunction {
    fn name(&self) -> &str {
        NAME
    }

    fn signature(&self) -> &Signature {
        &self.signature
    }

    fn partition_evaluator(
        &self,
        _args: PartitionEvaluatorArgs,
    ) -> Result<Box<dyn PartitionEvaluator>> {
        Ok(Box::new(EventsEvaluator {
            calibrations: self.calibrations.clone(),
        }))
    }

    fn field(&self, field_args: WindowUDFFieldArgs) -> Result<FieldRef> {
        Ok(Arc::new(Field::new(field_args.name(), events_type(), true)))
    }
}

/// One partition's evaluator.
#[derive(Debug)]
struct EventsEvaluator {
    calibrations: Arc<Calibrations>,
}

fn exec(e: FleetError) -> DataFusionError {
    DataFusionError::Execution(e.to_string())
}

/// Columns of the events being built.
#[derive(Debug, Default)]
struct Columns {
    kind: Vec<String>,
    bogie: Vec<i64>,
    time_s: Vec<Option<f64>>,
    statistic: Vec<Option<f64>>,
    threshold: Vec<Option<f64>>,
    speed_mps: Vec<Option<f64>>,
    indicator: Vec<Option<String>>,
    onset_s: Vec<Option<f64>>,
    damper: Vec<Option<String>>,
    remaining: Vec<Option<f64>>,
    detail: Vec<Option<String>>,
    /// samples, rows, alarms, dropouts, rejected
    counts: [Vec<Option<i64>>; 5],
    /// first_alarm_s, hours
    times: [Vec<Option<f64>>; 2],
}

impl Columns {
    fn len(&self) -> usize {
        self.kind.len()
    }

    fn push(&mut self, e: FleetEvent) {
        self.kind.push(e.kind);
        self.bogie.push(e.bogie);
        self.time_s.push(Some(e.time_s));
        self.statistic.push(e.statistic);
        self.threshold.push(e.threshold);
        self.speed_mps.push(e.speed_mps);
        self.indicator.push(e.indicator);
        self.onset_s.push(e.onset_s);
        self.damper.push(e.damper);
        self.remaining.push(e.remaining);
        self.detail.push(e.detail);
        self.counts.iter_mut().for_each(|c| c.push(None));
        self.times.iter_mut().for_each(|c| c.push(None));
    }

    fn summary(&mut self, s: BogieSummary, time_s: f64) {
        self.kind.push("summary".into());
        self.bogie.push(s.bogie);
        self.time_s.push(Some(time_s));
        for v in [
            &mut self.statistic,
            &mut self.threshold,
            &mut self.speed_mps,
            &mut self.onset_s,
        ] {
            v.push(None);
        }
        self.indicator.push(None);
        self.damper.push(s.damper);
        self.remaining.push(s.remaining);
        self.detail.push(s.detail);
        let counts = [s.samples, s.rows, s.alarms, s.dropouts, s.rejected];
        for (c, v) in self.counts.iter_mut().zip(counts) {
            c.push(Some(v));
        }
        self.times[0].push(s.first_alarm_s);
        self.times[1].push(Some(s.hours));
    }

    fn into_struct(self) -> Result<StructArray> {
        let f64s = |v: Vec<Option<f64>>| Arc::new(Float64Array::from(v)) as ArrayRef;
        let strs = |v: Vec<Option<String>>| Arc::new(StringArray::from(v)) as ArrayRef;
        let mut arrays: Vec<ArrayRef> = vec![
            Arc::new(StringArray::from(self.kind)),
            Arc::new(Int64Array::from(self.bogie)),
            f64s(self.time_s),
            f64s(self.statistic),
            f64s(self.threshold),
            f64s(self.speed_mps),
            strs(self.indicator),
            f64s(self.onset_s),
            strs(self.damper),
            f64s(self.remaining),
            strs(self.detail),
        ];
        arrays.extend(
            self.counts
                .into_iter()
                .map(|c| Arc::new(Int64Array::from(c)) as ArrayRef),
        );
        arrays.extend(self.times.into_iter().map(f64s));
        Ok(StructArray::try_new(event_fields(), arrays, None)?)
    }
}

/// One bogie's rows as they are read: its recorder and its last time.
#[derive(Debug)]
struct Reading {
    bogie: Bogie,
    recorder: EventRecorder,
    last_s: f64,
}

impl Reading {
    fn number(&self) -> i64 {
        i64::from(self.bogie.number())
    }
}

fn float_column(values: &[ArrayRef], k: usize) -> Result<Float64Array> {
    Ok(cast(&values[k], &DataType::Float64)?.as_primitive().clone())
}

impl PartitionEvaluator for EventsEvaluator {
    fn evaluate_all(&mut self, values: &[ArrayRef], num_rows: usize) -> Result<ArrayRef> {
        if values.len() != 7 {
            return Err(DataFusionError::Plan(format!(
                "{NAME} takes 7 arguments (vehicle_id, bogie, time_s, speed_mps, bounce, pitch, roll), got {}",
                values.len()
            )));
        }
        let mut offsets = vec![0i32];
        let mut valid = Vec::with_capacity(num_rows);
        let mut columns = Columns::default();
        if num_rows == 0 {
            let list = ListArray::try_new(
                Arc::new(Field::new("item", DataType::Struct(event_fields()), true)),
                OffsetBuffer::new(offsets.into()),
                Arc::new(columns.into_struct()?),
                None,
            )?;
            return Ok(Arc::new(list));
        }
        let vehicles = cast(&values[0], &DataType::Utf8)?;
        let vehicles: &StringArray = vehicles.as_string();
        let bogies = cast(&values[1], &DataType::Int64)?;
        let bogies: &Int64Array = bogies.as_primitive();
        if vehicles.is_null(0) {
            return Err(DataFusionError::Execution(
                "a recording row without vehicle_id".into(),
            ));
        }
        let vehicle_id = vehicles.value(0).to_string();
        let calibration = self.calibrations.get(&vehicle_id).ok_or_else(|| {
            let mut known: Vec<String> = self
                .calibrations
                .keys()
                .take(6)
                .map(|v| format!("`{v}`"))
                .collect();
            known.sort();
            if self.calibrations.len() > 6 {
                known.push(format!("… {} in all", self.calibrations.len()));
            }
            exec(FleetError::MissingCalibration {
                vehicle_id: vehicle_id.clone(),
                known: if known.is_empty() {
                    "none".into()
                } else {
                    known.join(", ")
                },
            })
        })?;
        let mut monitor = Monitor::new(calibration).map_err(|source| {
            exec(FleetError::Detect {
                vehicle_id: vehicle_id.clone(),
                bogie: 0,
                time_s: f64::NAN,
                source,
            })
        })?;
        let cols: Vec<Float64Array> = (2..7)
            .map(|k| float_column(values, k))
            .collect::<Result<_>>()?;
        let mut events = Vec::new();
        // the bogie being read, and the bogies read
        let mut current: Option<Reading> = None;
        let mut finished: Vec<Reading> = Vec::new();
        for r in 0..num_rows {
            if bogies.is_null(r) {
                return Err(DataFusionError::Execution(format!(
                    "vehicle `{vehicle_id}`: a row without bogie (after {r} rows)"
                )));
            }
            let number = bogies.value(r);
            let before = columns.len();
            if current.as_ref().is_none_or(|c| c.number() != number) {
                if let Some(done) = current.take() {
                    finished.push(done);
                }
                if finished.iter().any(|c| c.number() == number) {
                    return Err(DataFusionError::Execution(format!(
                        "vehicle `{vehicle_id}` bogie {number}: rows not ordered by bogie"
                    )));
                }
                let Some(bogie) = Bogie::from_number(number) else {
                    return Err(exec(FleetError::Calibration {
                        vehicle_id,
                        bogie: number,
                        reason: "a bogie is 1 (leading) or 2 (trailing)".into(),
                    }));
                };
                if calibration.bogie(bogie).is_none() {
                    return Err(exec(FleetError::Calibration {
                        vehicle_id,
                        bogie: number,
                        reason: format!(
                            "the vehicle's calibration has no {bogie} bogie (it has the {})",
                            calibration
                                .bogies()
                                .iter()
                                .map(|c| c.bogie().to_string())
                                .collect::<Vec<_>>()
                                .join(" and ")
                        ),
                    }));
                }
                current = Some(Reading {
                    bogie,
                    recorder: EventRecorder::new(&vehicle_id, number),
                    last_s: f64::NAN,
                });
            }
            let Some(reading) = current.as_mut() else {
                unreachable!("a bogie is being read")
            };
            let mut v = [f64::NAN; 5];
            for (k, c) in cols.iter().enumerate() {
                if !c.is_null(r) {
                    v[k] = c.value(r);
                }
            }
            if !v[0].is_finite() {
                return Err(DataFusionError::Execution(format!(
                    "vehicle `{vehicle_id}` bogie {number}: a row with {} time_s (after {} rows)",
                    if cols[0].is_null(r) {
                        "a null"
                    } else {
                        "a non-finite"
                    },
                    r
                )));
            }
            let frame = Frame {
                speed_mps: v[1],
                bounce_mps2: v[2],
                pitch_radps2: v[3],
                roll_radps2: v[4],
            };
            events.clear();
            monitor
                .push(reading.bogie, v[0], &frame, &mut events)
                .map_err(|source| {
                    exec(FleetError::Detect {
                        vehicle_id: vehicle_id.clone(),
                        bogie: number,
                        time_s: v[0],
                        source,
                    })
                })?;
            reading.last_s = v[0];
            reading.recorder.record(&events, v[0], |e| columns.push(e));
            if r + 1 == num_rows {
                finished.extend(current.take());
                let finding = monitor.finding();
                for read in &finished {
                    if let Some(pipeline) = monitor.pipeline(read.bogie) {
                        let summary = read.recorder.summary(&pipeline.summary());
                        columns.summary(summary.with_finding(&finding), read.last_s);
                    }
                }
                let end_s = finished.iter().map(|c| c.last_s).fold(f64::MIN, f64::max);
                columns.push(FleetEvent::finding(&vehicle_id, &finding, end_s));
            }
            let added = columns.len() - before;
            valid.push(added > 0);
            offsets.push(columns.len() as i32);
        }
        let list = ListArray::try_new(
            Arc::new(Field::new("item", DataType::Struct(event_fields()), true)),
            OffsetBuffer::new(offsets.into()),
            Arc::new(columns.into_struct()?),
            Some(NullBuffer::from(valid)),
        )?;
        Ok(Arc::new(list))
    }
}
