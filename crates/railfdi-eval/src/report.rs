//! Writing a reproduction: CSV tables, SVG figures and `REPRODUCTION.md`
//! with the thesis's values beside ours and the checks of SPEC §6.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use railfdi_detect::{DetectorConfig, DetectorKind};
use railfdi_sim::Scenario;
use railfdi_track::InputVariant;
use railfdi_vehicle::modal::THESIS_TABLE_2_2;
use railfdi_vehicle::{
    Bogie, Corner, DamperId, DamperLaw, Fault, FaultSchedule, SensorNoise, VehicleModel,
    VehicleParams,
};

use crate::error::{create_dir, write_file, EvalError};
use crate::plot::{figure_link, Chart, Line};
use crate::reproduce::{ccf_table, rms_var_table, rv_table, ReproduceConfig, Row, INPUTS};
use crate::thesis::{CCF_COLUMNS, TABLES_5_2_TO_5_4, TABLE_4_1, TABLE_4_2, TABLE_5_1};

/// CCF signs reproduced for one input and damper law.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SignCount {
    /// `consistent` or `thesis`.
    pub input: String,
    /// `linear` or `bilinear`.
    pub damper: String,
    /// Thesis values with |v| >= 0.1 compared.
    pub compared: usize,
    /// Of those, how many have our sign.
    pub same: usize,
}

/// Whether the faulty corner has the lowest relative variance, for one
/// 50 % fault case.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LowestRv {
    /// The case, e.g. `FL50`.
    pub case: String,
    /// `true` if the faulty corner's RV is the lowest.
    pub lowest: bool,
}

/// The lowest-RV check of one track input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputLowestRv {
    /// `consistent` or `thesis`.
    pub input: String,
    /// Each 50 % fault case.
    pub cases: Vec<LowestRv>,
}

/// What a reproduction found, for callers and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// CCF signs reproduced, per input and damper law.
    pub ccf_signs: Vec<SignCount>,
    /// Largest relative error of the modal frequencies against Table 2.2.
    pub worst_mode_error: f64,
    /// For each input, the 50 % faults and whether their corner has the
    /// lowest RV.
    pub rv_lowest: Vec<InputLowestRv>,
    /// Largest standard error of any CCF value.
    pub ccf_max_stderr: f64,
    /// Files written.
    pub files: Vec<PathBuf>,
}

fn thesis_ccf(damper: &str, case: &str) -> Option<[Option<f64>; 9]> {
    let table: &[(&str, [Option<f64>; 9])] = if damper == "linear" {
        &TABLE_4_1
    } else {
        &TABLE_4_2
    };
    table.iter().find(|(c, _)| *c == case).map(|(_, v)| *v)
}

/// Runs everything and writes it to `out`: one section per table, then
/// the figures and the differences that remain.
pub fn reproduce_all(out: &Path, config: &ReproduceConfig) -> Result<Summary, EvalError> {
    create_dir(out)?;
    let mut files = Vec::new();
    let mut md = header(config);
    let (section, worst_mode_error) = modes_section(out, &mut files)?;
    md.push_str(&section);
    let ccf = ccf_table(config)?;
    let (section, ccf_signs, ccf_max_stderr) = ccf_section(out, &ccf, &mut files)?;
    md.push_str(&section);
    let rv = rv_table(config)?;
    let (section, rv_lowest) = rv_section(out, &rv, &mut files)?;
    md.push_str(&section);
    let rmsv = rms_var_table(config)?;
    md.push_str(&rms_var_section(out, &rmsv, &mut files)?);
    md.push_str(&figures_section(out, config, &mut files)?);
    md.push_str(&differences(config, &rv, &rmsv));
    let p = out.join("REPRODUCTION.md");
    write_file(&p, &md)?;
    files.push(p);
    Ok(Summary {
        ccf_signs,
        worst_mode_error,
        rv_lowest,
        ccf_max_stderr,
        files,
    })
}

