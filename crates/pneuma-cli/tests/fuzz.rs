//! A bounded random-mutation fuzzer through the real binary. It mutates
//! configs, studies, csv designs, response files and runs.csv before a
//! resume, and flags any exit other than 0, 1 or 2, panic text, a hang, or
//! memory over a limit (the child runs under `ulimit -v`). A hang is judged
//! on the child's CPU time, not on wall time, so that a slow valid case on
//! a loaded machine is not one (see [`Limits`]).
//!
//! `cargo test --release -p pneuma-cli --test fuzz` runs `PNEUMA_FUZZ_CASES`
//! cases (default 600, about a minute on 2 cores) from `PNEUMA_FUZZ_SEED`
//! (default 1). A failing case is written to `target/fuzz-findings/` with
//! the command that ran it; keep each finding as a file in tests/data/bad.
//! `PNEUMA_FUZZ_WORKERS` (default 2) cases run at once; `PNEUMA_FUZZ_BIN`
//! runs another build of the binary.

mod common;
use common::root;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// When a running child counts as hung.
#[derive(Clone, Copy, Debug)]
struct Limits {
    /// CPU time (user + system, all threads) it may use: a busy hang. A
    /// loaded machine gives a case less CPU a second, not more work.
    cpu: Duration,
    /// Wall time it may go without using any CPU: a blocked hang (a
    /// deadlock, a wait that never ends). A runnable process gets CPU every
    /// scheduler period however loaded the machine is.
    stall: Duration,
    /// Wall time in all: a backstop for a child that trickles CPU forever.
    wall: Duration,
}

/// The fuzzer's limits: 20 s of CPU is far beyond any valid case (they
/// are cut to short horizons), which runs in well under a second of CPU.
const LIMITS: Limits = Limits {
    cpu: Duration::from_secs(20),
    stall: Duration::from_secs(20),
    wall: Duration::from_secs(300),
};
/// Virtual memory limit of a case (KiB).
const MEMORY_KIB: u64 = 4 * 1024 * 1024;

/// Values that find edges: zero, signs, extremes, subnormals, non-numbers.
const EXTREMES: [&str; 18] = [
    "0",
    "-0.0",
    "-1",
    "1e308",
    "-1e308",
    "5e-324",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "1e20",
    "18446744073709551615",
    "4294967296",
    "0.5",
    "2",
    "\"x\"",
    "[]",
    "true",
];

/// What one case runs: a subcommand over a mutated input file.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Config,
    Study,
    CsvDesign,
    Responses,
    Resume,
}

struct Seeds {
    configs: Vec<String>,
    studies: Vec<String>,
}

fn seeds() -> Seeds {
    let mut studies = Vec::new();
    let mut configs = vec![
        String::new(),
        "[simulation]\nt_end = 0.3\n".into(),
        "profile = \"physical\"\n[cylinder_a]\nstroke = 0.3\n[cylinder_b.friction]\ncoulomb = 20.0\n".into(),
    ];
    for dir in ["studies", "tests/data/bad"] {
        let Ok(entries) = std::fs::read_dir(root().join(dir)) else {
            continue;
        };
        let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
        paths.sort();
        for p in paths {
            let name = p
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            let Ok(text) = std::fs::read_to_string(&p) else {
                continue;
            };
            // Grids of thousands of runs would make a case slow, not wrong.
            if name.starts_with("grid-") || text.len() > 20_000 {
                continue;
            }
            if name.starts_with("config-") {
                configs.push(text);
            } else if name.ends_with(".toml") && text.contains("[study]") {
                studies.push(short_horizon(&text));
            }
        }
    }
    Seeds { configs, studies }
}

/// Cuts a study's horizon so that its runs are quick.
fn short_horizon(text: &str) -> String {
    if text.contains("t_end") {
        text.to_string()
    } else {
        text.replacen("[study]\n", "[study]\nt_end = 0.4\n", 1)
    }
}

fn pick<'a, T>(rng: &mut ChaCha8Rng, items: &'a [T]) -> &'a T {
    &items[(rng.next_u64() % items.len() as u64) as usize]
}

