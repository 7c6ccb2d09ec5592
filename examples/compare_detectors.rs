//! The five detectors side by side on the thesis scenario, and what
//! happens when thresholds set at one speed are used at another.
//!
//! `cargo run --release --example compare_detectors` (about 15 s): the
//! thesis vehicle with bilinear dampers at 50 m/s, front-left damper of the
//! leading bogie down to 50 % at t = 5 s, 20 s; then the same at 25 m/s
//! with the thresholds and fault signatures calibrated at 50 m/s. Each
//! detector is calibrated on 10 minutes of healthy running at 50 m/s (target
//! 0.01 false alarms per hour), and once more on healthy running at both
//! speeds. One table: alarm delay after the onset, isolated damper,
//! estimated remaining damping, change of the most deviating indicator
//! (% of its healthy level, or `pp` = change × 100 for a coefficient whose
//! healthy level is near zero), false alarms in 10 minutes of healthy
//! running at 25 m/s, and whether the detector held up at 25 m/s (no false
//! alarm, detected within 2.5 s, isolated correctly).
//!
//! It fails unless every row names the front-left damper at 50 m/s and
//! calibrating at both speeds leaves no more false alarms at 25 m/s than
//! calibrating at 50 m/s alone.
//!
//! Rows for both track inputs of SPEC §3: `consistent` (the default input
//! of the library) and `thesis` (the dampers see the unfiltered white
//! velocity); `--input consistent` or `--input thesis` prints one.

use std::process::ExitCode;

use clap::Parser;
use railfdi::detect::{
    Calibration, DetectError, DetectorConfig, DetectorKind, Frame, IndicatorSeries, Rule,
    Signatures, WindowMonitor,
};
use railfdi::sim::{calibrate_signatures, Scenario, SimError};
use railfdi::track::InputVariant;
use railfdi::vehicle::{Bogie, Corner};

const ONSET_S: f64 = 5.0;
const LEVELS: [f64; 4] = [0.75, 0.5, 0.25, 0.0];
const RATE_PER_HOUR: f64 = 0.01;

