//! Scores of a suite: ROC/AUC, detection rate at the calibrated
//! false-alarm rate, false alarms per hour, detection delay, isolation
//! confusion, severity error and speed robustness; Markdown, CSV and SVG.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use railfdi_detect::Prefilter;
use railfdi_vehicle::{Bogie, Corner};

use crate::error::{create_dir, write_file, EvalError};
use crate::plot::{figure_link, Chart, Line};
use crate::suite::{BlindNoise, CalibrationMode, CornerLevel, Outcome, SuiteResult, SuiteTrack};

/// Scores of one detector at one fault level.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelScore {
    /// Remaining damping of the faults.
    pub level: f64,
    /// Faulty runs scored.
    pub runs: usize,
    /// Share detected after the onset at the calibrated threshold.
    pub detection_rate: f64,
    /// Mean delay of the detected, s.
    pub mean_delay_s: Option<f64>,
    /// Median delay of the detected, s.
    pub median_delay_s: Option<f64>,
    /// Share detected within 30 s of the onset.
    pub detected_within_30_s: f64,
    /// Share detected within 60 s of the onset (within the run if it ends
    /// sooner).
    pub detected_within_60_s: f64,
    /// Share isolated to the right damper.
    pub isolation_accuracy: f64,
    /// Mean |estimated − true remaining| where isolated right.
    pub severity_mae: Option<f64>,
    /// Share isolated to the right damper with blind signatures.
    pub blind_isolation_accuracy: f64,
    /// Share detected, isolated right with blind signatures, and with the
    /// remaining damping within 0.15: what a user gets end to end.
    pub blind_end_to_end: f64,
    /// Area under the ROC curve (faulty vs healthy scores).
    pub auc: f64,
}

/// Scores of one detector.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantScore {
    /// Detector name.
    pub name: String,
    /// False alarms per hour of healthy running.
    pub false_alarms_per_hour: f64,
    /// Hours of healthy running behind that rate.
    pub healthy_hours: f64,
    /// False alarms counted in those hours.
    pub false_alarms: usize,
    /// 95 % interval of the rate (exact Poisson), per hour.
    pub false_alarm_interval: (f64, f64),
    /// Per fault level.
    pub levels: Vec<LevelScore>,
    /// 50 % faults: `confusion[true][isolated]`, corners FL, FR, RL, RR.
    pub confusion: [[usize; 4]; 4],
}

/// Area under the ROC curve: P(positive score > negative score).
pub fn auc(positives: &[f64], negatives: &[f64]) -> f64 {
    if positives.is_empty() || negatives.is_empty() {
        return f64::NAN;
    }
    let mut n = negatives.to_vec();
    n.sort_by(f64::total_cmp);
    let mut sum = 0.0;
    for p in positives {
        let below = n.partition_point(|x| x < p);
        let equal = n[below..].partition_point(|x| x <= p);
        sum += below as f64 + 0.5 * equal as f64;
    }
    sum / (positives.len() * negatives.len()) as f64
}

/// ROC points `(false-positive rate, true-positive rate)` over all thresholds.
pub fn roc(positives: &[f64], negatives: &[f64]) -> Vec<(f64, f64)> {
    let mut t: Vec<f64> = positives.iter().chain(negatives).copied().collect();
    t.sort_by(|a, b| b.total_cmp(a));
    t.dedup();
    let mut pts = vec![(0.0, 0.0)];
    for th in t {
        let tp =
            positives.iter().filter(|p| **p >= th).count() as f64 / positives.len().max(1) as f64;
        let fp =
            negatives.iter().filter(|n| **n >= th).count() as f64 / negatives.len().max(1) as f64;
        pts.push((fp, tp));
    }
    pts.push((1.0, 1.0));
    pts
}

/// Hours of healthy running an outcome watched: before the onset on a
/// faulty run, the whole run on a healthy one, less the detector's first
/// window.
fn monitored_hours(result: &SuiteResult, o: &Outcome) -> f64 {
    let window = result.variants[o.variant].spec.config.window_s;
    let c = &result.config;
    if o.fault.is_some() {
        (c.onset_s - window).max(0.0) / 3600.0
    } else {
        (c.healthy_run_s - window).max(0.0) / 3600.0
    }
}

fn false_alarms(o: &Outcome) -> usize {
    if o.fault.is_some() {
        o.early_alarms
    } else {
        o.alarms
    }
}

/// The 50 % faulty outcomes of one detector at one speed and track.
fn half_faults<'a>(
    result: &'a SuiteResult,
    variant: usize,
    speed: f64,
    track: &SuiteTrack,
) -> Vec<&'a Outcome> {
    result
        .outcomes
        .iter()
        .filter(|o| {
            let cond = &result.conditions[o.condition];
            o.variant == variant
                && cond.varying_mps.is_none()
                && cond.speed_mps == speed
                && cond.track == *track
                && o.fault.is_some_and(|x| x.remaining == 0.5)
        })
        .collect()
}

/// Whether the outcome isolated its fault's damper.
fn isolated_right(o: &Outcome) -> bool {
    o.isolated.map(|i| i.corner) == o.fault.map(|x| x.corner)
}

/// Whether blind signatures isolated its fault's damper.
fn blind_right(o: &Outcome) -> bool {
    o.fault.is_some() && o.isolated_blind.map(|i| i.corner) == o.fault.map(|x| x.corner)
}

/// Remaining-damping error that still counts as a right severity.
const SEVERITY_TOLERANCE: f64 = 0.15;

/// Detected, and `read` names the fault's damper with its remaining
/// damping within [`SEVERITY_TOLERANCE`].
fn end_to_end(o: &Outcome, read: Option<CornerLevel>) -> bool {
    o.delay_s.is_some()
        && match (read, o.fault) {
            (Some(i), Some(f)) => {
                i.corner == f.corner && (i.remaining - f.remaining).abs() <= SEVERITY_TOLERANCE
            }
            _ => false,
        }
}

/// End to end with blind signatures: what a user gets.
fn blind_end_to_end(o: &Outcome) -> bool {
    end_to_end(o, o.isolated_blind)
}

/// End to end with the nominal vehicle's clean signatures on the true
/// track: the known-spectrum column beside [`blind_end_to_end`].
fn known_end_to_end(o: &Outcome) -> bool {
    end_to_end(o, o.isolated)
}