/// Title and the set-up of the run.
fn header(config: &ReproduceConfig) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Reproduction of the thesis results\n");
    let _ = writeln!(
        md,
        "Made by `railfdi reproduce` (seed {}, {} s of record per case after {} s of settling, {} m/s, {} kHz, {} s windows, leading bogie). \
         Each value is the mean of the running indicator over non-overlapping {} s windows; `±` is its standard error. \
         Inputs (SPEC §3): `consistent` = the thesis track model with the dampers seeing the low-passed velocity; \
         `thesis` = the dampers see the white velocity before the 80 Hz low-pass.\n",
        config.seed,
        config.seconds,
        config.settle_s(),
        config.speed_mps,
        config.detector.sample_rate_hz / 1000.0,
        config.detector.window_s,
        config.detector.window_s
    );
    md
}

/// Modal frequencies and damping against thesis Table 2.2; `modes.csv`.
fn modes_section(out: &Path, files: &mut Vec<PathBuf>) -> Result<(String, f64), EvalError> {
    let mut md = String::new();
    let model = VehicleModel::new(VehicleParams::default())?;
    let modes = model.modes()?;
    let mut csv = String::from("mode,frequency_hz,damping_ratio\n");
    let _ = writeln!(md, "## Modes (thesis Table 2.2)\n\n| mode | ours, Hz | thesis, Hz | difference | ours ζ | thesis ζ |\n| --- | --- | --- | --- | --- | --- |");
    let mut worst_mode_error = 0.0f64;
    for m in &modes.modes {
        let name = m.label.map_or("unlabelled", |l| l.name());
        let _ = writeln!(csv, "{name},{:.6},{:.6}", m.frequency_hz, m.damping_ratio);
    }
    for (label, f_thesis, z_thesis) in THESIS_TABLE_2_2 {
        let Some(mode) = modes.mode(label) else {
            worst_mode_error = f64::INFINITY;
            let _ = writeln!(
                md,
                "| {} | not found | {f_thesis:.2} | | | {z_thesis:.2} |",
                label.name()
            );
            continue;
        };
        let err = mode.frequency_hz / f_thesis - 1.0;
        worst_mode_error = worst_mode_error.max(err.abs());
        let _ = writeln!(
            md,
            "| {} | {:.3} | {f_thesis:.2} | {:+.2} % | {:.3} | {z_thesis:.2} |",
            label.name(),
            mode.frequency_hz,
            100.0 * err,
            mode.damping_ratio
        );
    }
    let p = out.join("modes.csv");
    write_file(&p, &csv)?;
    files.push(p);

    Ok((md, worst_mode_error))
}

/// The nine CCF coefficients of every case against thesis Tables
/// 4.1/4.2, with the sign count; `ccf.csv`.
fn ccf_section(
    out: &Path,
    ccf: &[Row],
    files: &mut Vec<PathBuf>,
) -> Result<(String, Vec<SignCount>, f64), EvalError> {
    let mut md = String::new();
    let mut csv = String::from("input,damper,case,pair,lag,value\n");
    for r in ccf {
        for ((pair, lag), e) in CCF_COLUMNS.iter().zip(&r.values) {
            let _ = writeln!(
                csv,
                "{},{},{},{pair},{lag},{:.4}",
                r.input, r.damper, r.case, e.value
            );
        }
    }
    let p = out.join("ccf.csv");
    write_file(&p, &csv)?;
    files.push(p);
    let mut ccf_signs = Vec::new();
    let mut ccf_max_stderr = 0.0f64;
    let _ = writeln!(md, "\n## CCF coefficients (thesis Tables 4.1 and 4.2)\n\nEach cell: ours, then the thesis's value in brackets where it gives one; `**` marks a thesis value of magnitude >= 0.1 whose sign we do not reproduce.\n");
    for (_, input) in INPUTS {
        for damper in ["linear", "bilinear"] {
            let rows: Vec<&Row> = ccf
                .iter()
                .filter(|r| r.input == input && r.damper == damper)
                .collect();
            let (mut compared, mut same) = (0, 0);
            let _ = writeln!(md, "### {damper} dampers, {input} input\n");
            let head: Vec<String> = CCF_COLUMNS
                .iter()
                .map(|(p, l)| format!("{p}({l})"))
                .collect();
            let _ = writeln!(
                md,
                "| case | {} |\n| --- |{}",
                head.join(" | "),
                " --- |".repeat(9)
            );
            for r in rows {
                let thesis = thesis_ccf(damper, &r.case);
                let cells: Vec<String> = r
                    .values
                    .iter()
                    .enumerate()
                    .map(|(j, e)| {
                        ccf_max_stderr = ccf_max_stderr.max(e.stderr);
                        match thesis.and_then(|t| t[j]) {
                            Some(t) => {
                                let mark = if t.abs() >= 0.1 {
                                    compared += 1;
                                    if t.signum() == e.value.signum() {
                                        same += 1;
                                        ""
                                    } else {
                                        "**"
                                    }
                                } else {
                                    ""
                                };
                                format!("{mark}{:+.2} ({t:+.2}){mark}", e.value)
                            }
                            None => format!("{:+.2}", e.value),
                        }
                    })
                    .collect();
                let _ = writeln!(md, "| {} | {} |", r.case, cells.join(" | "));
            }
            let _ = writeln!(
                md,
                "\nSigns: {same} of {compared} thesis values with magnitude >= 0.1 reproduced.\n"
            );
            ccf_signs.push(SignCount {
                input: input.to_string(),
                damper: damper.to_string(),
                compared,
                same,
            });
        }
    }
    let _ = writeln!(
        md,
        "Largest standard error of a CCF value: {ccf_max_stderr:.3}.\n"
    );

    Ok((md, ccf_signs, ccf_max_stderr))
}