#[derive(Debug, Parser)]
#[command(about = "Compare the five detectors on the thesis scenario at 50 and 25 m/s")]
struct Args {
    /// Track input variant: consistent, thesis or both.
    #[arg(long, default_value = "both")]
    input: String,
    /// Minutes of healthy running for each calibration and check.
    #[arg(long, default_value_t = 10.0)]
    minutes: f64,
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

struct Result50 {
    delay: Option<f64>,
    early: usize,
    corner: Corner,
    remaining: f64,
    change: String,
}

fn delay_after_onset(
    cal: &Calibration,
    series: &IndicatorSeries,
) -> Result<(Option<f64>, usize), DetectError> {
    let alarms = WindowMonitor::new(cal.clone())?.scan(series)?;
    let delay = alarms
        .iter()
        .find(|a| a.time_s >= ONSET_S)
        .map(|a| a.time_s - ONSET_S);
    Ok((delay, alarms.iter().filter(|a| a.time_s < ONSET_S).count()))
}

fn evaluate(
    kind: DetectorKind,
    cal: &Calibration,
    sig: &Signatures,
    series: &IndicatorSeries,
) -> Result<Result50, DetectError> {
    let (delay, early) = delay_after_onset(cal, series)?;
    let (observed, _) = series.mean_between(ONSET_S + series.timing.settle_s(), f64::INFINITY);
    let iso = sig.isolate(&observed)?;
    let z = cal.baseline.z_scores(&observed);
    let j = (0..z.len())
        .max_by(|&a, &b| z[a].abs().total_cmp(&z[b].abs()))
        .unwrap_or(0);
    let (mean, std) = (cal.baseline.mean[j], cal.baseline.std[j]);
    let d = observed[j] - mean;
    let name = &cal.baseline.names[j];
    let change = if kind == DetectorKind::CcfCoefficient {
        format!("{name} {:+.0} pp", 100.0 * d)
    } else if mean.abs() > 3.0 * std {
        format!("{name} {:+.0} %", 100.0 * d / mean.abs())
    } else {
        format!("{name} {:+.0} σ", d / std)
    };
    Ok(Result50 {
        delay,
        early,
        corner: iso.corner,
        remaining: iso.remaining,
        change,
    })
}

fn show_delay(delay: Option<f64>, early: usize) -> String {
    match (delay, early) {
        (_, e) if e > 0 => "false alarm before onset".to_string(),
        (Some(d), _) => format!("{d:.2} s"),
        (None, _) => "none".to_string(),
    }
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let variants: &[(InputVariant, &str)] = match args.input.as_str() {
        "consistent" => &[(InputVariant::Consistent, "consistent")],
        "thesis" => &[(InputVariant::Thesis, "thesis")],
        "both" => &[
            (InputVariant::Consistent, "consistent"),
            (InputVariant::Thesis, "thesis"),
        ],
        other => return Err(format!("unknown input `{other}`: consistent, thesis or both").into()),
    };
    if !(args.minutes.is_finite() && args.minutes >= 2.0) {
        return Err(format!("--minutes must be at least 2, got {}", args.minutes).into());
    }
    println!(
        "FL damper of the leading bogie to 50 % at t = {ONSET_S} s, bilinear dampers; thresholds for {RATE_PER_HOUR} false alarms/h\n"
    );
    println!(
        "| input | detector | calibrated at | 50 m/s: alarm after onset | isolated | remaining | largest change | 25 m/s: false alarms in {:.0} min | 25 m/s: alarm after onset | isolated | held up at 25 m/s |",
        args.minutes
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for (variant, input) in variants {
        table(args, *variant, input)?;
    }
    println!(
        "\nisolation and remaining damping: fault signatures simulated at 50 m/s (75/50/25/0 %), matched to the mean indicators from {:.1} s on",
        ONSET_S + DetectorConfig::default().timing().settle_s()
    );
    Ok(())
}

fn table(
    args: &Args,
    variant: InputVariant,
    input: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let healthy_s = 60.0 * args.minutes;
    let base = |speed: f64| Scenario::thesis(speed, variant);
    let long = |speed: f64, seed: u64| -> Result<Vec<Frame>, SimError> {
        let [lead, _] = Scenario {
            duration_s: healthy_s,
            seed,
            ..base(speed)?
        }
        .simulate()?;
        Ok(lead)
    };
    let fault = |speed: f64| -> Result<Vec<Frame>, SimError> {
        let [lead, _] = Scenario {
            seed: 77,
            ..base(speed)?.with_fault(Bogie::Leading, Corner::FrontLeft, 0.5, ONSET_S)?
        }
        .simulate()?;
        Ok(lead)
    };
    let (cal50, cal25, check25) = (long(50.0, 1000)?, long(25.0, 1001)?, long(25.0, 3000)?);
    let (fault50, fault25) = (fault(50.0)?, fault(25.0)?);
    for kind in DetectorKind::ALL {
        let make = || kind.build_default(DetectorConfig::default());
        let h50 = make()?.run(&cal50);
        let mut pooled = h50.clone();
        pooled.append(&make()?.run(&cal25))?;
        let sig = calibrate_signatures(
            &make,
            &Scenario {
                seed: 5000,
                ..base(50.0)?
            },
            Bogie::Leading,
            &LEVELS,
        )?;
        let f50 = make()?.run(&fault50);
        let f25 = make()?.run(&fault25);
        let healthy25 = make()?.run(&check25);
        let mut false_alarms = [0; 2];
        for (k, (label, series)) in [("50 m/s", &h50), ("50 + 25 m/s", &pooled)]
            .into_iter()
            .enumerate()
        {
            let cal = Calibration::fit(series, Rule::Immediate, RATE_PER_HOUR)?;
            let a = evaluate(kind, &cal, &sig, &f50)?;
            let b = evaluate(kind, &cal, &sig, &f25)?;
            let false25 = WindowMonitor::new(cal.clone())?.scan(&healthy25)?.len();
            false_alarms[k] = false25;
            if a.corner != Corner::FrontLeft {
                return Err(format!(
                    "{input} {} calibrated at {label} names {} at 50 m/s, not FL",
                    kind.name(),
                    a.corner
                )
                .into());
            }
            let held = false25 == 0
                && b.early == 0
                && b.delay.is_some_and(|d| d <= 2.5)
                && b.corner == Corner::FrontLeft;
            println!(
                "| {input} | {} | {label} | {} | {} | {:.2} | {} | {false25} | {} | {} | {} |",
                kind.name(),
                show_delay(a.delay, a.early),
                a.corner,
                a.remaining,
                a.change,
                show_delay(b.delay, b.early),
                b.corner,
                if held { "yes" } else { "no" }
            );
        }
        // what the table shows: healthy running at 25 m/s in the
        // calibration takes away false alarms there, never adds them
        if false_alarms[1] > false_alarms[0] {
            return Err(format!(
                "{input} {}: {} false alarms at 25 m/s calibrated at both speeds, {} at 50 m/s alone",
                kind.name(),
                false_alarms[1],
                false_alarms[0]
            )
            .into());
        }
    }
    Ok(())
}
