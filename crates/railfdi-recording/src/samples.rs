//! Reading recordings: CSV with a header naming at least `time_s`,
//! `speed_mps`, `bounce`, `pitch`, `roll` (or `bounce2`, `pitch2`, `roll2`
//! for the trailing bogie); extra columns are ignored. Every problem is
//! reported with its line and column.
//!
//! A recording is read one row at a time ([`Samples`]), so memory does not
//! grow with its length. The timestamps go through a
//! [`Timeline`]: jitter within half a
//! step is accepted (samples used as they are), a longer step is a gap
//! that restarts the detector's windows and is reported, and nothing after
//! it is lost. The nominal rate is the calibration's, or else the one the
//! first [`RATE_PREFIX_ROWS`] rows imply.

use std::io::Read;
use std::path::Path;

use railfdi_core::timeline::{Gap, Placed, Timeline, TimelineError};
use railfdi_core::{Bogie, Frame};

use crate::csv::ColumnReader;
use crate::error::RecordingError;
pub use crate::forms::Sample;
use crate::forms::{is_parquet, wide_columns};
#[cfg(feature = "parquet")]
use crate::parquet::ParquetSamples;

/// Rows read ahead to infer the sample rate when no calibration gives it.
pub const RATE_PREFIX_ROWS: usize = 1001;

/// The rows of a recording as samples, read one at a time; placing them
/// on the frame grid is the caller's (a [`Timeline`], or the
/// `Pipeline` of railfdi-detect that holds one).
#[derive(Debug)]
pub struct Samples<R: Read> {
    rows: Rows<R>,
    /// Rows read ahead for the rate, not yet given out.
    ahead: std::collections::VecDeque<Sample>,
    sample_rate_hz: f64,
    inferred_rate_hz: f64,
}

/// Where rows come from: CSV (any reader) or a Parquet file.
#[derive(Debug)]
enum Rows<R: Read> {
    Csv(Box<ColumnReader<R, 5>>),
    #[cfg(feature = "parquet")]
    Parquet(Box<ParquetSamples>, String),
}

impl<R: Read> Rows<R> {
    fn next_row(&mut self) -> Result<Option<Sample>, RecordingError> {
        match self {
            Rows::Csv(r) => Ok(r.next_row()?.map(|(line, v)| Sample::from_row(line, v))),
            #[cfg(feature = "parquet")]
            Rows::Parquet(r, _) => r.next_sample(),
        }
    }

    fn name(&self) -> &str {
        match self {
            Rows::Csv(r) => r.name(),
            #[cfg(feature = "parquet")]
            Rows::Parquet(_, name) => name,
        }
    }

    /// Where row `at` of the time column is, for messages.
    fn time_position(&self, at: u64) -> String {
        match self {
            Rows::Csv(r) => {
                let (w, c) = r.column(0);
                format!("line {at}, column {c} (`{w}`)")
            }
            #[cfg(feature = "parquet")]
            Rows::Parquet(..) => format!("row {at}, column `time_s`"),
        }
    }
}

/// Opens a recording for reading: a CSV file, a Parquet file (`.parquet`:
/// wide or long form, see [`crate::parquet`]), or CSV on standard input
/// for `-`.
pub fn open(path: &Path, bogie: Bogie) -> Result<Samples<Box<dyn Read>>, RecordingError> {
    if path.as_os_str() == "-" {
        return Samples::new(Box::new(std::io::stdin().lock()), "standard input", bogie);
    }
    if is_parquet(path) {
        #[cfg(feature = "parquet")]
        {
            let rows = ParquetSamples::open(path, bogie)?;
            return Samples::from_rows(Rows::Parquet(Box::new(rows), path.display().to_string()));
        }
        #[cfg(not(feature = "parquet"))]
        return Err(RecordingError::ParquetNotBuilt {
            path: path.to_path_buf(),
        });
    }
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Samples::new(Box::new(std::io::BufReader::new(file)), &name, bogie)
}

impl<R: Read> Samples<R> {
    /// Reads the header and the first rows of `input` (`name` names it in
    /// errors) and infers the sample rate from them.
    pub fn new(input: R, name: &str, bogie: Bogie) -> Result<Self, RecordingError> {
        let wanted = wide_columns(bogie);
        Self::from_rows(Rows::Csv(Box::new(ColumnReader::new(input, name, wanted)?)))
    }