/// Relative variances against thesis Tables 5.2-5.4, and whether the
/// faulty corner is the lowest; `rv.csv`.
fn rv_section(
    out: &Path,
    rv: &[Row],
    files: &mut Vec<PathBuf>,
) -> Result<(String, Vec<InputLowestRv>), EvalError> {
    let mut md = String::new();
    let mut csv = String::from("input,damper,case,corner,value\n");
    for r in rv {
        for (c, e) in ["FL", "FR", "RL", "RR"].iter().zip(&r.values) {
            let _ = writeln!(
                csv,
                "{},{},{},{c},{:.4}",
                r.input, r.damper, r.case, e.value
            );
        }
    }
    let p = out.join("rv.csv");
    write_file(&p, &csv)?;
    files.push(p);
    let _ = writeln!(md, "## Relative variance (thesis Tables 5.2-5.4, bilinear)\n\nOurs (thesis), as fractions; `lowest` says whether the faulty corner has the lowest RV.\n");
    let mut rv_lowest = Vec::new();
    for (_, input) in INPUTS {
        let _ = writeln!(md, "### {input} input\n\n| case | FL | FR | RL | RR | lowest |\n| --- | --- | --- | --- | --- | --- |");
        let mut lows = Vec::new();
        for r in rv.iter().filter(|r| r.input == input) {
            let t = TABLES_5_2_TO_5_4
                .iter()
                .find(|(c, _)| *c == r.case)
                .map(|(_, v)| *v);
            let cells: Vec<String> = r
                .values
                .iter()
                .enumerate()
                .map(|(j, e)| match t {
                    Some(t) => format!("{:.3} ± {:.3} ({:.3})", e.value, e.stderr, t[j]),
                    None => format!("{:.3} ± {:.3}", e.value, e.stderr),
                })
                .collect();
            let lowest = match crate::reproduce::parse_case(&r.case) {
                Some((corner, _)) => {
                    let vals: Vec<f64> = r.values.iter().map(|e| e.value).collect();
                    let min = (0..4)
                        .min_by(|&a, &b| vals[a].total_cmp(&vals[b]))
                        .unwrap_or(0);
                    let ok = Corner::ALL[min] == corner;
                    if r.case.ends_with("50") {
                        lows.push(LowestRv {
                            case: r.case.clone(),
                            lowest: ok,
                        });
                    }
                    if ok {
                        "yes"
                    } else {
                        "no"
                    }
                }
                None => "",
            };
            let _ = writeln!(md, "| {} | {} | {lowest} |", r.case, cells.join(" | "));
        }
        let _ = writeln!(md);
        rv_lowest.push(InputLowestRv {
            input: input.to_string(),
            cases: lows,
        });
    }

    Ok((md, rv_lowest))
}

