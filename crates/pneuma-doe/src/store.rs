//! runs.csv: written one complete run at a time and flushed, read back on
//! `--resume` (a torn last line from a hard kill is dropped), and the copy
//! of the study that a resume must match.

use crate::files::{free_apart, hold, sync_in_background, Staged, Syncing};
use crate::responses::{response, run_sn};
use crate::runner::{RunRecord, SimRecord, Status};
use crate::study::Study;
use pneuma_core::metric_table::{metric_names, METRICS};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Whether a resume verifies the cells that the analysis keys derive from
/// the metrics (response, treatment, S/N), or makes them anew because only
/// those keys changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Derived {
    /// Verify the derived cells (the study is unchanged).
    Verify,
    /// Make them anew (only analysis keys changed).
    Remake,
}

/// How a study compares with the copy of the study its runs were made by.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum CopyCheck {
    /// Nothing changed.
    Same,
    /// Only keys that decide the analysis changed (`response.sn`,
    /// `study.missing`, `[reference]`, `[analysis]`, `[[interaction]]`):
    /// the stored runs are re-analysed, not refused.
    AnalysisOnly(Vec<String>),
}

/// Keys whose change leaves every simulation as it was.
const ANALYSIS_KEYS: [&str; 5] = [
    "response.sn",
    "study.missing",
    "reference",
    "analysis",
    "interaction",
];

fn is_analysis_key(key: &str) -> bool {
    ANALYSIS_KEYS.iter().any(|a| {
        key == *a || key.starts_with(&format!("{a}.")) || key.starts_with(&format!("{a}["))
    })
}

/// Writes runs.csv anew (atomically) from its own complete runs, with every
/// derived cell (response, treatment, S/N) made by the study as it is now,
/// after a change of analysis keys only. The runs are read back one at a
/// time and streamed to the temporary file, each handed to `each` once it is
/// written, so memory does not grow with the number of runs. Returns the new
/// file's length.
pub(crate) fn rewrite_runs(
    path: &Path,
    study: &Study,
    mut each: impl FnMut(&RunRecord),
) -> Result<u64, StoreError> {
    // The reading side's error (a refused row) is kept apart from the
    // writing side's, which write_atomic reports as I/O.
    let mut refused = None;
    let written = crate::files::write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(header(study)).map_err(io::Error::other)?;
        let mut write_error = None;
        let read = read_existing(path, study, Derived::Remake, |rec| {
            if write_error.is_some() {
                return;
            }
            match rows(study, &rec)
                .iter()
                .try_for_each(|row| out.write_record(row))
            {
                Ok(()) => each(&rec),
                Err(e) => write_error = Some(io::Error::other(e)),
            }
        });
        if let Some(e) = write_error {
            return Err(e);
        }
        if let Err(e) = read {
            refused = Some(e);
            return Err(io::Error::other("runs.csv was refused"));
        }
        out.flush()
    });
    if let Some(e) = refused {
        return Err(e);
    }
    written.map_err(|e| StoreError::Io {
        path: path.display().to_string(),
        source: io::Error::other(e.to_string()),
    })?;
    Ok(std::fs::metadata(path).map_err(io_err(path))?.len())
}

/// Errors of the run store.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    #[error("{path}: {source}")]
    /// Reading or writing a file failed.
    Io {
        /// The file.
        path: String,
        /// The operating system's error.
        source: io::Error,
    },
    #[error(
        "cannot resume: the study changed since {path} was written; differing settings: {keys}"
    )]
    /// The study changed in keys that decide the simulations.
    StudyChanged {
        /// The file.
        path: String,
        /// The keys that differ, comma-separated.
        keys: String,
    },
    #[error("cannot resume: {runs} exists but {copy} is missing, so its runs cannot be matched to the study; start afresh without --resume")]
    /// runs.csv exists but the study copy does not.
    StudyCopyMissing {
        /// runs.csv.
        runs: String,
        /// The study copy that is missing.
        copy: String,
    },
    #[error(
        "cannot resume: {path} has an unexpected header (written by another study or version)"
    )]
    /// runs.csv has another study's header.
    HeaderMismatch {
        /// The file.
        path: String,
    },
    #[error("cannot resume: {path} line {line}: {reason}")]
    /// A row cannot be read back.
    BadRow {
        /// The file.
        path: String,
        /// The line (1-based).
        line: usize,
        /// Why.
        reason: String,
    },
}

