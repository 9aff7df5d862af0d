//! The TOML study file: what to vary, how, and what to measure.
//!
//! A study names a design, a `[base]` of parameter overrides (the same keys
//! as a `pneuma simulate` config), `[[factor]]`s that set parameter paths
//! at their levels, optional `[[noise]]` factors (an outer array: every run
//! is simulated at every noise condition) and a `[response]`. Validation
//! happens once, here; errors name the key and the reason.

mod axis_keys;
mod build;
mod file;
mod validate;

pub use file::{
    AnalysisSpec, FactorSpec, InteractionSpec, MissingPolicy, OneOrMany, ReferenceSpec,
    ResponseSpec, StudyFile, StudySection,
};

use crate::base::Base;
use crate::design;
use crate::design::Design;
use build::{
    build_design, build_layout, check_factors, lhs_points, lhs_settings, prefix_key, serde_error,
    settings_at,
};
use pneuma_core::config::ConfigError;
use pneuma_core::Params;
use rayon::prelude::*;
use toml::{Table, Value};

/// One parameter setting: a key path and its value.
pub type Setting = (String, f64);

/// One inner run of the design.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// 1-based run number.
    pub run: usize,
    /// 1-based level of each factor (None for sampled designs).
    pub levels: Vec<Option<usize>>,
    /// The parameter settings of the run (key path, SI value).
    pub settings: Vec<Setting>,
}

/// A validated study, ready to run.
///
/// The runs of a levelled design are not stored: [`Study::run_spec`] makes
/// each from its design row when it is needed, so a study's memory does not
/// grow with its number of runs beyond the design matrix itself.
#[derive(Debug, Clone)]
pub struct Study {
    /// The study file as read.
    pub file: StudyFile,
    /// The inner design (None for `lhs`).
    pub design: Option<Design>,
    /// The unit-cube points of a sampled (`lhs`) design, one row of
    /// `file.factors.len()` coordinates per run; empty for a levelled one.
    sampled_points: Vec<f64>,
    /// Each factor's parameter paths.
    factor_paths: Vec<Vec<String>>,
    /// Noise conditions (outer array: full factorial of the noise levels);
    /// one empty condition when there is no noise factor.
    pub noise_conditions: Vec<Vec<Setting>>,
    /// Every parameter path the factors set, in column order.
    pub parameter_paths: Vec<String>,
    /// The factors' array columns with the `[[interaction]]`s, when any
    /// is named.
    pub layout: Option<crate::analysis::Layout>,
    /// Metric names summed into the response.
    pub metrics: Vec<String>,
    /// The csv design's file, resolved against the study's folder.
    design_path: Option<std::path::PathBuf>,
    /// CRC-32 of that file as it was read.
    design_crc: Option<u32>,
    /// Base parameters: defaults + `[base]` + study overrides.
    base: Base,
    /// The runs' axis look-up hashes, when its reading made them, until a
    /// sweep takes them.
    axis_keys: axis_keys::AxisKeys,
}

pub(super) fn bad(
    key: impl Into<String>,
    value: impl Into<String>,
    reason: impl Into<String>,
) -> ConfigError {
    ConfigError::invalid(key, value, reason)
}

/// How a study's runs are validated: on this thread, or on the current
/// rayon pool (a large grid's runs are most of the time a study takes to
/// read, and the CLI reads it before anything else can run).
#[derive(Clone, Copy)]
enum Runs {
    OneByOne,
    InParallel,
}

/// The key tree of a study's TOML text.
fn parse_table(text: &str) -> Result<Table, ConfigError> {
    text.parse()
        .map_err(|e: toml::de::Error| ConfigError::Syntax(e.to_string().trim_end().to_string()))
}

impl Study {
    /// Parses and validates a study from TOML text. `dir` resolves a csv
    /// design's relative path.
    pub fn from_toml(text: &str, dir: &std::path::Path) -> Result<Study, ConfigError> {
        Self::from_table(parse_table(text)?, dir)
    }

