//! The whole Taguchi analysis of one designed experiment: S/N per run,
//! response tables of S/N and of means, the optimum and its additive-model
//! prediction, and ANOVA both ways. Pure statistics: no simulator here.

use crate::analysis::{
    categorical_anova, mean, regression_anova, response_table, sn_ratio, AnalysisError,
    CategoricalAnova, Goal, Pooling, RegressionAnova, ResponseTable, SnType,
};
use crate::design::Design;
use serde::Serialize;
use std::borrow::Cow;

/// Everything `analysis.json` and the report say about the statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    pub sn_type: SnType,
    pub factors: Vec<String>,
    /// 1-based runs that entered the analysis (all unless excluded).
    pub runs_used: Vec<usize>,
    /// S/N ratio and mean response of each used run.
    pub sn: Vec<f64>,
    pub means: Vec<f64>,
    pub response_table_sn: ResponseTable,
    pub response_table_means: ResponseTable,
    /// Best level of each factor by S/N (1-based).
    pub optimum_levels: Vec<usize>,
    /// Whether that combination is one of the design's runs.
    pub optimum_is_a_run: bool,
    /// Additive-model predictions at the optimum.
    pub predicted_sn: f64,
    pub predicted_mean: f64,
    /// Regression ANOVA, one linear term per factor in its level index (the
    /// paper's Table VI is this on the means).
    pub regression_on_means: Option<RegressionAnova>,
    pub regression_on_sn: Option<RegressionAnova>,
    /// Categorical ANOVA (levels - 1 DF per factor, pooling when no error DF).
    pub categorical_on_means: Option<CategoricalAnova>,
    pub categorical_on_sn: Option<CategoricalAnova>,
    /// Why a table is missing, if one is.
    pub notes: Vec<String>,
}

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
    let runs = design.n_runs();
    let (mut sn, mut means, mut used) = (
        Vec::with_capacity(runs),
        Vec::with_capacity(runs),
        Vec::with_capacity(runs),
    );
    let mut n = 0;
    for (i, ys) in responses.into_iter().enumerate() {
        n += 1;
        let ys = ys.as_ref();
        if ys.is_empty() {
            continue;
        }
        sn.push(sn_ratio(ys, sn_type)?);
        means.push(mean(ys)?);
        used.push(i + 1);
    }
    // The design of the runs used: the design itself unless runs were left
    // out (no copy of a large grid).
    let sub = if used.len() == design.n_runs() && n == design.n_runs() {
        Cow::Borrowed(design)
    } else {
        let rows: Vec<Vec<usize>> = used.iter().filter_map(|&r| design.run(r - 1)).collect();
        let d = Design::from_rows(design.name(), &rows, design.level_counts().to_vec()).map_err(
            |_| AnalysisError::Empty {
                what: "runs with a response".into(),
            },
        )?;
        Cow::Owned(d)
    };
    let sub: &Design = &sub;
    let factors: Vec<String> = names.iter().map(|n| n.as_ref().to_string()).collect();
    let rt_sn = response_table(sub, &factors, &sn, Goal::Maximize)?;
    let rt_means = response_table(sub, &factors, &means, means_goal(sn_type))?;
    let optimum_levels = rt_sn.optimum_levels();
    let optimum_is_a_run = sub.runs().any(|r| r == optimum_levels.as_slice());
    let mut notes = Vec::new();
    let regression_on_means = keep(
        &mut notes,
        "regression ANOVA on means",
        regression_anova(sub, &factors, &means),
    );
    let regression_on_sn = keep(
        &mut notes,
        "regression ANOVA on S/N",
        regression_anova(sub, &factors, &sn),
    );
    let pooling = Pooling::SmallestIfNoError(1);
    let categorical_on_means = keep(
        &mut notes,
        "categorical ANOVA on means",
        categorical_anova(sub, &factors, &means, &pooling),
    );
    let categorical_on_sn = keep(
        &mut notes,
        "categorical ANOVA on S/N",
        categorical_anova(sub, &factors, &sn, &pooling),
    );
    Ok(Analysis {
        sn_type,
        factors,
        runs_used: used,
        predicted_sn: rt_sn.predicted_at_optimum(),
        predicted_mean: rt_means.predict(&optimum_levels)?,
        sn,
        means,
        response_table_sn: rt_sn,
        response_table_means: rt_means,
        optimum_levels,
        optimum_is_a_run,
        regression_on_means,
        regression_on_sn,
        categorical_on_means,
        categorical_on_sn,
        notes,
    })
}

/// A table, or a note saying why it is missing.
fn keep<T>(notes: &mut Vec<String>, name: &str, r: Result<T, AnalysisError>) -> Option<T> {
    r.map_err(|e| notes.push(format!("{name}: {e}"))).ok()
}
