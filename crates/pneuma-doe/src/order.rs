//! The order in which a sweep with axis reuse runs its runs (issue 15,
//! flat peak memory), found from the runs' axis keys alone, never from
//! factor names.
//!
//! The axis cache keeps an axis run from its first look-up to its last.
//! In run order a full factorial spreads the runs of one axis over a long
//! stretch: on the 3^8 grid each block of 729 runs (one level of P1 and
//! P2) uses 27 A axes of ~33 kB, each in 27 runs spread over the whole
//! block, so all 27 are held at once. Running each such stretch one A axis
//! after the other holds one or two of them instead, while the rows still
//! reach runs.csv in run order through a reorder buffer of packed records
//! (see `runner`), bounded by the stretch's length.
//!
//! The stretches are the *closed segments* of an axis: consecutive runs
//! such that every key of that axis used in them is used nowhere else.
//! Reordering inside a segment moves no look-up of that axis across its
//! edges. Of run order and the two grouped orders, the one with the
//! fewest keys held at once is taken (run order on a tie, or when every
//! segment of an axis is longer than [`MAX_SEGMENT`]).

use std::collections::HashMap;
use std::hash::Hasher;

/// A run's key for each axis: its simulations' look-up hashes of that
/// axis together (None: no axis is looked up).
pub type RunKeys = [Option<u64>; 2];

/// The keys of a run from the look-up hashes of its simulations, A then B
/// ([`pneuma_core::simulate::lookup_hashes`]; None for a simulation that
/// looks no axis up).
pub fn run_keys(sims: &[Option<[u64; 2]>]) -> RunKeys {
    std::array::from_fn(|axis| match sims {
        [one] => one.map(|k| k[axis]),
        many if many.iter().any(Option::is_some) => {
            let mut h = std::hash::DefaultHasher::new();
            many.iter()
                .for_each(|k| h.write_u64(k.map_or(0, |k| k[axis])));
            Some(h.finish())
        }
        _ => None,
    })
}

/// The longest segment a grouped order may reorder: the runs of one
/// segment can all wait in the reorder buffer (about 190 bytes each,
/// packed, for a run of one simulation), so this bounds it near 0.2 MB.
pub const MAX_SEGMENT: usize = 1024;

/// At most this many consecutive runs in one job of run order: runs that
/// share an axis with the run before them go to one thread, so that two
/// threads do not both integrate the axis a new job brings (in a full
/// factorial, the runs over the fastest factor's levels share the other
/// cylinder's axis).
const MAX_JOB: usize = 16;

/// At most this many runs of one key in one job of a grouped order: a
/// key's runs go to one thread whole (the 3^8 grid's A axes have 27), so
/// that its axis is integrated once; larger groups are cut, for balance.
const MAX_KEY_JOB: usize = 64;

/// The execution order of a sweep's runs and its jobs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Schedule {
    /// Positions in the sweep (0-based), in the order they run.
    pub order: Vec<u32>,
    /// Where each job starts in `order` (each job runs on one thread, its
    /// runs in turn); a job ends where the next starts.
    pub job_starts: Vec<u32>,
    /// Whether `order` is not run order (then records wait to be
    /// delivered in run order).
    pub reordered: bool,
}

impl Schedule {
    /// The positions of job `j`.
    pub fn job(&self, j: usize) -> &[u32] {
        let end = self
            .job_starts
            .get(j + 1)
            .map_or(self.order.len(), |&e| e as usize);
        &self.order[self.job_starts[j] as usize..end]
    }

    /// The number of jobs.
    pub fn jobs(&self) -> usize {
        self.job_starts.len()
    }

    /// The most runs in one job.
    pub fn longest_job(&self) -> usize {
        (0..self.jobs())
            .map(|j| self.job(j).len())
            .max()
            .unwrap_or(1)
    }
}

