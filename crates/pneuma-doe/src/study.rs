//! The TOML study file: what to vary, how, and what to measure.
//!
//! A study names a design, a `[base]` of parameter overrides (the same keys
//! as a `pneuma simulate` config), `[[factor]]`s that set parameter paths
//! at their levels, optional `[[noise]]` factors (an outer array: every run
//! is simulated at every noise condition) and a `[response]`. Validation
//! happens once, here; errors name the key and the reason.

use crate::analysis::SnType;
use crate::design::{self, Design};
use pneuma_core::config::{self, ConfigError};
use pneuma_core::{Metrics, Params, Profile};
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

/// How the analysis treats a run without a response value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MissingPolicy {
    /// Time responses of runs that did not settle/move (or failed) count as
    /// t_end: a right-censored value, the conservative choice.
    #[default]
    Censor,
    /// Such runs are left out of the analysis.
    Exclude,
}

/// One value or a list (a factor may set several parameters at once).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany<T> {
    One(T),
    Many(Vec<T>),
}

impl<T: Clone> OneOrMany<T> {
    pub fn to_vec(&self) -> Vec<T> {
        match self {
            OneOrMany::One(v) => vec![v.clone()],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

/// `[study]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySection {
    pub name: String,
    /// `L4` ... `L27`, `full-factorial`, `lhs` or `csv`.
    pub design: String,
    /// `lhs`: number of samples.
    pub samples: Option<usize>,
    /// `lhs`: random seed.
    pub seed: Option<u64>,
    /// `csv`: path of the design file, relative to the study file.
    pub path: Option<String>,
    pub profile: Option<Profile>,
    /// Horizon (s); overrides `[base] simulation.t_end`.
    pub t_end: Option<f64>,
    /// Relative tolerance; overrides `[base] simulation.rtol`.
    pub rtol: Option<f64>,
    #[serde(default)]
    pub missing: MissingPolicy,
    /// Also run the full grid of the factors' levels and report the truth.
    #[serde(default)]
    pub check_full: bool,
}

/// `[[factor]]` or `[[noise]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FactorSpec {
    pub name: String,
    /// Parameter path(s) this factor sets, e.g. `cylinder_a.stroke`.
    #[serde(alias = "parameter")]
    pub parameters: OneOrMany<String>,
    /// Level values; with several parameters each level is a list.
    #[serde(default)]
    pub levels: Vec<OneOrMany<f64>>,
    /// Explicit 1-based column of the orthogonal array.
    pub column: Option<usize>,
    /// `lhs`: lower and upper bound per parameter.
    pub min: Option<OneOrMany<f64>>,
    pub max: Option<OneOrMany<f64>>,
}

/// `[response]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResponseSpec {
    /// A metric of a run, or a list of metrics that are summed
    /// (e.g. `["air_kg_a", "air_kg_b"]`).
    #[serde(default = "default_metric")]
    pub metric: OneOrMany<String>,
    #[serde(default = "default_sn")]
    pub sn: SnType,
}

fn default_metric() -> OneOrMany<String> {
    OneOrMany::One("settling_time".into())
}
fn default_sn() -> SnType {
    SnType::SmallerIsBetter
}

impl Default for ResponseSpec {
    fn default() -> Self {
        ResponseSpec {
            metric: default_metric(),
            sn: default_sn(),
        }
    }
}

/// `[reference]`: published responses to print beside ours (e.g. the
/// paper's Table IV), in run order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    pub source: String,
    pub response: Vec<f64>,
}

/// The study file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub study: StudySection,
    #[serde(default)]
    pub base: Table,
    #[serde(default, rename = "factor")]
    pub factors: Vec<FactorSpec>,
    #[serde(default, rename = "noise")]
    pub noise: Vec<FactorSpec>,
    #[serde(default)]
    pub response: ResponseSpec,
    pub reference: Option<ReferenceSpec>,
}

/// One parameter setting: a key path and its value.
pub type Setting = (String, f64);

/// One inner run of the design.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// 1-based run number.
    pub run: usize,
    /// 1-based level of each factor (None for sampled designs).
    pub levels: Vec<Option<usize>>,
    pub settings: Vec<Setting>,
}

