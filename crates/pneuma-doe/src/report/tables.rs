//! The tables of an analysis, as a reader of the paper knows them: the
//! response tables (Table V), the ANOVAs (Table VI) and the prediction.
//! They are the same for a sweep and for `pneuma analyze`.

use super::{cell, cells, opt};
use crate::analysis::{
    AnovaRow, CategoricalAnova, CategoricalRow, Interval, RegressionAnova, ResponseTable,
    TermAnova, TwoWayTable,
};
use crate::taguchi::{Analysis, Prediction};
use std::fmt::Write;

/// One row of an ANOVA table as printed: SS with 6 decimals, MS 6, F and
/// P 4, and an optional last column (a % contribution, 2 decimals).
struct AnovaLine<'a> {
    source: &'a str,
    df: usize,
    ss: f64,
    ms: Option<f64>,
    f: Option<f64>,
    p: Option<f64>,
    last: Option<Option<f64>>,
}

impl<'a> From<&'a AnovaRow> for AnovaLine<'a> {
    fn from(r: &'a AnovaRow) -> Self {
        AnovaLine {
            source: &r.source,
            df: r.df,
            ss: r.ss,
            ms: r.ms,
            f: r.f,
            p: r.p,
            last: None,
        }
    }
}

impl<'a> From<&'a CategoricalRow> for AnovaLine<'a> {
    fn from(r: &'a CategoricalRow) -> Self {
        AnovaLine {
            source: &r.source,
            df: r.df,
            ss: r.ss,
            ms: r.ms,
            f: r.f,
            p: r.p,
            last: None,
        }
    }
}

impl AnovaLine<'_> {
    /// The line with a last column holding `value` (`-` when None).
    fn with_last(self, value: Option<f64>) -> Self {
        AnovaLine {
            last: Some(value),
            ..self
        }
    }
}

/// An ANOVA table: Source, DF, SS, MS, F, P and, when `last` names it, one
/// more column.
fn anova_table_md<'a>(
    out: &mut String,
    last: Option<&str>,
    rows: impl Iterator<Item = AnovaLine<'a>>,
) {
    out.push_str("| Source | DF | SS | MS | F | P |");
    if let Some(name) = last {
        let _ = write!(out, " {name} |");
    }
    out.push_str("\n|---|---|---|---|---|---|");
    if last.is_some() {
        out.push_str("---|");
    }
    out.push('\n');
    for r in rows {
        let _ = write!(
            out,
            "| {} | {} | {:.6} | {} | {} | {} |",
            cell(r.source),
            r.df,
            r.ss,
            opt(r.ms, 6),
            opt(r.f, 4),
            opt(r.p, 4)
        );
        if let Some(v) = r.last {
            let _ = write!(out, " {} |", opt(v, 2));
        }
        out.push('\n');
    }
    out.push('\n');
}

