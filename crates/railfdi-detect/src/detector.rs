//! The `Detector` trait shared by every detector, built-in or not, and the
//! indicator series its batch form returns.

use crate::builtin::DetectorSpec;
use crate::config::{Frame, Timing};
use crate::error::DetectError;

/// A fault detector: frames in, named indicators out.
///
/// Contract: [`Detector::push`] takes one frame, does no allocation, and
/// returns the indicator vector (in the order of
/// [`Detector::indicator_names`]) once its window is full, `None` before.
/// A frame it cannot use (non-finite value, unusable speed) returns an
/// error and is treated as a gap: the detector restarts its windows, so no
/// window ever mixes data across the gap, and counts the frame.
/// [`Detector::run`] is the batch form. [`Detector::timing`] says what one
/// indicator row covers, so calibration, isolation and the alarm monitor
/// never assume a window. A detector defined outside this crate can reuse
/// the built-ins' input stage ([`crate::InputStage`]).
pub trait Detector {
    /// Short name, e.g. `ccf_coefficient`.
    fn name(&self) -> &str;

    /// Names of the indicators, e.g. `ccf_bp_lag0`, `rv_fl`.
    fn indicator_names(&self) -> &[String];

    /// The detector's clock: sample rate and window.
    fn timing(&self) -> Timing;

    /// Sample rate of the frames, Hz.
    fn sample_rate_hz(&self) -> f64 {
        self.timing().sample_rate_hz
    }

    /// What rebuilds this detector (kind and configuration), for the
    /// built-ins; `None` for a detector defined elsewhere, which a stored
    /// calibration then cannot rebuild by itself.
    fn spec(&self) -> Option<DetectorSpec> {
        None
    }

    /// One frame in; the indicators once the window is full.
    fn push(&mut self, frame: &Frame) -> Result<Option<&[f64]>, DetectError>;

    /// Forgets all data (as after a gap).
    fn reset(&mut self);

    /// Runs over a whole record. Frames the detector cannot use are listed
    /// in [`IndicatorSeries::gaps`] with their error; nothing is dropped
    /// silently.
    fn run(&mut self, frames: &[Frame]) -> IndicatorSeries {
        let mut out = IndicatorSeries::new(self.indicator_names().to_vec(), self.timing());
        // at most a row per frame: reserved once, not grown by copying
        out.reserve_rows(frames.len());
        for (i, f) in frames.iter().enumerate() {
            match self.push(f) {
                Ok(Some(v)) => out.push_row(i, f.speed_mps, v),
                Ok(None) => {}
                Err(e) => out.gaps.push((i, e)),
            }
        }
        out.frames = frames.len();
        out
    }
}

/// Indicator vectors over a record.
#[derive(Debug, Clone, PartialEq)]
pub struct IndicatorSeries {
    /// Indicator names.
    pub names: Vec<String>,
    /// The timing of the detector that made it.
    pub timing: Timing,
    /// Frame index of each row.
    pub index: Vec<usize>,
    /// Vehicle speed at each row (the speed of its frame), m/s; what the
    /// speed-scheduled baselines of [`crate::sequential`] look up.
    pub speed_mps: Vec<f64>,
    /// Rows, row-major: `values[row * names.len() + i]`.
    pub values: Vec<f64>,
    /// Frames rejected, with the reason.
    pub gaps: Vec<(usize, DetectError)>,
    /// Frames offered.
    pub frames: usize,
}

impl IndicatorSeries {
    /// An empty series of a detector with `timing`.
    pub fn new(names: Vec<String>, timing: Timing) -> Self {
        Self {
            names,
            timing,
            index: Vec::new(),
            speed_mps: Vec::new(),
            values: Vec::new(),
            gaps: Vec::new(),
            frames: 0,
        }
    }

    /// Makes room for `rows` more rows.
    pub fn reserve_rows(&mut self, rows: usize) {
        self.index.reserve(rows);
        self.speed_mps.reserve(rows);
        self.values.reserve(rows * self.names.len());
    }

    /// Sample rate of the frames, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.timing.sample_rate_hz
    }

    /// Appends a row: the frame it belongs to, that frame's speed, the
    /// indicator vector (as long as the names).
    pub fn push_row(&mut self, frame: usize, speed_mps: f64, values: &[f64]) {
        debug_assert_eq!(values.len(), self.names.len());
        self.index.push(frame);
        self.speed_mps.push(speed_mps);
        self.values.extend_from_slice(values);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.index.len()
    }

    /// `true` without rows.
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &[f64] {
        let n = self.names.len();
        &self.values[r * n..(r + 1) * n]
    }

    /// Time of row `r`, s.
    pub fn time_s(&self, r: usize) -> f64 {
        self.index[r] as f64 / self.timing.sample_rate_hz
    }

    /// One indicator over all rows, by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some((0..self.len()).map(|r| self.row(r)[i]).collect())
    }

    /// Appends the rows (and gaps) of `other`, a series of the same
    /// indicators, e.g. to pool healthy runs for a calibration. Frame
    /// indices of `other` are shifted past this series' frames.
    pub fn append(&mut self, other: &IndicatorSeries) -> Result<(), DetectError> {
        if other.names != self.names || other.timing != self.timing {
            return Err(DetectError::Indicators {
                what: "appending a series of other indicators or timing".into(),
            });
        }
        let shift = self.frames;
        self.index.extend(other.index.iter().map(|i| i + shift));
        self.speed_mps.extend_from_slice(&other.speed_mps);
        self.values.extend_from_slice(&other.values);
        self.gaps
            .extend(other.gaps.iter().map(|(i, e)| (i + shift, e.clone())));
        self.frames += other.frames;
        Ok(())
    }

    /// Mean indicator vector over the rows whose time is in
    /// `[from_s, to_s)`, and how many rows that was.
    pub fn mean_between(&self, from_s: f64, to_s: f64) -> (Vec<f64>, usize) {
        let n = self.names.len();
        let mut sum = vec![0.0; n];
        let mut rows = 0;
        for r in 0..self.len() {
            let t = self.time_s(r);
            if t >= from_s && t < to_s {
                for (s, v) in sum.iter_mut().zip(self.row(r)) {
                    *s += v;
                }
                rows += 1;
            }
        }
        if rows > 0 {
            sum.iter_mut().for_each(|s| *s /= rows as f64);
        }
        (sum, rows)
    }
}

/// Mean and (population) variance of each indicator over the rows from
/// `from_s` on, and the row count.
pub(crate) fn moments_after(series: &IndicatorSeries, from_s: f64) -> (Vec<f64>, Vec<f64>, usize) {
    let (mean, rows) = series.mean_between(from_s, f64::INFINITY);
    let mut var = vec![0.0; series.names.len()];
    for r in 0..series.len() {
        if series.time_s(r) >= from_s {
            for ((v, x), m) in var.iter_mut().zip(series.row(r)).zip(&mean) {
                *v += (x - m) * (x - m);
            }
        }
    }
    if rows > 0 {
        var.iter_mut().for_each(|v| *v /= rows as f64);
    }
    (mean, var, rows)
}