/// Median of `x` (`None` when empty).
fn median(x: &[f64]) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Scores every detector.
pub fn score(result: &SuiteResult) -> Vec<VariantScore> {
    result
        .variants
        .iter()
        .enumerate()
        .map(|(vi, v)| {
            let mine: Vec<&Outcome> = result.outcomes.iter().filter(|o| o.variant == vi).collect();
            let hours: f64 = mine.iter().map(|o| monitored_hours(result, o)).sum();
            let alarms: usize = mine.iter().map(|o| false_alarms(o)).sum();
            let negatives: Vec<f64> = mine
                .iter()
                .filter(|o| o.fault.is_none())
                .map(|o| o.score)
                .collect();
            let mut confusion = [[0usize; 4]; 4];
            let levels = result
                .config
                .levels
                .iter()
                .map(|&level| {
                    let f: Vec<&&Outcome> = mine
                        .iter()
                        .filter(|o| o.fault.is_some_and(|x| x.remaining == level))
                        .collect();
                    let n = f.len().max(1) as f64;
                    let delays: Vec<f64> = f.iter().filter_map(|o| o.delay_s).collect();
                    let right: Vec<&&&Outcome> = f.iter().filter(|o| isolated_right(o)).collect();
                    if level == 0.5 {
                        for o in &f {
                            if let (Some(t), Some(i)) = (o.fault, o.isolated) {
                                confusion[t.corner.index()][i.corner.index()] += 1;
                            }
                        }
                    }
                    let pos: Vec<f64> = f.iter().map(|o| o.score).collect();
                    LevelScore {
                        level,
                        runs: f.len(),
                        detection_rate: delays.len() as f64 / n,
                        mean_delay_s: (!delays.is_empty())
                            .then(|| delays.iter().sum::<f64>() / delays.len() as f64),
                        median_delay_s: median(&delays),
                        detected_within_30_s: delays.iter().filter(|d| **d <= 30.0).count() as f64
                            / n,
                        detected_within_60_s: delays.iter().filter(|d| **d <= 60.0).count() as f64
                            / n,
                        isolation_accuracy: right.len() as f64 / n,
                        severity_mae: (!right.is_empty()).then(|| {
                            right
                                .iter()
                                .filter_map(|o| o.isolated.map(|i| (i.remaining - level).abs()))
                                .sum::<f64>()
                                / right.len() as f64
                        }),
                        auc: auc(&pos, &negatives),
                        blind_isolation_accuracy: f.iter().filter(|o| blind_right(o)).count()
                            as f64
                            / n,
                        blind_end_to_end: f.iter().filter(|o| blind_end_to_end(o)).count() as f64
                            / n,
                    }
                })
                .collect();
            VariantScore {
                name: v.name.clone(),
                false_alarms_per_hour: if hours > 0.0 {
                    alarms as f64 / hours
                } else {
                    f64::NAN
                },
                healthy_hours: hours,
                false_alarms: alarms,
                false_alarm_interval: {
                    let (lo, hi) = railfdi_detect::sequential::poisson_interval(alarms, 0.95);
                    (lo / hours, hi / hours)
                },
                levels,
                confusion,
            }
        })
        .collect()
}

fn pct(x: f64) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{:.0} %", 100.0 * x)
    }
}

fn joined<T: std::fmt::Display>(items: &[T]) -> String {
    items
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// What `write_report` produced.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareReport {
    /// The whole Markdown report.
    pub markdown: String,
    /// Its headline: the set-up paragraph and the summary table.
    pub summary: String,
    /// The scores.
    pub scores: Vec<VariantScore>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Scores the suite and writes `compare.md`, `summary.csv`, `runs.csv`,
/// `conditions.csv`, `roc_<level>.svg` and `delay.svg` to `out`.
pub fn write_report(result: &SuiteResult, out: &Path) -> Result<CompareReport, EvalError> {
    create_dir(out)?;
    let scores = score(result);
    let mut md = setup_section(result);
    md.push_str(&summary_section(&scores));
    md.push_str(&varying_section(result));
    let summary = md.clone();
    md.push_str(&level_section(result, &scores));
    md.push_str(&condition_section(result, &scores));
    md.push_str(&blind_section(result, &scores));
    md.push_str(&family_section(result, &scores));
    md.push_str(&confusion_section(&scores));
    md.push_str(&robustness_section(result, &scores));
    md.push_str(&failures(result, &scores));
    let mut files = Vec::new();
    for (name, text) in [
        ("runs.csv", runs_csv(result)),
        ("summary.csv", summary_csv(&scores)),
        ("conditions.csv", conditions_csv(result)),
    ] {
        let p = out.join(name);
        write_file(&p, &text)?;
        files.push(p);
    }
    md.push_str(&figures(result, &scores, out, &mut files)?);
    md.push_str(&tradeoff_section(result, out, &mut files)?);
    let p = out.join("compare.md");
    write_file(&p, &md)?;
    files.push(p);
    Ok(CompareReport {
        markdown: md,
        summary,
        scores,
        files,
    })
}

/// Title and the paragraph that says what was run.
fn setup_section(result: &SuiteResult) -> String {
    let c = &result.config;
    let faulty = result.runs.iter().filter(|r| r.fault.is_some()).count();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Detector comparison\n\n{} runs ({} faulty of {} s, {} healthy of {} s) over {} conditions: speeds {:?} m/s, tracks {}, dampers {}; \
         faults on either bogie at {:?} remaining from {} s; sensor noise 0-{:.1} % of peak; manufacturing spread ±{:.0} %. \
         Thresholds for {} false alarms/h from {} s of healthy running per condition; calibration mode: {}; alarm rule: {}; isolation from signatures simulated on the nominal vehicle per condition. \
         Consistent track input (SPEC §3).\n",
        result.runs.len(),
        faulty,
        c.run_s,
        result.runs.len() - faulty,
        c.healthy_run_s,
        result.conditions.len(),
        c.speeds_mps,
        joined(&c.tracks),
        joined(&c.dampers),
        c.levels,
        c.onset_s,
        100.0 * c.max_noise,
        100.0 * c.spread,
        c.false_alarms_per_hour,
        c.calibration_s,
        match c.calibration {
            CalibrationMode::Fleet => "fleet (one baseline and threshold from many healthy vehicles with their own spread)".to_string(),
            CalibrationMode::Vehicle { healthy_s } => format!("vehicle (each vehicle's own healthy mean from {healthy_s} s of its running; noise scale and threshold of the nominal vehicle)"),
        },
        match c.sequential {
            Some(st) => format!("sequential {st} on one block per window (healthy mean and covariance scheduled on speed, threshold from the resampled in-control run length)"),
            None => format!("{:?}", c.rule),
        }
    );
    md.push_str(&tracks_paragraph(&c.tracks));
    md
}

