//! Several detectors and decisions side by side, each run as it ships:
//! calibrated by the library's [`railfdi_detect::Calibrator`] on each
//! vehicle's own healthy recording and monitored by its
//! [`railfdi_detect::Monitor`] on the same fresh recordings
//! ([`crate::shipped::run_variants`]). Nothing a user would not know
//! reaches a variant: both bogies are monitored, isolation is among the
//! eight dampers from the alarm on, the damper law is unknown to
//! calibration, the remaining damping is drawn continuously.
//!
//! [`score`] reduces each variant's [`ShippedResult`] to the figures of
//! the report; [`write_report`] writes `compare.md`, `summary.csv`,
//! `runs.csv` and `detection.svg`. The first variant is the default (what
//! `railfdi calibrate` fits with no flags), and the report says whether
//! it is also the measured best ([`best`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use railfdi_detect::sequential::poisson_interval;
use railfdi_detect::DamperId;

use crate::error::{create_dir, write_file, EvalError};
use crate::plot::{figure_link, Chart, Line};
use crate::shipped::{
    markdown, FaultyOutcome, ShippedConfig, ShippedResult, Variant, END_TO_END_TOLERANCE,
};

/// Bands of remaining damping the detection table is split into.
pub const REMAINING_BANDS: [(f64, f64); 4] = [(0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 0.9)];

/// What one variant scored.
#[derive(Debug, Clone, PartialEq)]
pub struct VariantScore {
    /// The variant's name.
    pub name: String,
    /// Faults with remaining damping at most 0.5.
    pub severe: usize,
    /// Of those, end to end ([`FaultyOutcome::end_to_end`]).
    pub severe_end_to_end: usize,
    /// Faults with remaining damping in (0.5, 0.8].
    pub moderate: usize,
    /// Of those, detected within 60 s.
    pub moderate_within_60_s: usize,
    /// Faulty recordings.
    pub faulty: usize,
    /// Of those, detected (the faulty bogie alarmed at or after the onset).
    pub detected: usize,
    /// Median delay of the detected, s.
    pub median_delay_s: Option<f64>,
    /// Of the detected, those whose finding names the right damper of the
    /// eight.
    pub right_damper: usize,
    /// Median |found − true remaining damping| where the damper is right.
    pub median_severity_error: Option<f64>,
    /// Where the damper is right, the true remaining damping inside the
    /// finding's 95 % interval.
    pub interval_covers: usize,
    /// Median width of those intervals.
    pub median_interval_width: Option<f64>,
    /// Faulty recordings with an alarm on the healthy bogie.
    pub other_bogie_alarmed: usize,
    /// Faulty recordings with an alarm of the faulty bogie before the onset.
    pub early_alarmed: usize,
    /// Detected faults whose finding was "no single damper".
    pub no_single_damper: usize,
    /// Alarms on the fresh healthy recordings.
    pub fresh_alarms: usize,
    /// Fresh recordings with at least one alarm.
    pub fresh_recordings_alarmed: usize,
    /// Fresh recordings.
    pub fresh_recordings: usize,
    /// Bogie-hours of fresh recordings.
    pub fresh_bogie_hours: f64,
    /// Alarms on the long healthy recordings.
    pub long_alarms: usize,
    /// Bogie-hours of long recordings.
    pub long_bogie_hours: f64,
    /// Per band of [`REMAINING_BANDS`]: faults, detected, median delay.
    pub bands: Vec<(usize, usize, Option<f64>)>,
    /// `confusion[true][found]` over the detected faults, dampers in
    /// [`DamperId::ALL`] order, a ninth column for no damper named.
    pub confusion: [[usize; 9]; 8],
}

impl VariantScore {
    /// False alarms per bogie-hour over every healthy recording.
    pub fn false_alarms_per_hour(&self) -> f64 {
        let hours = self.fresh_bogie_hours + self.long_bogie_hours;
        if hours > 0.0 {
            (self.fresh_alarms + self.long_alarms) as f64 / hours
        } else {
            0.0
        }
    }

