//! The `Detector` trait shared by every detector, built-in or not, and the
//! indicator series its batch form returns.

use crate::builtin::DetectorSpec;
use crate::config::{Frame, Timing};
use crate::error::DetectError;
use crate::set::DetectorSet;

/// What [`Detector::push`] gives for one frame: the indicators once the
/// window is full, `None` before, or why the frame was refused.
pub type PushResult<'a> = Result<Option<&'a [f64]>, DetectError>;

/// A fault detector: frames in, named indicators out.
///
/// Contract: [`Detector::push`] takes one frame, does no allocation, and
/// returns the indicator vector (in the order of
/// [`Detector::indicator_names`]) once its window is full, `None` before.
/// A frame it cannot use (non-finite value, unusable speed) returns an
/// error and is treated as a gap: the detector restarts its windows, so no
/// window ever mixes data across the gap, and counts the frame.
/// [`Detector::push_many`] takes a slice of frames with the same results
/// (a detector may override it to process frames in blocks) and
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

    /// Pushes `frames` in order and hands what [`Detector::push`] gives
    /// for each, with the frame's index in `frames`, to `each`: the same
    /// results, frame for frame, in order. The default calls `push` on
    /// each frame; a detector whose kernel gains by taking frames together
    /// overrides it (the built-in CCF detectors filter a run of frames,
    /// then keep their sums in vectors over it).
    fn push_many(&mut self, frames: &[Frame], each: &mut dyn FnMut(usize, PushResult<'_>)) {
        for (i, f) in frames.iter().enumerate() {
            each(i, self.push(f));
        }
    }

    /// Runs over a whole record. Frames the detector cannot use are listed
    /// in [`IndicatorSeries::gaps`] with their error; nothing is dropped
    /// silently.
    fn run(&mut self, frames: &[Frame]) -> IndicatorSeries {
        let mut out = IndicatorSeries::new(self.indicator_names().to_vec(), self.timing());
        // at most a row per frame: reserved once, not grown by copying
        out.reserve_rows(frames.len());
        self.push_many(frames, &mut |i, pushed| match pushed {
            Ok(Some(v)) => out.push_row(i, frames[i].speed_mps, v),
            Ok(None) => {}
            Err(e) => out.gaps.push((i, e)),
        });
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
        let mut mean = RowMean::new(self.names.len());
        for r in 0..self.len() {
            let t = self.time_s(r);
            if t >= from_s && t < to_s {
                mean.add(self.row(r));
            }
        }
        mean.finish()
    }
}

/// The mean indicator vector of rows added one at a time, for rows that
/// are never held: the same bits as [`IndicatorSeries::mean_between`]
/// over the same rows in the same order.
///
/// ```
/// use railfdi_detect::RowMean;
/// let mut mean = RowMean::new(2);
/// mean.add(&[1.0, 10.0]);
/// mean.add(&[3.0, 20.0]);
/// assert_eq!(mean.rows(), 2);
/// assert_eq!(mean.finish(), (vec![2.0, 15.0], 2));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RowMean {
    sum: Vec<f64>,
    rows: usize,
}

impl RowMean {
    /// No row yet, of `indicators` indicators.
    pub fn new(indicators: usize) -> Self {
        Self {
            sum: vec![0.0; indicators],
            rows: 0,
        }
    }

    /// Adds a row (as long as the indicators; extra values are ignored,
    /// missing ones count as 0).
    #[inline]
    pub fn add(&mut self, row: &[f64]) {
        for (s, v) in self.sum.iter_mut().zip(row) {
            *s += v;
        }
        self.rows += 1;
    }

    /// Rows added.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The mean row and the rows added; zeros without a row.
    pub fn finish(mut self) -> (Vec<f64>, usize) {
        if self.rows > 0 {
            let rows = self.rows as f64;
            self.sum.iter_mut().for_each(|s| *s /= rows);
        }
        (self.sum, self.rows)
    }
}