/// What the tracks outside the catalogue are, if the suite has any.
fn tracks_paragraph(tracks: &[SuiteTrack]) -> String {
    use crate::tracks::{
        RANDOM_CRITICAL_RAD_PER_M as C, RANDOM_LOW_CORNER_RAD_PER_M as R,
        RANDOM_ROUGHNESS_M2_RAD_PER_M as A,
    };
    let mut parts = Vec::new();
    for t in tracks {
        let text = match t {
            SuiteTrack::Spectrum(s) if s.catalogue_name().is_some() => continue,
            SuiteTrack::Spectrum(s) => format!("`{t}`: {}", s.describe()),
            SuiteTrack::RandomShape => format!(
                "`random`: S = A Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)) drawn for each condition, A log-uniform in {:.0e}-{:.0e} m²·rad/m, Ω_c in {}-{} rad/m, Ω_r in {}-{} rad/m or none (even odds)",
                A.0, A.1, C.0, C.1, R.0, R.1
            ),
            SuiteTrack::Joints(_) => {
                let j = railfdi_track::RailJoints::typical();
                format!(
                    "`{t}`: square dipped joints every {} m, {} mm deep over {} m (cosine dips), at a phase drawn per run",
                    j.pitch_m,
                    1e3 * j.depth_m,
                    j.length_m
                )
            }
            SuiteTrack::Defects(_) => {
                let d = railfdi_track::IsolatedDefects::typical();
                format!(
                    "`{t}`: isolated cosine dips, {} per km, {}-{} mm deep over {}-{} m, on one rail or both",
                    d.per_km,
                    1e3 * d.min_depth_m,
                    1e3 * d.max_depth_m,
                    d.min_length_m,
                    d.max_length_m
                )
            }
        };
        parts.push(text);
    }
    if parts.is_empty() {
        return String::new();
    }
    format!(
        "Tracks outside the catalogue: {}. Each condition's spectrum and features are in `conditions.csv`.\n\n",
        parts.join("; ")
    )
}

/// Weighted mean of a per-level score over all levels.
fn over_levels(s: &VariantScore, f: &dyn Fn(&LevelScore) -> f64) -> f64 {
    let total: usize = s.levels.iter().map(|l| l.runs).sum();
    s.levels.iter().map(|l| f(l) * l.runs as f64).sum::<f64>() / total.max(1) as f64
}

fn summary_section(scores: &[VariantScore]) -> String {
    let mut md = String::from("## Summary\n\nIsolation with signatures simulated on each condition's true track is an upper bound; blind signatures are simulated on the track identified from a healthy recording (what a user has); end to end = detected, right damper and remaining damping within 0.15.\n\n");
    md.push_str(&summary_rows(scores));
    md
}

/// The runs of the varying-speed conditions alone, as in the summary.
fn varying_section(result: &SuiteResult) -> String {
    let Some((lo, hi)) = result.config.varying_speed_mps else {
        return String::new();
    };
    let varying = SuiteResult {
        outcomes: result
            .outcomes
            .iter()
            .filter(|o| result.conditions[o.condition].varying_mps.is_some())
            .cloned()
            .collect(),
        ..result.clone()
    };
    let mut md = format!(
        "\n## Varying speed\n\nThe runs of the varying-speed conditions alone (every track and damper law; speed wandering within {lo}-{hi} m/s, up to 1 m/s²; the track identified from the healthy running at those varying speeds, signatures simulated on it at {} m/s and interpolated at each indicator row's speed; thresholds and the per-window rule's baseline from one calibration over the whole range):\n\n",
        result
            .conditions
            .iter()
            .find(|c| c.varying_mps.is_some())
            .map(|c| crate::suite::signature_speeds(c)
                .iter()
                .map(|v| format!("{v}"))
                .collect::<Vec<_>>()
                .join(", "))
            .unwrap_or_default()
    );
    md.push_str(&summary_rows(&score(&varying)));
    md
}

