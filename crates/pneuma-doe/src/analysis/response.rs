//! Response tables and the Taguchi additive-model prediction.
//!
//! A response table (Minitab: "Response Table for Signal to Noise Ratios" /
//! "for Means") lists, for each factor, the mean of a response over the runs
//! at each level, the range of those means (`Delta`), the factors' `Rank` by
//! Delta and the best level.
//!
//! * Means are over the runs that have the level, so unbalanced designs and
//!   unequal level counts work; a level no run has gets `None`.
//! * `Delta` = largest minus smallest level mean.
//! * `Rank` 1 is the largest Delta; tied Deltas share the smallest rank
//!   (`1, 2, 2, 4`).
//! * The best level maximises or minimises the level mean ([`Goal`]); ties go
//!   to the lowest level number.
//! * Values within a relative `1e-9` of the table's scale count as tied, so
//!   floating-point noise cannot reorder equal effects.
//!
//! The additive model predicts a response at any level combination as
//! `grand + sum_f (mean_f[level_f] - grand)`, over all factors or a subset
//! (e.g. leaving out pooled, insignificant factors).

use serde::{Deserialize, Serialize};

use super::error::check_finite;
use super::AnalysisError;
use crate::design::Design;

/// Relative tolerance for ties in Delta and in level means.
pub const TIE_RTOL: f64 = 1e-9;

/// Which level mean is best.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Goal {
    /// The largest mean is best (always for S/N ratios).
    Maximize,
    /// The smallest mean is best (e.g. mean settling time, standard deviation).
    Minimize,
}

/// One factor's row of a response table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FactorEffect {
    /// Factor name.
    pub factor: String,
    /// Mean response at each level (index 0 = level 1); `None` where no run
    /// has the level.
    pub level_means: Vec<Option<f64>>,
    /// Number of runs at each level.
    pub level_runs: Vec<usize>,
    /// Largest minus smallest level mean.
    pub delta: f64,
    /// 1 = largest Delta; ties share the smallest rank.
    pub rank: usize,
    /// The best level (1-based) under the table's [`Goal`].
    pub best_level: usize,
}

/// A response table for one response.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseTable {
    /// How the best level was chosen.
    pub goal: Goal,
    /// Mean of the response over all runs.
    pub grand_mean: f64,
    /// One row per factor, in design column order.
    pub factors: Vec<FactorEffect>,
}

fn approx_eq(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= TIE_RTOL * scale
}

/// Builds the response table of `response` (one value per run of `design`)
/// for factors named `factor_names` (one per design column).
pub fn response_table<S: AsRef<str>>(
    design: &Design,
    factor_names: &[S],
    response: &[f64],
    goal: Goal,
) -> Result<ResponseTable, AnalysisError> {
    check_inputs(design, factor_names, response)?;
    let grand_mean = response.iter().sum::<f64>() / response.len() as f64;

    let mut factors = Vec::with_capacity(design.n_factors());
    for (j, name) in factor_names.iter().enumerate() {
        let k = design.level_counts()[j];
        let mut sums = vec![0.0; k];
        let mut runs = vec![0usize; k];
        for (l, &y) in design.column_levels(j).zip(response) {
            sums[l - 1] += y;
            runs[l - 1] += 1;
        }
        let level_means: Vec<Option<f64>> = sums
            .iter()
            .zip(&runs)
            .map(|(&s, &n)| (n > 0).then(|| s / n as f64))
            .collect();
        let present: Vec<(usize, f64)> = level_means
            .iter()
            .enumerate()
            .filter_map(|(l, m)| m.map(|m| (l + 1, m)))
            .collect();
        // Every run has some level, so `present` is non-empty.
        let max = present
            .iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let min = present.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let target = match goal {
            Goal::Maximize => max,
            Goal::Minimize => min,
        };
        let scale = max.abs().max(min.abs());
        let best_level = present
            .iter()
            .find(|p| approx_eq(p.1, target, scale))
            .map_or(1, |p| p.0);
        factors.push(FactorEffect {
            factor: name.as_ref().to_string(),
            level_means,
            level_runs: runs,
            delta: max - min,
            rank: 0,
            best_level,
        });
    }

    let scale = factors.iter().map(|f| f.delta).fold(0.0, f64::max);
    let deltas: Vec<f64> = factors.iter().map(|f| f.delta).collect();
    for f in &mut factors {
        let larger = deltas
            .iter()
            .filter(|&&d| d > f.delta && !approx_eq(d, f.delta, scale))
            .count();
        f.rank = larger + 1;
    }
    Ok(ResponseTable {
        goal,
        grand_mean,
        factors,
    })
}

fn check_inputs<S: AsRef<str>>(
    design: &Design,
    factor_names: &[S],
    response: &[f64],
) -> Result<(), AnalysisError> {
    if factor_names.len() != design.n_factors() {
        return Err(AnalysisError::LengthMismatch {
            what: "factor names (one per design column)".into(),
            expected: design.n_factors(),
            found: factor_names.len(),
        });
    }
    if response.len() != design.n_runs() {
        return Err(AnalysisError::LengthMismatch {
            what: "response (one value per run)".into(),
            expected: design.n_runs(),
            found: response.len(),
        });
    }
    check_finite(response, "response")
}

impl ResponseTable {
    /// The row of the factor called `name`.
    pub fn factor(&self, name: &str) -> Option<&FactorEffect> {
        self.factors.iter().find(|f| f.factor == name)
    }

    /// The best level of every factor, in factor order.
    pub fn optimum_levels(&self) -> Vec<usize> {
        self.factors.iter().map(|f| f.best_level).collect()
    }

