//! The axis look-up hashes of a study's runs, made while its runs are
//! validated ([`Study::from_file`](super::Study::from_file)) and handed
//! over to the sweep that plans by them
//! ([`crate::runner::scheduled_cache`]): each run's parameters are then
//! made twice (validation, simulation) instead of three times, about
//! 1.5 µs a simulation on one thread.

use std::sync::Mutex;

/// The hashes of every simulation of runs 1..=n, run after run, noise
/// conditions in order ([`pneuma_core::simulate::lookup_hashes`]; None
/// where no axis is looked up), until a sweep takes them. A clone of the
/// study starts without them (its sweep makes its own).
#[derive(Default)]
pub(crate) struct AxisKeys(Mutex<Option<Vec<Option<[u64; 2]>>>>);

impl AxisKeys {
    pub(crate) fn new(hashes: Vec<Option<[u64; 2]>>) -> AxisKeys {
        AxisKeys(Mutex::new(Some(hashes)))
    }

    /// The hashes of runs `todo` (1-based, `per_run` simulations each),
    /// taken: None when taken before or when `todo` is not within them.
    pub(crate) fn take(
        &self,
        todo: std::ops::Range<usize>,
        per_run: usize,
    ) -> Option<Vec<Option<[u64; 2]>>> {
        let mut kept = self.0.lock().ok()?.take()?;
        let (from, to) = (
            (todo.start.checked_sub(1)?) * per_run,
            todo.end.checked_sub(1)? * per_run,
        );
        if from > to || to > kept.len() {
            return None;
        }
        kept.truncate(to);
        kept.drain(..from);
        Some(kept)
    }
}

impl Clone for AxisKeys {
    fn clone(&self) -> AxisKeys {
        AxisKeys::default()
    }
}

impl std::fmt::Debug for AxisKeys {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let held = self.0.lock().ok().and_then(|k| k.as_ref().map(Vec::len));
        write!(f, "AxisKeys({held:?})")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_of_runs_is_taken_once() {
        let keys = AxisKeys::new((0..8).map(|i| Some([i, i])).collect());
        assert_eq!(
            keys.take(2..4, 2),
            Some((2..6).map(|i| Some([i, i])).collect())
        );
        assert_eq!(keys.take(2..4, 2), None);
        let keys = AxisKeys::new(vec![None; 4]);
        assert_eq!(keys.take(1..6, 1), None, "beyond the runs");
        let keys = AxisKeys::new(vec![None; 4]);
        assert_eq!(format!("{:?}", keys.clone()), "AxisKeys(None)");
        assert_eq!(keys.take(1..5, 1).map(|k| k.len()), Some(4));
    }
}
