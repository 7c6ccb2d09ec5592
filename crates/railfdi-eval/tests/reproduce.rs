//! The reproduction targets of SPEC §6 on a shorter record than the
//! default (10 s per case instead of 60): every CCF value that thesis
//! Tables 4.1/4.2 give with magnitude >= 0.1 has our sign, for both inputs
//! and both damper models; modes within 0.2 % (thesis Table 2.2); with the
//! `thesis` input the faulty corner has the lowest RV for every 50 % fault;
//! every file exists; the report's prose states this run's settings.

use railfdi_eval::report::reproduce_all;
use railfdi_eval::reproduce::ReproduceConfig;

#[test]
fn reproduction_targets_hold() {
    let out = std::env::temp_dir().join(format!("railfdi-reproduce-{}", std::process::id()));
    let config = ReproduceConfig {
        seconds: 10.0,
        ..ReproduceConfig::default()
    };
    let s = reproduce_all(&out, &config).expect("reproduces");
    assert!(s.worst_mode_error < 0.002, "{}", s.worst_mode_error);
    assert_eq!(s.ccf_signs.len(), 4);
    for c in &s.ccf_signs {
        println!("{} {}: {} of {}", c.damper, c.input, c.same, c.compared);
        let want = if c.damper == "linear" { 30 } else { 96 };
        assert_eq!((c.compared, c.same), (want, want), "{c:?}");
    }
    let thesis = s
        .rv_lowest
        .iter()
        .find(|r| r.input == "thesis")
        .expect("thesis input");
    assert_eq!(thesis.cases.len(), 4);
    assert!(thesis.cases.iter().all(|l| l.lowest), "{:?}", thesis.cases);
    let md = std::fs::read_to_string(out.join("REPRODUCTION.md")).expect("written");
    // 10 s of record per case: 5 windows of 2 s, after the 2.2 s settle time
    assert!(md.contains("10 s of record per case after 2.2 s of settling"));
    assert!(md.contains("averages over 5 windows of 2 s"), "{md}");
    assert!(!md.contains("30 windows"));
    for name in [
        "REPRODUCTION.md",
        "modes.csv",
        "ccf.csv",
        "rv.csv",
        "rms_var.csv",
    ] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let ccf = std::fs::read_to_string(out.join("ccf.csv")).expect("written");
    let mut lines = ccf.lines();
    assert_eq!(lines.next(), Some("input,damper,case,pair,lag,value"));
    // 2 inputs x 2 dampers x 17 cases x 9 values
    assert_eq!(lines.count(), 2 * 2 * 17 * 9);
    let rv = std::fs::read_to_string(out.join("rv.csv")).expect("written");
    assert!(rv.starts_with("input,damper,case,corner,value\n"));
    let modes = std::fs::read_to_string(out.join("modes.csv")).expect("written");
    assert_eq!(modes.lines().count(), 10);
    assert!(modes.starts_with("mode,frequency_hz,damping_ratio\n"));
    let svgs = s
        .files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "svg"))
        .count();
    assert_eq!(svgs, 2 * (2 * 3 + 5));
    std::fs::remove_dir_all(&out).expect("cleaned up");
}
