//! The tables a run writes: every event of each bogie, one record per
//! event, and a summary per bogie with what to do. `railfdi detect
//! --events/--summary` and the fleet job write the same columns, as
//! CSV or Parquet ([`Table::write`]).

use railfdi_core::{Bogie, Corner};
use railfdi_detect::monitor::Finding;
use railfdi_detect::pipeline::{Event, Summary};

use crate::table::{Column, Table};

/// One event of one bogie.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetEvent {
    /// The vehicle.
    pub vehicle_id: String,
    /// The bogie, 1 or 2; 0 for a `finding` about the whole vehicle
    /// (no alarm, or no single damper fits).
    pub bogie: i64,
    /// `alarm`, `cleared`, `dropout`, `rejected`, `speed_out_of_range`,
    /// `speed_in_range`, `estimate`, and `finding`: the vehicle's
    /// [`Finding`] at the end of its recordings.
    pub kind: String,
    /// Time, s.
    pub time_s: f64,
    /// Alarms and clearances: the statistic.
    pub statistic: Option<f64>,
    /// Alarms: the threshold.
    pub threshold: Option<f64>,
    /// Alarms and speed events: the speed, m/s.
    pub speed_mps: Option<f64>,
    /// Per-window alarms: the indicator with the largest deviation.
    pub indicator: Option<String>,
    /// Sequential alarms: the estimated onset, s; findings: the first
    /// alarm's time (none when no bogie alarmed).
    pub onset_s: Option<f64>,
    /// GLR alarms, estimates and findings: the most likely damper.
    pub damper: Option<String>,
    /// GLR alarms, estimates and findings: its remaining damping fraction.
    pub remaining: Option<f64>,
    /// Dropouts and rejected samples: what happened; estimates: the
    /// remaining damping's 95 % interval and the rows behind it.
    pub detail: Option<String>,
}

/// What one bogie's recording gave.
#[derive(Debug, Clone, PartialEq)]
pub struct BogieSummary {
    /// The vehicle.
    pub vehicle_id: String,
    /// The bogie, 1 or 2.
    pub bogie: i64,
    /// Samples read.
    pub samples: i64,
    /// Indicator rows.
    pub rows: i64,
    /// Hours of recording (last time less first).
    pub hours: f64,
    /// Alarms raised.
    pub alarms: i64,
    /// Time of the first alarm, s.
    pub first_alarm_s: Option<f64>,
    /// Dropouts in the timestamps.
    pub dropouts: i64,
    /// Samples the detector rejected.
    pub rejected: i64,
    /// The damper isolated after the first alarm.
    pub damper: Option<String>,
    /// Its remaining damping fraction.
    pub remaining: Option<f64>,
    /// How the damper was found.
    pub detail: Option<String>,
}

impl FleetEvent {
    /// An event of `kind` with every optional field empty.
    fn bare(vehicle_id: &str, bogie: i64, kind: &str, time_s: f64) -> Self {
        FleetEvent {
            vehicle_id: vehicle_id.to_string(),
            bogie,
            kind: kind.to_string(),
            time_s,
            statistic: None,
            threshold: None,
            speed_mps: None,
            indicator: None,
            onset_s: None,
            damper: None,
            remaining: None,
            detail: None,
        }
    }

    /// The record of a pipeline event of `vehicle_id`'s `bogie`, raised by
    /// the sample at `sample_time_s`.
    pub fn new(vehicle_id: &str, bogie: i64, e: &Event, sample_time_s: f64) -> Self {
        let mut r = Self::bare(vehicle_id, bogie, e.kind(), sample_time_s);
        match e {
            Event::Dropout { gap } => {
                r.time_s = gap.to_s;
                r.detail = Some(format!(
                    "no samples from {} s to {} s ({} frames missing)",
                    gap.from_s, gap.to_s, gap.missing
                ));
            }
            Event::Rejected { error } => r.detail = Some(error.to_string()),
            Event::Alarm(a) => {
                r.time_s = a.time_s;
                r.statistic = Some(a.statistic);
                r.threshold = Some(a.threshold);
                r.speed_mps = Some(a.speed_mps);
                r.indicator = a.indicator.clone();
                r.onset_s = a.onset_s;
                if a.onset_s.is_some() {
                    r.detail = Some(
                        if a.speed_predicted {
                            "healthy baseline at this speed predicted from the vehicle model"
                        } else {
                            "healthy baseline at this speed recorded"
                        }
                        .into(),
                    );
                }
                if let Some((corner, remaining)) = a.fault {
                    r.damper = Some(corner.to_string());
                    r.remaining = Some(remaining);
                }
            }
            Event::Cleared { time_s, statistic } => {
                r.time_s = *time_s;
                r.statistic = Some(*statistic);
            }
            Event::SpeedOutOfRange { time_s, speed_mps }
            | Event::SpeedInRange { time_s, speed_mps } => {
                r.time_s = *time_s;
                r.speed_mps = Some(*speed_mps);
            }
            Event::Transient {
                time_s,
                blocks,
                unexplained,
            } => {
                r.time_s = *time_s;
                r.statistic = Some(*unexplained);
                r.detail = Some(format!(
                    "{blocks} block(s) no damper hypothesis explains, left out of the statistic"
                ));
            }
            Event::Estimate { time_s, isolation } => {
                r.time_s = *time_s;
                r.damper = Some(isolation.isolation.corner.to_string());
                r.remaining = Some(isolation.isolation.remaining);
                let (lo, hi) = isolation.remaining_interval;
                r.detail = Some(format!(
                    "remaining {lo:.2}-{hi:.2} (95 %) from {} rows after {} s",
                    isolation.rows, isolation.from_s
                ));
            }
        }
        r
    }