    fn from_rows(mut rows: Rows<R>) -> Result<Self, RecordingError> {
        let name = rows.name().to_string();
        let mut ahead = std::collections::VecDeque::with_capacity(RATE_PREFIX_ROWS);
        while ahead.len() < RATE_PREFIX_ROWS {
            match rows.next_row()? {
                Some(row) => ahead.push_back(row),
                None => break,
            }
        }
        if ahead.len() < 2 {
            return Err(RecordingError::TooFewRows {
                name,
                rows: ahead.len(),
                needed: 2,
            });
        }
        let times: Vec<f64> = ahead.iter().map(|s| s.time_s).collect();
        let inferred_rate_hz = infer_rate(&times).ok_or_else(|| {
            // a time that does not increase is the likelier fault: name it
            if let Some((s, before)) = ahead
                .iter()
                .skip(1)
                .zip(&ahead)
                .find(|(s, before)| s.time_s <= before.time_s)
            {
                return RecordingError::Time {
                    name: name.clone(),
                    position: rows.time_position(s.line),
                    source: TimelineError::NotIncreasing {
                        time_s: s.time_s,
                        previous_s: before.time_s,
                    },
                };
            }
            RecordingError::NoSampleRate {
                name: name.clone(),
                rows: times.len(),
                first_s: times[0],
                last_s: times[times.len() - 1],
            }
        })?;
        Ok(Self {
            rows,
            ahead,
            sample_rate_hz: inferred_rate_hz,
            inferred_rate_hz,
        })
    }

    /// The vehicle of a long-form Parquet recording (once read).
    pub fn vehicle_id(&self) -> Option<String> {
        match &self.rows {
            #[cfg(feature = "parquet")]
            Rows::Parquet(r, _) => r.vehicle_id().map(str::to_string),
            Rows::Csv(_) => None,
        }
    }

    /// The name the input goes by.
    pub fn name(&self) -> &str {
        self.rows.name()
    }

