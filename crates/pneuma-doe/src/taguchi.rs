//! The whole Taguchi analysis of one designed experiment: S/N per run,
//! response tables of S/N and of means, the optimum and its additive-model
//! prediction, and ANOVA both ways. Pure statistics: no simulator here.

use crate::analysis::{
    categorical_anova, mean, regression_anova, response_table, sn_ratio, taguchi_interval,
    term_anova, two_way_table, AnalysisError, CategoricalAnova, CategoricalRow, FreeColumnSs, Goal,
    Interaction, Interval, Layout, Pooling, RegressionAnova, ResponseTable, SnType, TermAnova,
    TwoWayTable,
};
use crate::design::Design;
use serde::Serialize;
use std::borrow::Cow;

/// Everything `analysis.json` and the report say about the statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// The S/N type.
    pub sn_type: SnType,
    /// The factors' names, in column order.
    pub factors: Vec<String>,
    /// 1-based runs that entered the analysis (all unless excluded).
    pub runs_used: Vec<usize>,
    /// S/N ratio and mean response of each used run.
    pub sn: Vec<f64>,
    /// Mean response of each used run (response unit).
    pub means: Vec<f64>,
    /// Mean S/N per level of each factor (dB).
    pub response_table_sn: ResponseTable,
    /// Mean response per level of each factor (response unit).
    pub response_table_means: ResponseTable,
    /// Best level of each factor by S/N (1-based).
    pub optimum_levels: Vec<usize>,
    /// Whether that combination is one of the design's runs.
    pub optimum_is_a_run: bool,
    /// Additive-model predictions at the optimum.
    pub predicted_sn: f64,
    /// The additive model's mean response at the optimum (response unit).
    pub predicted_mean: f64,
    /// Regression ANOVA, one linear term per factor in its level index (the
    /// paper's Table VI is this on the means).
    pub regression_on_means: Option<RegressionAnova>,
    /// Regression ANOVA on S/N.
    pub regression_on_sn: Option<RegressionAnova>,
    /// Categorical ANOVA (levels - 1 DF per factor, pooling when no error DF).
    pub categorical_on_means: Option<CategoricalAnova>,
    /// Categorical ANOVA on S/N.
    pub categorical_on_sn: Option<CategoricalAnova>,
    /// 1-based array columns of the factors, when the layout is known.
    pub columns: Option<Vec<usize>>,
    /// The array's columns no factor sits on (pooled into error unless
    /// they hold a named interaction), with their SS on S/N.
    pub free_columns: Vec<FreeColumnSs>,
    /// Named interactions and their columns.
    pub interactions: Vec<Interaction>,
    /// Two-way response tables of each interaction, on S/N and on means.
    pub two_way_sn: Vec<TwoWayTable>,
    /// Two-way tables of means of the named interactions.
    pub two_way_means: Vec<TwoWayTable>,
    /// ANOVA of the layout (factors, interactions, free columns) on S/N and
    /// on run means; only with a known layout.
    pub layout_on_sn: Option<TermAnova>,
    /// The layout's ANOVA on run means.
    pub layout_on_means: Option<TermAnova>,
    /// Raw-data ANOVA on every replicate, error = replicate (pure) error
    /// plus free columns, `N r - 1` total DF; with `r > 1` equal replicates.
    pub raw_data: Option<TermAnova>,
    /// The additive-model prediction with its terms and intervals.
    pub prediction: Prediction,
    /// Why a table is missing, if one is.
    pub notes: Vec<String>,
}

/// The prediction at the optimum from the chosen terms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Prediction {
    /// Factors and interactions used (all factors unless chosen).
    pub terms: Vec<String>,
    /// Level of every factor at the predicted optimum (1-based); an
    /// interaction's factors sit at the best cell of its two-way S/N table.
    pub levels: Vec<usize>,
    /// Predicted S/N (dB).
    pub sn: f64,
    /// Predicted mean response (response unit).
    pub mean: f64,
    /// Taguchi's confidence intervals (95 %) of the S/N and the mean.
    pub sn_interval: Option<Interval>,
    /// The confidence interval of the mean.
    pub mean_interval: Option<Interval>,
}

