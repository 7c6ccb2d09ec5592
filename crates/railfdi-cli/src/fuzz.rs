//! A structure-aware mutation fuzzer for every reader of user data:
//! recordings and measured profiles (CSV), scenario, vehicle and
//! calibration files (TOML), and the command line's value parsers. Each
//! input is a valid seed file changed a few times at random (bytes or
//! whole lines deleted, inserted, repeated or swapped, a number replaced
//! by an extreme or malformed one, the file cut short, a byte-order mark
//! or CR added, separators changed), so most inputs are nearly valid and
//! reach deep into the checks. The property: no input panics; every
//! rejection is an error message naming what was wrong; what is accepted
//! is finite and checked.
//!
//! `cargo test -p railfdi-cli fuzz` runs 2 000 inputs per reader;
//! `cargo test --release -p railfdi-cli fuzz -- --ignored --nocapture`
//! runs 10⁶ per reader and prints the counts.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use railfdi_vehicle::Bogie;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Replacements for a number: extreme, non-finite, malformed.
const ODD_NUMBERS: [&str; 20] = [
    "1e300",
    "-1e300",
    "NaN",
    "inf",
    "-inf",
    "-0",
    "0",
    "1e-320",
    "4.9e-324",
    "99999999999999999999999",
    "",
    "abc",
    "0x10",
    "1e",
    "--1",
    "1,5",
    " ",
    "+",
    "1e308",
    "\"1\"",
];

/// Bytes that split or confuse fields and lines.
const ODD_BYTES: [&[u8]; 10] = [
    b",",
    b"\n",
    b"\r\n",
    b"\"",
    b"=",
    b"[",
    b"]",
    b"\xef\xbb\xbf",
    b"\x00",
    b"\xff",
];

/// One random change of `text`.
fn mutate_once(text: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    let n = text.len();
    let at = |rng: &mut ChaCha8Rng| if n == 0 { 0 } else { rng.random_range(0..=n) };
    match rng.random_range(0..9) {
        // delete a byte range
        0 if n > 0 => {
            let a = rng.random_range(0..n);
            let b = (a + rng.random_range(1..=8)).min(n);
            text.drain(a..b);
        }
        // insert an odd byte sequence
        1 => {
            let i = at(rng);
            let b = ODD_BYTES[rng.random_range(0..ODD_BYTES.len())];
            text.splice(i..i, b.iter().copied());
        }
        // replace one byte by any byte
        2 if n > 0 => {
            let i = rng.random_range(0..n);
            text[i] = rng.random();
        }
        // cut the file short
        3 => text.truncate(at(rng)),
        // replace a number by an odd one
        4 | 5 => {
            let starts: Vec<usize> = (0..n)
                .filter(|&i| {
                    text[i].is_ascii_digit() && (i == 0 || !text[i - 1].is_ascii_alphanumeric())
                })
                .collect();
            if starts.is_empty() {
                return;
            }
            let a = starts[rng.random_range(0..starts.len())];
            let mut b = a;
            while b < n && (text[b].is_ascii_digit() || b".eE-+".contains(&text[b])) {
                b += 1;
            }
            let odd = ODD_NUMBERS[rng.random_range(0..ODD_NUMBERS.len())];
            text.splice(a..b, odd.bytes());
        }
        // whole lines: delete, repeat, swap
        _ => {
            let mut lines: Vec<Vec<u8>> = text.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
            let m = lines.len();
            if m < 2 {
                return;
            }
            let (i, j) = (rng.random_range(0..m), rng.random_range(0..m));
            match rng.random_range(0..3) {
                0 => {
                    lines.remove(i);
                }
                1 => {
                    let l = lines[i].clone();
                    lines.insert(j, l);
                }
                _ => lines.swap(i, j),
            }
            *text = lines.join(&b'\n');
        }
    }
}

/// `seed` changed one to four times.
fn mutant(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut t = seed.to_vec();
    for _ in 0..rng.random_range(1..=4) {
        mutate_once(&mut t, rng);
    }
    t
}

/// Counts of one reader's run.
#[derive(Debug, Default)]
struct Tally {
    accepted: usize,
    refused: usize,
}

/// Runs `read` on `n` mutants of the seeds: no panic, every refusal a
/// non-empty message; `accepted` checks what was read.
fn fuzz(
    name: &str,
    seeds: &[Vec<u8>],
    n: usize,
    seed: u64,
    read: &dyn Fn(&[u8]) -> Result<(), String>,
) -> Tally {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tally = Tally::default();
    for seed_text in seeds {
        // the seeds themselves are valid
        read(seed_text).unwrap_or_else(|e| panic!("{name}: a seed is refused: {e}"));
    }
    for _ in 0..n {
        let input = mutant(&seeds[rng.random_range(0..seeds.len())], &mut rng);
        match catch_unwind(AssertUnwindSafe(|| read(&input))) {
            Ok(Ok(())) => tally.accepted += 1,
            Ok(Err(e)) => {
                assert!(!e.trim().is_empty(), "{name}: an empty error");
                tally.refused += 1;
            }
            Err(_) => panic!(
                "{name}: panicked on input:\n{}",
                String::from_utf8_lossy(&input)
            ),
        }
    }
    tally
}

