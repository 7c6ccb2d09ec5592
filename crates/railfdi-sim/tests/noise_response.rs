//! The noise's effect on signatures fitted from antithetic pairs: at a
//! vehicle's noise level it gives what noisy runs give on average over
//! their draws, it scales with the noise variance, and it leaves the
//! clean signatures as they are without noise.

mod common;

use common::{runs, sigma, with_makes};
use railfdi_detect::{DetectorKind, Signatures};
use railfdi_sim::{Scenario, SignatureRuns, SimError};
use railfdi_track::InputVariant;
use railfdi_vehicle::Bogie;

const KINDS: [DetectorKind; 4] = [
    DetectorKind::CcfCoefficient,
    DetectorKind::CcfValue,
    DetectorKind::Rms,
    DetectorKind::RelativeVariance,
];

/// Every number of the signatures: the scales, the healthy means, the
/// points.
fn numbers(s: &Signatures) -> Vec<f64> {
    let mut out = s.scale().to_vec();
    out.extend_from_slice(s.healthy());
    for per_level in s.points() {
        for point in per_level {
            out.extend_from_slice(point);
        }
    }
    out
}

#[test]
fn without_noise_the_response_gives_the_clean_signatures() {
    let runs = runs(4.0);
    with_makes(&KINDS, |makes| {
        let base = runs.noise_estimate_base(makes, 3.0).expect("long enough");
        let response = runs
            .noise_response(&base, makes, sigma(&runs, 0.2, [1.0; 3]), 3)
            .expect("fits");
        assert!(
            response.signatures_at([0.0; 3]).expect("signatures")
                == base.clean_signatures().expect("signatures")
        );
    });
}

/// How one detector's signatures `fit` stand against the mean effect of
/// noisy `draws` over `clean`: how many numbers lie within 3 standard
/// errors of the draws' mean, how many the noise moves by more than that,
/// the worst distance in standard errors, and the distance summed over
/// the numbers as a share of the mean effect summed.
struct Against {
    within: usize,
    moved: usize,
    worst: f64,
    off_share: f64,
}