/// One random mutation of a text.
fn mutate(rng: &mut ChaCha8Rng, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    if lines.is_empty() {
        lines.push(String::new());
    }
    let i = (rng.next_u64() % lines.len() as u64) as usize;
    match rng.next_u64() % 9 {
        // A number (or the value after `=`) replaced by an extreme.
        0..=2 => {
            let v = *pick(rng, &EXTREMES);
            if let Some((k, _)) = lines[i].split_once('=') {
                lines[i] = format!("{k}= {v}");
            } else {
                lines[i] = replace_number(&lines[i], v);
            }
        }
        3 => {
            lines.remove(i);
        }
        4 => {
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        5 => {
            let j = (rng.next_u64() % lines.len() as u64) as usize;
            lines.swap(i, j);
        }
        6 => {
            let bytes = text.as_bytes();
            let cut = (rng.next_u64() % (bytes.len() as u64 + 1)) as usize;
            return String::from_utf8_lossy(&bytes[..cut]).into_owned();
        }
        7 => {
            let junk = *pick(
                rng,
                &[
                    "\u{0}",
                    "\u{1b}[2J",
                    "|",
                    "\n",
                    "\"",
                    "é",
                    "[[factor]]",
                    "k".repeat(5000).leak(),
                ],
            );
            let at = (rng.next_u64() % (lines[i].len() as u64 + 1)) as usize;
            let at = (0..=at)
                .rev()
                .find(|&a| lines[i].is_char_boundary(a))
                .unwrap_or(0);
            lines[i].insert_str(at, junk);
        }
        _ => {
            let key = *pick(
                rng,
                &[
                    "simulation.max_wall_time = 1e-6",
                    "simulation.method = \"dopri5\"",
                    "simulation.max_steps = 50",
                    "cylinder_a.valve.time_constant = 0.01",
                    "options.coupled = true",
                    "end_stops.push_only = true",
                    "setpoint.target = 0.39",
                    "simulation.band_centre = \"setpoint\"",
                ],
            );
            lines.insert(i, key.to_string());
        }
    }
    lines.join("\n") + "\n"
}

/// Replaces the first number-looking token of a line.
fn replace_number(line: &str, v: &str) -> String {
    let start = line.find(|c: char| c.is_ascii_digit());
    match start {
        Some(s) => {
            let end = line[s..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+'))
                .map_or(line.len(), |e| s + e);
            format!("{}{v}{}", &line[..s], &line[end..])
        }
        None => line.to_string(),
    }
}

/// Outcome of one case: its exit status, and what is wrong (None when it
/// behaved).
fn run_case(dir: &Path, args: &[String]) -> (Option<i32>, Option<String>) {
    match run_checked(dir, args) {
        Ok(code) => (code, None),
        Err(why) => (None, Some(why)),
    }
}

fn run_checked(dir: &Path, args: &[String]) -> Result<Option<i32>, String> {
    let bin =
        std::env::var("PNEUMA_FUZZ_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_pneuma").into());
    let script = format!("ulimit -v {MEMORY_KIB}; exec \"$0\" \"$@\"");
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg(bin)
        .args(args)
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", "1")
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("spawn failed: {e}"))?;
    let stderr = watch(&mut child, LIMITS)?;
    let code = child
        .wait()
        .map_err(|e| format!("wait failed: {e}"))?
        .code();
    let stderr = String::from_utf8_lossy(&stderr);
    if !matches!(code, Some(0..=2)) {
        return Err(format!("exit {code:?} (signal or crash): {stderr}"));
    }
    if stderr.contains("panicked") || stderr.contains("memory allocation") {
        return Err(format!("panic text: {stderr}"));
    }
    if code == Some(2) && !stderr.starts_with("error:") {
        return Err(format!("exit 2 without an error message: {stderr}"));
    }
    Ok(code)
}