/// Mean and (population) variance of each indicator over the rows of a
/// run from a given time on, gathered row by row (sums of the deviations
/// from the first row counted and of their squares, so the variance keeps
/// its digits when it is small against the mean), so a run's summary
/// needs none of its rows held ([`RunMoments::of_run`]). The same rows
/// give the same bits whether they come from a detector directly or from
/// its [`IndicatorSeries`] ([`RunMoments::of_series`]).
///
/// ```
/// use railfdi_detect::{Detector, DetectorConfig, DetectorKind, Frame, RunMoments};
/// let frames: Vec<Frame> = (0..6000)
///     .map(|n| {
///         let t = n as f64 * 1e-3;
///         Frame {
///             bounce_mps2: (83.0 * t).sin(),
///             pitch_radps2: (61.0 * t).cos(),
///             roll_radps2: (97.0 * t).sin(),
///             speed_mps: 50.0,
///         }
///     })
///     .collect();
/// let mut detector = DetectorKind::Rms.build(DetectorConfig::default())?;
/// let streamed = RunMoments::of_run(detector.as_mut(), &frames, 3.0);
/// detector.reset();
/// let series = detector.run(&frames);
/// assert_eq!(streamed, RunMoments::of_series(&series, 3.0));
/// assert!(streamed.rows > 0 && streamed.gaps == 0);
/// # Ok::<(), railfdi_detect::DetectError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RunMoments {
    /// Indicator names.
    pub names: Vec<String>,
    /// The timing of the detector that made the rows.
    pub timing: Timing,
    /// Mean of each indicator over the rows counted.
    pub mean: Vec<f64>,
    /// Population variance of each indicator over them.
    pub variance: Vec<f64>,
    /// Rows counted (those at or after the start time).
    pub rows: usize,
    /// Frames the detector rejected, over the whole run.
    pub gaps: usize,
}

/// Sums behind [`RunMoments`] while its rows come in.
struct MomentSums {
    /// Per indicator: the first row's value counted (every row enters as
    /// its deviation from it), the sum of the deviations and the sum of
    /// their squares, side by side so a row is one pass over them.
    acc: Vec<[f64; 3]>,
    rows: usize,
    gaps: usize,
}

impl MomentSums {
    fn new(n: usize) -> Self {
        Self {
            acc: vec![[0.0; 3]; n],
            rows: 0,
            gaps: 0,
        }
    }

    /// Counts one row (as long as the names).
    #[inline]
    fn add(&mut self, row: &[f64]) {
        if self.rows == 0 {
            for (a, x) in self.acc.iter_mut().zip(row) {
                a[0] = *x;
            }
        }
        self.rows += 1;
        for (a, x) in self.acc.iter_mut().zip(row) {
            let d = x - a[0];
            a[1] += d;
            a[2] += d * d;
        }
    }

    /// Takes what a detector's push gave for one frame: its row if
    /// `counted`, a gap if the frame was rejected.
    #[inline]
    fn take(&mut self, pushed: Result<Option<&[f64]>, DetectError>, counted: bool) {
        match pushed {
            Ok(Some(v)) if counted => self.add(v),
            Ok(_) => {}
            Err(_) => self.gaps += 1,
        }
    }

    fn finish(self, names: Vec<String>, timing: Timing) -> RunMoments {
        let n = self.rows as f64;
        let (mean, variance) = if self.rows == 0 {
            (vec![0.0; names.len()], vec![0.0; names.len()])
        } else {
            self.acc
                .iter()
                .map(|[k, s, q]| {
                    let d = s / n;
                    (k + d, (q / n - d * d).max(0.0))
                })
                .unzip()
        };
        RunMoments {
            names,
            timing,
            mean,
            variance,
            rows: self.rows,
            gaps: self.gaps,
        }
    }
}

impl RunMoments {
    /// The moments of the rows of `series` whose time is `from_s` or later.
    pub fn of_series(series: &IndicatorSeries, from_s: f64) -> Self {
        let mut m = MomentSums::new(series.names.len());
        for r in 0..series.len() {
            if series.time_s(r) >= from_s {
                m.add(series.row(r));
            }
        }
        m.gaps = series.gaps.len();
        m.finish(series.names.clone(), series.timing)
    }

    /// Runs `detector` over `frames` (as [`Detector::run`] does) and
    /// returns the moments of the rows from `from_s` on, holding none of
    /// them. Rejected frames are counted in [`RunMoments::gaps`].
    pub fn of_run(detector: &mut dyn Detector, frames: &[Frame], from_s: f64) -> Self {
        let first = first_frame_at(from_s, detector.timing().sample_rate_hz, frames.len());
        let mut m = MomentSums::new(detector.indicator_names().len());
        detector.push_many(frames, &mut |i, pushed| m.take(pushed, i >= first));
        m.finish(detector.indicator_names().to_vec(), detector.timing())
    }

