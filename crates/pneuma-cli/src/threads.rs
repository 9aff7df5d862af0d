//! The worker pool: `--threads N` (or RAYON_NUM_THREADS) checked before any
//! thread is spawned, so a bad count is an input error, not a panic.

use crate::exit::Failure;
use anyhow::anyhow;

/// At most this many threads per logical CPU: more only costs memory and
/// start-up time (each rayon worker has its own stack).
const MAX_PER_CPU: usize = 4;

/// The largest thread count accepted on this machine.
fn max_threads() -> usize {
    MAX_PER_CPU * std::thread::available_parallelism().map_or(1, usize::from)
}

/// Checks a requested thread count; `what` names where it came from.
fn check(n: usize, what: &str) -> Result<usize, Failure> {
    let max = max_threads();
    if n == 0 {
        return Err(Failure::Input(anyhow!("{what} = 0: must be at least 1")));
    }
    if n > max {
        return Err(Failure::Input(anyhow!(
            "{what} = {n}: at most {max} ({MAX_PER_CPU} x the logical CPUs) on this machine"
        )));
    }
    Ok(n)
}

/// Sets up the global pool from `--threads`, else from RAYON_NUM_THREADS,
/// else one thread per logical CPU; the calling thread is one of them.
pub fn setup(requested: Option<usize>) -> Result<(), Failure> {
    let n = match requested {
        Some(n) => check(n, "--threads")?,
        None => match std::env::var("RAYON_NUM_THREADS") {
            Ok(v) if !v.trim().is_empty() => {
                let n = v.trim().parse().map_err(|_| {
                    Failure::Input(anyhow!("RAYON_NUM_THREADS = {v:?}: not a whole number"))
                })?;
                check(n, "RAYON_NUM_THREADS")?
            }
            _ => std::thread::available_parallelism().map_or(1, usize::from),
        },
    };
    // The calling thread is one of the n: the sweep's deliveries, the
    // study's checks and the analysis run on it beside n - 1 workers, so
    // no (n+1)-th thread idles and spins for a core the work needs. Built
    // as a pool of its own, not the global one, because `build_global`
    // waits until every worker has started (0.9 ms for one more thread,
    // idle; several under load): this thread reads the study meanwhile,
    // and each worker joins in when it is up. Every rayon call of this
    // thread goes to its own pool; the pool lives as long as the process.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .use_current_thread()
        .build()
        .map_err(|e| Failure::Run(anyhow!("setting up {n} threads: {e}")))?;
    if POOL.set(pool).is_err() {
        return Err(Failure::Run(anyhow!("the worker pool was set up twice")));
    }
    Ok(())
}

/// The pool of [`setup`], kept so that its workers live.
static POOL: std::sync::OnceLock<rayon::ThreadPool> = std::sync::OnceLock::new();
