//! Where the non-integration time of the default paper run goes: the
//! axes' accepted steps are recorded once, then the metrics' parts are
//! timed on them, interleaved with the whole run and the bare integration
//! (medians of many rounds; the differences are what the metrics cost):
//!
//!     cargo build --release -p pneuma-bench --example metrics_cost
//!     target/release/examples/metrics_cost
//!     PROF=track perf stat -e task-clock target/release/examples/metrics_cost
use pneuma_core::metrics::{metrics_of_axes, AxisTracker, Finished, MetricSpec};
use pneuma_core::model::{axis_absolute_tolerances, uncoupled_axes, AxisSystem};
use pneuma_core::ode::{integrate, DenseStep, Method, SolverOptions};
use pneuma_core::{simulate, Params};
use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Instant;

/// Mean µs per call of `f` over `reps` calls.
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..reps {
        f();
    }
    t.elapsed().as_secs_f64() / reps as f64 * 1e6
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let p = Params::default();
    let [(a, ma), (b, mb)] = uncoupled_axes(&p).unwrap();
    let (sa, sb) = (AxisSystem::<5>::new(a, ma), AxisSystem::<5>::new(b, mb));
    let opts = SolverOptions::new(
        p.simulation.rtol,
        axis_absolute_tolerances::<5>(p.simulation.atol_position),
    );
    let integrate_axis = |s: &AxisSystem<5>, mut f: Box<dyn FnMut(&DenseStep<5>) + '_>| {
        integrate(
            Method::Rodas4,
            s,
            0.0,
            s.initial_state(),
            p.simulation.t_end,
            &opts,
            |st| {
                f(st);
                ControlFlow::Continue(())
            },
        )
        .unwrap()
    };
    let record = |s: &AxisSystem<5>| {
        let mut steps = Vec::new();
        integrate_axis(s, Box::new(|st| steps.push(*st)));
        steps
    };
    let (steps_a, steps_b) = (record(&sa), record(&sb));
    let (target_a, target_b) =
        pneuma_core::model::split_reference(p.setpoint.target, p.setpoint.split);
    let spec = MetricSpec {
        target: p.setpoint.target,
        target_a,
        target_b,
        band: p.simulation.settling_band,
        band_centre: p.simulation.band_centre,
        t_end: p.simulation.t_end,
    };
    let track = |steps: &[DenseStep<5>]| {
        let mut t = AxisTracker::<5>::default();
        for s in steps {
            t.observe(s);
        }
        t.finish().unwrap()
    };
    let (ra, rb) = (track(&steps_a), track(&steps_b));
    let merged = || match metrics_of_axes(&ra, &rb, &spec) {
        Finished::Metrics(m) => m,
        Finished::Replay(_) => unreachable!("the default run keeps its steps"),
    };
    assert_eq!(merged(), simulate(&p).unwrap().metrics);
    println!("steps: A {}, B {}", steps_a.len(), steps_b.len());
    if let Ok(part) = std::env::var("PROF") {
        // For `perf record` or `perf stat -e task-clock` (CPU time, not wall
        // time, on a shared machine): one part alone, $REPS times (20,000).
        let reps = std::env::var("REPS").map_or(20_000, |r| r.parse().expect("REPS"));
        for _ in 0..reps {
            match part.as_str() {
                "track" => drop(black_box(track(black_box(&steps_a)))),
                "merge" => drop(black_box(merged())),
                "simulate" => drop(black_box(simulate(black_box(&p)))),
                "integrate" => {
                    integrate_axis(&sa, Box::new(|s| _ = black_box(s)));
                    integrate_axis(&sb, Box::new(|s| _ = black_box(s)));
                }
                _ => {
                    let (ra, rb) = (track(black_box(&steps_a)), track(black_box(&steps_b)));
                    black_box(metrics_of_axes(&ra, &rb, &spec));
                }
            }
        }
        return;
    }
    let names = [
        "simulate",
        "integrate A+B",
        "track A",
        "track B",
        "merge",
        "validate",
    ];
    let mut results: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for _ in 0..25 {
        let r = [
            time(100, || {
                black_box(simulate(black_box(&p)).unwrap());
            }),
            time(100, || {
                integrate_axis(
                    &sa,
                    Box::new(|s| {
                        black_box(s);
                    }),
                );
                integrate_axis(
                    &sb,
                    Box::new(|s| {
                        black_box(s);
                    }),
                );
            }),
            time(1000, || {
                black_box(track(black_box(&steps_a)));
            }),
            time(1000, || {
                black_box(track(black_box(&steps_b)));
            }),
            time(1000, || {
                black_box(merged());
            }),
            time(1000, || {
                black_box(&p).validate().unwrap();
            }),
        ];
        for (v, x) in results.iter_mut().zip(r) {
            v.push(x);
        }
    }
    let outside: Vec<f64> = results[0]
        .iter()
        .zip(&results[1])
        .map(|(s, i)| s - i)
        .collect();
    println!(
        "simulate - integrate: {:6.2} µs (median of 25 rounds' differences)",
        median(outside)
    );
    for (n, v) in names.iter().zip(results) {
        println!("{n:>14}: {:8.2} µs (median of 25)", median(v));
    }
}
