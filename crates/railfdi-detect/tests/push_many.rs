//! `Detector::push_many` gives what `push` gives, frame for frame and to
//! the bit, for every built-in: over rejected frames (non-finite, too
//! slow), a speed that changes at every frame, and any split of the record
//! into calls. So does a `DetectorSet` for each of its detectors, the
//! pairs it joins included.

use proptest::prelude::*;
use railfdi_detect::{
    DetectError, Detector, DetectorConfig, DetectorKind, DetectorSet, DetectorSpec, Frame,
    Prefilter, RunMoments,
};

/// A deterministic pseudo-random record with bad frames at `bad` (every
/// third one non-finite, the others below the minimum speed) and a speed
/// between 20 and 60 m/s that changes every frame where `varying`.
fn record(seed: u64, n: usize, bad: &[usize], varying: bool) -> Vec<Frame> {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut frames: Vec<Frame> = (0..n)
        .map(|k| Frame {
            bounce_mps2: next(),
            pitch_radps2: 0.3 * next(),
            roll_radps2: 0.2 * next(),
            speed_mps: if varying {
                40.0 + 20.0 * (k as f64 * 1e-3).sin()
            } else {
                50.0
            },
        })
        .collect();
    for (j, &b) in bad.iter().enumerate() {
        if let Some(f) = frames.get_mut(b) {
            if j % 3 == 0 {
                f.roll_radps2 = f64::NAN;
            } else {
                f.speed_mps = 1.0;
            }
        }
    }
    frames
}

/// What a detector gives per frame: its row's bits, none, or the error's
/// text (a NaN value in an error does not equal itself).
#[derive(Debug, PartialEq)]
enum Pushed {
    Row(Vec<u64>),
    None,
    Error(String),
}

