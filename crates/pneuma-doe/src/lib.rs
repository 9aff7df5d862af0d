//! Designs of experiments and Taguchi-style statistics for pneuma.
//!
//! The entry points are re-exported here:
//!
//! * [`Study`]: a validated study file (design, `[base]`, factors, noise,
//!   response); [`sweep()`] runs it into an output folder ([`SweepOptions`])
//!   and gives a [`SweepResult`] (analysis.json is its serialisation);
//!   [`report::write_report`] writes its report.md.
//! * [`analyze()`] / [`analyze_with`]: the whole Taguchi analysis of one
//!   designed experiment ([`Analysis`]: S/N per run, response tables, the
//!   optimum and its prediction, ANOVA) from responses measured anywhere.
//! * [`Design`]: orthogonal arrays ([`design::orthogonal`]), full factorials,
//!   Latin hypercubes and user designs, all as a level matrix; [`SnType`]
//!   the S/N ratios.
//! * [`runner::run_indexed`]: the one ordered parallel runner, and
//!   [`runner::simulate_record`], used by every command that runs many
//!   simulations; [`files`] and [`record_log`] for their output folders.
//!
//! The modules below hold the rest: [`analysis`] is pure statistics on
//! numbers (nothing there runs a simulation), [`taguchi`] combines it into
//! one experiment's analysis.
//!
//! # Example: the paper's Table IV
//!
//! The seed paper's L9 (its Table III array) with its published settling
//! times, smaller-is-better: the S/N column of its Table IV and the optimum
//! of its Table V, at the precision printed there.
//!
//! ```
//! use pneuma_doe::{analyze, design::orthogonal, SnType};
//!
//! // Table IV: settling time (s) of each of the nine trials.
//! let settling = [2.4, 2.5, 2.6, 2.4, 2.2, 1.8, 1.5, 1.2, 1.4];
//! let runs: Vec<[f64; 1]> = settling.iter().map(|&t| [t]).collect();
//! let l9 = orthogonal::lookup("L9").unwrap();
//! let a = analyze(&l9, &["P1", "P2", "P3", "P4"], &runs, SnType::SmallerIsBetter).unwrap();
//!
//! // Table IV's S/N (dB), as printed.
//! let printed = [
//!     -7.60422, -7.9588, -8.29947, -7.60422, -6.84845, -5.10545, -3.52183, -1.58362, -2.92256,
//! ];
//! for (ours, paper) in a.sn.iter().zip(printed) {
//!     assert_eq!(format!("{ours:.5}"), format!("{paper:.5}"));
//! }
//! // Table V: P1's mean S/N per level (dB), and the best level of each factor.
//! let p1 = &a.response_table_sn.factors[0].level_means;
//! let p1: Vec<String> = p1.iter().map(|m| format!("{:.5}", m.unwrap())).collect();
//! assert_eq!(p1, ["-7.95416", "-6.51938", "-2.67600"]);
//! assert_eq!(a.optimum_levels, [3, 3, 1, 2]);
//! ```

#![deny(missing_docs)]

pub mod analysis;
pub mod base;
pub mod chunks;
pub mod columns;
pub mod design;
pub mod files;
pub mod order;
pub mod outcome;
mod packing;
pub mod record_log;
pub mod report;
pub(crate) mod responses;
pub mod runner;
pub mod store;
pub mod study;
pub mod sweep;
pub mod taguchi;
#[cfg(test)]
mod test_studies;
pub mod trajectories;

pub use analysis::SnType;
pub use design::Design;
pub use study::Study;
pub use sweep::{sweep, SweepError, SweepOptions, SweepResult};
pub use taguchi::{analyze, analyze_with, Analysis, AnalyzeOptions};
