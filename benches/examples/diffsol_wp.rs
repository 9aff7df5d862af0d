//! Work-precision of pneuma's Rodas4 and diffsol (BDF, ESDIRK34, TR-BDF2)
//! on the same model at a ladder of tolerances: median wall time, max |x
//! error| on the 0.01 s grid and |settling-time error| against the truth
//! in tests/data/reference.
//! `cargo run --release -p pneuma-bench --example diffsol_wp [repeats]`
use pneuma_bench::diffsol_peer::{self, Method as DMethod};
use pneuma_bench::{params, problem};
use pneuma_core::ode::{integrate, Method, SolverOptions};
use pneuma_core::{simulate, simulate_sampled, Profile};
use std::ops::ControlFlow;
use std::time::Instant;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/reference/");

fn median_time(repeats: usize, mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..repeats)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(21);
    let text = std::fs::read_to_string(format!("{DATA}paper.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let x_true: Vec<f64> = rows.iter().map(|r| r[1]).collect();
    let mj: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{DATA}paper_metrics.json")).unwrap(),
    )
    .unwrap();
    let ts_true = mj["settling_time_raw"].as_f64().unwrap();
    println!("| solver | rtol | median wall (us) | max abs x error (m) | settling-time error (s) | steps |");
    println!("| --- | --- | ---: | ---: | ---: | ---: |");
    for rtol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
        let mut p = params(Profile::Paper);
        p.simulation.rtol = rtol;
        p.simulation.atol_position = 1e-3 * rtol;
        // pneuma: whole simulate (with metrics), and integration alone.
        let (run, tr) = simulate_sampled(&p, 0.01).unwrap();
        let ex =
            tr.x.iter()
                .zip(&x_true)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        let ets = (run.metrics.settling_time_raw.unwrap() - ts_true).abs();
        let w = median_time(repeats, || {
            std::hint::black_box(simulate(&p).unwrap());
        });
        println!("| pneuma rodas4 (simulate + metrics) | {rtol:.0e} | {:.1} | {ex:.2e} | {ets:.2e} | {} |", 1e6 * w, run.stats.steps);
        let (m, y0, _, atol) = problem(&p);
        let opts = SolverOptions::new(rtol, atol);
        let w = median_time(repeats, || {
            integrate(Method::Rodas4, &m, 0.0, y0, 5.0, &opts, |s| {
                std::hint::black_box(s);
                ControlFlow::Continue(())
            })
            .unwrap();
        });
        println!(
            "| pneuma rodas4 (integration only) | {rtol:.0e} | {:.1} | {ex:.2e} | {ets:.2e} | {} |",
            1e6 * w,
            run.stats.steps
        );
        let dp = diffsol_peer::problem(&m, y0, rtol, &atol);
        for method in DMethod::ALL {
            match diffsol_peer::sample_and_settle(&dp, method, 5.0, &times, 0.02) {
                Ok((xs, ts, c)) => {
                    let ex = xs
                        .iter()
                        .zip(&x_true)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                    let ets = (ts - ts_true).abs();
                    let w = median_time(repeats, || {
                        std::hint::black_box(diffsol_peer::simulate(&dp, method, 5.0).unwrap());
                    });
                    println!("| {} (integration only) | {rtol:.0e} | {:.1} | {ex:.2e} | {ets:.2e} | {} |", method.name(), 1e6 * w, c.steps);
                }
                Err(e) => println!("| {} | {rtol:.0e} | failed: {e} | | | |", method.name()),
            }
        }
    }
}