/// The delay/false-alarm trade-off of the CCF coefficient's decisions,
/// if the suite scored it: per decision and target rate, the measured
/// false-alarm rate (95 % interval) on healthy running, and the 50 %
/// faults detected within 30 s with their median delay; the curves as an
/// SVG.
fn tradeoff_section(
    result: &SuiteResult,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<String, EvalError> {
    if !result.config.tradeoff {
        return Ok(String::new());
    }
    let with: Vec<&Outcome> = result
        .outcomes
        .iter()
        .filter(|o| !o.tradeoff.is_empty())
        .collect();
    let mut md = String::from("\n## Delay against false alarms\n\nThe CCF coefficient with each decision fitted on each vehicle's own healthy running at each target rate: the false alarms measured on healthy running (95 % interval), the 50 % faults detected within 30 s of the onset with the median delay of those detected, and the 75 % faults detected within 60 s. `immediate`, `persistence:N` (N samples in a row) and `cusum:D` judge each window's largest |z| against a block-maxima threshold; `hotelling`, `chi2-cusum:K`, `mewma:R` and `glr` are the sequential statistics on one block per window.\n\n| decision | target/h | false alarms/h (95 % interval; count in hours) | 50 %: within 30 s | median delay | 75 %: within 60 s |\n| --- | --- | --- | --- | --- | --- |\n");
    let mut decisions: Vec<String> = Vec::new();
    for o in &with {
        for p in &o.tradeoff {
            if !decisions.contains(&p.decision) {
                decisions.push(p.decision.clone());
            }
        }
    }
    let mut lines = Vec::new();
    for d in &decisions {
        let mut points = Vec::new();
        for target in crate::suite::TRADEOFF_TARGETS {
            let (mut alarms, mut hours, mut detected, mut half, mut delays) =
                (0usize, 0.0, 0usize, 0usize, Vec::new());
            let (mut mild, mut mild_detected) = (0usize, 0usize);
            for o in &with {
                let Some(p) = o
                    .tradeoff
                    .iter()
                    .find(|p| &p.decision == d && p.target_per_hour == target)
                else {
                    continue;
                };
                hours += monitored_hours(result, o);
                alarms += if o.fault.is_some() {
                    p.early_alarms
                } else {
                    p.alarms
                };
                if o.fault.is_some_and(|f| f.remaining == 0.75) {
                    mild += 1;
                    mild_detected += usize::from(p.delay_s.is_some_and(|t| t <= 60.0));
                }
                if o.fault.is_some_and(|f| f.remaining == 0.5) {
                    half += 1;
                    if let Some(t) = p.delay_s.filter(|t| *t <= 30.0) {
                        detected += 1;
                        delays.push(t);
                    }
                }
            }
            let (lo, hi) = railfdi_detect::sequential::poisson_interval(alarms, 0.95);
            let rate = alarms as f64 / hours.max(f64::MIN_POSITIVE);
            let med = median(&delays);
            let _ = writeln!(
                md,
                "| {d} | {target} | {rate:.2} ({:.2}-{:.2}; {alarms} in {hours:.1} h) | {} | {} | {} |",
                lo / hours,
                hi / hours,
                pct(detected as f64 / half.max(1) as f64),
                med.map_or("–".into(), |m| format!("{m:.1} s")),
                pct(mild_detected as f64 / mild.max(1) as f64)
            );
            if let Some(m) = med {
                // a rate of 0 drawn at half an alarm over the hours
                points.push((rate.max(0.5 / hours).log10(), m));
            }
        }
        lines.push(Line {
            label: d.clone(),
            points,
        });
    }
    let p = out.join("tradeoff.svg");
    Chart {
        title: "CCF coefficient: median delay of 50 % faults against false alarms".into(),
        x_label: "log10 false alarms per hour (0 drawn at half an alarm over the healthy hours)"
            .into(),
        y_label: "median delay, s".into(),
        lines,
        markers: Vec::new(),
    }
    .write_svg(&p)?;
    figure_link(&mut md, &p);
    files.push(p);
    Ok(md)
}

/// The summary table of `scores`.
fn summary_rows(scores: &[VariantScore]) -> String {
    let mut md = String::from("| detector | false alarms/h (95 % interval; count in hours) | detection (all levels) | 50 %: within 30 s, median delay | 75 %: within 60 s | isolation, 50 % faults | isolation (all levels) | AUC 50 % | blind isolation, 50 % | blind end to end, 50 % |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for s in scores {
        let half = s.levels.iter().find(|l| l.level == 0.5);
        let mild = s.levels.iter().find(|l| l.level == 0.75);
        let _ = writeln!(
            md,
            "| {} | {:.2} ({:.2}-{:.2}; {} in {:.1} h) | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.name,
            s.false_alarms_per_hour,
            s.false_alarm_interval.0,
            s.false_alarm_interval.1,
            s.false_alarms,
            s.healthy_hours,
            pct(over_levels(s, &|l| l.detection_rate)),
            half.map_or("–".into(), |l| format!(
                "{}, {}",
                pct(l.detected_within_30_s),
                l.median_delay_s.map_or("–".into(), |d| format!("{d:.1} s"))
            )),
            mild.map_or("–".into(), |l| pct(l.detected_within_60_s)),
            half.map_or("–".into(), |l| pct(l.isolation_accuracy)),
            pct(over_levels(s, &|l| l.isolation_accuracy)),
            half.map_or("–".into(), |l| format!("{:.3}", l.auc)),
            half.map_or("–".into(), |l| pct(l.blind_isolation_accuracy)),
            half.map_or("–".into(), |l| pct(l.blind_end_to_end))
        );
    }
    md
}

fn summary_csv(scores: &[VariantScore]) -> String {
    let mut csv = String::from("detector,level,runs,detection_rate,mean_delay_s,isolation_accuracy,severity_mae,auc,false_alarms_per_hour,blind_isolation_accuracy,blind_end_to_end\n");
    for s in scores {
        for l in &s.levels {
            let _ = writeln!(
                csv,
                "{},{},{},{:.4},{},{:.4},{},{:.4},{:.4},{:.4},{:.4}",
                s.name,
                l.level,
                l.runs,
                l.detection_rate,
                l.mean_delay_s.map_or(String::new(), |d| format!("{d:.3}")),
                l.isolation_accuracy,
                l.severity_mae.map_or(String::new(), |d| format!("{d:.3}")),
                l.auc,
                s.false_alarms_per_hour,
                l.blind_isolation_accuracy,
                l.blind_end_to_end
            );
        }
    }
    csv
}

fn level_section(result: &SuiteResult, scores: &[VariantScore]) -> String {
    let c = &result.config;
    let mut md = String::from("\n## By fault level\n\nDetection at the calibrated threshold / mean delay / isolation accuracy / severity error (mean |estimate − truth| where isolated right) / AUC.\n\n");
    let head: Vec<String> = c
        .levels
        .iter()
        .map(|l| format!("{:.0} %", 100.0 * l))
        .collect();
    let _ = writeln!(
        md,
        "| detector | {} |\n| --- |{}",
        head.join(" | "),
        " --- |".repeat(c.levels.len())
    );
    for s in scores {
        let cells: Vec<String> = s
            .levels
            .iter()
            .map(|l| {
                format!(
                    "{} / {} / {} / {} / {:.3}",
                    pct(l.detection_rate),
                    l.mean_delay_s.map_or("–".into(), |d| format!("{d:.2} s")),
                    pct(l.isolation_accuracy),
                    l.severity_mae.map_or("–".into(), |d| format!("{d:.2}")),
                    l.auc
                )
            })
            .collect();
        let _ = writeln!(md, "| {} | {} |", s.name, cells.join(" | "));
    }
    md
}

fn speed_header(speeds: &[f64]) -> String {
    speeds
        .iter()
        .map(|v| format!("{v} m/s"))
        .collect::<Vec<_>>()
        .join(" | ")
}

/// One table per detector of its 50 % faults by track (rows) and speed
/// (columns), each cell `cell` of that condition's outcomes.
fn half_fault_tables(
    result: &SuiteResult,
    scores: &[VariantScore],
    cell: &dyn Fn(&[&Outcome]) -> String,
) -> String {
    let c = &result.config;
    let speeds = &c.speeds_mps;
    let mut md = String::new();
    for (vi, s) in scores.iter().enumerate() {
        let _ = writeln!(
            md,
            "### {}\n\n| track | {} |\n| --- |{}",
            s.name,
            speed_header(speeds),
            " --- |".repeat(speeds.len())
        );
        for track in &c.tracks {
            let cells: Vec<String> = speeds
                .iter()
                .map(|v| {
                    let f = half_faults(result, vi, *v, track);
                    if f.is_empty() {
                        "–".into()
                    } else {
                        cell(&f)
                    }
                })
                .collect();
            let _ = writeln!(md, "| {track} | {} |", cells.join(" | "));
        }
        let _ = writeln!(md);
    }
    md
}

/// 50 % faults: detected and isolated by speed and track.
fn condition_section(result: &SuiteResult, scores: &[VariantScore]) -> String {
    let mut md = String::from("\n## 50 % faults by speed and track (both damper laws)\n\nEach cell: detected / isolated right / runs.\n\n");
    md.push_str(&half_fault_tables(result, scores, &|f| {
        let right = f.iter().filter(|o| isolated_right(o)).count();
        let detected = f.iter().filter(|o| o.delay_s.is_some()).count();
        format!("{detected} / {right} / {}", f.len())
    }));
    md
}

/// 50 % faults with blind signatures, by speed and track.
fn blind_section(result: &SuiteResult, scores: &[VariantScore]) -> String {
    let own = match (result.config.calibration, result.config.spread_vehicles) {
        (CalibrationMode::Vehicle { .. }, 0) => " Each vehicle's signature runs get the sensor noise read off its own healthy running.",
        (CalibrationMode::Vehicle { .. }, _) => " Each vehicle's signature runs get the sensor noise read off its own healthy running, and its healthy offset is carried into every fault point by the condition's spread map (fitted on simulated vehicles within the suite's tolerance).",
        (CalibrationMode::Fleet, _) => " One set serves every vehicle (no vehicle's own running).",
    };
    let estimate = match (
        result.config.calibration,
        result.config.blind_noise,
        result.config.noise_estimate_s,
    ) {
        (CalibrationMode::Vehicle { .. }, BlindNoise::Fitted, part) => format!(
            " What the noise moves is fitted once per condition, speed and bogie from antithetic pairs of draws per channel at the highest noise level and at half of it ({}), and read at each vehicle's noise level: its expected effect, to fourth order in the noise.",
            match part {
                Some(s) => format!("over the first {s} s of each signature run, added to the clean whole run's moments"),
                None => "over the whole signature runs".into(),
            }
        ),
        (CalibrationMode::Vehicle { .. }, BlindNoise::Drawn, Some(s)) => format!(" What the noise moves is read over the first {s} s of each signature run and added to the clean whole run's moments (a control variate: the scatter it adds is about that of another noise seed)."),
        _ => String::new(),
    };
    let mut md = format!("## 50 % faults with blind signatures, by speed and track\n\nSignatures simulated on the track identified from the nominal vehicle's healthy running at each condition (its spectrum fitted by the FRA shape over 2-40 Hz, and its cross-level), not on the condition's true spectrum.{own}{estimate} Each cell: isolated right / detected, right and remaining damping within 0.15 / runs.\n\n");
    md.push_str(&half_fault_tables(result, scores, &|f| {
        let right = f.iter().filter(|o| blind_right(o)).count();
        let whole = f.iter().filter(|o| blind_end_to_end(o)).count();
        format!("{right} / {whole} / {}", f.len())
    }));
    md
}

/// Blind end-to-end share of the 50 % faults this family of runs has,
/// beside the known-spectrum bound: `blind % (right of runs) · known %`.
fn family_cell(f: &[&Outcome]) -> String {
    if f.is_empty() {
        return "–".into();
    }
    let blind = f.iter().filter(|o| blind_end_to_end(o)).count();
    let known = f.iter().filter(|o| known_end_to_end(o)).count();
    let n = f.len() as f64;
    format!(
        "{} ({blind}/{}) · {}",
        pct(blind as f64 / n),
        f.len(),
        pct(known as f64 / n)
    )
}

/// Share a family of runs must reach end to end with blind signatures
/// before the report stops listing its misses.
pub const FAMILY_TARGET: f64 = 0.95;

/// 50 % faults end to end per track family (every speed, the varying one
/// included, both bogies and damper laws), per damper law and per bogie:
/// blind beside the known-spectrum bound; then every blind miss of the
/// families below [`FAMILY_TARGET`], with what was read.
fn family_section(result: &SuiteResult, scores: &[VariantScore]) -> String {
    let half = |vi: usize, keep: &dyn Fn(&Outcome) -> bool| -> Vec<&Outcome> {
        result
            .outcomes
            .iter()
            .filter(|o| o.variant == vi && o.fault.is_some_and(|x| x.remaining == 0.5) && keep(o))
            .collect()
    };
    let c = &result.config;
    let mut md = format!(
        "## 50 % faults end to end by track family\n\nEvery speed of the grid and the varying one, both bogies, both damper laws. Each cell: blind end to end (detected, right damper and remaining damping within {SEVERITY_TOLERANCE}, signatures from what a user has) with its count, · the same with the nominal vehicle's clean signatures simulated on the condition's true track (the known-spectrum column: it knows the track but not the vehicle's own sensor noise and spread, which the blind signatures carry, so its severity can be the worse of the two).\n\n| runs | {} |\n| --- |{}\n",
        scores.iter().map(|s| s.name.as_str()).collect::<Vec<_>>().join(" | "),
        " --- |".repeat(scores.len())
    );
    let mut rows: Vec<(String, Keep<'_>)> = Vec::new();
    for track in &c.tracks {
        rows.push((
            track.to_string(),
            Box::new(move |o: &Outcome| result.conditions[o.condition].track == *track),
        ));
    }
    for damper in &c.dampers {
        rows.push((
            format!("{damper} dampers"),
            Box::new(move |o: &Outcome| result.conditions[o.condition].damper == *damper),
        ));
    }
    for bogie in Bogie::ALL {
        rows.push((
            format!("{} bogie", bogie.name()),
            Box::new(move |o: &Outcome| o.bogie == bogie),
        ));
    }
    rows.push(("all".into(), Box::new(|_: &Outcome| true)));
    for (name, keep) in &rows {
        let cells: Vec<String> = (0..scores.len())
            .map(|vi| family_cell(&half(vi, keep.as_ref())))
            .collect();
        let _ = writeln!(md, "| {name} | {} |", cells.join(" | "));
    }
    let _ = writeln!(md);
    for (vi, s) in scores.iter().enumerate() {
        let mut misses = Vec::new();
        for track in &c.tracks {
            let f = half(vi, &|o| result.conditions[o.condition].track == *track);
            let blind = f.iter().filter(|o| blind_end_to_end(o)).count();
            if f.is_empty() || blind as f64 >= FAMILY_TARGET * f.len() as f64 {
                continue;
            }
            let missed: Vec<&&Outcome> = f.iter().filter(|o| !blind_end_to_end(o)).collect();
            let undetected = missed.iter().filter(|o| o.delay_s.is_none()).count();
            let wrong = missed
                .iter()
                .filter(|o| o.delay_s.is_some() && !blind_right(o))
                .count();
            let severity = missed.len() - undetected - wrong;
            let shown: Vec<String> = missed
                .iter()
                .take(MISSES_SHOWN)
                .map(|o| miss(result, o))
                .collect();
            let more = match missed.len().saturating_sub(MISSES_SHOWN) {
                0 => String::new(),
                n => format!("; {n} more in `runs.csv`"),
            };
            misses.push(format!(
                "{track} ({blind}/{}: {undetected} not detected, {wrong} wrong damper, {severity} remaining damping off by more than {SEVERITY_TOLERANCE}): {}{more}",
                f.len(),
                shown.join("; ")
            ));
        }
        if !misses.is_empty() {
            let _ = writeln!(
                md,
                "- **{}** below {} on {}.",
                s.name,
                pct(FAMILY_TARGET),
                misses.join(". ")
            );
        }
    }
    let _ = writeln!(md);
    md
}

/// Which outcomes a row of the family table counts.
type Keep<'a> = Box<dyn Fn(&Outcome) -> bool + 'a>;

/// Blind misses named one by one per family (the rest are counted).
const MISSES_SHOWN: usize = 3;

/// What one blind miss was: where, the true fault, what was read.
fn miss(result: &SuiteResult, o: &Outcome) -> String {
    let cond = &result.conditions[o.condition];
    let speed = match cond.varying_mps {
        Some((lo, hi)) => format!("{lo}-{hi} m/s"),
        None => format!("{} m/s", cond.speed_mps),
    };
    let truth = o
        .fault
        .map(|f| {
            format!(
                "{} {} at {:.0} %",
                o.bogie.name(),
                f.corner,
                100.0 * f.remaining
            )
        })
        .unwrap_or_default();
    let read = match o.isolated_blind {
        Some(i) => format!("read {} at {:.0} %", i.corner, 100.0 * i.remaining),
        None => "not isolated".into(),
    };
    let detected = if o.delay_s.is_some() {
        ""
    } else {
        ", not detected"
    };
    format!(
        "run {} at {speed}, {} dampers, {truth}: {read}{detected}",
        o.run, cond.damper
    )
}

fn confusion_section(scores: &[VariantScore]) -> String {
    let mut md = String::from(
        "## Isolation confusion, 50 % faults (rows: true damper, columns: isolated)\n\n",
    );
    for s in scores {
        let _ = writeln!(
            md,
            "**{}**\n\n| true \\ isolated | FL | FR | RL | RR |\n| --- | --- | --- | --- | --- |",
            s.name
        );
        for (i, row) in s.confusion.iter().enumerate() {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} |",
                Corner::ALL[i],
                row[0],
                row[1],
                row[2],
                row[3]
            );
        }
        let _ = writeln!(md);
    }
    md
}

