//! Full factorial designs with mixed level counts.
//!
//! Run order is lexicographic with the **last factor varying fastest** (and
//! the first slowest), like an odometer: for level counts `[2, 3]` the runs
//! are `(1,1) (1,2) (1,3) (2,1) (2,2) (2,3)`. This is the same order as the
//! L4/L9 basic columns and as `itertools::product`.

use super::{Design, DesignError};

/// Largest number of runs [`full_factorial`] will build.
pub const MAX_FULL_FACTORIAL_RUNS: usize = 10_000_000;

/// All combinations of the factors' levels (1-based), last factor fastest.
///
/// Errors if there are no factors, a factor has 0 levels, or the product of
/// the level counts exceeds [`MAX_FULL_FACTORIAL_RUNS`].
pub fn full_factorial(level_counts: &[usize]) -> Result<Design, DesignError> {
    if level_counts.is_empty() {
        return Err(DesignError::EmptyDesign {
            runs: 0,
            factors: 0,
        });
    }
    if let Some((j, &l)) = level_counts.iter().enumerate().find(|(_, &l)| l == 0) {
        return Err(DesignError::BadLevelCount {
            factor: j + 1,
            levels: l,
        });
    }
    let too_many = || DesignError::TooManyRuns {
        level_counts: level_counts.to_vec(),
        limit: MAX_FULL_FACTORIAL_RUNS,
    };
    let runs = level_counts
        .iter()
        .try_fold(1usize, |acc, &l| acc.checked_mul(l))
        .ok_or_else(too_many)?;
    if runs > MAX_FULL_FACTORIAL_RUNS {
        return Err(too_many());
    }
    if let Some((j, &l)) = level_counts
        .iter()
        .enumerate()
        .find(|(_, &l)| l > super::matrix::MAX_LEVELS)
    {
        return Err(DesignError::TooManyLevels {
            factor: j + 1,
            levels: l,
            max: super::matrix::MAX_LEVELS,
        });
    }
    let dims: Vec<String> = level_counts.iter().map(usize::to_string).collect();
    Ok(Design::full_factorial_unchecked(
        format!("full factorial {}", dims.join("x")),
        level_counts.to_vec(),
        runs,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_order() {
        let d = full_factorial(&[2, 3]).unwrap();
        assert_eq!(d.n_runs(), 6);
        assert_eq!(
            d.to_rows(),
            [[1, 1], [1, 2], [1, 3], [2, 1], [2, 2], [2, 3]]
        );
        let d = full_factorial(&[3, 2, 4, 5]).unwrap();
        assert_eq!(d.n_runs(), 120);
        assert_eq!(d.level_counts(), [3, 2, 4, 5]);
        assert!(d.is_balanced() && d.is_orthogonal());
        let mut rows = d.to_rows();
        rows.dedup();
        assert_eq!(rows.len(), 120);
        assert_eq!(d.run(1).unwrap(), [1, 1, 1, 2]);
        assert_eq!(d.run(119).unwrap(), [3, 2, 4, 5]);
        assert_eq!(full_factorial(&[1]).unwrap().n_runs(), 1);
    }

    #[test]
    fn rejects_bad_input() {
        assert!(matches!(
            full_factorial(&[]),
            Err(DesignError::EmptyDesign { .. })
        ));
        assert!(matches!(
            full_factorial(&[3, 0]),
            Err(DesignError::BadLevelCount { factor: 2, .. })
        ));
        assert!(matches!(
            full_factorial(&[10; 8]),
            Err(DesignError::TooManyRuns { .. })
        ));
        // Computed cells equal the same design stored row by row.
        let d = full_factorial(&[2, 3, 2]).unwrap();
        let stored = Design::from_rows(d.name(), &d.to_rows(), d.level_counts().to_vec()).unwrap();
        assert_eq!(d, stored);
        assert_eq!(d.column(1).unwrap(), [1, 1, 2, 2, 3, 3, 1, 1, 2, 2, 3, 3]);
        assert_eq!(
            (d.level(11, 2), d.level(12, 0), d.run(12)),
            (Some(2), None, None)
        );
        assert!(matches!(
            full_factorial(&[usize::MAX, 2]),
            Err(DesignError::TooManyRuns { .. })
        ));
        // Cells are two bytes: more levels than that is refused, not wrapped.
        assert!(matches!(
            full_factorial(&[70_000, 1]),
            Err(DesignError::TooManyLevels {
                factor: 1,
                levels: 70_000,
                ..
            })
        ));
    }
}
