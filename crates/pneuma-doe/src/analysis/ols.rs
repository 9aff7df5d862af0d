//! Ordinary least squares by Householder QR, for the ANOVA tables.
//!
//! The model matrix `X` (n x p, intercept first) is factored as `X = QR`
//! without pivoting, so column order is the order of the sequential (type I)
//! sums of squares. The vector of *effects* `Q'y` then gives those sums
//! directly: the sequential SS of column `k` is `(Q'y)_k^2`, and the
//! residual SS is the sum of the squared effects beyond `p` (the approach of
//! R's `lm`/`anova`). A column whose `|R_kk|` is negligible next to its own
//! norm lies in the span of the columns before it and is reported as
//! collinear instead of producing garbage.

use nalgebra::{DMatrix, DVector};

/// Relative size of `|R_kk|` (to the column's norm) below which column `k`
/// counts as collinear with the earlier columns.
const COLLINEAR_RTOL: f64 = 1e-10;

/// A least-squares fit.
#[derive(Debug, Clone)]
pub(crate) struct Fit {
    /// Coefficients, one per column of `X`.
    pub coefficients: Vec<f64>,
    /// `Q'y` (length n): the first p are the per-column sequential effects.
    pub effects: Vec<f64>,
    /// Residual sum of squares.
    pub rss: f64,
    /// `(X'X)^-1`, which times the error mean square is the coefficients'
    /// covariance.
    pub xtx_inv: DMatrix<f64>,
}

/// Fits `y ~ X`. `Err(k)` if column `k` (0-based) is collinear with the
/// columns before it, or if there are fewer rows than columns (then `k` is
/// the first column that cannot be estimated).
pub(crate) fn fit(x: &DMatrix<f64>, y: &[f64]) -> Result<Fit, usize> {
    let (n, p) = x.shape();
    if n < p {
        return Err(n);
    }
    let qr = x.clone().qr();
    let r = qr.r();
    for k in 0..p {
        let norm = x.column(k).norm();
        if norm == 0.0 || r[(k, k)].abs() <= COLLINEAR_RTOL * norm {
            return Err(k);
        }
    }
    let mut qty = DVector::from_column_slice(y);
    qr.q_tr_mul(&mut qty);
    let effects: Vec<f64> = qty.iter().copied().collect();
    let rss = effects[p..].iter().map(|e| e * e).sum();
    let r_inv = r
        .solve_upper_triangular(&DMatrix::identity(p, p))
        .ok_or(p.saturating_sub(1))?;
    let coefficients = (&r_inv * qty.rows(0, p)).iter().copied().collect();
    let xtx_inv = &r_inv * r_inv.transpose();
    Ok(Fit {
        coefficients,
        effects,
        rss,
        xtx_inv,
    })
}

/// Builds a model matrix from an intercept column and the given columns.
pub(crate) fn with_intercept(n: usize, columns: &[Vec<f64>]) -> DMatrix<f64> {
    let p = 1 + columns.len();
    DMatrix::from_fn(n, p, |i, j| if j == 0 { 1.0 } else { columns[j - 1][i] })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_line() {
        let x = with_intercept(4, &[vec![0.0, 1.0, 2.0, 3.0]]);
        let f = fit(&x, &[1.0, 3.0, 5.0, 7.0]).unwrap();
        assert!((f.coefficients[0] - 1.0).abs() < 1e-12);
        assert!((f.coefficients[1] - 2.0).abs() < 1e-12);
        assert!(f.rss < 1e-20);
        // Var(slope) factor = 1 / sum (x - xbar)^2 = 1/5.
        assert!((f.xtx_inv[(1, 1)] - 0.2).abs() < 1e-12);
    }

    #[test]
    fn detects_collinearity() {
        let x = with_intercept(3, &[vec![1.0, 2.0, 3.0], vec![2.0, 4.0, 6.0]]);
        assert_eq!(fit(&x, &[1.0, 2.0, 2.0]).err(), Some(2));
        let x = with_intercept(3, &[vec![5.0, 5.0, 5.0]]);
        assert_eq!(fit(&x, &[1.0, 2.0, 2.0]).err(), Some(1));
        let x = with_intercept(1, &[vec![1.0]]);
        assert_eq!(fit(&x, &[1.0]).err(), Some(1));
    }
}