/// Calibrated at the reference speed, run at the others.
fn robustness_section(result: &SuiteResult, scores: &[VariantScore]) -> String {
    let c = &result.config;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Calibrated at {} m/s, run at another speed\n\nFleet thresholds, baseline and signatures of the {} m/s condition (same spectrum and dampers) used at each speed: false alarms in the hours of healthy running at that speed / detection / isolation accuracy (all levels).\n",
        c.reference_speed_mps, c.reference_speed_mps
    );
    let others: Vec<f64> = c
        .speeds_mps
        .iter()
        .copied()
        .filter(|v| *v != c.reference_speed_mps)
        .collect();
    let _ = writeln!(
        md,
        "| detector | track | {} |\n| --- | --- |{}",
        speed_header(&others),
        " --- |".repeat(others.len())
    );
    for (vi, s) in scores.iter().enumerate() {
        for track in &c.tracks {
            let cells: Vec<String> = others
                .iter()
                .map(|v| robustness_cell(result, vi, *v, track))
                .collect();
            let _ = writeln!(md, "| {} | {track} | {} |", s.name, cells.join(" | "));
        }
    }
    md
}

fn robustness_cell(result: &SuiteResult, vi: usize, speed: f64, track: &SuiteTrack) -> String {
    let mine: Vec<&Outcome> = result
        .outcomes
        .iter()
        .filter(|o| {
            let cond = &result.conditions[o.condition];
            o.variant == vi
                && cond.varying_mps.is_none()
                && cond.speed_mps == speed
                && cond.track == *track
                && o.reference.is_some()
        })
        .collect();
    if mine.is_empty() {
        return "–".into();
    }
    let (mut fa, mut hours, mut det, mut iso, mut nf) = (0usize, 0.0, 0usize, 0usize, 0usize);
    for o in &mine {
        let Some(r) = o.reference else {
            continue;
        };
        hours += monitored_hours(result, o);
        if let Some(fault) = o.fault {
            fa += r.early_alarms;
            nf += 1;
            det += usize::from(r.delay_s.is_some());
            iso += usize::from(r.isolated == Some(fault.corner));
        } else {
            fa += r.alarms;
        }
    }
    format!(
        "{fa} in {:.2} h / {} / {}",
        hours,
        pct(det as f64 / nf.max(1) as f64),
        pct(iso as f64 / nf.max(1) as f64)
    )
}

