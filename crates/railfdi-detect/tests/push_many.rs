//! `Detector::push_many` gives what `push` gives, frame for frame and to
//! the bit, for every built-in: over rejected frames (non-finite, too
//! slow), a speed that changes at every frame, and any split of the record
//! into calls.

use proptest::prelude::*;
use railfdi_detect::{DetectError, DetectorConfig, DetectorKind, DetectorSpec, Frame, Prefilter};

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
        // every built-in with its own prefilter, and the CCF kernels also
        // without one and behind a band-pass
        let bandpass = Prefilter::BandPass { low_hz: 0.5, high_hz: 60.0 };
        let specs = DetectorKind::ALL
            .into_iter()
            .map(|kind| DetectorSpec::with_default_prefilter(kind, config))
            .chain([DetectorKind::CcfValue, DetectorKind::CcfCoefficient].into_iter().flat_map(|kind| {
                [Prefilter::None, bandpass].map(|prefilter| DetectorSpec {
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
