//! Quick timing probe (not a benchmark): median wall time of one default
//! simulation and of its integration alone, over repeated runs.
//! `cargo run --release -p pneuma-bench --example probe [runs]`
use pneuma_bench::{params, problem};
use pneuma_core::ode::{integrate, Method, SolverOptions};
use pneuma_core::{simulate, Profile};
use std::ops::ControlFlow;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);
    for profile in [Profile::Paper, Profile::Physical] {
        let p = params(profile);
        let (m, y0, rtol, atol) = problem(&p);
        let opts = SolverOptions::new(rtol, atol);
        let r = simulate(&p).unwrap();
        let mut ts = Vec::new();
        let mut ti = Vec::new();
        for _ in 0..runs {
            let t0 = Instant::now();
            std::hint::black_box(simulate(&p).unwrap());
            ts.push(t0.elapsed().as_secs_f64());
            let t0 = Instant::now();
            std::hint::black_box(
                integrate(
                    Method::Rodas4,
                    &m,
                    0.0,
                    y0,
                    p.simulation.t_end,
                    &opts,
                    |s| {
                        std::hint::black_box(s);
                        ControlFlow::Continue(())
                    },
                )
                .unwrap(),
            );
            ti.push(t0.elapsed().as_secs_f64());
        }
        println!(
            "{profile:?}: simulate median {:.1} us (min {:.1}), integrate median {:.1} us (min {:.1}); {:?}; settling {:?}",
            1e6 * median(ts.clone()),
            1e6 * ts.iter().cloned().fold(f64::INFINITY, f64::min),
            1e6 * median(ti.clone()),
            1e6 * ti.iter().cloned().fold(f64::INFINITY, f64::min),
            r.stats,
            r.metrics.settling_time
        );
    }
}
