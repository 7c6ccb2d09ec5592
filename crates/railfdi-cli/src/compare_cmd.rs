//! `railfdi compare`: several detectors and decisions scored as they ship,
//! each calibrated by the library's calibrator on every simulated vehicle's
//! own healthy recording and monitored on the same fresh recordings
//! ([`railfdi_eval::compare`]). The default variant comes first, and the
//! report says whether it is the measured best.

use std::path::PathBuf;

use railfdi_detect::sequential::{Resampling, SequentialConfig};
use railfdi_detect::{CalibratorConfig, DecisionRule, DetectorKind};
use railfdi_eval::compare::write_report;
use railfdi_eval::shipped::{default_variants, run_variants, Variant};

use crate::evaluate_cmd::VehicleArgs;

/// Options of `compare`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    vehicles: VehicleArgs,
    /// Variants besides the default (`--detector`, `--rule`,
    /// `--resampling`), as DETECTOR/DECISION[/RESAMPLING] (e.g.
    /// `ccf_coefficient/mewma/speed-held:30,rms/glr`); default: the
    /// immediate rule, the MEWMA, and the MEWMA with speed-held resampling
    /// on the default detector, then every other built-in detector with
    /// the default decision.
    #[arg(long, value_delimiter = ',')]
    variants: Option<Vec<String>>,
    /// Output directory for compare.md, summary.csv, runs.csv and
    /// detection.svg.
    #[arg(long, default_value = "compare")]
    out: PathBuf,
}

fn parse_variant(default: &CalibratorConfig, text: &str) -> Result<Variant, String> {
    let parts: Vec<&str> = text.split('/').map(str::trim).collect();
    let (detector, decision, resampling) = match parts.as_slice() {
        [d, r] => (*d, *r, None),
        [d, r, s] => (*d, *r, Some(*s)),
        _ => {
            return Err(format!(
                "--variants {text}: expected DETECTOR/DECISION[/RESAMPLING], e.g. ccf_coefficient/mewma/speed-held:30"
            ))
        }
    };
    let bad = |e: railfdi_detect::DetectError| format!("--variants {text}: {e}");
    let detector: DetectorKind = detector.parse().map_err(bad)?;
    let decision: DecisionRule = decision.parse().map_err(bad)?;
    let resampling: Resampling = match resampling {
        Some(r) => r.parse().map_err(bad)?,
        None => default.sequential.resampling,
    };
    Ok(Variant::of(CalibratorConfig {
        detector,
        decision,
        sequential: SequentialConfig {
            resampling,
            ..default.sequential
        },
        ..default.clone()
    }))
}

pub(crate) fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let config = args.vehicles.config()?;
    let variants = match &args.variants {
        None => default_variants(&config.calibrator),
        Some(list) => {
            let mut v = vec![Variant::of(config.calibrator.clone())];
            for text in list {
                let variant = parse_variant(&config.calibrator, text)?;
                if v.iter().all(|x| x.calibrator != variant.calibrator) {
                    v.push(variant);
                }
            }
            v
        }
    };
    let results = args
        .vehicles
        .install(|| run_variants(&config, &variants))??;
    let report = write_report(&config, &variants, &results, &args.out)?;
    for s in &report.scores {
        println!(
            "{:<32} end to end {:>5.1} %  false alarms {:.3}/h",
            s.name,
            100.0 * s.end_to_end_share(),
            s.false_alarms_per_hour()
        );
    }
    match report.best {
        Some(b) => println!("measured best: {}", report.scores[b].name),
        None => println!("no variant holds the false-alarm limits"),
    }
    println!("report: {}", args.out.join("compare.md").display());
    Ok(())
}