/// One row per condition: its track family, the spectrum it ran on (drawn
/// ones included) and its features.
fn conditions_csv(result: &SuiteResult) -> String {
    let mut csv =
        String::from("condition,speed_mps,speed_range_mps,track,damper,spectrum,joints,defects\n");
    for (i, cond) in result.conditions.iter().enumerate() {
        let quoted = |text: String| format!("\"{}\"", text.replace('"', "\"\""));
        let _ = writeln!(
            csv,
            "{i},{},{},{},{},{},{},{}",
            cond.speed_mps,
            cond.varying_mps
                .map_or(String::new(), |(lo, hi)| format!("{lo}-{hi}")),
            cond.track,
            cond.damper,
            quoted(cond.spectrum.to_string()),
            cond.features
                .joints
                .map_or(String::new(), |j| quoted(format!(
                    "every {} m, {} mm over {} m, stagger {} m",
                    j.pitch_m,
                    1e3 * j.depth_m,
                    j.length_m,
                    j.stagger_m
                ))),
            cond.features
                .defects
                .map_or(String::new(), |d| quoted(format!(
                    "{} per km, {}-{} mm over {}-{} m",
                    d.per_km,
                    1e3 * d.min_depth_m,
                    1e3 * d.max_depth_m,
                    d.min_length_m,
                    d.max_length_m
                ))),
        );
    }
    csv
}

