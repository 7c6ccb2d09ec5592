//! A small suite end to end: every detector scored, files written, the
//! thread count does not change the result.

use railfdi_eval::compare::{auc, write_report};
use railfdi_eval::suite::{default_variants, run_suite, SuiteConfig};
use railfdi_eval::EvalError;
use railfdi_track::TrackSpectrum;
use railfdi_vehicle::DamperLaw;

fn small() -> SuiteConfig {
    SuiteConfig {
        speeds_mps: vec![30.0, 50.0],
        spectra: ["thesis", "fra4"]
            .map(|s| s.parse::<TrackSpectrum>().expect("a catalogue name"))
            .to_vec(),
        dampers: vec![DamperLaw::bilinear_thesis()],
        runs: 32,
        calibration_s: 120.0,
        ..SuiteConfig::default()
    }
}

#[test]
fn a_small_suite_scores_every_detector() {
    let config = small();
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
    assert_eq!(a.outcomes, b.outcomes, "thread count changed the result");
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
        .contains("## 50 % faults with blind signatures, by speed and spectrum"));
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
