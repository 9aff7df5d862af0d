//! `check_full`: every level combination of the factors simulated (or the
//! study's own runs, when its design is that grid), ranked by S/N, to say
//! whether the array's optimum is the true best.

use super::{check_sn_domain, SweepError};
use crate::analysis::sn_ratio;
use crate::design::Design;
use crate::outcome::{Outcomes, StatusKind};
use crate::runner::{run_ordered_as_sweep, SweepWay};
use crate::study::{RunSpec, Study};
use crate::taguchi::Analysis;
use serde::Serialize;

/// The full grid of the factors' levels, and what it says about the array.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FullCheck {
    /// Number of designs in the grid.
    pub runs: usize,
    /// The best design's levels (1-based), by S/N.
    pub best_levels: Vec<usize>,
    /// The best design's mean response (response unit).
    pub best_response: Option<f64>,
    /// Designs whose response is within `tie_tolerance` of the best.
    pub tied_with_best: Vec<Vec<usize>>,
    /// Responses closer than this are ties (response unit).
    pub tie_tolerance: f64,
    /// The array's optimum: its response in the grid and its rank (1 = best;
    /// designs within the tie tolerance of it are not counted above it).
    pub optimum_response: Option<f64>,
    /// See `optimum_response`.
    pub optimum_rank: Option<usize>,
    /// Whether the array's optimum is the best design (or tied with it).
    pub array_found_best: bool,
    /// Simulations of the grid that failed.
    pub failed_runs: usize,
}

/// Simulates every level combination of `grid` (in parallel) and ranks
/// them by S/N against analysis `a`'s optimum, sharing identical axis runs
/// when `reuse`.
pub(crate) fn full_grid(
    study: &Study,
    grid: &Design,
    a: &Analysis,
    tol: f64,
    design_outcomes: &Outcomes,
    reuse: bool,
) -> Result<FullCheck, SweepError> {
    let simulated;
    let outcomes = if is_the_design(study, grid, design_outcomes) {
        design_outcomes
    } else {
        simulated = simulate_grid(study, grid, reuse);
        &simulated
    };
    check_sn_domain(study, outcomes, "--check-full: the full grid's")?;
    Ok(rank(study, grid, a, tol, outcomes))
}

/// Whether the study's own runs already are the grid's designs, in order.
fn is_the_design(study: &Study, grid: &Design, outcomes: &Outcomes) -> bool {
    study
        .design
        .as_ref()
        .is_some_and(|d| d.runs().eq(grid.runs()))
        && outcomes.runs() == grid.n_runs()
}

/// The outcomes of every design of the grid, in grid order.
fn simulate_grid(study: &Study, grid: &Design, reuse: bool) -> Outcomes {
    let mut out = Outcomes::with_runs(study, grid.n_runs());
    let spec_of = |r: usize| {
        grid.run(r - 1).map(|row| RunSpec {
            run: r,
            levels: row.iter().map(|&l| Some(l)).collect(),
            settings: study.settings_at_levels(&row),
        })
    };
    let runs = 1..grid.n_runs() + 1;
    // The scalar path, as before (the lanes would give the same bits).
    let way = SweepWay {
        reuse,
        lanes: false,
    };
    // The sink cannot fail.
    let _ = run_ordered_as_sweep(study, runs, spec_of, way, |rec| -> Result<(), ()> {
        out.push(study, &rec);
        Ok(())
    });
    out
}

/// The best design by S/N, its ties, and where the array's optimum ranks.
fn rank(study: &Study, grid: &Design, a: &Analysis, tol: f64, outcomes: &Outcomes) -> FullCheck {
    let sn_type = study.file.response.sn;
    let mut ys = Vec::new();
    let sn: Vec<Option<f64>> = (0..outcomes.runs())
        .map(|i| {
            ys.clear();
            ys.extend(outcomes.responses(i));
            sn_ratio(&ys, sn_type).ok()
        })
        .collect();
    let levels = |i: usize| grid.run(i).unwrap_or_default();
    let failed = outcomes
        .iter()
        .flatten()
        .filter(|s| s.status == StatusKind::Failed)
        .count();
    // Best S/N; among equal ones, the lowest levels.
    let best = (0..sn.len()).filter(|&i| sn[i].is_some()).max_by(|&x, &y| {
        sn[x]
            .partial_cmp(&sn[y])
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(levels(y).cmp(&levels(x)))
    });
    let best_response = best.and_then(|b| outcomes.mean(b));
    // Ties on the response scale (solver accuracy), for single responses.
    let tied: Vec<Vec<usize>> = (0..sn.len())
        .filter(|&i| {
            Some(i) != best
                && matches!((outcomes.mean(i), best_response), (Some(x), Some(b)) if (x - b).abs() <= tol)
        })
        .map(|i| levels(i).to_vec())
        .collect();
    let opt = (0..sn.len()).find(|&i| levels(i) == a.optimum_levels.as_slice());
    let found = opt.is_some_and(|o| Some(o) == best || tied.contains(&levels(o)));
    FullCheck {
        runs: sn.len(),
        best_levels: best.map(|b| levels(b).to_vec()).unwrap_or_default(),
        best_response,
        tied_with_best: tied,
        tie_tolerance: tol,
        optimum_response: opt.and_then(|o| outcomes.mean(o)),
        optimum_rank: opt.and_then(|o| optimum_rank(&sn, outcomes, o, tol)),
        array_found_best: found,
        failed_runs: failed,
    }
}

/// Rank (1 = best) of design `o` by S/N. Designs that tie with it within
/// the solver's accuracy are not counted above it: their order is round-off.
fn optimum_rank(sn: &[Option<f64>], outcomes: &Outcomes, o: usize, tol: f64) -> Option<usize> {
    let opt_mean = outcomes.mean(o);
    sn[o].map(|s| {
        let better = |i: usize| {
            let clearly_apart = match (outcomes.mean(i), opt_mean) {
                (Some(x), Some(b)) => (x - b).abs() > tol,
                _ => true,
            };
            sn[i].is_some_and(|x| x > s) && clearly_apart
        };
        1 + (0..sn.len()).filter(|&i| better(i)).count()
    })
}
