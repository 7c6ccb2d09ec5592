//! The bad-input catalogue: every malformed or hostile input below is run
//! through the command line and its exit code and message are written as a
//! table. The table must equal `docs/RELIABILITY.md`, so the document
//! cannot drift from the code: when a message changes on purpose,
//! regenerate it with
//!
//! ```sh
//! RAILFDI_BLESS=1 cargo test -p railfdi-cli --features fleet --test reliability
//! ```

use std::path::{Path, PathBuf};
use std::process::Command;

/// One input: where it goes, what it is, its files and the command.
struct Case {
    group: &'static str,
    what: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    args: Vec<&'static str>,
}

fn case(
    group: &'static str,
    what: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    args: &[&'static str],
) -> Case {
    Case {
        group,
        what,
        files,
        args: args.to_vec(),
    }
}

const HEADER: &str = "time_s,speed_mps,bounce,pitch,roll\n";

/// `n` rows at 1 kHz and `speed` m/s of a bounded wobble.
fn rows(n: usize, speed: f64) -> String {
    (0..n)
        .map(|k| {
            let t = k as f64;
            format!(
                "{:.3},{speed},{:.4},{:.4},{:.4}\n",
                t / 1000.0,
                (0.37 * t).sin(),
                (0.11 * t).cos(),
                (0.05 * t).sin()
            )
        })
        .collect()
}

fn recording(body: &str) -> Vec<(&'static str, Vec<u8>)> {
    vec![("in.csv", body.as_bytes().to_vec())]
}

fn detect(what: &'static str, body: String) -> Case {
    case(
        "recording",
        what,
        recording(&body),
        &["detect", "--input", "in.csv"],
    )
}

fn scenario(what: &'static str, toml: &str) -> Case {
    case(
        "scenario",
        what,
        vec![("s.toml", toml.as_bytes().to_vec())],
        &["simulate", "--config", "s.toml", "--out", "o.csv"],
    )
}

fn vehicle(what: &'static str, toml: &str) -> Case {
    case(
        "vehicle file",
        what,
        vec![
            ("s.toml", b"duration_s = 2.0\n".to_vec()),
            ("v.toml", toml.as_bytes().to_vec()),
        ],
        &[
            "simulate",
            "--config",
            "s.toml",
            "--vehicle",
            "v.toml",
            "--out",
            "o.csv",
        ],
    )
}

fn profile(what: &'static str, csv: String) -> Case {
    case(
        "measured profile",
        what,
        vec![
            (
                "s.toml",
                b"duration_s = 2.0\n[track]\nmeasured = \"p.csv\"\n".to_vec(),
            ),
            ("p.csv", csv.into_bytes()),
        ],
        &["simulate", "--config", "s.toml", "--out", "o.csv"],
    )
}

/// A uniform measured profile of `n` points every `dx` m.
fn profile_rows(n: usize, dx: f64) -> String {
    let mut s = String::from("distance_m,left_m,right_m\n");
    for k in 0..n {
        let x = k as f64 * dx;
        s.push_str(&format!(
            "{x:.3},{:.6},{:.6}\n",
            1e-3 * (0.3 * x).sin(),
            1e-3 * (0.2 * x).cos()
        ));
    }
    s
}

fn calibration(what: &'static str, text: String) -> Case {
    case(
        "calibration file",
        what,
        vec![
            (
                "in.csv",
                format!("{HEADER}{}", rows(3000, 50.0)).into_bytes(),
            ),
            ("c.toml", text.into_bytes()),
        ],
        &["detect", "--input", "in.csv", "--calibration", "c.toml"],
    )
}

fn cases(good_calibration: &str) -> Vec<Case> {
    let ok = rows(3000, 50.0);
    let mut binary: Vec<u8> = (0..2000u32).map(|k| (k * 7919 % 251) as u8).collect();
    binary[0] = 0xff;
    let edit = |from: &str, to: &str| {
        assert!(good_calibration.contains(from), "{from}");
        good_calibration.replacen(from, to, 1)
    };
    let threshold = good_calibration
        .lines()
        .find(|l| l.starts_with("threshold = "))
        .expect("a threshold line")
        .to_string();
    // extended below by the features' cases
    #[allow(unused_mut)]
    let mut cases = vec![
        detect("empty file", String::new()),
        detect("header only", HEADER.into()),
        detect("one data row", format!("{HEADER}0.000,50,0.1,0.2,0.3\n")),
        detect(
            "a wanted column missing",
            "time_s,speed_mps,bounce,roll\n0.000,50,0.1,0.3\n".into(),
        ),
        detect(
            "a wanted column twice",
            "time_s,speed_mps,bounce,pitch,roll,pitch\n0.000,50,0.1,0.2,0.3,9\n".into(),
        ),
        detect(
            "a huge header (10 000 columns, none wanted)",
            format!(
                "{}\n1\n",
                (0..10_000)
                    .map(|k| format!("c{k}"))
                    .collect::<Vec<_>>()
                    .join(",")
            ),
        ),
        case(
            "recording",
            "binary junk",
            vec![("in.csv", binary)],
            &["detect", "--input", "in.csv"],
        ),
        detect(
            "a cell that is not a number",
            format!("{HEADER}0.000,50,0.1,0.2,0.3\n0.001,50,0.1,abc,0.3\n"),
        ),
        detect(
            "a NaN cell",
            format!("{HEADER}0.000,50,0.1,0.2,0.3\n0.001,50,NaN,0.2,0.3\n"),
        ),
        detect(
            "an infinite cell",
            format!("{HEADER}0.000,50,0.1,0.2,0.3\n0.001,50,0.1,-inf,0.3\n"),
        ),
        detect(
            "a row cut short",
            format!("{HEADER}0.000,50,0.1,0.2,0.3\n0.001,50,0.1\n"),
        ),
        detect(
            "time going backwards",
            format!("{HEADER}0.000,50,0.1,0.2,0.3\n0.002,50,0.1,0.2,0.3\n0.001,50,0.1,0.2,0.3\n"),
        ),
        detect(
            "a repeated time",
            format!("{HEADER}0.000,50,0.1,0.2,0.3\n0.000,50,0.1,0.2,0.3\n"),
        ),
        detect(
            "a 2 s dropout in the time column (a gap: reported, windows restart)",
            format!("{HEADER}{}5.000,50,0.1,0.2,0.3\n", rows(3000, 50.0)),
        ),
        detect(
            "timestamps jittered by 0.2 ms (accepted as they are)",
            format!(
                "{HEADER}{}",
                rows(3000, 50.0)
                    .lines()
                    .enumerate()
                    .map(|(k, l)| {
                        let (t, rest) = l.split_once(',').expect("a row");
                        let j = if k % 3 == 1 { 0.0002 } else { 0.0 };
                        format!("{:.4},{rest}\n", t.parse::<f64>().expect("a time") + j)
                    })
                    .collect::<String>()
            ),
        ),
        detect(
            "a step a fifth of the usual one",
            format!("{HEADER}{}2.9992,50,0.1,0.2,0.3\n", rows(3000, 50.0)),
        ),
        detect(
            "shorter than a window",
            format!("{HEADER}{}", rows(1500, 50.0)),
        ),
        detect("all at standstill", format!("{HEADER}{}", rows(3000, 0.0))),
        detect(
            "speed below the minimum (5 m/s)",
            format!("{HEADER}{}", rows(3000, 5.0)),
        ),
        detect(
            "a sample of 1e300 (a gap, not NaN)",
            format!(
                "{HEADER}{}",
                rows(3000, 50.0).replacen("0.000,50,0.0000", "0.000,50,1e300", 1)
            ),
        ),
        detect(
            "byte-order mark and CRLF line ends (read as plain CSV)",
            format!("\u{feff}{HEADER}{ok}").replace('\n', "\r\n"),
        ),
        case(
            "recording",
            "no such file",
            Vec::new(),
            &["detect", "--input", "missing.csv"],
        ),
        case(
            "recording",
            "a bogie that is not there",
            recording(&format!("{HEADER}{ok}")),
            &["detect", "--input", "in.csv", "--bogie", "3"],
        ),
        case(
            "recording",
            "the trailing bogie's columns absent",
            recording(&format!("{HEADER}{ok}")),
            &["detect", "--input", "in.csv", "--bogie", "2"],
        ),
        scenario("not TOML", "duration_s = = 3\n"),
        scenario("an unknown key", "duratoin_s = 3.0\n"),
        scenario("a wrong type", "duration_s = \"long\"\n"),
        scenario("a zero sample rate", "sample_rate_hz = 0.0\n"),
        scenario("a negative speed", "[speed]\nconstant_mps = -5.0\n"),
        scenario(
            "both speed forms",
            "[speed]\nconstant_mps = 50.0\ntable = [[0.0, 30.0], [10.0, 60.0]]\n",
        ),
        scenario("an unknown damper law", "damper = \"stiff\"\n"),
        scenario("an unknown input variant", "input = \"sideways\"\n"),
        scenario("an unknown spectrum", "[track]\nspectrum = \"fra9\"\n"),
        scenario("an unknown generator", "[track]\ngenerator = \"magic\"\n"),
        scenario(
            "the thesis generator for another spectrum",
            "[track]\nspectrum = \"fra4\"\ngenerator = \"thesis\"\n",
        ),
        scenario(
            "a spectrum and a shape",
            "[track]\nspectrum = \"fra4\"\n[track.shape]\nroughness_m2_rad_per_m = 1e-6\ncritical_rad_per_m = 0.8\n",
        ),
        scenario(
            "a shape whose corners are in the wrong order",
            "[track.shape]\nroughness_m2_rad_per_m = 1e-6\nlow_corner_rad_per_m = 2.0\ncritical_rad_per_m = 0.8\n",
        ),
        scenario(
            "a joint dip too short for the grid",
            "[track]\nspectrum = \"fra4\"\n[track.joints]\nlength_m = 0.05\n",
        ),
        scenario(
            "more defects than cells",
            "[track]\nspectrum = \"fra4\"\n[track.defects]\nper_km = 50.0\n",
        ),
        scenario(
            "an unknown corner",
            "[[faults]]\nbogie = \"leading\"\ncorner = \"XX\"\nremaining = 0.5\nonset_s = 1.0\n",
        ),
        scenario(
            "an unknown bogie",
            "[[faults]]\nbogie = \"middle\"\ncorner = \"FL\"\nremaining = 0.5\nonset_s = 1.0\n",
        ),
        scenario(
            "remaining damping 1.5",
            "[[faults]]\nbogie = \"leading\"\ncorner = \"FL\"\nremaining = 1.5\nonset_s = 1.0\n",
        ),
        scenario("a run too long to allocate", "duration_s = 1e300\n"),
        vehicle("an unknown key", "bogie_mas_kg = 2500.0\n"),
        vehicle("a negative mass", "bogie_mass_kg = -1.0\n"),
        vehicle(
            "a factor array of three",
            "primary_damping_factors = [1.0, 1.0, 1.0]\n",
        ),
        vehicle(
            "a stiffness of 1e300 (overflows the step)",
            "primary_stiffness_n_per_m = 1e300\n",
        ),
        profile("distance decreasing", {
            let mut s = profile_rows(2000, 0.05);
            s.push_str("10.000,0,0\n");
            s
        }),
        profile("spacing not uniform", {
            let mut s = profile_rows(2000, 0.05);
            s.push_str("100.5,0,0\n");
            s
        }),
        profile(
            "a NaN elevation",
            profile_rows(2000, 0.05).replacen("\n0.050,", "\n0.050,NaN,0,\n0.051,", 1),
        ),
        profile("spacing too coarse for the speed", profile_rows(200, 1.0)),
        profile("shorter than the run", profile_rows(100, 0.05)),
        calibration("not TOML", "[detector\n".into()),
        calibration("empty", String::new()),
        calibration("a negative threshold", edit(&threshold, "threshold = -1.0")),
        calibration("an unknown detector", edit("ccf_coefficient", "ccf_magic")),
        calibration(
            "a window longer than the detector holds",
            edit("window_s = 2.0", "window_s = 1e9"),
        ),
        case(
            "command line",
            "an unknown rule",
            recording(&format!("{HEADER}{ok}")),
            &[
                "calibrate",
                "--input",
                "in.csv",
                "--out",
                "c.toml",
                "--rule",
                "banana",
            ],
        ),
        case(
            "command line",
            "a negative false-alarm target",
            recording(&format!("{HEADER}{ok}")),
            &[
                "calibrate",
                "--input",
                "in.csv",
                "--out",
                "c.toml",
                "--false-alarms-per-hour=-1",
            ],
        ),
        case(
            "command line",
            "an unknown subcommand",
            Vec::new(),
            &["calibrat"],
        ),
    ];
    #[cfg(feature = "parquet")]
    cases.extend(parquet_cases());
    #[cfg(feature = "fleet")]
    cases.extend(fleet_cases(good_calibration));
    cases
}

/// Parquet recordings (for a CLI built with the `parquet` feature).
#[cfg(feature = "parquet")]
fn parquet_cases() -> Vec<Case> {
    vec![
        parquet(
            "a Parquet recording without `roll`",
            parquet_bytes(&["roll"], None, false),
        ),
        parquet(
            "a Parquet recording with `time_s` as text",
            parquet_bytes(&[], Some("time_s"), false),
        ),
        parquet("not a Parquet file", b"time_s,speed_mps\n0,50\n".to_vec()),
        parquet(
            "a long-form file of two vehicles",
            parquet_bytes(&[], None, true),
        ),
    ]
}

/// The fleet job's bad inputs (for a CLI built with the `fleet` feature).
#[cfg(feature = "fleet")]
fn fleet_cases(good_calibration: &str) -> Vec<Case> {
    vec![
        fleet(
            "a bogie without a calibration",
            "vehicle_id,bogie,calibration\nV1,1,c.toml\n",
            good_calibration,
        ),
        fleet(
            "a calibrations table without `calibration`",
            "vehicle_id,bogie\nV1,1\n",
            good_calibration,
        ),
        fleet(
            "a vehicle without a calibration",
            "vehicle_id,calibration\nV2,c.toml\n",
            good_calibration,
        ),
        fleet(
            "a calibration of the other bogie",
            "vehicle_id,bogie,calibration\nV1,1,c.toml\nV1,2,c.toml\n",
            good_calibration,
        ),
        case(
            "fleet",
            "no recordings match",
            Vec::new(),
            &[
                "fleet",
                "--recordings",
                "archive/2026-*.parquet",
                "--calibrations",
                "cal.csv",
            ],
        ),
    ]
}

/// Runs `args` in `dir`; the exit code and the line that says what
/// happened: the first error line, else the first gap reported, else the
/// first line of output.
fn outcome(dir: &Path, args: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_railfdi"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("runs");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    );
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    let code = o.status.code().expect("exited");
    let line = if code != 0 {
        err.lines()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("")
            .to_string()
    } else {
        let starts = |p: &'static str| move |l: &&str| l.trim_start().starts_with(p);
        out.lines()
            .find(starts("gap at line"))
            .or_else(|| out.lines().find(starts("dropout at line")))
            .or_else(|| out.lines().find(starts("read ")))
            .or_else(|| out.lines().next())
            .unwrap_or("")
            .trim()
            .to_string()
    };
    (code, line)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railfdi-rel-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A long-form Parquet recording of 3000 samples of bogies 1 and 2 of
/// `V1`, without the columns `drop`, with `text` written as strings, and
/// with a second vehicle's rows when `two_vehicles`.
#[cfg(feature = "parquet")]
fn parquet_bytes(drop: &[&str], text: Option<&str>, two_vehicles: bool) -> Vec<u8> {
    use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
    use arrow_schema::{Field, Schema};
    use std::sync::Arc;
    let n = 3000;
    let rows = 2 * n;
    let vehicle: Vec<&str> = (0..rows)
        .map(|k| if two_vehicles && k >= n { "V2" } else { "V1" })
        .collect();
    let bogie: Vec<i64> = (0..rows)
        .map(|k| if two_vehicles || k < n { 1 } else { 2 })
        .collect();
    let t: Vec<f64> = (0..rows).map(|k| (k % n) as f64 / 1000.0).collect();
    let wave = |f: f64| -> Vec<f64> { (0..rows).map(|k| (f * k as f64).sin()).collect() };
    let mut columns: Vec<(&str, ArrayRef)> = vec![
        ("vehicle_id", Arc::new(StringArray::from(vehicle))),
        ("bogie", Arc::new(Int64Array::from(bogie))),
        ("time_s", Arc::new(Float64Array::from(t.clone()))),
        ("speed_mps", Arc::new(Float64Array::from(vec![50.0; rows]))),
        ("bounce", Arc::new(Float64Array::from(wave(0.37)))),
        ("pitch", Arc::new(Float64Array::from(wave(0.11)))),
        ("roll", Arc::new(Float64Array::from(wave(0.05)))),
    ];
    columns.retain(|(n, _)| !drop.contains(n));
    if let Some(name) = text {
        for (n, a) in columns.iter_mut() {
            if *n == name {
                let s: Vec<String> = t.iter().map(|x| x.to_string()).collect();
                *a = Arc::new(StringArray::from(s));
            }
        }
    }
    let fields: Vec<Field> = columns
        .iter()
        .map(|(n, a)| Field::new(*n, a.data_type().clone(), false))
        .collect();
    let batch = RecordBatch::try_new(
        Arc::new(Schema::new(fields)),
        columns.into_iter().map(|(_, a)| a).collect(),
    )
    .expect("a batch");
    let d = scratch("parquet");
    let path = d.join("in.parquet");
    railfdi_recording::parquet::write_table(&path, &batch).expect("written");
    let bytes = std::fs::read(&path).expect("read");
    std::fs::remove_dir_all(&d).expect("cleaned");
    bytes
}

#[cfg(feature = "parquet")]
fn parquet(what: &'static str, bytes: Vec<u8>) -> Case {
    case(
        "recording",
        what,
        vec![("in.parquet", bytes)],
        &["detect", "--input", "in.parquet"],
    )
}

#[cfg(feature = "fleet")]
/// The fleet job on a good two-bogie recording of `V1` with the
/// calibrations table `table` (naming `c.toml`, the good calibration of
/// bogie 1).
fn fleet(what: &'static str, table: &str, calibration: &str) -> Case {
    case(
        "fleet",
        what,
        vec![
            ("archive/V1.parquet", parquet_bytes(&[], None, false)),
            ("cal.csv", table.as_bytes().to_vec()),
            ("c.toml", calibration.as_bytes().to_vec()),
        ],
        &[
            "fleet",
            "--recordings",
            "archive",
            "--calibrations",
            "cal.csv",
        ],
    )
}

/// A real calibration file to mutate: 100 s of simulated running, the
/// leading bogie's.
fn good_calibration() -> String {
    let d = scratch("calibration");
    std::fs::write(d.join("s.toml"), "duration_s = 100.0\n").expect("written");
    for args in [
        vec!["simulate", "--config", "s.toml", "--out", "h.csv"],
        vec![
            "calibrate",
            "--input",
            "h.csv",
            "--out",
            "c.toml",
            "--signatures",
            "none",
            "--bogie",
            "1",
        ],
    ] {
        let (code, line) = outcome(&d, &args);
        assert_eq!(code, 0, "{args:?}: {line}");
    }
    let text = std::fs::read_to_string(d.join("c.toml")).expect("written");
    std::fs::remove_dir_all(&d).expect("cleaned");
    text
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

#[test]
fn the_bad_input_catalogue_is_what_the_code_says() {
    let all = cases(&good_calibration());
    assert!(all.len() >= 30, "{} cases", all.len());
    let mut md = String::from(
        "# Bad input\n\n\
         What the command line does with malformed or hostile input: each row is \
         one input, the exit code (0 done, 1 refused with a message, 2 a bad \
         command-line argument) and the line that says what happened (the error, \
         or for a record that is read, the first gap or dropout it reports, or \
         its summary line). Nothing here panics or prints NaN as a result.\n\n\
         Generated by `cargo test -p railfdi-cli --test reliability`, which fails \
         when a message changes; `RAILFDI_BLESS=1` rewrites this file. Files are \
         named as the commands were given them (`in.csv` a recording, `s.toml` a \
         scenario, `v.toml` a vehicle, `p.csv` a measured profile, `c.toml` a \
         calibration written by `railfdi calibrate` and then edited).\n\n\
         | # | input | what | command | exit | message |\n| --- | --- | --- | --- | --- | --- |\n",
    );
    for (k, c) in all.iter().enumerate() {
        let d = scratch(&format!("case{k}"));
        for (name, bytes) in &c.files {
            let path = d.join(name);
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).expect("a directory");
            }
            std::fs::write(path, bytes).expect("written");
        }
        let (code, line) = outcome(&d, &c.args);
        std::fs::remove_dir_all(&d).expect("cleaned");
        assert!(
            !line.contains("NaN") || c.what.contains("NaN"),
            "{}: {line}",
            c.what
        );
        md.push_str(&format!(
            "| {} | {} | {} | `railfdi {}` | {code} | {} |\n",
            k + 1,
            c.group,
            cell(c.what),
            c.args.join(" "),
            cell(&line)
        ));
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/RELIABILITY.md");
    if std::env::var_os("RAILFDI_BLESS").is_some() {
        // the document holds every row: written by a CLI with every feature
        #[cfg(not(feature = "fleet"))]
        panic!("bless with the fleet job: RAILFDI_BLESS=1 cargo test -p railfdi-cli --features fleet --test reliability");
        #[cfg(feature = "fleet")]
        {
            std::fs::write(&path, &md).expect("written");
            return;
        }
    }
    let mut committed = std::fs::read_to_string(&path).unwrap_or_default();
    // the document is written by a CLI with the fleet job (and so with
    // Parquet); without them the other rows must still be the document's
    let built = |l: &str| {
        (cfg!(feature = "fleet") || !l.contains(" | fleet | "))
            && (cfg!(feature = "parquet") || !l.contains("in.parquet"))
    };
    committed = committed
        .lines()
        .filter(|l| built(l))
        .map(|l| format!("{l}\n"))
        .collect();
    if committed != md {
        let first = committed
            .lines()
            .zip(md.lines())
            .find(|(a, b)| a != b)
            .map_or("(length differs)".to_string(), |(a, b)| {
                format!("committed: {a}\n     now: {b}")
            });
        panic!("docs/RELIABILITY.md is not what the code says; first difference:\n{first}\n(RAILFDI_BLESS=1 cargo test -p railfdi-cli --test reliability rewrites it)");
    }
}