    /// The record of `vehicle_id`'s [`Finding`] at the end of its
    /// recordings (`time_s`, the last sample's): kind `finding`, the bogie
    /// that alarmed (0 when none or both did), its damper, remaining
    /// damping and 95 % interval, and in `detail` what was found.
    pub fn finding(vehicle_id: &str, finding: &Finding, time_s: f64) -> Self {
        let mut r = Self::bare(vehicle_id, 0, "finding", time_s);
        match finding {
            Finding::Healthy => r.detail = Some("no alarm on any monitored bogie".into()),
            Finding::Alarm {
                bogie,
                time_s: alarm_s,
                isolation,
            } => {
                r.bogie = i64::from(bogie.number());
                r.onset_s = Some(*alarm_s);
                r.detail = Some(match isolation {
                    Some((damper, found)) => {
                        r.damper = Some(damper.corner.to_string());
                        r.remaining = Some(found.isolation.remaining);
                        let (lo, hi) = found.remaining_interval;
                        format!(
                            "alarm at {alarm_s:.1} s on the {bogie} bogie: the {} damper, remaining {:.2} ({lo:.2}-{hi:.2}, 95 %) from {} rows after {:.1} s",
                            damper.corner, found.isolation.remaining, found.rows, found.from_s
                        )
                    }
                    None => format!("alarm at {alarm_s:.1} s on the {bogie} bogie; not isolated"),
                });
            }
            Finding::NoSingleDamper { times_s } => {
                r.onset_s = Some(times_s[0].min(times_s[1]));
                r.detail = Some(format!(
                    "both bogies alarmed ({} at {:.1} s, {} at {:.1} s): no single damper fits",
                    Bogie::Leading,
                    times_s[0],
                    Bogie::Trailing,
                    times_s[1]
                ));
            }
        }
        r
    }
}

/// Turns a bogie's pipeline events into table records, as both the fleet
/// job and `railfdi detect --events` write them: one `rejected` record per
/// stretch of rejected samples (all are counted in the summary), and the
/// GLR's naming at the first alarm kept for the summary.
#[derive(Debug, Clone)]
pub struct EventRecorder {
    vehicle_id: String,
    bogie: i64,
    rejecting: bool,
    first_alarm_fault: Option<Option<(Corner, f64)>>,
}

impl EventRecorder {
    /// A recorder for `vehicle_id`'s `bogie` (1 or 2).
    pub fn new(vehicle_id: &str, bogie: i64) -> Self {
        Self {
            vehicle_id: vehicle_id.to_string(),
            bogie,
            rejecting: false,
            first_alarm_fault: None,
        }
    }

    /// Records the events one sample (at `sample_time_s`) raised.
    pub fn record(
        &mut self,
        events: &[Event],
        sample_time_s: f64,
        mut out: impl FnMut(FleetEvent),
    ) {
        let mut rejected = false;
        for e in events {
            match e {
                Event::Rejected { .. } => {
                    rejected = true;
                    if self.rejecting {
                        continue;
                    }
                }
                Event::Alarm(a) if self.first_alarm_fault.is_none() => {
                    self.first_alarm_fault = Some(a.fault);
                }
                _ => {}
            }
            out(FleetEvent::new(
                &self.vehicle_id,
                self.bogie,
                e,
                sample_time_s,
            ));
        }
        self.rejecting = rejected;
    }

    /// The bogie's summary from its pipeline's.
    pub fn summary(&self, s: &Summary) -> BogieSummary {
        BogieSummary::new(
            &self.vehicle_id,
            self.bogie,
            s,
            self.first_alarm_fault.flatten(),
        )
    }
}

impl BogieSummary {
    /// The summary of `vehicle_id`'s `bogie` from its pipeline's summary;
    /// the damper is the isolation after the first alarm, else
    /// `glr_fault`, the GLR's naming at the first alarm.
    pub fn new(
        vehicle_id: &str,
        bogie: i64,
        s: &Summary,
        glr_fault: Option<(Corner, f64)>,
    ) -> Self {
        let (damper, remaining, detail) = match (s.isolation, glr_fault) {
            (Some(iso), _) => (
                Some(iso.isolation.corner.to_string()),
                Some(iso.isolation.remaining),
                Some(format!(
                    "isolated from {} rows after {:.1} s",
                    iso.rows, iso.from_s
                )),
            ),
            (None, Some((corner, remaining))) => (
                Some(corner.to_string()),
                Some(remaining),
                Some("named by the GLR at the first alarm".to_string()),
            ),
            (None, None) => (None, None, None),
        };
        BogieSummary {
            vehicle_id: vehicle_id.to_string(),
            bogie,
            samples: s.samples as i64,
            rows: s.rows as i64,
            hours: s.span_s.map_or(0.0, |(a, b)| (b - a) / 3600.0),
            alarms: s.alarms as i64,
            first_alarm_s: s.first_alarm_s,
            dropouts: s.dropouts as i64,
            rejected: s.rejected as i64,
            damper,
            remaining,
            detail,
        }
    }