/// A validated study, ready to run.
#[derive(Debug, Clone)]
pub struct Study {
    pub file: StudyFile,
    /// The inner design (None for `lhs`).
    pub design: Option<Design>,
    pub runs: Vec<RunSpec>,
    /// Noise conditions (outer array: full factorial of the noise levels);
    /// one empty condition when there is no noise factor.
    pub noise_conditions: Vec<Vec<Setting>>,
    /// Every parameter path the factors set, in column order.
    pub parameter_paths: Vec<String>,
    /// Metric names summed into the response.
    pub metrics: Vec<String>,
    /// Base parameters (defaults + `[base]` + study overrides) as a tree.
    base_tree: Table,
    /// The same, parsed and validated once.
    base_params: Params,
}

fn bad(key: impl Into<String>, value: impl Into<String>, reason: impl Into<String>) -> ConfigError {
    ConfigError::invalid(key, value, reason)
}

/// The names of the metrics a response may use.
pub fn metric_names() -> Vec<String> {
    match serde_json::to_value(Metrics::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// Value of a named metric: numbers as they are, flags as 0/1, None when
/// the metric has no value for this run.
pub fn metric_value(m: &Metrics, name: &str) -> Option<f64> {
    match serde_json::to_value(m).ok()?.get(name)? {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::Bool(b) => Some(f64::from(u8::from(*b))),
        _ => None,
    }
}

impl Study {
    /// Parses and validates a study from TOML text. `dir` resolves a csv
    /// design's relative path.
    pub fn from_toml(text: &str, dir: &std::path::Path) -> Result<Study, ConfigError> {
        let table: Table = text.parse().map_err(|e: toml::de::Error| {
            ConfigError::Syntax(e.to_string().trim_end().to_string())
        })?;
        Self::from_table(table, dir)
    }

    /// Reads a study file from disk.
    pub fn from_file(path: &std::path::Path) -> Result<Study, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_toml(&text, path.parent().unwrap_or(std::path::Path::new(".")))
    }

    /// Validates a study given as a key tree (TOML table, Python dict).
    pub fn from_table(table: Table, dir: &std::path::Path) -> Result<Study, ConfigError> {
        let file: StudyFile = serde_path_to_error::deserialize(Value::Table(table))
            .map_err(|e| serde_error(e.path().to_string(), e.into_inner().to_string()))?;
        Self::from_file_struct(file, dir)
    }

    fn from_file_struct(file: StudyFile, dir: &std::path::Path) -> Result<Study, ConfigError> {
        let s = &file.study;
        if s.name.trim().is_empty() {
            return Err(bad("study.name", "\"\"", "must not be empty"));
        }
        if s.name.contains(['/', '\\']) || s.name.starts_with('.') {
            return Err(bad(
                "study.name",
                &s.name,
                "is used as a folder name: no slashes, no leading dot",
            ));
        }
        // Base parameters: defaults + [base] + the study's overrides.
        let mut base = file.base.clone();
        if let Some(p) = s.profile {
            let v = match p {
                Profile::Paper => "paper",
                Profile::Physical => "physical",
            };
            base.insert("profile".into(), Value::String(v.into()));
        }
        for (key, v) in [("simulation.t_end", s.t_end), ("simulation.rtol", s.rtol)] {
            if let Some(v) = v {
                config::set_path(&mut base, key, Value::Float(v))?;
            }
        }
        let base_params = config::params_from_table(&base).map_err(|e| prefix_key(e, "base"))?;

        let lhs = s.design.eq_ignore_ascii_case("lhs");
        // Keys that the chosen design would ignore are mistakes, not no-ops.
        if !lhs && (s.samples.is_some() || s.seed.is_some()) {
            let key = if s.samples.is_some() {
                "study.samples"
            } else {
                "study.seed"
            };
            return Err(bad(
                key,
                "",
                format!("only an lhs design takes it (design is `{}`)", s.design),
            ));
        }
        if !s.design.eq_ignore_ascii_case("csv") && s.path.is_some() {
            return Err(bad(
                "study.path",
                "",
                format!("only a csv design takes it (design is `{}`)", s.design),
            ));
        }
        let factors = check_factors(&file.factors, "factor", lhs)?;
        let noise = check_factors(&file.noise, "noise", false)?;
        if file.factors.is_empty() {
            return Err(bad("factor", "[]", "a study needs at least one [[factor]]"));
        }
        let mut names: Vec<&str> = Vec::new();
        let mut paths: Vec<&str> = Vec::new();
        let label = |table: &str, i: usize| format!("{table}[{i}]");
        let labelled = (file.factors.iter().enumerate())
            .map(|(i, f)| (label("factor", i), f))
            .chain(
                file.noise
                    .iter()
                    .enumerate()
                    .map(|(i, f)| (label("noise", i), f)),
            );
        for ((label, f), ps) in labelled.zip(factors.iter().chain(&noise)) {
            if names.contains(&f.name.as_str()) {
                return Err(bad(
                    format!("{label}.name"),
                    &f.name,
                    "duplicate factor name",
                ));
            }
            names.push(&f.name);
            // Two factors setting one parameter: the later would silently win.
            for p in ps {
                if paths.contains(&p.as_str()) {
                    return Err(bad(
                        format!("{label}.parameters"),
                        p,
                        "this parameter is already set by another factor",
                    ));
                }
                paths.push(p);
            }
        }

        let level_counts: Vec<usize> = file.factors.iter().map(|f| f.levels.len()).collect();
        let (design, runs) = if lhs {
            (None, lhs_runs(&file, &factors)?)
        } else {
            let d = build_design(&file, &level_counts, dir)?;
            let runs = d
                .runs()
                .enumerate()
                .map(|(i, row)| RunSpec {
                    run: i + 1,
                    levels: row.iter().map(|&l| Some(l)).collect(),
                    settings: settings_at(&file.factors, &factors, row),
                })
                .collect();
            (Some(d), runs)
        };
        let noise_conditions = if file.noise.is_empty() {
            vec![Vec::new()]
        } else {
            let counts: Vec<usize> = file.noise.iter().map(|f| f.levels.len()).collect();
            let outer =
                design::full_factorial(&counts).map_err(|e| bad("noise", "", e.to_string()))?;
            outer
                .runs()
                .map(|row| settings_at(&file.noise, &noise, row))
                .collect()
        };
        let metrics = file.response.metric.to_vec();
        let known = metric_names();
        for m in &metrics {
            if !known.contains(m) {
                return Err(ConfigError::UnknownKey {
                    key: format!("response.metric = {m}"),
                    suggestion: known
                        .iter()
                        .min_by_key(|k| strsim::levenshtein(k, m))
                        .cloned(),
                });
            }
        }
        if let Some(r) = &file.reference {
            if r.response.len() != runs.len() {
                return Err(bad(
                    "reference.response",
                    format!("{} values", r.response.len()),
                    format!("the design has {} runs", runs.len()),
                ));
            }
        }
        let parameter_paths = factors.iter().flatten().cloned().collect();
        let study = Study {
            file,
            design,
            runs,
            noise_conditions,
            parameter_paths,
            metrics,
            base_tree: base,
            base_params,
        };
        // Every run's parameters must be valid before anything is simulated.
        for r in &study.runs {
            for c in 0..study.noise_conditions.len() {
                study
                    .params(r, c)
                    .map_err(|e| prefix_key(e, &format!("run {}", r.run)))?;
            }
        }
        Ok(study)
    }

    /// The study's name.
    pub fn name(&self) -> &str {
        &self.file.study.name
    }

    /// Horizon of the runs (s), used to censor time responses.
    pub fn t_end(&self) -> f64 {
        self.params(&self.runs[0], 0)
            .map(|p| p.simulation.t_end)
            .unwrap_or(5.0)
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
        // Numeric paths are set directly on a copy of the base (what every
        // validated factor sets); anything else goes through the key tree.
        let mut params = self.base_params.clone();
        let mut direct = true;
        for (path, v) in settings.iter().chain(noise) {
            direct &= params.set_number(path, *v)?;
        }
        if direct {
            params.validate()?;
            return Ok(params);
        }
        let mut tree = self.base_tree.clone();
        for (path, v) in settings.iter().chain(noise) {
            config::set_path(&mut tree, path, config::number_value(path, *v))?;
        }
        config::params_from_table(&tree)
    }

    /// Settings of the factors at 1-based `levels` (for the confirmation run
    /// and the full grid).
    pub fn settings_at_levels(&self, levels: &[usize]) -> Vec<Setting> {
        let paths: Vec<Vec<String>> = self
            .file
            .factors
            .iter()
            .map(|f| f.parameters.to_vec())
            .collect();
        settings_at(&self.file.factors, &paths, levels)
    }
}

/// A deserialisation error of the study file as a `ConfigError` that names
/// the full key path: serde's path already ends in an unknown field, and
/// stops at the table of a missing one.
fn serde_error(path: String, reason: String) -> ConfigError {
    let path = if path == "." { String::new() } else { path };
    let join = |field: &str| {
        if path.is_empty() {
            field.to_string()
        } else if path == field || path.ends_with(&format!(".{field}")) {
            path.clone()
        } else {
            format!("{path}.{field}")
        }
    };
    // Backquoted names: the field first, then the expected ones.
    let names: Vec<&str> = reason.split('`').skip(1).step_by(2).collect();
    if reason.starts_with("unknown field `") {
        let field = names.first().copied().unwrap_or("");
        let key = join(field);
        let parent = key.rsplit_once('.').map(|(p, _)| p);
        let suggestion = names
            .iter()
            .skip(1)
            .map(|c| (strsim::damerau_levenshtein(field, c), *c))
            .filter(|(d, c)| *d <= 3.max(c.len() / 3))
            .min()
            .map(|(_, c)| parent.map_or(c.to_string(), |p| format!("{p}.{c}")));
        return ConfigError::UnknownKey { key, suggestion };
    }
    if reason.starts_with("missing field `") {
        let field = names.first().copied().unwrap_or("");
        return ConfigError::WrongType {
            key: join(field),
            reason: "is required but missing".into(),
        };
    }
    let key = if path.is_empty() {
        "(top level)".into()
    } else {
        path
    };
    ConfigError::WrongType { key, reason }
}

fn prefix_key(e: ConfigError, prefix: &str) -> ConfigError {
    match e {
        ConfigError::Invalid { key, value, reason } => ConfigError::Invalid {
            key: format!("{prefix}: {key}"),
            value,
            reason,
        },
        ConfigError::UnknownKey { key, suggestion } => ConfigError::UnknownKey {
            key: format!("{prefix}.{key}"),
            suggestion,
        },
        ConfigError::WrongType { key, reason } => ConfigError::WrongType {
            key: format!("{prefix}.{key}"),
            reason,
        },
        other => other,
    }
}

/// Checks names, paths and level shapes; returns each factor's paths.
fn check_factors(
    factors: &[FactorSpec],
    table: &str,
    sampled: bool,
) -> Result<Vec<Vec<String>>, ConfigError> {
    let mut out = Vec::new();
    for (i, f) in factors.iter().enumerate() {
        let key = |k: &str| format!("{table}[{i}].{k}");
        if f.name.trim().is_empty() {
            return Err(bad(key("name"), "\"\"", "must not be empty"));
        }
        let paths = f.parameters.to_vec();
        if paths.is_empty() {
            return Err(bad(
                key("parameters"),
                "[]",
                "a factor must set at least one parameter",
            ));
        }
        for p in &paths {
            config::is_parameter_path(p).map_err(|e| match e {
                ConfigError::UnknownKey { suggestion, .. } => ConfigError::UnknownKey {
                    key: format!("{} = {p} (no such parameter)", key("parameters")),
                    suggestion,
                },
                ConfigError::WrongType { reason, .. } => bad(key("parameters"), p, reason),
                other => other,
            })?;
            if p == "profile"
                || p.starts_with("options.")
                || p == "simulation.method"
                || p == "simulation.band_centre"
            {
                return Err(bad(key("parameters"), p, "is not a numeric parameter"));
            }
        }
        if sampled && !f.levels.is_empty() && f.min.is_some() && f.max.is_some() {
            return Err(bad(
                key("levels"),
                "",
                "an lhs factor is sampled between `min` and `max`, not at levels",
            ));
        }
        if !sampled && (f.min.is_some() || f.max.is_some()) {
            return Err(bad(
                key("min"),
                "",
                "only lhs factors take `min` and `max`; give `levels`",
            ));
        }
        if sampled {
            let (lo, hi) = match (&f.min, &f.max) {
                (Some(a), Some(b)) => (a.to_vec(), b.to_vec()),
                _ => {
                    return Err(bad(
                        key("min"),
                        "",
                        "an lhs factor needs `min` and `max` (it is sampled, not levelled)",
                    ))
                }
            };
            if lo.len() != paths.len() || hi.len() != paths.len() {
                return Err(bad(
                    key("min"),
                    format!("{lo:?}"),
                    format!("needs one bound per parameter ({})", paths.len()),
                ));
            }
            if lo.iter().chain(&hi).any(|v| !v.is_finite())
                || lo.iter().zip(&hi).any(|(a, b)| a > b)
            {
                return Err(bad(
                    key("max"),
                    format!("{hi:?}"),
                    "bounds must be finite with min <= max",
                ));
            }
        } else {
            if f.levels.is_empty() {
                return Err(bad(
                    key("levels"),
                    "[]",
                    "a factor needs at least one level",
                ));
            }
            for (l, lv) in f.levels.iter().enumerate() {
                let vals = lv.to_vec();
                if vals.len() != paths.len() {
                    return Err(bad(
                        format!("{}[{l}]", key("levels")),
                        format!("{vals:?}"),
                        format!("needs {} value(s), one per parameter", paths.len()),
                    ));
                }
                if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
                    return Err(bad(
                        format!("{}[{l}]", key("levels")),
                        v.to_string(),
                        "must be a finite number",
                    ));
                }
            }
        }
        out.push(paths);
    }
    Ok(out)
}

