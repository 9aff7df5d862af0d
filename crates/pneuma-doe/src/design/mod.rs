//! Experimental designs: what to run.
//!
//! Every generator returns a [`Design`], a `runs x factors` matrix of
//! **1-based** level indices with the level count of each column.
//!
//! * [`orthogonal`]: Taguchi's standard orthogonal arrays (L4 ... L27) by name,
//!   and [`Design::assign`] to pick columns for a study's factors.
//! * [`full_factorial()`]: all level combinations, last factor fastest.
//! * [`latin_hypercube()`]: a seeded, stratified sample of the unit cube.
//! * [`read_csv_design()`]: a user's own design from CSV.

pub mod csv_design;
mod error;
pub mod full_factorial;
pub mod lhs;
mod matrix;
mod oa_tables;
pub mod orthogonal;

pub use csv_design::{read_csv_design, CsvDesign};
pub use error::DesignError;
pub use full_factorial::{full_factorial, MAX_FULL_FACTORIAL_RUNS};
pub use lhs::latin_hypercube;
pub use matrix::Design;
pub use orthogonal::OrthogonalArray;

#[cfg(test)]
mod assign_tests {
    use super::*;

    #[test]
    fn default_assignment_takes_first_matching_columns() {
        let l18 = orthogonal::lookup("L18").unwrap();
        let d = l18.assign(3, &[3, 2, 3], None).unwrap();
        assert_eq!(d.level_counts(), [3, 2, 3]);
        assert_eq!(d.column(0), l18.column(1));
        assert_eq!(d.column(1), l18.column(0));
        assert_eq!(d.column(2), l18.column(2));
        assert!(d.is_orthogonal());
        let l9 = orthogonal::lookup("L9").unwrap();
        assert_eq!(l9.assign(4, &[3; 4], None).unwrap().to_rows(), l9.to_rows());
    }

    #[test]
    fn explicit_columns_are_one_based() {
        let l8 = orthogonal::lookup("L8").unwrap();
        let d = l8.assign(3, &[2, 2, 2], Some(&[1, 2, 4])).unwrap();
        assert_eq!(d.column(2), l8.column(3));
        assert!(d.is_orthogonal());
    }

    #[test]
    fn rejections() {
        let l9 = orthogonal::lookup("L9").unwrap();
        assert!(matches!(
            l9.assign(5, &[3; 5], None),
            Err(DesignError::TooManyFactors {
                factors: 5,
                columns: 4,
                ..
            })
        ));
        assert!(matches!(
            l9.assign(2, &[3, 2], None),
            Err(DesignError::NoColumnForFactor {
                factor: 2,
                levels: 2,
                ..
            })
        ));
        assert!(matches!(
            l9.assign(2, &[3, 3], Some(&[1, 1])),
            Err(DesignError::DuplicateColumn {
                column: 1,
                first: 1,
                second: 2
            })
        ));
        assert!(matches!(
            l9.assign(2, &[3, 3], Some(&[1, 5])),
            Err(DesignError::ColumnOutOfRange { column: 5, .. })
        ));
        assert!(matches!(
            l9.assign(2, &[3, 3], Some(&[0, 2])),
            Err(DesignError::ColumnOutOfRange { column: 0, .. })
        ));
        let l18 = orthogonal::lookup("L18").unwrap();
        assert!(matches!(
            l18.assign(1, &[3], Some(&[1])),
            Err(DesignError::WrongLevelCount {
                column: 1,
                factor_levels: 3,
                column_levels: 2,
                ..
            })
        ));
        assert!(matches!(
            l9.assign(2, &[3], None),
            Err(DesignError::LevelCountsLength { .. })
        ));
        assert!(matches!(
            l9.assign(2, &[3, 3], Some(&[1])),
            Err(DesignError::ExplicitColumnsLength { .. })
        ));
        let msg = l9
            .assign(2, &[3, 3], Some(&[2, 2]))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("column 2") && msg.contains("factor 1") && msg.contains("factor 2"));
    }

    #[test]
    fn design_validation() {
        assert!(matches!(
            Design::from_rows("x", &[vec![1, 2], vec![1]], vec![2, 2]),
            Err(DesignError::RaggedRow { row: 2, .. })
        ));
        assert!(matches!(
            Design::from_rows("x", &[vec![1, 3]], vec![2, 2]),
            Err(DesignError::LevelOutOfRange {
                run: 1,
                factor: 2,
                level: 3,
                ..
            })
        ));
        assert!(matches!(
            Design::from_rows("x", &[], vec![2]),
            Err(DesignError::EmptyDesign { .. })
        ));
        let d = Design::from_rows("x", &[vec![1, 2], vec![2, 1]], vec![2, 2]).unwrap();
        assert_eq!(d.column(5), None);
        assert_eq!(d.run(2), None);
        assert_eq!(d.level(1, 0), Some(2));
        assert_eq!(d.level_frequencies(0), [1, 1]);
        assert_eq!(d.column_levels(1).collect::<Vec<_>>(), [2, 1]);
        assert_eq!(d.column_levels(2).count(), 0);
        assert_eq!(d.level(0, 2), None);
        // More levels than a two-byte cell holds are refused.
        assert!(matches!(
            Design::from_rows("x", &[vec![1]], vec![70_000]),
            Err(DesignError::TooManyLevels { factor: 1, .. })
        ));
    }
}
