//! Sweeps through the real binary: names that Markdown would read as
//! syntax keep report.md's tables whole (issue 16, item 16), a response
//! that larger-is-better cannot take is refused naming its run (issue 14,
//! item 5), and a solver counter is refused as a response (issue 13, item 8).

mod common;
use common::temp_dir;
use std::path::Path;
use std::process::Output;

/// The cells of a Markdown table row: `|` separators that are not escaped
/// by a backslash, minus the outer two.
fn cells(row: &str) -> usize {
    let mut bars = 0usize;
    let mut chars = row.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' => {
                chars.next();
            }
            '|' => bars += 1,
            _ => {}
        }
    }
    bars.saturating_sub(1)
}

/// Every table of a Markdown text: its consecutive lines that start with `|`.
fn tables(text: &str) -> Vec<Vec<&str>> {
    let mut out: Vec<Vec<&str>> = Vec::new();
    let mut current = Vec::new();
    for line in text.lines() {
        if line.starts_with('|') {
            current.push(line);
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// Writes `text` to `study` and runs `pneuma sweep -q --no-plots` on it
/// into `out`, with `args` after.
fn write_and_sweep(study: &Path, text: &str, out: &Path, args: &[&str]) -> Output {
    std::fs::write(study, text).unwrap();
    common::sweep(study, out, args).output().unwrap()
}

/// A first sweep, on two threads.
const FRESH: &[&str] = &["--threads", "2"];
/// A resume of the sweep in the same folder.
const RESUME: &[&str] = &["--resume"];

/// Asserts that `out` exited with `code` and returns its stderr.
fn exited(out: &Output, code: i32) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{stderr}");
    stderr
}

/// Four factor names, each with a character Markdown reads as syntax.
const NAMES: [&str; 4] = ["A|B", "x*y*", "_u_", "`t`"];

#[test]
fn factor_names_with_markdown_syntax_keep_every_table_row_whole() {
    let dir = temp_dir("md-names");
    let parameters = [
        "load_mass",
        "cylinder_a.gain",
        "cylinder_a.stroke",
        "cylinder_b.stroke",
    ];
    let levels = [
        "[2.0, 3.0, 4.0]",
        "[8.0, 10.0, 12.0]",
        "[0.1, 0.2, 0.3]",
        "[0.1, 0.2, 0.3]",
    ];
    let mut text = String::from("[study]\nname = \"md|*_`\"\ndesign = \"L9\"\n");
    for ((name, p), l) in NAMES.iter().zip(parameters).zip(levels) {
        // TOML literal strings: the names as they are.
        text.push_str(&format!(
            "[[factor]]\nname = '{name}'\nparameters = \"{p}\"\nlevels = {l}\n"
        ));
    }
    text.push_str("[response]\nmetric = \"settling_time\"\n");
    let out = write_and_sweep(&dir.join("names.toml"), &text, &dir.join("out"), FRESH);
    exited(&out, 0);
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    let tables = tables(&report);
    assert!(tables.len() >= 4, "{report}");
    for t in &tables {
        let width = cells(t[0]);
        assert!(t[1].starts_with("|---"), "no separator under {}", t[0]);
        for row in t {
            assert_eq!(
                cells(row),
                width,
                "row {row:?} of the table headed {:?}",
                t[0]
            );
        }
    }
    // Table IV: run, the four factors, response, S/N, status.
    let runs = tables.iter().find(|t| t[0].starts_with("| Run |")).unwrap();
    assert_eq!(cells(runs[0]), 1 + 4 + 3);
    assert_eq!(runs.len(), 2 + 9);
    assert!(runs[0].contains(r"A\|B") && runs[0].contains(r"x\*y\*") && runs[0].contains(r"\`t\`"));
    assert!(runs[0].contains(r"| \_u\_ |"), "{}", runs[0]);
    // The response table names each factor in a column of its own.
    let levels = tables
        .iter()
        .find(|t| t[0].starts_with("| Level |"))
        .unwrap();
    assert_eq!(cells(levels[0]), 1 + 4);
    // The title keeps the name in a code span that a backtick cannot end.
    assert!(
        report.starts_with("# Study `` md|*_` ``\n"),
        "{}",
        &report[..40]
    );
}

/// Cylinder B cannot break away on this design, and with cylinder A at
/// 0.7 MPa gauge the axis stops beyond the setpoint: run 2's steady-state
/// error is negative (as run 331 of studies/grid-729.toml).
const OVERSHOOTING: &str = r#"
[study]
name = "negative"
design = "full-factorial"
[base]
cylinder_b.supply_pressure = 151325.0
cylinder_a.area_cap = 49e-5
cylinder_a.area_rod = 30e-5
cylinder_a.stroke = 0.2
cylinder_b.area_cap = 25e-5
cylinder_b.area_rod = 18e-5
cylinder_b.stroke = 0.1
[[factor]]
name = "PsA"
parameters = "cylinder_a.supply_pressure"
levels = [701325.0, 801325.0]
[response]
metric = "steady_state_error"
"#;

#[test]
fn larger_is_better_refuses_a_negative_response_naming_its_run() {
    let dir = temp_dir("lib-negative");
    let study = dir.join("negative.toml");
    let out_dir = dir.join("out");
    let with_sn = |sn: &str| format!("{OVERSHOOTING}sn = \"{sn}\"\n");
    let out = write_and_sweep(&study, &with_sn("larger-is-better"), &out_dir, FRESH);
    let stderr = exited(&out, 2);
    assert!(
        stderr.contains("run 2:") && stderr.contains("is negative"),
        "{stderr}"
    );
    assert!(stderr.contains("steady_state_error"), "{stderr}");
    assert!(!out_dir.join("analysis.json").exists());
    // The runs are kept: changing only the S/N re-analyses them on resume.
    let runs = std::fs::read_to_string(out_dir.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 3);
    let out = write_and_sweep(
        &study,
        &with_sn("nominal-is-best-variance"),
        &out_dir,
        RESUME,
    );
    // nominal-is-best-variance needs replicates: refused before any run.
    exited(&out, 2);
    let out = write_and_sweep(&study, &with_sn("smaller-is-better"), &out_dir, RESUME);
    exited(&out, 0);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("analysis.json")).unwrap())
            .unwrap();
    let y2 = json["run_responses"][1].as_f64().unwrap();
    assert!(
        y2 < 0.0,
        "run 2's steady-state error {y2} was meant to be negative"
    );
}