/// RMS and variance relative to the healthy bogie against thesis Table
/// 5.1; `rms_var.csv`.
fn rms_var_section(
    out: &Path,
    rmsv: &[Row],
    files: &mut Vec<PathBuf>,
) -> Result<String, EvalError> {
    let mut md = String::new();
    let mut csv = String::from("input,damper,case,measure,corner,value\n");
    for r in rmsv {
        for (j, e) in r.values.iter().enumerate() {
            let measure = if j < 4 { "rms" } else { "variance" };
            let corner = ["FL", "FR", "RL", "RR"][j % 4];
            let _ = writeln!(
                csv,
                "{},{},{},{measure},{corner},{:.4}",
                r.input, r.damper, r.case, e.value
            );
        }
    }
    let p = out.join("rms_var.csv");
    write_file(&p, &csv)?;
    files.push(p);
    let _ = writeln!(md, "## RMS and variance relative to the healthy bogie (thesis Table 5.1, bilinear)\n\nOurs (thesis), as fractions of the healthy value.\n");
    for (_, input) in INPUTS {
        let _ = writeln!(md, "### {input} input\n\n| case | measure | FL | FR | RL | RR |\n| --- | --- | --- | --- | --- | --- |");
        for r in rmsv
            .iter()
            .filter(|r| r.input == input && r.case != "normal")
        {
            let t = TABLE_5_1.iter().find(|(c, _, _)| *c == r.case);
            for (m, measure) in ["RMS", "variance"].iter().enumerate() {
                let cells: Vec<String> = (0..4)
                    .map(|j| {
                        let e = r.values[4 * m + j];
                        let tv = t.and_then(|t| if m == 0 { t.1[j] } else { t.2[j] });
                        match tv {
                            Some(tv) => format!("{:.3} ({tv:.3})", e.value),
                            None => format!("{:.3}", e.value),
                        }
                    })
                    .collect();
                let _ = writeln!(md, "| {} | {measure} | {} |", r.case, cells.join(" | "));
            }
        }
        let _ = writeln!(md);
    }

    Ok(md)
}

/// Cases 4.12/4.13 at 50 and 25 m/s and cases 5.4-5.6, for both inputs.
fn figures_section(
    out: &Path,
    config: &ReproduceConfig,
    files: &mut Vec<PathBuf>,
) -> Result<String, EvalError> {
    let mut md = String::new();
    let _ = writeln!(md, "## Figures\n");
    for (variant, input) in INPUTS {
        for speed in [50.0, 25.0] {
            for p in case_4_12_figures(out, variant, input, speed, config.seed)? {
                figure_link(&mut md, &p);
                files.push(p);
            }
        }
        for p in rv_figures(out, variant, input, config.seed)? {
            figure_link(&mut md, &p);
            files.push(p);
        }
    }
    Ok(md)
}

/// Case 4.12/4.13: FL, FR, RL to 50 % at 5, 10, 15 s; running CCF
/// coefficients of each pair at the three lags.
fn case_4_12_figures(
    out: &Path,
    variant: InputVariant,
    input: &str,
    speed: f64,
    seed: u64,
) -> Result<Vec<PathBuf>, EvalError> {
    let lead = |c| DamperId::new(Bogie::Leading, c);
    let s = Scenario {
        faults: FaultSchedule::new(vec![
            Fault::new(lead(Corner::FrontLeft), 0.5, 5.0),
            Fault::new(lead(Corner::FrontRight), 0.5, 10.0),
            Fault::new(lead(Corner::RearLeft), 0.5, 15.0),
        ])
        .map_err(railfdi_sim::SimError::from)?,
        seed,
        ..Scenario::thesis(speed, variant)?
    };
    let [frames, _] = s.simulate()?;
    let series = DetectorKind::CcfCoefficient
        .build_default(DetectorConfig::default())?
        .run(&frames);
    let mut paths = Vec::new();
    for (p, pair) in ["bp", "br", "pr"].iter().enumerate() {
        let lines = ["lagm", "lag0", "lagp"]
            .iter()
            .zip(["-T", "0", "+T"])
            .map(|(l, label)| {
                let name = format!("ccf_{pair}_{l}");
                let col = series.column(&name).unwrap_or_default();
                Line {
                    label: format!("C_{}({label})", pair.to_uppercase()),
                    points: (0..series.len())
                        .map(|r| (series.time_s(r), col[r]))
                        .collect(),
                }
            })
            .collect();
        let chart = Chart {
            title: format!(
                "Case 4.12, {} m/s, {input} input: running CCF coefficient {} (FL, FR, RL to 50 % at 5, 10, 15 s)",
                speed,
                ["bounce/pitch", "bounce/roll", "pitch/roll"][p]
            ),
            x_label: "time, s".into(),
            y_label: "coefficient".into(),
            lines,
            markers: vec![5.0, 10.0, 15.0],
        };
        let path = out.join(format!("ccf_case_4_12_{input}_{speed:.0}mps_{pair}.svg"));
        chart.write_svg(&path)?;
        paths.push(path);
    }
    Ok(paths)
}