    /// The 95 % interval (exact Poisson) of [`Self::false_alarms_per_hour`].
    pub fn false_alarm_interval(&self) -> (f64, f64) {
        let hours = self.fresh_bogie_hours + self.long_bogie_hours;
        let (lo, hi) = poisson_interval(self.fresh_alarms + self.long_alarms, 0.95);
        if hours > 0.0 {
            (lo / hours, hi / hours)
        } else {
            (0.0, f64::INFINITY)
        }
    }

    /// Share of the severe faults found end to end.
    pub fn end_to_end_share(&self) -> f64 {
        share(self.severe_end_to_end, self.severe)
    }
}

fn share(n: usize, d: usize) -> f64 {
    if d == 0 {
        0.0
    } else {
        n as f64 / d as f64
    }
}

fn median(mut x: Vec<f64>) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    x.sort_by(f64::total_cmp);
    let n = x.len();
    Some(if n % 2 == 1 {
        x[n / 2]
    } else {
        0.5 * (x[n / 2 - 1] + x[n / 2])
    })
}

fn damper_index(d: DamperId) -> usize {
    DamperId::ALL
        .iter()
        .position(|x| *x == d)
        .expect("ALL holds every damper")
}

/// The figures of one variant's result.
pub fn score(name: &str, result: &ShippedResult) -> VariantScore {
    let f = &result.faulty;
    let s = result.scores();
    let detected: Vec<&FaultyOutcome> = f.iter().filter(|o| o.delay_s.is_some()).collect();
    let right: Vec<&&FaultyOutcome> = detected
        .iter()
        .filter(|o| o.found.is_some_and(|(d, _)| d == o.damper))
        .collect();
    let mut confusion = [[0; 9]; 8];
    for o in &detected {
        let column = o.found.map_or(8, |(d, _)| damper_index(d));
        confusion[damper_index(o.damper)][column] += 1;
    }
    let bands = REMAINING_BANDS
        .iter()
        .enumerate()
        .map(|(i, (lo, hi))| {
            let in_band: Vec<_> = f
                .iter()
                .filter(|o| {
                    o.remaining >= *lo && (o.remaining < *hi || i + 1 == REMAINING_BANDS.len())
                })
                .collect();
            let delays: Vec<f64> = in_band.iter().filter_map(|o| o.delay_s).collect();
            (in_band.len(), delays.len(), median(delays))
        })
        .collect();
    let h = &result.healthy();
    VariantScore {
        name: name.to_string(),
        severe: s.severe,
        severe_end_to_end: s.severe_end_to_end,
        moderate: s.moderate,
        moderate_within_60_s: s.moderate_within_60_s,
        faulty: f.len(),
        detected: detected.len(),
        median_delay_s: median(detected.iter().filter_map(|o| o.delay_s).collect()),
        right_damper: right.len(),
        median_severity_error: median(
            right
                .iter()
                .filter_map(|o| o.found.map(|(_, r)| (r - o.remaining).abs()))
                .collect(),
        ),
        interval_covers: right.iter().filter(|o| o.interval_covers()).count(),
        median_interval_width: median(
            right
                .iter()
                .filter_map(|o| o.interval.map(|(lo, hi)| hi - lo))
                .collect(),
        ),
        other_bogie_alarmed: s.other_bogie_alarmed,
        early_alarmed: f.iter().filter(|o| o.early_alarms > 0).count(),
        no_single_damper: detected.iter().filter(|o| o.no_single_damper).count(),
        fresh_alarms: h.fresh_alarms,
        fresh_recordings_alarmed: h.fresh_recordings_alarmed,
        fresh_recordings: result.fresh_recordings,
        fresh_bogie_hours: h.fresh_bogie_hours,
        long_alarms: h.long_alarms,
        long_bogie_hours: h.long_bogie_hours,
        bands,
        confusion,
    }
}