    /// The nominal rate, Hz: the inferred one or the one given to
    /// [`Samples::at_rate`].
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Places samples at `sample_rate_hz` (a calibration's) instead of the
    /// inferred rate, which must agree with it within 1 %.
    pub fn at_rate(mut self, sample_rate_hz: f64) -> Result<Self, RecordingError> {
        if (sample_rate_hz / self.inferred_rate_hz - 1.0).abs() > 0.01 {
            return Err(RecordingError::RateMismatch {
                recording_hz: self.inferred_rate_hz,
                expected_hz: sample_rate_hz,
            });
        }
        self.sample_rate_hz = sample_rate_hz;
        Ok(self)
    }

    /// The error of a timestamp refused on `line`, named by line and column.
    pub fn time_error(&self, line: u64, source: TimelineError) -> RecordingError {
        RecordingError::Time {
            name: self.rows.name().to_string(),
            position: self.rows.time_position(line),
            source,
        }
    }

    /// The next sample; `None` at the end of the recording.
    pub fn next_sample(&mut self) -> Result<Option<Sample>, RecordingError> {
        match self.ahead.pop_front() {
            Some(s) => Ok(Some(s)),
            None => self.rows.next_row(),
        }
    }
}

/// The sample rate of uniformly sampled times with possible jitter and
/// gaps: the mean of the steps within half a step of the median one; an
/// integer rate when within 0.05 % of one (acquisition rates are), else to
/// a microhertz. `None` without a positive step.
fn infer_rate(times: &[f64]) -> Option<f64> {
    let mut steps: Vec<f64> = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|s| *s > 0.0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    let mid = steps.len() / 2;
    let median = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
    let usual: Vec<f64> = steps
        .iter()
        .copied()
        .filter(|s| (s - median).abs() <= 0.5 * median)
        .collect();
    let mean = usual.iter().sum::<f64>() / usual.len() as f64;
    let rate = 1.0 / mean;
    if !(rate.is_finite() && rate > 0.0) {
        return None;
    }
    let whole = rate.round();
    Some(if whole > 0.0 && (rate / whole - 1.0).abs() < 5e-4 {
        whole
    } else {
        (rate * 1e6).round() / 1e6
    })
}

/// Reads every sample of `samples`, places it on the frame grid and gives
/// it to `visit` with its position among the frames (gaps are not filled)
/// and the dropout before it, if any; returns how many frames there were.
pub fn each_frame<R: Read, E: From<RecordingError>>(
    mut samples: Samples<R>,
    mut visit: impl FnMut(usize, &Frame, Option<&Gap>) -> Result<(), E>,
) -> Result<usize, E> {
    let mut timeline =
        Timeline::new(samples.sample_rate_hz()).map_err(|source| RecordingError::Timeline {
            name: samples.name().to_string(),
            source,
        })?;
    let mut frames = 0;
    while let Some(s) = samples.next_sample()? {
        let gap = match timeline.place(s.time_s) {
            Ok(Placed::AfterGap { gap, .. }) => Some(gap),
            Ok(Placed::Next { .. }) => None,
            Err(e) => return Err(samples.time_error(s.line, e).into()),
        };
        visit(frames, &s.frame, gap.as_ref())?;
        frames += 1;
    }
    Ok(frames)
}

/// The stretches without dropouts of `frames` frames whose dropouts come
/// before the frames at `after_gaps` (increasing), as ranges of frames.
pub fn stretches(after_gaps: &[usize], frames: usize) -> Vec<std::ops::Range<usize>> {
    let mut starts: Vec<usize> = std::iter::once(0)
        .chain(after_gaps.iter().copied())
        .collect();
    starts.push(frames);
    starts.windows(2).map(|w| w[0]..w[1]).collect()
}

/// The longest of [`stretches`] (the last of equals).
pub fn longest_stretch(after_gaps: &[usize], frames: usize) -> std::ops::Range<usize> {
    stretches(after_gaps, frames)
        .into_iter()
        .max_by_key(|r| r.len())
        .unwrap_or(0..0)
}

/// A whole recording of one bogie, in memory.
#[derive(Debug, Clone)]
pub struct Recording {
    /// Every sample's frame, in order (gaps are not filled).
    pub frames: Vec<Frame>,
    /// The nominal sample rate, Hz.
    pub sample_rate_hz: f64,
    /// `(position in frames, gap)` of each dropout: the frame at that
    /// position is the first after it.
    pub gaps: Vec<(usize, Gap)>,
}

/// Reads a recording whole from any CSV reader; `name` names it in errors.
///
/// ```
/// use railfdi_recording::samples::parse;
/// let mut text = String::from("time_s,speed_mps,bounce,pitch,roll\n");
/// for k in (0..100).chain(150..200) {
///     text.push_str(&format!("{},50,0.1,0.2,0.3\n", k as f64 * 0.01));
/// }
/// let rec = parse(text.as_bytes(), "t.csv", railfdi_core::Bogie::Leading)?;
/// assert_eq!((rec.frames.len(), rec.sample_rate_hz), (150, 100.0));
/// assert_eq!(rec.gaps[0].1.missing, 50); // the dropout, and nothing lost after it
/// # Ok::<(), railfdi_recording::RecordingError>(())
/// ```
pub fn parse<R: Read>(input: R, name: &str, bogie: Bogie) -> Result<Recording, RecordingError> {
    let samples = Samples::new(input, name, bogie)?;
    let sample_rate_hz = samples.sample_rate_hz();
    let mut frames = Vec::new();
    let mut gaps = Vec::new();
    each_frame(samples, |i, f, gap| -> Result<(), RecordingError> {
        if let Some(g) = gap {
            gaps.push((i, *g));
        }
        frames.push(*f);
        Ok(())
    })?;
    Ok(Recording {
        frames,
        sample_rate_hz,
        gaps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_is_inferred_through_jitter_and_gaps() {
        let jittered: Vec<f64> = (0..1001)
            .map(|k| k as f64 * 1e-3 + if k % 7 == 3 { 2e-4 } else { 0.0 })
            .collect();
        assert_eq!(infer_rate(&jittered), Some(1000.0));
        let mut gapped: Vec<f64> = (0..500).map(|k| k as f64 / 512.0).collect();
        gapped.extend((1000..1500).map(|k| k as f64 / 512.0));
        assert_eq!(infer_rate(&gapped), Some(512.0));
        assert_eq!(infer_rate(&[1.0, 1.0]), None);
        let odd = infer_rate(&[0.0, 0.3, 0.6]).expect("a rate");
        assert!((odd - 1.0 / 0.3).abs() < 1e-6, "{odd}");
    }

    #[test]
    fn a_dropout_splits_the_record_into_stretches() {
        let mut text = String::from("time_s,speed_mps,bounce,pitch,roll\n");
        for k in (0..100).chain(150..200) {
            text.push_str(&format!("{},50,0.1,0.2,0.3\n", k as f64 * 0.01));
        }
        let rec = parse(text.as_bytes(), "t.csv", Bogie::Leading).expect("read");
        assert_eq!(rec.frames.len(), 150);
        assert_eq!(rec.sample_rate_hz, 100.0);
        let after: Vec<usize> = rec.gaps.iter().map(|(i, _)| *i).collect();
        assert_eq!(stretches(&after, rec.frames.len()), vec![0..100, 100..150]);
        assert_eq!(longest_stretch(&after, rec.frames.len()), 0..100);
        assert_eq!(longest_stretch(&[50], 100), 50..100);
        assert_eq!(rec.gaps[0].1.missing, 50);
    }
}