fn settings_at(factors: &[FactorSpec], paths: &[Vec<String>], levels: &[usize]) -> Vec<Setting> {
    let mut out = Vec::new();
    for ((f, ps), &l) in factors.iter().zip(paths).zip(levels) {
        let vals = f.levels[l - 1].to_vec();
        out.extend(ps.iter().cloned().zip(vals));
    }
    out
}

fn build_design(
    file: &StudyFile,
    level_counts: &[usize],
    dir: &std::path::Path,
) -> Result<Design, ConfigError> {
    let s = &file.study;
    let to_err = |e: design::DesignError| bad("study.design", &s.design, e.to_string());
    let d = s.design.to_ascii_lowercase();
    if d == "full-factorial" {
        return design::full_factorial(level_counts).map_err(to_err);
    }
    if d == "csv" {
        let path = s
            .path
            .as_ref()
            .ok_or_else(|| bad("study.path", "", "a csv design needs `path`"))?;
        let full = dir.join(path);
        let text =
            std::fs::read_to_string(&full).map_err(|e| bad("study.path", path, e.to_string()))?;
        let csv =
            design::read_csv_design(&text).map_err(|e| bad("study.path", path, e.to_string()))?;
        let d = csv.design;
        if d.n_factors() != level_counts.len() {
            return Err(bad(
                "study.path",
                path,
                format!(
                    "has {} columns for {} factors",
                    d.n_factors(),
                    level_counts.len()
                ),
            ));
        }
        for (j, (&have, &want)) in d.level_counts().iter().zip(level_counts).enumerate() {
            if have > want {
                return Err(bad(
                    "study.path",
                    path,
                    format!(
                        "column {} uses level {have} but factor has {want} levels",
                        j + 1
                    ),
                ));
            }
        }
        return Ok(d);
    }
    let array = design::orthogonal::lookup(&s.design).map_err(to_err)?;
    let explicit: Option<Vec<usize>> = if file.factors.iter().any(|f| f.column.is_some()) {
        Some(
            file.factors
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    f.column.ok_or_else(|| {
                        bad(
                            format!("factor[{i}].column"),
                            "",
                            "give a column for every factor or for none",
                        )
                    })
                })
                .collect::<Result<_, _>>()?,
        )
    } else {
        None
    };
    array
        .assign(level_counts.len(), level_counts, explicit.as_deref())
        .map_err(to_err)
}

