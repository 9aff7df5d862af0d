//! Ordinary least squares by QR, for the ANOVA tables.
//!
//! The model matrix `X` (n x p, intercept first) is never stored: its rows
//! are rotated one at a time into the triangular factor `R` (p x p) by
//! Givens rotations, with the response alongside, so a fit of a 6,561-run
//! grid needs O(p^2) memory, not O(n p). There is no pivoting, so column
//! order is the order of the sequential (type I) sums of squares: the
//! rotated response `z = Q'y` (first p entries) gives them directly, the
//! sequential SS of column `k` being `z_k^2`, and the residual SS is the sum
//! of the squares left over in each row (the effects approach of R's
//! `lm`/`anova`). A column whose `|R_kk|` is negligible next to its own norm
//! lies in the span of the columns before it and is reported as collinear
//! instead of producing garbage.

use nalgebra::{DMatrix, DVector};

/// Relative size of `|R_kk|` (to the column's norm) below which column `k`
/// counts as collinear with the earlier columns.
const COLLINEAR_RTOL: f64 = 1e-10;

/// A least-squares fit.
#[derive(Debug, Clone)]
pub(crate) struct Fit {
    /// Coefficients, one per column of `X`.
    pub coefficients: Vec<f64>,
    /// The first p entries of `Q'y`: the per-column sequential effects.
    pub effects: Vec<f64>,
    /// Residual sum of squares.
    pub rss: f64,
    /// `(X'X)^-1`, which times the error mean square is the coefficients'
    /// covariance.
    pub xtx_inv: DMatrix<f64>,
}

/// The triangular factor of a least-squares problem: `R`, `z = (Q'y)[..p]`
/// and the residual sum of squares.
struct Triangular {
    r: DMatrix<f64>,
    z: Vec<f64>,
    rss: f64,
}

/// Rotates the rows of `X` (`row(i, x)` writes row `i`, length `p`) and `y`
/// into triangular form. `Err(k)` if column `k` (0-based) is collinear with
/// the columns before it, or if there are fewer rows than columns (then `k`
/// is the first column that cannot be estimated).
fn triangularise(
    p: usize,
    y: &[f64],
    row: impl Fn(usize, &mut [f64]),
) -> Result<Triangular, usize> {
    let n = y.len();
    if n < p {
        return Err(n);
    }
    let mut r = DMatrix::<f64>::zeros(p, p);
    let mut z = vec![0.0; p];
    let mut norm2 = vec![0.0; p];
    let mut x = vec![0.0; p];
    let mut rss = 0.0;
    for (i, &yi) in y.iter().enumerate() {
        row(i, &mut x);
        for (s, v) in norm2.iter_mut().zip(&x) {
            *s += v * v;
        }
        let mut rest = yi;
        for k in 0..p {
            if x[k] == 0.0 {
                continue;
            }
            // The rotation that zeroes x[k] against R[k][k]. (Design levels
            // and responses are far from overflow, so no `hypot`: it costs
            // several times more and this is the inner loop.)
            let h = (r[(k, k)] * r[(k, k)] + x[k] * x[k]).sqrt();
            let (c, s) = (r[(k, k)] / h, x[k] / h);
            r[(k, k)] = h;
            for j in k + 1..p {
                let (a, b) = (r[(k, j)], x[j]);
                r[(k, j)] = c * a + s * b;
                x[j] = c * b - s * a;
            }
            let zk = z[k];
            z[k] = c * zk + s * rest;
            rest = c * rest - s * zk;
        }
        rss += rest * rest;
    }
    for k in 0..p {
        let norm = norm2[k].sqrt();
        if norm == 0.0 || r[(k, k)].abs() <= COLLINEAR_RTOL * norm {
            return Err(k);
        }
    }
    Ok(Triangular { r, z, rss })
}