/// The schedule of runs with `keys` (one entry a run, in run order): run
/// order, or the order grouped by the axis that holds the fewest keys at
/// once ([`live_peak`]), shorter segments first on a tie.
pub fn schedule(keys: &[RunKeys]) -> Schedule {
    let n = u32::try_from(keys.len()).expect("fewer than 2^32 runs");
    let identity: Vec<u32> = (0..n).collect();
    let mut best = (live_peak(keys, &identity), 0, identity, None);
    for axis in 0..2 {
        let Some((order, longest)) = grouped(keys, axis) else {
            continue;
        };
        let peak = live_peak(keys, &order);
        if (peak, longest) < (best.0, best.1) {
            best = (peak, longest, order, Some(axis));
        }
    }
    let (_, _, order, axis) = best;
    let job_starts = match axis {
        Some(axis) => job_starts(&order, MAX_KEY_JOB, |a, b| {
            keys[a][axis].is_some() && keys[a][axis] == keys[b][axis]
        }),
        None => job_starts(&order, MAX_JOB, |a, b| {
            (0..2).any(|x| keys[a][x].is_some() && keys[a][x] == keys[b][x])
        }),
    };
    Schedule {
        order,
        job_starts,
        reordered: axis.is_some(),
    }
}

/// Cuts `order` into jobs of consecutive runs that each `share` with the
/// run before, at most `cap` runs a job.
fn job_starts(order: &[u32], cap: usize, share: impl Fn(usize, usize) -> bool) -> Vec<u32> {
    let mut starts = Vec::new();
    let mut len = 0;
    for (at, pair) in order.iter().enumerate() {
        let joins = at > 0 && len < cap && share(order[at - 1] as usize, *pair as usize);
        if joins {
            len += 1;
        } else {
            starts.push(at as u32);
            len = 1;
        }
    }
    starts
}

/// The most keys (of both axes) held at once when the runs go in `order`:
/// a key is held from its first run to its last.
fn live_peak(keys: &[RunKeys], order: &[u32]) -> usize {
    let mut last: [HashMap<u64, usize>; 2] = Default::default();
    for (at, &k) in order.iter().enumerate() {
        for (axis, last) in last.iter_mut().enumerate() {
            if let Some(key) = keys[k as usize][axis] {
                last.insert(key, at);
            }
        }
    }
    let mut held: [std::collections::HashSet<u64>; 2] = Default::default();
    let mut peak = 0;
    for (at, &k) in order.iter().enumerate() {
        for (axis, held) in held.iter_mut().enumerate() {
            if let Some(key) = keys[k as usize][axis] {
                held.insert(key);
            }
        }
        peak = peak.max(held[0].len() + held[1].len());
        for (axis, held) in held.iter_mut().enumerate() {
            if let Some(key) = keys[k as usize][axis] {
                if last[axis][&key] == at {
                    held.remove(&key);
                }
            }
        }
    }
    peak
}