    /// Reads a study file from disk: [`from_toml`](Self::from_toml), each
    /// run's parameters validated in parallel on the current rayon pool
    /// (the CLI's, set up before; the first invalid run is reported, as
    /// by a serial check).
    pub fn from_file(path: &std::path::Path) -> Result<Study, ConfigError> {
        let text = pneuma_core::input_file::read_text(path).map_err(|reason| ConfigError::Io {
            path: path.display().to_string(),
            reason,
        })?;
        let dir = path.parent().unwrap_or(std::path::Path::new("."));
        Self::checked(parse_table(&text)?, dir, Runs::InParallel)
    }

    /// Validates a study given as a key tree (TOML table, Python dict).
    pub fn from_table(table: Table, dir: &std::path::Path) -> Result<Study, ConfigError> {
        Self::checked(table, dir, Runs::OneByOne)
    }

    fn checked(table: Table, dir: &std::path::Path, runs: Runs) -> Result<Study, ConfigError> {
        let file: StudyFile = serde_path_to_error::deserialize(Value::Table(table))
            .map_err(|e| serde_error(e.path().to_string(), e.into_inner().to_string()))?;
        Self::from_file_struct(file, dir, runs)
    }

    fn from_file_struct(
        file: StudyFile,
        dir: &std::path::Path,
        runs: Runs,
    ) -> Result<Study, ConfigError> {
        check_study_name(&file.study.name)?;
        let base = validate::base_of(&file)?;
        let lhs = file.study.design.eq_ignore_ascii_case("lhs");
        validate::check_design_keys(&file.study, lhs)?;
        let factors = check_factors(&file.factors, "factor", lhs)?;
        let noise = check_factors(&file.noise, "noise", false)?;
        check_columns(&file)?;
        if file.factors.is_empty() {
            return Err(bad("factor", "[]", "a study needs at least one [[factor]]"));
        }
        validate::check_names_and_paths(&file, &factors, &noise)?;
        let level_counts: Vec<usize> = file.factors.iter().map(|f| f.levels.len()).collect();
        let (design, sampled_points) = if lhs {
            (None, lhs_points(&file)?)
        } else {
            (Some(build_design(&file, &level_counts, dir)?), Vec::new())
        };
        let run_count = design.as_ref().map_or(
            sampled_points.len() / file.factors.len().max(1),
            Design::n_runs,
        );
        let noise_conditions = validate::noise_conditions(&file, &noise)?;
        let metrics = validate::check_response(&file, run_count)?;
        check_analysable(&file, &metrics, noise_conditions.len(), !lhs)?;
        let parameter_paths = factors.iter().flatten().cloned().collect();
        let design_path = s_path(&file.study.path, dir);
        let layout = build_layout(&file)?;
        let study = Study {
            file,
            design,
            sampled_points,
            factor_paths: factors,
            design_crc: design_path
                .as_ref()
                .and_then(|p| pneuma_core::input_file::read_text(p).ok())
                .map(|t| crc32fast::hash(t.as_bytes())),
            design_path,
            noise_conditions,
            parameter_paths,
            layout,
            metrics,
            base,
            axis_keys: Default::default(),
        };
        // Every run's parameters must be valid before anything is simulated.
        let invalid = |r: usize| {
            let spec = study.run_spec(r)?;
            (0..study.noise_conditions.len()).find_map(|c| {
                let e = study.params(&spec, c).err()?;
                Some(prefix_key(e, &format!("run {r}")))
            })
        };
        let all = 1..=study.run_count();
        let first_invalid = match runs {
            Runs::OneByOne => all.into_iter().find_map(invalid),
            Runs::InParallel => match study.checked_axis_keys() {
                Some(keys) => {
                    let mut study = study;
                    study.axis_keys = axis_keys::AxisKeys::new(keys);
                    return Ok(study);
                }
                None => all.into_par_iter().find_map_first(invalid),
            },
        };
        match first_invalid {
            Some(e) => Err(e),
            None => Ok(study),
        }
    }

    /// The axis look-up hashes of every simulation (in parallel, on the
    /// current pool), each one's parameters made, and so validated, on the
    /// way; None when a run's parameters are invalid.
    fn checked_axis_keys(&self) -> Option<Vec<Option<[u64; 2]>>> {
        let per_run = self.noise_conditions.len().max(1);
        // Outer None: invalid parameters.
        let hash = |i: usize| -> Option<Option<[u64; 2]>> {
            let Some(spec) = self.run_spec(1 + i / per_run) else {
                return Some(None);
            };
            let p = self.params(&spec, i % per_run).ok()?;
            Some(pneuma_core::simulate::lookup_hashes(&p))
        };
        let all: Vec<Option<Option<[u64; 2]>>> = (0..self.run_count() * per_run)
            .into_par_iter()
            .map(hash)
            .collect();
        all.into_iter().collect()
    }

