//! A whole study: run (or resume) the design, analyse it, simulate the
//! predicted optimum (Taguchi's confirmation run) and, when asked, the full
//! grid of the same factors to see whether the array found the true best.

use crate::analysis::{sn_ratio, AnalysisError};
use crate::analyze::{analyze, Analysis};
use crate::design;
use crate::responses::{response, run_responses, Treatment};
use crate::runner::{run_one, run_ordered, RunRecord, Status};
use crate::store::{self, RunWriter, StoreError};
use crate::study::Study;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a sweep stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("analysis: {0}")]
    Analysis(AnalysisError),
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
    pub out_dir: PathBuf,
    pub resume: bool,
    /// Run the full grid too (also on when the study says `check_full`).
    pub check_full: bool,
}

/// A run that entered the analysis without a measured response, or not at all.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TreatedRun {
    pub run: usize,
    pub condition: usize,
    pub status: String,
    pub reason: String,
    pub treatment: Treatment,
}

/// Taguchi's confirmation run at the predicted optimum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Confirmation {
    pub levels: Vec<usize>,
    pub settings: Vec<(String, f64)>,
    pub predicted_sn: f64,
    pub predicted_mean: f64,
    /// Simulated response (after the missing-response policy), if any.
    pub simulated_response: Option<f64>,
    pub simulated_sn: Option<f64>,
    pub status: String,
    pub reason: String,
}

/// The full grid of the factors' levels, and what it says about the array.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FullCheck {
    pub runs: usize,
    pub best_levels: Vec<usize>,
    pub best_response: Option<f64>,
    /// Designs whose response is within `tie_tolerance` of the best.
    pub tied_with_best: Vec<Vec<usize>>,
    pub tie_tolerance: f64,
    /// The array's optimum: its response in the grid and its rank (1 = best).
    pub optimum_response: Option<f64>,
    pub optimum_rank: Option<usize>,
    /// Whether the array's optimum is the best design (or tied with it).
    pub array_found_best: bool,
    pub failed_runs: usize,
}

/// What a sweep produced (analysis.json holds all of it but the records).
#[derive(Debug, Clone, Serialize)]
pub struct SweepResult {
    pub study: String,
    pub design: String,
    pub runs: usize,
    pub noise_conditions: usize,
    pub response: Vec<String>,
    pub missing_policy: crate::study::MissingPolicy,
    pub treated_runs: Vec<TreatedRun>,
    /// Response of each run (mean over noise conditions), run order; None
    /// where excluded.
    pub run_responses: Vec<Option<f64>>,
    pub analysis: Option<Analysis>,
    pub confirmation: Option<Confirmation>,
    pub full_check: Option<FullCheck>,
    /// Runs whose responses differ by less than the solver's accuracy.
    pub ties: Vec<Vec<usize>>,
    pub tie_tolerance: f64,
    #[serde(skip)]
    pub records: Vec<RunRecord>,
    #[serde(skip)]
    pub resumed_runs: usize,
}

/// Responses closer than this are not distinguishable by the solver: a
/// conservative multiple of the relative tolerance times the response's
/// scale, which for a time (settling, rise) is the horizon and otherwise
/// the largest response seen.
fn tie_tolerance(study: &Study, responses: &[Option<f64>]) -> f64 {
    let rtol = study.rtol();
    let is_time = study.metrics.len() == 1 && study.metrics[0].contains("_time");
    let scale = if is_time {
        study.t_end()
    } else {
        responses
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    };
    10.0 * rtol * scale
}