impl StoreError {
    /// Whether the error is the user's input (a resume that does not match
    /// its folder) rather than a failure of the machine (I/O).
    pub fn is_input(&self) -> bool {
        !matches!(self, StoreError::Io { .. })
    }
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> StoreError + '_ {
    move |source| StoreError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Column names of runs.csv for a study.
pub fn header(study: &Study) -> Vec<String> {
    let mut h = vec!["run".to_string()];
    if study.noise_conditions.len() > 1 {
        h.push("noise".into());
        h.extend(noise_paths(study).map(|p| format!("noise:{p}")));
    }
    h.extend(
        study
            .file
            .factors
            .iter()
            .map(|f| format!("level:{}", f.name)),
    );
    h.extend(study.parameter_paths.iter().cloned());
    h.extend(metric_names().map(String::from));
    h.extend(
        [
            "steps",
            "rejected",
            "rhs_evals",
            "response",
            "treatment",
            "sn",
            "status",
            "reason",
        ]
        .map(String::from),
    );
    h
}

/// The parameter paths the noise conditions set (every condition sets the
/// same ones), one runs.csv column each after `noise`.
fn noise_paths(study: &Study) -> impl Iterator<Item = &str> {
    study.noise_conditions[0].iter().map(|(p, _)| p.as_str())
}

/// Number of `noise:` setting columns.
fn noise_columns(study: &Study) -> usize {
    if study.noise_conditions.len() > 1 {
        study.noise_conditions[0].len()
    } else {
        0
    }
}

/// One runs.csv cell before it is written: what the Python columns are
/// built from, so that no number goes through text on its way there.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A count or 1-based number (run, noise condition, level, solver
    /// counter); None is an empty cell.
    Whole(Option<u64>),
    /// A real number in SI units; None is an empty cell.
    Real(Option<f64>),
    /// Text (treatment, status, reason).
    Text(String),
}

impl Cell {
    /// The cell as runs.csv writes it (numbers in shortest round-trip
    /// form, so they read back bit for bit).
    pub fn text(&self) -> String {
        let mut s = String::new();
        self.write_text(&mut s);
        s
    }

    /// [`text`](Self::text), appended to `s`; a real number as the
    /// shortest text that reads back to the same f64 (bit for bit).
    fn write_text(&self, s: &mut String) {
        use std::fmt::Write as _;
        // Writing to a String cannot fail.
        let _ = match self {
            Cell::Whole(Some(n)) => write!(s, "{n}"),
            Cell::Real(Some(x)) => write!(s, "{x:?}"),
            Cell::Text(t) => s.write_str(t),
            Cell::Whole(None) | Cell::Real(None) => Ok(()),
        };
    }
}

/// The CSV rows of one run (one per noise condition).
pub fn rows(study: &Study, rec: &RunRecord) -> Vec<Vec<String>> {
    cells(study, rec)
        .into_iter()
        .map(|row| row.iter().map(Cell::text).collect())
        .collect()
}

