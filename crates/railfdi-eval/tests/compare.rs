//! A small suite end to end: every detector scored, files written; the
//! thread count does not change the result.

use railfdi_eval::compare::{auc, write_report};
use railfdi_eval::suite::{default_variants, run_suite, SuiteConfig, SuiteTrack};
use railfdi_eval::EvalError;
use railfdi_vehicle::DamperLaw;

fn small() -> SuiteConfig {
    SuiteConfig {
        speeds_mps: vec![30.0, 50.0],
        tracks: ["thesis", "fra4"]
            .map(|s| s.parse::<SuiteTrack>().expect("a catalogue name"))
            .to_vec(),
        dampers: vec![DamperLaw::bilinear_thesis()],
        runs: 32,
        calibration_s: 120.0,
        // the spread map's path at its least (the full map is the
        // suite's and the sim crate's tests' business)
        spread_vehicles: 2,
        ..SuiteConfig::default()
    }
}

/// One worker and three give the same outcomes, run for run (two
/// conditions at one speed, a few runs each: the order of the parallel
/// work, not its amount, is what could differ).
#[test]
fn the_thread_count_does_not_change_the_result() {
    let config = SuiteConfig {
        speeds_mps: vec![50.0],
        varying_speed_mps: None,
        runs: 8,
        ..small()
    };
    let variants = default_variants();
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("pool")
    };
    let a = pool(1)
        .install(|| run_suite(&config, &variants, &|_| {}))
        .expect("runs");
    let b = pool(3)
        .install(|| run_suite(&config, &variants, &|_| {}))
        .expect("runs");
    assert!(!a.outcomes.is_empty());
    assert_eq!(a.outcomes, b.outcomes, "thread count changed the result");
}

#[test]
fn a_small_suite_scores_every_detector() {
    let config = small();
    let variants = default_variants();
    let a = run_suite(&config, &variants, &|_| {}).expect("runs");
    let out = std::env::temp_dir().join(format!("railfdi-compare-{}", std::process::id()));
    let report = write_report(&a, &out).expect("writes");
    assert_eq!(report.scores.len(), variants.len());
    for name in [
        "compare.md",
        "runs.csv",
        "summary.csv",
        "roc_50.svg",
        "delay.svg",
    ] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let ccf = report
        .scores
        .iter()
        .find(|s| s.name == "ccf_coefficient")
        .expect("scored");
    let half = ccf.levels.iter().find(|l| l.level == 0.5).expect("50 %");
    println!("ccf_coefficient at 50 %: {half:?}");
    assert!(half.runs > 0);
    // with signatures calibrated per condition the CCF coefficient isolates
    assert!(
        half.isolation_accuracy >= 0.9,
        "{}",
        half.isolation_accuracy
    );
    assert!(report
        .markdown
        .contains("## Where and why each detector fails"));
    // blind signatures, from the identified track, isolate too
    assert!(half.blind_isolation_accuracy >= 0.9, "{half:?}");
    assert!(report
        .markdown
        .contains("## 50 % faults with blind signatures, by speed and track"));
    // the headline is the start of the report, the rest only in the file
    assert!(report.markdown.starts_with(&report.summary));
    assert!(report.summary.contains("## Summary"));
    assert!(!report.summary.contains("## By fault level"));
    // the prose names this run's window and prefilter, and its thresholds
    assert!(report.markdown.contains("the 2 s coefficients"));
    assert!(report.markdown.contains("the 20-60 Hz band-pass passes"));
    assert!(!report.markdown.contains("about 7 σ"));
    std::fs::remove_dir_all(&out).expect("cleaned");
}

/// Another seed of the blind signature runs' noise moves the blind
/// readings and nothing else; the default is the seed named.
#[test]
fn the_signature_noise_seed_moves_only_the_blind_readings() {
    use railfdi_eval::suite::SIGNATURE_NOISE_SEED;
    let config = |signature_noise_seed| SuiteConfig {
        speeds_mps: vec![50.0],
        varying_speed_mps: None,
        tracks: vec!["fra4".parse().expect("a catalogue name")],
        runs: 10,
        signature_noise_seed,
        ..small()
    };
    assert_eq!(
        SuiteConfig::default().signature_noise_seed,
        SIGNATURE_NOISE_SEED
    );
    let variants: Vec<_> = default_variants()
        .into_iter()
        .filter(|v| v.name == "ccf_coefficient")
        .collect();
    let run = |seed| run_suite(&config(seed), &variants, &|_| {}).expect("runs");
    let (a, b) = (run(SIGNATURE_NOISE_SEED), run(SIGNATURE_NOISE_SEED + 1));
    assert_eq!(a.outcomes.len(), b.outcomes.len());
    let mut moved = 0;
    for (x, y) in a.outcomes.iter().zip(&b.outcomes) {
        let blind = |o: &railfdi_eval::suite::Outcome| o.isolated_blind;
        let rest = |o: &railfdi_eval::suite::Outcome| {
            let mut o = o.clone();
            o.isolated_blind = None;
            o
        };
        assert_eq!(
            rest(x),
            rest(y),
            "run {}: more than the blind readings moved",
            x.run
        );
        moved += usize::from(blind(x) != blind(y));
    }
    assert!(moved > 0, "another noise seed moved no blind reading");
}