/// What [`analyze_with`] does beyond the defaults.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AnalyzeOptions {
    /// The factors' columns in the whole array, with named interactions.
    pub layout: Option<Layout>,
    /// Terms of the prediction (factor names, `A*B`); `None` = all factors.
    pub predict_with: Option<Vec<String>>,
    /// Pooling of the raw-data ANOVA (default: none; its error has DF).
    pub raw_pooling: Option<Pooling>,
}

/// Confidence level of the prediction intervals.
pub const CONFIDENCE: f64 = 0.95;

/// Which mean response is best for an S/N type.
pub fn means_goal(sn: SnType) -> Goal {
    match sn {
        SnType::LargerIsBetter => Goal::Maximize,
        _ => Goal::Minimize,
    }
}

/// Analyses `responses[i]` (the replicate or noise values of run i; empty
/// for a run left out) of `design` with factors `names`.
pub fn analyze<S: AsRef<str>, R: AsRef<[f64]>>(
    design: &Design,
    names: &[S],
    responses: impl IntoIterator<Item = R>,
    sn_type: SnType,
) -> Result<Analysis, AnalysisError> {
    analyze_with(
        design,
        names,
        responses,
        sn_type,
        &AnalyzeOptions::default(),
    )
}

/// [`analyze`] with a known layout, chosen prediction terms and pooling.
/// With a layout, `design` must be its [`Layout::factor_design`].
pub fn analyze_with<S: AsRef<str>, R: AsRef<[f64]>>(
    design: &Design,
    names: &[S],
    responses: impl IntoIterator<Item = R>,
    sn_type: SnType,
    options: &AnalyzeOptions,
) -> Result<Analysis, AnalysisError> {
    let PerRun {
        sn,
        means,
        used,
        n,
        obs: all_obs,
    } = per_run(design.n_runs(), responses, sn_type)?;
    let sub = used_design(design, &used, n)?;
    let sub: &Design = &sub;
    let factors: Vec<String> = names.iter().map(|n| n.as_ref().to_string()).collect();
    let rt_sn = response_table(sub, &factors, &sn, Goal::Maximize)?;
    let rt_means = response_table(sub, &factors, &means, means_goal(sn_type))?;
    let optimum_levels = rt_sn.optimum_levels();
    let optimum_is_a_run = sub.runs().any(|r| r == optimum_levels.as_slice());
    let mut notes = Vec::new();
    let anovas = Anovas::of(sub, &factors, &sn, &means, &mut notes);
    let all_used = used.len() == design.n_runs() && n == design.n_runs();
    let layouts = layout_tables(
        options,
        all_used.then_some((&sn[..], &means[..], &all_obs[..])),
        design,
        &factors,
        &mut notes,
    );
    let tables = Tables {
        rt_sn: &rt_sn,
        rt_means: &rt_means,
        layouts: &layouts,
        cat_sn: anovas.categorical_on_sn.as_ref(),
        cat_means: anovas.categorical_on_means.as_ref(),
        interactions: named_interactions(options, &layouts),
        runs: used.len(),
    };
    let prediction = predict(&tables, options.predict_with.as_deref(), &optimum_levels)?;
    Ok(Analysis {
        sn_type,
        factors,
        runs_used: used,
        predicted_sn: prediction.sn,
        predicted_mean: prediction.mean,
        columns: options.layout.as_ref().map(|l| l.columns.clone()),
        free_columns: layouts
            .on_sn
            .as_ref()
            .map_or_else(Vec::new, |t| t.free_columns.clone()),
        interactions: options
            .layout
            .as_ref()
            .map_or_else(Vec::new, |l| l.interactions.clone()),
        two_way_sn: layouts.two_way_sn,
        two_way_means: layouts.two_way_means,
        layout_on_sn: layouts.on_sn,
        layout_on_means: layouts.on_means,
        raw_data: layouts.raw,
        prediction,
        sn,
        means,
        response_table_sn: rt_sn,
        response_table_means: rt_means,
        optimum_levels,
        optimum_is_a_run,
        regression_on_means: anovas.regression_on_means,
        regression_on_sn: anovas.regression_on_sn,
        categorical_on_means: anovas.categorical_on_means,
        categorical_on_sn: anovas.categorical_on_sn,
        notes,
    })
}

