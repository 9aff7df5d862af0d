//! A whole study: run (or resume) the design, analyse it, simulate the
//! predicted optimum (Taguchi's confirmation run, [`confirmation`]) and,
//! when asked, the full grid of the same factors to see whether the array
//! found the true best ([`full_grid`]).

mod confirmation;
mod full_grid;
mod result;

use crate::analysis::{AnalysisError, SnType};
use crate::design;
use crate::outcome::{Outcomes, SimOutcome};
use crate::runner::{run_study_as_sweep_mapped, RunRecord, SweepWay};
use crate::store::{self, RunWriter, StoreError};
use crate::study::Study;
use crate::taguchi::{analyze_with, Analysis, AnalyzeOptions};
use std::path::{Path, PathBuf};

pub use crate::outcome::TreatedRun;
pub use confirmation::Confirmation;
pub use full_grid::FullCheck;
pub use result::{SweepResult, Ties};

/// Why a sweep stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    #[error(transparent)]
    /// runs.csv or the study copy.
    Store(#[from] StoreError),
    #[error("analysis: {0}")]
    /// The statistics of the responses.
    Analysis(AnalysisError),
    #[error("--check-full: the full grid of the factors' levels cannot be run: {0}")]
    /// The full grid cannot be built.
    FullGrid(design::DesignError),
    /// A response larger-is-better S/N cannot take (it uses 1/y^2, so -5
    /// would count as good as +5, and 0 has no value).
    #[error("analysis: {what} run {run}{}: response `{metric}` = {value} is {}; S/N larger-is-better uses 1/y^2, {}; choose another `response.sn` or `response.metric` (a --resume after changing only `response.sn` re-analyses the stored runs)",
        condition.map(|c| format!(", noise condition {c}")).unwrap_or_default(),
        if *value == 0.0 { "zero" } else { "negative" },
        if *value == 0.0 { "which has no value at 0".to_string() } else { format!("which would count {value} as good as {}", -value) })]
    NotPositiveForLargerIsBetter {
        /// Whose runs: the study's or the full grid's.
        what: &'static str,
        /// 1-based run number.
        run: usize,
        /// 1-based noise condition, when the study has noise conditions.
        condition: Option<usize>,
        /// The response's metric(s), joined by " + ".
        metric: String,
        /// The response (metric unit).
        value: f64,
    },
    /// A run's responses that the study's S/N cannot take (log10 of 0, or
    /// replicates with zero variance), named by run; `censored` when every
    /// response of the run is the t_end it was censored at.
    #[error("analysis: {what} run {run}: {reason}{}; choose another `response.sn` or `study.missing` (a --resume after changing only those re-analyses the stored runs), or a longer `t_end` or another `response.metric` (a new sweep)",
        if *censored { format!(" (every response of this run is censored at t_end = {t_end} s: it did not settle)") } else { String::new() })]
    RunSn {
        /// Whose runs: the study's or the full grid's.
        what: &'static str,
        /// 1-based run number.
        run: usize,
        /// Why its S/N has no value.
        reason: AnalysisError,
        /// Whether every response of the run was censored at t_end.
        censored: bool,
        /// The study's horizon (s).
        t_end: f64,
    },
}

impl SweepError {
    /// Whether the error is the user's input (exit 2): a resume that does
    /// not match, or a study whose responses cannot be analysed.
    pub fn is_input(&self) -> bool {
        match self {
            SweepError::Store(e) => e.is_input(),
            SweepError::Analysis(_)
            | SweepError::FullGrid(_)
            | SweepError::NotPositiveForLargerIsBetter { .. }
            | SweepError::RunSn { .. } => true,
        }
    }
}

// By hand, not `#[from]`: a source would make the CLI print it twice.
impl From<AnalysisError> for SweepError {
    fn from(e: AnalysisError) -> Self {
        SweepError::Analysis(e)
    }
}

