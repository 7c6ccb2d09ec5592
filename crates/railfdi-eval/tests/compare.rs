//! Several variants on the same small set of vehicles: each gets what it
//! gets alone, the thread count changes nothing, and the report is written
//! with the default first.

use railfdi_detect::{CalibratorConfig, DecisionRule, Rule};
use railfdi_eval::compare::write_report;
use railfdi_eval::shipped::{run_shipped, run_variants, ShippedConfig, Variant};
use railfdi_eval::EvalError;
use railfdi_vehicle::DamperLaw;

/// Two vehicles (thesis track and FRA 4 at 50 m/s, linear dampers), each
/// calibrated on 120 s, with two faulty recordings and one fresh healthy
/// one.
fn small() -> ShippedConfig {
    ShippedConfig {
        speeds_mps: vec![50.0],
        tracks: ["thesis", "fra4"]
            .map(|s| s.parse().expect("a catalogue name"))
            .to_vec(),
        dampers: vec![DamperLaw::Linear],
        varying_speed_mps: None,
        healthy_s: 120.0,
        faulty_per_vehicle: 2,
        fresh_per_vehicle: 1,
        long_s: 0.0,
        ..ShippedConfig::default()
    }
}

fn variants(config: &ShippedConfig) -> Vec<Variant> {
    vec![
        Variant::of(config.calibrator.clone()),
        Variant::of(CalibratorConfig {
            decision: DecisionRule::Window(Rule::Immediate),
            ..config.calibrator.clone()
        }),
    ]
}

#[test]
fn variants_run_together_get_what_each_gets_alone_whatever_the_threads() {
    let config = small();
    let variants = variants(&config);
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("pool")
    };
    let together = pool(1)
        .install(|| run_variants(&config, &variants))
        .expect("runs");
    assert_eq!(together.len(), 2);
    assert_eq!(together[0].faulty.len(), 4);
    assert_eq!(together[0].fresh_recordings, 2);
    // the immediate rule alone, on three workers
    let alone = pool(3)
        .install(|| {
            run_shipped(&ShippedConfig {
                calibrator: variants[1].calibrator.clone(),
                ..config.clone()
            })
        })
        .expect("runs");
    assert_eq!(together[1], alone);
    // the same recordings for both: faults drawn alike
    for (a, b) in together[0].faulty.iter().zip(&together[1].faulty) {
        assert_eq!(
            (a.damper, a.remaining, a.onset_s),
            (b.damper, b.remaining, b.onset_s)
        );
    }

    let out = std::env::temp_dir().join(format!("railfdi-compare-{}", std::process::id()));
    let report = write_report(&config, &variants, &together, &out).expect("writes");
    assert_eq!(report.scores.len(), 2);
    assert_eq!(report.scores[0].name, "ccf_coefficient/glr");
    assert_eq!(report.scores[1].name, "ccf_coefficient/immediate");
    for name in ["compare.md", "summary.csv", "runs.csv", "detection.svg"] {
        assert!(out.join(name).is_file(), "{name} written");
    }
    let md = std::fs::read_to_string(out.join("compare.md")).expect("reads");
    assert!(md.contains("The default, `ccf_coefficient/glr`"), "{md}");
    let runs = std::fs::read_to_string(out.join("runs.csv")).expect("reads");
    // a header and four recordings per variant
    assert_eq!(runs.lines().count(), 1 + 2 * 4);
    let summary = std::fs::read_to_string(out.join("summary.csv")).expect("reads");
    assert!(summary
        .lines()
        .nth(1)
        .is_some_and(|l| l.starts_with("ccf_coefficient/glr,")));
    std::fs::remove_dir_all(&out).expect("cleans up");
}

#[test]
fn no_variant_and_mismatched_results_are_refused() {
    let config = small();
    assert!(matches!(
        run_variants(&config, &[]),
        Err(EvalError::Setting {
            field: "variants",
            ..
        })
    ));
    let out = std::env::temp_dir().join("railfdi-compare-refused");
    assert!(matches!(
        write_report(&config, &variants(&config), &[], &out),
        Err(EvalError::Setting {
            field: "results",
            ..
        })
    ));
    assert!(!out.exists());
}