/// The layout's named interactions, when their two-way tables exist.
fn named_interactions<'a>(
    options: &'a AnalyzeOptions,
    layouts: &LayoutTables,
) -> &'a [Interaction] {
    if layouts.two_way_sn.is_empty() {
        &[]
    } else {
        options.layout.as_ref().map_or(&[], |l| &l.interactions[..])
    }
}

/// The design of the runs used: the design itself unless runs were left
/// out (no copy of a large grid). `n` is the number of runs given.
fn used_design<'a>(
    design: &'a Design,
    used: &[usize],
    n: usize,
) -> Result<Cow<'a, Design>, AnalysisError> {
    if used.len() == design.n_runs() && n == design.n_runs() {
        return Ok(Cow::Borrowed(design));
    }
    let rows: Vec<Vec<usize>> = used.iter().filter_map(|&r| design.run(r - 1)).collect();
    let d =
        Design::from_rows(design.name(), &rows, design.level_counts().to_vec()).map_err(|_| {
            AnalysisError::Empty {
                what: "runs with a response".into(),
            }
        })?;
    Ok(Cow::Owned(d))
}

/// The regression and categorical ANOVAs on means and on S/N; a table that
/// cannot be computed is None with a note saying why.
struct Anovas {
    regression_on_means: Option<RegressionAnova>,
    regression_on_sn: Option<RegressionAnova>,
    categorical_on_means: Option<CategoricalAnova>,
    categorical_on_sn: Option<CategoricalAnova>,
}

impl Anovas {
    fn of(
        sub: &Design,
        factors: &[String],
        sn: &[f64],
        means: &[f64],
        notes: &mut Vec<String>,
    ) -> Anovas {
        // The four are independent (each its own fits): two threads take
        // one response each, means and S/N, whose notes keep this order.
        let pooling = Pooling::SmallestIfNoError(1);
        let both = |y: &[f64]| {
            (
                regression_anova(sub, factors, y),
                categorical_anova(sub, factors, y, &pooling),
            )
        };
        let ((reg_means, cat_means), (reg_sn, cat_sn)) = rayon::join(|| both(means), || both(sn));
        let regression_on_means = keep(notes, "regression ANOVA on means", reg_means);
        let regression_on_sn = keep(notes, "regression ANOVA on S/N", reg_sn);
        let categorical_on_means = keep(notes, "categorical ANOVA on means", cat_means);
        let categorical_on_sn = keep(notes, "categorical ANOVA on S/N", cat_sn);
        Anovas {
            regression_on_means,
            regression_on_sn,
            categorical_on_means,
            categorical_on_sn,
        }
    }
}

/// A table, or a note saying why it is missing.
fn keep<T>(notes: &mut Vec<String>, name: &str, r: Result<T, AnalysisError>) -> Option<T> {
    r.map_err(|e| notes.push(format!("{name}: {e}"))).ok()
}

/// S/N and mean of each run with a response.
struct PerRun {
    sn: Vec<f64>,
    means: Vec<f64>,
    /// 1-based runs with a response.
    used: Vec<usize>,
    /// Runs given.
    n: usize,
    /// Every run's observations while all runs have the same number r > 1
    /// (what the raw-data ANOVA needs); emptied otherwise, so a large
    /// single-response grid keeps no copy.
    obs: Vec<Vec<f64>>,
}

