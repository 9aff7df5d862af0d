//! Pieces of a sweep for embedders (the Python bindings, a distributed
//! runner): cut a study's runs into chunks that share axis runs
//! ([`plan`]), run a chosen subset of them in the current rayon pool,
//! pack their records into bytes for the trip back ([`run_packed`]) and
//! gather packed chunks into the outcomes and runs.csv columns of a whole
//! sweep ([`Gather`]), without text and without holding every record; then
//! [`crate::sweep::finish`].

use crate::columns::Columns;
use crate::outcome::Outcomes;
use crate::packing;
use crate::runner::{run_ordered_as_sweep, RunRecord, SweepWay};
use crate::study::Study;
use pneuma_core::simulate::lookup_hashes;

/// Why a chunk could not be run or read back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ChunkError {
    #[error("run {run} is outside the design (1..={runs})")]
    /// A row names a run outside the study.
    RunOutOfRange {
        /// The run (1-based).
        run: usize,
        /// The study's number of runs.
        runs: usize,
    },
    #[error("run {run} comes after run {after}: chunks must come in run order, each run once")]
    /// A packed record that is not the next run.
    OutOfOrder {
        /// The run (1-based).
        run: usize,
        /// The run before it.
        after: usize,
    },
    #[error("packed chunk: {0}")]
    /// Bytes that are not a packed chunk of this study.
    BadPack(String),
    #[error("run {run} is missing from the records")]
    /// A run has no row.
    MissingRun {
        /// The run (1-based).
        run: usize,
    },
}

/// Simulates the 1-based `runs` (any order, repeats allowed) in parallel in
/// the current rayon pool (so `pool.install` chooses the threads) and calls
/// `sink` with their records in the order given, each as soon as it and
/// those before it are done. They go the local sweep's way
/// ([`run_ordered_as_sweep`], on the lanes: batches of consecutive entries
/// of `runs`), so a chunk of consecutive runs is batched as a local sweep
/// batches them. With `reuse`, identical axis runs of the chunk are shared
/// through a cache of its own, planned for the chunk: a chunk does as much
/// work whatever ran in its process before, as a local sweep does. Either
/// way the records are those of a local sweep, bit for bit.
pub fn for_each_in_subset(
    study: &Study,
    runs: &[usize],
    reuse: bool,
    mut sink: impl FnMut(RunRecord),
) -> Result<(), ChunkError> {
    let n = study.run_count();
    if let Some(&r) = runs.iter().find(|&&r| r == 0 || r > n) {
        return Err(ChunkError::RunOutOfRange { run: r, runs: n });
    }
    // The lanes number the jobs 0..len; each job's spec names its run.
    let spec_of = |i: usize| study.run_spec(runs[i]);
    let way = SweepWay { reuse, lanes: true };
    let done: Result<(), std::convert::Infallible> =
        run_ordered_as_sweep(study, 0..runs.len(), spec_of, way, |rec| {
            sink(rec);
            Ok(())
        });
    let Ok(()) = done;
    Ok(())
}

/// [`for_each_in_subset`], the records collected in the order given.
pub fn run_subset(
    study: &Study,
    runs: &[usize],
    reuse: bool,
) -> Result<Vec<RunRecord>, ChunkError> {
    let mut records = Vec::with_capacity(runs.len());
    for_each_in_subset(study, runs, reuse, |rec| records.push(rec))?;
    Ok(records)
}

/// Every run of the study, in run order, in the current rayon pool.
pub fn run_all(study: &Study, reuse: bool) -> Vec<RunRecord> {
    let all: Vec<usize> = (1..=study.run_count()).collect();
    run_subset(study, &all, reuse).unwrap_or_default()
}