fn runs_csv(result: &SuiteResult) -> String {
    let mut csv = String::from("run,detector,speed_mps,speed_range_mps,track,damper,bogie,noise,fault_corner,fault_level,alarms,early_alarms,delay_s,score,isolated,remaining,isolated_blind,remaining_blind\n");
    for o in &result.outcomes {
        let cond = &result.conditions[o.condition];
        let run = &result.runs[o.run];
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{:.4},{},{},{},{},{},{:.3},{},{},{},{}",
            o.run,
            result.variants[o.variant].name,
            cond.speed_mps,
            cond.varying_mps
                .map_or(String::new(), |(lo, hi)| format!("{lo}-{hi}")),
            cond.track,
            cond.damper,
            if o.bogie == Bogie::Leading { 1 } else { 2 },
            run.noise,
            o.fault.map_or(String::new(), |f| f.corner.to_string()),
            o.fault.map_or(String::new(), |f| f.remaining.to_string()),
            o.alarms,
            o.early_alarms,
            o.delay_s.map_or(String::new(), |d| format!("{d:.3}")),
            o.score,
            o.isolated.map_or(String::new(), |i| i.corner.to_string()),
            o.isolated
                .map_or(String::new(), |i| format!("{:.3}", i.remaining)),
            o.isolated_blind
                .map_or(String::new(), |i| i.corner.to_string()),
            o.isolated_blind
                .map_or(String::new(), |i| format!("{:.3}", i.remaining)),
        );
    }
    csv
}