/// The cells of [`rows`], typed, in the columns of [`header`].
pub fn cells(study: &Study, rec: &RunRecord) -> Vec<Vec<Cell>> {
    // Level and setting cells; empty ones (the header's count) for a run
    // number outside the design, which only a failed record can carry.
    let whole = |n: usize| Cell::Whole(Some(n as u64));
    let (levels, settings): (Vec<Cell>, Vec<Cell>) = match study.run_spec(rec.run) {
        Some(spec) => (
            spec.levels
                .iter()
                .map(|l| Cell::Whole(l.map(|l| l as u64)))
                .collect(),
            spec.settings
                .iter()
                .map(|(_, v)| Cell::Real(Some(*v)))
                .collect(),
        ),
        None => (
            vec![Cell::Whole(None); study.file.factors.len()],
            vec![Cell::Real(None); study.parameter_paths.len()],
        ),
    };
    let sn = run_sn(study, rec);
    rec.sims
        .iter()
        .map(|s| {
            let mut row = vec![whole(rec.run)];
            if study.noise_conditions.len() > 1 {
                row.push(whole(s.condition));
                let settings = s
                    .condition
                    .checked_sub(1)
                    .and_then(|c| study.noise_conditions.get(c));
                for k in 0..noise_columns(study) {
                    row.push(Cell::Real(settings.and_then(|c| c.get(k)).map(|v| v.1)));
                }
            }
            row.extend(levels.iter().cloned());
            row.extend(settings.iter().cloned());
            row.extend(s.metrics.iter().map(|m| Cell::Real(*m)));
            row.extend(s.counters.iter().map(|c| Cell::Whole(Some(*c))));
            let (y, treatment) = response(study, s);
            row.push(Cell::Real(y));
            row.push(Cell::Text(
                serde_json::to_value(treatment)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default(),
            ));
            row.push(Cell::Real(sn));
            row.push(Cell::Text(s.status.label().into()));
            row.push(Cell::Text(s.status.reason().into()));
            row
        })
        .collect()
}

/// The runs.csv text of one run: its [`rows`], CSV-quoted as the header
/// is, each ending in a newline. Made where the run was simulated, so the
/// one thread that writes runs.csv in run order only copies bytes.
pub(crate) fn run_text(study: &Study, rec: &RunRecord) -> io::Result<Vec<u8>> {
    let mut out = csv::WriterBuilder::new().from_writer(Vec::with_capacity(512));
    // Each cell's text in one buffer (not a String per cell: these are made
    // on every worker at once, and the allocator's locks are shared).
    let mut text = String::new();
    for row in cells(study, rec) {
        for cell in &row {
            text.clear();
            cell.write_text(&mut text);
            out.write_field(&text)?;
        }
        out.write_record(None::<&[u8]>)?;
    }
    out.into_inner().map_err(|e| e.into_error())
}

/// Appends complete runs to runs.csv, flushing after each.
///
/// The study copy comes first: runs.csv is opened (created, or truncated
/// to its complete runs) only once the copy is in place, so a resume
/// never finds runs without the study they were made by. The copy's fsync
/// overlaps the sweep's start: the runs that finish before it do wait in
/// memory (at most [`crate::record_log::SYNC_EVERY`], as many as an fsync
/// may leave behind later), and go to runs.csv as soon as it is opened.
pub(crate) struct RunWriter {
    path: PathBuf,
    /// runs.csv once opened.
    out: Option<BufWriter<File>>,
    /// How to open it, until it is.
    opening: Option<Opening>,
    /// Runs written since the last fsync began.
    unsynced: usize,
    /// The last fdatasync begun, on a thread of its own: the sink goes on
    /// writing meanwhile (it covers whole runs, those written before it).
    syncing: Option<Syncing>,
}

/// What opening runs.csv waits for, and how it opens.
struct Opening {
    /// The study copy, its fsync under way.
    copy: Staged,
    /// Where it goes.
    copy_path: PathBuf,
    /// The complete runs' bytes to keep (a resume), or None: a new file.
    keep_bytes: Option<u64>,
    /// The header line of a new file.
    header: Vec<u8>,
    /// The rows of the runs done before the copy's fsync.
    early: Vec<u8>,
}