fn recording_seed(bogies: usize) -> Vec<u8> {
    let mut s = String::from("time_s,speed_mps,bounce,pitch,roll");
    if bogies == 2 {
        s.push_str(",bounce2,pitch2,roll2");
    }
    s.push('\n');
    for k in 0..300 {
        let t = k as f64;
        s.push_str(&format!(
            "{:.3},50,{:.4},{:.4},{:.4}",
            t / 1000.0,
            (0.3 * t).sin(),
            (0.2 * t).cos(),
            (0.1 * t).sin()
        ));
        if bogies == 2 {
            s.push_str(&format!(",{:.4},{:.4},{:.4}", (0.4 * t).sin(), 0.1, -0.2));
        }
        s.push('\n');
    }
    s.into_bytes()
}

fn profile_seed() -> Vec<u8> {
    let mut s = String::from("distance_m,left_m,right_m\n");
    for k in 0..300 {
        let x = k as f64 * 0.05;
        s.push_str(&format!(
            "{x:.2},{:.6},{:.6}\n",
            1e-3 * (0.3 * x).sin(),
            1e-3 * (0.2 * x).cos()
        ));
    }
    s.into_bytes()
}

fn read_recording(b: &[u8]) -> Result<(), String> {
    for bogie in Bogie::ALL {
        if let Ok(r) = railfdi_recording::samples::parse(b, "in.csv", bogie) {
            assert!(r.sample_rate_hz.is_finite() && r.sample_rate_hz > 0.0);
            assert!(r.frames.len() >= 2);
            assert!(r
                .frames
                .iter()
                .all(|f| f.speed_mps.is_finite() && f.bpr().iter().all(|x| x.is_finite())));
            return Ok(());
        }
    }
    railfdi_recording::samples::parse(b, "in.csv", Bogie::Leading)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn read_profile(b: &[u8]) -> Result<(), String> {
    let p = crate::profile_file::parse(b, "p.csv")?;
    assert!(p.spacing_m.is_finite() && p.spacing_m > 0.0);
    Ok(())
}

fn text(b: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(b).map_err(|e| format!("not UTF-8: {e}"))
}

fn read_scenario(b: &[u8]) -> Result<(), String> {
    let file = crate::scenario::ScenarioFile::from_toml(Path::new("s.toml"), text(b)?)?;
    // the checks that do not simulate: a measured profile would be read
    // from disk, so the fuzzed files name none
    let s = file.to_scenario(Path::new("."))?;
    assert!(s.duration_s.is_finite() && s.duration_s > 0.0);
    Ok(())
}

fn read_vehicle(b: &[u8]) -> Result<(), String> {
    crate::vehicle_file::parse(Path::new("v.toml"), text(b)?).map(|_| ())
}

fn read_calibration(b: &[u8]) -> Result<(), String> {
    let c = crate::detect_cmd::parse_calibration(Path::new("c.toml"), text(b)?)?;
    // what was accepted builds its monitor
    railfdi_detect::Monitor::new(&c)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// Command-line values: a mutated token of each parser's own vocabulary.
fn read_values(b: &[u8]) -> Result<(), String> {
    let s = text(b)?.trim();
    let results = [
        s.parse::<railfdi_detect::DecisionRule>()
            .map(|_| ())
            .map_err(|e| e.to_string()),
        s.parse::<railfdi_detect::DetectorKind>()
            .map(|_| ())
            .map_err(|e| e.to_string()),
        s.parse::<Bogie>().map(|_| ()).map_err(|e| e.to_string()),
        s.parse::<railfdi_vehicle::DamperLaw>()
            .map(|_| ())
            .map_err(|e| e.to_string()),
        s.parse::<railfdi_track::TrackSpectrum>()
            .map(|_| ())
            .map_err(|e| e.to_string()),
    ];
    // accepted if any parser takes it; each refusal must say something
    for r in &results {
        if let Err(e) = r {
            assert!(!e.trim().is_empty(), "an empty error for {s:?}");
        }
    }
    results
        .into_iter()
        .find(Result::is_ok)
        .unwrap_or(Err(format!("{s:?}: no parser takes it")))
}

fn value_seeds() -> Vec<Vec<u8>> {
    [
        "hotelling",
        "chi2-cusum:1.5",
        "mewma:0.2",
        "glr",
        "immediate",
        "persistence:500",
        "cusum:2.5",
        "ccf_coefficient",
        "rms",
        "1",
        "trailing",
        "bilinear",
        "bilinear:1.52:0.48",
        "fra4",
        "erri-high",
        "thesis",
    ]
    .iter()
    .map(|s| s.as_bytes().to_vec())
    .collect()
}

/// A real calibration file: 100 s of simulated healthy running, the CCF
/// coefficient with a sequential Hotelling decision, written as
/// `railfdi calibrate` writes it.
fn calibration_seed() -> Vec<u8> {
    use railfdi_detect::sequential::{SequentialCalibration, SequentialConfig, Statistic};
    use railfdi_detect::{
        Calibration, DetectorCalibration, DetectorConfig, DetectorKind, DetectorSpec, Rule,
    };
    let scenario = railfdi_sim::Scenario {
        duration_s: 220.0,
        ..railfdi_sim::Scenario::thesis(50.0, railfdi_track::InputVariant::Consistent)
            .expect("valid")
    };
    let [lead, _] = scenario.simulate().expect("simulates");
    let spec = DetectorSpec::with_default_prefilter(
        DetectorKind::CcfCoefficient,
        DetectorConfig::default(),
    );
    let series = spec.build().expect("valid").run(&lead);
    let cal = Calibration::fit(&series, Rule::Immediate, 0.01).expect("fits");
    let q = SequentialCalibration::fit(
        &series,
        None,
        &SequentialConfig {
            statistic: Statistic::Hotelling,
            resampled_blocks: 20_000,
            ..SequentialConfig::default()
        },
    )
    .expect("fits");
    let file = DetectorCalibration::new(spec, Bogie::Leading, cal, None)
        .and_then(|f| f.with_sequential(q))
        .expect("valid");
    toml::to_string(&file.to_stored())
        .expect("serialises")
        .into_bytes()
}

/// A reader under test: what it is called, its valid seeds, the read.
type Reader<'a> = (
    &'static str,
    Vec<Vec<u8>>,
    &'a dyn Fn(&[u8]) -> Result<(), String>,
);

/// Every reader, `n` inputs each; the tallies by name.
fn fuzz_all(n: usize) -> Vec<(&'static str, Tally)> {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/");
    let example = |f: &str| std::fs::read(format!("{root}{f}")).expect("example file");
    let scenarios = vec![
        example("scenario.toml"),
        b"duration_s = 5.0\n[speed]\ntable = [[0.0, 30.0], [5.0, 60.0]]\n[track]\nspectrum = \"fra4\"\ngenerator = \"spectral\"\n[noise]\nlevel = 0.02\n".to_vec(),
        b"duration_s = 5.0\n[track.shape]\nroughness_m2_rad_per_m = 2e-6\nlow_corner_rad_per_m = 0.02\ncritical_rad_per_m = 0.9\n[track.joints]\npitch_m = 25.0\nstagger_m = 12.5\n[track.defects]\nper_km = 5.0\n".to_vec(),
    ];
    let calibrations = vec![calibration_seed()];
    let readers: Vec<Reader> = vec![
        (
            "recording CSV",
            vec![recording_seed(1), recording_seed(2)],
            &read_recording,
        ),
        ("measured profile CSV", vec![profile_seed()], &read_profile),
        ("scenario TOML", scenarios, &read_scenario),
        ("vehicle TOML", vec![example("vehicle.toml")], &read_vehicle),
        ("calibration TOML", calibrations, &read_calibration),
        ("command-line values", value_seeds(), &read_values),
    ];
    readers
        .into_iter()
        .enumerate()
        .map(|(k, (name, seeds, read))| (name, fuzz(name, &seeds, n, 1000 + k as u64, read)))
        .collect()
}

#[test]
fn fuzzed_inputs_are_refused_with_a_message_never_a_panic() {
    for (name, t) in fuzz_all(2_000) {
        println!("{name}: {} accepted, {} refused", t.accepted, t.refused);
        // the mutations reach both outcomes
        assert!(t.refused > 0, "{name}: nothing refused");
        assert!(t.accepted > 0, "{name}: nothing accepted");
    }
}

/// `cargo test --release -p railfdi-cli fuzz -- --ignored --nocapture`
#[test]
#[ignore = "10^6 inputs per reader, several minutes in release; run by hand, counts in the README"]
fn a_million_fuzzed_inputs_per_reader() {
    for (name, t) in fuzz_all(1_000_000) {
        println!(
            "{name}: {} inputs, {} accepted, {} refused, 0 panics",
            t.accepted + t.refused,
            t.accepted,
            t.refused
        );
    }
}