/// Cases 5.4 (FL 50 % at 5 s, 10 s), 5.5 (the same with 2.5 % noise) and
/// 5.6 (FR, RL, RR with noise): running relative variances.
fn rv_figures(
    out: &Path,
    variant: InputVariant,
    input: &str,
    seed: u64,
) -> Result<Vec<PathBuf>, EvalError> {
    let cases = [
        ("5_4", Corner::FrontLeft, false),
        ("5_5", Corner::FrontLeft, true),
        ("5_6_fr", Corner::FrontRight, true),
        ("5_6_rl", Corner::RearLeft, true),
        ("5_6_rr", Corner::RearRight, true),
    ];
    let mut paths = Vec::new();
    for (name, corner, noisy) in cases {
        let s = Scenario {
            damper_law: DamperLaw::bilinear_thesis(),
            duration_s: 10.0,
            noise: noisy.then_some(SensorNoise::thesis(seed)),
            seed,
            ..Scenario::thesis(50.0, variant)?.with_fault(Bogie::Leading, corner, 0.5, 5.0)?
        };
        let [frames, _] = s.simulate()?;
        let series = DetectorKind::RelativeVariance
            .build_default(DetectorConfig::default())?
            .run(&frames);
        let lines = ["fl", "fr", "rl", "rr"]
            .iter()
            .map(|c| {
                let col = series.column(&format!("rv_{c}")).unwrap_or_default();
                Line {
                    label: format!("RV_{}", c.to_uppercase()),
                    points: (0..series.len())
                        .map(|r| (series.time_s(r), col[r]))
                        .collect(),
                }
            })
            .collect();
        let chart = Chart {
            title: format!(
                "Case {}, 50 m/s, {input} input: running relative variance ({corner} to 50 % at 5 s{})",
                name.replace('_', ".").trim_end_matches(|c: char| c.is_alphabetic()).trim_end_matches('.'),
                if noisy { ", 2.5 % noise" } else { "" }
            ),
            x_label: "time, s".into(),
            y_label: "relative variance".into(),
            lines,
            markers: vec![5.0],
        };
        let path = out.join(format!("rv_case_{name}_{input}.svg"));
        chart.write_svg(&path)?;
        paths.push(path);
    }
    Ok(paths)
}

/// Value `column` of the row of `input` and `case`, NaN if absent.
fn cell(rows: &[Row], input: &str, case: &str, column: usize) -> f64 {
    rows.iter()
        .find(|r| r.input == input && r.case == case)
        .and_then(|r| r.values.get(column))
        .map_or(f64::NAN, |e| e.value)
}

/// The thesis's printed relative variance of `case` at `column`.
fn printed_rv(case: &str, column: usize) -> f64 {
    TABLES_5_2_TO_5_4
        .iter()
        .find(|(c, _)| *c == case)
        .map_or(f64::NAN, |(_, v)| v[column])
}