impl RunWriter {
    /// A writer that puts `copy` in place, then creates runs.csv (with its
    /// header) or, on resume, appends to it after truncating it to
    /// `keep_bytes` (the complete runs already there), at its first run.
    pub fn new(
        path: &Path,
        study: &Study,
        (copy, copy_path): (Staged, &Path),
        keep_bytes: Option<u64>,
    ) -> Result<Self, StoreError> {
        let mut head = csv::WriterBuilder::new().from_writer(Vec::new());
        head.write_record(header(study))
            .map_err(|e| io_err(path)(e.into()))?;
        let header = head
            .into_inner()
            .map_err(|e| io_err(path)(e.into_error()))?;
        Ok(RunWriter {
            path: path.to_path_buf(),
            out: None,
            opening: Some(Opening {
                copy,
                copy_path: copy_path.to_path_buf(),
                keep_bytes,
                header,
                early: Vec::new(),
            }),
            unsynced: 0,
            syncing: None,
        })
    }

    /// runs.csv, opened at the first call (see [`RunWriter`]).
    fn file(&mut self) -> Result<&mut BufWriter<File>, StoreError> {
        if let Some(opening) = self.opening.take() {
            self.out = Some(opening.open(&self.path)?);
        }
        let not_open = || io_err(&self.path)(io::Error::other("could not be opened"));
        self.out.as_mut().ok_or_else(not_open)
    }

    /// Writes one run's rows, made by [`run_text`], and flushes them to
    /// the file.
    pub fn write(&mut self, rows: &[u8]) -> Result<(), StoreError> {
        self.unsynced += 1;
        if let Some(o) = &mut self.opening {
            if !o.copy.is_synced() && self.unsynced < crate::record_log::SYNC_EVERY {
                o.early.extend_from_slice(rows);
                return Ok(());
            }
        }
        let out = self.file()?;
        let written = out.write_all(rows).and_then(|()| out.flush());
        written.map_err(io_err(&self.path))?;
        if self.unsynced >= crate::record_log::SYNC_EVERY {
            self.begin_sync()?;
        }
        Ok(())
    }

    /// Begins an fdatasync of the runs written so far (every
    /// [`crate::record_log::SYNC_EVERY`] runs), unless the one before is
    /// still under way: then the next run tries again.
    fn begin_sync(&mut self) -> Result<(), StoreError> {
        if self.syncing.as_ref().is_some_and(|s| !s.is_finished()) {
            return Ok(());
        }
        self.wait_for_sync()?;
        let file = self.file()?.get_ref().try_clone();
        let file = file.map_err(io_err(&self.path))?;
        self.syncing = Some(sync_in_background(file, File::sync_data));
        self.unsynced = 0;
        Ok(())
    }

    /// Waits for the fdatasync under way, if any, and gives its error.
    fn wait_for_sync(&mut self) -> Result<(), StoreError> {
        match self.syncing.take() {
            Some(s) => s.wait().map_err(io_err(&self.path)),
            None => Ok(()),
        }
    }

    /// Closes runs.csv after its last run: the fdatasync of everything
    /// written runs on a thread of its own while the caller goes on (the
    /// analysis); the sweep is done when [`Syncing::wait`] says so. An
    /// fdatasync still under way (every [`crate::record_log::SYNC_EVERY`]
    /// runs) is not waited for here but with the last one: under a busy
    /// disk it took up to tens of ms, all of it serial after the last run.
    pub fn finish(mut self) -> Result<Syncing, StoreError> {
        self.file()?;
        let earlier = self.syncing.take();
        let Some(out) = self.out.take() else {
            return Err(io_err(&self.path)(io::Error::other("could not be opened")));
        };
        let file = out
            .into_inner()
            .map_err(|e| io_err(&self.path)(e.into_error()))?;
        Ok(sync_in_background(file, File::sync_data).after(earlier))
    }
}