    /// This bogie's summary as the vehicle's `finding` has it: when both
    /// bogies alarmed no single damper fits, so neither bogie's own
    /// isolation is its answer and the verdict is to inspect.
    pub fn with_finding(mut self, finding: &Finding) -> Self {
        if let Finding::NoSingleDamper { .. } = finding {
            if self.alarms > 0 {
                self.damper = None;
                self.remaining = None;
                self.detail = Some("both bogies alarmed: no single damper fits".into());
            }
        }
        self
    }

    /// What to do: `change the <damper> damper (about N % left)`,
    /// `inspect` (an alarm without isolation, or both bogies alarmed) or
    /// `ok`.
    pub fn verdict(&self) -> String {
        match (self.alarms, &self.damper, self.remaining) {
            (0, _, _) => "ok".into(),
            (_, Some(d), Some(r)) => {
                format!("change the {d} damper (about {:.0} % left)", 100.0 * r)
            }
            // an alarm without a damper has a detail only when the
            // vehicle's finding set one (both bogies alarmed)
            _ => format!(
                "inspect ({})",
                self.detail.as_deref().unwrap_or("alarm without isolation")
            ),
        }
    }
}

/// The job's result.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FleetReport {
    /// Every event, by vehicle, bogie and time.
    pub events: Vec<FleetEvent>,
    /// One summary per bogie, by vehicle and bogie.
    pub summaries: Vec<BogieSummary>,
}

impl FleetReport {
    /// Each vehicle's `finding` event.
    pub fn findings(&self) -> impl Iterator<Item = &FleetEvent> {
        self.events.iter().filter(|e| e.kind == "finding")
    }

    /// The events as a table: `vehicle_id, bogie, event, time_s,
    /// statistic, threshold, speed_mps, indicator, onset_s, damper,
    /// remaining, detail` (the fields of [`FleetEvent`]).
    pub fn events_table(&self) -> Table {
        let e = &self.events;
        let text =
            |f: &dyn Fn(&FleetEvent) -> Option<String>| Column::Text(e.iter().map(f).collect());
        let number =
            |f: &dyn Fn(&FleetEvent) -> Option<f64>| Column::Number(e.iter().map(f).collect());
        Table::new(vec![
            ("vehicle_id", text(&|x| Some(x.vehicle_id.clone()))),
            (
                "bogie",
                Column::Integer(e.iter().map(|x| x.bogie).collect()),
            ),
            ("event", text(&|x| Some(x.kind.clone()))),
            ("time_s", number(&|x| Some(x.time_s))),
            ("statistic", number(&|x| x.statistic)),
            ("threshold", number(&|x| x.threshold)),
            ("speed_mps", number(&|x| x.speed_mps)),
            ("indicator", text(&|x| x.indicator.clone())),
            ("onset_s", number(&|x| x.onset_s)),
            ("damper", text(&|x| x.damper.clone())),
            ("remaining", number(&|x| x.remaining)),
            ("detail", text(&|x| x.detail.clone())),
        ])
        .unwrap_or_else(|_| unreachable!("every column has a row per event"))
    }

    /// The summaries as a table (the fields of [`BogieSummary`] and the
    /// verdict).
    pub fn summary_table(&self) -> Table {
        let s = &self.summaries;
        let text =
            |f: &dyn Fn(&BogieSummary) -> Option<String>| Column::Text(s.iter().map(f).collect());
        let number =
            |f: &dyn Fn(&BogieSummary) -> Option<f64>| Column::Number(s.iter().map(f).collect());
        let integer = |f: &dyn Fn(&BogieSummary) -> i64| Column::Integer(s.iter().map(f).collect());
        Table::new(vec![
            ("vehicle_id", text(&|x| Some(x.vehicle_id.clone()))),
            ("bogie", integer(&|x| x.bogie)),
            ("samples", integer(&|x| x.samples)),
            ("rows", integer(&|x| x.rows)),
            ("hours", number(&|x| Some(x.hours))),
            ("alarms", integer(&|x| x.alarms)),
            ("first_alarm_s", number(&|x| x.first_alarm_s)),
            ("dropouts", integer(&|x| x.dropouts)),
            ("rejected", integer(&|x| x.rejected)),
            ("damper", text(&|x| x.damper.clone())),
            ("remaining", number(&|x| x.remaining)),
            ("verdict", text(&|x| Some(x.verdict()))),
        ])
        .unwrap_or_else(|_| unreachable!("every column has a row per summary"))
    }
}
