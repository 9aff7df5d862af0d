//! Descriptive statistics of one trial's replicates: mean, sample standard
//! deviation (`ddof = 1`, as Minitab) and its natural log.
//!
//! These feed the "Means", "StDevs" and "Ln(StDev)" response tables.

use serde::Serialize;

use super::error::check_finite;
use super::AnalysisError;

/// Arithmetic mean. Errors on empty or non-finite input.
pub fn mean(values: &[f64]) -> Result<f64, AnalysisError> {
    check_finite(values, "mean")?;
    Ok(values.iter().sum::<f64>() / values.len() as f64)
}

/// Sample variance with `n - 1` in the denominator. Needs `n >= 2`.
pub fn variance(values: &[f64]) -> Result<f64, AnalysisError> {
    check_finite(values, "variance")?;
    if values.len() < 2 {
        return Err(AnalysisError::TooFewObservations {
            what: "sample variance".into(),
            needed: 2,
            found: values.len(),
        });
    }
    let m = values.iter().sum::<f64>() / values.len() as f64;
    let ss: f64 = values.iter().map(|v| (v - m) * (v - m)).sum();
    Ok(ss / (values.len() - 1) as f64)
}

/// Sample standard deviation (`ddof = 1`). Needs `n >= 2`.
pub fn std_dev(values: &[f64]) -> Result<f64, AnalysisError> {
    variance(values).map(f64::sqrt)
}

/// Summary of one trial's replicates, as stored in analysis output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Number of observations.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation; `None` for a single observation.
    pub std_dev: Option<f64>,
    /// Sample variance; `None` for a single observation.
    pub variance: Option<f64>,
    /// Natural log of the standard deviation; `None` if it does not exist or is 0.
    pub ln_std_dev: Option<f64>,
}

/// Computes a [`Summary`]. Errors only on empty or non-finite input.
pub fn summary(values: &[f64]) -> Result<Summary, AnalysisError> {
    let mean = mean(values)?;
    let variance = (values.len() >= 2).then(|| variance(values)).transpose()?;
    let std_dev = variance.map(f64::sqrt);
    Ok(Summary {
        n: values.len(),
        mean,
        std_dev,
        variance,
        ln_std_dev: std_dev.filter(|&s| s > 0.0).map(f64::ln),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basics() {
        assert_eq!(mean(&[1.0, 2.0, 3.0]), Ok(2.0));
        assert_eq!(variance(&[1.0, 2.0, 3.0]), Ok(1.0));
        assert!(matches!(
            std_dev(&[1.0]),
            Err(AnalysisError::TooFewObservations { .. })
        ));
        assert!(matches!(mean(&[]), Err(AnalysisError::Empty { .. })));
        assert!(matches!(
            mean(&[1.0, f64::NAN]),
            Err(AnalysisError::NonFinite { index: 2, .. })
        ));
        let s = summary(&[2.0]).unwrap();
        assert_eq!((s.n, s.mean, s.std_dev, s.ln_std_dev), (1, 2.0, None, None));
        let s = summary(&[2.0, 2.0]).unwrap();
        assert_eq!((s.std_dev, s.ln_std_dev), (Some(0.0), None));
    }
}