impl Opening {
    /// Puts the study copy in place, then opens runs.csv and writes the
    /// early rows.
    fn open(self, path: &Path) -> Result<BufWriter<File>, StoreError> {
        self.copy.commit().map_err(|e| StoreError::Io {
            path: self.copy_path.display().to_string(),
            source: io::Error::other(e.to_string()),
        })?;
        let file = match self.keep_bytes {
            Some(n) => {
                let f = OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(io_err(path))?;
                f.set_len(n).map_err(io_err(path))?;
                OpenOptions::new()
                    .append(true)
                    .open(path)
                    .map_err(io_err(path))?
            }
            // A new file in place of the old one (removed, not truncated:
            // its blocks are freed apart, files::free_apart).
            None => {
                let old = hold(path);
                if old.is_some() {
                    // If it cannot be removed, creating it truncates it.
                    let _ = std::fs::remove_file(path);
                }
                let file = File::create(path).map_err(io_err(path))?;
                free_apart(old);
                file
            }
        };
        let mut out = BufWriter::new(file);
        let header: &[u8] = match self.keep_bytes {
            Some(_) => &[],
            None => &self.header,
        };
        out.write_all(header)
            .and_then(|()| out.write_all(&self.early))
            .and_then(|()| out.flush())
            .map_err(io_err(path))?;
        Ok(out)
    }
}

/// Parses one runs.csv row (the layout of [`rows`]) into its run number and
/// simulation record; the error is the reason, for the caller to place.
pub(crate) fn parse_row<S: AsRef<str>>(
    study: &Study,
    cells: &[S],
) -> Result<(usize, SimRecord), String> {
    let head_len = header(study).len();
    if cells.len() != head_len {
        return Err(format!(
            "{} cells, the study's runs.csv has {head_len} columns",
            cells.len()
        ));
    }
    let n_metrics = METRICS.len();
    let cell = |j: usize| cells[j].as_ref();
    let run: usize = cell(0).parse().map_err(|_| "run is not a number")?;
    if run == 0 || run > study.run_count() {
        return Err("run number outside the design".into());
    }
    let noise = study.noise_conditions.len() > 1;
    let condition = if noise {
        cell(1).parse().map_err(|_| "noise is not a number")?
    } else {
        1
    };
    let first_metric = 1
        + usize::from(noise)
        + noise_columns(study)
        + study.file.factors.len()
        + study.parameter_paths.len();
    let metrics = (0..n_metrics)
        .map(|k| match cell(first_metric + k) {
            "" => Ok(None),
            c => match c.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Some(v)),
                _ => Err(format!(
                    "metric `{}` = {:?} is not a finite number",
                    METRICS[k].name,
                    pneuma_core::text::shorten(c)
                )),
            },
        })
        .collect::<Result<Vec<_>, _>>()?;
    let k = first_metric + n_metrics;
    let counter = |j: usize| {
        cell(k + j)
            .parse::<u64>()
            .map_err(|_| "a counter is not a number".to_string())
    };
    let counters = [counter(0)?, counter(1)?, counter(2)?];
    let status = Status::parse(cell(head_len - 2), cell(head_len - 1)).ok_or("unknown status")?;
    Ok((
        run,
        SimRecord {
            condition,
            metrics,
            counters,
            status,
        },
    ))
}