    /// The detectors of `set` over the same frames in one pass, each
    /// frame first passed to `adjust` (sensor noise added, say) and then
    /// to every detector: the moments of each from its own `from_s` on, as
    /// [`RunMoments::of_run`] on the adjusted frames gives them. `from_s`
    /// has one time per detector (missing ones count every row). A set
    /// computes the built-ins that share their sums once
    /// ([`DetectorSet`]).
    ///
    /// ```
    /// use railfdi_detect::{Detector, DetectorConfig, DetectorKind, DetectorSet, Frame, RunMoments};
    /// let frames: Vec<Frame> = (0..5000)
    ///     .map(|n| {
    ///         let t = n as f64 * 1e-3;
    ///         Frame { bounce_mps2: (83.0 * t).sin(), pitch_radps2: (61.0 * t).cos(), roll_radps2: 0.3, speed_mps: 40.0 }
    ///     })
    ///     .collect();
    /// let kinds = [DetectorKind::Rms, DetectorKind::Variance];
    /// let build = |k: DetectorKind| k.build(DetectorConfig::default());
    /// let mut set = DetectorSet::new(vec![build(kinds[0])?, build(kinds[1])?]);
    /// let both = RunMoments::of_runs(&mut set, &frames, &[2.5, 2.5], |_| {});
    /// for (k, m) in kinds.into_iter().zip(&both) {
    ///     assert_eq!(*m, RunMoments::of_run(build(k)?.as_mut(), &frames, 2.5));
    /// }
    /// # Ok::<(), railfdi_detect::DetectError>(())
    /// ```
    pub fn of_runs(
        set: &mut DetectorSet,
        frames: &[Frame],
        from_s: &[f64],
        mut adjust: impl FnMut(&mut Frame),
    ) -> Vec<Self> {
        // the first frame each detector counts rows from
        let first: Vec<usize> = (0..set.len())
            .map(|k| match from_s.get(k) {
                Some(t) => first_frame_at(*t, set.timing(k).sample_rate_hz, frames.len()),
                None => 0,
            })
            .collect();
        let mut sums: Vec<MomentSums> = (0..set.len())
            .map(|k| MomentSums::new(set.indicator_names(k).len()))
            .collect();
        // block by block, every detector over each block in turn: each
        // keeps its own state in cache for a block, and sees the same
        // adjusted frames in the same order as frame by frame
        let mut block = Vec::with_capacity(RUN_BLOCK.min(frames.len()));
        for (b, chunk) in frames.chunks(RUN_BLOCK).enumerate() {
            block.clear();
            block.extend_from_slice(chunk);
            block.iter_mut().for_each(&mut adjust);
            let start = b * RUN_BLOCK;
            set.push_many(&block, &mut |k, i, pushed| {
                sums[k].take(pushed, start + i >= first[k])
            });
        }
        sums.into_iter()
            .enumerate()
            .map(|(k, m)| m.finish(set.indicator_names(k).to_vec(), set.timing(k)))
            .collect()
    }
}

/// Frames [`RunMoments::of_runs`] passes to each detector at a time.
const RUN_BLOCK: usize = 1024;

/// The first of `frames` frames whose time `i / fs` is `from_s` or later
/// (`frames` if none is).
fn first_frame_at(from_s: f64, fs: f64, frames: usize) -> usize {
    (0..frames)
        .find(|&i| i as f64 / fs >= from_s)
        .unwrap_or(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two-pass mean and population variance of column `i` of `rows`.
    fn two_pass(rows: &[[f64; 2]], i: usize) -> (f64, f64) {
        let n = rows.len() as f64;
        let mean = rows.iter().map(|r| r[i]).sum::<f64>() / n;
        let var = rows.iter().map(|r| (r[i] - mean).powi(2)).sum::<f64>() / n;
        (mean, var)
    }

    #[test]
    fn moments_match_two_passes_and_keep_a_small_variance_under_a_large_mean() {
        let timing = Timing {
            sample_rate_hz: 100.0,
            window_s: 0.5,
        };
        let mut series = IndicatorSeries::new(vec!["a".into(), "b".into()], timing);
        let mut rows = Vec::new();
        for k in 0..500 {
            // column b: 1e6 plus a 1e-3 wobble, variance 5e-7
            let row = [
                (0.37 * k as f64).sin(),
                1e6 + 1e-3 * (0.91 * k as f64).cos(),
            ];
            series.push_row(k, 50.0, &row);
            if k as f64 / 100.0 >= 1.5 {
                rows.push(row);
            }
        }
        let m = RunMoments::of_series(&series, 1.5);
        assert_eq!(m.rows, rows.len());
        for i in 0..2 {
            let (mean, var) = two_pass(&rows, i);
            assert!(
                (m.mean[i] - mean).abs() <= 1e-12 * mean.abs().max(1.0),
                "mean {i}"
            );
            assert!(
                (m.variance[i] - var).abs() <= 1e-9 * var,
                "variance {i}: {} vs {var}",
                m.variance[i]
            );
        }
        // nothing after the start: zeros, no rows
        let none = RunMoments::of_series(&series, 10.0);
        assert_eq!(
            (none.rows, none.mean.clone(), none.variance.clone()),
            (0, vec![0.0; 2], vec![0.0; 2])
        );
    }
}
