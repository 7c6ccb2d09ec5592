//! [`DetectorSet`]: several detectors over the same frames, the built-ins
//! that share their work computed once.

use crate::builtin::{Ccf, CornerMoments, DetectorKind, DetectorSpec, PairRows};
use crate::config::{Frame, Timing};
use crate::detector::{Detector, IndicatorSeries, PushResult};

/// Detectors that read the same frames, run together: a pair of built-ins
/// whose indicators come from the same running sums is one pass over the
/// frames for both.
///
/// - [`DetectorKind::Rms`] and [`DetectorKind::Variance`] with the same
///   configuration read the same corner moments;
/// - [`DetectorKind::CcfValue`] and [`DetectorKind::CcfCoefficient`] with
///   the same configuration read the same running CCF sums (the
///   coefficients are the values normalised).
///
/// Each such pair is one input stage and one kernel; every other detector
/// runs by itself. Every detector's rows are what it gives by itself, bit
/// for bit, and come to the caller under its index in the list the set
/// was made from.
///
/// The set starts every detector afresh: a built-in (a detector whose
/// [`Detector::spec`] says which one it is) is built anew from its spec,
/// joined or not; any other detector is reset ([`Detector::reset`]). What
/// a detector saw before is not carried in.
///
/// ```
/// use railfdi_detect::{Detector, DetectorConfig, DetectorKind, DetectorSet, Frame};
/// let frames: Vec<Frame> = (0..4000)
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
/// let kinds = [DetectorKind::CcfValue, DetectorKind::Rms, DetectorKind::CcfCoefficient];
/// let build = |k: DetectorKind| k.build(DetectorConfig::default());
/// let mut set = DetectorSet::new(kinds.map(build).into_iter().collect::<Result<_, _>>()?);
/// // the two CCF detectors share one pass
/// assert_eq!((set.len(), set.passes()), (3, 2));
/// let together = set.run(&frames);
/// for (k, series) in kinds.into_iter().zip(&together) {
///     assert_eq!(*series, build(k)?.run(&frames));
/// }
/// # Ok::<(), railfdi_detect::DetectError>(())
/// ```
pub struct DetectorSet {
    members: Vec<Member>,
    names: Vec<Vec<String>>,
    timings: Vec<Timing>,
}

/// One pass over the frames: a detector by itself, or a pair sharing a
/// kernel (the indices are the pair's places in the set).
enum Member {
    Alone(usize, Box<dyn Detector>),
    Corners {
        rms: usize,
        variance: usize,
        shared: CornerMoments,
    },
    Ccf {
        values: usize,
        coefficients: usize,
        shared: Ccf,
    },
}

impl std::fmt::Debug for DetectorSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DetectorSet")
            .field("detectors", &self.names.len())
            .field("passes", &self.members.len())
            .finish()
    }
}

impl DetectorSet {
    /// The set of `detectors`, each started afresh, pairs of built-ins
    /// that share their sums joined.
    pub fn new(detectors: Vec<Box<dyn Detector>>) -> Self {
        let names = detectors
            .iter()
            .map(|d| d.indicator_names().to_vec())
            .collect();
        let timings = detectors.iter().map(|d| d.timing()).collect();
        let specs: Vec<Option<DetectorSpec>> = detectors.iter().map(|d| d.spec()).collect();
        let mut slots: Vec<Option<Box<dyn Detector>>> = detectors.into_iter().map(Some).collect();
        let mut members = Vec::with_capacity(slots.len());
        for i in 0..slots.len() {
            let Some(spec) = specs[i] else { continue };
            let Some(partner) = partner_kind(spec.kind) else {
                continue;
            };
            if slots[i].is_none() {
                continue;
            }
            let found = (i + 1..slots.len()).find(|&j| {
                slots[j].is_some()
                    && specs[j].is_some_and(|s| s.kind == partner && s.config == spec.config)
            });
            let Some(j) = found else { continue };
            // `i` and `j` in the order of the rows the pair hands on
            let first = matches!(spec.kind, DetectorKind::Rms | DetectorKind::CcfValue);
            let (one, two) = if first { (i, j) } else { (j, i) };
            let member = match spec.kind {
                DetectorKind::Rms | DetectorKind::Variance => CornerMoments::new(spec.config, true)
                    .ok()
                    .map(|shared| Member::Corners {
                        rms: one,
                        variance: two,
                        shared,
                    }),
                _ => Ccf::new(spec.config, true).ok().map(|shared| Member::Ccf {
                    values: one,
                    coefficients: two,
                    shared,
                }),
            };
            if let Some(m) = member {
                slots[i] = None;
                slots[j] = None;
                members.push(m);
            }
        }
        for (k, slot) in slots.into_iter().enumerate() {
            if let Some(mut d) = slot {
                // a built-in anew, as the pairs are; any other reset
                let fresh = specs[k].and_then(|s| s.build().ok());
                let d = fresh.unwrap_or_else(|| {
                    d.reset();
                    d
                });
                members.push(Member::Alone(k, d));
            }
        }
        Self {
            members,
            names,
            timings,
        }
    }

