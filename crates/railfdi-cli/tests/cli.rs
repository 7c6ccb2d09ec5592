//! The `railfdi` binary end to end: simulate then detect round-trips a
//! fault; malformed recordings fail with the line and column, never a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn railfdi(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railfdi"))
        .args(args)
        .output()
        .expect("runs")
}

fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Asserts that `o` exited with `code` and its standard error says `want`.
fn refused(o: &Output, code: i32, want: &str) {
    let (out, err) = text(o);
    assert_eq!(o.status.code(), Some(code), "{out}{err}");
    assert!(err.contains(want), "{err}");
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railfdi-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

/// Writes the two scenario files, simulates them, and runs `calibrate` with
/// `calibrate_args` on the healthy recording: (healthy.csv, run.csv, cal.toml).
fn simulate_and_calibrate(
    d: &Path,
    healthy_toml: &str,
    fault_toml: &str,
    calibrate_args: &[&str],
) -> (PathBuf, PathBuf, PathBuf) {
    let (ht, ft) = (d.join("healthy.toml"), d.join("fault.toml"));
    std::fs::write(&ht, healthy_toml).expect("written");
    std::fs::write(&ft, fault_toml).expect("written");
    let (healthy, run, cal) = (d.join("healthy.csv"), d.join("run.csv"), d.join("cal.toml"));
    let mut calibrate = vec!["calibrate", "--input", p(&healthy), "--out", p(&cal)];
    calibrate.extend_from_slice(calibrate_args);
    for args in [
        vec!["simulate", "--config", p(&ht), "--out", p(&healthy)],
        vec!["simulate", "--config", p(&ft), "--out", p(&run)],
        calibrate,
    ] {
        let o = railfdi(&args);
        assert!(o.status.success(), "{args:?}: {:?}", text(&o));
    }
    (healthy, run, cal)
}

#[test]
fn simulate_calibrate_detect_round_trip() {
    let d = dir("roundtrip");
    let (healthy, run, cal) = simulate_and_calibrate(
        &d,
        "duration_s = 200.0\nseed = 42\n",
        "seed = 3\n[[faults]]\nbogie = \"trailing\"\ncorner = \"RR\"\nremaining = 0.5\nonset_s = 5.0\n",
        &["--bogie", "2"],
    );
    let header = std::fs::read_to_string(&run).expect("written");
    assert!(header.starts_with("time_s,speed_mps,bounce,pitch,roll,bounce2,pitch2,roll2\n"));
    let svg = d.join("indicators.svg");
    let o = railfdi(&[
        "detect",
        "--input",
        p(&run),
        "--calibration",
        p(&cal),
        "--svg",
        p(&svg),
    ]);
    let (out, err) = text(&o);
    println!("{out}{err}");
    assert!(o.status.success());
    assert!(out.contains("read 20000 rows"), "{out}");
    let alarm: f64 = out
        .lines()
        .find_map(|l| l.strip_prefix("alarm at "))
        .and_then(|l| l.split(' ').next())
        .and_then(|t| t.parse().ok())
        .expect("an alarm");
    // measured 8.25 s behind the shipped notch and 40 Hz low-pass: the
    // low-pass takes away content above 40 Hz where this fault also shows,
    // so the GLR needs another block or two on this track
    assert!((5.0..9.5).contains(&alarm), "{alarm}");
    assert!(out.contains("isolated: RR damper"), "{out}");
    assert!(svg.is_file());
    // the healthy bogie 1 of the same run raises nothing with its own calibration
    let cal1 = d.join("cal1.toml");
    let o = railfdi(&[
        "calibrate",
        "--input",
        p(&healthy),
        "--out",
        p(&cal1),
        "--signatures",
        "none",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal1)]);
    let (out, _) = text(&o);
    assert!(out.contains("no alarm"), "{out}");
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn malformed_recordings_name_the_line_and_column() {
    let d = dir("malformed");
    let good_rows: String = (0..3000)
        .map(|k| {
            format!(
                "{:.3},50.0,{:.4},{:.4},{:.4}\n",
                k as f64 / 1000.0,
                (k as f64 * 0.37).sin(),
                (k as f64 * 0.11).cos(),
                (k as f64 * 0.05).sin()
            )
        })
        .collect();
    let header = "time_s,speed_mps,bounce,pitch,roll\n";
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "missing",
            "time_s,speed_mps,bounce,roll\n0.000,50,1,2\n".into(),
            "no column `pitch`",
        ),
        (
            "text",
            format!("{header}0.000,50,0.1,0.2,0.3\n0.001,50,0.1,abc,0.3\n"),
            "line 3, column 4 (`pitch`): `abc` is not a number",
        ),
        (
            "nan",
            format!("{header}0.000,50,0.1,0.2,0.3\n0.001,50,NaN,0.2,0.3\n"),
            "line 3, column 3 (`bounce`): NaN is not finite",
        ),
        (
            "backwards",
            format!("{header}0.000,50,0.1,0.2,0.3\n0.002,50,0.1,0.2,0.3\n0.001,50,0.1,0.2,0.3\n"),
            "line 4, column 1 (`time_s`): time 0.001 s does not increase (previous 0.002 s)",
        ),
        ("empty", String::new(), "empty file"),
        (
            "short_row",
            format!("{header}0.000,50,0.1,0.2,0.3\n0.001,50,0.1\n"),
            "line 3: missing column `pitch` (column 4)",
        ),
        (
            "too_close",
            format!(
                "{header}{}0.0102,50,0.1,0.2,0.3\n",
                (0..=10)
                    .map(|k| format!("{:.3},50,0.1,0.2,0.3\n", k as f64 / 1000.0))
                    .collect::<String>()
            ),
            "line 13, column 1 (`time_s`): time step 0.0002 s is shorter than 0.0005 s",
        ),
        (
            "one_row",
            format!("{header}0.000,50,0.1,0.2,0.3\n"),
            "1 data rows; need at least 2",
        ),
        (
            "header_only",
            header.to_string(),
            "0 data rows; need at least 2",
        ),
        (
            "infinite",
            format!("{header}0.000,50,0.1,0.2,0.3\n0.001,50,0.1,-inf,0.3\n"),
            "line 3, column 4 (`pitch`): -inf is not finite",
        ),
        (
            "duplicate",
            "time_s,speed_mps,bounce,pitch,roll,pitch\n0.000,50,0.1,0.2,0.3,1\n".into(),
            "line 1: column `pitch` appears twice (columns 4 and 6)",
        ),
    ];
    for (name, content, want) in cases {
        let f = d.join(format!("{name}.csv"));
        std::fs::write(&f, content).expect("written");
        let o = railfdi(&["detect", "--input", p(&f)]);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "{name}");
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains(want), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    // a good file with an extra column
    let f = d.join("good.csv");
    let rows: String = good_rows.lines().map(|l| format!("{l},7\n")).collect();
    std::fs::write(
        &f,
        format!("time_s,speed_mps,bounce,pitch,roll,extra\n{rows}"),
    )
    .expect("written");
    let o = railfdi(&["detect", "--input", p(&f)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("read 3000 rows"), "{out}");
    // bogie 2 columns missing
    let o = railfdi(&["detect", "--input", p(&f), "--bogie", "2"]);
    assert!(text(&o).1.contains("no column `bounce2`"));
    // a bogie that is not there is refused by the argument parser
    let o = railfdi(&["detect", "--input", p(&f), "--bogie", "3"]);
    refused(
        &o,
        2,
        "unknown bogie `3`; expected leading (1) or trailing (2)",
    );
    // a byte-order mark and CRLF line ends are read as plain CSV
    let bom = d.join("bom.csv");
    std::fs::write(
        &bom,
        format!(
            "\u{feff}{}",
            format!("{header}{good_rows}").replace('\n', "\r\n")
        ),
    )
    .expect("written");
    let o = railfdi(&["detect", "--input", p(&bom)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("read 3000 rows"), "{out}");
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn bad_scenario_files_are_named() {
    let d = dir("scenario");
    for (content, want) in [
        ("damper = \"stiff\"\n", "damper law `stiff`"),
        ("[speed]\nconstant_mps = -5.0\n", "speed_mps"),
        ("unknown_key = 1\n", "unknown field"),
        (
            "[[faults]]\nbogie = \"leading\"\ncorner = \"XX\"\nremaining = 0.5\nonset_s = 1.0\n",
            "corner `XX`",
        ),
        ("[track]\nspectrum = \"fra9\"\n", "spectrum `fra9`"),
        (
            "[speed]\nconstant_mps = 50.0\ntable = [[0.0, 30.0], [10.0, 60.0]]\n",
            "[speed]: give constant_mps or table, not both",
        ),
        (
            "[track]\ngenerator = \"magic\"\n",
            "[track] generator `magic`: thesis, shaping or spectral",
        ),
        (
            "input = \"sideways\"\n",
            "input `sideways`: consistent or thesis",
        ),
        (
            "[[faults]]\nbogie = \"middle\"\ncorner = \"FL\"\nremaining = 0.5\nonset_s = 1.0\n",
            "[[faults]]: unknown bogie `middle`",
        ),
        (
            "[track]\nspectrum = \"fra4\"\ngenerator = \"thesis\"\n",
            "the thesis generator cannot realise fra4 (it makes the thesis spectrum only",
        ),
    ] {
        let f = d.join("s.toml");
        std::fs::write(&f, content).expect("written");
        let o = railfdi(&["simulate", "--config", p(&f), "--out", p(&d.join("o.csv"))]);
        let (_, err) = text(&o);
        assert!(
            !o.status.success() && err.contains(want),
            "{content}: {err}"
        );
    }
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn reproduce_writes_its_files() {
    let d = dir("reproduce");
    let o = railfdi(&["reproduce", "--out", p(&d), "--seconds", "4"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("CCF, bilinear dampers, consistent input"),
        "{out}"
    );
    assert!(d.join("REPRODUCTION.md").is_file());
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn rules_and_calibration_modes() {
    let d = dir("rules");
    let (healthy, run, cal) = simulate_and_calibrate(
        &d,
        "duration_s = 120.0\nseed = 9\n",
        "seed = 4\n[[faults]]\nbogie = \"leading\"\ncorner = \"FR\"\nremaining = 0.25\nonset_s = 5.0\n",
        &["--rule", "persistence:200", "--signatures", "none"],
    );
    assert!(std::fs::read_to_string(&cal)
        .expect("written")
        .contains("rule = \"persistence:200\""));
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
    let (out, _) = text(&o);
    assert!(out.contains("rule persistence:200"), "{out}");
    for bad in ["persistence:0", "cusum:-1", "sometimes"] {
        let o = railfdi(&[
            "calibrate",
            "--input",
            p(&healthy),
            "--out",
            p(&cal),
            "--rule",
            bad,
        ]);
        let (_, err) = text(&o);
        assert!(
            !o.status.success() && err.contains("rule `"),
            "{bad}: {err}"
        );
    }
    let o = railfdi(&["compare", "--variants", "rms"]);
    refused(&o, 1, "expected DETECTOR/DECISION");
    let o = railfdi(&["compare", "--variants", "rms/often"]);
    refused(&o, 1, "decision rule");
    let o = railfdi(&["compare", "--jobs", "0"]);
    refused(&o, 1, "--jobs must be at least 1");
    let out = d.join("cmp");
    let o = railfdi(&[
        "compare",
        "--variants",
        "ccf_coefficient/persistence:100",
        "--speeds",
        "50",
        "--tracks",
        "thesis",
        "--dampers",
        "bilinear",
        "--varying-speed",
        "none",
        "--healthy-seconds",
        "120",
        "--faulty",
        "1",
        "--fresh",
        "1",
        "--long-seconds",
        "0",
        "--out",
        p(&out),
    ]);
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(stdout.contains("ccf_coefficient/glr "), "{stdout}");
    assert!(
        stdout.contains("ccf_coefficient/persistence:100 "),
        "{stdout}"
    );
    assert!(out.join("compare.md").is_file());
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn a_non_default_window_round_trips_through_calibrate_and_detect() {
    let d = dir("window");
    let (_, run, cal) = simulate_and_calibrate(
        &d,
        "duration_s = 150.0\nseed = 21\n",
        "duration_s = 30.0\nseed = 5\n[[faults]]\nbogie = \"leading\"\ncorner = \"FL\"\nremaining = 0.25\nonset_s = 8.0\n",
        &["--window-s", "3", "--signatures", "none"],
    );
    let file = std::fs::read_to_string(&cal).expect("written");
    assert!(file.contains("window_s = 3.0"), "{file}");
    assert!(file.contains("block_s = 6.0"), "{file}");
    assert!(file.contains("settle_s = 3.2"), "{file}");
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("ccf_coefficient detector, 3 s window"),
        "{out}"
    );
    // the first indicator row comes once a 3 s window and the longest lag
    // (0.25 s at the 10 m/s minimum speed) are full: 30 000 frames give
    // 26 750 rows (a 2 s window would give 27 750)
    assert!(out.contains("26750 indicator rows"), "{out}");
    // a file edited to another window is refused, naming the field
    std::fs::write(&cal, file.replace("window_s = 3.0", "window_s = 4.0")).expect("written");
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
    let (_, err) = text(&o);
    assert!(
        !o.status.success() && err.contains("timing.settle_s"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    std::fs::remove_dir_all(&d).expect("cleaned");
}

/// `(corner, remaining %)` from `detect`'s "isolated:" line.
fn isolated(out: &str) -> Option<(String, f64)> {
    let line = out.lines().find_map(|l| l.strip_prefix("isolated: "))?;
    let corner = line.split(' ').next()?.to_string();
    let pct = line
        .split("about ")
        .nth(1)?
        .split(' ')
        .next()?
        .parse()
        .ok()?;
    Some((corner, pct))
}

#[test]
fn a_user_vehicle_file_calibrates_that_vehicle() {
    let d = dir("vehicle");
    // primary dampers 20 % stiffer than the thesis vehicle's
    let stiff = d.join("stiff.toml");
    std::fs::write(&stiff, "primary_damping_ns_per_m = 21480.0\n").expect("written");
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).expect("written");
        p
    };
    let healthy_toml = write("healthy.toml", "duration_s = 150.0\nseed = 31\n");
    let fault = |corner: &str| {
        write(
            &format!("fault_{corner}.toml"),
            &format!(
                "duration_s = 30.0\nseed = 7\n[[faults]]\nbogie = \"leading\"\ncorner = \"{corner}\"\nremaining = 0.5\nonset_s = 5.0\n"
            ),
        )
    };
    // each vehicle with its own calibration: the stiffer one from its file,
    // the thesis one from the defaults
    for (label, vehicle) in [("stiffer, own file", Some(&stiff)), ("thesis", None)] {
        let with_vehicle = |mut args: Vec<String>| {
            if let Some(v) = vehicle {
                args.extend(["--vehicle".to_string(), p(v).to_string()]);
            }
            args
        };
        let healthy = d.join("healthy.csv");
        let cal = d.join("cal.toml");
        for args in [
            with_vehicle(vec![
                "simulate".into(),
                "--config".into(),
                p(&healthy_toml).into(),
                "--out".into(),
                p(&healthy).into(),
            ]),
            with_vehicle(vec![
                "calibrate".into(),
                "--input".into(),
                p(&healthy).into(),
                "--out".into(),
                p(&cal).into(),
            ]),
        ] {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let o = railfdi(&args);
            assert!(o.status.success(), "{args:?}: {:?}", text(&o));
        }
        for corner in ["FL", "RR"] {
            let run = d.join("run.csv");
            let args = with_vehicle(vec![
                "simulate".into(),
                "--config".into(),
                p(&fault(corner)).into(),
                "--out".into(),
                p(&run).into(),
            ]);
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            assert!(railfdi(&args).status.success());
            let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
            let (out, err) = text(&o);
            assert!(o.status.success(), "{err}");
            let (found, pct) = isolated(&out).expect("an isolation");
            println!("{label}: {corner} 50 % isolated as {found}, {pct} % left");
            assert_eq!(found, corner, "{label}: {out}");
            assert!((pct - 50.0).abs() <= 15.0, "{label}: {out}");
        }
    }
    // a bad vehicle file stops with the field
    std::fs::write(&stiff, "semi_gauge_m = 0.0\n").expect("written");
    let o = railfdi(&[
        "simulate",
        "--config",
        p(&healthy_toml),
        "--out",
        p(&d.join("x.csv")),
        "--vehicle",
        p(&stiff),
    ]);
    let (_, err) = text(&o);
    assert!(!o.status.success() && err.contains("semi_gauge_m"), "{err}");
    std::fs::remove_dir_all(&d).expect("cleaned");
}

/// A vehicle whose primary springs and dampers are a few per cent off
/// nominal, within a ±5 % tolerance (the user knows the tolerance, not the
/// factors): with the nominal vehicle's signatures (`--tolerance 0`) its
/// rear right fault at 50 % reads far too healthy; adapted to its own
/// healthy running (the default), it reads within 0.15.
#[test]
fn a_vehicle_s_own_spread_is_carried_into_its_signatures() {
    let d = dir("spread");
    let vehicle = d.join("vehicle.toml");
    std::fs::write(
        &vehicle,
        "primary_stiffness_factors = [0.96, 1.03, 1.0, 1.03, 1.0, 1.0, 1.0, 1.0]\n\
         primary_damping_factors = [0.97, 0.98, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n",
    )
    .expect("written");
    let common =
        "[speed]\nconstant_mps = 50.0\n[track]\nspectrum = \"fra4\"\n[noise]\nlevel = 0.025\n";
    let (ht, ft) = (d.join("healthy.toml"), d.join("fault.toml"));
    std::fs::write(&ht, format!("duration_s = 300.0\nseed = 61\n{common}")).expect("written");
    std::fs::write(
        &ft,
        format!("duration_s = 60.0\nseed = 62\n{common}[[faults]]\nbogie = \"leading\"\ncorner = \"RR\"\nremaining = 0.5\nonset_s = 10.0\n"),
    )
    .expect("written");
    let (healthy, run) = (d.join("healthy.csv"), d.join("run.csv"));
    for (config, out) in [(&ht, &healthy), (&ft, &run)] {
        let o = railfdi(&[
            "simulate",
            "--config",
            p(config),
            "--out",
            p(out),
            "--vehicle",
            p(&vehicle),
        ]);
        assert!(o.status.success(), "{:?}", text(&o));
    }
    let mut read = Vec::new();
    for tolerance in ["0", "0.05"] {
        let cal = d.join(format!("cal_{tolerance}.toml"));
        let o = railfdi(&[
            "calibrate",
            "--input",
            p(&healthy),
            "--out",
            p(&cal),
            "--tolerance",
            tolerance,
        ]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{err}");
        assert_eq!(
            out.contains("signatures adapted to this vehicle"),
            tolerance != "0"
        );
        let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{err}");
        let found = isolated(&out).expect("an isolation");
        println!("--tolerance {tolerance}: RR 50 % isolated as {found:?}");
        read.push(found);
    }
    assert!(
        read[0].0 != "RR" || (read[0].1 - 50.0).abs() > 15.0,
        "{read:?}"
    );
    assert_eq!(read[1].0, "RR");
    assert!((read[1].1 - 50.0).abs() <= 15.0, "{read:?}");
    // a tolerance that is no fraction is refused by name
    let o = railfdi(&[
        "calibrate",
        "--input",
        p(&healthy),
        "--out",
        p(&d.join("x.toml")),
        "--tolerance",
        "5",
    ]);
    refused(&o, 1, "--tolerance 5");
    // as is a spread run too short for the detectors' window
    let o = railfdi(&[
        "calibrate",
        "--input",
        p(&healthy),
        "--out",
        p(&d.join("x.toml")),
        "--spread-seconds",
        "2",
    ]);
    refused(&o, 1, "--spread-seconds 2");
    std::fs::remove_dir_all(&d).expect("cleaned");
}

/// Writes a "measured" profile: both rails of a random thesis-spectrum
/// track up to 80 Hz at 50 m/s (as the thesis's own track), 0.1 m spacing.
fn write_measured_profile(path: &Path, length_m: f64) {
    use railfdi_track::{Generator, ProfileConfig, TrackSpectrum, WavelengthBand};
    let profile = ProfileConfig {
        band: WavelengthBand {
            shortest_m: 50.0 / 80.0,
            longest_m: 100.0,
        },
        spacing_m: 0.1,
        seed: 77,
        ..ProfileConfig::new(TrackSpectrum::thesis_default(), Generator::Spectral)
    }
    .generate(1000.0, length_m)
    .expect("generates");
    let mut csv = String::from("distance_m,left_m,right_m\n");
    for i in 0..profile.len() {
        csv.push_str(&format!(
            "{:.3},{:e},{:e}\n",
            profile.start_m + i as f64 * profile.spacing_m,
            profile.left.elevation_m[i],
            profile.right.elevation_m[i]
        ));
    }
    std::fs::write(path, csv).expect("written");
}

#[test]
fn a_measured_profile_round_trips_through_simulate_calibrate_detect() {
    let d = dir("measured");
    write_measured_profile(&d.join("track.csv"), 6000.0);
    let track = "[track]\nmeasured = \"track.csv\"\n";
    let (_, run, cal) = simulate_and_calibrate(
        &d,
        &format!("duration_s = 110.0\n{track}"),
        &format!("duration_s = 30.0\n{track}[[faults]]\nbogie = \"leading\"\ncorner = \"FR\"\nremaining = 0.5\nonset_s = 5.0\n"),
        &[],
    );
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    println!("{out}");
    assert!(out.lines().any(|l| l.starts_with("alarm at ")), "{out}");
    // the right damper; the severity is not asserted: the signatures are
    // simulated on the thesis track model, whose fault pattern is weaker on
    // this track (the estimate comes out near 80 % for the 50 % fault)
    let (corner, pct) = isolated(&out).expect("an isolation");
    println!("FR 50 % on the measured profile: isolated as {corner}, {pct} % left");
    assert_eq!(corner, "FR", "{out}");
    // bad profiles stop with the line, or with what is missing
    let good = std::fs::read_to_string(d.join("track.csv")).expect("written");
    let mut lines: Vec<&str> = good.lines().collect();
    let cases: Vec<(&str, String, &str)> = vec![
        ("short", lines[..200].join("\n"), "the run needs track from"),
        (
            "nan",
            {
                lines[5] = "1000.400,NaN,0";
                lines.join("\n")
            },
            "line 6, column 2 (`left_m`): NaN is not finite",
        ),
        (
            "backwards",
            "distance_m,left_m,right_m\n0,0,0\n1,0,0\n0.5,0,0\n2,0,0\n3,0,0\n".to_string(),
            "line 4, column 1 (`distance_m`): distance 0.5 does not increase",
        ),
        (
            "uneven",
            "distance_m,left_m,right_m\n0,0,0\n0.1,0,0\n0.3,0,0\n0.4,0,0\n0.5,0,0\n".to_string(),
            "line 4: distance step 0.2 m differs from the profile's usual spacing 0.1 m",
        ),
        (
            "coarse",
            (0..40_000)
                .map(|i| format!("{},0,0", i as f64 * 2.0))
                .fold("distance_m,left_m,right_m".to_string(), |a, l| {
                    a + "\n" + &l
                }),
            "too coarse",
        ),
    ];
    for (name, text_of_file, want) in cases {
        std::fs::write(d.join("track.csv"), text_of_file).expect("written");
        let scenario = d.join("s.toml");
        std::fs::write(&scenario, format!("duration_s = 10.0\n{track}")).expect("written");
        let o = railfdi(&[
            "simulate",
            "--config",
            p(&scenario),
            "--out",
            p(&d.join("x.csv")),
        ]);
        let (_, err) = text(&o);
        assert!(!o.status.success() && err.contains(want), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn fra4_at_50_mps_every_damper_isolated_through_the_cli() {
    let d = dir("fra4");
    let common =
        "[speed]\nconstant_mps = 50.0\n[track]\nspectrum = \"fra4\"\n[noise]\nlevel = 0.025\n";
    let healthy_toml = d.join("healthy.toml");
    std::fs::write(
        &healthy_toml,
        format!("duration_s = 300.0\nseed = 41\n{common}"),
    )
    .expect("written");
    let (healthy, cal) = (d.join("healthy.csv"), d.join("cal.toml"));
    let excitation = d.join("excitation.svg");
    for args in [
        vec![
            "simulate",
            "--config",
            p(&healthy_toml),
            "--out",
            p(&healthy),
        ],
        vec![
            "calibrate",
            "--input",
            p(&healthy),
            "--out",
            p(&cal),
            "--svg",
            p(&excitation),
        ],
    ] {
        let o = railfdi(&args);
        assert!(o.status.success(), "{args:?}: {:?}", text(&o));
        println!("{}", text(&o).0);
    }
    // the identified excitation's plot: recording and model per channel
    let svg = std::fs::read_to_string(&excitation).expect("plot written");
    for label in [
        "bounce, recording",
        "bounce, model",
        "roll, model",
        "left rail, banded estimate",
        "right rail, simulated on (fit)",
        "cross-level, banded estimate",
    ] {
        assert!(svg.contains(label), "{label} missing from the plot");
    }
    // the identification is stored as numbers beside the signatures: an FRA
    // class 4 track has its critical wavenumber at 0.8245 rad/m
    let stored: toml::Value =
        toml::from_str(&std::fs::read_to_string(&cal).expect("written")).expect("toml");
    let excitation = &stored["bogies"][0]["signatures"]["excitation"];
    let number = |key: &str| excitation[key].as_float().expect(key);
    assert!((number("speed_mps") - 50.0).abs() < 1e-6);
    assert!((number("critical_rad_per_m") / 0.8245 - 1.0).abs() < 0.1);
    assert!((number("cross_level_ratio") / 0.01 - 1.0).abs() < 0.2);
    // and the sensor noise the signature runs were given: the scenario's
    // 2.5 % of each channel's peak (the recorded peak carries the noise
    // too, a little above the clean one)
    let sigma: Vec<f64> = excitation["sensor_noise"]
        .as_array()
        .expect("sensor noise stored")
        .iter()
        .map(|v| v.as_float().expect("a number"))
        .collect();
    let recorded = std::fs::read_to_string(&healthy).expect("written");
    for (k, s) in sigma.iter().enumerate() {
        let peak = recorded
            .lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .nth(2 + k)
                    .expect("a column")
                    .parse::<f64>()
                    .expect("a number")
                    .abs()
            })
            .fold(0.0f64, f64::max);
        let ratio = s / (0.025 * peak);
        println!("sensor noise, channel {k}: {s:.4e}, {ratio:.3} of 2.5 % of the recorded peak");
        assert!((0.85..=1.02).contains(&ratio), "channel {k}: {sigma:?}");
    }
    let mut right = 0;
    for (bogie, flag) in [("leading", "1"), ("trailing", "2")] {
        let cal_b = if flag == "1" {
            cal.clone()
        } else {
            let c2 = d.join("cal2.toml");
            let o = railfdi(&[
                "calibrate",
                "--input",
                p(&healthy),
                "--out",
                p(&c2),
                "--bogie",
                "2",
            ]);
            assert!(o.status.success(), "{:?}", text(&o));
            c2
        };
        for corner in ["FL", "FR", "RL", "RR"] {
            let t = d.join("fault.toml");
            std::fs::write(
                &t,
                format!("duration_s = 60.0\nseed = 42\n{common}[[faults]]\nbogie = \"{bogie}\"\ncorner = \"{corner}\"\nremaining = 0.5\nonset_s = 10.0\n"),
            )
            .expect("written");
            let run = d.join("run.csv");
            assert!(railfdi(&["simulate", "--config", p(&t), "--out", p(&run)])
                .status
                .success());
            let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal_b)]);
            let (out, err) = text(&o);
            assert!(o.status.success(), "{err}");
            let found = isolated(&out);
            println!("{bogie} {corner} 50 %: {found:?}");
            if let Some((c, pct)) = found {
                if c == corner && (pct - 50.0).abs() <= 15.0 {
                    right += 1;
                }
            }
        }
    }
    println!("{right} of 8 isolated with the remaining damping within 0.15");
    assert_eq!(right, 8);
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn identification_follows_a_varying_speed_and_says_what_else_to_do_when_it_cannot() {
    let d = dir("ramp");
    let t = d.join("ramp.toml");
    let (csv, cal) = (d.join("ramp.csv"), d.join("cal.toml"));
    // a 30 -> 60 m/s ramp: identified segment by segment
    std::fs::write(
        &t,
        "duration_s = 100.0\n[speed]\ntable = [[0.0, 30.0], [100.0, 60.0]]\n",
    )
    .expect("written");
    assert!(railfdi(&["simulate", "--config", p(&t), "--out", p(&csv)])
        .status
        .success());
    let calibrate = ["calibrate", "--input", p(&csv), "--out", p(&cal)];
    let o = railfdi(&calibrate);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("identified excitation: at 30.") && out.contains("(mean 45.0)"),
        "{out}"
    );
    // a speed that swings by 24 m/s every 2 s: no segment to identify from
    let swing: Vec<String> = (0..=50)
        .map(|k| format!("[{}.0, {}.0]", 2 * k, if k % 2 == 0 { 38 } else { 62 }))
        .collect();
    std::fs::write(
        &t,
        format!(
            "duration_s = 100.0\n[speed]\ntable = [{}]\n",
            swing.join(", ")
        ),
    )
    .expect("written");
    assert!(railfdi(&["simulate", "--config", p(&t), "--out", p(&csv)])
        .status
        .success());
    let o = railfdi(&calibrate);
    let (_, err) = text(&o);
    assert!(!o.status.success() && err.contains("within them"), "{err}");
    assert!(err.contains("--signatures consistent"), "{err}");
    let o = railfdi(&[
        "calibrate",
        "--input",
        p(&csv),
        "--out",
        p(&cal),
        "--signatures",
        "consistent",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    std::fs::remove_dir_all(&d).expect("cleaned");
}

/// Speeds of a 30 → 70 → 30 m/s triangle every 300 s, as a scenario's
/// speed table.
fn triangle_table(duration_s: f64) -> String {
    let points: Vec<String> = (0..=(duration_s / 150.0) as usize)
        .map(|k| {
            format!(
                "[{:.1}, {:.1}]",
                150.0 * k as f64,
                if k % 2 == 0 { 30.0 } else { 70.0 }
            )
        })
        .collect();
    format!("[{}]", points.join(", "))
}

#[test]
fn a_sequential_calibration_over_30_to_70_mps_is_quiet_on_healthy_running_and_catches_a_fault_on_a_ramp(
) {
    // FRA class 4, 2.5 % noise: 30 min of healthy running over 30-70 m/s
    // to calibrate; 10 min of healthy running at another speed profile and
    // seed; a front-right 50 % fault from 50 s during a 30 → 70 m/s ramp
    let d = dir("sequential");
    let common = "[track]\nspectrum = \"fra4\"\n[noise]\nlevel = 0.025\n";
    let healthy = format!(
        "duration_s = 1800.0\nseed = 41\n[speed]\ntable = {}\n{common}",
        triangle_table(1800.0)
    );
    let fault = format!(
        "duration_s = 120.0\nseed = 43\n[speed]\ntable = [[0.0, 30.0], [120.0, 70.0]]\n{common}[[faults]]\nbogie = \"leading\"\ncorner = \"FR\"\nremaining = 0.5\nonset_s = 50.0\n"
    );
    let (_, run, cal) = simulate_and_calibrate(
        &d,
        &healthy,
        &fault,
        &["--rule", "hotelling", "--signatures", "none"],
    );
    let stored = std::fs::read_to_string(&cal).expect("read");
    assert!(stored.contains("[bogies.sequential]") && stored.contains("statistic = \"hotelling\""));
    let other = d.join("other.toml");
    std::fs::write(
        &other,
        format!(
            "duration_s = 600.0\nseed = 77\n[speed]\ntable = [[0.0, 50.0], [100.0, 30.0], [250.0, 70.0], [400.0, 40.0], [600.0, 65.0]]\n{common}"
        ),
    )
    .expect("written");
    let other_csv = d.join("other.csv");
    assert!(
        railfdi(&["simulate", "--config", p(&other), "--out", p(&other_csv)])
            .status
            .success()
    );
    let o = railfdi(&["detect", "--input", p(&other_csv), "--calibration", p(&cal)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("0 alarms; 299 blocks"), "{out}");
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    for line in out.lines().filter(|l| l.starts_with("alarm at ")) {
        println!("{line}");
    }
    let alarms: Vec<f64> = out
        .lines()
        .filter_map(|l| l.strip_prefix("alarm at "))
        .filter_map(|l| l.split(' ').next()?.parse().ok())
        .collect();
    assert_eq!(alarms.len(), 1, "{out}");
    // measured 52.25 s, 2.25 s after the onset, as README states; a
    // statistic's first block over the threshold is at most a few blocks
    // of 2 s late
    assert!(alarms[0] > 50.0 && alarms[0] < 55.0, "{out}");
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn a_calibration_at_one_speed_monitors_the_speeds_it_was_asked_to_predict() {
    // FRA class 4, 2.5 % noise: 5 min of healthy running of the leading
    // bogie at a steady 50 m/s, the baseline predicted over 30-70 m/s; the
    // front-left damper at 20 % from 20 s at 30 m/s
    let d = dir("predicted");
    let common = "[track]\nspectrum = \"fra4\"\n[noise]\nlevel = 0.025\n";
    let healthy = format!("duration_s = 300.0\nseed = 61\n[speed]\nconstant_mps = 50.0\n{common}");
    let fault = format!(
        "duration_s = 80.0\nseed = 63\n[speed]\nconstant_mps = 30.0\n{common}[[faults]]\nbogie = \"leading\"\ncorner = \"FL\"\nremaining = 0.2\nonset_s = 20.0\n"
    );
    let (_, run, cal) = simulate_and_calibrate(
        &d,
        &healthy,
        &fault,
        &["--bogie", "1", "--monitor-speeds", "30:70"],
    );
    let stored = std::fs::read_to_string(&cal).expect("read");
    assert!(stored.contains("predicted_mps = [30.0, 70.0]"), "{stored}");
    assert!(stored.contains("hypothesis_speeds_mps"), "{stored}");
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let alarm = out
        .lines()
        .find(|l| l.starts_with("alarm at "))
        .unwrap_or_else(|| panic!("an alarm: {out}"));
    println!("{alarm}");
    assert!(
        alarm.contains("predicted from the vehicle model"),
        "{alarm}"
    );
    assert!(!out.contains("is outside the calibrated speeds"), "{out}");
    assert_eq!(
        isolated(&out).map(|(c, _)| c),
        Some("FL".to_string()),
        "{out}"
    );
    // without the prediction, 30 m/s is outside the calibration and says so
    let plain = d.join("plain.toml");
    let healthy_csv = d.join("healthy.csv");
    let o = railfdi(&[
        "calibrate",
        "--input",
        p(&healthy_csv),
        "--out",
        p(&plain),
        "--bogie",
        "1",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&plain)]);
    let (out, _) = text(&o);
    assert!(
        out.contains("is outside the calibrated speeds (recorded 50.0-50.0 m/s)"),
        "{out}"
    );
    assert!(!out.contains("alarm at "), "{out}");
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn signatures_over_the_recordings_speeds_isolate_faults_on_a_ramp() {
    // FRA class 4, 2.5 % noise: 10 min of healthy running over 30-70 m/s;
    // each leading-bogie damper at 50 % from 20 s during a 30 -> 70 m/s
    // ramp. The calibration simulates signatures at 30, 40, ..., 70 m/s and
    // isolation interpolates them at each row's speed.
    let d = dir("family");
    let common = "[track]\nspectrum = \"fra4\"\n[noise]\nlevel = 0.025\n";
    let healthy = format!(
        "duration_s = 600.0\nseed = 51\n[speed]\ntable = {}\n{common}",
        triangle_table(600.0)
    );
    let fault = |corner: &str| {
        format!(
            "duration_s = 80.0\nseed = 53\n[speed]\ntable = [[0.0, 30.0], [80.0, 70.0]]\n{common}[[faults]]\nbogie = \"leading\"\ncorner = \"{corner}\"\nremaining = 0.5\nonset_s = 20.0\n"
        )
    };
    let (_, _, cal) = simulate_and_calibrate(&d, &healthy, &fault("FL"), &["--rule", "hotelling"]);
    let stored: toml::Value =
        toml::from_str(&std::fs::read_to_string(&cal).expect("written")).expect("toml");
    let speeds: Vec<f64> = stored["bogies"][0]["signatures"]["family"]
        .as_array()
        .expect("a family")
        .iter()
        .map(|m| m["speed_mps"].as_float().expect("a speed"))
        .collect();
    println!("signatures at {speeds:?} m/s");
    assert_eq!(speeds.len(), 5, "{speeds:?}");
    assert!((speeds[0] - 30.0).abs() < 1.5 && (speeds[4] - 70.0).abs() < 1.5);
    let mut right = 0;
    for corner in ["FL", "FR", "RL", "RR"] {
        let t = d.join("fault.toml");
        std::fs::write(&t, fault(corner)).expect("written");
        let run = d.join("run.csv");
        assert!(railfdi(&["simulate", "--config", p(&t), "--out", p(&run)])
            .status
            .success());
        let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{err}");
        let found = isolated(&out);
        println!("leading {corner} 50 % on the ramp: {found:?}");
        if let Some((c, pct)) = found {
            if c == corner && (pct - 50.0).abs() <= 15.0 {
                right += 1;
            }
        }
    }
    println!("{right} of 4 isolated with the remaining damping within 0.15");
    assert_eq!(right, 4);
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn the_excitation_plot_is_drawn_without_signatures_too() {
    let d = dir("excitation");
    let (t, csv, cal, svg) = (
        d.join("s.toml"),
        d.join("s.csv"),
        d.join("cal.toml"),
        d.join("e.svg"),
    );
    let calibrate = [
        "calibrate",
        "--input",
        p(&csv),
        "--out",
        p(&cal),
        "--signatures",
        "none",
        "--svg",
        p(&svg),
    ];
    std::fs::write(&t, "duration_s = 100.0\n").expect("written");
    assert!(railfdi(&["simulate", "--config", p(&t), "--out", p(&csv)])
        .status
        .success());
    let o = railfdi(&calibrate);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("identified excitation: at 50.0 m/s"), "{out}");
    assert!(std::fs::read_to_string(&svg)
        .expect("plot written")
        .contains("pitch, recording"));
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn recordings_at_1024_and_3000_hz_round_trip_through_simulate_and_detect() {
    let d = dir("rates");
    for rate in [1024.0, 3000.0] {
        let (t, csv) = (d.join("s.toml"), d.join("s.csv"));
        std::fs::write(&t, format!("duration_s = 8.0\nsample_rate_hz = {rate}\n"))
            .expect("written");
        let o = railfdi(&["simulate", "--config", p(&t), "--out", p(&csv)]);
        assert!(o.status.success(), "{:?}", text(&o));
        let o = railfdi(&["detect", "--input", p(&csv)]);
        let (out, err) = text(&o);
        assert!(o.status.success(), "{rate} Hz: {err}");
        assert!(out.contains(&format!("at {rate:.0} Hz")), "{out}");
    }
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
#[cfg(unix)]
fn a_reader_that_closes_early_ends_the_output_quietly() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    // as `railfdi detect … | head -0`: the reader is gone before the first
    // line (the command reads its 30 000 rows first), so every write hits a
    // closed pipe; the command must end as command-line tools do, by
    // SIGPIPE, not with a panic and a backtrace
    let d = dir("pipe");
    let t = d.join("s.toml");
    std::fs::write(&t, "duration_s = 30.0\n").expect("written");
    let csv = d.join("s.csv");
    assert!(railfdi(&["simulate", "--config", p(&t), "--out", p(&csv)])
        .status
        .success());
    let cal = d.join("c.toml");
    let other = d.join("o.csv");
    // every subcommand that reads before it writes (so the reader is gone
    // by the first line; a short `--help` may fit the pipe's buffer first)
    for args in [
        vec!["detect", "--input", p(&csv)],
        vec!["simulate", "--config", p(&t), "--out", p(&other)],
        vec![
            "calibrate",
            "--input",
            p(&csv),
            "--out",
            p(&cal),
            "--signatures",
            "none",
        ],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_railfdi"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("runs");
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("ends");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(
            out.status.signal(),
            Some(13),
            "{args:?}: {:?}: {err}",
            out.status
        );
    }
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn a_record_with_no_indicator_row_or_an_absurd_sample_is_an_error_not_zeros_or_nan() {
    let d = dir("degenerate");
    let write = |name: &str, rows: &mut dyn Iterator<Item = String>| {
        let path = d.join(name);
        let mut text = String::from("time_s,speed_mps,bounce,pitch,roll\n");
        for r in rows {
            text.push_str(&r);
            text.push('\n');
        }
        std::fs::write(&path, text).expect("written");
        path
    };
    let wave = |i: usize| {
        let t = i as f64 * 0.01;
        (t.sin(), (1.3 * t).cos(), (0.7 * t).sin())
    };
    // shorter than a window; all at standstill
    let short = write(
        "short.csv",
        &mut (0..3).map(|i| {
            format!(
                "{},50,{},{},{}",
                i as f64 / 1000.0,
                wave(i).0,
                wave(i).1,
                wave(i).2
            )
        }),
    );
    let still = write(
        "still.csv",
        &mut (0..5000).map(|i| {
            format!(
                "{:.3},0,{},{},{}",
                i as f64 / 1000.0,
                wave(i).0,
                wave(i).1,
                wave(i).2
            )
        }),
    );
    for (path, gaps) in [(&short, "0 of them gaps"), (&still, "5000 of them gaps")] {
        let o = railfdi(&["detect", "--input", p(path)]);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{out}{err}");
        assert!(
            err.contains("no indicator row") && err.contains(gaps),
            "{err}"
        );
        assert!(
            err.contains("needs 2.2 s of consecutive usable frames"),
            "{err}"
        );
        assert!(!out.contains("= 0.0000"), "{out}");
    }
    // one sample of 1e300 is a gap named by row, channel and value; the
    // indicators after it are finite
    let huge = write(
        "huge.csv",
        &mut (0..5000).map(|i| {
            let (b, p, r) = wave(i);
            let b = if i == 2500 { 1e300 } else { b };
            format!("{:.3},50,{b},{p},{r}", i as f64 / 1000.0)
        }),
    );
    let o = railfdi(&["detect", "--input", p(&huge)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains(
            "gap at line 2502: frame 2500: bounce = 1e300 is outside the physical range ±1e6"
        ),
        "{out}"
    );
    assert!(!out.contains("NaN"), "{out}");
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn the_example_files_are_what_the_commands_read() {
    // examples/scenario.toml as the README runs it, and the vehicle file
    let d = dir("examples");
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");
    let out = d.join("run.csv");
    let o = railfdi(&[
        "simulate",
        "--config",
        &format!("{root}/scenario.toml"),
        "--out",
        p(&out),
        "--vehicle",
        &format!("{root}/vehicle.toml"),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let csv = std::fs::read_to_string(&out).expect("written");
    // 20 s at 1000 Hz and a header
    assert_eq!(csv.lines().count(), 20_001);
    // README's quick start: calibrate on examples/healthy.toml's run,
    // detect on examples/scenario.toml's, whose leading FL damper is at
    // 50 % from 5 s
    let (healthy, run, cal) = (
        d.join("healthy.csv"),
        d.join("run2.csv"),
        d.join("cal.toml"),
    );
    for (config, out) in [("healthy", &healthy), ("scenario", &run)] {
        let config = format!("{root}/{config}.toml");
        let o = railfdi(&["simulate", "--config", &config, "--out", p(out)]);
        assert!(o.status.success(), "{:?}", text(&o));
    }
    let o = railfdi(&["calibrate", "--input", p(&healthy), "--out", p(&cal)]);
    assert!(o.status.success(), "{:?}", text(&o));
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let vehicle = out
        .lines()
        .find(|l| l.starts_with("vehicle: "))
        .unwrap_or_else(|| panic!("a finding: {out}"));
    assert!(
        vehicle.contains("the FL damper of the leading bogie"),
        "{vehicle}"
    );
    let (corner, pct) = isolated(&out).unwrap_or_else(|| panic!("{out}"));
    assert!(corner == "FL" && (pct - 50.0).abs() <= 15.0, "{out}");
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn detect_refuses_a_calibration_of_another_detector_or_sample_rate() {
    let d = dir("mismatch");
    let (t, csv, cal) = (d.join("s.toml"), d.join("s.csv"), d.join("cal.toml"));
    std::fs::write(&t, "duration_s = 100.0\n").expect("written");
    for args in [
        vec!["simulate", "--config", p(&t), "--out", p(&csv)],
        vec![
            "calibrate",
            "--input",
            p(&csv),
            "--out",
            p(&cal),
            "--signatures",
            "none",
        ],
    ] {
        let o = railfdi(&args);
        assert!(o.status.success(), "{args:?}: {:?}", text(&o));
    }
    let o = railfdi(&[
        "detect",
        "--input",
        p(&csv),
        "--calibration",
        p(&cal),
        "--detector",
        "rms",
    ]);
    refused(
        &o,
        1,
        "--detector rms but the calibration is for ccf_coefficient",
    );
    let fast = d.join("fast.csv");
    std::fs::write(&t, "duration_s = 10.0\nsample_rate_hz = 1024.0\n").expect("written");
    assert!(railfdi(&["simulate", "--config", p(&t), "--out", p(&fast)])
        .status
        .success());
    let o = railfdi(&["detect", "--input", p(&fast), "--calibration", p(&cal)]);
    refused(
        &o,
        1,
        "the recording is sampled at 1024.0 Hz, the calibration at 1000.0 Hz",
    );
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn simulate_and_compare_are_byte_for_byte_reproducible() {
    let d = dir("determinism");
    // simulate: the same seed gives the same file, another seed another
    let t = d.join("s.toml");
    let file = |seed: u64, name: &str| {
        std::fs::write(
            &t,
            format!("duration_s = 5.0\nseed = {seed}\n[noise]\nlevel = 0.02\n"),
        )
        .expect("written");
        let out = d.join(name);
        assert!(railfdi(&["simulate", "--config", p(&t), "--out", p(&out)])
            .status
            .success());
        std::fs::read(&out).expect("written")
    };
    let (a, b, c) = (file(7, "a.csv"), file(7, "b.csv"), file(8, "c.csv"));
    assert!(a == b, "the same seed gave different files");
    assert!(a != c, "another seed gave the same file");
    // compare: every file of the report is the same with 1 and 2 threads
    // (a thread per vehicle: more would sit idle)
    let report = |jobs: &str| {
        let out = d.join(format!("compare-{jobs}"));
        let o = railfdi(&[
            "compare",
            // the default alone (it is always the first variant)
            "--variants",
            "ccf_coefficient/glr",
            "--speeds",
            "50",
            "--tracks",
            "thesis,fra4",
            "--dampers",
            "linear",
            "--varying-speed",
            "none",
            "--healthy-seconds",
            "120",
            "--faulty",
            "1",
            "--fresh",
            "1",
            "--long-seconds",
            "0",
            "--jobs",
            jobs,
            "--out",
            p(&out),
        ]);
        assert!(o.status.success(), "{:?}", text(&o));
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&out)
            .expect("written")
            .map(|e| {
                let e = e.expect("entry");
                (
                    e.file_name().to_string_lossy().to_string(),
                    std::fs::read(e.path()).expect("read"),
                )
            })
            .collect();
        files.sort();
        files
    };
    let one = report("1");
    assert!(one.iter().any(|(n, _)| n == "compare.md"));
    for jobs in ["2"] {
        let other = report(jobs);
        assert_eq!(
            one.iter().map(|f| &f.0).collect::<Vec<_>>(),
            other.iter().map(|f| &f.0).collect::<Vec<_>>()
        );
        for ((name, x), (_, y)) in one.iter().zip(&other) {
            assert!(x == y, "{name} differs between 1 and {jobs} threads");
        }
    }
    std::fs::remove_dir_all(&d).expect("cleaned");
}

/// `(time, rest of the line)` of each event `detect` printed: alarms,
/// clearances, speed-range changes.
fn events(out: &str) -> Vec<(f64, String)> {
    out.lines()
        .filter(|l| {
            ["alarm at ", "cleared at ", "speed "]
                .iter()
                .any(|p| l.starts_with(p))
        })
        .filter_map(|l| {
            let at = l.find(" at ")? + 4;
            let t: f64 = l[at..].split(' ').next()?.parse().ok()?;
            Some((t, l.to_string()))
        })
        .collect()
}

#[test]
fn a_dropout_and_timestamp_jitter_change_no_event_outside_the_gap() {
    let d = dir("dropout");
    // a 25 % fault: behind the shipped low-pass a 50 % one raises no alarm
    // in these 60 s with either decision without signatures (Hotelling's
    // T², the per-window rule), and the test needs an alarm on both sides
    // of the dropout
    let fault = "duration_s = 120.0\nseed = 3\n[[faults]]\nbogie = \"leading\"\ncorner = \"FL\"\nremaining = 0.25\nonset_s = 60.0\n";
    let (healthy, run, cal) = simulate_and_calibrate(
        &d,
        "duration_s = 300.0\nseed = 42\n",
        fault,
        &["--rule", "hotelling", "--signatures", "none"],
    );
    let cal_window = d.join("cal_window.toml");
    let o = railfdi(&[
        "calibrate",
        "--input",
        p(&healthy),
        "--out",
        p(&cal_window),
        "--signatures",
        "none",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    // the same run with every timestamp moved by up to ±0.2 ms and no
    // samples in [30, 31) s
    let clean = std::fs::read_to_string(&run).expect("written");
    let mut lines = clean.lines();
    let mut damaged = format!("{}\n", lines.next().expect("a header"));
    for (k, l) in lines.enumerate() {
        let (t, rest) = l.split_once(',').expect("a row");
        let t: f64 = t.parse().expect("a time");
        if (30.0..31.0).contains(&t) {
            continue;
        }
        let jitter = 2e-4 * (1.7 * k as f64).sin();
        damaged.push_str(&format!("{:.6},{rest}\n", t + jitter));
    }
    let gapped = d.join("gapped.csv");
    std::fs::write(&gapped, damaged).expect("written");
    // windows touching the gap: from a window and the settle margin before
    // it to the settle time and a block after it
    let touches = |t: f64| (30.0 - 2.2..31.0 + 2.2 + 2.0).contains(&t);
    for calibration in [&cal, &cal_window] {
        let detect = |input: &Path| {
            let o = railfdi(&[
                "detect",
                "--input",
                p(input),
                "--calibration",
                p(calibration),
            ]);
            let (out, err) = text(&o);
            assert!(o.status.success(), "{err}");
            out
        };
        let (a, b) = (detect(&run), detect(&gapped));
        println!("clean:\n{a}\nwith the dropout and jitter:\n{b}");
        assert!(
            b.contains("dropout at line 30002: no samples from 29.99"),
            "{b}"
        );
        assert!(b.contains("1 dropouts (1000 frames missing)"), "{b}");
        assert!(b.contains(&format!("read {} rows", 120_000 - 1000)), "{b}");
        let outside = |e: Vec<(f64, String)>| -> Vec<String> {
            e.into_iter()
                .filter(|(t, _)| !touches(*t))
                .map(|(_, l)| l)
                .collect()
        };
        let (ea, eb) = (outside(events(&a)), outside(events(&b)));
        assert!(!ea.is_empty(), "the fault raises an alarm: {a}");
        assert_eq!(ea, eb);
    }
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
#[cfg(feature = "fleet")]
fn fleet_gives_every_bogie_the_events_detect_gives_its_file() {
    let d = dir("fleet");
    let healthy = d.join("healthy.toml");
    std::fs::write(&healthy, "duration_s = 300.0\nseed = 42\n").expect("written");
    let healthy_csv = d.join("healthy.csv");
    assert!(railfdi(&[
        "simulate",
        "--config",
        p(&healthy),
        "--out",
        p(&healthy_csv)
    ])
    .status
    .success());
    for bogie in ["1", "2"] {
        let cal = d.join(format!("cal{bogie}.toml"));
        let o = railfdi(&[
            "calibrate",
            "--input",
            p(&healthy_csv),
            "--out",
            p(&cal),
            "--bogie",
            bogie,
            "--rule",
            "hotelling",
            "--signatures",
            "none",
        ]);
        assert!(o.status.success(), "{:?}", text(&o));
    }
    let recordings = d.join("archive");
    std::fs::create_dir_all(&recordings).expect("dir");
    let mut table = String::from("vehicle_id,bogie,calibration\n");
    let vehicles = [
        ("V1", "seed = 11\n"),
        (
            "V2",
            "seed = 12\n[[faults]]\nbogie = \"leading\"\ncorner = \"FL\"\nremaining = 0.5\nonset_s = 20.0\n",
        ),
        (
            "V3",
            "seed = 13\n[[faults]]\nbogie = \"trailing\"\ncorner = \"RR\"\nremaining = 0.25\nonset_s = 10.0\n",
        ),
    ];
    for (id, body) in vehicles {
        let t = d.join(format!("{id}.toml"));
        std::fs::write(&t, format!("duration_s = 60.0\n{body}")).expect("written");
        let out = recordings.join(format!("{id}.parquet"));
        let o = railfdi(&[
            "simulate",
            "--config",
            p(&t),
            "--out",
            p(&out),
            "--vehicle-id",
            id,
        ]);
        assert!(o.status.success(), "{:?}", text(&o));
        table.push_str(&format!("{id},1,cal1.toml\n{id},2,cal2.toml\n"));
    }
    let calibrations = d.join("calibrations.csv");
    std::fs::write(&calibrations, &table).expect("written");
    let (events, summary) = (d.join("events.csv"), d.join("summary.csv"));
    let o = railfdi(&[
        "fleet",
        "--recordings",
        p(&recordings),
        "--calibrations",
        p(&calibrations),
        "--events",
        p(&events),
        "--summary",
        p(&summary),
        "--jobs",
        "2",
    ]);
    let (out, err) = text(&o);
    println!("{out}{err}");
    assert!(o.status.success(), "{err}");
    assert!(out.contains("6 bogies"), "{out}");
    let fleet_events = std::fs::read_to_string(&events).expect("written");
    let summary = std::fs::read_to_string(&summary).expect("written");
    // the same rows as `detect` writes for each file and bogie alone
    for (id, _) in vehicles {
        for bogie in ["1", "2"] {
            let mine = d.join(format!("{id}-{bogie}.csv"));
            let o = railfdi(&[
                "detect",
                "--input",
                p(&recordings.join(format!("{id}.parquet"))),
                "--calibration",
                p(&d.join(format!("cal{bogie}.toml"))),
                "--events",
                p(&mine),
            ]);
            assert!(o.status.success(), "{:?}", text(&o));
            let alone = std::fs::read_to_string(&mine).expect("written");
            let prefix = format!("{id},{bogie},");
            let fleet_rows: Vec<&str> = fleet_events
                .lines()
                .filter(|l| l.starts_with(&prefix))
                .collect();
            // the vehicle's finding is the bogie's own when it alarmed
            let alone_rows: Vec<&str> = alone
                .lines()
                .skip(1)
                .filter(|l| l.starts_with(&prefix))
                .collect();
            assert_eq!(fleet_rows, alone_rows, "{id} bogie {bogie}");
        }
    }
    let alarmed: Vec<&str> = summary
        .lines()
        .filter(|l| l.contains("change the") || l.contains("inspect"))
        .collect();
    assert_eq!(alarmed.len(), 2, "{summary}");
    assert!(
        alarmed[0].starts_with("V2,1,") && alarmed[1].starts_with("V3,2,"),
        "{summary}"
    );
    // each vehicle's finding: the bogie that alarmed, or none
    let findings: Vec<&str> = fleet_events
        .lines()
        .filter(|l| l.contains(",finding,"))
        .map(|l| &l[..l.find(",finding,").unwrap_or(0)])
        .collect();
    assert_eq!(findings, ["V1,0", "V2,1", "V3,2"], "{fleet_events}");
    // a vehicle without a calibration is named, and nothing is written
    std::fs::write(&calibrations, table.replace("V3,2,cal2.toml\n", "")).expect("written");
    let o = railfdi(&[
        "fleet",
        "--recordings",
        p(&recordings),
        "--calibrations",
        p(&calibrations),
    ]);
    refused(
        &o,
        1,
        "vehicle `V3` bogie 2: the vehicle's calibration has no trailing bogie (it has the leading)",
    );
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn calibrate_reads_standard_input_and_a_named_pipe_as_it_reads_a_file() {
    use std::io::Write;
    use std::process::Stdio;
    // calibrate reads its record twice (baseline, then the threshold on
    // deviations from it), so standard input is spooled on the first pass:
    // the calibration must be the file's, byte for byte
    let d = dir("calibrate-stdin");
    let t = d.join("h.toml");
    std::fs::write(&t, "duration_s = 120.0\nseed = 3\n").expect("written");
    let whole = d.join("whole.csv");
    assert!(
        railfdi(&["simulate", "--config", p(&t), "--out", p(&whole)])
            .status
            .success()
    );
    // a 1 s dropout at 60 s
    let written = std::fs::read_to_string(&whole).expect("read");
    let kept: String = written
        .lines()
        .enumerate()
        .filter(|(k, _)| !(60_001..61_001).contains(k))
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    let csv = d.join("h.csv");
    std::fs::write(&csv, &kept).expect("written");
    let (from_file, from_stdin) = (d.join("file.toml"), d.join("stdin.toml"));
    let args = |input: &str, out: &Path| {
        vec![
            "calibrate".to_string(),
            "--input".into(),
            input.into(),
            "--out".into(),
            p(out).into(),
            "--rule".into(),
            "hotelling".into(),
            // the nominal vehicle's signatures: the input path is what is
            // tested, not the adaptation to the vehicle (a third of the
            // time)
            "--tolerance".into(),
            "0".into(),
        ]
    };
    let o = railfdi(
        &args(p(&csv), &from_file)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    let (file_out, err) = text(&o);
    assert!(o.status.success(), "{file_out}{err}");
    assert!(
        file_out.contains("1 dropouts (the first from"),
        "{file_out}"
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_railfdi"))
        .args(args("-", &from_stdin))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(kept.as_bytes())
        .expect("fed");
    let o = child.wait_with_output().expect("ends");
    let (stdin_out, err) = text(&o);
    assert!(o.status.success(), "{stdin_out}{err}");
    assert_eq!(
        std::fs::read_to_string(&from_file).expect("file calibration"),
        std::fs::read_to_string(&from_stdin).expect("stdin calibration")
    );
    assert_eq!(
        file_out.replace(p(&csv), "-").replace(p(&from_file), "OUT"),
        stdin_out.replace(p(&from_stdin), "OUT")
    );
    // a named pipe can be read once too: copied as standard input is,
    // where reopening it for the second pass would wait for a writer
    let fifo = d.join("h.fifo");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let writer = {
        let (fifo, kept) = (fifo.clone(), kept.clone());
        std::thread::spawn(move || std::fs::write(&fifo, kept).expect("fed through the pipe"))
    };
    let from_fifo = d.join("fifo.toml");
    let o = railfdi(
        &args(p(&fifo), &from_fifo)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    writer.join().expect("writer ends");
    let (fifo_out, err) = text(&o);
    assert!(o.status.success(), "{fifo_out}{err}");
    assert_eq!(
        std::fs::read_to_string(&from_file).expect("file calibration"),
        std::fs::read_to_string(&from_fifo).expect("pipe calibration")
    );
    std::fs::remove_dir_all(&d).expect("cleaned");
}

/// Healthy and faulty scenario files of both bogies, FRA 4 at 50 m/s with
/// 2.5 % noise; the fault on the trailing bogie's RL damper at 50 % from
/// 10 s.
fn two_bogie_scenarios(d: &Path) -> (PathBuf, PathBuf) {
    let common =
        "[speed]\nconstant_mps = 50.0\n[track]\nspectrum = \"fra4\"\n[noise]\nlevel = 0.025\n";
    let healthy = d.join("healthy.toml");
    std::fs::write(&healthy, format!("duration_s = 300.0\nseed = 61\n{common}")).expect("written");
    let fault = d.join("fault.toml");
    std::fs::write(
        &fault,
        format!("duration_s = 60.0\nseed = 62\n{common}[[faults]]\nbogie = \"trailing\"\ncorner = \"RL\"\nremaining = 0.5\nonset_s = 10.0\n"),
    )
    .expect("written");
    (healthy, fault)
}

#[test]
fn with_no_flags_calibrate_and_detect_name_the_faulty_bogie_and_damper() {
    let d = dir("no-flags");
    let (healthy_toml, fault_toml) = two_bogie_scenarios(&d);
    let (healthy, run, cal) = (d.join("healthy.csv"), d.join("run.csv"), d.join("cal.toml"));
    for args in [
        vec![
            "simulate",
            "--config",
            p(&healthy_toml),
            "--out",
            p(&healthy),
        ],
        vec!["simulate", "--config", p(&fault_toml), "--out", p(&run)],
        vec!["calibrate", "--input", p(&healthy), "--out", p(&cal)],
    ] {
        let o = railfdi(&args);
        assert!(o.status.success(), "{args:?}: {:?}", text(&o));
    }
    let stored: toml::Value =
        toml::from_str(&std::fs::read_to_string(&cal).expect("written")).expect("toml");
    let bogies: Vec<&str> = stored["bogies"]
        .as_array()
        .expect("a table per bogie")
        .iter()
        .map(|b| b["bogie"].as_str().expect("named"))
        .collect();
    assert_eq!(bogies, ["leading", "trailing"]);
    let o = railfdi(&["detect", "--input", p(&run), "--calibration", p(&cal)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    let verdict = out
        .lines()
        .find(|l| l.starts_with("vehicle: "))
        .expect("the vehicle's finding");
    assert!(
        verdict.contains("alarm on the trailing bogie")
            && verdict.contains("the RL damper of the trailing bogie")
            && verdict.contains("(95 %: "),
        "{out}"
    );
    // the estimate is reported again after one window of rows after the
    // alarm (2000 at 1 kHz) and each time they double, within its interval
    let estimates: Vec<(usize, f64, f64, f64)> = out
        .lines()
        .filter(|l| l.starts_with("estimate at "))
        .map(|l| {
            let number = |after: &str, until: &str| -> f64 {
                let rest = &l[l.find(after).expect("field") + after.len()..];
                rest[..rest.find(until).expect("end")]
                    .trim()
                    .parse()
                    .expect("a number")
            };
            let rows = number(") from ", " rows") as usize;
            let remaining = number("about ", " %");
            let lo = number("(95 %: ", "-");
            let hi = number(&format!("(95 %: {lo:.0}-"), " %)");
            (rows, remaining, lo, hi)
        })
        .collect();
    assert!(estimates.len() >= 3, "{out}");
    for (k, (rows, remaining, lo, hi)) in estimates.iter().enumerate() {
        assert_eq!(*rows, 2000 << k, "{out}");
        assert!(lo <= remaining && remaining <= hi, "{out}");
    }
    // one bogie alone with --bogie, and a bogie the file does not have
    let o = railfdi(&[
        "detect",
        "--input",
        p(&run),
        "--calibration",
        p(&cal),
        "--bogie",
        "1",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("0 alarms;") && out.contains("glr threshold") && !out.contains("vehicle: "),
        "{out}"
    );
    let one = d.join("one.toml");
    let o = railfdi(&[
        "calibrate",
        "--input",
        p(&healthy),
        "--out",
        p(&one),
        "--bogie",
        "2",
        "--signatures",
        "none",
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    refused(
        &railfdi(&[
            "detect",
            "--input",
            p(&run),
            "--calibration",
            p(&one),
            "--bogie",
            "1",
        ]),
        1,
        "--bogie leading: the leading bogie is not calibrated (the calibration has trailing)",
    );
    // a drawing names one bogie
    refused(
        &railfdi(&[
            "detect",
            "--input",
            p(&run),
            "--calibration",
            p(&cal),
            "--svg",
            p(&d.join("x.svg")),
        ]),
        1,
        "name one with --bogie 1 or --bogie 2",
    );
    std::fs::remove_dir_all(&d).expect("cleaned");
}

#[test]
fn the_evaluation_and_calibrate_write_the_same_calibration() {
    let d = dir("same-calibration");
    let (healthy_toml, _) = two_bogie_scenarios(&d);
    let (healthy, cal) = (d.join("healthy.csv"), d.join("cal.toml"));
    for args in [
        vec![
            "simulate",
            "--config",
            p(&healthy_toml),
            "--out",
            p(&healthy),
        ],
        vec!["calibrate", "--input", p(&healthy), "--out", p(&cal)],
    ] {
        let o = railfdi(&args);
        assert!(o.status.success(), "{args:?}: {:?}", text(&o));
    }
    let read = |bogie| {
        let file = std::fs::File::open(&healthy).expect("opens");
        railfdi_recording::samples::parse(file, "healthy.csv", bogie).expect("reads")
    };
    let (leading, trailing) = (
        read(railfdi_core::Bogie::Leading),
        read(railfdi_core::Bogie::Trailing),
    );
    let calibration = railfdi_eval::shipped::calibrate_vehicle(
        &railfdi_detect::CalibratorConfig::default(),
        leading.sample_rate_hz,
        &[
            (railfdi_core::Bogie::Leading, &leading.frames),
            (railfdi_core::Bogie::Trailing, &trailing.frames),
        ],
    )
    .expect("calibrates");
    let text_of_evaluation = toml::to_string(&calibration.to_stored()).expect("toml");
    assert!(
        text_of_evaluation == std::fs::read_to_string(&cal).expect("written"),
        "the evaluation's calibration differs from calibrate's"
    );
    std::fs::remove_dir_all(&d).expect("cleaned");
}