/// Where and how to run.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The output folder (runs.csv, study.toml, ...).
    pub out_dir: PathBuf,
    /// Complete an interrupted sweep in `out_dir` instead of starting afresh.
    pub resume: bool,
    /// Run the full grid too (also on when the study says `check_full`).
    pub check_full: bool,
    /// Share one simulation among runs whose axes are identical (uncoupled
    /// profiles; the same results bit for bit). Off for benchmarks of
    /// integration throughput (`pneuma sweep --no-reuse`). The full grid's
    /// runs share the sweep's cache.
    pub reuse: bool,
    /// Integrate the uncoupled runs' axes in batches on SIMD lanes (the
    /// same results bit for bit; `pneuma sweep --no-lanes` turns it off).
    pub lanes: bool,
}

/// Responses closer than this are not distinguishable by the solver: a
/// conservative multiple of the relative tolerance times the response's
/// scale, which for a time (settling, rise) is the horizon and otherwise
/// the largest response seen.
fn tie_tolerance(study: &Study, responses: impl Iterator<Item = Option<f64>>) -> f64 {
    let rtol = study.rtol();
    let scale = if study.response_is_time() {
        study.t_end()
    } else {
        responses.flatten().fold(0.0f64, |m, v| m.max(v.abs()))
    };
    10.0 * rtol * scale
}

/// Runs a study into `options.out_dir`, calling `progress(done, total)`.
/// Each run's record is written to runs.csv as soon as it and every run
/// before it are done, and then only its outcome is kept.
pub fn sweep(
    study: &Study,
    options: &SweepOptions,
    progress: impl FnMut(usize, usize),
) -> Result<SweepResult, SweepError> {
    sweep_and(study, options, progress, |_| ()).map(|(result, ())| result)
}