/// Reads back the complete runs of runs.csv, handing each record to
/// `each` in order, and returns the byte length that holds exactly them
/// (anything after, such as a torn last line, is to be dropped). The runs
/// must be 1, 2, 3, ... as a sweep writes them. The file is read a line at
/// a time, so a resume holds no copy of it.
pub(crate) fn read_existing(
    path: &Path,
    study: &Study,
    derived: Derived,
    mut each: impl FnMut(RunRecord),
) -> Result<u64, StoreError> {
    use std::io::BufRead;
    let p = path.display().to_string();
    let mut input = io::BufReader::new(File::open(path).map_err(io_err(path))?);
    let head = header(study);
    let mut line = String::new();
    let mut offset = 0u64;
    let mut complete_bytes = 0u64;
    let mut runs = RunAssembler::new(study, derived);
    for n in 0.. {
        line.clear();
        let read = input.read_line(&mut line).map_err(io_err(path))?;
        // Only lines ending in a newline are complete.
        if read == 0 || !line.ends_with('\n') {
            break;
        }
        offset += read as u64;
        let cells = csv_cells(&line);
        if n == 0 {
            if cells != head {
                return Err(StoreError::HeaderMismatch { path: p });
            }
            complete_bytes = offset;
            continue;
        }
        let bad = |reason: String| StoreError::BadRow {
            path: p.clone(),
            line: n + 1,
            reason,
        };
        // Only a torn last line (no newline, above) may be dropped: a
        // complete line that is blank or malformed is corruption.
        if cells.len() != head.len() {
            return Err(bad(format!(
                "{} cells where the header has {} (a blank or malformed row)",
                cells.len(),
                head.len()
            )));
        }
        if let Some(done) = runs.add(&cells).map_err(bad)? {
            each(done);
            complete_bytes = offset;
        }
    }
    Ok(complete_bytes)
}

/// The cells of one CSV line (none for a line that is not CSV).
fn csv_cells(line: &str) -> Vec<String> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    r.records()
        .next()
        .and_then(Result::ok)
        .map(|rec| rec.iter().map(String::from).collect())
        .unwrap_or_default()
}

/// Gathers the rows read back into runs: each row verified, the rows of a
/// run contiguous, runs 1, 2, 3, ... in order, and a run's S/N cells
/// checked once all its conditions are in.
struct RunAssembler<'a> {
    study: &'a Study,
    derived: Derived,
    current: Option<RunRecord>,
    next_run: usize,
    sn_cells: Vec<String>,
}

impl<'a> RunAssembler<'a> {
    fn new(study: &'a Study, derived: Derived) -> Self {
        RunAssembler {
            study,
            derived,
            current: None,
            next_run: 1,
            sn_cells: Vec::new(),
        }
    }

    /// Adds one row; returns the run it completes, if any. The error is the
    /// reason, for the caller to place.
    fn add(&mut self, cells: &[String]) -> Result<Option<RunRecord>, String> {
        let study = self.study;
        let (run, sim) = parse_row(study, cells)?;
        verify_row(study, run, &sim, cells, self.derived)?;
        let sn_column = cells.len() - 3;
        let rec = self.current.get_or_insert_with(|| RunRecord {
            run,
            sims: Vec::new(),
        });
        if rec.run != run {
            return Err("rows of a run are not contiguous".into());
        }
        if run != self.next_run {
            return Err(format!(
                "run {run} where run {} was expected",
                self.next_run
            ));
        }
        rec.sims.push(sim);
        self.sn_cells.push(cells[sn_column].clone());
        if rec.sims.len() < study.noise_conditions.len() {
            return Ok(None);
        }
        // The S/N is the run's, over all its conditions.
        let remade = rows(study, rec);
        if self.derived == Derived::Verify
            && remade
                .iter()
                .zip(&self.sn_cells)
                .any(|(r, c)| r[sn_column] != *c)
        {
            return Err("the run's `sn` cells disagree with its responses".into());
        }
        self.sn_cells.clear();
        self.next_run += 1;
        Ok(self.current.take())
    }
}

