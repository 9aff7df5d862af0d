//! Issue 16 item 3: no per-step storage grows with the step count. A
//! DOPRI5 run on the stiff paper model takes about 450,000 steps a second
//! of horizon; past 2^16 kept steps the settling and rise times come from a
//! second pass, so the peak memory is the same for a 4 times longer
//! horizon, and the metrics equal those of the one-pass route (all steps
//! kept, in this process).

mod common;
use common::{bin, temp_dir};
use pneuma_core::config::params_from_toml;
use pneuma_core::simulate::simulate_with_position_cap;
use std::io::Read;
use std::process::Stdio;

fn config(t_end: f64) -> String {
    format!("[simulation]\nmethod = \"dopri5\"\nt_end = {t_end:?}\nmax_steps = 1000000000\n")
}

/// `pneuma simulate CONFIG --json` for horizon `t_end`: its JSON and its
/// peak resident memory (KiB, the kernel's ru_maxrss of that child alone).
#[allow(clippy::zombie_processes)] // reaped by wait4, for its rusage
fn simulate_json(t_end: f64) -> (serde_json::Value, i64) {
    let dir = temp_dir(&format!("dopri-{t_end}"));
    let cfg = dir.join("dopri5.toml");
    std::fs::write(&cfg, config(t_end)).unwrap();
    let mut child = bin()
        .arg("simulate")
        .arg(&cfg)
        .arg("--json")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut text = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut text)
        .unwrap();
    let mut status = 0;
    // SAFETY: a plain wait for our own child, with valid out-pointers.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as i32);
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "{text}"
    );
    (serde_json::from_str(&text).unwrap(), usage.ru_maxrss)
}

#[test]
fn a_long_dopri5_run_keeps_flat_memory_and_the_one_pass_metrics() {
    let (short, rss_short) = simulate_json(0.5);
    let (long, rss_long) = simulate_json(2.0);
    let steps = |v: &serde_json::Value| v["steps"].as_u64().unwrap();
    assert!(steps(&short) > 150_000, "{}", steps(&short));
    assert!(steps(&long) > 3 * steps(&short), "{}", steps(&long));
    // Every step kept would cost axis A 48 bytes (`AxisSteps`): over 7 MB
    // for the short horizon against the cap's 3 MiB, and over three times
    // that for the long one.
    assert!(
        rss_long < rss_short + 3 * 1024,
        "peak RSS {rss_long} KiB at t_end 2 against {rss_short} KiB at 0.5"
    );
    assert!(rss_long < 40 * 1024, "peak RSS {rss_long} KiB");
    // The same metrics as keeping every step, to the bit (JSON numbers are
    // shortest round-trip text).
    let p = params_from_toml(&config(0.5)).unwrap();
    let run = simulate_with_position_cap(&p, usize::MAX).unwrap();
    let one_pass = serde_json::to_value(&run.metrics).unwrap();
    for (key, value) in one_pass.as_object().unwrap() {
        assert_eq!(&short[key], value, "{key}");
    }
    assert_eq!(steps(&short), run.stats.steps as u64);
}