    /// The axis look-up hashes of the simulations of runs `todo`, as
    /// [`crate::runner::scheduled_cache`] makes them, when reading the
    /// study made them (taken: a second call gives None).
    pub(crate) fn take_axis_keys(
        &self,
        todo: std::ops::Range<usize>,
    ) -> Option<Vec<Option<[u64; 2]>>> {
        self.axis_keys
            .take(todo, self.noise_conditions.len().max(1))
    }

    /// The csv design's file (None for other designs).
    pub fn design_file(&self) -> Option<std::path::PathBuf> {
        self.design_path.clone()
    }

    /// CRC-32 of the csv design file's bytes (None for other designs): a
    /// resume compares it, since the study names only the file's path.
    pub fn design_checksum(&self) -> Option<u32> {
        self.design_crc
    }

    /// Number of inner runs.
    pub fn run_count(&self) -> usize {
        self.design.as_ref().map_or(
            self.sampled_points.len() / self.file.factors.len().max(1),
            Design::n_runs,
        )
    }

    /// Inner run `run` (1-based), None outside the design.
    pub fn run_spec(&self, run: usize) -> Option<RunSpec> {
        let i = run.checked_sub(1)?;
        match &self.design {
            Some(d) => d.run(i).map(|row| RunSpec {
                run,
                levels: row.iter().map(|&l| Some(l)).collect(),
                settings: settings_at(&self.file.factors, &self.factor_paths, &row),
            }),
            None => {
                let k = self.file.factors.len();
                self.sampled_points
                    .get(i * k..(i + 1) * k)
                    .map(|point| RunSpec {
                        run,
                        levels: vec![None; k],
                        settings: lhs_settings(&self.file.factors, &self.factor_paths, point),
                    })
            }
        }
    }

    /// Every inner run, in run order, made one at a time.
    pub fn run_specs(&self) -> impl Iterator<Item = RunSpec> + '_ {
        (1..=self.run_count()).filter_map(|r| self.run_spec(r))
    }

    /// The study's name.
    pub fn name(&self) -> &str {
        &self.file.study.name
    }

    /// Whether the response is a single time metric (censorable at t_end).
    pub fn response_is_time(&self) -> bool {
        matches!(self.metrics.as_slice(), [m] if pneuma_core::metric_info(m).is_some_and(|i| i.is_time()))
    }

    /// Horizon of the runs (s), used to censor time responses.
    pub fn t_end(&self) -> f64 {
        // Not a factor (see `build::check_factors`), so the base's holds
        // for every run.
        self.base.params().simulation.t_end
    }

    /// Relative tolerance of the base parameters.
    pub fn rtol(&self) -> f64 {
        self.base.params().simulation.rtol
    }

    /// Parameters of inner run `r` at noise condition `c`.
    pub fn params(&self, r: &RunSpec, c: usize) -> Result<Params, ConfigError> {
        self.params_with(&r.settings, c)
    }

    /// Parameters with the given factor settings at noise condition `c`.
    pub fn params_with(&self, settings: &[Setting], c: usize) -> Result<Params, ConfigError> {
        let noise = self
            .noise_conditions
            .get(c)
            .map(Vec::as_slice)
            .unwrap_or(&[]);
        self.base.params_with(settings.iter().chain(noise))
    }

    /// Settings of the factors at 1-based `levels` (for the confirmation run
    /// and the full grid).
    pub fn settings_at_levels(&self, levels: &[usize]) -> Vec<Setting> {
        settings_at(&self.file.factors, &self.factor_paths, levels)
    }
}

/// A csv design's path resolved against the study's folder.
fn s_path(path: &Option<String>, dir: &std::path::Path) -> Option<std::path::PathBuf> {
    path.as_ref().map(|p| dir.join(p))
}

