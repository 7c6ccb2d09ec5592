//! Noisy signatures estimated from a part of each run, the clean whole
//! runs as control variate: over the whole runs the estimate is the noisy
//! runs' result; over a part it keeps most of what the noise moves, which
//! the clean signatures miss.

mod common;

use common::{runs, sigma, with_makes};
use railfdi_detect::{DetectorKind, Signatures};
use railfdi_sim::{SimError, MIN_NOISE_PREFIX_ROWS};

const KINDS: [DetectorKind; 3] = [
    DetectorKind::CcfCoefficient,
    DetectorKind::Rms,
    DetectorKind::RelativeVariance,
];

/// Every number of the signatures (healthy, points), each divided by its
/// indicator's scale in `by`.
fn scaled(s: &Signatures, by: &Signatures) -> Vec<f64> {
    let mut out: Vec<f64> = s
        .healthy()
        .iter()
        .zip(by.scale())
        .map(|(x, k)| x / k)
        .collect();
    for per_level in s.points() {
        for point in per_level {
            out.extend(point.iter().zip(by.scale()).map(|(x, k)| x / k));
        }
    }
    out
}

fn distance(a: &Signatures, b: &Signatures, by: &Signatures) -> f64 {
    scaled(a, by)
        .iter()
        .zip(scaled(b, by))
        .map(|(x, y)| (x - y).abs())
        .sum()
}

#[test]
fn over_the_whole_runs_the_estimate_is_the_noisy_runs_result() {
    let runs = runs(6.0);
    let sigma = sigma(&runs, 0.5, [1.0; 3]);
    with_makes(&KINDS, |makes| {
        let base = runs.noise_estimate_base(makes, 6.0).expect("long enough");
        assert_eq!(base.prefix_frames(), runs.healthy.len());
        let estimated = runs
            .estimated_signatures_of(&base, makes, sigma, 7)
            .expect("signatures");
        let noisy = runs
            .signatures_of(makes, Some((sigma, 7)))
            .expect("signatures");
        for (k, (e, n)) in estimated.iter().zip(&noisy).enumerate() {
            for (x, y) in scaled(e, n).iter().zip(scaled(n, n)) {
                assert!(
                    (x - y).abs() <= 1e-9 * y.abs().max(1.0),
                    "{:?}: {x} against {y}",
                    KINDS[k]
                );
            }
            for (x, y) in e.scale().iter().zip(n.scale()) {
                assert!(
                    (x - y).abs() <= 1e-9 * y,
                    "{:?} scale: {x} against {y}",
                    KINDS[k]
                );
            }
        }
    });
}

#[test]
fn over_a_part_the_estimate_keeps_most_of_what_the_noise_moves() {
    let runs = runs(14.0);
    let sigma = sigma(&runs, 0.5, [1.0; 3]);
    with_makes(&KINDS, |makes| {
        let base = runs.noise_estimate_base(makes, 6.0).expect("long enough");
        assert_eq!(base.prefix_frames(), 6000);
        let clean = runs.signatures_of(makes, None).expect("signatures");
        assert!(clean == base.clean_signatures().expect("signatures"));
        for seed in [7, 8] {
            let noisy = runs
                .signatures_of(makes, Some((sigma, seed)))
                .expect("signatures");
            let estimated = runs
                .estimated_signatures_of(&base, makes, sigma, seed)
                .expect("signatures");
            for k in 0..KINDS.len() {
                let missed = distance(&clean[k], &noisy[k], &noisy[k]);
                let left = distance(&estimated[k], &noisy[k], &noisy[k]);
                println!(
                    "{:?}, seed {seed}: clean off by {missed:.3}, estimate by {left:.3}",
                    KINDS[k]
                );
                assert!(
                    left < 0.25 * missed,
                    "{:?}: {left} against {missed}",
                    KINDS[k]
                );
            }
        }
    });
}

#[test]
fn a_part_too_short_or_other_detectors_are_refused() {
    let runs = runs(3.0);
    with_makes(&KINDS, |makes| {
        // the window (2 s) and its margin leave no rows in 2 s
        let err = runs.noise_estimate_base(makes, 2.0).expect_err("too short");
        assert!(
            matches!(
                err,
                SimError::NoisePrefix {
                    rows: MIN_NOISE_PREFIX_ROWS,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("settles for"), "{err}");
        for bad in [0.0, f64::NAN, -1.0] {
            let err = runs
                .noise_estimate_base(makes, bad)
                .expect_err("not positive");
            assert!(matches!(err, SimError::NotPositive { .. }), "{err:?}");
        }
        let base = runs.noise_estimate_base(makes, 3.0).expect("long enough");
        let err = runs
            .estimated_signatures_of(&base, &makes[1..], [0.01; 3], 1)
            .expect_err("other detectors");
        assert!(err.to_string().contains("noise estimate"), "{err}");
        let err = runs
            .estimated_signatures_of(&base, makes, [0.01, -1.0, 0.0], 1)
            .expect_err("a negative sigma");
        assert!(
            matches!(
                err,
                SimError::NoiseSigma {
                    channel: "pitch",
                    ..
                }
            ),
            "{err:?}"
        );
    });
}