/// [`sweep`], and `then(&result)` called while runs.csv's last
/// fdatasync is still under way: the CLI stages analysis.json and
/// report.md there, so their writing and fsyncs overlap that of runs.csv
/// (under a busy disk it took 0.1-5 ms, serial after the analysis). As
/// with [`sweep`], runs.csv is on the disk when this returns.
pub fn sweep_and<T>(
    study: &Study,
    options: &SweepOptions,
    mut progress: impl FnMut(usize, usize),
    then: impl FnOnce(&SweepResult) -> T,
) -> Result<(SweepResult, T), SweepError> {
    let check_full = options.check_full || study.file.study.check_full;
    // Refused before the first run, not found too large after the last.
    let grid = check_full.then(|| full_grid_design(study)).transpose()?;
    let dir = &options.out_dir;
    std::fs::create_dir_all(dir).map_err(|source| StoreError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let runs_path = dir.join("runs.csv");
    let copy_path = dir.join("study.toml");
    let mut outcomes = Outcomes::new(study);
    let keep = if options.resume && runs_path.exists() {
        resume_from(&runs_path, &copy_path, study, &mut outcomes)?
    } else {
        None
    };
    let copy = store::stage_study_copy(&copy_path, study)?;
    let resumed_runs = outcomes.runs();
    let mut writer = RunWriter::new(&runs_path, study, (copy, &copy_path), keep)?;
    let total = study.run_count();
    let mut finished = resumed_runs;
    progress(finished, total);
    let todo = resumed_runs + 1..total + 1;
    // Each run's rows are made on the thread that simulated it.
    let text = |rec: RunRecord| {
        let rows = store::run_text(study, &rec);
        (rec, rows)
    };
    let sink = |(rec, rows): (RunRecord, std::io::Result<Vec<u8>>)| -> Result<(), StoreError> {
        let rows = rows.map_err(|source| StoreError::Io {
            path: runs_path.display().to_string(),
            source,
        })?;
        writer.write(&rows)?;
        outcomes.push(study, &rec);
        finished += 1;
        progress(finished, total);
        Ok(())
    };
    let way = SweepWay {
        reuse: options.reuse,
        lanes: options.lanes,
    };
    run_study_as_sweep_mapped(study, todo, way, text, sink)?;
    // runs.csv's last fdatasync overlaps the analysis and `then`; the
    // sweep returns once all are done.
    let synced = writer.finish()?;
    let done = finish_with_grid(study, outcomes, resumed_runs, grid.as_ref(), options.reuse).map(
        |result| {
            let then = then(&result);
            (result, then)
        },
    );
    synced.wait().map_err(|source| StoreError::Io {
        path: runs_path.display().to_string(),
        source,
    })?;
    done
}

/// Reads back the complete runs of `runs_path` into `outcomes` (verified
/// against the study, or remade when only analysis keys changed) and
/// returns the byte length to keep, None to start the file afresh.
fn resume_from(
    runs_path: &Path,
    copy_path: &Path,
    study: &Study,
    outcomes: &mut Outcomes,
) -> Result<Option<u64>, SweepError> {
    if !copy_path.exists() {
        return Err(StoreError::StudyCopyMissing {
            runs: runs_path.display().to_string(),
            copy: copy_path.display().to_string(),
        }
        .into());
    }
    // Runs are written in order, so the complete ones are runs 1..=k.
    let complete = match store::check_study_copy(copy_path, study)? {
        store::CopyCheck::Same => {
            store::read_existing(runs_path, study, store::Derived::Verify, |rec| {
                outcomes.push(study, &rec)
            })?
        }
        // Only the analysis changed: the runs stand, their derived cells
        // (response, treatment, S/N) are made anew.
        store::CopyCheck::AnalysisOnly(_) => {
            store::rewrite_runs(runs_path, study, |rec| outcomes.push(study, rec))?
        }
    };
    // Nothing complete, not even the header: start the file afresh.
    Ok((complete > 0).then_some(complete))
}

/// The full grid of the factors' levels, or why it cannot be run.
fn full_grid_design(study: &Study) -> Result<design::Design, SweepError> {
    let counts: Vec<usize> = study.file.factors.iter().map(|f| f.levels.len()).collect();
    design::full_factorial(&counts).map_err(SweepError::FullGrid)
}

/// Analysis, confirmation and full check from the outcomes of every run;
/// `reuse` as [`SweepOptions::reuse`], for the full grid's runs.
pub fn finish(
    study: &Study,
    outcomes: Outcomes,
    resumed_runs: usize,
    check_full: bool,
    reuse: bool,
) -> Result<SweepResult, SweepError> {
    let grid = check_full.then(|| full_grid_design(study)).transpose()?;
    finish_with_grid(study, outcomes, resumed_runs, grid.as_ref(), reuse)
}

fn finish_with_grid(
    study: &Study,
    outcomes: Outcomes,
    resumed_runs: usize,
    grid: Option<&design::Design>,
    reuse: bool,
) -> Result<SweepResult, SweepError> {
    check_sn_domain(study, &outcomes, "the study's")?;
    let n = outcomes.runs();
    let tol = tie_tolerance(study, (0..n).map(|i| outcomes.mean(i)));
    let analysis = analyse(study, &outcomes).map_err(|e| explain_run_sn(study, &outcomes, e))?;
    let confirmation = analysis.as_ref().map(|a| confirmation::confirm(study, a));
    let full_check = match (&analysis, grid) {
        (Some(a), Some(grid)) => Some(full_grid::full_grid(study, grid, a, tol, &outcomes, reuse)?),
        _ => None,
    };
    Ok(SweepResult {
        study: study.name().to_string(),
        design: study
            .design
            .as_ref()
            .map_or("lhs".to_string(), |d| d.name().to_string()),
        runs: n,
        noise_conditions: study.noise_conditions.len(),
        response: study.metrics.clone(),
        missing_policy: study.file.study.missing,
        // Censored values are bounds, not results, and do not tie.
        ties: result::ties(
            n,
            |i| outcomes.mean(i).filter(|_| outcomes.all_measured(i)),
            tol,
        ),
        tie_tolerance: tol,
        analysis,
        confirmation,
        full_check,
        outcomes,
        resumed_runs,
    })
}

/// The analysis of a levelled design's outcomes (None for a sampled one).
fn analyse(study: &Study, outcomes: &Outcomes) -> Result<Option<Analysis>, AnalysisError> {
    let Some(d) = &study.design else {
        return Ok(None);
    };
    let names: Vec<&str> = study.file.factors.iter().map(|f| f.name.as_str()).collect();
    let sn_type = study.file.response.sn;
    let options = AnalyzeOptions {
        predict_with: study.file.analysis.predict_with.clone(),
        layout: study.layout.clone(),
        ..AnalyzeOptions::default()
    };
    if study.noise_conditions.len() <= 1 {
        // One simulation a run: its response is the run's slice.
        let responses = outcomes.iter().map(|run| run[0].response_slice());
        return Ok(Some(analyze_with(d, &names, responses, sn_type, &options)?));
    }
    // Each run's kept responses, as views of one buffer.
    let kept: Vec<f64> = outcomes
        .iter()
        .flat_map(|r| r.iter().filter_map(SimOutcome::response))
        .collect();
    let mut at = 0;
    let responses = outcomes.iter().map(|run| {
        let k = run.iter().filter(|s| s.response().is_some()).count();
        at += k;
        &kept[at - k..at]
    });
    Ok(Some(analyze_with(d, &names, responses, sn_type, &options)?))
}

/// Refuses a response that the study's S/N cannot take, naming its run:
/// larger-is-better needs every response positive (issue 14, item 5). The
/// metric's sign is known only once it is simulated (a steady-state error
/// can have either sign), so this is checked after the runs, before any
/// S/N is computed from them; `what` says whose runs.
fn check_sn_domain(
    study: &Study,
    outcomes: &Outcomes,
    what: &'static str,
) -> Result<(), SweepError> {
    if study.file.response.sn != SnType::LargerIsBetter {
        return Ok(());
    }
    let noise = study.noise_conditions.len() > 1;
    for (i, run) in outcomes.iter().enumerate() {
        for (k, sim) in run.iter().enumerate() {
            let Some(y) = sim.response().filter(|y| *y <= 0.0) else {
                continue;
            };
            return Err(SweepError::NotPositiveForLargerIsBetter {
                what,
                run: i + 1,
                condition: noise.then_some(k + 1),
                metric: study.metrics.join(" + "),
                value: y,
            });
        }
    }
    Ok(())
}

/// The analysis's error, with what the sweep knows of a run whose S/N has
/// no value (log10 of 0, zero variance of its replicates): whose run it is
/// and whether censoring at t_end made it so, instead of the bare reason.
fn explain_run_sn(study: &Study, outcomes: &Outcomes, e: AnalysisError) -> SweepError {
    let AnalysisError::RunSn { run, reason } = e else {
        return SweepError::Analysis(e);
    };
    let censored = outcomes
        .run(run - 1)
        .iter()
        .filter(|s| s.response().is_some())
        .all(|s| s.treatment == crate::responses::Treatment::CensoredAtTEnd);
    SweepError::RunSn {
        what: "the study's",
        run,
        reason: *reason,
        censored,
        t_end: study.t_end(),
    }
}

/// Writes analysis.json (streamed: no copy of it is held in memory).
pub fn write_analysis(path: &Path, result: &SweepResult) -> Result<(), StoreError> {
    stage_analysis(path, result)?
        .commit()
        .map_err(|e| io_error(path, e))
}

/// [`write_analysis`] up to its fsync, which goes on meanwhile
/// ([`crate::files::stage`]); [`Staged::commit`](crate::files::Staged::commit) puts it in place.
pub fn stage_analysis(
    path: &Path,
    result: &SweepResult,
) -> Result<crate::files::Staged, StoreError> {
    use std::io::Write;
    crate::files::stage(path, |out| {
        serde_json::to_writer_pretty(&mut *out, result)?;
        out.write_all(b"\n")
    })
    .map_err(|e| io_error(path, e))
}

fn io_error(path: &Path, e: crate::files::FilesError) -> StoreError {
    StoreError::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(e.to_string()),
    }
}