/// Checks that a row read back is one this study writes for its run: the
/// row made again from the parsed record must equal the row as read (so
/// level, setting and noise cells are the study's, every number is in the
/// form pneuma writes, and the response, treatment and S/N follow from the
/// metrics), and the metrics must agree with the status.
fn verify_row(
    study: &Study,
    run: usize,
    sim: &SimRecord,
    cells: &[String],
    derived: Derived,
) -> Result<(), String> {
    if sim.condition == 0 || sim.condition > study.noise_conditions.len() {
        return Err(format!(
            "noise condition {} is outside 1..={}",
            sim.condition,
            study.noise_conditions.len()
        ));
    }
    let settled = sim.metric("settled");
    let consistent = match &sim.status {
        Status::Ok => settled == Some(1.0),
        Status::NotSettled => settled == Some(0.0),
        Status::Failed { .. } => sim.metrics.iter().all(Option::is_none),
    };
    if !consistent {
        return Err(format!(
            "status `{}` disagrees with the metrics",
            sim.status.label()
        ));
    }
    let t_end = study.t_end();
    for m in METRICS.iter().filter(|m| m.is_time()) {
        if let Some(t) = sim.metric(m.name) {
            if !(0.0..=t_end).contains(&t) {
                return Err(format!(
                    "{} = {t} lies outside [0, t_end = {t_end}]",
                    m.name
                ));
            }
        }
    }
    // The S/N cell depends on the run's other conditions: compare all but it.
    let rec = RunRecord {
        run,
        sims: vec![sim.clone()],
    };
    let remade = &rows(study, &rec)[0];
    let sn = remade.len() - 3;
    // response, treatment, sn: made from the metrics by the analysis keys.
    let first_derived = remade.len() - 5;
    let compared = |j: usize| match derived {
        Derived::Verify => j != sn,
        Derived::Remake => j < first_derived || j > sn,
    };
    let differs = (0..remade.len()).find(|&j| compared(j) && remade[j] != cells[j]);
    match differs {
        Some(j) => Err(format!(
            "cell `{}` is {:?}, the study writes {:?} there (edited, or another study's row)",
            header(study)[j],
            pneuma_core::text::shorten(&cells[j]),
            pneuma_core::text::shorten(&remade[j])
        )),
        None => Ok(()),
    }
}

/// The study as written to its copy: the file's keys, plus the checksum of
/// a csv design's file under `[resume]` (the study names only its path).
fn study_copy_text(study: &Study) -> String {
    let mut text = toml::to_string(&study.file).unwrap_or_default();
    if let Some(crc) = study.design_checksum() {
        text.push_str(&format!("\n[resume]\ndesign_file_crc32 = \"{crc:08x}\"\n"));
    }
    text
}

/// Writes the study copy that a later `--resume` compares against and
/// fsyncs it, both under way ([`crate::files::stage_apart`]); [`RunWriter`]
/// puts it in place.
pub(crate) fn stage_study_copy(path: &Path, study: &Study) -> Result<Staged, StoreError> {
    let text = study_copy_text(study);
    // Written on a thread of its own: nothing needs it before runs.csv
    // opens, at the first run.
    Ok(crate::files::stage_apart(path, text.into_bytes()))
}

/// Refuses a resume whose study differs from the copy, naming the keys.
pub(crate) fn check_study_copy(path: &Path, study: &Study) -> Result<CopyCheck, StoreError> {
    let old = std::fs::read_to_string(path).map_err(io_err(path))?;
    let old: toml::Table = old.parse().map_err(|_| StoreError::BadRow {
        path: path.display().to_string(),
        line: 0,
        reason: "the study copy is not TOML (corrupted)".into(),
    })?;
    let new: toml::Table = study_copy_text(study).parse().unwrap_or_default();
    let (mut a, mut b) = (BTreeMap::new(), BTreeMap::new());
    flatten(&toml::Value::Table(old), "", &mut a);
    flatten(&toml::Value::Table(new), "", &mut b);
    let keys: Vec<String> = a
        .keys()
        .chain(b.keys())
        .filter(|k| a.get(*k) != b.get(*k))
        .cloned()
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    if keys.is_empty() {
        Ok(CopyCheck::Same)
    } else if keys.iter().all(|k| is_analysis_key(k)) {
        Ok(CopyCheck::AnalysisOnly(keys))
    } else {
        Err(StoreError::StudyChanged {
            path: path.display().to_string(),
            keys: keys.join(", "),
        })
    }
}

fn flatten(v: &toml::Value, prefix: &str, out: &mut BTreeMap<String, String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(v, &key, out);
            }
        }
        toml::Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                flatten(v, &format!("{prefix}[{i}]"), out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}