/// The measured best of `scores`: among the variants whose false alarms
/// per hour are at most twice `target_per_hour` and whose healthy bogie
/// alarmed in at most 1 % of the faulty recordings, the highest end-to-end
/// share, then the most moderate faults detected within 60 s, then the
/// fewest false alarms; the first variant on a tie. `None` when no variant
/// holds the false-alarm limits.
pub fn best(scores: &[VariantScore], target_per_hour: f64) -> Option<usize> {
    let holds = |s: &VariantScore| {
        s.false_alarms_per_hour() <= 2.0 * target_per_hour
            && s.other_bogie_alarmed as f64 <= 0.01 * s.faulty as f64
    };
    let key = |s: &VariantScore| {
        (
            s.end_to_end_share(),
            share(s.moderate_within_60_s, s.moderate),
            -(s.false_alarms_per_hour()),
        )
    };
    let mut best: Option<usize> = None;
    for (i, s) in scores.iter().enumerate() {
        if !holds(s) {
            continue;
        }
        match best {
            Some(b) if key(&scores[b]) >= key(s) => {}
            _ => best = Some(i),
        }
    }
    best
}

/// The files of a report.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareReport {
    /// Every variant's figures, in the variants' order.
    pub scores: Vec<VariantScore>,
    /// The measured best ([`best`]).
    pub best: Option<usize>,
    /// The files written.
    pub files: Vec<PathBuf>,
}

fn pct(n: usize, d: usize) -> String {
    if d == 0 {
        "-".to_string()
    } else {
        format!("{:.1} % ({n}/{d})", 100.0 * n as f64 / d as f64)
    }
}

fn seconds(x: Option<f64>) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:.1} s"))
}

/// Writes `compare.md`, `summary.csv`, `runs.csv` and `detection.svg`
/// into `out` for `variants` run as `config` ([`crate::shipped::run_variants`]
/// gave `results`, one per variant, the default first).
pub fn write_report(
    config: &ShippedConfig,
    variants: &[Variant],
    results: &[ShippedResult],
    out: &Path,
) -> Result<CompareReport, EvalError> {
    if variants.len() != results.len() || variants.is_empty() {
        return Err(EvalError::Setting {
            field: "results",
            reason: format!("{} variants but {} results", variants.len(), results.len()),
        });
    }
    create_dir(out)?;
    let target = config.calibrator.false_alarms_per_hour;
    let scores: Vec<VariantScore> = variants
        .iter()
        .zip(results)
        .map(|(v, r)| score(&v.name, r))
        .collect();
    let best = best(&scores, target);
    let mut files = Vec::new();

    let mut md = String::from("# Detectors and decisions as they ship\n\n");
    md.push_str(&setup_paragraph(config, variants));
    md.push_str(&verdict(&scores, best, target));
    md.push_str(&summary_table(&scores));
    md.push_str(&band_table(&scores));
    md.push_str(&condition_table(variants, results));
    md.push_str(&confusion_table(&scores[0]));
    let chart = detection_chart(&scores);
    let svg = out.join("detection.svg");
    chart.write_svg(&svg)?;
    md.push_str("\n## Detected share by remaining damping\n\n");
    figure_link(&mut md, &svg);
    files.push(svg);
    md.push_str(&format!(
        "\n## The default, `{}`, recording by recording\n\n",
        variants[0].name
    ));
    md.push_str(&markdown(config, &results[0]));

    for (name, text) in [
        ("compare.md", md),
        ("summary.csv", summary_csv(&scores)),
        ("runs.csv", runs_csv(variants, results)),
    ] {
        let path = out.join(name);
        write_file(&path, &text)?;
        files.push(path);
    }
    Ok(CompareReport {
        scores,
        best,
        files,
    })
}

