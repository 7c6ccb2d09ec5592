//! README's results table is the committed report's: the default's row of
//! `docs/compare/summary.csv`, written out here as README shows it. A
//! change to the report that README does not follow fails, and prints the
//! table README should hold. README's Rust code is the example CI runs,
//! and every relative link of README and the docs leads to a file.

use std::collections::HashMap;
use std::path::Path;

const DEFAULT: &str = "ccf_coefficient/glr";

fn share(n: f64, of: f64) -> String {
    format!("{:.1} % ({n} of {of})", 100.0 * n / of)
}

/// The table from the report's row, as README prints it.
fn table(row: &HashMap<&str, f64>) -> String {
    let f = |k: &str| row.get(k).copied().unwrap_or_else(|| panic!("column {k}"));
    let rows = [
        (
            "end to end, remaining ≤ 0.5 (detected, right damper of eight, remaining within 0.15)",
            share(f("severe_end_to_end"), f("severe")),
        ),
        (
            "detected within 60 s, remaining in 0.5-0.8",
            share(f("moderate_within_60_s"), f("moderate")),
        ),
        (
            "detected, all faults (median delay)",
            format!(
                "{} ({:.1} s)",
                share(f("detected"), f("faulty")),
                f("median_delay_s")
            ),
        ),
        (
            "of those, the right damper of eight",
            share(f("right_damper"), f("detected")),
        ),
        (
            "of those, the true remaining damping inside the 95 % interval (median width)",
            format!(
                "{} ({:.2})",
                share(f("interval_covers"), f("right_damper")),
                f("median_interval_width")
            ),
        ),
        (
            "median severity error (estimated less true remaining, absolute)",
            format!("{:.3}", f("median_severity_error")),
        ),
        (
            "faulty recordings with an alarm on the healthy bogie",
            share(f("other_bogie_alarmed"), f("faulty")),
        ),
        (
            "false alarms per bogie-hour",
            format!(
                "{:.3} ({} in {:.1} h, half of it {} fresh recordings of 2 min)",
                f("false_alarms_per_hour"),
                f("fresh_alarms") + f("long_alarms"),
                f("fresh_bogie_hours") + f("long_bogie_hours"),
                f("fresh_recordings")
            ),
        ),
    ];
    let mut lines = vec![
        "| figure | value |".to_string(),
        "| --- | --- |".to_string(),
    ];
    lines.extend(
        rows.iter()
            .map(|(figure, value)| format!("| {figure} | {value} |")),
    );
    lines.join("\n")
}

#[test]
fn the_readme_results_table_is_the_committed_report() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let csv = std::fs::read_to_string(root.join("docs/compare/summary.csv")).expect("the report");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let row = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|cells| cells[0] == DEFAULT)
        .expect("the default's row");
    let row: HashMap<&str, f64> = header
        .iter()
        .zip(&row)
        .skip(1)
        .map(|(k, v)| (*k, v.parse().unwrap_or_else(|_| panic!("{k}: {v}"))))
        .collect();
    let want = table(&row);
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README");
    assert!(
        readme.contains(&want),
        "README's results table is not the report's; it should read:\n\n{want}\n"
    );
}

#[test]
fn the_readme_code_is_the_example_ci_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let example = std::fs::read_to_string(root.join("examples/calibrate_and_monitor.rs"))
        .expect("the example");
    // the example less its first line, the doc comment naming the command
    let code: String = example.lines().skip(1).map(|l| format!("{l}\n")).collect();
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README");
    let block = format!("```rust,no_run\n{code}```");
    assert!(
        readme.contains(&block),
        "README's Rust block is not examples/calibrate_and_monitor.rs:\n{code}"
    );
}

#[test]
fn every_relative_link_in_the_docs_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut pages = vec![
        root.join("README.md"),
        root.join("BENCHMARKS.md"),
        root.join("CHANGELOG.md"),
    ];
    for entry in std::fs::read_dir(root.join("docs")).expect("docs/") {
        let path = entry.expect("an entry").path();
        if path.extension().is_some_and(|e| e == "md") {
            pages.push(path);
        }
    }
    let mut broken = Vec::new();
    for page in &pages {
        let text = std::fs::read_to_string(page).expect("a page");
        let dir = page.parent().expect("a directory");
        for (at, _) in text.match_indices("](") {
            let rest = &text[at + 2..];
            let Some(end) = rest.find(')') else { continue };
            let target = rest[..end].split('#').next().unwrap_or("");
            if target.is_empty() || target.contains("://") || target.contains(' ') {
                continue;
            }
            if !dir.join(target).exists() {
                broken.push(format!("{}: {target}", page.display()));
            }
        }
    }
    assert!(
        broken.is_empty(),
        "links to nothing:\n{}",
        broken.join("\n")
    );
}