/// S/N and mean of each run of `responses`; a run whose S/N has no value
/// is named in the error ([`AnalysisError::RunSn`]).
fn per_run<R: AsRef<[f64]>>(
    runs: usize,
    responses: impl IntoIterator<Item = R>,
    sn_type: SnType,
) -> Result<PerRun, AnalysisError> {
    let mut p = PerRun {
        sn: Vec::with_capacity(runs),
        means: Vec::with_capacity(runs),
        used: Vec::with_capacity(runs),
        n: 0,
        obs: Vec::new(),
    };
    let mut replicated = true;
    for (i, ys) in responses.into_iter().enumerate() {
        p.n += 1;
        let ys = ys.as_ref();
        replicated &= ys.len() > 1 && p.obs.first().is_none_or(|o| o.len() == ys.len());
        if replicated {
            p.obs.push(ys.to_vec());
        } else if !p.obs.is_empty() {
            p.obs = Vec::new();
        }
        if ys.is_empty() {
            continue;
        }
        let sn = sn_ratio(ys, sn_type).map_err(|reason| AnalysisError::RunSn {
            run: i + 1,
            reason: Box::new(reason),
        })?;
        p.sn.push(sn);
        p.means.push(mean(ys)?);
        p.used.push(i + 1);
    }
    Ok(p)
}

/// The tables that need the layout.
#[derive(Default)]
struct LayoutTables {
    on_sn: Option<TermAnova>,
    on_means: Option<TermAnova>,
    raw: Option<TermAnova>,
    two_way_sn: Vec<TwoWayTable>,
    two_way_means: Vec<TwoWayTable>,
}

/// `(S/N, means, observations)` of every run.
type RunData<'a> = (&'a [f64], &'a [f64], &'a [Vec<f64>]);

/// Layout ANOVAs, two-way tables and the raw-data ANOVA. `data` is
/// `(S/N, means, observations)` of every run, `None` if runs were left out.
fn layout_tables(
    options: &AnalyzeOptions,
    data: Option<RunData>,
    design: &Design,
    factors: &[String],
    notes: &mut Vec<String>,
) -> LayoutTables {
    let Some((sn, means, obs)) = data else {
        if options.layout.is_some() {
            notes.push("layout and raw-data ANOVA: some runs have no response".into());
        }
        return LayoutTables::default();
    };
    // Without a given layout, the design's own columns (if orthogonal).
    let own = || {
        design
            .is_orthogonal()
            .then(|| {
                let cols = (1..=design.n_factors()).collect();
                Layout::new(design.clone(), factors.to_vec(), cols, &[]).ok()
            })
            .flatten()
    };
    if options.layout.is_none() && obs.is_empty() {
        return LayoutTables::default();
    }
    let Some(layout) = options.layout.clone().or_else(own) else {
        return LayoutTables::default();
    };
    let single = |v: &[f64]| v.iter().map(|&x| vec![x]).collect::<Vec<_>>();
    let pooling = Pooling::SmallestIfNoError(1);
    let mut out = LayoutTables::default();
    if options.layout.is_some() {
        out.on_sn = keep(
            notes,
            "layout ANOVA on S/N",
            term_anova(&layout, &single(sn), "S/N", &pooling),
        );
        out.on_means = keep(
            notes,
            "layout ANOVA on means",
            term_anova(&layout, &single(means), "run means", &pooling),
        );
        for i in &layout.interactions {
            out.two_way_sn.push(two_way_table(&layout, i, sn));
            out.two_way_means.push(two_way_table(&layout, i, means));
        }
    }
    // `obs` is non-empty only when every run has the same r > 1 values.
    if obs.len() == sn.len() {
        let pooling = options.raw_pooling.clone().unwrap_or(Pooling::Never);
        out.raw = keep(
            notes,
            "raw-data ANOVA",
            term_anova(&layout, obs, "raw data", &pooling),
        );
    }
    out
}

