//! The shipped calibrator and monitor on a small fixed-seed suite, with
//! bounds close to what they give today: a change that loses detection,
//! isolation, severity or quiet healthy running fails here.
//!
//! Eight vehicles (the thesis track and FRA 6 at 50 m/s, linear and
//! bilinear dampers, two vehicles each, ±5 % spread, noise up to 2.5 %),
//! each calibrated on 300 s of its own healthy running with the defaults,
//! then four faulty recordings of 90 s and four fresh healthy ones of
//! 120 s each. The same suite from the CLI, with its report:
//!
//! ```text
//! railfdi evaluate --speeds 50 --tracks thesis,fra6 --dampers linear,bilinear \
//!     --varying-speed none --vehicles 2 --healthy-seconds 300 --faulty 4 \
//!     --fresh 4 --long-seconds 0
//! ```
//!
//! Measured when the bounds were set: 20 of 20 severe faults end to end,
//! 10 of 10 moderate ones within 60 s, 32 of 32 with the right damper,
//! 27 of 32 intervals covering, severity error -0.009 ± 0.054, no false
//! alarm in 2.1 bogie-hours.

use railfdi_eval::shipped::{run_shipped, ShippedConfig};
use railfdi_vehicle::DamperLaw;

fn suite() -> ShippedConfig {
    ShippedConfig {
        speeds_mps: vec![50.0],
        tracks: ["thesis", "fra6"]
            .map(|s| s.parse().expect("a catalogue name"))
            .to_vec(),
        dampers: vec![DamperLaw::Linear, DamperLaw::bilinear_thesis()],
        varying_speed_mps: None,
        vehicles_per_condition: 2,
        healthy_s: 300.0,
        faulty_per_vehicle: 4,
        fresh_per_vehicle: 4,
        long_s: 0.0,
        ..ShippedConfig::default()
    }
}

#[test]
fn the_defaults_keep_their_figures_on_a_small_suite() {
    let result = run_shipped(&suite()).expect("the suite runs");
    let s = result.scores();
    let h = result.healthy();
    let figures = format!("{s:?}\n{h:?}");
    eprintln!("{figures}");
    // the suite itself (fixed seed): 8 vehicles, 4 faulty recordings
    // each, 20 of them severe and 10 moderate
    assert_eq!(s.faulty, 32, "{figures}");
    assert_eq!((s.severe, s.moderate), (20, 10), "{figures}");
    // detection, isolation and severity
    assert!(s.severe_end_to_end + 2 >= s.severe, "end to end: {figures}");
    assert!(
        s.moderate_within_60_s + 1 >= s.moderate,
        "moderate: {figures}"
    );
    assert!(s.right_damper >= 30, "right damper: {figures}");
    assert!(s.interval_covers >= 24, "intervals: {figures}");
    let (bias, sd) = s.severity_error;
    assert!(
        bias.abs() <= 0.04 && sd <= 0.08,
        "severity error: {figures}"
    );
    // quiet healthy running, the healthy bogie quiet too
    assert!(h.fresh_alarms <= 1, "false alarms: {figures}");
    assert!(s.other_bogie_alarmed <= 1, "other bogie: {figures}");
    let monitored = h.blocks_monitored[0] + h.blocks_monitored[1];
    let blocks = monitored + h.blocks_unmonitored + h.blocks_transient;
    assert!(
        monitored as f64 >= 0.99 * blocks as f64,
        "monitored: {figures}"
    );
}