/// ROC curves per level and the delay chart; returns their links.
fn figures(
    result: &SuiteResult,
    scores: &[VariantScore],
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<String, EvalError> {
    let mut md = String::from("\n## Figures\n\n");
    for (li, level) in result.config.levels.iter().enumerate() {
        let lines = scores
            .iter()
            .enumerate()
            .map(|(vi, s)| {
                let mine = result.outcomes.iter().filter(|o| o.variant == vi);
                let pos: Vec<f64> = mine
                    .clone()
                    .filter(|o| o.fault.is_some_and(|x| x.remaining == *level))
                    .map(|o| o.score)
                    .collect();
                let neg: Vec<f64> = mine
                    .filter(|o| o.fault.is_none())
                    .map(|o| o.score)
                    .collect();
                Line {
                    label: format!("{} (AUC {:.3})", s.name, s.levels[li].auc),
                    points: roc(&pos, &neg),
                }
            })
            .collect();
        let p = out.join(format!("roc_{:.0}.svg", 100.0 * level));
        Chart {
            title: format!("ROC, faults at {:.0} % remaining damping", 100.0 * level),
            x_label: "false-positive rate (healthy runs)".into(),
            y_label: "true-positive rate".into(),
            lines,
            markers: vec![],
        }
        .write_svg(&p)?;
        figure_link(&mut md, &p);
        files.push(p);
    }
    let lines = scores
        .iter()
        .map(|s| Line {
            label: s.name.clone(),
            points: s
                .levels
                .iter()
                .filter_map(|l| l.mean_delay_s.map(|d| (100.0 * l.level, d)))
                .collect(),
        })
        .filter(|l| !l.points.is_empty())
        .collect();
    let p = out.join("delay.svg");
    Chart {
        title: "Mean detection delay against the remaining damping of the faulty damper".into(),
        x_label: "remaining damping, %".into(),
        y_label: "delay after onset, s".into(),
        lines,
        markers: vec![],
    }
    .write_svg(&p)?;
    figure_link(&mut md, &p);
    files.push(p);
    Ok(md)
}

/// Median of the thresholds a variant ran with, over conditions and
/// bogies.
fn median_threshold(result: &SuiteResult, vi: usize) -> f64 {
    let mut t: Vec<f64> = result
        .thresholds
        .iter()
        .flat_map(|per_variant| per_variant[vi])
        .collect();
    t.sort_by(f64::total_cmp);
    if t.is_empty() {
        f64::NAN
    } else {
        t[t.len() / 2]
    }
}

/// The mechanism behind a detector's weak spots, with the numbers of this
/// run: its window, prefilter and thresholds.
fn mechanism(result: &SuiteResult, vi: usize) -> String {
    use railfdi_detect::DetectorKind as K;
    let spec = &result.variants[vi].spec;
    let window = spec.config.window_s;
    let threshold = median_threshold(result, vi);
    let rule = result.config.rule;
    let threshold_text = match (result.config.sequential, rule) {
        (Some(st), _) => format!(
            "what the {st} statistic, on whitened blocks of one window, needs to cross its threshold within the run"
        ),
        (None, railfdi_detect::Rule::Immediate) => format!(
            "the threshold (median {threshold:.1} σ of their fluctuation over the conditions of this run)"
        ),
        (None, _) => format!(
            "the threshold (median {threshold:.1} on the {rule:?} statistic, in σ units)"
        ),
    };
    let band = match spec.config.prefilter {
        Prefilter::ThesisNotch => {
            "the input in time sits below the bogie modes, which the thesis notch keeps (SPEC §5)"
                .to_string()
        }
        Prefilter::BandPass { low_hz, high_hz } => format!(
            "the {low_hz}-{high_hz} Hz band-pass passes only frequencies above the bogie modes, where the input then carries little energy, so sensor noise weighs more in the coefficients"
        ),
        Prefilter::None => {
            "the input in time sits below the bogie modes and no prefilter shapes it".to_string()
        }
    };
    match spec.kind {
        K::Rms | K::Variance => {
            "its level follows the vibration level, which changes with speed, track roughness and the ±spread of healthy components as much as with a fault; a damper fault mostly moves energy between corners".to_string()
        }
        K::CcfValue => {
            "not normalised: it carries the coefficient's fault pattern and the energy change, so it is sensitive, but its healthy level follows the vibration level, so a baseline learned on one stretch of track or at one speed raises false alarms on another".to_string()
        }
        K::CcfCoefficient => format!(
            "on steep spectra (FRA, ERRI) at low speed {band}, and a fault moves the {window} s coefficients by less than {threshold_text} although their mean over the rest of the run still isolates it: a longer window or a persistence or CUSUM rule trades delay for sensitivity; the ±spread of healthy dampers and springs unbalances the bogie like a small fault, so 75 % faults hide in it; and the healthy level depends on the spectrum's shape in time, which on steep spectra moves with speed, so thresholds do not carry over between speeds there (the robustness table)"
        ),
        K::RelativeVariance => {
            "with the consistent input the primary resonance dominates the corner variances and a front damper fault barely lowers its corner's variance (SPEC §3); the healthy front/rear asymmetry also varies with speed".to_string()
        }
        K::Plugin(p) => format!("the plug-in `{}` has no known mechanism here", p.name()),
    }
}

/// Where each detector falls short in this suite, found from the scores,
/// with the known mechanism behind it.
fn failures(result: &SuiteResult, scores: &[VariantScore]) -> String {
    let mut md = String::from("\n## Where and why each detector fails\n\n");
    let c = &result.config;
    for (vi, s) in scores.iter().enumerate() {
        let mut weak = Vec::new();
        let mut undetected = Vec::new();
        for track in &c.tracks {
            for v in &c.speeds_mps {
                let f = half_faults(result, vi, *v, track);
                if f.len() >= 2 {
                    let right = f.iter().filter(|o| isolated_right(o)).count();
                    if (right as f64) < 0.8 * f.len() as f64 {
                        weak.push(format!("{track} at {v} m/s ({right}/{})", f.len()));
                    }
                    let detected = f.iter().filter(|o| o.delay_s.is_some()).count();
                    if (detected as f64) < 0.8 * f.len() as f64 {
                        undetected.push(format!("{track} at {v} m/s ({detected}/{})", f.len()));
                    }
                }
            }
        }
        let low_detect: Vec<String> = s
            .levels
            .iter()
            .filter(|l| l.detection_rate < 0.8)
            .map(|l| {
                format!(
                    "{:.0} % faults detected in {}",
                    100.0 * l.level,
                    pct(l.detection_rate)
                )
            })
            .collect();
        let why = mechanism(result, vi);
        let _ = writeln!(
            md,
            "- **{}**: {}{}{}{}. Known mechanism: {why}.",
            s.name,
            if weak.is_empty() {
                "isolates 50 % faults in at least 80 % of the runs of every condition".to_string()
            } else {
                format!(
                    "isolates 50 % faults in fewer than 80 % of runs at {}",
                    weak.join(", ")
                )
            },
            if undetected.is_empty() {
                String::new()
            } else {
                format!(
                    "; detects fewer than 80 % of 50 % faults at {}",
                    undetected.join(", ")
                )
            },
            if low_detect.is_empty() {
                String::new()
            } else {
                format!("; overall {}", low_detect.join(", "))
            },
            if s.false_alarms_per_hour > 10.0 * c.false_alarms_per_hour {
                format!(
                    "; {:.1} false alarms/h against a target of {}",
                    s.false_alarms_per_hour, c.false_alarms_per_hour
                )
            } else {
                String::new()
            }
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
    }

    fn half_fault(
        delay_s: Option<f64>,
        isolated: Option<(Corner, f64)>,
        blind: Option<(Corner, f64)>,
    ) -> Outcome {
        let read = |r: Option<(Corner, f64)>| {
            r.map(|(corner, remaining)| CornerLevel { corner, remaining })
        };
        Outcome {
            run: 7,
            variant: 0,
            condition: 0,
            bogie: Bogie::Leading,
            fault: Some(CornerLevel {
                corner: Corner::FrontLeft,
                remaining: 0.5,
            }),
            alarms: 1,
            early_alarms: 0,
            delay_s,
            score: 1.0,
            isolated: read(isolated),
            isolated_blind: read(blind),
            reference: None,
            tradeoff: Vec::new(),
        }
    }

    #[test]
    fn end_to_end_wants_detection_the_right_damper_and_the_severity() {
        let fl = Corner::FrontLeft;
        let right = half_fault(Some(2.0), Some((fl, 0.6)), Some((fl, 0.4)));
        assert!(blind_end_to_end(&right) && known_end_to_end(&right));
        // each of the three conditions alone fails it
        let late = half_fault(None, Some((fl, 0.5)), Some((fl, 0.5)));
        assert!(!blind_end_to_end(&late) && !known_end_to_end(&late));
        let wrong = half_fault(Some(2.0), Some((Corner::RearLeft, 0.5)), Some((fl, 0.5)));
        assert!(blind_end_to_end(&wrong) && !known_end_to_end(&wrong));
        let off = half_fault(Some(2.0), Some((fl, 0.5)), Some((fl, 0.5 + 0.151)));
        assert!(!blind_end_to_end(&off) && known_end_to_end(&off));
        assert_eq!(
            family_cell(&[&right, &late, &wrong, &off]),
            "50 % (2/4) · 50 %"
        );
        assert_eq!(family_cell(&[]), "–");
    }
}