/// What the prediction draws on.
struct Tables<'a> {
    rt_sn: &'a ResponseTable,
    rt_means: &'a ResponseTable,
    layouts: &'a LayoutTables,
    cat_sn: Option<&'a CategoricalAnova>,
    cat_means: Option<&'a CategoricalAnova>,
    /// The layout's named interactions (the two-way tables follow them).
    interactions: &'a [Interaction],
    runs: usize,
}

/// Resolves the prediction terms: factor indices and interactions (as
/// indices into the layout's interactions). An interaction brings its two
/// factors in.
fn resolve_terms(
    t: &Tables,
    chosen: Option<&[String]>,
    interactions: &[Interaction],
) -> Result<(Vec<usize>, Vec<usize>), AnalysisError> {
    let names: Vec<&str> = t.rt_sn.factors.iter().map(|f| f.factor.as_str()).collect();
    let Some(chosen) = chosen else {
        return Ok(((0..names.len()).collect(), Vec::new()));
    };
    let (mut fs, mut is) = (Vec::new(), Vec::new());
    for term in chosen {
        let term = term.trim();
        if let Some(f) = names.iter().position(|n| *n == term) {
            fs.push(f);
            continue;
        }
        let parts: Vec<&str> = term.split(['*', '×']).map(str::trim).collect();
        let found = interactions.iter().position(|i| {
            let (a, b) = (names[i.factors.0], names[i.factors.1]);
            parts[..] == [a, b] || parts[..] == [b, a]
        });
        let Some(k) = found else {
            return Err(AnalysisError::UnknownFactor {
                name: format!("{term} (prediction terms are factors or named interactions)"),
            });
        };
        is.push(k);
        fs.extend([interactions[k].factors.0, interactions[k].factors.1]);
    }
    fs.sort_unstable();
    fs.dedup();
    is.sort_unstable();
    is.dedup();
    Ok((fs, is))
}

/// The additive prediction from the chosen terms, with its intervals.
fn predict(
    t: &Tables,
    chosen: Option<&[String]>,
    optimum: &[usize],
) -> Result<Prediction, AnalysisError> {
    let interactions = t.interactions;
    let (fs, is) = resolve_terms(t, chosen, interactions)?;
    let mut levels = optimum.to_vec();
    let mut sn = t.rt_sn.grand_mean;
    let mut mean = t.rt_means.grand_mean;
    for &k in &is {
        let (a, b, cell_sn, cell_mean) =
            best_cell(&t.layouts.two_way_sn[k], &t.layouts.two_way_means[k]);
        let i = &interactions[k];
        levels[i.factors.0] = a;
        levels[i.factors.1] = b;
        // (cell - g) - (A effect) - (B effect): the interaction's own part.
        sn += cell_sn
            - t.rt_sn.predict_subset(&[(i.factors.0, a)])?
            - t.rt_sn.predict_subset(&[(i.factors.1, b)])?
            + t.rt_sn.grand_mean;
        mean += cell_mean
            - t.rt_means.predict_subset(&[(i.factors.0, a)])?
            - t.rt_means.predict_subset(&[(i.factors.1, b)])?
            + t.rt_means.grand_mean;
    }
    let settings: Vec<(usize, usize)> = fs.iter().map(|&f| (f, levels[f])).collect();
    sn += t.rt_sn.predict_subset(&settings)? - t.rt_sn.grand_mean;
    mean += t.rt_means.predict_subset(&settings)? - t.rt_means.grand_mean;
    let mut terms: Vec<String> = fs
        .iter()
        .map(|&f| t.rt_sn.factors[f].factor.clone())
        .collect();
    terms.extend(is.iter().map(|&k| interactions[k].name.clone()));
    let (sn_interval, mean_interval) = intervals(t, &terms);
    Ok(Prediction {
        terms,
        levels,
        sn,
        mean,
        sn_interval,
        mean_interval,
    })
}

