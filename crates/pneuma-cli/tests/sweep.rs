//! `pneuma sweep` and `pneuma analyze` through the real binary:
//! outputs, determinism across thread counts, kill-and-resume, failed runs,
//! and the paper's Tables V and VI from its Table IV.

mod common;
use common::*;
use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

fn sweep(study: &Path, out: &Path, threads: &str) {
    run_ok(
        bin()
            .args(["sweep", "-q", "--no-plots", "--out"])
            .arg(out)
            .arg(study)
            .env("RAYON_NUM_THREADS", threads),
    );
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn l9_sweep_writes_every_output_and_explains_the_differences() {
    let out = temp_dir("l9");
    run_ok(
        bin()
            .args(["sweep", "-q", "--out"])
            .arg(&out)
            .arg(root().join("studies/l9.toml")),
    );
    for f in [
        "runs.csv",
        "analysis.json",
        "report.md",
        "main_effects.svg",
        "responses.svg",
        "study.toml",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let runs = String::from_utf8(read(&out.join("runs.csv"))).unwrap();
    let header: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    for col in [
        "run",
        "level:P1",
        "cylinder_a.area_cap",
        "cylinder_b.stroke",
        "settling_time",
        "moved_b",
        "sn",
        "status",
    ] {
        assert!(header.contains(&col), "runs.csv lacks {col}");
    }
    assert_eq!(runs.lines().count(), 10);
    let report = String::from_utf8(read(&out.join("report.md"))).unwrap();
    assert!(report.contains("paper Table IV"));
    assert!(report.contains("Why our Table IV differs"));
    assert!(report.contains("moved_b = false"));
    let a: serde_json::Value = serde_json::from_slice(&read(&out.join("analysis.json"))).unwrap();
    assert!(a["analysis"]["response_table_sn"].is_object());
    assert!(a["confirmation"]["simulated_response"].is_number());
    // Runs 1-3 do not settle (cylinder A cannot break away on the smallest
    // bore, README): exactly they are censored, each with its reason.
    let treated = a["treated_runs"].as_array().unwrap();
    let censored: Vec<u64> = treated.iter().map(|t| t["run"].as_u64().unwrap()).collect();
    assert_eq!(censored, [1, 2, 3], "{treated:?}");
    assert!(treated.iter().all(
        |t| t["treatment"] == "censored-at-t-end" && !t["reason"].as_str().unwrap().is_empty()
    ));
}

#[test]
fn outputs_are_byte_identical_for_1_2_and_4_threads() {
    let study = root().join("studies/robust.toml");
    let base = temp_dir("det-1");
    sweep(&study, &base, "1");
    for threads in ["2", "4"] {
        let other = temp_dir(&format!("det-{threads}"));
        sweep(&study, &other, threads);
        for f in ["runs.csv", "analysis.json", "report.md"] {
            assert!(
                read(&base.join(f)) == read(&other.join(f)),
                "{f} differs with {threads} threads"
            );
        }
    }
}

/// A study slow enough to be killed part-way: the 81-run grid at a tight
/// tolerance on one thread.
fn slow_study(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("studies/full-factorial.toml"))
        .unwrap()
        .replace("rtol = 1e-6", "rtol = 1e-9")
        .replace("check_full = true", "check_full = false");
    let p = dir.join("slow.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn killed_sweep_resumes_to_identical_files() {
    // One run at a time (no lanes), so that a kill lands between any two runs.
    let dir = temp_dir("resume");
    kill_and_resume(&dir, &slow_study(&dir), &["--no-lanes"]);
}

/// The default path with lanes: coupled runs (the physical profile) go to
/// the SIMD lanes in batches of 16 where the CPU has AVX2, so the kill
/// lands between batches; the 729-run grid has 46 of them.
#[test]
fn killed_lanes_sweep_resumes_to_identical_files() {
    let dir = temp_dir("resume-lanes");
    let text = std::fs::read_to_string(root().join("studies/grid-729.toml"))
        .unwrap()
        .replace("rtol = 1e-6", "rtol = 1e-8")
        .replace("profile = \"paper\"", "profile = \"physical\"");
    assert!(text.contains("profile = \"physical\""));
    let study = dir.join("slow-grid.toml");
    std::fs::write(&study, text).unwrap();
    kill_and_resume(&dir, &study, &[]);
}

/// Sweeps `study` in full, then kills a second sweep (with `flags`)
/// part-way, tears its last line and resumes it on two threads: the files
/// must equal the full sweep's; a changed study must then be refused.
fn kill_and_resume(dir: &Path, study: &Path, flags: &[&str]) {
    let study = study.to_path_buf();
    let full = dir.join("full");
    sweep(&study, &full, "1");
    let total_lines = String::from_utf8(read(&full.join("runs.csv")))
        .unwrap()
        .lines()
        .count();
    let out = dir.join("killed");
    // Kill as soon as runs.csv holds a first run (polled every ms): the
    // sweep is then part-way whatever the machine's speed; where it still
    // finished first, try again.
    let lines_of = |out: &Path| {
        std::fs::read_to_string(out.join("runs.csv"))
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    let mut interrupted = false;
    for _attempt in 0..6 {
        let _ = std::fs::remove_dir_all(&out);
        let mut child = bin()
            // Without axis reuse, so that the sweep lasts long enough to be
            // killed part-way (its files are the same bytes either way).
            .args(["sweep", "-q", "--no-plots", "--no-reuse"])
            .args(flags)
            .arg("--out")
            .arg(&out)
            .arg(&study)
            .env("RAYON_NUM_THREADS", "1")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        while child.try_wait().unwrap().is_none() && lines_of(&out) < 2 {
            std::thread::sleep(Duration::from_millis(1));
        }
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        let lines = lines_of(&out);
        if lines > 1 && lines < total_lines {
            interrupted = true;
            break;
        }
    }
    assert!(interrupted, "never managed to kill the sweep part-way");
    // A torn last line, as a hard kill mid-write would leave.
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(out.join("runs.csv"))
        .unwrap();
    std::io::Write::write_all(&mut f, b"42,1,2,3").unwrap();
    drop(f);
    let resumed = run_ok(
        bin()
            .args(["sweep", "-q", "--no-plots", "--resume", "--out"])
            .arg(&out)
            .arg(&study)
            .env("RAYON_NUM_THREADS", "2"),
    );
    let msg = String::from_utf8_lossy(&resumed.stderr);
    assert!(!msg.contains("(0 resumed)"), "nothing was resumed: {msg}");
    for f in ["runs.csv", "analysis.json", "report.md"] {
        assert!(
            read(&full.join(f)) == read(&out.join(f)),
            "{f} differs after resume"
        );
    }
    // A changed study is refused, naming what changed.
    let changed = dir.join("changed.toml");
    std::fs::write(
        &changed,
        std::fs::read_to_string(&study)
            .unwrap()
            .replace("t_end = 5.0", "t_end = 4.0"),
    )
    .unwrap();
    let out2 = bin()
        .args(["sweep", "-q", "--no-plots", "--resume", "--out"])
        .arg(&out)
        .arg(&changed)
        .output()
        .unwrap();
    assert!(!out2.status.success());
    assert!(String::from_utf8_lossy(&out2.stderr).contains("study.t_end"));
}

#[test]
fn failed_runs_are_recorded_with_reasons_and_the_rest_complete() {
    let dir = temp_dir("poison");
    let text = std::fs::read_to_string(root().join("studies/l9.toml")).unwrap().replace(
        "[[factor]]\nname = \"P4\"\nparameters = \"cylinder_b.stroke\"\nlevels = [0.1, 0.2, 0.3]",
        // Level 2 of P4 also gives the solver a budget of 20 steps, level 3 a
        // wall-clock budget of 1 ns: both must fail, with their reasons.
        "[[factor]]\nname = \"P4\"\nparameters = [\"cylinder_b.stroke\", \"simulation.max_steps\", \"simulation.max_wall_time\"]\nlevels = [[0.1, 200000, 0.0], [0.2, 20, 0.0], [0.3, 200000, 1e-9]]",
    );
    assert!(text.contains("max_wall_time"));
    let study = dir.join("poison.toml");
    std::fs::write(&study, text).unwrap();
    let out = dir.join("out");
    sweep(&study, &out, "2");
    let runs = String::from_utf8(read(&out.join("runs.csv"))).unwrap();
    let mut rdr = csv::Reader::from_reader(runs.as_bytes());
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 9);
    for r in &rows {
        let level: usize = r[col("level:P4")].parse().unwrap();
        match level {
            2 => {
                assert_eq!(&r[col("status")], "failed");
                assert!(
                    r[col("reason")].contains("trial steps"),
                    "{}",
                    &r[col("reason")]
                );
            }
            3 => {
                assert_eq!(&r[col("status")], "failed");
                assert!(
                    r[col("reason")].contains("wall-clock"),
                    "{}",
                    &r[col("reason")]
                );
            }
            _ => assert_ne!(&r[col("status")], "failed"),
        }
    }
    let a: serde_json::Value = serde_json::from_slice(&read(&out.join("analysis.json"))).unwrap();
    let failed: Vec<&serde_json::Value> = a["treated_runs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t["status"] == "failed")
        .collect();
    assert_eq!(failed.len(), 6);
    // A step-budget failure is the design's (censored like a run that did
    // not settle); a wall-clock one is the machine's: excluded (issue 16).
    for t in &failed {
        let wall = t["reason"].as_str().unwrap().starts_with("wall-clock");
        let want = if wall {
            "excluded"
        } else {
            "censored-at-t-end"
        };
        assert_eq!(t["treatment"], want, "{t}");
    }
    assert_eq!(
        failed
            .iter()
            .filter(|t| t["treatment"] == "excluded")
            .count(),
        3
    );
    assert_eq!(a["missing_policy"], "censor");
    let report = String::from_utf8(read(&out.join("report.md"))).unwrap();
    assert!(
        report.contains("wall-clock budget") && report.contains("depend on the machine's speed"),
        "{report}"
    );
}

/// `pneuma analyze` on the paper's Table IV against the independent golden
/// vectors (statsmodels), 1e-6 relative.
#[test]
fn analyze_reproduces_the_paper_tables_from_table_iv() {
    let golden: serde_json::Value =
        serde_json::from_slice(&read(&root().join("tests/data/golden/paper_l9.json"))).unwrap();
    let dir = temp_dir("analyze");
    let y = dir.join("y.csv");
    let ys: Vec<String> = golden["inputs"]["y"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    std::fs::write(&y, format!("settling_time\n{}\n", ys.join("\n"))).unwrap();
    let out = run_ok(
        bin()
            .args(["analyze", "--design", "L9", "--json", "--responses"])
            .arg(&y),
    );
    let a: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let close = |ours: &serde_json::Value, theirs: &serde_json::Value, what: &str| {
        let (o, t) = (ours.as_f64().unwrap(), theirs.as_f64().unwrap());
        assert!(
            (o - t).abs() <= 1e-6 * t.abs().max(1e-3),
            "{what}: {o} vs {t}"
        );
    };
    for (i, s) in a["sn"].as_array().unwrap().iter().enumerate() {
        close(s, &golden["sn_smaller_is_better_per_trial"][i], "S/N");
    }
    let factors = a["response_table_sn"]["factors"].as_array().unwrap();
    for (j, f) in factors.iter().enumerate() {
        let name = format!("P{}", j + 1);
        for l in 0..3 {
            close(
                &f["level_means"][l],
                &golden["response_table_sn"]["level_means"][&name][l],
                "Table V",
            );
            // The paper's printed values, to half a unit of their last decimal.
            let printed = &golden["inputs"]["paper_table_V"][&name][l];
            let decimals = printed.to_string().split('.').nth(1).map_or(0, str::len) as i32;
            let ours = f["level_means"][l].as_f64().unwrap();
            assert!(
                (ours - printed.as_f64().unwrap()).abs() <= 0.5 * 10f64.powi(-decimals) + 1e-12,
                "paper's Table V {name}: {ours} vs {printed}"
            );
        }
        assert_eq!(f["rank"], golden["response_table_sn"]["rank"][&name]);
    }
    for row in a["regression_on_means"]["sequential"].as_array().unwrap() {
        let src = row["source"].as_str().unwrap();
        let g = &golden["regression_numeric_on_y"]["anova_typ1"][src];
        close(&row["ss"], &g["SS"], "Table VI SS");
        // A row without an F test (the residual) must be one in the golden
        // table too, and the other way round.
        if g["F"].is_null() {
            assert!(
                row["f"].is_null(),
                "{src}: F {} where the golden has none",
                row["f"]
            );
        } else {
            close(&row["f"], &g["F"], "Table VI F");
            close(&row["p"], &g["P"], "Table VI P");
        }
    }
    let pooled = &a["categorical_on_means"]["pooled"];
    assert_eq!(pooled["pooled_factors"][0], "P4");
    for row in pooled["rows"].as_array().unwrap() {
        let src = row["source"].as_str().unwrap();
        let g = &golden["anova_categorical_on_y"]["pooled_smallest"]["table"][src];
        close(&row["ss"], &g["SS"], "pooled SS");
        if g["F"].is_null() {
            assert!(
                row["f"].is_null(),
                "{src}: F {} where the golden has none",
                row["f"]
            );
        } else {
            close(&row["f"], &g["F"], "pooled F");
        }
    }
    close(
        &a["predicted_sn"],
        &golden["prediction"]["predicted_sn_at_opt"],
        "prediction",
    );
    close(
        &a["predicted_mean"],
        &golden["prediction"]["predicted_mean_at_opt"],
        "prediction of the mean",
    );
    assert_eq!(a["optimum_levels"], serde_json::json!([3, 3, 1, 2]));
}

/// `pneuma analyze` with two replicates per run, every S/N type, against
/// the golden file's invented replicated L9 (statsmodels/numpy).
#[test]
fn analyze_replicates_every_sn_type_against_golden() {
    let golden: serde_json::Value =
        serde_json::from_slice(&read(&root().join("tests/data/golden/paper_l9.json"))).unwrap();
    let r = &golden["replicated_invented_l9"];
    let dir = temp_dir("analyze-reps");
    let y = dir.join("reps.csv");
    let rows: Vec<String> = (0..9)
        .map(|i| format!("{},{}", r["rep1"][i], r["rep2"][i]))
        .collect();
    std::fs::write(&y, rows.join("\n") + "\n").unwrap();
    for (sn, key) in [
        ("smaller-is-better", "sn_smaller_is_better"),
        ("larger-is-better", "sn_larger_is_better"),
        ("nominal-is-best", "sn_nominal_is_best_II"),
        ("nominal-is-best-variance", "sn_nominal_is_best_I"),
        ("nominal-is-best-adjusted", "sn_nominal_is_best_II_adjusted"),
    ] {
        let out = run_ok(
            bin()
                .args([
                    "analyze",
                    "--design",
                    "L9",
                    "--json",
                    "--sn",
                    sn,
                    "--responses",
                ])
                .arg(&y),
        );
        let a: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let g = &r["response_tables"][key];
        let close = |o: f64, t: f64, what: &str| {
            assert!(
                (o - t).abs() <= 1e-6 * t.abs().max(1e-3),
                "{sn} {what}: {o} vs {t}"
            )
        };
        for i in 0..9 {
            close(
                a["sn"][i].as_f64().unwrap(),
                g["per_trial"][i].as_f64().unwrap(),
                "S/N",
            );
            close(
                a["means"][i].as_f64().unwrap(),
                r["per_trial"][i]["mean"].as_f64().unwrap(),
                "mean",
            );
        }
        for f in a["response_table_sn"]["factors"].as_array().unwrap() {
            let name = f["factor"].as_str().unwrap();
            for l in 0..3 {
                close(
                    f["level_means"][l].as_f64().unwrap(),
                    g["level_means"][name][l].as_f64().unwrap(),
                    "level mean",
                );
            }
            assert_eq!(
                f["best_level"], g["best_level"][name],
                "{sn} best level of {name}"
            );
            assert_eq!(f["rank"], g["rank"][name], "{sn} rank of {name}");
        }
        close(
            a["predicted_sn"].as_f64().unwrap(),
            g["predicted_at_best"].as_f64().unwrap(),
            "prediction",
        );
    }
}

/// A seeded Latin hypercube and a user's CSV design run end to end; the
/// hypercube is the same for the same seed, and a summed air response is
/// compared on its own scale (no spurious ties).
#[test]
fn lhs_and_csv_designs_sweep_end_to_end() {
    let dir = temp_dir("lhs-csv");
    let lhs = dir.join("lhs.toml");
    std::fs::write(
        &lhs,
        "[study]\nname = \"lhs\"\ndesign = \"lhs\"\nsamples = 6\nseed = 7\n\n[[factor]]\nname = \"bore\"\n\
         parameters = [\"cylinder_a.area_cap\", \"cylinder_a.area_rod\"]\nmin = [40e-5, 25e-5]\nmax = [64e-5, 45e-5]\n",
    )
    .unwrap();
    let (a, b) = (dir.join("lhs-a"), dir.join("lhs-b"));
    sweep(&lhs, &a, "2");
    sweep(&lhs, &b, "1");
    let runs = read(&a.join("runs.csv"));
    assert_eq!(runs, read(&b.join("runs.csv")), "same seed, same sample");
    let text = String::from_utf8(runs).unwrap();
    assert_eq!(text.lines().count(), 7);
    // Every sampled cap area lies in its own sixth of [40e-5, 64e-5].
    let mut strata: Vec<usize> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: f64 = l.split(',').nth(2).unwrap().parse().unwrap();
            assert!((40e-5..=64e-5).contains(&v));
            ((v - 40e-5) / (24e-5 / 6.0)) as usize
        })
        .collect();
    strata.sort_unstable();
    assert_eq!(strata, vec![0, 1, 2, 3, 4, 5]);

    std::fs::write(dir.join("my.csv"), "P1,P2\n1,1\n2,2\n3,1\n").unwrap();
    let csv_study = dir.join("csv.toml");
    std::fs::write(
        &csv_study,
        "[study]\nname = \"csvd\"\ndesign = \"csv\"\npath = \"my.csv\"\n\n[[factor]]\nname = \"P1\"\n\
         parameters = [\"cylinder_a.area_cap\", \"cylinder_a.area_rod\"]\nlevels = [[25e-5, 18e-5], [49e-5, 30e-5], [64e-5, 45e-5]]\n\n\
         [[factor]]\nname = \"P2\"\nparameters = \"cylinder_a.stroke\"\nlevels = [0.1, 0.2]\n\n\
         [response]\nmetric = [\"air_kg_a\", \"air_kg_b\"]\n",
    )
    .unwrap();
    let out = dir.join("csv-out");
    sweep(&csv_study, &out, "2");
    let a: serde_json::Value = serde_json::from_slice(&read(&out.join("analysis.json"))).unwrap();
    assert_eq!(a["runs"], 3);
    assert_eq!(
        a["ties"],
        serde_json::json!([]),
        "4.3e-4 vs 3.9e-4 kg are not a tie"
    );
    let levels: Vec<u64> = a["analysis"]["response_table_sn"]["factors"][1]["level_runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(levels, vec![2, 1]);
}