    /// Detectors in the set.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// `true` for a set of no detector.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Passes over the frames the set makes: its detectors less the pairs
    /// it joined.
    pub fn passes(&self) -> usize {
        self.members.len()
    }

    /// Indicator names of detector `k` (as its
    /// [`Detector::indicator_names`]). Panics if `k` is not below
    /// [`DetectorSet::len`].
    pub fn indicator_names(&self, k: usize) -> &[String] {
        &self.names[k]
    }

    /// Timing of detector `k` (as its [`Detector::timing`]). Panics if `k`
    /// is not below [`DetectorSet::len`].
    pub fn timing(&self, k: usize) -> Timing {
        self.timings[k]
    }

    /// Pushes `frames` in order through every detector and hands what
    /// each gives for each frame to `each(detector, frame index,
    /// result)`: for each detector, what its [`Detector::push_many`]
    /// gives, in frame order (the detectors' calls interleave).
    pub fn push_many(
        &mut self,
        frames: &[Frame],
        each: &mut dyn FnMut(usize, usize, PushResult<'_>),
    ) {
        for member in &mut self.members {
            match member {
                Member::Alone(k, d) => {
                    let k = *k;
                    d.push_many(frames, &mut |i, pushed| each(k, i, pushed));
                }
                Member::Corners {
                    rms,
                    variance,
                    shared,
                } => {
                    let pair = (*rms, *variance);
                    shared.push_many_rows::<true, true>(frames, &mut |i, rows| {
                        hand_on(pair, i, rows, &mut *each)
                    });
                }
                Member::Ccf {
                    values,
                    coefficients,
                    shared,
                } => {
                    let pair = (*values, *coefficients);
                    shared.push_many_rows::<true, true>(frames, &mut |i, rows| {
                        hand_on(pair, i, rows, &mut *each)
                    });
                }
            }
        }
    }

    /// Runs every detector over a whole record: each one's series, in the
    /// set's order, as its [`Detector::run`] gives it.
    pub fn run(&mut self, frames: &[Frame]) -> Vec<IndicatorSeries> {
        let mut out: Vec<IndicatorSeries> = self
            .names
            .iter()
            .zip(&self.timings)
            .map(|(names, timing)| {
                let mut s = IndicatorSeries::new(names.clone(), *timing);
                s.reserve_rows(frames.len());
                s
            })
            .collect();
        self.push_many(frames, &mut |k, i, pushed| match pushed {
            Ok(Some(v)) => out[k].push_row(i, frames[i].speed_mps, v),
            Ok(None) => {}
            Err(e) => out[k].gaps.push((i, e)),
        });
        for s in &mut out {
            s.frames = frames.len();
        }
        out
    }

    /// Forgets all data in every detector (as after a gap).
    pub fn reset(&mut self) {
        for member in &mut self.members {
            match member {
                Member::Alone(_, d) => d.reset(),
                Member::Corners { shared, .. } => shared.reset_all(),
                Member::Ccf { shared, .. } => shared.reset_all(),
            }
        }
    }
}

/// A joined pair's result for frame `i` to each of its two detectors
/// (`pair`: their places in the set, in the order of the rows).
#[inline(always)]
fn hand_on<const N: usize>(
    (a, b): (usize, usize),
    i: usize,
    rows: PairRows<'_, N>,
    each: &mut dyn FnMut(usize, usize, PushResult<'_>),
) {
    match rows {
        Ok(Some((first, second))) => {
            each(a, i, Ok(Some(&first[..])));
            each(b, i, Ok(Some(&second[..])));
        }
        Ok(None) => {
            each(a, i, Ok(None));
            each(b, i, Ok(None));
        }
        Err(e) => {
            each(a, i, Err(e.clone()));
            each(b, i, Err(e));
        }
    }
}

/// The built-in that shares its sums with `kind`, if one does.
fn partner_kind(kind: DetectorKind) -> Option<DetectorKind> {
    match kind {
        DetectorKind::Rms => Some(DetectorKind::Variance),
        DetectorKind::Variance => Some(DetectorKind::Rms),
        DetectorKind::CcfValue => Some(DetectorKind::CcfCoefficient),
        DetectorKind::CcfCoefficient => Some(DetectorKind::CcfValue),
        _ => None,
    }
}
