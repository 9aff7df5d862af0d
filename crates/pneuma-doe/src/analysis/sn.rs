//! Taguchi signal-to-noise ratios, with Minitab's names and formulas.
//!
//! All logs are base 10 and `s` is the sample standard deviation (`n - 1`
//! denominator), as in Minitab's "Analyze Taguchi Design":
//!
//! | [`SnType`] | name | formula |
//! |---|---|---|
//! | `SmallerIsBetter` | `smaller-is-better` | `-10 log10(sum(y^2) / n)` |
//! | `LargerIsBetter` | `larger-is-better` | `-10 log10(sum(1/y^2) / n)` |
//! | `NominalIsBest` | `nominal-is-best` | `10 log10(ybar^2 / s^2)` (Minitab's default NB) |
//! | `NominalIsBestVariance` | `nominal-is-best-variance` | `-10 log10(s^2)` (Minitab's NB "std only") |
//! | `NominalIsBestAdjusted` | `nominal-is-best-adjusted` | `10 log10((ybar^2 - s^2/n) / s^2)` (Minitab's "use adjusted formula") |
//!
//! With one observation smaller-is-better is `-20 log10(y)`; the
//! nominal-is-best types need at least two.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::error::check_finite;
use super::AnalysisError;

/// Which signal-to-noise ratio to compute. Serialised in kebab case
/// (`"smaller-is-better"`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum SnType {
    /// `-10 log10(mean(y^2))`: for responses whose ideal is 0, such as a
    /// settling time.
    SmallerIsBetter,
    /// `-10 log10(mean(1/y^2))`.
    LargerIsBetter,
    /// `10 log10(ybar^2 / s^2)`, Minitab's default nominal-is-best.
    NominalIsBest,
    /// `-10 log10(s^2)`, nominal-is-best on the variance only.
    NominalIsBestVariance,
    /// `10 log10((ybar^2 - s^2/n) / s^2)`, Minitab's adjusted nominal-is-best.
    NominalIsBestAdjusted,
}

impl SnType {
    /// Every type, in the order of the table above.
    pub const ALL: [SnType; 5] = [
        SnType::SmallerIsBetter,
        SnType::LargerIsBetter,
        SnType::NominalIsBest,
        SnType::NominalIsBestVariance,
        SnType::NominalIsBestAdjusted,
    ];

    /// The kebab-case name, as in serde and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SnType::SmallerIsBetter => "smaller-is-better",
            SnType::LargerIsBetter => "larger-is-better",
            SnType::NominalIsBest => "nominal-is-best",
            SnType::NominalIsBestVariance => "nominal-is-best-variance",
            SnType::NominalIsBestAdjusted => "nominal-is-best-adjusted",
        }
    }

    /// The formula, for report headings.
    pub fn formula(self) -> &'static str {
        match self {
            SnType::SmallerIsBetter => "-10 log10(sum(y^2)/n)",
            SnType::LargerIsBetter => "-10 log10(sum(1/y^2)/n)",
            SnType::NominalIsBest => "10 log10(ybar^2/s^2)",
            SnType::NominalIsBestVariance => "-10 log10(s^2)",
            SnType::NominalIsBestAdjusted => "10 log10((ybar^2 - s^2/n)/s^2)",
        }
    }

    /// The fewest observations per trial the formula accepts.
    pub fn min_observations(self) -> usize {
        match self {
            SnType::SmallerIsBetter | SnType::LargerIsBetter => 1,
            _ => 2,
        }
    }
}

impl fmt::Display for SnType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SnType {
    type Err = AnalysisError;

    /// Accepts the kebab-case names in any case, with `_` or spaces for `-`,
    /// and the short forms `sib`, `lib`, `nib`, `nib-variance`, `nib-adjusted`
    /// (also `smaller`, `larger`, `nominal`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let key: String = s
            .trim()
            .chars()
            .map(|c| match c {
                '_' | ' ' => '-',
                c => c.to_ascii_lowercase(),
            })
            .collect();
        let ty = match key.as_str() {
            "smaller-is-better" | "sib" | "smaller" => SnType::SmallerIsBetter,
            "larger-is-better" | "lib" | "larger" => SnType::LargerIsBetter,
            "nominal-is-best" | "nib" | "nominal" => SnType::NominalIsBest,
            "nominal-is-best-variance" | "nib-variance" => SnType::NominalIsBestVariance,
            "nominal-is-best-adjusted" | "nib-adjusted" => SnType::NominalIsBestAdjusted,
            _ => {
                return Err(AnalysisError::UnknownSnType {
                    name: s.to_string(),
                    known: SnType::ALL.iter().map(|t| t.name().to_string()).collect(),
                })
            }
        };
        Ok(ty)
    }
}

/// `10 log10(arg)` after checking that `arg` is a positive finite number.
fn ten_log10(arg: f64, sn_type: SnType) -> Result<f64, AnalysisError> {
    if arg > 0.0 && arg.is_finite() {
        Ok(10.0 * arg.log10())
    } else {
        Err(AnalysisError::NonPositiveLogArgument {
            sn_type,
            argument: arg,
        })
    }
}