fn against(fit: &[f64], clean: &[f64], draws: &[Vec<f64>]) -> Against {
    let n = draws.len() as f64;
    let mut out = Against {
        within: 0,
        moved: 0,
        worst: 0.0,
        off_share: 0.0,
    };
    let (mut off_sum, mut effect_sum) = (0.0, 0.0);
    for j in 0..clean.len() {
        let effects: Vec<f64> = draws.iter().map(|e| e[j] - clean[j]).collect();
        let mean = effects.iter().sum::<f64>() / n;
        let sd = (effects.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let error = sd / n.sqrt();
        let off = (fit[j] - clean[j] - mean).abs();
        off_sum += off;
        effect_sum += mean.abs();
        out.worst = out.worst.max(off / error);
        if off <= 3.0 * error {
            out.within += 1;
        }
        if mean.abs() > 3.0 * error {
            out.moved += 1;
        }
    }
    out.off_share = off_sum / effect_sum;
    out
}

/// Over many draws of the noise on the whole runs, the effect of each
/// draw scatters around the response's; the response, from one
/// antithetic pair per channel over the same runs, lies within that
/// scatter's error of the draws' mean. Fitted over a part of each run it
/// is nearer that mean than one draw's estimate over the same part
/// ([`SignatureRuns::estimated_signatures_of`]).
#[test]
fn the_response_is_what_noisy_runs_give_on_average() {
    let runs = runs(10.0);
    let design = sigma(&runs, 0.2, [1.0; 3]);
    // another mix of the channels than the design's, below it
    let at = sigma(&runs, 0.2, [0.9, 0.5, 0.7]);
    let draws = 12;
    with_makes(&KINDS, |makes| {
        let base = runs.noise_estimate_base(makes, 10.0).expect("long enough");
        let part = runs.noise_estimate_base(makes, 6.0).expect("long enough");
        let fitted = runs
            .noise_response(&base, makes, design, 1_000)
            .expect("fits")
            .signatures_at(at)
            .expect("signatures");
        let fitted_part = runs
            .noise_response(&part, makes, design, 1_000)
            .expect("fits")
            .signatures_at(at)
            .expect("signatures");
        let estimated_part = runs
            .estimated_signatures_of(&part, makes, at, 1_000)
            .expect("signatures");
        let clean = base.clean_signatures().expect("signatures");
        let noisy: Vec<Vec<Signatures>> = (0..draws)
            .map(|seed| {
                runs.signatures_of(makes, Some((at, seed)))
                    .expect("signatures")
            })
            .collect();
        for k in 0..KINDS.len() {
            let clean = numbers(&clean[k]);
            let each: Vec<Vec<f64>> = noisy.iter().map(|n| numbers(&n[k])).collect();
            let whole = against(&numbers(&fitted[k]), &clean, &each);
            let part = against(&numbers(&fitted_part[k]), &clean, &each);
            let one_draw = against(&numbers(&estimated_part[k]), &clean, &each);
            println!(
                "{:?}: {} of {} within 3 standard errors of the draws' mean effect (worst {:.2}), {} moved clearly; off by {:.1} % of the effect; over a part {:.1} %, one draw over it {:.1} %",
                KINDS[k],
                whole.within,
                clean.len(),
                whole.worst,
                whole.moved,
                100.0 * whole.off_share,
                100.0 * part.off_share,
                100.0 * one_draw.off_share,
            );
            assert!(
                whole.within * 10 >= clean.len() * 9,
                "{:?}: {} of {}",
                KINDS[k],
                whole.within,
                clean.len()
            );
            if KINDS[k] != DetectorKind::CcfValue {
                // noise independent across channels leaves the mean of a
                // cross-correlation where it is, and moves only its scale
                assert!(
                    whole.moved * 3 >= clean.len(),
                    "{:?}: the noise moves only {}",
                    KINDS[k],
                    whole.moved
                );
                assert!(
                    part.off_share < one_draw.off_share,
                    "{:?}: over a part {} against one draw's {}",
                    KINDS[k],
                    part.off_share,
                    one_draw.off_share
                );
            }
        }
    });
}

/// Read between its two design levels, the response gives what one
/// fitted at that level gives: the effect follows `A x + B x²` in the
/// noise variance `x`. At 20 m/s on an FRA class 6 track the noise moves
/// the notched CCF coefficient by several times its scatter, and `A x`
/// alone would be off.
#[test]
fn the_response_follows_the_noise_variance() {
    let scenario = Scenario {
        duration_s: 10.0,
        damper_law: railfdi_vehicle::DamperLaw::Linear,
        profile: railfdi_track::ProfileConfig::new(
            "fra6".parse().expect("a spectrum"),
            railfdi_track::Generator::ShapingFilter,
        ),
        ..Scenario::thesis(20.0, InputVariant::Consistent).expect("valid")
    };
    let runs = SignatureRuns::simulate(&scenario, Bogie::Leading, &[0.5]).expect("simulates");
    let between = sigma(&runs, 0.07, [1.0; 3]);
    let high = sigma(&runs, 0.1, [1.0; 3]);
    with_makes(&KINDS, |makes| {
        let base = runs.noise_estimate_base(makes, 8.0).expect("long enough");
        let clean = base.clean_signatures().expect("signatures");
        let from_high = runs
            .noise_response(&base, makes, high, 5)
            .expect("fits")
            .signatures_at(between)
            .expect("signatures");
        let there = runs
            .noise_response(&base, makes, between, 5)
            .expect("fits")
            .signatures_at(between)
            .expect("signatures");
        // at half its design level, the response is the pair drawn there:
        // what one fitted at that level gives at its own
        let half = high.map(|s| 0.5 * s);
        let from_high_at_half = runs
            .noise_response(&base, makes, high, 5)
            .expect("fits")
            .signatures_at(half)
            .expect("signatures");
        let at_half = runs
            .noise_response(&base, makes, half, 5)
            .expect("fits")
            .signatures_at(half)
            .expect("signatures");
        for k in 0..KINDS.len() {
            let c = numbers(&clean[k]);
            let (a, b) = (numbers(&from_high[k]), numbers(&there[k]));
            let effect: f64 = c.iter().zip(&b).map(|(c, b)| (b - c).abs()).sum();
            let apart: f64 = a.iter().zip(&b).map(|(a, b)| (a - b).abs()).sum();
            println!("{:?}: effect {effect:.3e}, apart {apart:.3e}", KINDS[k]);
            assert!(effect > 0.0, "{:?}", KINDS[k]);
            assert!(
                apart < 0.1 * effect,
                "{:?}: {apart} against {effect}",
                KINDS[k]
            );
            let (a, b) = (numbers(&from_high_at_half[k]), numbers(&at_half[k]));
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    (x - y).abs() <= 1e-9 * y.abs().max(1e-6),
                    "{:?}: {x} against {y}",
                    KINDS[k]
                );
            }
        }
    });
}

#[test]
fn a_design_level_not_positive_or_other_detectors_are_refused() {
    let runs = runs(3.0);
    with_makes(&KINDS, |makes| {
        let base = runs.noise_estimate_base(makes, 3.0).expect("long enough");
        for bad in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let err = runs
                .noise_response(&base, makes, [0.1, bad, 0.1], 1)
                .expect_err("not positive");
            assert!(
                matches!(err, SimError::NotPositive { field, .. } if field.contains("pitch")),
                "{err:?}"
            );
        }
        let err = runs
            .noise_response(&base, &makes[1..], [0.1; 3], 1)
            .expect_err("other detectors");
        assert!(err.to_string().contains("noise estimate"), "{err}");
        let response = runs
            .noise_response(&base, makes, [0.1; 3], 1)
            .expect("fits");
        assert_eq!(response.design_sigma(), [0.1; 3]);
        let err = response
            .signatures_at([0.0, 0.0, f64::NAN])
            .expect_err("not finite");
        assert!(
            matches!(
                err,
                SimError::NoiseSigma {
                    channel: "roll",
                    ..
                }
            ),
            "{err:?}"
        );
    });
}