#[test]
fn a_solver_counter_is_refused_as_a_response_with_the_metrics_listed() {
    let dir = temp_dir("steps");
    let text = OVERSHOOTING.replace("\"steady_state_error\"", "\"steps\"");
    let out = write_and_sweep(&dir.join("steps.toml"), &text, &dir.join("out"), FRESH);
    let stderr = exited(&out, 2);
    assert!(stderr.contains("response.metric"), "{stderr}");
    assert!(stderr.contains("solver counter"), "{stderr}");
    assert!(stderr.contains("settling_time"), "{stderr}");
    assert!(!dir.join("out/runs.csv").exists());
}

/// A run stopped by its wall-clock budget makes the results depend on the
/// machine's speed: the report says so for every study, not only for one
/// that carries the paper's published responses.
#[test]
fn the_wall_clock_warning_is_in_a_report_without_a_reference() {
    let dir = temp_dir("wall-clock-no-reference");
    let l9 = std::fs::read_to_string(common::root().join("studies/l9.toml")).unwrap();
    let (without_reference, _) = l9.split_once("# The paper's Table IV").unwrap();
    assert!(!without_reference.contains("[reference]"));
    let text = without_reference.replace(
        "parameters = \"cylinder_b.stroke\"\nlevels = [0.1, 0.2, 0.3]",
        // Level 3 of P4 also gives a wall-clock budget of 1 ns.
        "parameters = [\"cylinder_b.stroke\", \"simulation.max_wall_time\"]\nlevels = [[0.1, 0.0], [0.2, 0.0], [0.3, 1e-9]]",
    );
    assert!(text.contains("max_wall_time"));
    let text = text.replace("check_full = true", "check_full = false");
    let out = write_and_sweep(&dir.join("wall.toml"), &text, &dir.join("out"), FRESH);
    exited(&out, 0);
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    // P4 is at level 3 in runs 3, 4 and 8 of the L9.
    assert!(
        report.contains("excluded and never censored: 3, 4, 8.")
            && report.contains("depend on the machine's speed"),
        "{report}"
    );
    assert!(!report.contains("Why our Table IV differs"));
}

/// Nothing settles within 0.05 s, so every response is censored at t_end
/// and each run's two replicates are equal: nominal-is-best has no value.
/// The sweep names the run and the censoring, not only "zero variance".
const ALL_CENSORED: &str = r#"
[study]
name = "censored"
design = "full-factorial"
t_end = 0.05
missing = "censor"
[[factor]]
name = "load"
parameters = "load_mass"
levels = [2.0, 3.0]
[[noise]]
name = "supply"
parameters = "cylinder_a.supply_pressure"
levels = [641325.0, 761325.0]
[response]
metric = "settling_time"
sn = "nominal-is-best"
"#;

#[test]
fn an_sn_without_value_names_the_run_and_its_censoring() {
    let dir = temp_dir("sn-censored");
    let study = dir.join("censored.toml");
    let out_dir = dir.join("out");
    let out = write_and_sweep(&study, ALL_CENSORED, &out_dir, FRESH);
    let stderr = exited(&out, 2);
    assert!(
        stderr.contains("run 1:") && stderr.contains("zero variance"),
        "{stderr}"
    );
    assert!(stderr.contains("censored at t_end = 0.05 s"), "{stderr}");
    // The runs are kept, and a resume with another S/N analyses them.
    let text = ALL_CENSORED.replace("nominal-is-best", "smaller-is-better");
    let out = write_and_sweep(&study, &text, &out_dir, RESUME);
    exited(&out, 0);
    assert!(out_dir.join("analysis.json").exists());
}