/// Runs a study into `options.out_dir`, calling `progress(done, total)`.
pub fn sweep(
    study: &Study,
    options: &SweepOptions,
    mut progress: impl FnMut(usize, usize),
) -> Result<SweepResult, SweepError> {
    let dir = &options.out_dir;
    std::fs::create_dir_all(dir).map_err(|source| StoreError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let runs_path = dir.join("runs.csv");
    let copy_path = dir.join("study.toml");
    let mut done: BTreeMap<usize, RunRecord> = BTreeMap::new();
    let mut keep = None;
    if options.resume && runs_path.exists() {
        if copy_path.exists() {
            store::check_study_copy(&copy_path, &study.file)?;
        }
        // Runs are written in order, so the complete ones are a prefix.
        let existing = store::read_existing(&runs_path, study)?;
        keep = Some(existing.complete_bytes);
        done = existing.records;
    }
    store::write_study_copy(&copy_path, &study.file)?;
    let resumed_runs = done.len();
    let mut writer = RunWriter::open(&runs_path, study, keep)?;
    let todo: Vec<_> = study
        .runs
        .iter()
        .filter(|r| !done.contains_key(&r.run))
        .collect();
    let total = study.runs.len();
    let mut finished = resumed_runs;
    progress(finished, total);
    run_ordered(study, &todo, |rec| -> Result<(), StoreError> {
        writer.write(study, &rec)?;
        finished += 1;
        progress(finished, total);
        done.insert(rec.run, rec);
        Ok(())
    })?;
    let records: Vec<RunRecord> = done.into_values().collect();
    finish(
        study,
        records,
        resumed_runs,
        options.check_full || study.file.study.check_full,
    )
}

/// Analysis, confirmation and full check from finished records.
pub fn finish(
    study: &Study,
    records: Vec<RunRecord>,
    resumed_runs: usize,
    check_full: bool,
) -> Result<SweepResult, SweepError> {
    let mut treated = Vec::new();
    for rec in &records {
        for sim in &rec.sims {
            let (_, treatment) = response(study, sim);
            if treatment != Treatment::Measured {
                treated.push(TreatedRun {
                    run: rec.run,
                    condition: sim.condition,
                    status: sim.status.label().into(),
                    reason: match &sim.status {
                        Status::Failed(r) => r.clone(),
                        _ => "did not settle (or did not move) within the horizon".into(),
                    },
                    treatment,
                });
            }
        }
    }
    let responses: Vec<Vec<f64>> = records.iter().map(|r| run_responses(study, r)).collect();
    let run_means: Vec<Option<f64>> = responses
        .iter()
        .map(|ys| (!ys.is_empty()).then(|| ys.iter().sum::<f64>() / ys.len() as f64))
        .collect();
    let names: Vec<&str> = study.file.factors.iter().map(|f| f.name.as_str()).collect();
    let sn_type = study.file.response.sn;
    let tol = tie_tolerance(study, &run_means);
    let analysis = match &study.design {
        Some(d) => Some(analyze(d, &names, &responses, sn_type)?),
        None => None,
    };
    let confirmation = analysis.as_ref().map(|a| {
        let settings = study.settings_at_levels(&a.optimum_levels);
        let spec = crate::study::RunSpec {
            run: 0,
            levels: vec![],
            settings: settings.clone(),
        };
        let rec = run_one(study, &spec, &crate::runner::metric_columns());
        let ys = run_responses(study, &rec);
        let (status, reason) = match rec
            .sims
            .iter()
            .find(|s| s.status != Status::Ok)
            .map(|s| &s.status)
        {
            None => ("ok".to_string(), String::new()),
            Some(Status::Failed(e)) => ("failed".to_string(), e.clone()),
            Some(_) => (
                "not-settled".to_string(),
                "did not settle within the horizon".to_string(),
            ),
        };
        Confirmation {
            levels: a.optimum_levels.clone(),
            settings,
            predicted_sn: a.predicted_sn,
            predicted_mean: a.predicted_mean,
            simulated_response: (!ys.is_empty()).then(|| ys.iter().sum::<f64>() / ys.len() as f64),
            simulated_sn: sn_ratio(&ys, sn_type).ok(),
            status,
            reason,
        }
    });
    let full_check = match (&analysis, check_full) {
        (Some(a), true) => Some(full_grid(study, a, tol, &records)),
        _ => None,
    };
    Ok(SweepResult {
        study: study.name().to_string(),
        design: study
            .design
            .as_ref()
            .map_or("lhs".to_string(), |d| d.name().to_string()),
        runs: records.len(),
        noise_conditions: study.noise_conditions.len(),
        response: study.metrics.clone(),
        missing_policy: study.file.study.missing,
        treated_runs: treated,
        ties: ties(&measured_means(study, &records, &run_means), tol),
        tie_tolerance: tol,
        run_responses: run_means,
        analysis,
        confirmation,
        full_check,
        records,
        resumed_runs,
    })
}

/// Run means of the runs whose every response was measured: censored
/// values are bounds, not results, and do not tie.
fn measured_means(study: &Study, records: &[RunRecord], means: &[Option<f64>]) -> Vec<Option<f64>> {
    records
        .iter()
        .zip(means)
        .map(|(r, m)| {
            m.filter(|_| {
                r.sims
                    .iter()
                    .all(|s| response(study, s).1 == Treatment::Measured)
            })
        })
        .collect()
}

/// Groups of runs whose responses lie within `tol` of each other.
fn ties(values: &[Option<f64>], tol: f64) -> Vec<Vec<usize>> {
    let mut order: Vec<(usize, f64)> = values
        .iter()
        .enumerate()
        .filter_map(|(i, v)| v.map(|v| (i + 1, v)))
        .collect();
    order.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && order[j].1 - order[j - 1].1 <= tol {
            j += 1;
        }
        if j - i > 1 {
            let mut g: Vec<usize> = order[i..j].iter().map(|p| p.0).collect();
            g.sort_unstable();
            groups.push(g);
        }
        i = j;
    }
    groups
}