/// The runs of `study` cut into at most `parts` chunks of about equal
/// size for workers that each keep an axis cache ([`run_packed`] with
/// reuse): runs that share a level of every factor both axes depend on
/// (on the 6,561 grid the gain K and the load ML) are kept together, so
/// the axis runs of a chunk are mostly its own and a worker integrates
/// few that another worker integrates too; the groups are dealt from both
/// ends of their levels' order ([`folded`]) so that chunks cost alike. Without
/// such factors (or with a coupled profile, or a sampled design) the
/// chunks are consecutive runs. Each chunk is in increasing run order;
/// [`Gather::unpack_merged`] puts them back into run order.
pub fn plan(study: &Study, parts: usize) -> Vec<Vec<usize>> {
    let n = study.run_count();
    let shared = shared_factors(study);
    let keys: Vec<Vec<usize>> = (1..=n)
        .map(|r| {
            let row = study.design.as_ref().and_then(|d| d.run(r - 1));
            row.map_or_else(Vec::new, |row| shared.iter().map(|&f| row[f]).collect())
        })
        .collect();
    let mut groups = keys.clone();
    groups.sort_unstable();
    groups.dedup();
    let place = folded(groups.len());
    let mut order: Vec<(usize, usize)> = keys
        .iter()
        .enumerate()
        .map(|(i, key)| (groups.binary_search(key).map_or(0, |g| place[g]), i + 1))
        .collect();
    order.sort_unstable();
    let size = n.div_ceil(parts.max(1)).max(1);
    order
        .chunks(size)
        .map(|c| {
            let mut runs: Vec<usize> = c.iter().map(|&(_, r)| r).collect();
            runs.sort_unstable();
            runs
        })
        .collect()
}

/// Where each of `k` groups (in the order of their levels) goes in the
/// plan: first, last, second, second to last, ... A group's cost tends
/// to follow its levels (on the 6,561 grid the lowest gain and load cost
/// 1.3 to 1.6 times the highest), so a chunk that takes groups from both
/// ends costs about what the others do; in level order the first of two
/// chunks cost 8 % more than the second (15 % without reuse).
fn folded(k: usize) -> Vec<usize> {
    let mut place = vec![0; k];
    let (mut low, mut high) = (0, k);
    for p in 0..k {
        let g = if p % 2 == 0 {
            low += 1;
            low - 1
        } else {
            high -= 1;
            high
        };
        place[g] = p;
    }
    place
}

/// The factors whose level changes both axes' reuse keys
/// ([`lookup_hashes`], the key a sweep's axis cache looks up): each level
/// of each factor tried on run 1's levels (a few parameter sets, no
/// simulation). Empty for a coupled profile (no axis reuse) or a design
/// without levels.
fn shared_factors(study: &Study) -> Vec<usize> {
    let Some(levels) = study
        .run_spec(1)
        .and_then(|s| s.levels.into_iter().collect::<Option<Vec<usize>>>())
    else {
        return Vec::new();
    };
    let jobs = |levels: &[usize]| -> Option<[u64; 2]> {
        let p = study
            .params_with(&study.settings_at_levels(levels), 0)
            .ok()?;
        lookup_hashes(&p)
    };
    let Some(base) = jobs(&levels) else {
        return Vec::new();
    };
    (0..levels.len())
        .filter(|&f| {
            let mut moved = [false; 2];
            for l in 1..=study.file.factors[f].levels.len() {
                let mut other = levels.clone();
                other[f] = l;
                if let Some(k) = jobs(&other) {
                    moved[0] |= k[0] != base[0];
                    moved[1] |= k[1] != base[1];
                }
            }
            moved == [true, true]
        })
        .collect()
}

/// Runs `runs` as [`for_each_in_subset`] does and packs their records,
/// in the order given, into bytes that [`Gather::unpack`] reads back bit
/// for bit ([`packing`]; no number goes through text).
pub fn run_packed(study: &Study, runs: &[usize], reuse: bool) -> Result<Vec<u8>, ChunkError> {
    let mut out = Vec::new();
    let mut failed = None;
    for_each_in_subset(study, runs, reuse, |rec| {
        if let Err(e) = packing::pack_into(&rec, &mut out) {
            failed.get_or_insert(e);
        }
    })?;
    failed.map_or(Ok(out), Err)
}

/// Checks that records come in run order, each run once, each with the
/// study's noise conditions.
struct RunOrder<'s> {
    study: &'s Study,
    last_run: usize,
}

impl RunOrder<'_> {
    /// Accepts the next record, or says why it is not the next run.
    fn check(&mut self, rec: &RunRecord) -> Result<(), ChunkError> {
        let conditions = self.study.noise_conditions.len();
        if rec.run != self.last_run + 1 {
            return Err(if rec.run > self.last_run + 1 {
                ChunkError::MissingRun {
                    run: self.last_run + 1,
                }
            } else {
                ChunkError::OutOfOrder {
                    run: rec.run,
                    after: self.last_run,
                }
            });
        }
        if rec.sims.len() != conditions {
            return Err(ChunkError::BadPack(format!(
                "run {} has {} noise conditions, the study has {conditions}",
                rec.run,
                rec.sims.len()
            )));
        }
        self.last_run = rec.run;
        Ok(())
    }

    /// Ok once every run of the study is in, else the first run missing.
    fn complete(&self) -> Result<(), ChunkError> {
        if self.last_run < self.study.run_count() {
            return Err(ChunkError::MissingRun {
                run: self.last_run + 1,
            });
        }
        Ok(())
    }
}