/// The S/N ratio of one trial's observations.
///
/// Errors: empty input, a non-finite value, fewer than
/// [`SnType::min_observations`] values, a zero value for larger-is-better,
/// zero variance where `s^2` divides, and a non-positive argument of the log.
pub fn sn_ratio(values: &[f64], sn_type: SnType) -> Result<f64, AnalysisError> {
    check_finite(values, "S/N ratio")?;
    let n = values.len();
    if n < sn_type.min_observations() {
        return Err(AnalysisError::TooFewObservations {
            what: format!("S/N {sn_type}"),
            needed: sn_type.min_observations(),
            found: n,
        });
    }
    let nf = n as f64;
    match sn_type {
        SnType::SmallerIsBetter => {
            let msq = values.iter().map(|y| y * y).sum::<f64>() / nf;
            ten_log10(msq, sn_type).map(|v| -v)
        }
        SnType::LargerIsBetter => {
            if let Some(i) = values.iter().position(|&y| y == 0.0) {
                return Err(AnalysisError::ZeroValue {
                    sn_type,
                    index: i + 1,
                });
            }
            let m = values.iter().map(|y| 1.0 / (y * y)).sum::<f64>() / nf;
            ten_log10(m, sn_type).map(|v| -v)
        }
        SnType::NominalIsBest | SnType::NominalIsBestVariance | SnType::NominalIsBestAdjusted => {
            let ybar = values.iter().sum::<f64>() / nf;
            let s2 = values.iter().map(|y| (y - ybar) * (y - ybar)).sum::<f64>() / (nf - 1.0);
            match sn_type {
                SnType::NominalIsBestVariance => ten_log10(s2, sn_type).map(|v| -v),
                _ if s2 == 0.0 => Err(AnalysisError::ZeroVariance { sn_type }),
                SnType::NominalIsBest => ten_log10(ybar * ybar / s2, sn_type),
                _ => ten_log10((ybar * ybar - s2 / nf) / s2, sn_type),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for t in SnType::ALL {
            assert_eq!(t.name().parse::<SnType>(), Ok(t));
            let json = serde_json::to_string(&t).unwrap();
            assert_eq!(json, format!("\"{}\"", t.name()));
            assert_eq!(serde_json::from_str::<SnType>(&json).unwrap(), t);
        }
        assert_eq!("Smaller_Is_Better".parse(), Ok(SnType::SmallerIsBetter));
        assert_eq!("NIB".parse(), Ok(SnType::NominalIsBest));
        assert!(matches!(
            "biggest".parse::<SnType>(),
            Err(AnalysisError::UnknownSnType { .. })
        ));
    }

    #[test]
    fn single_observation_forms() {
        let y = 2.4_f64;
        let sib = sn_ratio(&[y], SnType::SmallerIsBetter).unwrap();
        assert!((sib + 20.0 * y.log10()).abs() < 1e-12);
        let lib = sn_ratio(&[y], SnType::LargerIsBetter).unwrap();
        assert!((lib - 20.0 * y.log10()).abs() < 1e-12);
    }

    #[test]
    fn errors() {
        use AnalysisError as E;
        assert!(matches!(
            sn_ratio(&[], SnType::SmallerIsBetter),
            Err(E::Empty { .. })
        ));
        assert!(matches!(
            sn_ratio(&[1.0, f64::INFINITY], SnType::SmallerIsBetter),
            Err(E::NonFinite { index: 2, .. })
        ));
        for t in [
            SnType::NominalIsBest,
            SnType::NominalIsBestVariance,
            SnType::NominalIsBestAdjusted,
        ] {
            assert!(matches!(
                sn_ratio(&[1.0], t),
                Err(E::TooFewObservations {
                    needed: 2,
                    found: 1,
                    ..
                })
            ));
        }
        assert!(matches!(
            sn_ratio(&[0.0, 0.0], SnType::SmallerIsBetter),
            Err(E::NonPositiveLogArgument { .. })
        ));
        assert!(matches!(
            sn_ratio(&[1.0, 0.0], SnType::LargerIsBetter),
            Err(E::ZeroValue { index: 2, .. })
        ));
        assert!(matches!(
            sn_ratio(&[2.0, 2.0], SnType::NominalIsBestVariance),
            Err(E::NonPositiveLogArgument { .. })
        ));
        assert!(matches!(
            sn_ratio(&[2.0, 2.0], SnType::NominalIsBest),
            Err(E::ZeroVariance { .. })
        ));
        assert!(matches!(
            sn_ratio(&[-1.0, 1.0], SnType::NominalIsBest),
            Err(E::NonPositiveLogArgument { .. })
        ));
        // ybar^2 = 0.01 < s^2/n = 1.62/2: adjusted argument is negative.
        assert!(matches!(
            sn_ratio(&[-0.8, 1.0], SnType::NominalIsBestAdjusted),
            Err(E::NonPositiveLogArgument { .. })
        ));
    }
}