fn setup_paragraph(config: &ShippedConfig, variants: &[Variant]) -> String {
    let conditions = config.tracks.len()
        * config.dampers.len()
        * (config.speeds_mps.len() + usize::from(config.varying_speed_mps.is_some()));
    let vehicles = conditions * config.vehicles_per_condition;
    let speeds: Vec<String> = config.speeds_mps.iter().map(|v| format!("{v}")).collect();
    let tracks: Vec<String> = config.tracks.iter().map(|t| t.to_string()).collect();
    let dampers: Vec<String> = config.dampers.iter().map(|d| d.to_string()).collect();
    let varying = config
        .varying_speed_mps
        .map_or_else(String::new, |(lo, hi)| {
            format!(" and a speed varying over {lo}-{hi} m/s")
        });
    let mut s = format!(
        "{vehicles} vehicles ({} per condition): speeds {} m/s{varying}; tracks {}; dampers {}; \
         each with its own ±{:.0} % spread of the primary springs and dampers and a sensor noise \
         floor up to {:.1} % of its channels' peaks. Each vehicle is calibrated by every variant on \
         the same {:.0} s of its own healthy running, then monitored from a cold start on both bogies \
         on {} faulty recordings of {:.0} s (one damper of eight, remaining damping uniform in \
         {}-{}, onset uniform in {}-{} s), {} fresh healthy recordings of {:.0} s",
        config.vehicles_per_condition,
        speeds.join(", "),
        tracks.join(", "),
        dampers.join(", "),
        100.0 * config.spread,
        100.0 * config.max_noise,
        config.healthy_s,
        config.faulty_per_vehicle,
        config.faulty_s,
        config.remaining.0,
        config.remaining.1,
        config.onset_s.0,
        config.onset_s.1,
        config.fresh_per_vehicle,
        config.fresh_s,
    );
    if config.long_s > 0.0 {
        let _ = write!(s, " and one of {:.0} s", config.long_s);
    }
    s.push_str(". Every variant sees the same recordings. Target: ");
    let _ = writeln!(
        s,
        "{} false alarms per hour per bogie. Variants: {}.\n",
        config.calibrator.false_alarms_per_hour,
        variants
            .iter()
            .map(|v| format!("`{}`", v.name))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}

fn verdict(scores: &[VariantScore], best: Option<usize>, target: f64) -> String {
    let default = &scores[0].name;
    match best {
        Some(0) => format!(
            "**The default, `{default}`, is the measured best**: of the variants with at most \
             {} false alarms per hour and alarms on the healthy bogie in at most 1 % of the faulty \
             recordings, it finds the most severe faults end to end (then: moderate faults within \
             60 s, then fewest false alarms).\n\n",
            2.0 * target
        ),
        Some(b) => format!(
            "**The default, `{default}`, is not the measured best here: `{}` is** (of the variants \
             with at most {} false alarms per hour and alarms on the healthy bogie in at most 1 % of \
             the faulty recordings, it finds the most severe faults end to end). A default that \
             measures worse than an option is wrong; see the tables for by how much.\n\n",
            scores[b].name,
            2.0 * target
        ),
        None => format!(
            "**No variant holds {} false alarms per hour with alarms on the healthy bogie in at \
             most 1 % of the faulty recordings** on these recordings.\n\n",
            2.0 * target
        ),
    }
}

fn summary_table(scores: &[VariantScore]) -> String {
    let mut s = format!(
        "## Summary\n\nEnd to end: detected, the right damper of eight named, the remaining \
         damping within {END_TO_END_TOLERANCE}. Right damper and severity error are over the detected \
         faults. False alarms count every alarm of both bogies on the healthy recordings; \
         \"fresh alarmed\" is the share of fresh recordings with an alarm (false alarms per \
         recording start).\n\n| variant | end to end, remaining ≤ 0.5 | detected ≤ 60 s, 0.5-0.8 | \
         detected | median delay | right damper | median severity error | in 95 % interval (median width) | \
         healthy bogie alarmed | alarmed before onset | false alarms/h (95 %) | fresh alarmed | fresh /h | long /h |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    );
    for v in scores {
        let (lo, hi) = v.false_alarm_interval();
        let rate = |n: usize, h: f64| {
            if h > 0.0 {
                format!("{:.3}", n as f64 / h)
            } else {
                "-".into()
            }
        };
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} | {:.3} ({lo:.3}-{hi:.3}) | {} | {} | {} |",
            v.name,
            pct(v.severe_end_to_end, v.severe),
            pct(v.moderate_within_60_s, v.moderate),
            pct(v.detected, v.faulty),
            seconds(v.median_delay_s),
            pct(v.right_damper, v.detected),
            v.median_severity_error
                .map_or_else(|| "-".to_string(), |e| format!("{e:.3}")),
            pct(v.interval_covers, v.right_damper),
            v.median_interval_width
                .map_or_else(|| "-".to_string(), |e| format!("{e:.2}")),
            pct(v.other_bogie_alarmed, v.faulty),
            pct(v.early_alarmed, v.faulty),
            v.false_alarms_per_hour(),
            pct(v.fresh_recordings_alarmed, v.fresh_recordings),
            rate(v.fresh_alarms, v.fresh_bogie_hours),
            rate(v.long_alarms, v.long_bogie_hours),
        );
    }
    s
}