/// Simulates every level combination (in parallel) and ranks them by S/N.
/// When the study's own design already is that grid, its records are used
/// instead of simulating everything again.
fn full_grid(study: &Study, a: &Analysis, tol: f64, design_records: &[RunRecord]) -> FullCheck {
    let counts: Vec<usize> = study.file.factors.iter().map(|f| f.levels.len()).collect();
    let Ok(grid) = design::full_factorial(&counts) else {
        return FullCheck {
            runs: 0,
            best_levels: vec![],
            best_response: None,
            tied_with_best: vec![],
            tie_tolerance: tol,
            optimum_response: None,
            optimum_rank: None,
            array_found_best: false,
            failed_runs: 0,
        };
    };
    let specs: Vec<crate::study::RunSpec> = grid
        .runs()
        .enumerate()
        .map(|(i, row)| crate::study::RunSpec {
            run: i + 1,
            levels: row.iter().map(|&l| Some(l)).collect(),
            settings: study.settings_at_levels(row),
        })
        .collect();
    let same_grid = study
        .design
        .as_ref()
        .is_some_and(|d| d.to_rows() == grid.to_rows())
        && design_records.len() == specs.len();
    let mut recs = Vec::with_capacity(specs.len());
    if same_grid {
        recs.extend(design_records.iter().cloned());
    } else {
        let refs: Vec<&crate::study::RunSpec> = specs.iter().collect();
        let _ = run_ordered(study, &refs, |r| -> Result<(), ()> {
            recs.push(r);
            Ok(())
        });
    }
    let sn_type = study.file.response.sn;
    let scored: Vec<(Vec<usize>, Option<f64>, Option<f64>)> = recs
        .iter()
        .zip(grid.runs())
        .map(|(r, row)| {
            let ys = run_responses(study, r);
            let mean = (!ys.is_empty()).then(|| ys.iter().sum::<f64>() / ys.len() as f64);
            (row.to_vec(), mean, sn_ratio(&ys, sn_type).ok())
        })
        .collect();
    let failed = recs
        .iter()
        .flat_map(|r| &r.sims)
        .filter(|s| matches!(s.status, Status::Failed(_)))
        .count();
    let best = scored.iter().filter(|s| s.2.is_some()).max_by(|x, y| {
        x.2.partial_cmp(&y.2)
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(y.0.cmp(&x.0))
    });
    let (best_levels, best_response, best_sn) =
        best.map(|b| (b.0.clone(), b.1, b.2)).unwrap_or_default();
    // Ties on the response scale (solver accuracy), for single responses.
    let tied: Vec<Vec<usize>> = scored
        .iter()
        .filter(|s| {
            s.0 != best_levels
                && matches!((s.1, best_response), (Some(x), Some(b)) if (x - b).abs() <= tol)
        })
        .map(|s| s.0.clone())
        .collect();
    let opt = scored.iter().find(|s| s.0 == a.optimum_levels);
    let optimum_rank = opt.and_then(|o| o.2).map(|sn| {
        1 + scored
            .iter()
            .filter(|s| s.2.is_some_and(|x| x > sn))
            .count()
    });
    let found = opt.is_some_and(|o| o.0 == best_levels || tied.contains(&o.0));
    let _ = best_sn;
    FullCheck {
        runs: scored.len(),
        best_levels,
        best_response,
        tied_with_best: tied,
        tie_tolerance: tol,
        optimum_response: opt.and_then(|o| o.1),
        optimum_rank,
        array_found_best: found,
        failed_runs: failed,
    }
}

/// Writes analysis.json.
pub fn write_analysis(path: &Path, result: &SweepResult) -> Result<(), StoreError> {
    let text = serde_json::to_string_pretty(result).unwrap_or_default();
    std::fs::write(path, text + "\n").map_err(|source| StoreError::Io {
        path: path.display().to_string(),
        source,
    })
}