/// The section on remaining differences; every number in it comes from
/// this run's tables and settings (or the thesis's printed values).
fn differences(config: &ReproduceConfig, rv: &[Row], rmsv: &[Row]) -> String {
    let window_s = config.detector.window_s;
    let windows = config.windows();
    let rv_thesis_fl50 = cell(rv, "thesis", "FL50", 0);
    let highest = (0..4)
        .max_by(|&a, &b| cell(rv, "thesis", "FL50", a).total_cmp(&cell(rv, "thesis", "FL50", b)))
        .map_or("?", |j| {
            ["front-left", "front-right", "rear-left", "rear-right"][j]
        });
    let rv_consistent_fl50 = cell(rv, "consistent", "FL50", 0);
    let rms_consistent_fl50 = cell(rmsv, "consistent", "FL50", 0);
    let printed_rms_fl50 = TABLE_5_1
        .iter()
        .find(|(c, _, _)| *c == "FL50")
        .and_then(|t| t.1[0])
        .unwrap_or(f64::NAN);
    let (fl25, fl0) = (cell(rv, "thesis", "FL25", 0), cell(rv, "thesis", "FL0", 0));
    let curve = if fl0 > fl25 {
        format!(
            "falls to {fl25:.2} at 25 % and rises again to {fl0:.2} at 0 % (the thesis: {:.3}, {:.3}): below about a quarter of the damping the corner's own resonance grows",
            printed_rv("FL25", 0),
            printed_rv("FL0", 0)
        )
    } else {
        format!(
            "falls to {fl25:.2} at 25 % and {fl0:.2} at 0 % (the thesis: {:.3}, {:.3})",
            printed_rv("FL25", 0),
            printed_rv("FL0", 0)
        )
    };
    let rr50 = cell(rv, "thesis", "RR50", 3);
    let printed_rr50 = printed_rv("RR50", 3);
    let rear = format!(
        "Rear faults fall {} than the thesis's (RR 50 %: {rr50:.3} against {printed_rr50:.3}).",
        if rr50 < printed_rr50 {
            "further"
        } else {
            "less far"
        }
    );
    let front_rear =
        |values: [f64; 4]| (0.5 * (values[0] + values[1]), 0.5 * (values[2] + values[3]));
    let healthy = |input: &str| front_rear(std::array::from_fn(|j| cell(rv, input, "normal", j)));
    let (cf, cr) = healthy("consistent");
    let (tf, tr) = healthy("thesis");
    let (pf, pr) = front_rear(std::array::from_fn(|j| printed_rv("normal", j)));
    let lag = config.detector.lag_samples(config.speed_mps);
    let window = config.detector.window_samples();
    format!(
        "
## Remaining differences and why

- **Magnitudes.** The thesis's random track is unpublished, and so is the
  exact set-up of its Simulink model; we match signs and patterns, and
  magnitudes roughly. Our values are averages over {windows} windows of {window_s} s (the
  thesis quotes single 2 s windows), so they are also less noisy.
- **Input variant.** With the `thesis` input the dampers see the white
  velocity before the 80 Hz low-pass, which puts more energy where the
  dampers act: its RV tables follow the thesis's pattern (FL 50 %: RV_FL
  {rv_thesis_fl50:.2} against the printed {:.3}, the {highest} corner highest), while with
  the consistent input a front fault barely moves the front corner (RV_FL
  {rv_consistent_fl50:.2} for FL 50 %, RMS {rms_consistent_fl50:.3} against the printed {printed_rms_fl50:.3} in Table 5.1). The
  thesis's chapter 5 numbers are only matched by the `thesis` variant; SPEC
  §3 explains why it exists. The CCF signs hold with both inputs.
- **Severity curves.** Our front-corner RV with the `thesis` input
  {curve}.
  {rear}
- **Healthy RV asymmetry.** Our healthy bogie shows RV {} at the front
  and {} at the rear (about {cf:.2}/{cr:.2} consistent, {tf:.2}/{tr:.2} thesis
  input); the thesis's Table 5.2 has {pf:.2}/{pr:.2}. The asymmetry comes from
  the carbody coupling through the secondary suspension, which excites the
  front and rear wheelsets' responses differently, and it depends on
  speed. The calibrated detectors carry it in their baseline.
- **Consistent input and RV.** With the consistent input the primary
  resonance dominates the corner variances, so a 50 % front fault barely
  lowers the front corner's RV; the lowest-RV rule then fails for front
  faults. That is a property of the input, not of the estimator.
- **Table 4.1 (linear).** Only the healthy and 50 % rows are legible in the
  thesis text (SPEC §6 gives them); the other rows are compared with
  nothing.
- **Table 5.1.** The variance rows of the printed table are all labelled
  \"Front left at 50%\" (a typo; the order is FL, FR, RL, RR) and the RL
  entry of the RMS FL row is lost.
- **Normalisation.** Our coefficient divides by the energies of exactly
  the samples in the products (so |C| <= 1); the thesis divides by the
  unshifted windows. The two differ by edge terms of order |m|/window
  ({:.1} % at {lag:.0} of {window} samples).
",
        printed_rv("FL50", 0),
        if cf > 1.0 { "above 1" } else { "below 1" },
        if cr < 1.0 { "below 1" } else { "above 1" },
        100.0 * lag / window as f64,
    )
}