/// Waits for `child` to exit and returns its stderr (read all along, so a
/// full pipe cannot stall it), or kills it and says why it counts as hung.
fn watch(child: &mut Child, limits: Limits) -> Result<Vec<u8>, String> {
    let mut pipe = child.stderr.take();
    let reader = std::thread::spawn(move || {
        let mut text = Vec::new();
        if let Some(p) = pipe.as_mut() {
            let _ = p.read_to_end(&mut text);
        }
        text
    });
    let start = Instant::now();
    let (mut cpu, mut progress) = (Duration::ZERO, start);
    let hang = loop {
        match child.try_wait() {
            Ok(Some(_)) => break None,
            Ok(None) => {}
            Err(e) => break Some(format!("wait failed: {e}")),
        }
        // Without /proc, wall time stands in for CPU time.
        let now = cpu_time(child.id()).unwrap_or_else(|| start.elapsed());
        if now > cpu {
            (cpu, progress) = (now, Instant::now());
        }
        if cpu > limits.cpu {
            break Some(format!("hang: {cpu:?} of CPU (limit {:?})", limits.cpu));
        }
        if progress.elapsed() > limits.stall {
            break Some(format!(
                "hang: blocked, no CPU used for {:?} (after {cpu:?} of CPU)",
                limits.stall
            ));
        }
        if start.elapsed() > limits.wall {
            break Some(format!(
                "hang: still running after {:?} of wall time ({cpu:?} of CPU)",
                limits.wall
            ));
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    if let Some(why) = hang {
        let _ = child.kill();
        let _ = child.wait();
        return Err(why);
    }
    reader
        .join()
        .map_err(|_| "stderr reader panicked".to_string())
}

/// CPU time (user + system, summed over its threads) a live process has
/// used, from /proc/<pid>/stat; None where that cannot be read.
fn cpu_time(pid: u32) -> Option<Duration> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The fields after the command name (in parentheses, which may hold
    // spaces) start at field 3; utime and stime are fields 14 and 15.
    let fields: Vec<&str> = stat.get(stat.rfind(')')? + 2..)?.split(' ').collect();
    let ticks = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    // SAFETY: sysconf reads a constant of the system.
    let per_second = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    (per_second > 0).then(|| Duration::from_secs_f64(ticks as f64 / per_second as f64))
}

/// Makes one case's files in `dir` and returns its command line.
fn make_case(rng: &mut ChaCha8Rng, seeds: &Seeds, dir: &Path, kind: Kind) -> Vec<String> {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    match kind {
        Kind::Config => {
            let text = pick(rng, &seeds.configs).clone();
            std::fs::write(dir.join("c.toml"), mutate(rng, &text)).unwrap();
            s(&["simulate", "c.toml"])
        }
        Kind::Study => {
            let text = pick(rng, &seeds.studies).clone();
            std::fs::write(dir.join("s.toml"), mutate(rng, &text)).unwrap();
            s(&["sweep", "-q", "--no-plots", "--out", "out", "s.toml"])
        }
        Kind::CsvDesign => {
            let csv = mutate(rng, "P1,P2\n1,1\n1,2\n2,1\n2,2\n3,3\n");
            std::fs::write(dir.join("d.csv"), csv).unwrap();
            let study = "[study]\nname = \"f\"\ndesign = \"csv\"\npath = \"d.csv\"\nt_end = 0.4\n[[factor]]\nname = \"P1\"\nparameters = \"load_mass\"\nlevels = [1.0, 2.0, 3.0]\n[[factor]]\nname = \"P2\"\nparameters = \"cylinder_a.gain\"\nlevels = [8.0, 10.0, 12.0]\n";
            std::fs::write(dir.join("s.toml"), study).unwrap();
            s(&["sweep", "-q", "--no-plots", "--out", "out", "s.toml"])
        }
        Kind::Responses => {
            let ys = "0.63,0.60\n0.70,0.71\n0.55,0.52\n0.81,0.80\n0.49,0.47\n0.66,0.69\n0.72,0.75\n0.58,0.59\n0.61,0.62\n";
            std::fs::write(dir.join("y.csv"), mutate(rng, ys)).unwrap();
            let sn = *pick(
                rng,
                &["smaller-is-better", "larger-is-better", "nominal-is-best"],
            );
            s(&[
                "analyze",
                "--design",
                "L9",
                "--responses",
                "y.csv",
                "--sn",
                sn,
            ])
        }
        Kind::Resume => {
            let study = seeds
                .studies
                .iter()
                .find(|t| t.contains("name = \"l9\""))
                .unwrap_or(&seeds.studies[0]);
            std::fs::write(dir.join("s.toml"), study).unwrap();
            s(&[
                "sweep",
                "-q",
                "--no-plots",
                "--resume",
                "--out",
                "out",
                "s.toml",
            ])
        }
    }
}

/// A finished sweep's runs.csv of the l9 study, made once and mutated for
/// resume cases.
fn resume_fixture(dir: &Path, seeds: &Seeds) -> Option<String> {
    let study = seeds.studies.iter().find(|t| t.contains("name = \"l9\""))?;
    std::fs::write(dir.join("s.toml"), study).ok()?;
    run_case(
        dir,
        &[
            "sweep".into(),
            "-q".into(),
            "--no-plots".into(),
            "--out".into(),
            "out".into(),
            "s.toml".into(),
        ],
    );
    std::fs::read_to_string(dir.join("out/runs.csv")).ok()
}

#[test]
fn mutated_inputs_never_crash_hang_or_exhaust_memory() {
    let cases: usize = std::env::var("PNEUMA_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(600);
    let seed: u64 = std::env::var("PNEUMA_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let seeds = seeds();
    assert!(
        seeds.studies.len() > 5 && seeds.configs.len() > 5,
        "no seed files found"
    );
    let base = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-{}", std::process::id()));
    let findings_dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("../fuzz-findings");
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    let fixture_dir = base.join("fixture");
    std::fs::create_dir_all(&fixture_dir).unwrap();
    let runs_csv = resume_fixture(&fixture_dir, &seeds).expect("l9 fixture sweep");
    let copy = std::fs::read_to_string(fixture_dir.join("out/study.toml")).unwrap();
    let workers: usize = std::env::var("PNEUMA_FUZZ_WORKERS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2);
    let results: Vec<(usize, [usize; 3], Vec<String>)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let (seeds, base, runs_csv, copy) = (&seeds, &base, &runs_csv, &copy);
                scope.spawn(move || {
                    let mut counts = [0usize; 3];
                    let mut findings = Vec::new();
                    let mut done = 0;
                    for case in (w..cases).step_by(workers) {
                        let mut rng =
                            ChaCha8Rng::seed_from_u64(seed.wrapping_mul(1_000_003) + case as u64);
                        let kind = *pick(
                            &mut rng,
                            &[
                                Kind::Config,
                                Kind::Study,
                                Kind::Study,
                                Kind::CsvDesign,
                                Kind::Responses,
                                Kind::Resume,
                            ],
                        );
                        let dir = base.join(format!("case-{case}"));
                        std::fs::create_dir_all(&dir).unwrap();
                        if let Kind::Resume = kind {
                            std::fs::create_dir_all(dir.join("out")).unwrap();
                            std::fs::write(dir.join("out/runs.csv"), mutate(&mut rng, runs_csv))
                                .unwrap();
                            std::fs::write(dir.join("out/study.toml"), copy).unwrap();
                        }
                        let args = make_case(&mut rng, seeds, &dir, kind);
                        let (code, problem) = run_case(&dir, &args);
                        if let Some(c @ 0..=2) = code {
                            counts[c as usize] += 1;
                        }
                        match problem {
                            None => {
                                let _ = std::fs::remove_dir_all(&dir);
                            }
                            Some(why) => findings.push(format!(
                                "case {case} ({kind:?}) `pneuma {}` in {}: {why}",
                                args.join(" "),
                                dir.display()
                            )),
                        }
                        done += 1;
                    }
                    (done, counts, findings)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let total: usize = results.iter().map(|r| r.0).sum();
    let findings: Vec<&String> = results.iter().flat_map(|r| &r.2).collect();
    let mut codes = [0usize; 3];
    for r in &results {
        for (c, n) in codes.iter_mut().zip(r.1) {
            *c += n;
        }
    }
    eprintln!(
        "fuzz: {total} cases from seed {seed}: exit 0 {}, exit 1 {}, exit 2 {}; {} findings",
        codes[0],
        codes[1],
        codes[2],
        findings.len()
    );
    if !findings.is_empty() {
        let _ = std::fs::create_dir_all(&findings_dir);
        let text: Vec<&str> = findings.iter().map(|s| s.as_str()).collect();
        let _ = std::fs::write(
            findings_dir.join(format!("seed-{seed}.txt")),
            text.join("\n"),
        );
    }
    assert!(
        findings.is_empty(),
        "{} findings:\n{}",
        findings.len(),
        findings
            .iter()
            .take(10)
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert_eq!(total, cases);
    let _ = std::fs::remove_dir_all(&base);
}

/// Spawns `program args` with its stderr piped, as the cases are.
fn spawn(program: &str, args: &[&str]) -> Child {
    Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The watcher catches a busy hang by its CPU time.
#[test]
fn a_busy_loop_is_a_hang() {
    let limits = Limits {
        cpu: Duration::from_millis(300),
        stall: Duration::from_secs(600),
        wall: Duration::from_secs(600),
    };
    let mut child = spawn("sh", &["-c", "while :; do :; done"]);
    let why = watch(&mut child, limits).unwrap_err();
    assert!(why.contains("of CPU (limit"), "{why}");
    // On Linux the limit is on CPU time, not on its wall-time stand-in.
    #[cfg(target_os = "linux")]
    assert!(cpu_time(std::process::id()).is_some());
}

/// The watcher catches a blocked hang, which uses no CPU, and lets a
/// short wait and its stderr through.
#[test]
fn a_blocked_child_is_a_hang() {
    let limits = Limits {
        cpu: Duration::from_secs(600),
        stall: Duration::from_millis(300),
        wall: Duration::from_secs(600),
    };
    let mut child = spawn("sleep", &["600"]);
    let why = watch(&mut child, limits).unwrap_err();
    assert!(why.contains("blocked"), "{why}");
    let limits = Limits {
        stall: Duration::from_secs(60),
        ..limits
    };
    let mut child = spawn("sh", &["-c", "sleep 0.2; echo done >&2"]);
    assert_eq!(watch(&mut child, limits).unwrap(), b"done\n");
}
