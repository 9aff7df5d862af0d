//! CPU time per design of the lanes against the scalar path, robust to a
//! loaded machine: the moving designs of the 6,561 grid (every `STEP`-th,
//! default 4), reuse off, one thread, the variants interleaved over
//! `REPS` rounds (default 3); the thread's own CPU time (schedstat, ns).
//!
//! `cargo run --release -p pneuma-bench --example lanes_cpu [STEP] [REPS]`

use pneuma_core::ode::Isa;
use pneuma_core::simulate::simulate_many;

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
    let moving = pneuma_bench::moving_grid_designs(step);
    let variants: Vec<Option<Isa>> = std::iter::once(None)
        .chain(Isa::ALL.into_iter().filter(|i| i.available()).map(Some))
        .collect();
    let mut best = vec![f64::INFINITY; variants.len()];
    for _ in 0..reps {
        for (k, &isa) in variants.iter().enumerate() {
            let t0 = cpu_ns();
            std::hint::black_box(simulate_many(&moving, None, isa));
            let us = (cpu_ns() - t0) as f64 / 1e3 / moving.len() as f64;
            best[k] = best[k].min(us);
        }
    }
    println!(
        "{} moving designs (every {step}th), best of {reps}, CPU µs per design:",
        moving.len()
    );
    for (isa, us) in variants.iter().zip(&best) {
        let name = isa.map_or("scalar", |i| i.name());
        println!("  {name:>7}: {us:8.1} µs  ({:.2}x scalar)", best[0] / us);
    }
}