    /// Additive-model prediction at `levels` (1-based, one per factor).
    pub fn predict(&self, levels: &[usize]) -> Result<f64, AnalysisError> {
        if levels.len() != self.factors.len() {
            return Err(AnalysisError::LengthMismatch {
                what: "levels (one per factor)".into(),
                expected: self.factors.len(),
                found: levels.len(),
            });
        }
        let settings: Vec<(usize, usize)> = levels.iter().copied().enumerate().collect();
        self.predict_subset(&settings)
    }

    /// Additive-model prediction using only some factors:
    /// `grand + sum over (factor index, level) of (mean - grand)`. Factors
    /// left out contribute nothing (they sit at the grand mean).
    pub fn predict_subset(&self, settings: &[(usize, usize)]) -> Result<f64, AnalysisError> {
        let mut total = self.grand_mean;
        for &(f, level) in settings {
            let effect = self
                .factors
                .get(f)
                .ok_or_else(|| AnalysisError::UnknownFactor {
                    name: format!("#{}", f + 1),
                })?;
            let mean = level
                .checked_sub(1)
                .and_then(|l| effect.level_means.get(l).copied().flatten())
                .ok_or_else(|| AnalysisError::NoDataAtLevel {
                    factor: effect.factor.clone(),
                    level,
                })?;
            total += mean - self.grand_mean;
        }
        Ok(total)
    }

    /// [`predict_subset`](Self::predict_subset) with factors given by name.
    pub fn predict_named(&self, settings: &[(&str, usize)]) -> Result<f64, AnalysisError> {
        let indexed = settings
            .iter()
            .map(|&(name, level)| {
                self.factors
                    .iter()
                    .position(|f| f.factor == name)
                    .map(|i| (i, level))
                    .ok_or_else(|| AnalysisError::UnknownFactor { name: name.into() })
            })
            .collect::<Result<Vec<_>, _>>()?;
        self.predict_subset(&indexed)
    }

    /// Prediction at the optimum levels over all factors.
    pub fn predicted_at_optimum(&self) -> f64 {
        self.factors
            .iter()
            .filter_map(|f| f.level_means.get(f.best_level - 1).copied().flatten())
            .map(|m| m - self.grand_mean)
            .sum::<f64>()
            + self.grand_mean
    }

    /// Prediction at the optimum levels of the named factors only.
    pub fn predicted_at_optimum_of(&self, factors: &[&str]) -> Result<f64, AnalysisError> {
        let settings = factors
            .iter()
            .map(|&name| {
                self.factor(name)
                    .map(|f| (name, f.best_level))
                    .ok_or_else(|| AnalysisError::UnknownFactor { name: name.into() })
            })
            .collect::<Result<Vec<_>, _>>()?;
        self.predict_named(&settings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design(rows: &[&[usize]], counts: &[usize]) -> Design {
        let rows: Vec<Vec<usize>> = rows.iter().map(|r| r.to_vec()).collect();
        Design::from_rows("t", &rows, counts.to_vec()).unwrap()
    }

    #[test]
    fn ties_share_min_rank_and_lowest_best_level() {
        // A: level means 1, 3 (delta 2); B and C: 2, 2 (delta 0, tied).
        let d = design(
            &[&[1, 1, 1], &[2, 1, 2], &[1, 2, 2], &[2, 2, 1]],
            &[2, 2, 2],
        );
        let y = [1.0, 3.0, 1.0, 3.0];
        let t = response_table(&d, &["A", "B", "C"], &y, Goal::Maximize).unwrap();
        let ranks: Vec<usize> = t.factors.iter().map(|f| f.rank).collect();
        assert_eq!(ranks, [1, 2, 2]);
        assert_eq!(t.optimum_levels(), [2, 1, 1]);
        assert_eq!(t.predicted_at_optimum(), 3.0);
        let t = response_table(&d, &["A", "B", "C"], &y, Goal::Minimize).unwrap();
        assert_eq!(t.optimum_levels(), [1, 1, 1]);
    }

    #[test]
    fn unbalanced_and_missing_levels() {
        let d = design(&[&[1, 1], &[1, 2], &[2, 2]], &[3, 2]);
        let t = response_table(&d, &["A", "B"], &[1.0, 2.0, 6.0], Goal::Minimize).unwrap();
        let a = t.factor("A").unwrap();
        assert_eq!(a.level_means, [Some(1.5), Some(6.0), None]);
        assert_eq!(a.level_runs, [2, 1, 0]);
        assert_eq!(a.delta, 4.5);
        assert_eq!(t.grand_mean, 3.0);
        assert_eq!(t.predict(&[1, 1]).unwrap(), 3.0 + (1.5 - 3.0) + (1.0 - 3.0));
        assert!(matches!(
            t.predict(&[3, 1]),
            Err(AnalysisError::NoDataAtLevel { level: 3, .. })
        ));
        assert!(matches!(
            t.predict(&[1]),
            Err(AnalysisError::LengthMismatch { .. })
        ));
        assert_eq!(t.predict_named(&[("B", 2)]).unwrap(), 4.0);
        assert!(t.predict_named(&[("Z", 1)]).is_err());
    }

    #[test]
    fn input_checks() {
        let d = design(&[&[1], &[2]], &[2]);
        assert!(response_table(&d, &["A", "B"], &[1.0, 2.0], Goal::Maximize).is_err());
        assert!(response_table(&d, &["A"], &[1.0], Goal::Maximize).is_err());
        assert!(response_table(&d, &["A"], &[1.0, f64::NAN], Goal::Maximize).is_err());
    }
}