fn band_table(scores: &[VariantScore]) -> String {
    let mut s = String::from(
        "\n## Detection by remaining damping\n\nDetected share (median delay) of the faults whose \
         remaining damping is in each band.\n\n| variant |",
    );
    for (lo, hi) in REMAINING_BANDS {
        let _ = write!(s, " {lo}-{hi} |");
    }
    s.push_str("\n| --- |");
    s.push_str(&" --- |".repeat(REMAINING_BANDS.len()));
    s.push('\n');
    for v in scores {
        let _ = write!(s, "| `{}` |", v.name);
        for (n, d, delay) in &v.bands {
            let _ = write!(s, " {} {} |", pct(*d, *n), seconds(*delay));
        }
        s.push('\n');
    }
    s
}

fn condition_table(variants: &[Variant], results: &[ShippedResult]) -> String {
    let mut conditions: Vec<&str> = Vec::new();
    for v in &results[0].vehicles {
        if !conditions.contains(&v.condition.as_str()) {
            conditions.push(&v.condition);
        }
    }
    let mut s = String::from(
        "\n## By condition\n\nEnd to end of the faults with remaining damping ≤ 0.5, and false \
         alarms on the healthy recordings.\n\n| condition |",
    );
    for v in variants {
        let _ = write!(s, " `{}` |", v.name);
    }
    s.push_str("\n| --- |");
    s.push_str(&" --- |".repeat(variants.len()));
    s.push('\n');
    for c in conditions {
        let _ = write!(s, "| {c} |");
        for r in results {
            let vehicles: Vec<usize> = r
                .vehicles
                .iter()
                .filter(|v| v.condition == c)
                .map(|v| v.vehicle)
                .collect();
            let severe: Vec<_> = r
                .faulty
                .iter()
                .filter(|f| vehicles.contains(&f.vehicle) && f.severe())
                .collect();
            let e2e = severe.iter().filter(|f| f.end_to_end()).count();
            let false_alarms: usize = r
                .vehicles
                .iter()
                .filter(|v| v.condition == c)
                .map(|v| v.false_alarms.len())
                .sum();
            let _ = write!(s, " {e2e}/{}, {false_alarms} FA |", severe.len());
        }
        s.push('\n');
    }
    s
}

fn confusion_table(v: &VariantScore) -> String {
    let mut s = format!(
        "\n## Isolation of `{}`\n\nDetected faults: the true damper (rows) against the damper the \
         finding names (columns; `none`: no single damper or no estimate).\n\n| true \\ found |",
        v.name
    );
    for d in DamperId::ALL {
        let _ = write!(s, " {d} |");
    }
    s.push_str(" none |\n| --- |");
    s.push_str(&" --- |".repeat(9));
    s.push('\n');
    for (d, row) in DamperId::ALL.iter().zip(&v.confusion) {
        let _ = write!(s, "| {d} |");
        for n in row {
            let _ = write!(s, " {n} |");
        }
        s.push('\n');
    }
    s
}

