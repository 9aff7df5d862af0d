//! Errors raised by the statistics.

use thiserror::Error;

use super::SnType;

/// Why a statistic could not be computed. Indices in messages are 1-based.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum AnalysisError {
    /// No values were given.
    #[error("no values given for {what}")]
    Empty {
        /// What was being computed or read.
        what: String,
    },

    /// A value is NaN or infinite.
    #[error("value {index} of {what} is {value:e}: too large to analyse (sums of its squares overflow); at most {MAX_MAGNITUDE:e} in magnitude")]
    TooLarge {
        /// What was being computed or read.
        what: String,
        /// The value's 1-based position.
        index: usize,
        /// The offending value.
        value: f64,
    },
    #[error("value {index} of {what} is not finite ({value})")]
    /// A value is NaN or infinite.
    NonFinite {
        /// What was being computed or read.
        what: String,
        /// The value's 1-based position.
        index: usize,
        /// The offending value.
        value: f64,
    },

    /// Fewer observations than the statistic needs.
    #[error("{what} needs at least {needed} observations, got {found}")]
    TooFewObservations {
        /// What was being computed or read.
        what: String,
        /// How many are needed.
        needed: usize,
        /// How many were given.
        found: usize,
    },

    /// The argument of a logarithm is zero or negative.
    #[error("S/N {sn_type}: the argument of log10 is {argument}, not positive")]
    NonPositiveLogArgument {
        /// The S/N type.
        sn_type: SnType,
        /// The argument of log10.
        argument: f64,
    },

    /// Larger-is-better S/N needs every value non-zero (it uses `1/y^2`).
    #[error("S/N {sn_type}: value {index} is 0, but 1/y^2 is needed")]
    ZeroValue {
        /// The S/N type.
        sn_type: SnType,
        /// The value's 1-based position.
        index: usize,
    },

    /// The sample variance is 0, so `ybar^2 / s^2` has no value.
    #[error("S/N {sn_type}: the replicates have zero variance")]
    ZeroVariance {
        /// The S/N type.
        sn_type: SnType,
    },

    /// One run's S/N has no value (see `reason`); the run is 1-based, in
    /// the order the responses were given.
    #[error("run {run}: {reason}")]
    RunSn {
        /// The 1-based run.
        run: usize,
        /// Why its S/N has no value.
        reason: Box<AnalysisError>,
    },

    /// Two inputs that must have the same length do not.
    #[error("{what}: expected {expected} values, got {found}")]
    LengthMismatch {
        /// What was being computed or read.
        what: String,
        /// How many were expected.
        expected: usize,
        /// How many were given.
        found: usize,
    },

    /// An S/N type name was not recognised.
    #[error("unknown S/N type {name:?}; expected one of: {}", known.join(", "))]
    UnknownSnType {
        /// The name as given.
        name: String,
        /// The names that are known.
        known: Vec<String>,
    },

    /// A factor name is not one of the table's factors.
    #[error("unknown factor {name:?}")]
    UnknownFactor {
        /// The name as given.
        name: String,
    },

    /// A level is outside the factor's levels, or no run has that level.
    #[error("factor {factor:?} has no data at level {level}")]
    NoDataAtLevel {
        /// The factor (1-based where a number).
        factor: String,
        /// The level (1-based).
        level: usize,
    },

    /// A model term is a linear combination of earlier terms (or there are
    /// fewer runs than coefficients).
    #[error("model term {term:?} is collinear with the terms before it; it cannot be estimated")]
    RankDeficient {
        /// The model term.
        term: String,
    },

    /// More factors were asked to be pooled than can be.
    #[error("cannot pool {requested} factors: the model has {available}")]
    PoolTooMany {
        /// How many were asked for.
        requested: usize,
        /// How many there are.
        available: usize,
    },
}

/// The largest magnitude analysed: squares and their sums stay finite.
pub const MAX_MAGNITUDE: f64 = 1e150;

/// Checks that `values` is non-empty, all finite and of a magnitude whose
/// sums of squares stay finite.
pub(crate) fn check_finite(values: &[f64], what: &str) -> Result<(), AnalysisError> {
    if values.is_empty() {
        return Err(AnalysisError::Empty { what: what.into() });
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(AnalysisError::NonFinite {
            what: what.into(),
            index: i + 1,
            value: values[i],
        }),
        None => match values.iter().position(|v| v.abs() > MAX_MAGNITUDE) {
            Some(i) => Err(AnalysisError::TooLarge {
                what: what.into(),
                index: i + 1,
                value: values[i],
            }),
            None => Ok(()),
        },
    }
}