/// Names that become file and folder names or table cells: no control
/// characters (a newline breaks runs.csv), no path separators, at most 255
/// bytes (a folder name's limit).
fn check_study_name(name: &str) -> Result<(), ConfigError> {
    let shown = pneuma_core::text::shorten(name);
    if name.trim().is_empty() {
        return Err(bad("study.name", "\"\"", "must not be empty"));
    }
    if name.chars().any(char::is_control) {
        return Err(bad(
            "study.name",
            shown,
            "must not contain control characters",
        ));
    }
    if name.len() > 255 {
        return Err(bad(
            "study.name",
            shown,
            format!("is {} bytes; a folder name has at most 255", name.len()),
        ));
    }
    if name.contains(['/', '\\']) || name.starts_with('.') {
        return Err(bad(
            "study.name",
            shown,
            "is used as a folder name: no slashes, no leading dot",
        ));
    }
    Ok(())
}

/// `column` places a factor on an orthogonal array's column: refused where
/// nothing would read it (full factorial, lhs, csv designs and noise).
fn check_columns(file: &StudyFile) -> Result<(), ConfigError> {
    let design = file.study.design.to_ascii_lowercase();
    let arrays = !matches!(design.as_str(), "full-factorial" | "lhs" | "csv");
    for (i, f) in file.factors.iter().enumerate() {
        if f.column.is_some() && !arrays {
            return Err(bad(
                format!("factor[{i}].column"),
                "",
                format!(
                    "only orthogonal arrays take columns (design is `{}`)",
                    file.study.design
                ),
            ));
        }
    }
    if let Some(i) = file.noise.iter().position(|f| f.column.is_some()) {
        return Err(bad(
            format!("noise[{i}].column"),
            "",
            "noise factors form a full-factorial outer array: they take no column",
        ));
    }
    Ok(())
}

/// Mistakes that would otherwise be found only after every run: an S/N
/// ratio that needs more observations than each run has, a 0/1 flag as a
/// response (its S/N is infinite at 0), a full-grid check too large to run.
fn check_analysable(
    file: &StudyFile,
    metrics: &[String],
    conditions: usize,
    levelled: bool,
) -> Result<(), ConfigError> {
    if !levelled {
        return Ok(());
    }
    let sn = file.response.sn;
    if sn.min_observations() > conditions {
        return Err(bad(
            "response.sn",
            sn.name(),
            format!(
                "needs at least {} observations per run; this study has {conditions} (add [[noise]] factors)",
                sn.min_observations()
            ),
        ));
    }
    if let Some(m) = metrics
        .iter()
        .find(|m| pneuma_core::metric_info(m).is_some_and(|i| i.is_flag()))
    {
        return Err(bad(
            "response.metric",
            m,
            "is a 0/1 flag: its S/N ratio is infinite where it is 0; use a continuous metric (or an lhs design, which has no S/N analysis)",
        ));
    }
    if file.study.check_full {
        let counts: Vec<usize> = file.factors.iter().map(|f| f.levels.len()).collect();
        design::full_factorial(&counts).map_err(|e| {
            bad(
                "study.check_full",
                "true",
                format!("the full grid cannot be run: {e}"),
            )
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// A 3 x 3 grid whose runs 4 and 6 have a rod side larger than the
    /// cap side (valid levels, invalid combinations).
    const STUDY: &str = r#"
[study]
name = "bad-runs"
design = "full-factorial"
t_end = 0.05
[[factor]]
name = "cap"
parameters = "cylinder_a.area_cap"
levels = [49e-5, 20e-5, 49e-5]
[[factor]]
name = "rod"
parameters = "cylinder_a.area_rod"
levels = [30e-5, 18e-5, 30e-5]
"#;

    #[test]
    fn the_first_invalid_run_is_named_whether_runs_are_checked_in_parallel_or_not() {
        let serial = Study::from_toml(STUDY, Path::new(".")).err().unwrap();
        let dir = std::env::temp_dir().join(format!("pneuma-bad-runs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.toml");
        std::fs::write(&path, STUDY).unwrap();
        for threads in [1, 2, 4] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let parallel = pool.install(|| Study::from_file(&path)).err().unwrap();
            assert_eq!(parallel.to_string(), serial.to_string(), "{threads}");
        }
        assert!(serial.to_string().contains("run 4"), "{serial}");
    }
}