fn detection_chart(scores: &[VariantScore]) -> Chart {
    Chart {
        title: "Detected share by remaining damping".into(),
        x_label: "remaining damping (band middle)".into(),
        y_label: "detected".into(),
        lines: scores
            .iter()
            .map(|v| Line {
                label: v.name.clone(),
                points: REMAINING_BANDS
                    .iter()
                    .zip(&v.bands)
                    .map(|((lo, hi), (n, d, _))| (0.5 * (lo + hi), share(*d, *n)))
                    .collect(),
            })
            .collect(),
        markers: vec![0.5],
    }
}

fn summary_csv(scores: &[VariantScore]) -> String {
    let mut s = String::from(
        "variant,severe,severe_end_to_end,moderate,moderate_within_60_s,faulty,detected,\
         median_delay_s,right_damper,median_severity_error,interval_covers,median_interval_width,\
         other_bogie_alarmed,early_alarmed,\
         no_single_damper,fresh_alarms,fresh_recordings_alarmed,fresh_recordings,\
         fresh_bogie_hours,long_alarms,long_bogie_hours,false_alarms_per_hour\n",
    );
    let opt = |x: Option<f64>| x.map_or_else(String::new, |v| format!("{v:.4}"));
    for v in scores {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.4},{},{:.4},{:.5}",
            v.name,
            v.severe,
            v.severe_end_to_end,
            v.moderate,
            v.moderate_within_60_s,
            v.faulty,
            v.detected,
            opt(v.median_delay_s),
            v.right_damper,
            opt(v.median_severity_error),
            v.interval_covers,
            opt(v.median_interval_width),
            v.other_bogie_alarmed,
            v.early_alarmed,
            v.no_single_damper,
            v.fresh_alarms,
            v.fresh_recordings_alarmed,
            v.fresh_recordings,
            v.fresh_bogie_hours,
            v.long_alarms,
            v.long_bogie_hours,
            v.false_alarms_per_hour()
        );
    }
    s
}

