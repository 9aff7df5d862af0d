//! Errors raised while building, reading or assigning designs.

use thiserror::Error;

/// Why a design could not be built, read or assigned.
///
/// Row and column numbers in messages are 1-based, as a user sees them in a
/// table or a CSV file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum DesignError {
    /// No orthogonal array has this name.
    #[error("unknown orthogonal array {name:?}; known arrays: {}", known.join(", "))]
    UnknownArray { name: String, known: Vec<String> },

    /// A design needs at least one run and one factor.
    #[error("a design needs at least one run and one factor (got {runs} runs, {factors} factors)")]
    EmptyDesign { runs: usize, factors: usize },

    /// The flat level matrix does not have `runs * factors` cells.
    #[error("design row {row} has {found} cells, expected {expected}")]
    RaggedRow {
        row: usize,
        expected: usize,
        found: usize,
    },

    /// A factor has fewer than 1 level.
    #[error("factor {factor} has {levels} levels; at least 1 is needed")]
    BadLevelCount { factor: usize, levels: usize },

    /// A factor has more levels than a design cell can hold.
    #[error("factor {factor} has {levels} levels; at most {max} are supported")]
    TooManyLevels {
        factor: usize,
        levels: usize,
        max: usize,
    },

    /// A cell holds a level outside `1..=levels`.
    #[error("run {run}, factor {factor}: level {level} is outside 1..={levels}")]
    LevelOutOfRange {
        run: usize,
        factor: usize,
        level: usize,
        levels: usize,
    },

    /// `assign` was given a level-count list whose length is not `n_factors`.
    #[error("{n_factors} factors but {found} level counts were given")]
    LevelCountsLength { n_factors: usize, found: usize },

    /// More factors than the array has columns.
    #[error("{factors} factors do not fit in {array}, which has {columns} columns")]
    TooManyFactors {
        array: String,
        factors: usize,
        columns: usize,
    },

    /// No unused column of the required level count is left for a factor.
    #[error(
        "factor {factor} has {levels} levels but {array} has no unused {levels}-level column left"
    )]
    NoColumnForFactor {
        array: String,
        factor: usize,
        levels: usize,
    },

    /// The explicit column list does not have one entry per factor.
    #[error("{n_factors} factors but {found} explicit columns were given")]
    ExplicitColumnsLength { n_factors: usize, found: usize },

    /// An explicit column number is not a column of the array.
    #[error("column {column} does not exist in {array}, which has columns 1..={columns}")]
    ColumnOutOfRange {
        array: String,
        column: usize,
        columns: usize,
    },

    /// An explicit column has a different level count from its factor.
    #[error("factor {factor} has {factor_levels} levels but column {column} of {array} has {column_levels}")]
    WrongLevelCount {
        array: String,
        factor: usize,
        column: usize,
        factor_levels: usize,
        column_levels: usize,
    },

    /// The same column was given for two factors.
    #[error("column {column} is assigned to both factor {first} and factor {second}")]
    DuplicateColumn {
        column: usize,
        first: usize,
        second: usize,
    },

    /// A full factorial would have more runs than allowed.
    #[error("a full factorial with level counts {level_counts:?} has more than {limit} runs")]
    TooManyRuns {
        level_counts: Vec<usize>,
        limit: usize,
    },

    /// A Latin hypercube needs at least one sample and one dimension.
    #[error("a Latin hypercube needs samples >= 1 and dims >= 1 (got {samples} x {dims})")]
    EmptyHypercube { samples: usize, dims: usize },

    /// The CSV text could not be parsed as CSV at all.
    #[error("CSV design, line {line}: {message}")]
    CsvSyntax { line: usize, message: String },

    /// The CSV text has no header or no data rows.
    #[error("CSV design: {0}")]
    CsvEmpty(String),

    /// A header cell is empty or repeats an earlier name.
    #[error("CSV design header, column {column}: {reason}")]
    CsvHeader { column: usize, reason: String },

    /// A data row has a different number of cells from the header.
    #[error("CSV design row {row}: {found} cells, but the header names {expected} factors")]
    CsvRagged {
        row: usize,
        expected: usize,
        found: usize,
    },

    /// A cell is not a positive integer level index.
    #[error("CSV design row {row}, column {column} ({name:?}): {reason} (cell {value:?})")]
    CsvCell {
        row: usize,
        column: usize,
        name: String,
        value: String,
        reason: String,
    },
}