/// The runs in the order grouped by `axis`: each of its closed segments
/// with the runs of one key together, keys in the order of their first
/// run, each key's runs in run order; and the longest segment. None when
/// a segment is longer than [`MAX_SEGMENT`].
fn grouped(keys: &[RunKeys], axis: usize) -> Option<(Vec<u32>, usize)> {
    let mut last = HashMap::new();
    for (k, key) in keys.iter().enumerate() {
        if let Some(key) = key[axis] {
            last.insert(key, k);
        }
    }
    let mut order = Vec::with_capacity(keys.len());
    let mut longest = 0;
    let (mut start, mut reach) = (0, 0);
    for (k, key) in keys.iter().enumerate() {
        reach = reach.max(key[axis].map_or(k, |key| last[&key]));
        if reach > k {
            continue;
        }
        if k + 1 - start > MAX_SEGMENT {
            return None;
        }
        longest = longest.max(k + 1 - start);
        // The segment start..=k: each run ranked by its key's first run.
        let mut rank = HashMap::new();
        let mut ranked: Vec<(usize, u32)> = (start..=k)
            .map(|r| {
                let first = keys[r][axis].map_or(r, |key| *rank.entry(key).or_insert(r));
                (first, r as u32)
            })
            .collect();
        ranked.sort_unstable();
        order.extend(ranked.into_iter().map(|(_, r)| r));
        start = k + 1;
    }
    Some((order, longest))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The keys of a full factorial of `levels` levels per factor, in run
    /// order (last factor fastest); axis A depends on the factors of `a`,
    /// B on those of `b`.
    fn factorial(levels: usize, factors: usize, a: &[usize], b: &[usize]) -> Vec<RunKeys> {
        let runs = levels.pow(factors as u32);
        (0..runs)
            .map(|r| {
                let digit = |f: usize| (r / levels.pow((factors - 1 - f) as u32)) % levels;
                let key = |fs: &[usize]| fs.iter().fold(1u64, |k, &f| k * 31 + digit(f) as u64);
                [Some(key(a)), Some(key(b))]
            })
            .collect()
    }

    /// Every run once in the order, and the jobs cover the order exactly.
    fn check_permutation(s: &Schedule, n: usize) {
        let mut seen = s.order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..n as u32).collect::<Vec<_>>());
        let total: usize = (0..s.jobs()).map(|j| s.job(j).len()).sum();
        assert_eq!(total, n);
    }

    #[test]
    fn the_3_to_8_grid_runs_one_a_axis_after_the_other_within_its_blocks() {
        // P1 P2 P3 P4 PsA PsB K ML: A on (P1, P2, PsA, K, ML), B on
        // (P3, P4, PsB, K, ML).
        let keys = factorial(3, 8, &[0, 1, 4, 6, 7], &[2, 3, 5, 6, 7]);
        let s = schedule(&keys);
        check_permutation(&s, keys.len());
        assert!(s.reordered);
        // Blocks of 729 runs stay in place; inside, 27 runs of one A key
        // after another, each a job.
        for (at, &r) in s.order.iter().enumerate() {
            assert_eq!(at / 729, r as usize / 729, "run {r} at {at}");
        }
        assert_eq!(s.jobs(), 243);
        for j in 0..s.jobs() {
            let job = s.job(j);
            assert_eq!(job.len(), 27);
            assert!(job
                .iter()
                .all(|&r| keys[r as usize][0] == keys[job[0] as usize][0]));
            assert!(
                job.windows(2).all(|w| w[0] < w[1]),
                "runs of a key in run order"
            );
        }
        // 243 B keys and one A key held, against 243 and 27.
        let identity: Vec<u32> = (0..keys.len() as u32).collect();
        assert_eq!(live_peak(&keys, &identity), 270);
        assert_eq!(live_peak(&keys, &s.order), 244);
    }

    #[test]
    fn run_order_stays_when_grouping_holds_no_fewer_keys() {
        // A on the slowest factors only: run order already groups it.
        let keys = factorial(3, 4, &[0, 1], &[2, 3]);
        let s = schedule(&keys);
        check_permutation(&s, keys.len());
        assert!(!s.reordered);
        assert_eq!(s.order, (0..81).collect::<Vec<_>>());
        // Runs without keys (coupled) are never reordered.
        let none = vec![[None, None]; 50];
        let s = schedule(&none);
        assert!(!s.reordered);
        assert_eq!(s.jobs(), 50);
    }

    #[test]
    fn an_axis_whose_segments_are_too_long_is_not_grouped() {
        // B's keys come back all over the grid: one segment of 6,561.
        let keys = factorial(3, 8, &[0, 1, 4, 6, 7], &[2, 3, 5, 6, 7]);
        assert!(grouped(&keys, 1).is_none());
        let (order, longest) = grouped(&keys, 0).unwrap();
        assert_eq!(longest, 729);
        assert_eq!(order.len(), keys.len());
    }
}
