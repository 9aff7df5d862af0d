//! Sweeps: the paper's L9 and the 81-run full factorial of the same four
//! factors, on rayon pools of 1 and 2 threads; and the Taguchi analysis
//! alone (S/N, response tables, both ANOVAs) on an L9 and an L27.

use criterion::{criterion_group, criterion_main, Criterion};
use pneuma_core::ode::Isa;
use pneuma_core::simulate::{joint_on_lanes, simulate_many, AxisCache, DEFAULT_REUSE_BUDGET};
use pneuma_doe::analysis::SnType;
use pneuma_doe::analyze;
use pneuma_doe::design::orthogonal;
use pneuma_doe::runner::{run_ordered, run_ordered_with};
use pneuma_doe::study::Study;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

const STUDIES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../studies");

/// studies/l9.toml, and the same four factors as a 3^4 full factorial.
fn studies() -> [(&'static str, Study); 2] {
    let dir = Path::new(STUDIES);
    let text = std::fs::read_to_string(dir.join("l9.toml")).expect("studies/l9.toml");
    let l9 = Study::from_toml(&text, dir).expect("l9 study");
    // Full factorial: no column assignment, no paper reference column.
    let full: String = text
        .split("[reference]")
        .next()
        .unwrap()
        .lines()
        .filter(|l| !l.trim_start().starts_with("column"))
        .map(|l| {
            if l.trim_start().starts_with("design") {
                "design = \"full-factorial\"".to_string()
            } else if l.trim_start().starts_with("name = \"l9\"") {
                "name = \"full81\"".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let full = Study::from_toml(&full, dir).expect("full-factorial study");
    assert_eq!(full.run_count(), 81);
    [("l9", l9), ("full81", full)]
}

fn sweeps(c: &mut Criterion) {
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(5));
    for (name, study) in studies() {
        let todo = 1..study.run_count() + 1;
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            g.bench_function(format!("{name}/threads={threads}"), |b| {
                b.iter(|| {
                    pool.install(|| {
                        let mut n = 0;
                        run_ordered(
                            &study,
                            todo.clone(),
                            |r| study.run_spec(r),
                            |rec| -> Result<(), ()> {
                                black_box(rec);
                                n += 1;
                                Ok(())
                            },
                        )
                        .unwrap();
                        assert_eq!(n, todo.len());
                    })
                })
            });
        }
    }
    g.finish();
}

fn analysis(c: &mut Criterion) {
    let mut g = c.benchmark_group("analysis");
    for name in ["L9", "L27"] {
        let design = orthogonal::lookup(name).unwrap();
        let names: Vec<String> = (1..=design.n_factors()).map(|j| format!("F{j}")).collect();
        // Deterministic responses with factor effects and a little spread.
        let responses: Vec<Vec<f64>> = design
            .runs()
            .enumerate()
            .map(|(i, row)| {
                let base: f64 = row
                    .iter()
                    .enumerate()
                    .map(|(j, &l)| 0.1 * (j + 1) as f64 * l as f64)
                    .sum();
                vec![1.0 + base, 1.05 + base + 0.01 * i as f64]
            })
            .collect();
        g.bench_function(name, |b| {
            b.iter(|| {
                analyze(
                    &design,
                    &names,
                    black_box(&responses),
                    SnType::SmallerIsBetter,
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

/// The 6,561-run grid (studies/grid-6561.toml, paper profile: each run's
/// two axes integrated apart) on 2 threads, every run's record made and
/// dropped: the engine part of `pneuma sweep studies/grid-6561.toml`.
fn grid(c: &mut Criterion) {
    let mut g = c.benchmark_group("grid");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(30));
    let study = Study::from_file(&Path::new(STUDIES).join("grid-6561.toml")).expect("grid study");
    let todo = 1..study.run_count() + 1;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    g.bench_function("grid-6561/threads=2", |b| {
        b.iter(|| {
            pool.install(|| {
                run_ordered(
                    &study,
                    todo.clone(),
                    |r| study.run_spec(r),
                    |rec| -> Result<(), ()> {
                        black_box(rec);
                        Ok(())
                    },
                )
                .unwrap();
            })
        })
    });
    g.finish();
}

/// The 729- and 6,561-run grids on 2 threads with sweep-level reuse of
/// identical axis runs (a fresh cache of the default budget per sweep, as
/// `pneuma sweep` makes) and without (`--no-reuse`): the same records.
fn reuse(c: &mut Criterion) {
    let mut g = c.benchmark_group("reuse");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(20));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for name in ["grid-729", "grid-6561"] {
        let path = Path::new(STUDIES).join(format!("{name}.toml"));
        let study = Study::from_file(&path).expect("grid study");
        let todo = 1..study.run_count() + 1;
        for on in [true, false] {
            let label = format!("{name}/reuse={}", if on { "on" } else { "off" });
            g.bench_function(label, |b| {
                b.iter(|| {
                    let cache = on.then(|| AxisCache::new(DEFAULT_REUSE_BUDGET));
                    pool.install(|| {
                        run_ordered_with(
                            &study,
                            todo.clone(),
                            |r| study.run_spec(r),
                            cache.as_ref(),
                            |rec| -> Result<(), ()> {
                                black_box(rec);
                                Ok(())
                            },
                        )
                        .unwrap();
                    })
                })
            });
        }
    }
    g.finish();
}

/// Integration throughput of the lanes: the moving designs of the 6,561
/// grid (every 8th of them, to keep a sample short), reuse off, on one
/// thread: the scalar path against the lanes on each instruction set this
/// CPU has. Time per iteration / designs = µs per design per core.
fn lanes(c: &mut Criterion) {
    let moving = pneuma_bench::moving_grid_designs(8);
    eprintln!("lanes: {} moving designs (every 8th)", moving.len());
    let mut g = c.benchmark_group("lanes");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(10));
    let isas = Isa::ALL.into_iter().filter(|i| i.available());
    for isa in std::iter::once(None).chain(isas.map(Some)) {
        let label = format!(
            "grid-6561-moving/{}",
            isa.map_or("scalar", |i: Isa| i.name())
        );
        g.bench_function(label, |b| {
            b.iter(|| black_box(simulate_many(&moving, None, isa)))
        });
    }
    // The physical profile: coupled runs, the joint system on the lanes
    // where sweeps put it (`joint_on_lanes`), else the scalar path.
    let physical = pneuma_bench::moving_physical_designs(32);
    eprintln!("lanes: {} moving physical designs", physical.len());
    let isas = Isa::ALL
        .into_iter()
        .filter(|&i| i.available() && joint_on_lanes(i));
    for isa in std::iter::once(None).chain(isas.map(Some)) {
        let label = format!(
            "grid-6561-physical-moving/{}",
            isa.map_or("scalar", |i: Isa| i.name())
        );
        g.bench_function(label, |b| {
            b.iter(|| black_box(simulate_many(&physical, None, isa)))
        });
    }
    g.finish();
}

criterion_group!(benches, sweeps, analysis, grid, reuse, lanes);
criterion_main!(benches);
