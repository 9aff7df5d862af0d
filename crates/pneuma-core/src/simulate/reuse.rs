//! Sweep-level reuse of identical axis runs (uncoupled profiles).
//!
//! In a sweep many designs share an axis: in the 3^8 grid axis A depends
//! on 5 of the 8 factors, so 243 distinct A runs serve 6,561 designs. Which
//! parameters an axis depends on comes from the model, never from names:
//! the key is the axis's whole [`AxisJob`] (the built axis system, its
//! moving mass, which holds B's masses for A, and the solver settings),
//! serialised field by field with every `f64` as its exact bits (bincode),
//! so a field added to the job or to the model is in the key by
//! derivation. Two runs with equal keys integrate the same steps on any
//! thread, so a reused outcome is the same bits as a fresh one. The map
//! holds each key as its difference from a reference key ([`keys`]), and
//! the steps of an entry that waits long packed ([`PACK_BEYOND`]): both
//! read back exactly.

mod keys;

use super::split::{AxisJob, AxisOutcome};
use super::SimulationError;
use crate::metrics::AxisRecord;
use crate::params::Params;
use std::cell::RefCell;
use std::collections::HashMap;
use std::hash::Hasher;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

thread_local! {
    /// Each worker's buffer for the key being looked up: serialised in
    /// place, so a look-up allocates nothing once the buffer has grown to a
    /// key's size; only a miss copies it into the map.
    static KEY: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
    /// Each worker's buffer for that key's code ([`keys`]), the map's key.
    static CODE: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

/// Default byte budget of a sweep's [`AxisCache`]: 2 MiB, about 80 axis
/// runs of 500 steps (48 bytes a step, [`AxisSteps`](crate::metrics::AxisSteps))
/// or 550 of 50. On the 3^8 grid, planned, on one thread, it holds every
/// axis run until its last use, so it integrates the 486 distinct ones:
/// in run order at most 1.5 MB in 270 entries (the 243 B axes, which come
/// back every 729 runs, and the 27 A axes of the current P1 x P2 block;
/// 512 KiB integrates 2,911), in a sweep's order (one A axis at a time,
/// `pneuma_doe::order`) at most 0.40 MB in 243, the B axes packed (512 KiB
/// still integrates 486; `examples/reuse_budget.rs`).
pub const DEFAULT_REUSE_BUDGET: u64 = 2 << 20;

/// Bytes an entry costs besides its kept steps: key, summary, counters,
/// the map's own slot (an estimate).
const ENTRY_OVERHEAD: usize = 256;

/// The bytes an entry holds, about.
fn entry_bytes(key: &[u8], val: &AxisOutcome) -> usize {
    let steps = val.record.positions.as_ref().map_or(0, |p| p.bytes());
    key.len() + steps + ENTRY_OVERHEAD
}

/// A kept outcome and the position of its next look-up ([`NEVER`] without
/// a plan, or when the plan has no further one).
struct Entry {
    outcome: Arc<AxisOutcome>,
    next: u32,
}

/// The entries, least recently used first out, their bytes and the plan.
struct Entries {
    map: lru::LruCache<Vec<u8>, Entry>,
    bytes: usize,
    plan: Option<Plan>,
}

/// A look-up position that never comes.
const NEVER: u32 = u32::MAX;

/// An entry whose next look-up is more than this many look-ups away, or
/// that would not fit in the budget as it is, is kept with its steps
/// packed ([`AxisSteps::packed`](crate::metrics::AxisSteps::packed): ~0.6
/// of the bytes, read back at each hit for a few more operations a step),
/// and so is every entry of a cache without a plan. On the 3^8 grid
/// in a sweep's order the 243 B axes, held from one 729-run block to the
/// next (each looked up again ~500 look-ups later, in the job of another
/// A axis), are packed, and the A axis of a job, looked up by each of
/// its runs in turn (every second look-up), is not.
const PACK_BEYOND: u32 = 256;

/// The order of the look-ups a sweep will make, known before it starts:
/// for each look-up (A then B of each simulation, in run order) the
/// position of the next look-up of the same key, and for each key (by its
/// hash) the position of its next look-up still to come. 4 bytes a
/// look-up and 16 a key, in two allocations (a list of positions per key
/// cost 92 kB on the 3^8 grid, against 70). A colliding hash, or look-ups
/// out of order, only mislead the policy, never a result: the map itself
/// is keyed on the whole key.
struct Plan {
    next: Vec<u32>,
    coming: HashMap<u64, u32>,
    /// The position of the latest look-up (of the workers together).
    now: u32,
}

impl Plan {
    fn new(hashes: impl IntoIterator<Item = u64>) -> Plan {
        let mut next = Vec::new();
        let mut coming = HashMap::new();
        // The last look-up of each key so far, while the plan is made.
        let mut last: HashMap<u64, u32> = HashMap::new();
        for (at, h) in hashes.into_iter().enumerate() {
            let Ok(at) = u32::try_from(at) else { break };
            if at == NEVER {
                break;
            }
            next.push(NEVER);
            match last.insert(h, at) {
                Some(before) => next[before as usize] = at,
                None => _ = coming.insert(h, at),
            }
        }
        next.shrink_to_fit();
        coming.shrink_to_fit();
        Plan {
            next,
            coming,
            now: 0,
        }
    }

    /// Counts a look-up of the key of hash `h`, and gives the position of
    /// its next one.
    fn look_up(&mut self, h: u64) -> u32 {
        let Some(at) = self.coming.get_mut(&h) else {
            return NEVER;
        };
        self.now = *at;
        if let Some(&after) = self.next.get(*at as usize) {
            *at = after;
        }
        *at
    }

    /// The position of the next look-up still to come of the key of hash
    /// `h` (None: a key not known).
    fn next_use(&self, h: Option<u64>) -> u32 {
        h.and_then(|h| self.coming.get(&h))
            .copied()
            .unwrap_or(NEVER)
    }

    /// Whether the next look-up of the key of hash `h` is far enough away
    /// for its entry to be kept packed (see [`PACK_BEYOND`]).
    fn waits_long(&self, h: Option<u64>) -> bool {
        self.next_use(h).saturating_sub(self.now) > PACK_BEYOND
    }
}

/// The 64-bit hash of a serialised key (SipHash with fixed keys: the same
/// in every process).
fn key_hash(key: &[u8]) -> u64 {
    let mut h = std::hash::DefaultHasher::new();
    h.write(key);
    h.finish()
}

/// The hashes of the keys a run of `p` looks its axes up under, A then B,
/// for [`AxisCache::planned`]; None when its profile is coupled (no axis
/// is looked up).
pub fn lookup_hashes(p: &Params) -> Option<[u64; 2]> {
    let axes = crate::model::uncoupled_axes(p)?;
    KEY.with_borrow_mut(|key| {
        let mut hashes = [0; 2];
        for (h, (axis, mass)) in hashes.iter_mut().zip(axes) {
            key.clear();
            bincode::serialize_into(&mut *key, &AxisJob::new(p, axis, mass)).ok()?;
            *h = key_hash(key);
        }
        Some(hashes)
    })
}

/// Under a plan, evicts the entries looked up again farthest in the future
/// until `bytes` more fit in the budget; false when the new entry, next
/// looked up at `next`, is itself the one to go (then nothing is evicted
/// that would come back sooner).
fn make_room(e: &mut Entries, bytes: usize, next: u32, budget: usize) -> bool {
    if next == NEVER {
        return false;
    }
    while e.bytes + bytes > budget {
        let farthest = e.map.iter().max_by_key(|(_, v)| v.next);
        let Some((k, _)) = farthest.filter(|(_, v)| v.next > next) else {
            return false;
        };
        let k = k.clone();
        if let Some(old) = e.map.pop(&k) {
            e.bytes -= entry_bytes(&k, &old.outcome);
        }
    }
    true
}

/// A bounded map from axis jobs to their outcomes, shared by the workers
/// of a sweep behind one lock (held for a look-up or an insertion, never
/// while integrating). Failed axis runs are not kept.
///
/// Once the byte budget is reached, which entry goes depends on what the
/// cache knows of the look-ups to come:
/// - [`planned`](Self::planned) (a sweep, which knows every run before it
///   starts): the entry looked up again farthest in the future goes, and a
///   new outcome that would be that one is not kept (Belady's rule); an
///   entry is dropped at its last look-up. A full factorial comes back to
///   the axes of its slowest factors cyclically, where recency is the
///   worst guide.
/// - [`new`](Self::new): the least recently used entry goes.
pub struct AxisCache {
    entries: Mutex<Entries>,
    /// The references the map's keys are coded by.
    keys: keys::KeyCoder,
    budget: usize,
    hits: AtomicU64,
    misses: AtomicU64,
}

/// What [`AxisCache::find`] found for a job.
pub(super) enum Lookup {
    /// The stored outcome (a hit).
    Found(Arc<AxisOutcome>),
    /// Not stored: the job's key (its code), to [`AxisCache::store`] its
    /// outcome under.
    Missing(Vec<u8>),
    /// The job could not be serialised: it is never cached.
    Unkeyed,
}

impl AxisCache {
    /// An empty cache of at most `budget` bytes (about).
    pub fn new(budget: u64) -> AxisCache {
        Self::with_plan(budget, None)
    }

    /// An empty cache of at most `budget` bytes that will be asked for the
    /// keys of `hashes` in this order ([`lookup_hashes`] of each run's
    /// parameters, in run order), and so keeps what is used again soonest.
    /// Look-ups out of this order still give the right outcomes.
    pub fn planned(budget: u64, hashes: impl IntoIterator<Item = u64>) -> AxisCache {
        Self::with_plan(budget, Some(Plan::new(hashes)))
    }

    fn with_plan(budget: u64, plan: Option<Plan>) -> AxisCache {
        AxisCache {
            entries: Mutex::new(Entries {
                map: lru::LruCache::unbounded(),
                bytes: 0,
                plan,
            }),
            keys: keys::KeyCoder::default(),
            budget: usize::try_from(budget).unwrap_or(usize::MAX),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
        }
    }

    /// The outcome of `job`: the stored one, or `run()`'s (stored if it
    /// succeeded). Two workers that ask for a new job at once both run it
    /// (the same bits), and one copy is kept.
    pub(super) fn get_or_run(
        &self,
        job: &AxisJob,
        run: impl FnOnce() -> Result<AxisOutcome, SimulationError>,
    ) -> Result<Arc<AxisOutcome>, SimulationError> {
        match self.find(job) {
            Lookup::Found(outcome) => Ok(outcome),
            Lookup::Missing(key) => {
                let outcome = Arc::new(run()?);
                self.store(key, &outcome);
                Ok(outcome)
            }
            Lookup::Unkeyed => run().map(Arc::new),
        }
    }

    /// Looks `job` up, its key serialised into the worker's buffer (a hit
    /// allocates nothing); a hit is counted here, a miss by
    /// [`store`](Self::store).
    pub(super) fn find(&self, job: &AxisJob) -> Lookup {
        KEY.with_borrow_mut(|raw| {
            raw.clear();
            if bincode::serialize_into(&mut *raw, job).is_err() {
                return Lookup::Unkeyed;
            }
            let h = key_hash(raw);
            CODE.with_borrow_mut(|key| {
                self.keys.code(raw, key);
                self.find_coded(key, h)
            })
        })
    }

    /// [`find`](Self::find) of the key coded `key`, of hash `h`.
    fn find_coded(&self, key: &[u8], h: u64) -> Lookup {
        let mut e = self.lock();
        let next = e.plan.as_mut().map(|p| p.look_up(h));
        let Some(found) = e.map.get_mut(key) else {
            return Lookup::Missing(key.to_vec());
        };
        self.hits.fetch_add(1, Ordering::Relaxed);
        let outcome = Arc::clone(&found.outcome);
        match next {
            // Its last use: the entry goes now.
            Some(NEVER) => {
                if let Some((k, old)) = e.map.pop_entry(key) {
                    e.bytes -= entry_bytes(&k, &old.outcome);
                }
            }
            Some(next) => found.next = next,
            None => {}
        }
        Lookup::Found(outcome)
    }

    /// Keeps `outcome`, integrated after [`find`](Self::find) missed `key`,
    /// evicting entries beyond the budget (see [`AxisCache`]).
    pub(super) fn store(&self, key: Vec<u8>, outcome: &Arc<AxisOutcome>) {
        self.misses.fetch_add(1, Ordering::Relaxed);
        let h = self.keys.decode(&key).map(|raw| key_hash(&raw));
        let pack = {
            let e = self.lock();
            let short = e.bytes + entry_bytes(&key, outcome) > self.budget;
            short || e.plan.as_ref().is_none_or(|p| p.waits_long(h))
        };
        let outcome = &match &outcome.record.positions {
            // Packed outside the lock; the caller keeps the plain steps.
            Some(steps) if pack => Arc::new(AxisOutcome {
                record: AxisRecord {
                    positions: Some(steps.packed()),
                    ..outcome.record
                },
                stats: outcome.stats,
            }),
            _ => Arc::clone(outcome),
        };
        let bytes = entry_bytes(&key, outcome);
        if bytes > self.budget {
            return;
        }
        let mut e = self.lock();
        let e = &mut *e;
        let next = e.plan.as_ref().map_or(NEVER, |p| p.next_use(h));
        if e.plan.is_some() && !make_room(e, bytes, next, self.budget) {
            return;
        }
        let entry = Entry {
            outcome: Arc::clone(outcome),
            next,
        };
        if let Some((k, old)) = e.map.push(key, entry) {
            e.bytes -= entry_bytes(&k, &old.outcome);
        }
        e.bytes += bytes;
        while e.bytes > self.budget {
            let Some((k, old)) = e.map.pop_lru() else {
                break;
            };
            e.bytes -= entry_bytes(&k, &old.outcome);
        }
    }

    /// The entries; a worker that panicked while holding the lock left
    /// them whole (every update is a single map operation and its count).
    fn lock(&self) -> std::sync::MutexGuard<'_, Entries> {
        self.entries
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Axis runs taken from the cache, and integrated, so far.
    pub fn counts(&self) -> (u64, u64) {
        (
            self.hits.load(Ordering::Relaxed),
            self.misses.load(Ordering::Relaxed),
        )
    }

    /// Entries held now, and their bytes (about).
    pub fn held(&self) -> (usize, usize) {
        let e = self.lock();
        (e.map.len(), e.bytes)
    }
}
