//! What the sweep tests share: the studies folder and a sweep's runs.csv.

use pneuma_doe::study::Study;
use pneuma_doe::sweep::{sweep, SweepOptions};

/// The repository's studies/ folder.
pub const STUDIES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../studies");

/// The bytes of runs.csv from sweeping `study` on `threads` threads, with
/// axis reuse and SIMD lanes on or off.
pub fn runs_csv(study: &Study, threads: usize, reuse: bool, lanes: bool) -> Vec<u8> {
    let dir = std::env::temp_dir().join(format!(
        "pneuma-sweep-test-{}-{}-{threads}-{reuse}-{lanes}",
        std::process::id(),
        study.file.study.name,
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let options = SweepOptions {
        out_dir: dir.clone(),
        resume: false,
        check_full: false,
        reuse,
        lanes,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| sweep(study, &options, |_, _| {}))
        .expect("sweep");
    let bytes = std::fs::read(dir.join("runs.csv")).expect("runs.csv");
    let _ = std::fs::remove_dir_all(&dir);
    bytes
}
