//! `pneuma sweep STUDY.toml`: run a study, write runs.csv, analysis.json,
//! report.md and the plots, and print the report.

use crate::exit::{Failure, OrFail};
use crate::many_run::{prepare_out, ManyRunArgs};
use crate::progress::Progress;
use anyhow::Context;
use pneuma_doe::files::stage;
use pneuma_doe::report::write_report;
use pneuma_doe::study::Study;
use pneuma_doe::sweep::{stage_analysis, sweep_and, SweepOptions};
use pneuma_doe::trajectories::run_trajectories;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct SweepArgs {
    /// The study file (TOML).
    pub study: PathBuf,
    #[command(flatten)]
    pub many: ManyRunArgs,
    /// Complete an interrupted sweep without recomputing finished runs.
    #[arg(long)]
    pub resume: bool,
    /// Also simulate the full grid of the factors' levels.
    #[arg(long)]
    pub check_full: bool,
    /// Skip the SVG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Simulate every run's axes in full instead of sharing identical axis
    /// runs (the same results; for benchmarks of integration throughput).
    #[arg(long)]
    pub no_reuse: bool,
    /// Integrate every run on its own instead of batching runs on SIMD
    /// lanes where that is faster (coupled profiles on AVX2, uncoupled
    /// ones with --no-reuse on AVX2 or AVX-512; the same results; for
    /// benchmarks).
    #[arg(long)]
    pub no_lanes: bool,
}

/// The files a sweep writes into its folder.
const OUTPUTS: [&str; 6] = [
    "runs.csv",
    "study.toml",
    "analysis.json",
    "report.md",
    "main_effects.svg",
    "responses.svg",
];

pub fn run(args: SweepArgs) -> Result<(), Failure> {
    // The pool first: reading a study validates its runs on it.
    crate::threads::setup(args.many.threads)?;
    let study = Study::from_file(&args.study).or_input()?;
    let out_dir = args.many.out_dir(study.name());
    let mut inputs = vec![args.study.as_path()];
    let design_path = study.design_file();
    inputs.extend(design_path.as_deref());
    let _lock = prepare_out(&out_dir, &OUTPUTS, &inputs)?;
    let bar = Progress::new(study.run_count(), "runs");
    let options = SweepOptions {
        out_dir: out_dir.clone(),
        resume: args.resume,
        check_full: args.check_full,
        reuse: !args.no_reuse,
        lanes: !args.no_lanes,
    };
    // Both files at once (on two threads when there are two), each one's
    // fsync overlapping the other's writing and runs.csv's last one; put
    // in place in this order once runs.csv is on the disk.
    let stage_both = |result: &_| {
        rayon::join(
            || stage_analysis(&out_dir.join("analysis.json"), result),
            // Streamed: a large grid's per-run tables are never one string.
            || {
                stage(&out_dir.join("report.md"), |w| {
                    write_report(w, &study, result)
                })
            },
        )
    };
    let swept = sweep_and(&study, &options, |done, _| bar.set(done), stage_both);
    let (result, (analysis, report)) = swept.map_err(|e| {
        let input = e.is_input();
        Failure::from_doe(e, input)
    })?;
    bar.finish();
    analysis.or_run()?.commit().or_run()?;
    report
        .and_then(|r| r.commit())
        .context("writing report.md")
        .or_run()?;
    if !args.no_plots {
        crate::plot::main_effects(&out_dir.join("main_effects.svg"), &result)
            .context("writing main_effects.svg")
            .or_run()?;
        let curves = run_trajectories(&study, 50, 500);
        crate::plot::responses(&out_dir.join("responses.svg"), study.name(), &curves)
            .context("writing responses.svg")
            .or_run()?;
        if result.noise_conditions > 1 {
            crate::plot::noise_spread(&out_dir.join("noise_spread.svg"), &result)
                .context("writing noise_spread.svg")
                .or_run()?;
        }
    }
    if !args.many.quiet {
        let mut stdout = std::io::stdout().lock();
        write_report(&mut stdout, &study, &result)
            .and_then(|()| writeln!(stdout))
            .and_then(|()| stdout.flush())
            .context("printing the report")
            .or_run()?;
    }
    eprintln!(
        "{} runs ({} resumed) -> {}",
        result.runs,
        result.resumed_runs,
        out_dir.display()
    );
    Ok(())
}