fn runs_csv(variants: &[Variant], results: &[ShippedResult]) -> String {
    let mut s = String::from(
        "variant,vehicle,condition,damper,remaining,onset_s,delay_s,early_alarms,\
         other_bogie_alarms,found_damper,found_remaining,interval_low,interval_high,no_single_damper,\
         end_to_end\n",
    );
    for (v, r) in variants.iter().zip(results) {
        for f in &r.faulty {
            let condition = r
                .vehicles
                .iter()
                .find(|x| x.vehicle == f.vehicle)
                .map_or("", |x| x.condition.as_str());
            let _ = writeln!(
                s,
                "{},{},{},{},{:.4},{:.3},{},{},{},{},{},{},{},{},{}",
                v.name,
                f.vehicle,
                condition,
                f.damper,
                f.remaining,
                f.onset_s,
                f.delay_s.map_or_else(String::new, |d| format!("{d:.3}")),
                f.early_alarms,
                f.other_bogie_alarms,
                f.found.map_or_else(String::new, |(d, _)| d.to_string()),
                f.found.map_or_else(String::new, |(_, r)| format!("{r:.4}")),
                f.interval
                    .map_or_else(String::new, |(lo, _)| format!("{lo:.4}")),
                f.interval
                    .map_or_else(String::new, |(_, hi)| format!("{hi:.4}")),
                f.no_single_damper,
                f.end_to_end()
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use railfdi_detect::Bogie;

    fn fault(
        damper: DamperId,
        remaining: f64,
        delay: Option<f64>,
        found: Option<(DamperId, f64)>,
    ) -> FaultyOutcome {
        FaultyOutcome {
            vehicle: 0,
            damper,
            remaining,
            onset_s: 10.0,
            delay_s: delay,
            early_alarms: 0,
            other_bogie_alarms: 0,
            found,
            interval: found.map(|(_, r)| (r - 0.05, r + 0.05)),
            no_single_damper: false,
        }
    }

    fn result(faulty: Vec<FaultyOutcome>, fresh_alarms: usize) -> ShippedResult {
        let healthy = crate::shipped::HealthyOutcome {
            fresh_alarms,
            fresh_recordings_alarmed: fresh_alarms,
            fresh_bogie_hours: 10.0,
            long_alarms: 0,
            long_bogie_hours: 10.0,
            ..Default::default()
        };
        ShippedResult {
            faulty,
            vehicles: vec![crate::shipped::VehicleOutcome {
                vehicle: 0,
                condition: "fra4 50 m/s linear".into(),
                noise: 0.01,
                healthy,
                false_alarms: (0..fresh_alarms)
                    .map(|_| (Bogie::Leading, true, 5.0))
                    .collect(),
            }],
            fresh_recordings: 300,
        }
    }

    #[test]
    fn scores_count_what_each_recording_gave() {
        let a = DamperId::ALL[0];
        let b = DamperId::ALL[5];
        let r = result(
            vec![
                // end to end
                fault(a, 0.3, Some(2.0), Some((a, 0.35))),
                // right damper, severity off by 0.2
                fault(a, 0.1, Some(4.0), Some((a, 0.3))),
                // wrong damper
                fault(b, 0.4, Some(6.0), Some((a, 0.4))),
                // moderate, detected late
                fault(b, 0.7, Some(70.0), None),
                // moderate, missed
                fault(b, 0.78, None, None),
            ],
            2,
        );
        let s = score("x", &r);
        assert_eq!((s.severe, s.severe_end_to_end), (3, 1));
        assert_eq!((s.moderate, s.moderate_within_60_s), (2, 0));
        assert_eq!((s.faulty, s.detected, s.right_damper), (5, 4, 2));
        assert_eq!(s.median_delay_s, Some(5.0));
        let e = s.median_severity_error.expect("two right dampers");
        assert!((e - 0.125).abs() < 1e-12, "{e}");
        // 0.3 in 0.30-0.40; 0.1 not in 0.25-0.35
        assert_eq!(s.interval_covers, 1);
        assert_eq!(s.confusion[0][0], 2);
        assert_eq!(s.confusion[5][0], 1);
        assert_eq!(s.confusion[5][8], 1);
        assert_eq!(
            s.bands.iter().map(|b| (b.0, b.1)).collect::<Vec<_>>(),
            vec![(1, 1), (2, 2), (1, 1), (1, 0)]
        );
        assert!((s.false_alarms_per_hour() - 0.1).abs() < 1e-12);
        let (lo, hi) = s.false_alarm_interval();
        assert!(lo < 0.1 && hi > 0.1);
    }

    #[test]
    fn the_best_holds_the_false_alarm_limits_first() {
        let a = DamperId::ALL[0];
        let good = result(vec![fault(a, 0.3, Some(2.0), Some((a, 0.3)))], 0);
        let noisy = result(vec![fault(a, 0.3, Some(1.0), Some((a, 0.3)))], 5);
        let weak = result(vec![fault(a, 0.3, None, None)], 0);
        let scores = |rs: &[&ShippedResult]| -> Vec<VariantScore> {
            rs.iter().map(|r| score("v", r)).collect()
        };
        // 5 alarms in 20 h is 0.25/h: over twice 0.01, out of the running
        assert_eq!(best(&scores(&[&noisy, &good]), 0.01), Some(1));
        assert_eq!(best(&scores(&[&weak, &good]), 0.01), Some(1));
        // a tie keeps the first
        assert_eq!(best(&scores(&[&good, &good]), 0.01), Some(0));
        assert_eq!(best(&scores(&[&noisy]), 0.01), None);
        // an alarm on the healthy bogie in more than 1 % of the faulty runs
        let mut other = good.clone();
        other.faulty[0].other_bogie_alarms = 1;
        assert_eq!(best(&scores(&[&other, &weak]), 0.01), Some(1));
    }
}