#[test]
fn auc_of_separated_and_identical_scores() {
    assert_eq!(auc(&[3.0, 4.0], &[1.0, 2.0]), 1.0);
    assert_eq!(auc(&[1.0, 2.0], &[3.0, 4.0]), 0.0);
    assert_eq!(auc(&[1.0], &[1.0]), 0.5);
    assert!(auc(&[], &[1.0]).is_nan());
}

#[test]
fn suite_rules_are_the_suite_s_own() {
    let bad = |config: SuiteConfig, field: &str| match config.check() {
        Err(EvalError::Setting { field: f, .. }) => assert_eq!(f, field),
        other => panic!("{field}: {other:?}"),
    };
    bad(
        SuiteConfig {
            speeds_mps: vec![5.0],
            ..small()
        },
        "speeds_mps",
    );
    bad(
        SuiteConfig {
            calibration_s: 50.0,
            ..small()
        },
        "calibration_s",
    );
    bad(
        SuiteConfig {
            levels: vec![1.5],
            ..small()
        },
        "levels",
    );
    bad(
        SuiteConfig {
            bootstrap_run_blocks: 0,
            ..small()
        },
        "bootstrap_run_blocks",
    );
    bad(
        SuiteConfig {
            spread_vehicles: 1,
            ..small()
        },
        "spread_vehicles",
    );
    for spread_run_s in [0.0, 4.9, f64::NAN, f64::INFINITY] {
        bad(
            SuiteConfig {
                spread_run_s,
                ..small()
            },
            "spread_run_s",
        );
    }
    // the part of a signature run noise is read over: inside the run
    for t in [0.0, -1.0, 20.5, f64::NAN] {
        bad(
            SuiteConfig {
                noise_estimate_s: Some(t),
                ..small()
            },
            "noise_estimate_s",
        );
    }
    for noise_estimate_s in [None, Some(20.0)] {
        assert!(SuiteConfig {
            noise_estimate_s,
            ..small()
        }
        .check()
        .is_ok());
    }
    bad(
        SuiteConfig {
            reference_speed_mps: 40.0,
            ..small()
        },
        "reference_speed_mps",
    );
    bad(
        SuiteConfig {
            onset_s: 19.0,
            ..small()
        },
        "onset_s",
    );
    assert!(small().check().is_ok());
    assert!(SuiteConfig::default().check().is_ok());
}

#[test]
fn the_trade_off_scores_every_decision_at_every_target_on_the_same_runs() {
    use railfdi_detect::sequential::Statistic;
    use railfdi_eval::suite::{CalibrationMode, TRADEOFF_TARGETS};
    let config = SuiteConfig {
        speeds_mps: vec![50.0],
        varying_speed_mps: None,
        tracks: vec!["fra4".parse().expect("a catalogue name")],
        runs: 6,
        run_s: 30.0,
        healthy_run_s: 60.0,
        calibration: CalibrationMode::Vehicle { healthy_s: 240.0 },
        sequential: Some(Statistic::Hotelling),
        resampled_blocks: 10_000,
        tradeoff: true,
        ..small()
    };
    let variants: Vec<_> = default_variants()
        .into_iter()
        .filter(|v| v.name == "ccf_coefficient" || v.name == "rms")
        .collect();
    let result = run_suite(&config, &variants, &|_| {}).expect("runs");
    let decisions = [
        "immediate",
        "persistence:500",
        "cusum:2.5",
        "hotelling",
        "chi2-cusum:1",
        "mewma:0.2",
        "glr",
    ];
    for o in &result.outcomes {
        let name = &result.variants[o.variant].name;
        if name != "ccf_coefficient" {
            assert!(o.tradeoff.is_empty(), "{name} has trade-off points");
            continue;
        }
        // seven decisions at four targets, each once
        assert_eq!(o.tradeoff.len(), decisions.len() * TRADEOFF_TARGETS.len());
        for d in decisions {
            for t in TRADEOFF_TARGETS {
                let n = o
                    .tradeoff
                    .iter()
                    .filter(|p| p.decision == d && p.target_per_hour == t)
                    .count();
                assert_eq!(n, 1, "{d} at {t}/h");
            }
        }
        // a looser target never alarms later: the same statistic with a
        // lower threshold crosses it no later
        for d in decisions {
            let at = |t: f64| {
                o.tradeoff
                    .iter()
                    .find(|p| p.decision == d && p.target_per_hour == t)
                    .expect("scored")
            };
            let (tight, loose) = (at(0.01), at(10.0));
            // until its first alarm a statistic does not depend on its
            // threshold, so the lower one is crossed first
            assert!(tight.alarms == 0 || loose.alarms > 0, "{d}");
            if let (Some(a), Some(b)) = (tight.delay_s, loose.delay_s) {
                assert!(
                    b <= a + 1e-9 || loose.early_alarms > 0,
                    "{d}: {b} after {a}"
                );
            }
        }
    }
    let out = std::env::temp_dir().join(format!("railfdi-tradeoff-{}", std::process::id()));
    let report = write_report(&result, &out).expect("writes");
    assert!(out.join("tradeoff.svg").is_file());
    assert!(report.markdown.contains("## Delay against false alarms"));
    for d in decisions {
        assert!(
            report.markdown.contains(&format!("| {d} | 0.01 |")),
            "{d} missing from the table"
        );
    }
    std::fs::remove_dir_all(&out).expect("cleaned");
}