/// `P1 = 3, P2 = 1, ...`: the optimum's level of each factor.
pub(super) fn optimum_text(a: &Analysis) -> String {
    a.factors
        .iter()
        .zip(&a.optimum_levels)
        .map(|(f, l)| format!("{} = {l}", cell(f)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A response table (level means of each factor, delta, rank, best level),
/// with a reference's means in brackets when given.
pub(super) fn response_table_md(
    out: &mut String,
    rt: &ResponseTable,
    levels: usize,
    reference: Option<&ResponseTable>,
) {
    let _ = write!(out, "| Level |");
    for f in &rt.factors {
        let _ = write!(out, " {} |", cell(&f.factor));
    }
    out.push('\n');
    out.push_str(&"|---".repeat(rt.factors.len() + 1));
    out.push_str("|\n");
    for l in 0..levels {
        let _ = write!(out, "| {} |", l + 1);
        for (j, f) in rt.factors.iter().enumerate() {
            let ours = opt(f.level_means.get(l).copied().flatten(), 5);
            match reference
                .and_then(|r| r.factors.get(j))
                .and_then(|rf| rf.level_means.get(l).copied().flatten())
            {
                Some(p) => {
                    let _ = write!(out, " {ours} ({p:.5}) |");
                }
                None => {
                    let _ = write!(out, " {ours} |");
                }
            }
        }
        out.push('\n');
    }
    let _ = write!(out, "| Delta |");
    for f in &rt.factors {
        let _ = write!(out, " {:.5} |", f.delta);
    }
    let _ = write!(out, "\n| Rank |");
    for f in &rt.factors {
        let _ = write!(out, " {} |", f.rank);
    }
    let _ = write!(out, "\n| Best level |");
    for f in &rt.factors {
        let _ = write!(out, " {} |", f.best_level);
    }
    out.push_str("\n\n");
}

/// A regression ANOVA (sequential SS) with its fit statistics.
fn regression_md(out: &mut String, title: &str, reg: &RegressionAnova) {
    let _ = writeln!(
        out,
        "**{title}** (sequential SS; one linear term per factor in its level index)\n"
    );
    anova_table_md(out, None, reg.sequential.iter().map(AnovaLine::from));
    let _ = writeln!(
        out,
        "S = {}, R-sq = {} %, R-sq(adj) = {} %\n",
        opt(reg.s, 5),
        opt(reg.r_sq.map(|v| 100.0 * v), 2),
        opt(reg.r_sq_adj.map(|v| 100.0 * v), 2)
    );
}

/// A categorical ANOVA (levels - 1 DF a factor), and its pooled form.
fn categorical_md(out: &mut String, title: &str, cat: &CategoricalAnova) {
    let _ = writeln!(out, "**{title}** (levels - 1 DF per factor)\n");
    out.push_str("| Source | DF | SS | % contribution |\n|---|---|---|---|\n");
    for r in &cat.unpooled {
        let _ = writeln!(
            out,
            "| {} | {} | {:.6} | {} |",
            cell(&r.source),
            r.df,
            r.ss,
            opt(r.pct_contribution, 2)
        );
    }
    out.push('\n');
    if let Some(p) = &cat.pooled {
        let _ = writeln!(out, "Pooled into error: {}\n", cells(&p.pooled_factors));
        anova_table_md(
            out,
            Some("% contribution (pure)"),
            p.rows
                .iter()
                .map(|r| AnovaLine::from(r).with_last(r.pct_contribution_pure)),
        );
    }
}
/// A layout or raw-data ANOVA, with its error parts and pooling.
fn term_anova_md(out: &mut String, title: &str, t: &TermAnova) {
    let _ = writeln!(
        out,
        "**{title}** ({} observation(s) a run, {} total DF)\n",
        t.observations_per_run,
        t.rows.last().map_or(0, |r| r.df)
    );
    anova_table_md(
        out,
        Some("% contribution"),
        t.rows
            .iter()
            .map(|r| AnovaLine::from(r).with_last(r.pct_contribution)),
    );
    if let Some(p) = &t.pure_error {
        let _ = write!(
            out,
            "Error = replicate (pure) error {:.6} on {} DF",
            p.ss, p.df
        );
        match &t.lack_of_fit {
            Some(l) => {
                let _ = writeln!(
                    out,
                    " + unassigned columns (lack of fit) {:.6} on {} DF.\n",
                    l.ss, l.df
                );
            }
            None => out.push_str(".\n\n"),
        }
    }
    if let Some(p) = &t.pooled {
        let _ = writeln!(out, "Pooled into error: {}\n", cells(&p.pooled_factors));
        anova_table_md(
            out,
            Some("% contribution"),
            p.rows
                .iter()
                .map(|r| AnovaLine::from(r).with_last(r.pct_contribution)),
        );
    }
}

/// Where the factors sit, and what the other columns hold.
pub(super) fn layout_md(out: &mut String, a: &Analysis) {
    let Some(cols) = &a.columns else { return };
    let placed: Vec<String> = a
        .factors
        .iter()
        .zip(cols)
        .map(|(f, c)| format!("{} on column {c}", cell(f)))
        .collect();
    let _ = write!(out, "## Layout\n\n{}.", placed.join(", "));
    if a.free_columns.is_empty() {
        out.push_str(" Every column holds a factor.\n\n");
        return;
    }
    out.push_str("\n\n| Unassigned column | holds | treated as | SS on S/N |\n|---|---|---|---|\n");
    for f in &a.free_columns {
        let (holds, as_what) = match (&f.column.interaction_of, f.column.named) {
            (Some((x, y)), true) => (format!("{}×{}", cell(x), cell(y)), "the interaction"),
            (Some((x, y)), false) => (
                format!("{}×{} (not named)", cell(x), cell(y)),
                "error (pooled)",
            ),
            (None, _) => ("-".to_string(), "error (pooled)"),
        };
        let _ = writeln!(
            out,
            "| {} | {holds} | {as_what} | {:.6} |",
            f.column.column, f.ss
        );
    }
    out.push('\n');
}

/// The cell means of an interaction's two factors.
fn two_way_md(out: &mut String, what: &str, t: &TwoWayTable) {
    let _ = writeln!(
        out,
        "**Two-way table of {what}, {}** (rows {}, columns {})\n",
        cell(&t.interaction),
        cell(&t.factors.0),
        cell(&t.factors.1)
    );
    let nb = t.cell_means.first().map_or(0, Vec::len);
    out.push_str("| |");
    for b in 1..=nb {
        let _ = write!(out, " {}{b} |", cell(&t.factors.1));
    }
    out.push('\n');
    out.push_str(&"|---".repeat(nb + 1));
    out.push_str("|\n");
    for (a, row) in t.cell_means.iter().enumerate() {
        let _ = write!(out, "| {}{} |", cell(&t.factors.0), a + 1);
        for v in row {
            let _ = write!(out, " {} |", opt(*v, 5));
        }
        out.push('\n');
    }
    out.push('\n');
}

/// A predicted value with its confidence intervals.
fn interval_md(v: f64, i: Option<&Interval>) -> String {
    match i {
        Some(i) => format!(
            "{v:.5} ± {:.5} (a confirmation of {} observation(s): ± {:.5}; {} % CI, n_eff = {:.4}, error {:.6} on {} DF from the {})",
            i.half_width,
            i.confirmation_observations,
            i.confirmation_half_width,
            100.0 * i.confidence,
            i.n_eff,
            i.error_ms,
            i.error_df,
            i.error_source
        ),
        None => format!("{v:.5} (no interval: the error has no DF)"),
    }
}

/// The prediction with its terms and Taguchi's intervals.
pub(super) fn prediction_md(out: &mut String, a: &Analysis, p: &Prediction) {
    let levels: Vec<String> = p
        .terms
        .iter()
        .filter_map(|t| {
            a.factors
                .iter()
                .position(|f| f == t)
                .map(|j| format!("{} = {}", cell(t), p.levels[j]))
        })
        .collect();
    let _ = writeln!(
        out,
        "Prediction from {} (at {}):\n\n- S/N: {}\n- mean response: {}\n",
        cells(&p.terms),
        levels.join(", "),
        interval_md(p.sn, p.sn_interval.as_ref()),
        interval_md(p.mean, p.mean_interval.as_ref())
    );
}

/// Both ANOVAs of an analysis, on the means and on S/N, with the
/// regression of a published response beside ours when given, and any
/// note on a table that could not be computed.
pub(super) fn anova_md(out: &mut String, a: &Analysis, published: Option<&RegressionAnova>) {
    if let Some(t) = &a.raw_data {
        term_anova_md(out, "Raw-data ANOVA: every observation (replicate or noise condition), error = replicate (pure) error plus unassigned columns", t);
    }
    if !a.interactions.is_empty() {
        if let Some(t) = &a.layout_on_sn {
            term_anova_md(out, "ANOVA of the layout on S/N (factors and interactions; unassigned columns pooled as error)", t);
        }
        if let Some(t) = &a.layout_on_means {
            term_anova_md(out, "ANOVA of the layout on run means", t);
        }
    }
    for t in &a.two_way_sn {
        two_way_md(out, "S/N", t);
    }
    for t in &a.two_way_means {
        two_way_md(out, "means", t);
    }
    if let Some(r) = &a.regression_on_means {
        regression_md(out, "Regression ANOVA on the mean response", r);
    }
    if let Some(r) = published {
        regression_md(out, "The same computed from the published responses", r);
    }
    if let Some(r) = &a.regression_on_sn {
        regression_md(out, "Regression ANOVA on S/N", r);
    }
    if let Some(c) = &a.categorical_on_means {
        categorical_md(out, "Categorical ANOVA on the mean response", c);
    }
    if let Some(c) = &a.categorical_on_sn {
        categorical_md(out, "Categorical ANOVA on S/N", c);
    }
    for n in &a.notes {
        let _ = writeln!(out, "Note: {}\n", cell(n));
    }
}

/// The response tables and ANOVA of an analysis alone (`pneuma analyze`).
pub(super) fn analysis_md(a: &Analysis, levels: usize) -> String {
    let mut out = String::new();
    out.push_str("## S/N ratio per run\n\n| Run | mean response | S/N |\n|---|---|---|\n");
    for ((r, m), sn) in a.runs_used.iter().zip(&a.means).zip(&a.sn) {
        let _ = writeln!(out, "| {r} | {m:.6} | {sn:.5} |");
    }
    out.push('\n');
    layout_md(&mut out, a);
    out.push_str("## Mean S/N ratio per level\n\n");
    response_table_md(&mut out, &a.response_table_sn, levels, None);
    out.push_str("## Mean response per level\n\n");
    response_table_md(&mut out, &a.response_table_means, levels, None);
    let _ = writeln!(out, "Optimum by S/N: {}.\n", optimum_text(a),);
    prediction_md(&mut out, a, &a.prediction);
    anova_md(&mut out, a, None);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row of either type prints its six columns, and the last one only
    /// when it is asked for (`-` for a None).
    #[test]
    fn anova_lines_from_both_row_types() {
        let row = AnovaRow {
            source: "P1".into(),
            df: 2,
            ss: 1.5,
            ms: Some(0.75),
            f: None,
            p: None,
        };
        let cat = CategoricalRow {
            source: "Error".into(),
            df: 4,
            ss: 0.25,
            ms: Some(0.0625),
            f: Some(3.0),
            p: Some(0.125),
            pct_contribution: Some(12.5),
            ss_pure: None,
            pct_contribution_pure: None,
        };
        let mut out = String::new();
        anova_table_md(&mut out, None, std::iter::once(AnovaLine::from(&row)));
        assert!(
            out.ends_with("| P1 | 2 | 1.500000 | 0.750000 | - | - |\n\n"),
            "{out}"
        );
        let mut out = String::new();
        let lines = [
            AnovaLine::from(&cat).with_last(cat.pct_contribution),
            AnovaLine::from(&cat).with_last(cat.pct_contribution_pure),
        ];
        anova_table_md(&mut out, Some("%"), lines.into_iter());
        let body: Vec<&str> = out.lines().skip(2).collect();
        assert_eq!(
            body,
            [
                "| Error | 4 | 0.250000 | 0.062500 | 3.0000 | 0.1250 | 12.50 |",
                "| Error | 4 | 0.250000 | 0.062500 | 3.0000 | 0.1250 | - |",
                "",
            ]
        );
    }
}