/// Best cell (1-based levels) of a two-way S/N table, with its S/N and mean.
fn best_cell(sn: &TwoWayTable, means: &TwoWayTable) -> (usize, usize, f64, f64) {
    let mut best = (1, 1, f64::NEG_INFINITY, f64::NAN);
    for (a, row) in sn.cell_means.iter().enumerate() {
        for (b, v) in row.iter().enumerate() {
            if let Some(v) = *v {
                if v > best.2 {
                    let m = means.cell_means[a][b].unwrap_or(f64::NAN);
                    best = (a + 1, b + 1, v, m);
                }
            }
        }
    }
    best
}

/// Taguchi's intervals of the S/N and mean predictions from the best
/// available ANOVA of each.
fn intervals(t: &Tables, terms: &[String]) -> (Option<Interval>, Option<Interval>) {
    // DF of the used terms, from an unpooled table.
    let df_used = |rows: &[CategoricalRow]| -> usize {
        rows.iter()
            .filter(|r| terms.contains(&r.source))
            .map(|r| r.df)
            .sum()
    };
    type Rows = (Vec<CategoricalRow>, Option<Vec<CategoricalRow>>);
    let from = |(unpooled, pooled): Rows, obs: usize, confirm: usize, src: &str| {
        let error_df = unpooled
            .iter()
            .find(|r| r.source == "Error")
            .map_or(0, |r| r.df);
        let rows = match &pooled {
            Some(p) if error_df == 0 => p,
            _ => &unpooled,
        };
        taguchi_interval(
            rows,
            terms,
            df_used(&unpooled),
            obs,
            confirm,
            CONFIDENCE,
            src,
        )
    };
    let layout_rows =
        |a: &TermAnova| -> Rows { (a.rows.clone(), a.pooled.as_ref().map(|p| p.rows.clone())) };
    let cat_rows = |a: &CategoricalAnova| -> Rows {
        (
            a.unpooled.clone(),
            a.pooled.as_ref().map(|p| p.rows.clone()),
        )
    };
    let sn_rows = t
        .layouts
        .on_sn
        .as_ref()
        .map(layout_rows)
        .or_else(|| t.cat_sn.map(cat_rows));
    let sn = sn_rows.and_then(|rows| from(rows, t.runs, 1, "ANOVA on S/N"));
    let mean = match &t.layouts.raw {
        Some(raw) => {
            let r = raw.observations_per_run;
            from(layout_rows(raw), t.runs * r, r, "raw-data ANOVA")
        }
        None => {
            let rows = t
                .layouts
                .on_means
                .as_ref()
                .map(layout_rows)
                .or_else(|| t.cat_means.map(cat_rows));
            rows.and_then(|rows| from(rows, t.runs, 1, "ANOVA on means"))
        }
    };
    (sn, mean)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::orthogonal;

    /// The run whose S/N fails is named by its place among the responses
    /// given, counting a run left out (empty) before it.
    #[test]
    fn a_run_without_sn_is_named() {
        let l4 = orthogonal::lookup("L4").unwrap();
        let runs: [&[f64]; 4] = [&[1.0, 2.0], &[], &[3.0, 3.0], &[4.0, 5.0]];
        let err = analyze(&l4, &["A", "B", "C"], runs, SnType::NominalIsBest).unwrap_err();
        assert_eq!(
            err,
            AnalysisError::RunSn {
                run: 3,
                reason: Box::new(AnalysisError::ZeroVariance {
                    sn_type: SnType::NominalIsBest
                }),
            }
        );
        assert_eq!(
            err.to_string(),
            "run 3: S/N nominal-is-best: the replicates have zero variance"
        );
        // Smaller-is-better of 0: log10 of 0, in run 4.
        let runs: [&[f64]; 4] = [&[1.0], &[2.0], &[3.0], &[0.0]];
        let err = analyze(&l4, &["A", "B", "C"], runs, SnType::SmallerIsBetter).unwrap_err();
        assert!(matches!(err, AnalysisError::RunSn { run: 4, .. }), "{err}");
    }
}