impl Pushed {
    fn of(p: Result<Option<&[f64]>, DetectError>) -> Self {
        match p {
            Ok(Some(v)) => Pushed::Row(v.iter().map(|x| x.to_bits()).collect()),
            Ok(None) => Pushed::None,
            Err(e) => Pushed::Error(e.to_string()),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn push_many_is_push_frame_by_frame_for_every_built_in(
        seed in 0u64..1000,
        bad in proptest::collection::vec(0usize..1500, 0..6),
        splits in proptest::collection::vec(1usize..200, 1..8),
        varying in any::<bool>(),
    ) {
        let frames = record(seed, 1500, &bad, varying);
        let config = DetectorConfig { window_s: 0.3, ..DetectorConfig::default() };
        // every built-in with its own prefilter, and each also without one,
        // behind a band-pass, behind the notch and behind the notch and a
        // low-pass (three sections)
        let bandpass = Prefilter::BandPass { low_hz: 0.5, high_hz: 60.0 };
        let lowpass = Prefilter::NotchLowPass { cutoff_hz: 80.0 };
        let specs = DetectorKind::ALL
            .into_iter()
            .map(|kind| DetectorSpec::with_default_prefilter(kind, config))
            .chain(DetectorKind::ALL.into_iter().flat_map(|kind| {
                [Prefilter::None, bandpass, Prefilter::ThesisNotch, lowpass].map(|prefilter| DetectorSpec {
                    kind,
                    config: DetectorConfig { prefilter, ..config },
                })
            }));
        for spec in specs {
            let kind = spec.kind;
            let mut one = spec.build().expect("valid");
            let expected: Vec<Pushed> = frames.iter().map(|f| Pushed::of(one.push(f))).collect();
            let mut many = spec.build().expect("valid");
            let mut got: Vec<(usize, Pushed)> = Vec::new();
            let mut start = 0;
            for len in splits.iter().cycle() {
                if start >= frames.len() {
                    break;
                }
                let end = (start + len).min(frames.len());
                many.push_many(&frames[start..end], &mut |i, p| got.push((start + i, Pushed::of(p))));
                start = end;
            }
            prop_assert_eq!(got.len(), frames.len(), "{}: one result per frame", kind.name());
            for (k, ((i, g), e)) in got.iter().zip(&expected).enumerate() {
                prop_assert_eq!(*i, k, "{}: results in frame order", kind.name());
                prop_assert_eq!(g, e, "{}: frame {}", kind.name(), k);
            }
            let series = spec.build().expect("valid").run(&frames);
            prop_assert_eq!(series.gaps.len(), expected.iter().filter(|p| matches!(p, Pushed::Error(_))).count());
        }
    }
}

/// Two series the same to the bit, their gaps by frame and error text (a
/// NaN in an error does not equal itself).
fn same_series(a: &railfdi_detect::IndicatorSeries, b: &railfdi_detect::IndicatorSeries) -> bool {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let gaps = |s: &railfdi_detect::IndicatorSeries| {
        s.gaps
            .iter()
            .map(|(i, e)| (*i, e.to_string()))
            .collect::<Vec<_>>()
    };
    (
        &a.names,
        a.timing,
        &a.index,
        bits(&a.speed_mps),
        bits(&a.values),
        gaps(a),
        a.frames,
    ) == (
        &b.names,
        b.timing,
        &b.index,
        bits(&b.speed_mps),
        bits(&b.values),
        gaps(b),
        b.frames,
    )
}

/// A detector that is no built-in as far as a set can tell (no spec): it
/// must run by itself.
struct Unnamed(Box<dyn Detector>);

impl Detector for Unnamed {
    fn name(&self) -> &str {
        "unnamed"
    }
    fn indicator_names(&self) -> &[String] {
        self.0.indicator_names()
    }
    fn timing(&self) -> railfdi_detect::Timing {
        self.0.timing()
    }
    fn push(&mut self, frame: &Frame) -> Result<Option<&[f64]>, DetectError> {
        self.0.push(frame)
    }
    fn reset(&mut self) {
        self.0.reset()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_set_gives_each_detector_what_it_gives_alone(
        seed in 0u64..1000,
        bad in proptest::collection::vec(0usize..1500, 0..6),
        splits in proptest::collection::vec(1usize..200, 1..8),
        varying in any::<bool>(),
        picks in proptest::collection::vec((0usize..5, 0usize..3, any::<bool>()), 1..9),
    ) {
        let frames = record(seed, 1500, &bad, varying);
        // kinds in any order and number, on one of three configurations
        // (pairs on the same one are joined, others not), some hidden
        let configs = [
            DetectorConfig { window_s: 0.3, ..DetectorConfig::default() },
            DetectorConfig { window_s: 0.3, prefilter: Prefilter::BandPass { low_hz: 0.5, high_hz: 60.0 }, ..DetectorConfig::default() },
            DetectorConfig { window_s: 0.35, ..DetectorConfig::default() },
        ];
        // every kind on the first configuration (so each pair is joined),
        // then the picks
        let specs: Vec<(DetectorSpec, bool)> = (0..5)
            .map(|k| (k, 0, false))
            .chain(picks.iter().copied())
            .map(|(k, c, hidden)| (DetectorSpec { kind: DetectorKind::ALL[k], config: configs[c] }, hidden))
            .collect();
        let build = |(spec, hidden): &(DetectorSpec, bool)| -> Box<dyn Detector> {
            let d = spec.build().expect("valid");
            if *hidden { Box::new(Unnamed(d)) } else { d }
        };
        let expected: Vec<Vec<Pushed>> = specs
            .iter()
            .map(|s| {
                let mut d = build(s);
                frames.iter().map(|f| Pushed::of(d.push(f))).collect()
            })
            .collect();
        // fresh detectors, and the same after they saw frames: the set
        // starts them afresh (a reset keeps the count of frames an error
        // names its frame by, so there only rows are compared)
        for used in [false, true] {
            let mut detectors: Vec<Box<dyn Detector>> = specs.iter().map(build).collect();
            if used {
                for d in &mut detectors {
                    for f in &frames[..700] {
                        let _ = d.push(f);
                    }
                }
            }
            let mut set = DetectorSet::new(detectors);
            prop_assert_eq!(set.len(), specs.len());
            let mut got: Vec<Vec<(usize, Pushed)>> = specs.iter().map(|_| Vec::new()).collect();
            let mut start = 0;
            for len in splits.iter().cycle() {
                if start >= frames.len() {
                    break;
                }
                let end = (start + len).min(frames.len());
                set.push_many(&frames[start..end], &mut |k, i, p| got[k].push((start + i, Pushed::of(p))));
                start = end;
            }
            let text = |p: &Pushed| match p {
                Pushed::Error(_) if used => Pushed::Error(String::new()),
                Pushed::Error(e) => Pushed::Error(e.clone()),
                Pushed::Row(r) => Pushed::Row(r.clone()),
                Pushed::None => Pushed::None,
            };
            for (k, (g, e)) in got.iter().zip(&expected).enumerate() {
                prop_assert_eq!(g.len(), frames.len(), "detector {}: one result per frame", k);
                for (j, ((i, g), e)) in g.iter().zip(e).enumerate() {
                    prop_assert_eq!(*i, j, "detector {}: frame order", k);
                    prop_assert_eq!(text(g), text(e), "detector {} ({}): frame {}", k, specs[k].0.kind.name(), j);
                }
            }
        }
        // the batch forms: series and moments as each detector's own (a
        // new set: a reset keeps the counts of frames errors are named by)
        let fresh = || DetectorSet::new(specs.iter().map(build).collect());
        let series = fresh().run(&frames);
        for (s, spec) in series.iter().zip(&specs) {
            prop_assert!(same_series(s, &build(spec).run(&frames)));
        }
        let from: Vec<f64> = specs.iter().map(|_| 0.4).collect();
        let moments = RunMoments::of_runs(&mut fresh(), &frames, &from, |_| {});
        for (m, spec) in moments.iter().zip(&specs) {
            let alone = RunMoments::of_run(build(spec).as_mut(), &frames, 0.4);
            // NaN-free here (no silent channel), so equality is bitwise enough
            prop_assert_eq!(m, &alone);
        }
    }
}

/// The set joins exactly the pairs that share their sums: RMS with
/// variance and CCF values with coefficients on the same configuration,
/// each detector at most once, and no detector without a spec.
#[test]
fn a_set_joins_the_pairs_that_share_their_sums() {
    let config = DetectorConfig::default();
    let other = DetectorConfig {
        window_s: 1.0,
        ..config
    };
    let b = |kind: DetectorKind, config: DetectorConfig| kind.build(config).expect("valid");
    use DetectorKind::*;
    let passes = |ds: Vec<Box<dyn Detector>>| DetectorSet::new(ds).passes();
    assert_eq!(passes(vec![b(Rms, config), b(Variance, config)]), 1);
    assert_eq!(
        passes(vec![b(CcfCoefficient, config), b(CcfValue, config)]),
        1
    );
    assert_eq!(passes(vec![b(Rms, config), b(Variance, other)]), 2);
    assert_eq!(passes(vec![b(Rms, config), b(Rms, config)]), 2);
    assert_eq!(
        passes(vec![
            b(CcfValue, config),
            b(CcfCoefficient, config),
            b(CcfCoefficient, config)
        ]),
        2
    );
    assert_eq!(
        passes(vec![b(RelativeVariance, config), b(Variance, config)]),
        2
    );
    assert_eq!(
        passes(vec![b(Rms, config), Box::new(Unnamed(b(Variance, config)))]),
        2
    );
    // the default suite's six: rms+variance, value+coefficient, RV, and
    // the band-passed coefficient alone
    let bandpass = DetectorConfig {
        prefilter: Prefilter::BandPass {
            low_hz: 20.0,
            high_hz: 60.0,
        },
        ..config
    };
    let six: Vec<Box<dyn Detector>> = DetectorKind::ALL
        .into_iter()
        .map(|k| {
            DetectorSpec::with_default_prefilter(k, config)
                .build()
                .expect("valid")
        })
        .chain([b(CcfCoefficient, bandpass)])
        .collect();
    let set = DetectorSet::new(six);
    assert_eq!((set.len(), set.passes()), (6, 4));
    assert!(DetectorSet::new(Vec::new()).is_empty());
}