/// Fits `y ~ X` where `row(i, x)` writes row `i` of `X` (length `p`) into
/// `x`. Errors as [`triangularise`].
pub(crate) fn fit(p: usize, y: &[f64], row: impl Fn(usize, &mut [f64])) -> Result<Fit, usize> {
    let Triangular { r, z, rss } = triangularise(p, y, row)?;
    let r_inv = r
        .solve_upper_triangular(&DMatrix::identity(p, p))
        .ok_or(p.saturating_sub(1))?;
    let coefficients = (&r_inv * DVector::from_column_slice(&z))
        .iter()
        .copied()
        .collect();
    let xtx_inv = &r_inv * r_inv.transpose();
    Ok(Fit {
        coefficients,
        effects: z,
        rss,
        xtx_inv,
    })
}

/// The residual sum of squares of `y ~ X` alone (what a reduced model of
/// an ANOVA needs). Errors as [`triangularise`].
pub(crate) fn residual_ss(
    p: usize,
    y: &[f64],
    row: impl Fn(usize, &mut [f64]),
) -> Result<f64, usize> {
    triangularise(p, y, row).map(|t| t.rss)
}

/// Fits `y ~ 1 + columns` (`columns[j][i]`: column j at row i).
pub(crate) fn fit_columns(columns: &[Vec<f64>], y: &[f64]) -> Result<Fit, usize> {
    fit(1 + columns.len(), y, |i, x| {
        x[0] = 1.0;
        for (v, c) in x[1..].iter_mut().zip(columns) {
            *v = c[i];
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_line() {
        let f = fit_columns(&[vec![0.0, 1.0, 2.0, 3.0]], &[1.0, 3.0, 5.0, 7.0]).unwrap();
        assert!((f.coefficients[0] - 1.0).abs() < 1e-12);
        assert!((f.coefficients[1] - 2.0).abs() < 1e-12);
        assert!(f.rss < 1e-20);
        // Var(slope) factor = 1 / sum (x - xbar)^2 = 1/5.
        assert!((f.xtx_inv[(1, 1)] - 0.2).abs() < 1e-12);
    }

    #[test]
    fn detects_collinearity() {
        let cols = [vec![1.0, 2.0, 3.0], vec![2.0, 4.0, 6.0]];
        assert_eq!(fit_columns(&cols, &[1.0, 2.0, 2.0]).err(), Some(2));
        assert_eq!(
            fit_columns(&[vec![5.0, 5.0, 5.0]], &[1.0, 2.0, 2.0]).err(),
            Some(1)
        );
        assert_eq!(fit_columns(&[vec![1.0]], &[1.0]).err(), Some(1));
    }

    #[test]
    fn matches_the_normal_equations() {
        // A small well-conditioned problem solved directly: (X'X) b = X'y.
        let cols = [
            vec![1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 1.0],
            vec![0.5, -1.0, 2.0, 3.0, 0.0, 1.0, -2.0],
        ];
        let y = [1.0, 2.5, 2.0, 4.0, 3.5, 2.0, -1.0];
        let f = fit_columns(&cols, &y).unwrap();
        let x = DMatrix::from_fn(7, 3, |i, j| if j == 0 { 1.0 } else { cols[j - 1][i] });
        let yv = DVector::from_column_slice(&y);
        let xtx = x.transpose() * &x;
        let b = xtx.clone().lu().solve(&(x.transpose() * &yv)).unwrap();
        let resid = &yv - &x * &b;
        for k in 0..3 {
            assert!((f.coefficients[k] - b[k]).abs() < 1e-12, "{k}");
        }
        assert!((f.rss - resid.norm_squared()).abs() < 1e-12);
        let inv = xtx.try_inverse().unwrap();
        assert!((f.xtx_inv - inv).abs().max() < 1e-12);
        // The effects split the explained sum of squares.
        let explained: f64 = f.effects.iter().map(|e| e * e).sum();
        assert!((explained + f.rss - yv.norm_squared()).abs() < 1e-10);
    }
}