/// The outcomes (for the analysis) and the runs.csv columns of a sweep,
/// gathered record by record in run order: from a local run
/// ([`Gather::push`]) or from packed chunks ([`Gather::unpack`]). No
/// record is kept once it is in.
pub struct Gather<'s> {
    study: &'s Study,
    order: RunOrder<'s>,
    outcomes: Outcomes,
    columns: Columns,
}

impl<'s> Gather<'s> {
    /// Nothing gathered yet.
    pub fn new(study: &'s Study) -> Gather<'s> {
        Gather {
            study,
            order: RunOrder { study, last_run: 0 },
            outcomes: Outcomes::new(study),
            columns: Columns::new(study),
        }
    }

    /// Adds the next run's record (run order, each run once).
    pub fn push(&mut self, rec: &RunRecord) -> Result<(), ChunkError> {
        self.order.check(rec)?;
        self.outcomes.push(self.study, rec);
        self.columns.push(self.study, rec);
        Ok(())
    }

    /// Adds the records of a chunk packed by [`run_packed`].
    pub fn unpack(&mut self, bytes: &[u8]) -> Result<(), ChunkError> {
        self.unpack_merged(&[bytes])
    }

    /// Adds the records of chunks packed by [`run_packed`], each in
    /// increasing run order (as [`plan`] makes them), merged into run
    /// order: one record of each chunk decoded at a time.
    pub fn unpack_merged(&mut self, chunks: &[&[u8]]) -> Result<(), ChunkError> {
        for_each_merged(self.study, chunks, |rec| self.push(&rec))
    }

    /// The outcomes and columns of every run, or the first run missing.
    pub fn finish(self) -> Result<(Outcomes, Columns), ChunkError> {
        self.order.complete()?;
        Ok((self.outcomes, self.columns))
    }
}

/// The outcomes of packed chunks (every run of the study, as
/// [`Gather::unpack_merged`] checks them) handed to `analyse`, beside
/// their runs.csv columns handed to `tabulate`, made side by side in the
/// current rayon pool (each side decodes the chunks itself): on two
/// threads the columns cost no time beside an analysis that takes
/// longer, as a local sweep's columns are filled while it simulates.
pub fn unpack_apart<T: Send, U: Send, E: From<ChunkError> + Send>(
    study: &Study,
    chunks: &[&[u8]],
    analyse: impl FnOnce(Outcomes) -> Result<T, E> + Send,
    tabulate: impl FnOnce(Columns) -> U + Send,
) -> Result<(T, U), E> {
    let (analysed, columns) = rayon::join(
        || {
            let mut outcomes = Outcomes::new(study);
            let mut order = RunOrder { study, last_run: 0 };
            for_each_merged(study, chunks, |rec| {
                order.check(&rec)?;
                outcomes.push(study, &rec);
                Ok(())
            })?;
            order.complete()?;
            analyse(outcomes)
        },
        || {
            let mut columns = Columns::new(study);
            let mut order = RunOrder { study, last_run: 0 };
            for_each_merged(study, chunks, |rec| {
                order.check(&rec)?;
                columns.push(study, &rec);
                Ok(())
            })?;
            order.complete().map(|()| tabulate(columns))
        },
    );
    // The outcomes' error first: the one a sequential gather reports.
    Ok((analysed?, columns?))
}

/// Calls `sink` with the records of chunks packed by [`run_packed`] (each
/// in increasing run order), merged into run order: one record of each
/// chunk decoded at a time.
fn for_each_merged(
    study: &Study,
    chunks: &[&[u8]],
    mut sink: impl FnMut(RunRecord) -> Result<(), ChunkError>,
) -> Result<(), ChunkError> {
    let mut rests: Vec<&[u8]> = chunks.to_vec();
    let mut heads = Vec::with_capacity(rests.len());
    for rest in &mut rests {
        heads.push(decode(study, rest)?);
    }
    // The chunk whose next record has the lowest run.
    while let Some(i) = (0..heads.len())
        .filter(|&i| heads[i].is_some())
        .min_by_key(|&i| heads[i].as_ref().map(|r| r.run))
    {
        if let Some(rec) = heads[i].take() {
            sink(rec)?;
        }
        heads[i] = decode(study, &mut rests[i])?;
    }
    Ok(())
}

/// The next record of a packed chunk, None at its end.
fn decode(study: &Study, rest: &mut &[u8]) -> Result<Option<RunRecord>, ChunkError> {
    if rest.is_empty() {
        return Ok(None);
    }
    let rec = packing::unpack_from(rest)?;
    if rec.run == 0 || rec.run > study.run_count() {
        return Err(ChunkError::RunOutOfRange {
            run: rec.run,
            runs: study.run_count(),
        });
    }
    Ok(Some(rec))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::rows;

    #[test]
    fn subsets_match_the_whole_sweep() {
        let study = crate::test_studies::tiny_l4();
        let all = run_all(&study, true);
        assert_eq!(all.len(), 4);
        assert_eq!(run_all(&study, false), all);
        // The lanes give the scalar path's records.
        let mut scalar = Vec::new();
        crate::runner::run_ordered(
            &study,
            1..5,
            |r| study.run_spec(r),
            |rec| {
                scalar.push(rec);
                Ok::<(), ()>(())
            },
        )
        .unwrap();
        assert_eq!(all, scalar);
        let part = run_subset(&study, &[3, 1, 3], true).unwrap();
        assert_eq!(part, [&all[2], &all[0], &all[2]].map(Clone::clone));
        assert!(run_subset(&study, &[5], true).is_err());
    }

    #[test]
    fn packed_chunks_gather_into_the_columns_of_the_records() {
        let study = crate::test_studies::tiny_l4();
        let all = run_all(&study, false);
        let mut expected = Columns::new(&study);
        all.iter().for_each(|r| expected.push(&study, r));
        let mut g = Gather::new(&study);
        g.unpack(&run_packed(&study, &[1, 2], true).unwrap())
            .unwrap();
        g.unpack(&run_packed(&study, &[3, 4], false).unwrap())
            .unwrap();
        let (outcomes, columns) = g.finish().unwrap();
        assert_eq!(columns, expected);
        assert_eq!(outcomes.runs(), 4);
        let mut g = Gather::new(&study);
        let second = run_packed(&study, &[2], true).unwrap();
        assert_eq!(g.unpack(&second), Err(ChunkError::MissingRun { run: 1 }));
        let mut g = Gather::new(&study);
        let first = run_packed(&study, &[1], true).unwrap();
        g.unpack(&first).unwrap();
        let again = g.unpack(&first);
        assert_eq!(again, Err(ChunkError::OutOfOrder { run: 1, after: 1 }));
        assert_eq!(g.finish().err(), Some(ChunkError::MissingRun { run: 2 }));
        let garbage = Gather::new(&study).unpack(&[7, 1, 2]);
        assert!(
            matches!(garbage, Err(ChunkError::BadPack(_))),
            "{garbage:?}"
        );
    }

    /// A full factorial with a factor on each axis and one (the load) on
    /// both; `PROFILE` is replaced.
    const GRID: &str = r#"
[study]
name = "grid"
design = "full-factorial"
profile = "PROFILE"
t_end = 0.05
[[factor]]
name = "A"
parameters = "cylinder_a.stroke"
levels = [0.1, 0.2]
[[factor]]
name = "M"
parameters = "load_mass"
levels = [1.5, 3.0, 4.5]
[[factor]]
name = "B"
parameters = "cylinder_b.stroke"
levels = [0.1, 0.2]
"#;

    #[test]
    fn a_plan_keeps_the_runs_of_a_shared_level_together_and_gathers_back() {
        let grid = |profile| {
            let text = GRID.replace("PROFILE", profile);
            Study::from_toml(&text, std::path::Path::new(".")).unwrap()
        };
        let study = grid("paper");
        assert_eq!(shared_factors(&study), [1]);
        let parts = plan(&study, 3);
        // Run r has load level ((r - 1) / 2) % 3 + 1.
        let load = |r: usize| (r - 1) / 2 % 3;
        for part in &parts {
            assert_eq!(part.len(), 4);
            assert!(part.windows(2).all(|w| w[0] < w[1]), "{part:?}");
            assert!(part.iter().all(|&r| load(r) == load(part[0])), "{part:?}");
        }
        let mut all: Vec<usize> = parts.concat();
        all.sort_unstable();
        assert_eq!(all, (1..=12).collect::<Vec<_>>());
        // Two chunks of the three load levels (the lowest, the highest,
        // then the middle one): each in run order.
        assert_eq!(folded(5), [0, 2, 4, 3, 1]);
        assert_eq!(plan(&study, 2), [[1, 2, 5, 6, 7, 8], [3, 4, 9, 10, 11, 12]]);
        // Gathered back into run order: the columns of the whole sweep.
        let mut expected = Columns::new(&study);
        run_all(&study, false)
            .iter()
            .for_each(|r| expected.push(&study, r));
        let packed: Vec<Vec<u8>> = parts
            .iter()
            .map(|p| run_packed(&study, p, true).unwrap())
            .collect();
        let chunks: Vec<&[u8]> = packed.iter().map(Vec::as_slice).collect();
        let mut g = Gather::new(&study);
        g.unpack_merged(&chunks).unwrap();
        assert_eq!(g.finish().unwrap().1, expected);
        // Side by side: the same outcomes and columns, the same errors.
        let means = |o: Outcomes| -> Result<Vec<Option<f64>>, ChunkError> {
            Ok((0..o.runs()).map(|i| o.mean(i)).collect())
        };
        let mut g = Gather::new(&study);
        g.unpack_merged(&chunks).unwrap();
        let (outcomes, _) = g.finish().unwrap();
        let (apart, columns) = unpack_apart(&study, &chunks, means, |c| c).unwrap();
        assert_eq!(apart, means(outcomes).unwrap());
        assert_eq!(apart.len(), 12);
        assert_eq!(columns, expected);
        assert_eq!(
            unpack_apart(&study, &chunks[1..], means, |c| c).err(),
            Some(ChunkError::MissingRun { run: 1 })
        );
        let twice = [chunks[0], chunks[0]];
        assert_eq!(
            unpack_apart(&study, &twice, means, |c| c).err(),
            Some(ChunkError::OutOfOrder { run: 1, after: 1 })
        );
        let mut g = Gather::new(&study);
        assert_eq!(
            g.unpack_merged(&chunks[1..]),
            Err(ChunkError::MissingRun { run: 1 })
        );
        // A coupled profile shares no axis runs: consecutive chunks.
        let coupled = grid("physical");
        assert!(shared_factors(&coupled).is_empty());
        assert_eq!(
            plan(&coupled, 5),
            [[1, 2, 3], [4, 5, 6], [7, 8, 9], [10, 11, 12]]
        );
    }

    /// The distinct axis runs (A, B) among `runs`: what a chunk's planned
    /// cache integrates.
    fn axes_of(study: &Study, runs: &[usize]) -> [usize; 2] {
        let mut keys = [Vec::new(), Vec::new()];
        for &r in runs {
            let spec = study.run_spec(r).unwrap();
            let hashes = lookup_hashes(&study.params(&spec, 0).unwrap()).unwrap();
            keys[0].push(hashes[0]);
            keys[1].push(hashes[1]);
        }
        keys.map(|mut k| {
            k.sort_unstable();
            k.dedup();
            k.len()
        })
    }

    #[test]
    fn the_plan_of_the_6561_grid_integrates_few_axes_twice() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../studies/grid-6561.toml");
        let study = Study::from_file(std::path::Path::new(path)).unwrap();
        let all: Vec<usize> = (1..=study.run_count()).collect();
        assert_eq!(axes_of(&study, &all), [243, 243]);
        // Nine groups of gain and load (27 A and 27 B axes each) in two
        // chunks: the group split between them brings each chunk all of
        // its 27 B axes (its runs are split over P1, the slowest factor)
        // and 3 of its A axes twice, about the floor for halving a 27 x 27
        // grid of axis pairs (a half meets every column, or every row, of
        // it): 123 A and 135 B axes a chunk, 516 in all.
        let parts = plan(&study, 2);
        let split: Vec<[usize; 2]> = parts.iter().map(|p| axes_of(&study, p)).collect();
        let total: usize = split.iter().flatten().sum();
        assert!(total <= 486 + 30, "{split:?}");
        // Two halves in run order would integrate every B axis twice.
        let halves: usize = all.chunks(3281).flat_map(|p| axes_of(&study, p)).sum();
        assert!(halves >= 486 + 243, "{halves}");
    }

    #[test]
    fn a_row_keeps_the_header_width_for_a_run_outside_the_design() {
        use crate::runner::SimRecord;
        let study = crate::test_studies::tiny_l4();
        let rec = RunRecord {
            run: 99,
            sims: vec![SimRecord::failed(1, "no such run".into())],
        };
        let row = &rows(&study, &rec)[0];
        assert_eq!(row.len(), crate::store::header(&study).len());
        assert_eq!(row.last().map(String::as_str), Some("no such run"));
    }
}
