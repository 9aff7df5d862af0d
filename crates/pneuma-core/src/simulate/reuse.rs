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
//! thread, so a reused outcome is the same bits as a fresh one.

use super::split::{AxisJob, AxisOutcome};
use super::SimulationError;
use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

thread_local! {
    /// Each worker's buffer for the key being looked up: serialised in
    /// place, so a look-up allocates nothing once the buffer has grown to a
    /// key's size; only a miss copies it into the map.
    static KEY: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

/// Default byte budget of a sweep's [`AxisCache`]: 2 MiB, about 55 axis
/// runs of 500 steps (72 bytes a step) or 550 of 50. On the 3^8 grid it
/// holds the axis runs of the current block of axis A's factors and most of
/// axis B's (1,932 axis integrations instead of 13,122; 486 are distinct);
/// a larger budget saves little time and costs peak memory.
pub const DEFAULT_REUSE_BUDGET: u64 = 2 << 20;

/// Bytes an entry costs besides its kept steps: key, summary, counters,
/// the map's own slot (an estimate).
const ENTRY_OVERHEAD: usize = 256;

/// The bytes an entry holds, about.
fn entry_bytes(key: &[u8], val: &AxisOutcome) -> usize {
    let steps = val.record.positions.as_ref().map_or(0, |p| p.capacity());
    key.len() + steps * std::mem::size_of::<crate::ode::DenseStep<1>>() + ENTRY_OVERHEAD
}

/// The entries, least recently used first out, and their bytes.
struct Entries {
    map: lru::LruCache<Vec<u8>, Arc<AxisOutcome>>,
    bytes: usize,
}

/// A bounded map from axis jobs to their outcomes, shared by the workers
/// of a sweep behind one lock (held for a look-up or an insertion, never
/// while integrating). Once the byte budget is reached the least recently
/// used entries go: a full factorial in run order comes back to an axis
/// after a fixed number of runs, so recency is what predicts reuse. Failed
/// axis runs are not kept.
pub struct AxisCache {
    entries: Mutex<Entries>,
    budget: usize,
    hits: AtomicU64,
    misses: AtomicU64,
}

/// What [`AxisCache::find`] found for a job.
pub(super) enum Lookup {
    /// The stored outcome (a hit).
    Found(Arc<AxisOutcome>),
    /// Not stored: the job's key, to [`AxisCache::store`] its outcome under.
    Missing(Vec<u8>),
    /// The job could not be serialised: it is never cached.
    Unkeyed,
}

impl AxisCache {
    /// An empty cache of at most `budget` bytes (about).
    pub fn new(budget: u64) -> AxisCache {
        AxisCache {
            entries: Mutex::new(Entries {
                map: lru::LruCache::unbounded(),
                bytes: 0,
            }),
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
        KEY.with_borrow_mut(|key| {
            key.clear();
            if bincode::serialize_into(&mut *key, job).is_err() {
                return Lookup::Unkeyed;
            }
            match self.lock().map.get(key.as_slice()) {
                Some(found) => {
                    self.hits.fetch_add(1, Ordering::Relaxed);
                    Lookup::Found(Arc::clone(found))
                }
                None => Lookup::Missing(key.clone()),
            }
        })
    }

    /// Keeps `outcome`, integrated after [`find`](Self::find) missed `key`,
    /// evicting the least recently used entries beyond the budget.
    pub(super) fn store(&self, key: Vec<u8>, outcome: &Arc<AxisOutcome>) {
        self.misses.fetch_add(1, Ordering::Relaxed);
        let bytes = entry_bytes(&key, outcome);
        if bytes > self.budget {
            return;
        }
        let mut e = self.lock();
        if let Some((k, old)) = e.map.push(key, Arc::clone(outcome)) {
            e.bytes -= entry_bytes(&k, &old);
        }
        e.bytes += bytes;
        while e.bytes > self.budget {
            let Some((k, old)) = e.map.pop_lru() else {
                break;
            };
            e.bytes -= entry_bytes(&k, &old);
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
