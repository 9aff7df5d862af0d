//! CPU time per design of the lanes against the scalar path, robust to a
//! loaded machine, one thread, the variants interleaved over `REPS` rounds
//! (default 3); the thread's own CPU time (schedstat, ns):
//!
//! - the moving designs of the 6,561 grid (every `STEP`-th, default 4),
//!   paper profile (uncoupled axes), reuse off, through `simulate_many`;
//! - the moving ones of every `4 STEP`-th design under the physical
//!   profile, the joint system (10 states) through `integrate_lanes`
//!   against `integrate` on each instruction set: the integration alone,
//!   whether or not sweeps put coupled runs on that one
//!   (`joint_on_lanes`).
//!
//! `cargo run --release -p pneuma-bench --example lanes_cpu [STEP] [REPS]`
//!
//! For profiling one variant at a time: `LANES_ONLY=avx512` (a
//! comma-separated list of scalar, avx512, avx2, sse2) measures only
//! those (the ratios then against the first), `LANES_PAPER_ONLY=1` skips
//! the physical profile.

use pneuma_core::model::{PneumaticModel, N_STATIC};
use pneuma_core::ode::{integrate, integrate_lanes, Isa};
use pneuma_core::simulate::{joint_on_lanes, joint_problem, simulate_many};
use std::hint::black_box;
use std::ops::ControlFlow;

/// This thread's time on a CPU so far (ns).
fn cpu_ns() -> u64 {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").expect("schedstat");
    text.split_whitespace().next().unwrap().parse().unwrap()
}

fn main() {
    let mut args = std::env::args()
        .skip(1)
        .map(|a| a.parse::<usize>().expect("a count"));
    let step = args.next().unwrap_or(4);
    let reps = args.next().unwrap_or(3);
    let only = std::env::var("LANES_ONLY").ok();
    let variants: Vec<Option<Isa>> = std::iter::once(None)
        .chain(Isa::ALL.into_iter().filter(|i| i.available()).map(Some))
        .filter(|v| {
            let name = v.map_or("scalar", Isa::name);
            only.as_deref()
                .is_none_or(|o| o.split(',').any(|n| n == name))
        })
        .collect();
    let paper = pneuma_bench::moving_grid_designs(step);
    measure(
        "paper, axes, simulate_many",
        paper.len(),
        &variants,
        reps,
        |isa| {
            black_box(simulate_many(&paper, None, isa));
        },
    );
    if std::env::var_os("LANES_PAPER_ONLY").is_some() {
        return;
    }
    let physical = pneuma_bench::moving_physical_designs(4 * step);
    let systems: Vec<PneumaticModel<N_STATIC>> = physical
        .iter()
        .map(|p| PneumaticModel::new(p).expect("a joint model"))
        .collect();
    let problems: Vec<_> = systems
        .iter()
        .zip(&physical)
        .map(|(system, p)| joint_problem(system, &p.simulation))
        .collect();
    let method = physical[0].simulation.method;
    measure(
        "physical, joint, integrate",
        problems.len(),
        &variants,
        reps,
        |isa| match isa {
            None => {
                for q in &problems {
                    let r = integrate(method, q.system, q.t0, q.y0, q.t_end, &q.options, |s| {
                        black_box(s);
                        ControlFlow::Continue(())
                    });
                    black_box(r).ok();
                }
            }
            Some(isa) => {
                black_box(integrate_lanes(method, isa, &problems, |_, s| {
                    black_box(s);
                }));
            }
        },
    );
    let on: Vec<&str> = Isa::ALL
        .into_iter()
        .filter(|&i| joint_on_lanes(i))
        .map(Isa::name)
        .collect();
    println!("sweeps put coupled runs on the lanes of: {on:?}");
}

/// The best CPU time per design of each variant over `reps` interleaved
/// rounds of `run`, printed.
fn measure(
    what: &str,
    designs: usize,
    variants: &[Option<Isa>],
    reps: usize,
    run: impl Fn(Option<Isa>),
) {
    let mut best = vec![f64::INFINITY; variants.len()];
    for _ in 0..reps {
        for (k, &isa) in variants.iter().enumerate() {
            let t0 = cpu_ns();
            run(isa);
            let us = (cpu_ns() - t0) as f64 / 1e3 / designs as f64;
            best[k] = best[k].min(us);
        }
    }
    println!("{what}: {designs} moving designs, best of {reps}, CPU µs per design:");
    for (isa, us) in variants.iter().zip(&best) {
        let name = isa.map_or("scalar", |i| i.name());
        println!("  {name:>7}: {us:8.1} µs  ({:.2}x scalar)", best[0] / us);
    }
}