/// Most samples of an `lhs` design (every run is validated and stored).
pub const MAX_LHS_SAMPLES: usize = 1_000_000;

fn lhs_runs(file: &StudyFile, paths: &[Vec<String>]) -> Result<Vec<RunSpec>, ConfigError> {
    let s = &file.study;
    let n = s
        .samples
        .filter(|&n| n > 0)
        .ok_or_else(|| bad("study.samples", "", "an lhs design needs samples >= 1"))?;
    if n > MAX_LHS_SAMPLES {
        return Err(bad(
            "study.samples",
            n.to_string(),
            format!("an lhs design takes at most {MAX_LHS_SAMPLES} samples"),
        ));
    }
    let seed = s.seed.unwrap_or(0);
    let u = design::latin_hypercube(n, file.factors.len(), seed)
        .map_err(|e| bad("study.samples", n.to_string(), e.to_string()))?;
    Ok(u.iter()
        .enumerate()
        .map(|(i, point)| {
            let mut settings = Vec::new();
            for ((f, ps), &x) in file.factors.iter().zip(paths).zip(point) {
                let (lo, hi) = (
                    f.min.as_ref().map(|v| v.to_vec()).unwrap_or_default(),
                    f.max.as_ref().map(|v| v.to_vec()).unwrap_or_default(),
                );
                for (k, p) in ps.iter().enumerate() {
                    settings.push((p.clone(), lo[k] + x * (hi[k] - lo[k])));
                }
            }
            RunSpec {
                run: i + 1,
                levels: vec![None; file.factors.len()],
                settings,
            }
        })
        .collect())
}
